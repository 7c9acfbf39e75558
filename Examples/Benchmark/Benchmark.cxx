// volumeoptics-benchmark: vtkOpticalModelVolumeMapper against VTK's
// vtkFixedPointVolumeRayCastMapper of the same VTK build, on the CT head.
//
// Same scene (Examples/Common: emission + absorption, trilinear, the standard camera),
// same render window, same sample distances, for three transfer functions (the standard
// faint skin-and-bone one, one with opaque bone where early termination dominates, and a
// sparse iso-like one where empty-space skipping dominates), image sizes and thread counts.
// For each mapper and setting it reports the median wall time of a frame (after
// warm-up, the camera rocking by half a degree between frames so every frame is a new
// view), and the error of the 8-bit window read-back against a converged reference from
// vtkOpticalModelRayCaster (the analytic rule at a step of 1/16 voxel, no early termination) with the
// renderer's own camera. Run it under xvfb-run -a -s "-screen 0 1024x768x24" if there is
// no display.
#include "BenchmarkCommon.h"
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
#include <map>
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
       "  --tfs LIST          transfer functions: faint, bone, iso (default all three)\n"
       "  --sizes LIST        image sizes in pixels (square), comma separated (default 512)\n"
       "  --frames N          timed frames per mapper and distance (default 15, at least 10)\n"
       "  --warmup N          untimed frames first (default 3)\n"
       "  --reference-fraction F  reference step = smallest voxel spacing / F (default 16)\n"
       "  --reference-rule R  the reference's quadrature: analytic (default: exact for a field\n"
       "                      linear along each step, so no TF aliasing) or midpoint\n"
       "  --no-reference-check    skip the convergence check of the reference (F/2 vs F)\n"
       "  --threads LIST      thread counts for both mappers, comma separated (default 0:\n"
       "                      all cores)\n"
       "  --error E           EarlyTerminationError of vtkOpticalModelVolumeMapper (default 1e-3)\n"
       "  --variants LIST     the settings of vtkOpticalModelVolumeMapper timed beside the\n"
       "                      fixed-point mapper: exact (RegularStepTable off), default\n"
       "                      (RegularStepTable on), preintegrated (Quadrature\n"
       "                      PREINTEGRATED) (default: exact,default,preintegrated)\n"
       "  --no-simd           vtkOpticalModelVolumeMapper with UseSimd off (the portable\n"
       "                      scalar path a CPU without AVX2 runs; same image)\n"
       "  --fp-lock           turn the fixed-point mapper's LockSampleDistanceToInputSpacing on\n"
       "                      (it then ignores the requested sample distance)\n"
       "  --csv FILE          also write the results as CSV\n"
       "  --images DIR        write the read-back and reference images as PNGs, and error\n"
       "                      maps (largest channel error x 16: white = 1/16 or more)\n"
       "  --onscreen          map the window (default offscreen; X is needed either way)\n";
}

/// The numbers of a comma-separated list that are at least `minimum` (others warned about).
std::vector<double> ParseList(const std::string& s, const char* what, double minimum)
{
  std::vector<double> r;
  for (const std::string& item : voex::SplitList(s))
  {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end && !*end && v >= minimum)
    {
      r.push_back(v);
    }
    else
    {
      std::cerr << "warning: ignoring " << what << " '" << item << "'\n";
    }
  }
  return r;
}

/// A setting of vtkOpticalModelVolumeMapper timed beside the fixed-point mapper.
struct Variant
{
  const char* Option;      ///< its name in --variants
  const char* Description; ///< its name in the tables
  const char* ImageTag;    ///< its name in --images files
  bool RegularStepTable;
  int Quadrature;
};
constexpr Variant Variants[] = {
  { "exact", "RegularStepTable off", "opticalmodel", false, vtkOpticalModelVolumeMapper::MIDPOINT },
  { "default", "RegularStepTable (default)", "opticalmodel-table", true, vtkOpticalModelVolumeMapper::MIDPOINT },
  { "preintegrated", "Preintegrated", "opticalmodel-preintegrated", true,
    vtkOpticalModelVolumeMapper::PREINTEGRATED },
};

struct Result
{
  std::string Mapper;
  std::string Tf;
  int Size = 0;
  int Variant = -1; // index into Variants; -1 the fixed-point mapper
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
  if (!opt.CheckKnown({ "data", "distances", "tfs", "sizes", "frames", "warmup",
        "reference-fraction", "reference-rule", "no-reference-check", "threads", "error",
        "variants", "fp-lock", "no-simd", "csv", "images", "onscreen" }) ||
    !opt.Positional().empty())
  {
    Usage();
    return 2;
  }
  const std::string dataDir = opt.Get("data", voex::DefaultDataDirectory());
  const std::vector<double> distances = ParseList(opt.Get("distances", "1,0.5"), "sample distance", 1e-6);
  const std::vector<std::string> tfs = voex::SplitList(opt.Get("tfs", "faint,bone,iso"));
  const std::vector<double> sizes = ParseList(opt.Get("sizes", "512"), "image size", 16);
  const std::vector<double> threadCounts = ParseList(opt.Get("threads", "0"), "thread count", 0);
  const int frames = std::max(opt.GetInt("frames", 15), 10);
  const int warmup = std::max(opt.GetInt("warmup", 3), 1);
  const double fraction = opt.GetDouble("reference-fraction", 16);
  const double terminationError = opt.GetDouble("error", 1e-3);
  const std::string referenceRuleName = opt.Get("reference-rule", "analytic");
  const int referenceRule = referenceRuleName == "analytic" ? vtkOpticalModelVolumeMapper::ANALYTIC
    : referenceRuleName == "midpoint"                       ? vtkOpticalModelVolumeMapper::MIDPOINT
                                                            : -1;
  if (referenceRule < 0)
  {
    std::cerr << "error: unknown reference rule '" << referenceRuleName << "' (analytic, midpoint)\n";
    return 2;
  }
  std::vector<int> variants; // indices into Variants
  for (const std::string& name : voex::SplitList(opt.Get("variants", "exact,default,preintegrated")))
  {
    const auto v = std::find_if(std::begin(Variants), std::end(Variants),
      [&](const Variant& x) { return name == x.Option; });
    if (v == std::end(Variants))
    {
      std::cerr << "error: unknown variant '" << name << "'\n";
      return 2;
    }
    variants.push_back(static_cast<int>(v - std::begin(Variants)));
  }
  const bool fpLock = opt.Has("fp-lock");
  const std::string imagesDir = opt.Get("images", "");
  if (distances.empty() || tfs.empty() || sizes.empty() || threadCounts.empty() || variants.empty() ||
    !(fraction > 0))
  {
    Usage();
    return 2;
  }
  for (const std::string& tf : tfs)
  {
    if (!voex::MakeBenchmarkProperty(tf))
    {
      std::cerr << "error: unknown transfer function '" << tf << "' (faint, bone, iso)\n";
      return 2;
    }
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

  vtkNew<vtkRenderWindow> renWin;
  renWin->SetSize(static_cast<int>(sizes[0]), static_cast<int>(sizes[0]));
  renWin->SetMultiSamples(0);
  renWin->SetOffScreenRendering(opt.Has("onscreen") ? 0 : 1);
  renWin->SetDesiredUpdateRate(0.0001); // still renders: no interactive LOD anywhere
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0, 0, 0);
  renWin->AddRenderer(ren);

  vtkNew<vtkFixedPointVolumeRayCastMapper> fpMapper;
  fpMapper->SetInputData(volume);
  fpMapper->SetBlendModeToComposite();
  fpMapper->SetAutoAdjustSampleDistances(0);
  fpMapper->SetImageSampleDistance(1.0f);
  fpMapper->SetMinimumImageSampleDistance(1.0f);
  fpMapper->SetMaximumImageSampleDistance(1.0f);
  fpMapper->SetLockSampleDistanceToInputSpacing(fpLock ? 1 : 0);
  const int fpDefaultThreads = fpMapper->GetNumberOfThreads();

  // One volume per mapper: kind 0 the fixed-point mapper, kind 1 + k this mapper with
  // the setting variants[k]; they share the data and the property, only one is visible at
  // a time. Frames of the mappers alternate (ABC CBA ...), so load from other processes on
  // a shared machine falls on all alike; the per-view time ratio is reported too.
  const int kinds = 1 + static_cast<int>(variants.size());
  std::vector<vtkSmartPointer<vtkVolumeMapper>> mappers{ fpMapper.Get() };
  std::vector<vtkSmartPointer<vtkOpticalModelVolumeMapper>> ours{ nullptr };
  std::vector<vtkSmartPointer<vtkVolume>> actors;
  for (int v : variants)
  {
    vtkNew<vtkOpticalModelVolumeMapper> m;
    m->SetInputData(volume);
    m->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
    m->SetEarlyTerminationError(terminationError);
    m->SetUseSimd(!opt.Has("no-simd"));
    m->SetRegularStepTable(Variants[v].RegularStepTable);
    m->SetQuadrature(Variants[v].Quadrature);
    mappers.emplace_back(m.Get());
    ours.emplace_back(m.Get());
  }
  vtkSmartPointer<vtkVolumeProperty> property = voex::MakeBenchmarkProperty(tfs[0]);
  for (int k = 0; k < kinds; ++k)
  {
    vtkNew<vtkVolume> a;
    a->SetProperty(property);
    a->SetMapper(mappers[k]);
    a->SetVisibility(k == 1);
    ren->AddVolume(a);
    actors.emplace_back(a.Get());
  }
  vtkOpticalModelVolumeMapper* omMapper = ours[1]; // the first variant: settings common to all
  auto show = [&](int kind) {
    for (int k = 0; k < kinds; ++k)
    {
      actors[k]->SetVisibility(k == kind);
    }
  };
  auto variantOf = [&](int kind) { return kind == 0 ? -1 : variants[kind - 1]; };

  // The standard camera, with the clipping range the renderer itself picks; the reference
  // uses exactly this camera (the aspect is 1 at every size, so the view is the same).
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
  std::cout << "# VolumeOptics benchmark: CT head, emission + absorption\n\n"
            << "## Machine and build\n\n"
            << "- CPU: " << voex::CpuModel() << "; nproc " << nproc << "\n"
            << "- VTK " << voex::VtkVersion() << " (the VTK this program is linked "
            << "to; both mappers come from it)\n"
            << "- OpenGL renderer: " << voex::GLRendererName(renWin) << "\n"
            << "- vtkSMPTools backend " << vtkSMPTools::GetBackend() << ", "
            << vtkSMPTools::GetEstimatedNumberOfThreads() << " threads by default\n"
            << "- vtkFixedPointVolumeRayCastMapper: vtkMultiThreader, " << fpDefaultThreads
            << " threads by default\n\n"
            << "## Settings\n\n"
            << "- CT head 256x256x108 int16, spacing " << spacing[0] << " x " << spacing[1] << " x "
            << spacing[2] << " mm; trilinear, Shade off, ScalarOpacityUnitDistance "
            << voex::CTHeadOpacityUnitDistance() << " mm\n"
            << "- transfer functions: faint (the standard one: skin 0.08, bone up to 0.08), "
               "bone (skin 0.02, bone opaque up to 0.9 from 600 HU), iso (a 40 HU tent at "
               "500 HU up to 0.9, nothing else)\n"
            << "- vtkOpticalModelVolumeMapper: EarlyTerminationError " << terminationError
            << ", front-to-back, Traversal " << omMapper->GetTraversal()
            << " (0 = equidistant, the default), UseSimd "
            << (omMapper->GetUseSimd() ? "on" : "off") << " (AVX2 "
            << (vtkOpticalModelVolumeMapper::IsSimdAvailable() ? "available" : "not available")
            << " here); timed with";
  for (int v : variants)
  {
    std::cout << (v == variants.front() ? " " : ", ") << Variants[v].Description << " (Quadrature "
              << Variants[v].Quadrature << ")";
  }
  std::cout << " (Quadrature 1 = midpoint, the default; 4 = preintegrated)";
  std::cout << "\n"
            << "- vtkFixedPointVolumeRayCastMapper: AutoAdjustSampleDistances off, "
               "SampleDistance = InteractiveSampleDistance, ImageSampleDistance 1 (min = max "
               "= 1), LockSampleDistanceToInputSpacing "
            << (fpLock ? "on" : "off") << "\n"
            << "- " << warmup << " warm-up frames, then " << frames
            << " timed views (renWin->Render() + glFinish), the camera rocking 0.5 degree in "
               "azimuth between views, every mapper rendering every view in alternating order "
               "(one vtkVolume each, one visible); errors from the read-back at the standard camera\n";

  std::vector<Result> results;
  // per result of this mapper: the median over the views of fixed-point / this
  std::vector<double> pairRatios;
  for (const std::string& tf : tfs)
  {
    property = voex::MakeBenchmarkProperty(tf);
    for (vtkVolume* a : actors)
    {
      a->SetProperty(property);
    }
    for (double sizeValue : sizes)
    {
      const int size = static_cast<int>(sizeValue);
      renWin->SetSize(size, size);
      // The converged reference, at the renderer's own camera and clipping range.
      const int refThreads = static_cast<int>(*std::max_element(threadCounts.begin(), threadCounts.end()));
      auto renderReference = [&](double step, double& ms, long long& samples) {
        return voex::RenderReference(
          volume, property, refCamera, size, step, refThreads, false, ms, samples, referenceRule);
      };
      const double refStep = smallestSpacing / fraction;
      double refMs = 0;
      long long refSamples = 0;
      const voex::FloatImage reference = renderReference(refStep, refMs, refSamples);
      std::cout << "- reference (" << tf << ", " << size << "x" << size
                << "): vtkOpticalModelRayCaster, " << referenceRuleName << " rule, step " << refStep
                << " mm (1/" << fraction << " of the smallest spacing), EarlyTerminationError 0: " << Fmt("%.0f", refMs)
                << " ms, " << refSamples << " samples";
      const double black[3] = { 0, 0, 0 };
      const voex::ImageError floor = voex::CompareToReference(voex::ToneMap(reference, black), reference);
      std::cout << "; 8-bit rounding floor RMSE " << Fmt("%.5f", floor.Rmse);
      if (!opt.Has("no-reference-check"))
      {
        double ms = 0;
        long long samples = 0;
        const voex::FloatImage coarser = renderReference(2 * refStep, ms, samples);
        const voex::ImageError e = voex::CompareFloat(coarser, reference);
        std::cout << "; step x2 differs by RMSE " << Fmt("%.2e", e.Rmse) << ", max " << Fmt("%.2e", e.MaxAbs);
      }
      std::cout << "\n" << std::flush;
      const std::string tag = tf + "-" + std::to_string(size);
      if (!imagesDir.empty())
      {
        voex::WritePNG(voex::ToneMap(reference, black), imagesDir + "/benchmark-" + tag + "-reference.png");
      }

      for (double threadValue : threadCounts)
      {
        const int threads = static_cast<int>(threadValue);
        for (int k = 1; k < kinds; ++k)
        {
          ours[k]->SetNumberOfThreads(threads);
        }
        fpMapper->SetNumberOfThreads(threads > 0 ? threads : fpDefaultThreads);
        for (double d : distances)
        {
          for (int k = 1; k < kinds; ++k)
          {
            ours[k]->SetSampleDistance(d);
          }
          fpMapper->SetSampleDistance(static_cast<float>(d));
          fpMapper->SetInteractiveSampleDistance(static_cast<float>(d));
          std::vector<Result> r(kinds);
          for (int kind = 0; kind < kinds; ++kind)
          {
            const int v = variantOf(kind);
            r[kind].Variant = v;
            r[kind].Tf = tf;
            r[kind].Size = size;
            r[kind].SampleDistance = d;
            r[kind].Mapper = v < 0 ? "vtkFixedPointVolumeRayCastMapper"
              : std::string("vtkOpticalModelVolumeMapper") + (omMapper->GetUseSimd() ? "" : " (UseSimd off)") +
                ", " + Variants[v].Description;
            r[kind].Threads = v >= 0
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
              std::snprintf(name, sizeof name, "/benchmark-%s-%s-%gmm", tag.c_str(),
                kind == 0 ? "fixedpoint" : Variants[variantOf(kind)].ImageTag, d);
              voex::WritePNG(shot, imagesDir + name + ".png");
              voex::WritePNG(voex::ErrorMap(shot, reference, 16.0), imagesDir + name + "-error.png");
            }
          }

          // Speed: a new view every frame (the camera rocks by 0.5 degree), both mappers at
          // each view, in alternating order.
          std::vector<std::vector<double>> wall(kinds), cpu(kinds), own(kinds), ratios(kinds);
          camera->DeepCopy(refCamera);
          for (int i = 0; i < frames; ++i)
          {
            camera->Azimuth(i % 2 == 0 ? 0.5 : -0.5);
            ren->ResetCameraClippingRange();
            std::vector<double> frameMs(kinds, 0.0);
            for (int j = 0; j < kinds; ++j)
            {
              const int kind = (i % 2 == 0) ? j : kinds - 1 - j;
              show(kind);
              const voex::FrameTime f = voex::TimedFrame(renWin, mappers[kind]);
              frameMs[kind] = f.WallMs;
              wall[kind].push_back(f.WallMs);
              cpu[kind].push_back(f.CpuMs);
              own[kind].push_back(f.MapperMs);
              if (ours[kind])
              {
                r[kind].Samples = static_cast<long long>(ours[kind]->GetLastNumberOfSamples());
              }
            }
            for (int k = 1; k < kinds; ++k)
            {
              ratios[k].push_back(frameMs[0] / frameMs[k]);
            }
          }
          for (int kind = 0; kind < kinds; ++kind)
          {
            r[kind].MedianMs = voex::Median(wall[kind]);
            r[kind].MinMs = *std::min_element(wall[kind].begin(), wall[kind].end());
            r[kind].MaxMs = *std::max_element(wall[kind].begin(), wall[kind].end());
            r[kind].CpuMs = voex::Median(cpu[kind]);
            r[kind].MapperMs = voex::Median(own[kind]);
            results.push_back(r[kind]);
            pairRatios.push_back(kind == 0 ? 0.0 : voex::Median(ratios[kind]));
          }
          camera->DeepCopy(refCamera);
          std::cout << "  measured " << tag << " threads " << r[1].Threads << " / " << r[0].Threads
                    << ", " << d << " mm: fixed point " << Fmt("%.1f", r[0].MedianMs) << " ms";
          for (int k = 1; k < kinds; ++k)
          {
            std::cout << "; " << Variants[r[k].Variant].Description << " " << Fmt("%.1f", r[k].MedianMs) << " ms";
          }
          std::cout << "\n" << std::flush;
        }
      }
    }
  }
  show(0);
  const std::string loadAfter = voex::LoadAverage();

  std::cout << "\n## Results\n\n"
            << "| TF | size | mapper | sample distance (mm) | threads | ms/frame (median) | min..max ms | "
               "CPU ms/frame | mapper's own ms | samples | ns/sample | RMSE | max abs error | "
               "> 2/255 |\n"
            << "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Result& r : results)
  {
    std::cout << "| " << r.Tf << " | " << r.Size << " | " << r.Mapper << " | " << r.SampleDistance
              << " | " << r.Threads << " | " << Fmt("%.1f", r.MedianMs) << " | "
              << Fmt("%.1f", r.MinMs) << ".." << Fmt("%.1f", r.MaxMs) << " | "
              << Fmt("%.1f", r.CpuMs) << " | " << Fmt("%.1f", r.MapperMs) << " | "
              << (r.Samples >= 0 ? std::to_string(r.Samples) : "n/a") << " | "
              << (r.Samples > 0 ? Fmt("%.2f", r.MedianMs * 1e6 / r.Samples) : "n/a") << " | "
              << Fmt("%.5f", r.Error.Rmse) << " | " << Fmt("%.4f", r.Error.MaxAbs) << " | "
              << Fmt("%.2f%%", 100 * r.Error.FractionAbove2) << " |\n";
  }

  std::cout << "\nms/frame: wall time of renWin->Render() + glFinish; CPU ms: CPU time of the "
               "whole process (all threads, llvmpipe's included) in that frame; ns/sample: wall "
               "ms / ray segments.\n"
            << "Load average " << loadBefore << " before, " << loadAfter << " after.\n"
            << "\n### Same sample distance\n\n"
            << "| TF | size | threads | sample distance (mm) | this mapper | time ratio fixed-point / "
               "this (of medians) | median of per-view ratios | CPU time ratio | RMSE ratio "
               "fixed-point / this | 2x faster and lower error? |\n"
            << "|---|---:|---:|---:|---|---:|---:|---:|---:|---|\n";
  // Worst case over the TFs, per (size, threads, distance): the smallest time ratio.
  std::map<std::string, std::pair<double, std::string>> worst;
  std::map<std::string, bool> worstError; // whether every TF there had lower error
  // results: per setting this mapper, the fixed-point one, this mapper with the table.
  auto variant = [](const Result& om) { return Variants[om.Variant].Description; };
  for (std::size_t i = 0; i < results.size(); ++i)
  {
    if (results[i].Variant < 0)
    {
      continue;
    }
    const Result& om = results[i];
    const Result& fp = results[i / kinds * kinds]; // the fixed-point result of this setting
    const double speedup = fp.MedianMs / om.MedianMs;
    const double errRatio = fp.Error.Rmse / om.Error.Rmse;
    const bool holds = speedup >= 2.0 && om.Error.Rmse < fp.Error.Rmse;
    std::cout << "| " << om.Tf << " | " << om.Size << " | " << om.Threads << " | "
              << om.SampleDistance << " | " << variant(om) << " | " << Fmt("%.2f", speedup) << " | "
              << Fmt("%.2f", pairRatios[i]) << " | " << Fmt("%.2f", fp.CpuMs / om.CpuMs)
              << " | " << Fmt("%.2f", errRatio) << " | " << (holds ? "yes" : "no")
              << (speedup < 2.0 ? " (speed)" : "") << (om.Error.Rmse >= fp.Error.Rmse ? " (error)" : "")
              << " |\n";
    char key[128];
    std::snprintf(key, sizeof key, "| %s | %d | %d | %g |", variant(om), om.Size, om.Threads, om.SampleDistance);
    auto w = worst.find(key);
    if (w == worst.end() || speedup < w->second.first)
    {
      worst[key] = { speedup, om.Tf };
    }
    worstError[key] = (worstError.count(key) ? worstError[key] : true) && om.Error.Rmse < fp.Error.Rmse;
  }
  std::cout << "\n### Worst case over the transfer functions\n\n"
            << "| this mapper | size | threads | sample distance (mm) | worst time ratio fixed-point / "
               "this | its TF | lower error at every TF? |\n"
            << "|---|---:|---:|---:|---:|---|---|\n";
  for (const auto& w : worst)
  {
    std::cout << w.first << " " << Fmt("%.2f", w.second.first) << " | " << w.second.second << " | "
              << (worstError[w.first] ? "yes" : "no") << " |\n";
  }
  // The fastest run of this mapper (setting `v`, or any setting for v < 0) with the TF,
  // size and thread count of the fixed-point run `fp`, at its distance only (sameDistance)
  // or any measured one, whose RMSE is below (at most, for equal error) the fixed-point one's.
  auto fastest = [&](const Result& fp, int v, int threads, bool sameDistance, bool strictlyLower) {
    const Result* best = nullptr;
    for (const Result& om : results)
    {
      const bool accurate = strictlyLower ? om.Error.Rmse < fp.Error.Rmse : om.Error.Rmse <= fp.Error.Rmse;
      if (om.Variant >= 0 && (v < 0 || om.Variant == v) && om.Tf == fp.Tf && om.Size == fp.Size &&
        om.Threads == threads && (!sameDistance || om.SampleDistance == fp.SampleDistance) && accurate &&
        (!best || om.MedianMs < best->MedianMs))
      {
        best = &om;
      }
    }
    return best;
  };
  // The user's choice per scene: at each TF the fastest setting with lower error at the
  // same distance; the worst TF of those.
  std::cout << "\n### Worst case over the transfer functions, each TF with its fastest setting of "
               "lower error at the same distance\n\n"
            << "| size | threads | sample distance (mm) | worst time ratio fixed-point / this | its TF | "
               "setting per TF |\n"
            << "|---:|---:|---:|---:|---|---|\n";
  std::map<std::string, std::pair<double, std::string>> worstChoice;
  std::map<std::string, std::string> choices;
  for (std::size_t i = 0; i < results.size(); i += kinds)
  {
    const Result& fp = results[i];
    const Result* best = fastest(fp, -1, results[i + 1].Threads, true, true);
    char key[128];
    std::snprintf(key, sizeof key, "| %d | %d | %g |", fp.Size, results[i + 1].Threads, fp.SampleDistance);
    const double speedup = best ? fp.MedianMs / best->MedianMs : 0.0;
    auto w = worstChoice.find(key);
    if (w == worstChoice.end() || speedup < w->second.first)
    {
      worstChoice[key] = { speedup, fp.Tf };
    }
    choices[key] += (choices[key].empty() ? "" : ", ") + fp.Tf + ": " +
      (best ? std::string(variant(*best)) + " " + Fmt("%.2f", speedup) : std::string("none of lower error"));
  }
  for (const auto& w : worstChoice)
  {
    std::cout << w.first << " " << Fmt("%.2f", w.second.first) << " | " << w.second.second << " | "
              << choices[w.first] << " |\n";
  }
  // At equal error: for each fixed-point result, the fastest run of this mapper (per
  // setting, and of any setting) whose RMSE is at most the fixed-point one's.
  std::cout << "\n### At equal error (this mapper at the fastest measured distance whose RMSE is "
               "at most the fixed-point mapper's)\n\n"
            << "| TF | size | threads | this mapper | fixed-point distance (mm) | fixed-point ms / "
               "RMSE | this mapper's distance | its ms / RMSE | time ratio |\n"
            << "|---|---:|---:|---|---:|---:|---:|---:|---:|\n";
  for (std::size_t i = 0; i < results.size(); i += kinds)
  {
    const Result& fp = results[i];
    const int threads = results[i + 1].Threads; // this mapper's count in the fixed-point run's set
    for (int k = 0; k < kinds; ++k)
    {
      // k = 0: any setting; k > 0: the setting of result i + k.
      const int v = k == 0 ? -1 : results[i + k].Variant;
      const Result* best = fastest(fp, v, threads, false, false);
      std::cout << "| " << fp.Tf << " | " << fp.Size << " | " << fp.Threads << " | "
                << (v < 0 ? "any setting" : Variants[v].Description) << " | " << fp.SampleDistance
                << " | " << Fmt("%.1f", fp.MedianMs) << " / " << Fmt("%.5f", fp.Error.Rmse) << " | ";
      if (best)
      {
        std::cout << best->SampleDistance << (v < 0 ? std::string(", ") + variant(*best) : std::string())
                  << " | " << Fmt("%.1f", best->MedianMs) << " / " << Fmt("%.5f", best->Error.Rmse) << " | "
                  << Fmt("%.2f", fp.MedianMs / best->MedianMs) << " |\n";
      }
      else
      {
        std::cout << "none measured | | |\n";
      }
    }
  }

  const std::string csv = opt.Get("csv", "");
  if (!csv.empty())
  {
    std::ofstream out(csv);
    out << "tf,size,mapper,sample_distance_mm,threads,median_ms,min_ms,max_ms,cpu_ms,mapper_ms,"
           "samples,ns_per_sample,rmse,max_abs_error,fraction_above_2_255,vtk_version,cpu,nproc\n";
    for (const Result& r : results)
    {
      out << r.Tf << "," << r.Size << "," << r.Mapper << "," << r.SampleDistance << ","
          << r.Threads << "," << r.MedianMs << "," << r.MinMs << "," << r.MaxMs << "," << r.CpuMs
          << "," << r.MapperMs << "," << (r.Samples >= 0 ? std::to_string(r.Samples) : "") << ","
          << (r.Samples > 0 ? std::to_string(r.MedianMs * 1e6 / r.Samples) : "") << ","
          << r.Error.Rmse << "," << r.Error.MaxAbs << "," << r.Error.FractionAbove2 << ",\""
          << voex::VtkVersion() << "\",\"" << voex::CpuModel() << "\"," << nproc << "\n";
    }
    if (!out)
    {
      std::cerr << "error: could not write " << csv << "\n";
      return 1;
    }
  }
  return 0;
}
