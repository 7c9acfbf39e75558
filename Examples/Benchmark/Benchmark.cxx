// volumeoptics-benchmark: vtkOpticalModelVolumeMapper against VTK's
// vtkFixedPointVolumeRayCastMapper of the same VTK build, on the CT head.
//
// Same scene (Examples/Common: 512x512, emission + absorption, trilinear, the standard
// skin-and-bone transfer functions and camera), same render window, same sample distances.
// For each mapper and sample distance it reports the median wall time of a frame (after
// warm-up, the camera rocking by half a degree between frames so every frame is a new
// view), and the error of the 8-bit window read-back against a converged reference from
// vtkOpticalModelRayCaster (a step of 1/16 voxel, no early termination) with the
// renderer's own camera. Run it under xvfb-run -a -s "-screen 0 1024x768x24" if there is
// no display.
#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
void Usage()
{
  std::cout
    << "usage: volumeoptics-benchmark [options]\n"
       "  --data DIR          directory holding ct-head/matrix.dat (default\n"
       "                      $VOLUMEOPTICS_DATA_DIR or <repo>/data)\n"
       "  --distances LIST    sample distances in mm, comma separated (default 1,0.5)\n"
       "  --frames N          timed frames per mapper and distance (default 15, at least 10)\n"
       "  --warmup N          untimed frames first (default 3)\n"
       "  --reference-fraction F  reference step = smallest voxel spacing / F (default 16)\n"
       "  --no-reference-check    skip the convergence check of the reference (F/2 vs F)\n"
       "  --threads N         threads for both mappers (default 0: all cores)\n"
       "  --error E           EarlyTerminationError of vtkOpticalModelVolumeMapper (default 1e-3)\n"
       "  --no-simd           vtkOpticalModelVolumeMapper with UseSimd off (the portable\n"
       "                      scalar path a CPU without AVX2 runs; same image)\n"
       "  --fp-lock           turn the fixed-point mapper's LockSampleDistanceToInputSpacing on\n"
       "                      (it then ignores the requested sample distance)\n"
       "  --csv FILE          also write the results as CSV\n"
       "  --images DIR        write the read-back and reference images as PNGs, and error\n"
       "                      maps (largest channel error x 16: white = 1/16 or more)\n"
       "  --onscreen          map the window (default offscreen; X is needed either way)\n";
}

std::vector<double> ParseList(const std::string& s)
{
  std::vector<double> r;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
  {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end && !*end && v > 0)
    {
      r.push_back(v);
    }
    else
    {
      std::cerr << "warning: ignoring sample distance '" << item << "'\n";
    }
  }
  return r;
}

struct Result
{
  std::string Mapper;
  double SampleDistance = 0;
  int Threads = 0;
  double MedianMs = 0;
  double MinMs = 0;
  double MaxMs = 0;
  double CpuMs = 0;    // process CPU time per frame, all threads (median)
  double MapperMs = 0; // the mapper's own TimeToDraw (median)
  long long Samples = -1;
  voex::ImageError Error;
};

std::string Fmt(const char* format, double v)
{
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}
}

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "no-reference-check", "fp-lock", "no-simd", "onscreen", "help" });
  if (opt.Has("help"))
  {
    Usage();
    return 0;
  }
  if (!opt.CheckKnown({ "data", "distances", "frames", "warmup", "reference-fraction",
        "no-reference-check", "threads", "error", "fp-lock", "no-simd", "csv", "images", "onscreen" }) ||
    !opt.Positional().empty())
  {
    Usage();
    return 2;
  }
  const std::string dataDir = opt.Get("data", voex::DefaultDataDirectory());
  const std::vector<double> distances = ParseList(opt.Get("distances", "1,0.5"));
  const int frames = std::max(opt.GetInt("frames", 15), 10);
  const int warmup = std::max(opt.GetInt("warmup", 3), 1);
  const double fraction = opt.GetDouble("reference-fraction", 16);
  const int threads = std::max(opt.GetInt("threads", 0), 0);
  const double terminationError = opt.GetDouble("error", 1e-3);
  const bool fpLock = opt.Has("fp-lock");
  const std::string imagesDir = opt.Get("images", "");
  if (distances.empty() || !(fraction > 0))
  {
    Usage();
    return 2;
  }

  if (!std::getenv("DISPLAY"))
  {
    std::cerr << "error: no X display (DISPLAY is unset); the benchmark renders in a VTK window "
                 "(X11 only in this VTK). Run it under xvfb-run -a -s \"-screen 0 1024x768x24\".\n";
    return 1;
  }

  // ParaView's VTK defaults to the Sequential SMP backend (one core); vtkOpticalModel*
  // switch to STDThread by themselves in that case, this makes it explicit.
  if (!std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    vtkSMPTools::SetBackend("STDThread");
  }

  vtkSmartPointer<vtkImageData> volume = voex::ReadCTHead(dataDir);
  if (!volume)
  {
    return 1;
  }
  if (!imagesDir.empty() && !voex::MakeDirectories(imagesDir))
  {
    return 1;
  }
  vtkSmartPointer<vtkVolumeProperty> property = voex::MakeCTHeadProperty();
  const int size = voex::ImageSize;

  vtkNew<vtkRenderWindow> renWin;
  renWin->SetSize(size, size);
  renWin->SetMultiSamples(0);
  renWin->SetOffScreenRendering(opt.Has("onscreen") ? 0 : 1);
  renWin->SetDesiredUpdateRate(0.0001); // still renders: no interactive LOD anywhere
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0, 0, 0);
  renWin->AddRenderer(ren);

  vtkNew<vtkOpticalModelVolumeMapper> omMapper;
  omMapper->SetInputData(volume);
  omMapper->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  omMapper->SetEarlyTerminationError(terminationError);
  omMapper->SetNumberOfThreads(threads);
  omMapper->SetUseSimd(!opt.Has("no-simd"));

  vtkNew<vtkFixedPointVolumeRayCastMapper> fpMapper;
  fpMapper->SetInputData(volume);
  fpMapper->SetBlendModeToComposite();
  fpMapper->SetAutoAdjustSampleDistances(0);
  fpMapper->SetImageSampleDistance(1.0f);
  fpMapper->SetMinimumImageSampleDistance(1.0f);
  fpMapper->SetMaximumImageSampleDistance(1.0f);
  fpMapper->SetLockSampleDistanceToInputSpacing(fpLock ? 1 : 0);
  if (threads > 0)
  {
    fpMapper->SetNumberOfThreads(threads);
  }

  vtkNew<vtkVolume> actor;
  actor->SetProperty(property);
  actor->SetMapper(omMapper);
  ren->AddVolume(actor);

  // The standard camera, with the clipping range the renderer itself picks; the reference
  // uses exactly this camera.
  vtkCamera* camera = ren->GetActiveCamera();
  voex::SetupCTHeadCamera(camera, volume);
  ren->ResetCameraClippingRange();
  vtkNew<vtkCamera> refCamera;
  refCamera->DeepCopy(camera);

  double spacing[3];
  volume->GetSpacing(spacing);
  const double smallestSpacing = std::min({ spacing[0], spacing[1], spacing[2] });

  // First render: creates the GL context, so the GL renderer can be reported.
  omMapper->SetSampleDistance(distances[0]);
  renWin->Render();

  const int nproc = voex::LogicalCpuCount();
  const std::string loadBefore = voex::LoadAverage();
  std::cout << "# VolumeOptics benchmark: CT head, " << size << "x" << size
            << ", emission + absorption\n\n"
            << "## Machine and build\n\n"
            << "- CPU: " << voex::CpuModel() << "; nproc " << nproc << "\n"
            << "- VTK " << voex::VtkVersion() << " (the VTK this program is linked "
            << "to; both mappers come from it)\n"
            << "- OpenGL renderer: " << voex::GLRendererName(renWin) << "\n"
            << "- vtkSMPTools backend " << vtkSMPTools::GetBackend() << ", "
            << vtkSMPTools::GetEstimatedNumberOfThreads()
            << " threads (vtkOpticalModelVolumeMapper NumberOfThreads " << threads
            << (threads == 0 ? " = all" : "") << ")\n"
            << "- vtkFixedPointVolumeRayCastMapper: vtkMultiThreader, "
            << fpMapper->GetNumberOfThreads() << " threads\n\n"
            << "## Settings\n\n"
            << "- CT head 256x256x108 int16, spacing " << spacing[0] << " x " << spacing[1] << " x "
            << spacing[2] << " mm; trilinear, Shade off, ScalarOpacityUnitDistance "
            << voex::CTHeadOpacityUnitDistance() << " mm\n"
            << "- vtkOpticalModelVolumeMapper: EarlyTerminationError " << terminationError
            << ", front-to-back, Traversal " << omMapper->GetTraversal() << ", Quadrature "
            << omMapper->GetQuadrature() << " (0 = equidistant, 1 = midpoint: the defaults), UseSimd "
            << (omMapper->GetUseSimd() ? "on" : "off") << " (AVX2 "
            << (vtkOpticalModelVolumeMapper::IsSimdAvailable() ? "available" : "not available") << " here)\n"
            << "- vtkFixedPointVolumeRayCastMapper: AutoAdjustSampleDistances off, "
               "SampleDistance = InteractiveSampleDistance, ImageSampleDistance 1 (min = max "
               "= 1), LockSampleDistanceToInputSpacing "
            << (fpLock ? "on" : "off") << "\n"
            << "- " << warmup << " warm-up frames, then " << frames
            << " timed views (renWin->Render() + glFinish), the camera rocking 0.5 degree in "
               "azimuth between views, both mappers rendering every view in alternating order "
               "(two vtkVolumes, one visible); errors from the read-back at the standard camera\n";

  // The converged reference.
  auto renderReference = [&](double step, double& ms, long long& samples) {
    // The renderer's own clipping range (copied with its camera).
    return voex::RenderReference(volume, property, refCamera, size, step, threads, false, ms, samples);
  };
  const double refStep = smallestSpacing / fraction;
  double refMs = 0;
  long long refSamples = 0;
  const voex::FloatImage reference = renderReference(refStep, refMs, refSamples);
  std::cout << "- reference: vtkOpticalModelRayCaster, step " << refStep << " mm (1/" << fraction
            << " of the smallest spacing), EarlyTerminationError 0, the renderer's camera after "
               "ResetCameraClippingRange: "
            << Fmt("%.0f", refMs) << " ms, " << refSamples << " samples\n";
  const double black[3] = { 0, 0, 0 };
  const voex::ImageError floor =
    voex::CompareToReference(voex::ToneMap(reference, black), reference);
  std::cout << "- 8-bit rounding floor (reference rounded to 8 bits vs itself): RMSE "
            << Fmt("%.5f", floor.Rmse) << ", max " << Fmt("%.5f", floor.MaxAbs) << "\n";
  if (!opt.Has("no-reference-check"))
  {
    double ms = 0;
    long long samples = 0;
    const voex::FloatImage coarser = renderReference(2 * refStep, ms, samples);
    const voex::ImageError e = voex::CompareFloat(coarser, reference);
    std::cout << "- reference convergence: step " << 2 * refStep << " mm vs " << refStep
              << " mm differ by RMSE " << Fmt("%.2e", e.Rmse) << ", max " << Fmt("%.2e", e.MaxAbs)
              << "\n";
  }
  if (!imagesDir.empty())
  {
    voex::WritePNG(voex::ToneMap(reference, black), imagesDir + "/benchmark-reference.png");
  }

  // Two volumes, one per mapper, sharing the data and the property; only one is visible
  // at a time. Frames of the two mappers alternate (ABBA...), so load from other processes
  // on a shared machine falls on both alike; the per-pair time ratio is reported too.
  vtkNew<vtkVolume> fpActor;
  fpActor->SetProperty(property);
  fpActor->SetMapper(fpMapper);
  fpActor->VisibilityOff();
  ren->AddVolume(fpActor);
  vtkVolume* actors[2] = { actor, fpActor };
  vtkVolumeMapper* mappers[2] = { omMapper, fpMapper };
  auto show = [&](int kind)
  {
    actors[kind]->VisibilityOn();
    actors[1 - kind]->VisibilityOff();
  };

  std::vector<Result> results;
  std::vector<double> pairRatios; // per distance: median of fixed-point / this, frame pairs
  for (double d : distances)
  {
    omMapper->SetSampleDistance(d);
    fpMapper->SetSampleDistance(static_cast<float>(d));
    fpMapper->SetInteractiveSampleDistance(static_cast<float>(d));
    Result r[2];
    for (int kind = 0; kind < 2; ++kind)
    {
      r[kind].SampleDistance = d;
      r[kind].Mapper = kind == 1 ? "vtkFixedPointVolumeRayCastMapper"
        : omMapper->GetUseSimd() ? "vtkOpticalModelVolumeMapper"
                                 : "vtkOpticalModelVolumeMapper (UseSimd off)";
      r[kind].Threads = kind == 0
        ? (threads > 0 ? threads : vtkSMPTools::GetEstimatedNumberOfThreads())
        : fpMapper->GetNumberOfThreads();
      show(kind);
      camera->DeepCopy(refCamera);
      for (int i = 0; i < warmup; ++i)
      {
        renWin->Render();
      }
      renWin->WaitForCompletion();
      // Accuracy at the reference camera.
      const voex::Rgb8Image shot = voex::ReadWindow(renWin);
      r[kind].Error = voex::CompareToReference(shot, reference);
      if (!imagesDir.empty())
      {
        char name[256];
        std::snprintf(name, sizeof name, "/benchmark-%s-%gmm.png",
          kind == 0 ? "opticalmodel" : "fixedpoint", d);
        voex::WritePNG(shot, imagesDir + name);
        std::snprintf(name, sizeof name, "/benchmark-%s-%gmm-error.png",
          kind == 0 ? "opticalmodel" : "fixedpoint", d);
        voex::WritePNG(voex::ErrorMap(shot, reference, 16.0), imagesDir + name);
      }
    }

    // Speed: a new view every frame (the camera rocks by 0.5 degree), both mappers at
    // each view, in alternating order.
    std::vector<double> wall[2], cpu[2], own[2], ratios;
    camera->DeepCopy(refCamera);
    for (int i = 0; i < frames; ++i)
    {
      camera->Azimuth(i % 2 == 0 ? 0.5 : -0.5);
      ren->ResetCameraClippingRange();
      double frameMs[2] = { 0, 0 };
      for (int j = 0; j < 2; ++j)
      {
        const int kind = (i % 2 == 0) ? j : 1 - j;
        show(kind);
        const double c0 = voex::CpuMs();
        const double t0 = voex::NowMs();
        renWin->Render();
        renWin->WaitForCompletion();
        frameMs[kind] = voex::NowMs() - t0;
        wall[kind].push_back(frameMs[kind]);
        cpu[kind].push_back(voex::CpuMs() - c0);
        own[kind].push_back(1000.0 * mappers[kind]->GetTimeToDraw());
        if (kind == 0)
        {
          r[0].Samples = static_cast<long long>(omMapper->GetLastNumberOfSamples());
        }
      }
      ratios.push_back(frameMs[1] / frameMs[0]);
    }
    for (int kind = 0; kind < 2; ++kind)
    {
      r[kind].MedianMs = voex::Median(wall[kind]);
      r[kind].MinMs = *std::min_element(wall[kind].begin(), wall[kind].end());
      r[kind].MaxMs = *std::max_element(wall[kind].begin(), wall[kind].end());
      r[kind].CpuMs = voex::Median(cpu[kind]);
      r[kind].MapperMs = voex::Median(own[kind]);
      results.push_back(r[kind]);
    }
    pairRatios.push_back(voex::Median(ratios));
    camera->DeepCopy(refCamera);
  }
  show(0);
  const std::string loadAfter = voex::LoadAverage();

  std::cout << "\n## Results\n\n"
            << "| mapper | sample distance (mm) | threads | ms/frame (median) | min..max ms | "
               "CPU ms/frame | mapper's own ms | samples | ns/sample | RMSE | max abs error | "
               "> 2/255 |\n"
            << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Result& r : results)
  {
    std::cout << "| " << r.Mapper << " | " << r.SampleDistance << " | " << r.Threads << " | "
              << Fmt("%.1f", r.MedianMs) << " | " << Fmt("%.1f", r.MinMs) << ".."
              << Fmt("%.1f", r.MaxMs) << " | " << Fmt("%.1f", r.CpuMs) << " | "
              << Fmt("%.1f", r.MapperMs) << " | "
              << (r.Samples >= 0 ? std::to_string(r.Samples) : "n/a") << " | "
              << (r.Samples > 0 ? Fmt("%.2f", r.MedianMs * 1e6 / r.Samples) : "n/a") << " | "
              << Fmt("%.5f", r.Error.Rmse) << " | " << Fmt("%.4f", r.Error.MaxAbs) << " | "
              << Fmt("%.2f%%", 100 * r.Error.FractionAbove2) << " |\n";
  }

  std::cout << "\nms/frame: wall time of renWin->Render() + glFinish; CPU ms: CPU time of the "
               "whole process (all threads, llvmpipe's included) in that frame; ns/sample: wall "
               "ms / ray segments.\n"
            << "Load average " << loadBefore << " before, " << loadAfter << " after.\n"
            << "\n| sample distance (mm) | time ratio fixed-point / this (of medians) | median "
               "of per-view ratios | CPU time ratio | RMSE ratio fixed-point / this | 2x faster "
               "and lower error? |\n"
            << "|---:|---:|---:|---:|---:|---|\n";
  bool allHold = true;
  for (std::size_t i = 0; i + 1 < results.size(); i += 2)
  {
    const Result& om = results[i];
    const Result& fp = results[i + 1];
    const double speedup = fp.MedianMs / om.MedianMs;
    const double pairSpeedup = pairRatios[i / 2];
    const double cpuSpeedup = fp.CpuMs / om.CpuMs;
    const double errRatio = fp.Error.Rmse / om.Error.Rmse;
    const bool holds = speedup >= 2.0 && om.Error.Rmse < fp.Error.Rmse;
    allHold = allHold && holds;
    std::cout << "| " << om.SampleDistance << " | " << Fmt("%.2f", speedup) << " | "
              << Fmt("%.2f", pairSpeedup) << " | " << Fmt("%.2f", cpuSpeedup) << " | "
              << Fmt("%.2f", errRatio) << " | " << (holds ? "yes" : "no")
              << (speedup < 2.0 ? " (speed)" : "")
              << (om.Error.Rmse >= fp.Error.Rmse ? " (error)" : "") << " |\n";
  }
  std::cout << "\nTarget (this mapper >= 2x faster than vtkFixedPointVolumeRayCastMapper of the "
               "same VTK build, at lower error): "
            << (allHold ? "holds at every sample distance measured"
                        : "does NOT hold at every sample distance measured (see the table)")
            << ".\n";

  const std::string csv = opt.Get("csv", "");
  if (!csv.empty())
  {
    std::ofstream out(csv);
    out << "mapper,sample_distance_mm,threads,median_ms,min_ms,max_ms,cpu_ms,mapper_ms,samples,"
           "ns_per_sample,rmse,max_abs_error,fraction_above_2_255,vtk_version,cpu,nproc\n";
    for (const Result& r : results)
    {
      out << r.Mapper << "," << r.SampleDistance << "," << r.Threads << "," << r.MedianMs << ","
          << r.MinMs << "," << r.MaxMs << "," << r.CpuMs << "," << r.MapperMs << ","
          << (r.Samples >= 0 ? std::to_string(r.Samples) : "") << ","
          << (r.Samples > 0 ? std::to_string(r.MedianMs * 1e6 / r.Samples) : "") << ","
          << r.Error.Rmse << "," << r.Error.MaxAbs << "," << r.Error.FractionAbove2 << ",\""
          << voex::VtkVersion() << "\",\"" << voex::CpuModel() << "\"," << nproc
          << "\n";
    }
    if (!out)
    {
      std::cerr << "error: could not write " << csv << "\n";
      return 1;
    }
  }
  return 0;
}
