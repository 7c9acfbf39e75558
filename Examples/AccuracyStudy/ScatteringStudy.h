// The scattering part of the accuracy study (issue 9): error against time for single
// scattering (no shadows, shadow rays, light volume) as the sample distance falls, and for
// multiple scattering as the samples per pixel grow, on the CT head and the storm's cloud
// water, lit by one directional light. Window-free (vtkOpticalModelRayCaster); see
// docs/accuracy.md, "The scattering models".
#pragma once

#include <string>

namespace vostudy
{
namespace scattering
{

struct Options
{
  std::string DataDir;
  std::string OutDir;
  bool Short = false; ///< the cloud only, small images, few steps (seconds)
  int Repeats = 3;    ///< timed frames per configuration (fewer when a frame takes over a second)
  int Threads = 0;    ///< of vtkOpticalModelRayCaster (0: all cores)
};

/// Runs the part and writes scattering.csv, scattering.md and the plots
/// (<scene>-scattering-time.png, <scene>-ms-spp.png) into OutDir. `markdown` gets the
/// summary text. False if a scene could not be set up (its data missing).
bool Run(const Options& options, std::string& markdown);

} // namespace scattering
} // namespace vostudy
