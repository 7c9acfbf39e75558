// volumeoptics-thread-scaling: the window frame of vtkOpticalModelVolumeMapper (its
// defaults, emission + absorption, EarlyTerminationError 1e-3) on the CT head at 1 and 2
// threads, alternating frame by frame, so that both thread counts see the same views and
// the same load from other processes (docs/benchmark.md, "Thread scaling"). Reports the
// median of the per-pair ratios 1-thread / 2-thread wall time, the median wall, mapper
// (TimeToDraw) and process CPU time per frame. Run it under xvfb-run -a -s "-screen 0
// 1024x768x24" if there is no display.
#include "BenchmarkCommon.h"
#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "help" });
  if (opt.Has("help") || !opt.CheckKnown({ "data", "tf", "size", "distance", "frames", "help" }) ||
    !opt.Positional().empty())
  {
    std::cout << "usage: volumeoptics-thread-scaling [--data DIR] [--tf faint|bone|iso (bone)]\n"
                 "  [--size N (512)] [--distance MM (1)] [--frames PAIRS (12)]\n";
    return opt.Has("help") ? 0 : 2;
  }
  const std::string tf = opt.Get("tf", "bone");
  const int size = std::atoi(opt.Get("size", "512").c_str());
  const double distanceMm = std::atof(opt.Get("distance", "1").c_str());
  const int pairs = std::atoi(opt.Get("frames", "12").c_str());
  vtkSmartPointer<vtkVolumeProperty> property = voex::MakeBenchmarkProperty(tf);
  vtkSmartPointer<vtkImageData> volume = voex::ReadCTHead(opt.Get("data", voex::DefaultDataDirectory()));
  if (!property || !volume || size < 1 || !(distanceMm > 0) || pairs < 1)
  {
    std::cerr << "error: unknown TF, no CT head, or a bad size, distance or frame count\n";
    return 1;
  }
  vtkNew<vtkRenderWindow> renWin;
  renWin->SetSize(size, size);
  renWin->SetMultiSamples(0);
  renWin->SetOffScreenRendering(1);
  renWin->SetDesiredUpdateRate(0.0001); // still frames: no interactive level of detail
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0, 0, 0);
  renWin->AddRenderer(ren);
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputData(volume);
  mapper->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  mapper->SetEarlyTerminationError(1e-3);
  mapper->SetSampleDistance(distanceMm);
  vtkNew<vtkVolume> actor;
  actor->SetMapper(mapper);
  actor->SetProperty(property);
  ren->AddVolume(actor);
  vtkCamera* camera = ren->GetActiveCamera();
  voex::SetupCTHeadCamera(camera, volume);
  ren->ResetCameraClippingRange();
  for (int i = 0; i < 3; ++i)
  {
    renWin->Render(); // warm-up: the volume and tables are built once
  }
  const std::string loadBefore = voex::LoadAverage();
  std::vector<double> wallMs[2], mapperMs[2], cpuMs[2], ratios;
  for (int i = 0; i < pairs; ++i)
  {
    camera->Azimuth(i % 2 == 0 ? 0.5 : -0.5); // a new view every pair
    ren->ResetCameraClippingRange();
    double pair[2];
    for (int j = 0; j < 2; ++j)
    {
      const int t = (i % 2 == 0) ? j : 1 - j; // alternating order
      mapper->SetNumberOfThreads(t + 1);
      const voex::FrameTime f = voex::TimedFrame(renWin, mapper);
      pair[t] = f.WallMs;
      wallMs[t].push_back(f.WallMs);
      cpuMs[t].push_back(f.CpuMs);
      mapperMs[t].push_back(f.MapperMs);
    }
    ratios.push_back(pair[0] / pair[1]);
  }
  std::printf("%s, %dx%d, %g mm, %d frame pairs (%s): 1 thread %.1f ms (mapper %.1f, CPU %.1f); "
              "2 threads %.1f ms (mapper %.1f, CPU %.1f); 1/2 ratio %.3f; load average %s before, %s after\n",
    tf.c_str(), size, size, distanceMm, pairs, voex::VtkVersion().c_str(), voex::Median(wallMs[0]),
    voex::Median(mapperMs[0]), voex::Median(cpuMs[0]), voex::Median(wallMs[1]), voex::Median(mapperMs[1]),
    voex::Median(cpuMs[1]), voex::Median(ratios), loadBefore.c_str(), voex::LoadAverage().c_str());
  return 0;
}
