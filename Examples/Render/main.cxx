// volumeoptics-render: see RenderTool.h and docs/render-tool.md.
#include "RenderTool.h"

#include "vtkLogger.h"

#include <iostream>

int main(int argc, char* argv[])
{
  // VTK's messages reach stderr once, through Run()'s output window, not also through
  // vtkLogger's own stderr copy.
  vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
  return vorender::Run(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
