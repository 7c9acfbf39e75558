// What the benchmark programs share: the transfer functions on the CT head, the parsing of
// comma-separated lists and the timing of a frame.
#pragma once

#include "CTHeadScene.h"

#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderWindow.h"
#include "vtkVolumeMapper.h"
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h"

#include <sstream>
#include <string>
#include <vector>

namespace voex
{
/// One timed frame of a render window: wall and process CPU time of Render() until the
/// GL work is finished, and the time the volume mapper reports for itself.
struct FrameTime
{
  double WallMs, CpuMs, MapperMs;
};
inline FrameTime TimedFrame(vtkRenderWindow* renWin, vtkVolumeMapper* mapper)
{
  const double c0 = CpuMs();
  const double t0 = NowMs();
  renWin->Render();
  renWin->WaitForCompletion();
  const double wall = NowMs() - t0;
  return { wall, CpuMs() - c0, 1000.0 * mapper->GetTimeToDraw() };
}


/// The items of a comma-separated list.
inline std::vector<std::string> SplitList(const std::string& s)
{
  std::vector<std::string> r;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
  {
    r.push_back(item);
  }
  return r;
}

/// The benchmarks' transfer functions on the CT head (Hounsfield units), all with the
/// standard colours and ScalarOpacityUnitDistance 1 mm:
/// - faint: MakeCTHeadProperty (skin peak 0.08, bone up to 0.08): rays run long;
/// - bone: a faint skin (0.02) and bone opaque up to 0.9 from 600 HU: early termination
///   ends most rays at the skull;
/// - iso: only a narrow tent around 500 HU (0.9 at the peak, 40 HU wide), nothing else:
///   sparse, an iso-surface-like shell, empty-space skipping dominates.
/// Null for any other name.
inline vtkSmartPointer<vtkVolumeProperty> MakeBenchmarkProperty(const std::string& name)
{
  vtkSmartPointer<vtkVolumeProperty> property = MakeCTHeadProperty();
  if (name == "faint")
  {
    return property;
  }
  vtkNew<vtkPiecewiseFunction> opacity;
  if (name == "bone")
  {
    opacity->AddPoint(-1024, 0.0);
    opacity->AddPoint(-500, 0.0);
    opacity->AddPoint(-350, 0.02);
    opacity->AddPoint(-150, 0.0);
    opacity->AddPoint(150, 0.0);
    opacity->AddPoint(300, 0.3);
    opacity->AddPoint(600, 0.9);
    opacity->AddPoint(3000, 0.9);
  }
  else if (name == "iso")
  {
    opacity->AddPoint(-1024, 0.0);
    opacity->AddPoint(480, 0.0);
    opacity->AddPoint(500, 0.9);
    opacity->AddPoint(520, 0.0);
    opacity->AddPoint(3000, 0.0);
  }
  else
  {
    return nullptr;
  }
  property->SetScalarOpacity(opacity);
  return property;
}

} // namespace voex
