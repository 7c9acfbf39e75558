// volumeoptics-kernel-speed: samples per second inside the integrator, without a window.
//
// vtkOpticalModelRayCaster renders the CT head (emission + absorption, trilinear, the
// standard camera, front to back) with the benchmark's transfer functions; the volume is
// built once, then each timed frame is a new view (the camera rocks by half a degree) and
// costs only the kernel's Render(). Reported: the median wall time, the samples (ray
// segments) integrated, and samples per second per core, for each thread count and for
// the AVX2 and the portable paths (the same image either way). Per core is samples per
// second of process CPU time: on a machine shared with other work the wall time counts
// the time other processes held the cores, the CPU time does not (it still counts the
// cache and memory bandwidth they take).
//
// --rgba measures pre-classified voxels instead: the CT head through Levoy's pipeline
// (vtkLevoyClassifier's skin and bone contours, vtkLevoyShader's Phong colours: RGBA with
// IndependentComponents off), one thread, the paths alternating frame by frame (A/B).
#include "BenchmarkCommon.h"
#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkImageData.h"
#include "vtkLevoyClassifier.h"
#include "vtkLevoyShader.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolumeProperty.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
/// The ray caster this program measures: the CT head through `property`, emission +
/// absorption, EarlyTerminationError 1e-3, size x size.
vtkSmartPointer<vtkOpticalModelRayCaster> MeasuredCaster(
  vtkImageData* volume, vtkVolumeProperty* property, vtkCamera* camera, int size)
{
  auto caster = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  caster->SetInputData(volume);
  caster->SetVolumeProperty(property);
  caster->SetCamera(camera);
  caster->SetOutputSize(size, size);
  caster->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  caster->SetEarlyTerminationError(1e-3);
  return caster;
}

/// The benchmark's transfer function `tf` and the standard view of the CT head; false (and
/// a message) for an unknown TF.
bool MeasuredView(const std::string& tf, vtkImageData* volume, vtkSmartPointer<vtkVolumeProperty>& property,
  vtkCamera* camera)
{
  property = voex::MakeBenchmarkProperty(tf);
  if (!property)
  {
    std::cerr << "error: unknown transfer function '" << tf << "'\n";
    return false;
  }
  voex::SetupCTHeadCamera(camera, volume);
  return true;
}

/// The regular-step fast path's error (RenderSettings::RegularStepTable): on the standard
/// view, float images of the exact path (the default) and of the fast path at each
/// distance, against each other and against the converged reference (no termination,
/// 1/16 of the smallest spacing). Returns the exit code.
int RegularStepErrors(vtkImageData* volume, int size, const std::vector<std::string>& tfs,
  const std::vector<double>& distances)
{
  double spacing[3];
  volume->GetSpacing(spacing);
  const double refStep = std::min({ spacing[0], spacing[1], spacing[2] }) / 16;
  std::cout << "# Regular-step fast path: error on the CT head, " << size << "x" << size
            << ", emission + absorption, EarlyTerminationError 1e-3 (reference: step " << refStep
            << " mm, no termination)\n\n"
            << "| TF | distance (mm) | fast vs exact: RMSE | max | exact vs reference: RMSE | max | "
               "fast vs reference: RMSE | max |\n"
            << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& tf : tfs)
  {
    vtkSmartPointer<vtkVolumeProperty> property;
    vtkNew<vtkCamera> camera;
    if (!MeasuredView(tf, volume, property, camera))
    {
      return 2;
    }
    double ms = 0;
    long long samples = 0;
    const voex::FloatImage reference =
      voex::RenderReference(volume, property, camera, size, refStep, 0, true, ms, samples);
    vtkSmartPointer<vtkOpticalModelRayCaster> caster = MeasuredCaster(volume, property, camera, size);
    for (double d : distances)
    {
      caster->SetSampleDistance(d);
      voex::FloatImage image[2];
      for (int fast = 0; fast < 2; ++fast)
      {
        caster->SetRegularStepTable(fast == 1);
        caster->Update();
        image[fast] = voex::FromRayCasterOutput(caster->GetOutput());
      }
      const voex::ImageError between = voex::CompareFloat(image[1], image[0]);
      const voex::ImageError exact = voex::CompareFloat(image[0], reference);
      const voex::ImageError fast = voex::CompareFloat(image[1], reference);
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %g | %.3g | %.3g | %.5f | %.4f | %.5f | %.4f |\n", tf.c_str(), d,
        between.Rmse, between.MaxAbs, exact.Rmse, exact.MaxAbs, fast.Rmse, fast.MaxAbs);
      std::cout << line << std::flush;
    }
  }
  return 0;
}

/// A quadrature by its name in --quadratures (vtkOpticalModelVolumeMapper::Quadratures),
/// -1 for an unknown one.
int QuadratureNamed(const std::string& name)
{
  const char* names[] = { "riemann", "midpoint", "trapezoid", "analytic", "preintegrated" };
  for (int q = 0; q < 5; ++q)
  {
    if (name == names[q])
    {
      return q;
    }
  }
  std::cerr << "error: unknown quadrature '" << name << "'\n";
  return -1;
}

/// The quadratures' image error (--rule-errors): on the standard view, each rule at each
/// distance (AVX2 where it has a path, RegularStepTable as the mapper's default) against
/// a reference by the analytic rule at `refStep`, no termination; the reference's own
/// convergence is shown by the same rule at twice that step. Returns the exit code.
int RuleErrors(vtkImageData* volume, int size, const std::vector<std::string>& tfs,
  const std::vector<double>& distances, const std::vector<std::string>& rules, double refStep)
{
  std::cout << "# Quadratures: error on the CT head, " << size << "x" << size
            << ", emission + absorption, EarlyTerminationError 1e-3 (reference: ANALYTIC at step "
            << refStep << " mm, no termination)\n\n";
  for (const std::string& tf : tfs)
  {
    vtkSmartPointer<vtkVolumeProperty> property;
    vtkNew<vtkCamera> camera;
    if (!MeasuredView(tf, volume, property, camera))
    {
      return 2;
    }
    vtkSmartPointer<vtkOpticalModelRayCaster> caster = MeasuredCaster(volume, property, camera, size);
    auto render = [&](int rule, double step, double error, bool table) {
      caster->SetQuadrature(rule);
      caster->SetSampleDistance(step);
      caster->SetEarlyTerminationError(error);
      caster->SetRegularStepTable(table);
      caster->Update();
      return voex::FromRayCasterOutput(caster->GetOutput());
    };
    const int analytic = vtkOpticalModelVolumeMapper::ANALYTIC;
    const voex::FloatImage reference = render(analytic, refStep, 0.0, false);
    const voex::ImageError converged = voex::CompareFloat(render(analytic, 2 * refStep, 0.0, false), reference);
    std::cout << "TF " << tf << ": reference at step " << 2 * refStep << " against it: RMSE "
              << converged.Rmse << ", max " << converged.MaxAbs << "\n\n"
              << "| TF | distance (mm) | rule | RMSE | max |\n|---|---:|---|---:|---:|\n";
    for (double d : distances)
    {
      for (const std::string& name : rules)
      {
        const int rule = QuadratureNamed(name);
        if (rule < 0)
        {
          return 2;
        }
        const voex::ImageError e = voex::CompareFloat(render(rule, d, 1e-3, true), reference);
        char line[256];
        std::snprintf(line, sizeof line, "| %s | %g | %s | %.5f | %.4f |\n", tf.c_str(), d, name.c_str(),
          e.Rmse, e.MaxAbs);
        std::cout << line << std::flush;
      }
    }
    std::cout << "\n";
  }
  return 0;
}

/// The CT head pre-classified by Levoy's pipeline (the skin and bone contours of
/// Examples/Comparison, vtkLevoyShader's default Phong terms under a headlight along the
/// standard view), and its property (dependent components: the RGBA as it is, opacity per
/// the CT head's unit distance).
vtkSmartPointer<vtkImageData> LevoyRgba(vtkImageData* volume, vtkCamera* camera, vtkSmartPointer<vtkVolumeProperty>& property)
{
  vtkNew<vtkLevoyClassifier> classifier;
  classifier->SetInputData(volume);
  classifier->AddIsoValue(-500, 0.35, 1.5); // skin (HU, opacity, thickness in mm)
  classifier->AddIsoValue(500, 0.95, 1.0);  // bone
  vtkNew<vtkColorTransferFunction> colour; // skin to bone
  colour->AddRGBPoint(-1024, 0.8, 0.5, 0.4);
  colour->AddRGBPoint(3000, 1.0, 1.0, 0.9);
  vtkNew<vtkLevoyShader> shader;
  shader->SetInputConnection(classifier->GetOutputPort());
  shader->SetColorTransferFunction(colour);
  shader->SetCamera(camera);
  shader->Update();
  auto rgba = vtkSmartPointer<vtkImageData>::New();
  rgba->ShallowCopy(shader->GetOutput());
  property = vtkSmartPointer<vtkVolumeProperty>::New();
  vtkNew<vtkColorTransferFunction> white;
  white->AddRGBPoint(0, 1, 1, 1);
  vtkNew<vtkPiecewiseFunction> identity;
  identity->AddPoint(0, 0);
  identity->AddPoint(1, 1);
  property->SetColor(white);
  property->SetScalarOpacity(identity);
  property->SetScalarOpacityUnitDistance(voex::CTHeadOpacityUnitDistance());
  property->SetInterpolationTypeToLinear();
  property->IndependentComponentsOff();
  return rgba;
}

/// --rgba: the pre-classified CT head, one thread, the paths alternating frame by frame.
int RgbaTiming(vtkImageData* volume, int size, int frames, const std::vector<double>& distances,
  const std::vector<std::string>& paths)
{
  vtkNew<vtkCamera> camera;
  voex::SetupCTHeadCamera(camera, volume);
  vtkSmartPointer<vtkVolumeProperty> property;
  vtkSmartPointer<vtkImageData> rgba = LevoyRgba(volume, camera, property);
  std::cout << "# Kernel speed, pre-classified RGBA: CT head through vtkLevoyClassifier + vtkLevoyShader, "
            << size << "x" << size << ", emission + absorption, trilinear, EarlyTerminationError 1e-3, 1 thread\n\n"
            << "- CPU: " << voex::CpuModel() << "; AVX2 "
            << (vtkOpticalModelVolumeMapper::IsSimdAvailable() ? "yes" : "no") << "; load average "
            << voex::LoadAverage() << " before\n- paths alternate frame by frame; medians of " << frames
            << " frames each\n\n"
            << "| distance (mm) | path | wall ms/frame | CPU ms/frame | samples | M samples/s (CPU time) | "
               "CPU time vs the first path | image vs the first path: RMSE | max |\n"
               "|---:|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (double d : distances)
  {
    std::vector<vtkSmartPointer<vtkOpticalModelRayCaster>> casters;
    for (const std::string& path : paths)
    {
      auto caster = MeasuredCaster(rgba, property, camera, size);
      caster->SetSampleDistance(d);
      caster->SetNumberOfThreads(1);
      caster->SetUseSimd(path.rfind("simd", 0) == 0);
      caster->SetRegularStepTable(path.size() > 6 && path.compare(path.size() - 6, 6, "-table") == 0);
      caster->Update(); // warm-up (and the volume build)
      casters.push_back(caster);
    }
    std::vector<std::vector<double>> ms(paths.size()), cpuMs(paths.size());
    std::vector<long long> samples(paths.size());
    for (int i = 0; i < frames; ++i)
    {
      camera->Azimuth(i % 2 == 0 ? 0.5 : -0.5);
      for (std::size_t k = 0; k < paths.size(); ++k)
      {
        casters[k]->Modified();
        const double c0 = voex::CpuMs();
        const double t0 = voex::NowMs();
        casters[k]->Update();
        ms[k].push_back(voex::NowMs() - t0);
        cpuMs[k].push_back(voex::CpuMs() - c0);
        samples[k] = static_cast<long long>(casters[k]->GetLastNumberOfSamples());
      }
    }
    const double first = voex::Median(cpuMs[0]);
    const voex::FloatImage firstImage = voex::FromRayCasterOutput(casters[0]->GetOutput()); // the last view
    for (std::size_t k = 0; k < paths.size(); ++k)
    {
      const double cpu = voex::Median(cpuMs[k]);
      const voex::ImageError e = voex::CompareFloat(voex::FromRayCasterOutput(casters[k]->GetOutput()), firstImage);
      char line[320];
      std::snprintf(line, sizeof line, "| %g | %s | %.1f | %.1f | %lld | %.1f | %.2fx | %.2g | %.2g |\n", d,
        paths[k].c_str(), voex::Median(ms[k]), cpu, samples[k], samples[k] / (cpu * 1e-3) / 1e6, first / cpu, e.Rmse,
        e.MaxAbs);
      std::cout << line << std::flush;
    }
  }
  std::cout << "\nLoad average " << voex::LoadAverage() << " after.\n";
  return 0;
}

void Usage()
{
  std::cout << "usage: volumeoptics-kernel-speed [options]\n"
               "  --data DIR        directory holding the CT head (default as the benchmark)\n"
               "  --tfs LIST        faint, bone, iso (default all three)\n"
               "  --distances LIST  sample distances in mm (default 0.125,1)\n"
               "  --size N          image size in pixels (default 512)\n"
               "  --threads LIST    thread counts (default 1,2)\n"
               "  --frames N        timed frames per setting (default 7)\n"
               "  --paths LIST      simd, portable, simd-table, portable-table (default simd,portable;\n"
               "                    -table: RegularStepTable on, the regular-step fast path and the\n"
               "                    mapper's default; without: the exact path)\n"
               "  --quadratures LIST riemann, midpoint, trapezoid, analytic, preintegrated\n"
               "                    (default midpoint): each timed with each path\n"
               "  --rule-errors     instead of timing: each of --quadratures' image error on the\n"
               "                    standard view against ANALYTIC at --reference-step (default\n"
               "                    1/16 of the smallest spacing), and that reference's own\n"
               "                    convergence (the same at twice its step)\n"
               "  --reference-step MM\n"
               "  --errors          instead of timing: the regular-step fast path's error on the\n"
               "                    standard view against the exact path and against the\n"
               "                    converged reference (step 1/16 of the smallest spacing)\n"
               "  --rgba            instead: the CT head pre-classified by Levoy's pipeline (RGBA),\n"
               "                    one thread, the paths alternating frame by frame (default paths\n"
               "                    portable,simd-table: the exact double path against the AVX2\n"
               "                    packets with the float correction)\n";
}
}

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "help", "errors", "rule-errors", "rgba" });
  if (opt.Has("help"))
  {
    Usage();
    return 0;
  }
  if (!opt.CheckKnown({ "data", "tfs", "distances", "size", "threads", "frames", "paths", "errors",
        "quadratures", "rule-errors", "reference-step", "rgba" }) ||
    !opt.Positional().empty())
  {
    Usage();
    return 2;
  }
  vtkSmartPointer<vtkImageData> volume = voex::ReadCTHead(opt.Get("data", voex::DefaultDataDirectory()));
  if (!volume)
  {
    return 1;
  }
  const int size = std::max(opt.GetInt("size", 512), 16);
  const int frames = std::max(opt.GetInt("frames", 7), 1);
  std::vector<int> threadCounts;
  for (const std::string& t : voex::SplitList(opt.Get("threads", "1,2")))
  {
    threadCounts.push_back(std::max(std::atoi(t.c_str()), 1));
  }
  std::vector<double> distances;
  for (const std::string& d : voex::SplitList(opt.Get("distances", "0.125,1")))
  {
    const double v = std::atof(d.c_str());
    if (v > 0)
    {
      distances.push_back(v);
    }
  }
  if (opt.Has("rgba"))
  {
    return RgbaTiming(volume, size, frames, distances, voex::SplitList(opt.Get("paths", "portable,simd-table")));
  }
  const std::vector<std::string> paths = voex::SplitList(opt.Get("paths", "simd,portable"));
  const std::vector<std::string> rules = voex::SplitList(opt.Get("quadratures", "midpoint"));
  const bool ruleColumn = opt.Has("quadratures"); // the rule named after the path
  if (opt.Has("rule-errors"))
  {
    double spacing[3];
    volume->GetSpacing(spacing);
    const double refStep = std::atof(opt.Get("reference-step", "0").c_str());
    return RuleErrors(volume, size, voex::SplitList(opt.Get("tfs", "faint,bone,iso")), distances, rules,
      refStep > 0 ? refStep : std::min({ spacing[0], spacing[1], spacing[2] }) / 16);
  }
  if (opt.Has("errors"))
  {
    return RegularStepErrors(volume, size, voex::SplitList(opt.Get("tfs", "faint,bone,iso")), distances);
  }

  std::cout << "# Kernel speed: CT head, " << size << "x" << size
            << ", emission + absorption, trilinear, EarlyTerminationError 1e-3\n\n"
            << "- CPU: " << voex::CpuModel() << "; nproc " << voex::LogicalCpuCount()
            << "; AVX2 " << (vtkOpticalModelVolumeMapper::IsSimdAvailable() ? "yes" : "no")
            << "; load average " << voex::LoadAverage() << " before\n\n"
            << "| TF | distance (mm) | path | threads | wall ms/frame (median) | CPU ms/frame "
               "(median) | samples | M samples/s per core (CPU time) | wall speed-up over 1 "
               "thread |\n"
            << "|---|---:|---|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& tf : voex::SplitList(opt.Get("tfs", "faint,bone,iso")))
  {
    vtkSmartPointer<vtkVolumeProperty> property;
    vtkNew<vtkCamera> camera;
    if (!MeasuredView(tf, volume, property, camera))
    {
      return 2;
    }
    vtkSmartPointer<vtkOpticalModelRayCaster> caster = MeasuredCaster(volume, property, camera, size);
    for (double d : distances)
    {
      caster->SetSampleDistance(d);
      for (std::size_t k = 0; k < paths.size() * rules.size(); ++k)
      {
        const std::string& name = rules[k / paths.size()];
        const int rule = QuadratureNamed(name);
        if (rule < 0)
        {
          return 2;
        }
        caster->SetQuadrature(rule);
        const std::string& path = paths[k % paths.size()];
        const std::string label = ruleColumn ? path + " " + name : path;
        caster->SetUseSimd(path.rfind("simd", 0) == 0);
        caster->SetRegularStepTable(path.size() > 6 && path.compare(path.size() - 6, 6, "-table") == 0);
        double oneThread = 0;
        for (int threads : threadCounts)
        {
          caster->SetNumberOfThreads(threads);
          caster->Update(); // warm-up (and the volume build, once)
          std::vector<double> ms, cpuMs;
          long long samples = 0;
          for (int i = 0; i < frames; ++i)
          {
            camera->Azimuth(i % 2 == 0 ? 0.5 : -0.5);
            caster->Modified();
            const double c0 = voex::CpuMs();
            const double t0 = voex::NowMs();
            caster->Update();
            ms.push_back(voex::NowMs() - t0);
            cpuMs.push_back(voex::CpuMs() - c0);
            samples = static_cast<long long>(caster->GetLastNumberOfSamples());
          }
          const double median = voex::Median(ms), cpu = voex::Median(cpuMs);
          const double perCore = samples / (cpu * 1e-3) / 1e6;
          if (threads == threadCounts.front())
          {
            oneThread = median * threads;
          }
          char line[256];
          std::snprintf(line, sizeof line, "| %s | %g | %s | %d | %.1f | %.1f | %lld | %.1f | %.2f |\n",
            tf.c_str(), d, label.c_str(), threads, median, cpu, samples, perCore, oneThread / median);
          std::cout << line << std::flush;
        }
      }
    }
  }
  std::cout << "\nLoad average " << voex::LoadAverage() << " after.\n";
  return 0;
}
