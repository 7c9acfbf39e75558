// volumeoptics-accuracy-study: what accuracy costs in time (issue 4).
//
// Three scenes -- an analytic one (exact line integrals computed in StudyScenes.cxx), the
// CT head and the MRI head (converged references from vtkOpticalModelRayCaster) -- each
// rendered in one run by:
//   * vtkOpticalModelRayCaster (float output, no window) over a sweep of step size x
//     interpolation x traversal x quadrature x early-termination error (+ jitter);
//   * in one render window, read back in 8 bits: vtkOpticalModelVolumeMapper,
//     vtkFixedPointVolumeRayCastMapper and vtkGPUVolumeRayCastMapper (Mesa llvmpipe under
//     Xvfb) at several sample distances, same camera, same property.
// For each configuration: RMSE and max abs error of linear RGB over black in [0, 1]
// against the reference, and the median wall time of a frame over repeated rounds (all
// configurations once per round, so load from other processes falls on all alike).
// Output: a CSV (one row per configuration), a log-log plot of error against time per
// scene with the Pareto fronts marked (VTK charts), reference images, error maps, and a
// markdown summary (tables of budgets, targets and knobs) -- see docs/accuracy.md.
//
// Run under xvfb-run -a -s "-screen 0 1024x768x24 -noreset" without a display.
#include "CTHeadScene.h"
#include "StudyPlot.h"
#include "ScatteringStudy.h"
#include "StudyScenes.h"

#include "vtkCamera.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkGPUVolumeRayCastMapper.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkVersionMacros.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace
{
using vtkOM = vtkOpticalModelVolumeMapper;

void Usage()
{
  std::cout
    << "usage: volumeoptics-accuracy-study [options]\n"
       "  --short             reduced sweep, 128x128, reference at 1/16 voxel, no analytic rule\n"
       "                      (about 2 min at load 4; the README's main job runs it)\n"
       "  --data DIR          directory holding ct-head/ and mri-head/ (default\n"
       "                      $VOLUMEOPTICS_DATA_DIR or <repo>/data; scripts/fetch-data.sh)\n"
       "  --out DIR           output directory (default <repo>/output/accuracy)\n"
       "  --scenes LIST       comma separated from analytic,ct,mri (default all three)\n"
       "  --parts LIST        comma separated from ea (the emission + absorption sweep), auto\n"
       "                      (AUTO at several target errors, VTK's mappers at their defaults)\n"
       "                      and scattering (CT head and storm cloud; ScatteringStudy.cxx);\n"
       "                      default all three\n"
       "  --auto-targets LIST AUTO's target errors (default 0.1,0.03,0.01,0.003,0.001,3e-4,1e-4;\n"
       "                      --short 0.1,0.01)\n"
       "  --no-caster         the sweep's render-window half only (ours and VTK's mappers in the\n"
       "                      window: the target's comparisons; for a second VTK build)\n"
       "  --scattering-repeats N  timed frames per scattering configuration (default 3)\n"
       "  --size N            image size in pixels (default 256, --short 128)\n"
       "  --repeats N         timed rounds, >= 3 (default 5); one untimed round first\n"
       "  --reference-fraction F  reference step = smallest spacing / F (default 32, --short 16)\n"
       "  --threads N         threads of vtkOpticalModel* (default 0: all cores)\n"
       "  --no-window         skip the render-window part (VTK's mappers and ours in a window)\n"
       "  --switch-frames N   untimed window frames after each switch of mapper/setting (default 0)\n"
       "  --min-cores C       measure a ray-caster frame again (up to 3 times) if the process kept\n"
       "                      fewer than C cores busy in it (default 0.75 x threads): other load\n"
       "  --min-window-cores C  the same for window frames (default 0.6 x threads; GL and\n"
       "                      texture work is partly serial)\n"
       "  --help\n";
}

std::string Fmt(const char* format, double v)
{
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

/// 0.25 -> "1/4", 2 -> "2".
std::string StepName(double voxels)
{
  if (voxels <= 0)
  {
    return "-";
  }
  if (voxels >= 1)
  {
    return Fmt("%g", voxels);
  }
  return "1/" + Fmt("%g", 1.0 / voxels);
}

enum class Kind
{
  RayCaster,  // vtkOpticalModelRayCaster, float output
  OursWindow, // vtkOpticalModelVolumeMapper in the window, 8-bit read-back
  FixedPoint, // vtkFixedPointVolumeRayCastMapper, 8-bit read-back
  Gpu,        // vtkGPUVolumeRayCastMapper (llvmpipe), 8-bit read-back
  Auto,       // vtkOpticalModelRayCaster, OpticalModel AUTO at a target error, float output
  AutoWindow, // vtkOpticalModelVolumeMapper, AUTO at a target error, 8-bit read-back
  FixedPointDefault, // vtkFixedPointVolumeRayCastMapper as constructed (its defaults)
  GpuDefault         // vtkGPUVolumeRayCastMapper as constructed (its defaults)
};

bool IsVtk(Kind k)
{
  return k == Kind::FixedPoint || k == Kind::Gpu || k == Kind::FixedPointDefault || k == Kind::GpuDefault;
}
bool IsAuto(Kind k)
{
  return k == Kind::Auto || k == Kind::AutoWindow;
}
/// "fixed-point" or "GPU" (VTK's mappers only).
const char* VtkShortName(Kind k)
{
  return k == Kind::FixedPoint || k == Kind::FixedPointDefault ? "fixed-point" : "GPU";
}

const char* KindName(Kind k)
{
  switch (k)
  {
    case Kind::RayCaster:
      return "vtkOpticalModelRayCaster";
    case Kind::OursWindow:
      return "vtkOpticalModelVolumeMapper";
    case Kind::FixedPoint:
      return "vtkFixedPointVolumeRayCastMapper";
    case Kind::Gpu:
      return "vtkGPUVolumeRayCastMapper";
    case Kind::Auto:
      return "vtkOpticalModelRayCaster (AUTO)";
    case Kind::AutoWindow:
      return "vtkOpticalModelVolumeMapper (AUTO)";
    case Kind::FixedPointDefault:
      return "vtkFixedPointVolumeRayCastMapper (defaults)";
    case Kind::GpuDefault:
      return "vtkGPUVolumeRayCastMapper (defaults)";
  }
  return "?";
}

/// The family a configuration's Pareto front is computed in.
const char* FamilyName(Kind k)
{
  return k == Kind::RayCaster ? "ours-float"
    : k == Kind::OursWindow   ? "ours-window"
    : k == Kind::Auto         ? "ours-auto"
    : k == Kind::AutoWindow   ? "ours-auto-window"
                              : "vtk";
}

const char* TraversalName(int t)
{
  return t == vtkOM::EQUIDISTANT ? "equidistant" : t == vtkOM::VOXEL_WALK ? "voxel walk" : "cell walk";
}
const char* QuadratureName(int q)
{
  return q == vtkOM::RIEMANN ? "Riemann"
    : q == vtkOM::MIDPOINT   ? "midpoint"
    : q == vtkOM::TRAPEZOID  ? "trapezoid"
                             : "analytic";
}

struct Config
{
  Kind K = Kind::RayCaster;
  int Traversal = vtkOM::EQUIDISTANT;
  int Quadrature = vtkOM::MIDPOINT;
  bool Linear = true;
  bool Jitter = false;
  double StepVoxels = 1; ///< sample distance in units of the smallest spacing; 0 for the walks
  double Error = 1e-3;   ///< EarlyTerminationError (ours)
  double Target = 0;     ///< AUTO's TargetError (the Auto kinds only)

  bool Ours() const { return !IsVtk(this->K); }
  bool operator==(const Config& o) const
  {
    return this->K == o.K && this->Traversal == o.Traversal && this->Quadrature == o.Quadrature &&
      this->Linear == o.Linear && this->Jitter == o.Jitter && this->StepVoxels == o.StepVoxels &&
      this->Error == o.Error && this->Target == o.Target;
  }
  std::string Label() const
  {
    std::ostringstream s;
    if (this->K == Kind::FixedPointDefault || this->K == Kind::GpuDefault)
    {
      s << VtkShortName(this->K) << ", defaults";
      return s.str();
    }
    if (!this->Ours())
    {
      s << VtkShortName(this->K) << ", step " << StepName(this->StepVoxels);
      return s.str();
    }
    if (IsAuto(this->K))
    {
      s << "AUTO, target " << Fmt("%g", this->Target);
      return s.str();
    }
    s << TraversalName(this->Traversal) << ", " << (this->Linear ? "linear" : "nearest") << ", "
      << QuadratureName(this->Quadrature);
    if (this->Traversal == vtkOM::EQUIDISTANT)
    {
      s << ", step " << StepName(this->StepVoxels);
    }
    if (this->Jitter)
    {
      s << ", jitter";
    }
    s << ", E " << Fmt("%g", this->Error);
    return s.str();
  }
};

struct Result
{
  Config C;
  double SampleDistance = 0; ///< world units (0 for the walks)
  std::vector<double> Times;
  std::vector<double> Cores; ///< CPU time / wall time of each timed frame
  double MedianMs = 0, MinMs = 0, MaxMs = 0;
  long long Samples = -1;
  int Threads = 0;
  voex::ImageError Err;
  bool Pareto = false;
  /// AUTO's plan (the Auto kinds): what it chose and the error it expected.
  std::string Plan;
  double PlanEstimate = -1;
  double FirstMs = 0; ///< wall time of the frame the error was measured on

  /// Frames slower than this are timed in one round only: a median over rounds would
  /// cost minutes and a second or more per frame is far above any per-frame noise.
  static constexpr double SlowFrameMs = 1500;
  bool TimeInRound(int round) const { return round <= 1 || this->FirstMs <= SlowFrameMs; }

  double NsPerSample() const
  {
    return this->Samples > 0 ? this->MedianMs * 1e6 * this->Threads / this->Samples : -1;
  }
};

struct SceneSetup
{
  std::string Name;  ///< file prefix
  std::string Title; ///< for plots and tables
  std::string Description;
  vtkSmartPointer<vtkImageData> Volume;
  vtkSmartPointer<vtkVolumeProperty> Property;
  vtkSmartPointer<vtkCamera> Camera;
  double Voxel = 1; ///< smallest spacing
  bool Analytic = false;
};

/// The OpenGL renderer string of the study's windows (filled by the first one).
std::string GLRenderer;

struct SceneOutcome
{
  SceneSetup Scene;
  std::vector<Result> Results;
  std::string ReferenceNote;
  voex::ImageError Floor; ///< the reference rounded to 8 bits, against itself
  std::string LoadBefore, LoadAfter;
  double Seconds = 0;
  /// Process CPU time / wall time over the timed ray-caster frames: about the thread count
  /// on an otherwise idle machine, less when other processes take cores away.
  std::string CasterTiming;
  /// The same over the timed window frames (llvmpipe's threads are in this process; Xvfb
  /// is not).
  std::string WindowTiming;
  int Size = 0; ///< image width = height
};

/// Marks the Pareto front (no other configuration of the family is at least as fast and at
/// least as accurate, and strictly better in one) of every family.
void MarkPareto(std::vector<Result>& results)
{
  for (Result& a : results)
  {
    a.Pareto = true;
    for (const Result& b : results)
    {
      if (&a == &b || std::string(FamilyName(a.C.K)) != FamilyName(b.C.K))
      {
        continue;
      }
      const bool noWorse = b.MedianMs <= a.MedianMs && b.Err.Rmse <= a.Err.Rmse;
      const bool better = b.MedianMs < a.MedianMs || b.Err.Rmse < a.Err.Rmse;
      if (noWorse && better)
      {
        a.Pareto = false;
        break;
      }
    }
  }
}

void Summarise(Result& r)
{
  r.MedianMs = voex::Median(r.Times);
  r.MinMs = r.Times.empty() ? 0 : *std::min_element(r.Times.begin(), r.Times.end());
  r.MaxMs = r.Times.empty() ? 0 : *std::max_element(r.Times.begin(), r.Times.end());
}

/// Times frames and retries one (up to MaxRetries times) when this process did not get
/// the cores it asked for: CPU time / wall time below MinCores means that other processes
/// (a compile on this shared machine) took cores away during the frame, and its time says
/// more about them than about the renderer.
struct FrameTimer
{
  double MinCores = 0;
  int MaxRetries = 3;
  int Frames = 0;         ///< accepted frames
  int Retried = 0;        ///< frames thrown away and measured again
  int StillContended = 0; ///< accepted after MaxRetries although below MinCores
  double CpuSum = 0, WallSum = 0;

  double LastCores = 0; ///< of the accepted frame

  double Time(const std::function<void()>& render)
  {
    double ms = 0, cores = 0;
    for (int attempt = 0;; ++attempt)
    {
      const double c0 = voex::CpuMs();
      const double s0 = voex::NowMs();
      render();
      ms = voex::NowMs() - s0;
      cores = ms > 0 ? (voex::CpuMs() - c0) / ms : 0;
      if (cores >= this->MinCores || attempt >= this->MaxRetries)
      {
        break;
      }
      ++this->Retried;
    }
    this->StillContended += cores < this->MinCores ? 1 : 0;
    this->LastCores = cores;
    ++this->Frames;
    this->CpuSum += cores * ms;
    this->WallSum += ms;
    return ms;
  }
  double Cores() const { return this->WallSum > 0 ? this->CpuSum / this->WallSum : 0; }
  std::string Text() const
  {
    return Fmt("%.2f", this->Cores()) + " cores busy on average (accept a frame at >= " +
      Fmt("%.2f", this->MinCores) + "); " + std::to_string(this->Retried) + " of " +
      std::to_string(this->Frames + this->Retried) + " timed frames measured again, " +
      std::to_string(this->StillContended) + " accepted below the threshold after " +
      std::to_string(this->MaxRetries) + " retries";
  }
};

voex::FloatImage RenderWithCaster(const SceneSetup& scene, int size, double step, int threads,
  double& ms, long long& samples)
{
  scene.Property->SetInterpolationTypeToLinear();
  return voex::RenderReference(scene.Volume, scene.Property, scene.Camera, size, step, threads,
    true, ms, samples);
}

/// The parts of the study a run does: the emission + absorption sweep ("ea"; its
/// ray-caster half can be left out), AUTO at several target errors beside VTK's mappers
/// at their defaults ("auto"), and the scattering models ("scattering",
/// ScatteringStudy.cxx).
struct Parts
{
  bool Sweep = true;
  bool Caster = true; ///< the ray-caster half of the sweep (the window half is the target's)
  bool Auto = true;
  bool Scattering = true;
  /// AUTO's target errors (largest absolute error per displayed channel).
  std::vector<double> AutoTargets;
};

void AddAuto(std::vector<Config>& configs, Kind k, const Parts& parts)
{
  for (double t : parts.AutoTargets)
  {
    Config c;
    c.K = k;
    c.Target = t;
    c.StepVoxels = 0;
    c.Error = 0;
    configs.push_back(c);
  }
}

/// The ray caster's configurations. Pruned: the early-termination sweep only where it is
/// studied (equidistant linear midpoint and the walks); the voxel walk only with nearest +
/// midpoint (it then integrates the nearest-neighbour field exactly); the analytic rule,
/// which costs 100x the others (it splits at every TF-table entry), only with the cell walk
/// (none in the short run).
std::vector<Config> RayCasterSweep(bool shortRun, const Parts& parts)
{
  std::vector<Config> configs;
  if (parts.Auto)
  {
    AddAuto(configs, Kind::Auto, parts);
  }
  if (!parts.Sweep || !parts.Caster)
  {
    return configs;
  }
  const std::vector<double> steps =
    shortRun ? std::vector<double>{ 2, 1, 0.5 } : std::vector<double>{ 4, 2, 1, 0.5, 0.25 };
  const std::vector<double> errors =
    shortRun ? std::vector<double>{ 1e-3 } : std::vector<double>{ 1e-3, 0, 1e-2 };
  auto eq = [&](bool linear, int q, double step, double e, bool jitter) {
    Config c;
    c.Traversal = vtkOM::EQUIDISTANT;
    c.Linear = linear;
    c.Quadrature = q;
    c.StepVoxels = step;
    c.Error = e;
    c.Jitter = jitter;
    configs.push_back(c);
  };
  auto walk = [&](int traversal, bool linear, int q, double e) {
    Config c;
    c.Traversal = traversal;
    c.Linear = linear;
    c.Quadrature = q;
    c.StepVoxels = 0;
    c.Error = e;
    configs.push_back(c);
  };
  for (double e : errors)
  {
    for (double s : steps)
    {
      eq(true, vtkOM::MIDPOINT, s, e, false);
    }
    // The voxel walk integrates the nearest-neighbour field exactly with the midpoint rule.
    walk(vtkOM::VOXEL_WALK, false, vtkOM::MIDPOINT, e);
    // The cell walk: midpoint = trilinear inside the cell.
    walk(vtkOM::CELL_WALK, true, vtkOM::MIDPOINT, e);
  }
  for (double s : steps)
  {
    eq(true, vtkOM::TRAPEZOID, s, 1e-3, false);
    eq(true, vtkOM::RIEMANN, s, 1e-3, false);
    eq(false, vtkOM::MIDPOINT, s, 1e-3, false);
    eq(true, vtkOM::MIDPOINT, s, 1e-3, true); // jitter: a per-ray random lattice phase
  }
  // The cell walk with the trapezoid rule: bilinear on the faces.
  walk(vtkOM::CELL_WALK, true, vtkOM::TRAPEZOID, 1e-3);
  if (!shortRun)
  {
    // Analytic: linear between the ends, split at TF-table entries, integrated exactly.
    walk(vtkOM::CELL_WALK, true, vtkOM::ANALYTIC, 1e-3);
  }
  return configs;
}

std::vector<Config> WindowSweep(bool shortRun, const Parts& parts)
{
  const std::vector<double> steps =
    shortRun ? std::vector<double>{ 2, 1, 0.5 } : std::vector<double>{ 4, 2, 1, 0.5, 0.25 };
  const std::vector<double> errors =
    shortRun ? std::vector<double>{ 1e-3 } : std::vector<double>{ 1e-3, 1e-2 };
  std::vector<Config> configs;
  if (parts.Auto)
  {
    AddAuto(configs, Kind::AutoWindow, parts);
    for (Kind k : { Kind::FixedPointDefault, Kind::GpuDefault })
    {
      Config c;
      c.K = k;
      c.StepVoxels = 0;
      c.Error = 0;
      configs.push_back(c);
    }
  }
  if (!parts.Sweep)
  {
    return configs;
  }
  for (double e : errors)
  {
    for (double s : steps)
    {
      Config c;
      c.K = Kind::OursWindow;
      c.StepVoxels = s;
      c.Error = e;
      configs.push_back(c);
    }
  }
  for (Kind k : { Kind::FixedPoint, Kind::Gpu })
  {
    for (double s : steps)
    {
      Config c;
      c.K = k;
      c.StepVoxels = s;
      c.Error = 0;
      configs.push_back(c);
    }
  }
  return configs;
}

bool WriteFloatPng(const voex::FloatImage& image, const std::string& path)
{
  const double black[3] = { 0, 0, 0 };
  return voex::WritePNG(voex::ToneMap(image, black), path);
}

/// The part of the study for one scene.
/// AUTO's decision for a frame, in a few words, from the plan the renderer reports.
std::string PlanText(vtkOpticalModelEffectPlan* plan, double voxel)
{
  if (!plan || !plan->GetValid())
  {
    return "not planned";
  }
  const int m = plan->GetOpticalModel();
  const char* model = m == vtkOM::EMISSION_ONLY ? "emission only"
    : m == vtkOM::ABSORPTION_ONLY              ? "absorption only"
    : m == vtkOM::EMISSION_ABSORPTION          ? "emission + absorption"
                                               : "scattering";
  return std::string(model) + ", step " + Fmt("%.3g", plan->GetSampleDistance() / voxel) + " voxel, E " +
    Fmt("%.2g", plan->GetEarlyTerminationError());
}

/// Keeps AUTO's decision, its expected error and its sample distance in the result.
void RecordPlan(Result& r, vtkOpticalModelEffectPlan* plan, double voxel)
{
  const bool valid = plan && plan->GetValid();
  r.Plan = PlanText(plan, voxel);
  r.PlanEstimate = valid ? plan->GetEstimatedTotalError() : -1;
  r.SampleDistance = valid ? plan->GetSampleDistance() : 0;
}

bool RunScene(SceneOutcome& out, const voex::Options& opt, bool shortRun, const Parts& parts,
  int size, int repeats, double fraction, int threads, bool window, const std::string& outDir)
{
  const int switchFrames = std::max(opt.GetInt("switch-frames", 0), 0);
  const int cores = voex::LogicalCpuCount();
  const int used = threads > 0 ? std::min(threads, cores) : cores;
  const double minCasterCores = opt.GetDouble("min-cores", 0.75 * used);
  const double minWindowCores = opt.GetDouble("min-window-cores", 0.6 * used);
  SceneSetup& scene = out.Scene;
  out.Size = size;
  const double t0 = voex::NowMs();
  out.LoadBefore = voex::LoadAverage();
  std::cout << "\n## " << scene.Title << "\n\n" << scene.Description << "\n\n";
  std::cout << "load average before: " << out.LoadBefore << "\n" << std::flush;

  // --- Reference.
  voex::FloatImage reference;
  const double refStep = scene.Voxel / fraction;
  {
    double ms = 0;
    long long samples = 0;
    const voex::FloatImage converged = RenderWithCaster(scene, size, refStep, threads, ms, samples);
    std::ostringstream note;
    if (scene.Analytic)
    {
      const double e0 = voex::NowMs();
      reference = vostudy::analytic::ExactImage(scene.Volume, size, size);
      const double exactMs = voex::NowMs() - e0;
      const voex::ImageError e = voex::CompareFloat(converged, reference);
      note << "exact line integrals (StudyScenes.cxx: closed-form optical depth, 16-point "
              "Gauss-Legendre radiance per TF-node interval of each cell; "
           << Fmt("%.0f", exactMs) << " ms); check: vtkOpticalModelRayCaster at step 1/"
           << fraction << " voxel (trilinear, midpoint, E 0) differs from it by RMSE "
           << Fmt("%.2e", e.Rmse) << ", max " << Fmt("%.2e", e.MaxAbs);
    }
    else
    {
      reference = converged;
      double ms2 = 0;
      long long samples2 = 0;
      const voex::FloatImage coarser =
        RenderWithCaster(scene, size, 2 * refStep, threads, ms2, samples2);
      const voex::ImageError e = voex::CompareFloat(coarser, reference);
      note << "vtkOpticalModelRayCaster, step 1/" << fraction << " of the smallest spacing ("
           << Fmt("%.4g", refStep) << " world units), trilinear, midpoint, EarlyTerminationError "
           << "0, same camera: " << Fmt("%.0f", ms) << " ms, " << samples
           << " samples; convergence check: step 1/" << fraction / 2 << " differs from it by RMSE "
           << Fmt("%.2e", e.Rmse) << ", max " << Fmt("%.2e", e.MaxAbs)
           << " (midpoint is second order, so the reference's own error is about a quarter of "
              "that)";
    }
    out.ReferenceNote = note.str();
    std::cout << "reference: " << out.ReferenceNote << "\n" << std::flush;
    WriteFloatPng(reference, outDir + "/" + scene.Name + "-reference.png");
    const double black[3] = { 0, 0, 0 };
    out.Floor = voex::CompareToReference(voex::ToneMap(reference, black), reference);
  }

  std::vector<Result>& results = out.Results;
  const int ourThreads = threads > 0 ? threads : vtkSMPTools::GetEstimatedNumberOfThreads();

  // --- The ray caster sweep, in rounds: round 0 measures the error (and warms up), rounds
  // 1..repeats time every configuration once each.
  {
    vtkNew<vtkOpticalModelRayCaster> caster;
    caster->SetInputData(scene.Volume);
    caster->SetVolumeProperty(scene.Property);
    caster->SetCamera(scene.Camera);
    caster->SetOutputSize(size, size);
    caster->SetOpticalModel(vtkOM::EMISSION_ABSORPTION);
    caster->SetNumberOfThreads(threads);
    caster->SetJitterSeed(1);
    // AUTO's error estimate costs a second render at half the samples; the study measures
    // the realised error against the reference instead, so it is off (as in a window).
    caster->SetComputeErrorEstimate(false);
    const std::vector<Config> configs = RayCasterSweep(shortRun, parts);
    std::vector<Result> sweep(configs.size());
    FrameTimer timer;
    timer.MinCores = minCasterCores;
    for (int round = 0; round <= repeats; ++round)
    {
      for (std::size_t i = 0; i < configs.size(); ++i)
      {
        const Config& c = configs[i];
        Result& r = sweep[i];
        r.C = c;
        r.Threads = ourThreads;
        if (c.K != Kind::Auto) // AUTO's comes from its plan
        {
          r.SampleDistance = c.StepVoxels > 0 ? c.StepVoxels * scene.Voxel : 0;
        }
        scene.Property->SetInterpolationType(c.Linear ? VTK_LINEAR_INTERPOLATION : VTK_NEAREST_INTERPOLATION);
        caster->SetTraversal(c.Traversal);
        caster->SetQuadrature(c.Quadrature);
        caster->SetJitter(c.Jitter);
        // The walks ignore the sample distance; keep a valid one.
        caster->SetSampleDistance(c.StepVoxels > 0 ? r.SampleDistance : scene.Voxel);
        caster->SetEarlyTerminationError(c.Error);
        caster->SetOpticalModel(c.K == Kind::Auto ? vtkOM::AUTO : vtkOM::EMISSION_ABSORPTION);
        caster->SetTargetError(c.K == Kind::Auto ? c.Target : 1e-3);
        // The analytic rule costs seconds a frame: it gets no untimed round of its own (the
        // other configurations of round 0 have warmed the same caster, volume and table up);
        // its error is measured on its first timed frame.
        const bool expensive = c.Quadrature == vtkOM::ANALYTIC;
        if (round == 0 && expensive)
        {
          continue;
        }
        auto render = [&]() {
          caster->Modified();
          caster->Update();
        };
        if (!r.TimeInRound(round))
        {
          continue;
        }
        const double f0 = voex::NowMs();
        const double ms = round > 0 ? timer.Time(render) : (render(), 0.0);
        if (round == 0 || (expensive && round == 1))
        {
          r.FirstMs = voex::NowMs() - f0;
        }
        if (round > 0)
        {
          r.Cores.push_back(timer.LastCores);
        }
        if (round == 0 || (expensive && round == 1))
        {
          r.Err = voex::CompareFloat(voex::FromRayCasterOutput(caster->GetOutput()), reference);
          r.Samples = static_cast<long long>(caster->GetLastNumberOfSamples());
          if (c.K == Kind::Auto)
          {
            RecordPlan(r, caster->GetLastPlan(), scene.Voxel);
          }
        }
        if (round > 0)
        {
          r.Times.push_back(ms);
        }
      }
      std::cout << "ray caster round " << round << "/" << repeats << " done\n" << std::flush;
    }
    scene.Property->SetInterpolationTypeToLinear();
    for (Result& r : sweep)
    {
      Summarise(r);
      results.push_back(r);
    }
    out.CasterTiming = timer.Text();
    std::cout << "ray caster: " << out.CasterTiming << "\n";
  }

  // --- The render window: our mapper and VTK's two, 8-bit read-back, same camera.
  if (window)
  {
    vtkNew<vtkRenderWindow> renWin;
    renWin->SetSize(size, size);
    renWin->SetMultiSamples(0);
    renWin->SetOffScreenRendering(1);
    renWin->SetDesiredUpdateRate(0.0001); // still renders: no interactive LOD
    vtkNew<vtkRenderer> ren;
    ren->SetBackground(0, 0, 0);
    renWin->AddRenderer(ren);
    ren->GetActiveCamera()->DeepCopy(scene.Camera);

    vtkNew<vtkOpticalModelVolumeMapper> om;
    om->SetInputData(scene.Volume);
    om->SetOpticalModel(vtkOM::EMISSION_ABSORPTION);
    om->SetTraversal(vtkOM::EQUIDISTANT);
    om->SetQuadrature(vtkOM::MIDPOINT);
    om->SetNumberOfThreads(threads);
    vtkNew<vtkFixedPointVolumeRayCastMapper> fp;
    fp->SetInputData(scene.Volume);
    fp->SetBlendModeToComposite();
    fp->SetAutoAdjustSampleDistances(0);
    fp->SetImageSampleDistance(1.0f);
    fp->SetMinimumImageSampleDistance(1.0f);
    fp->SetMaximumImageSampleDistance(1.0f);
    fp->SetLockSampleDistanceToInputSpacing(0);
    if (threads > 0)
    {
      fp->SetNumberOfThreads(threads);
    }
    vtkNew<vtkGPUVolumeRayCastMapper> gpu;
    gpu->SetInputData(scene.Volume);
    gpu->SetBlendModeToComposite();
    gpu->SetAutoAdjustSampleDistances(0);
    gpu->SetLockSampleDistanceToInputSpacing(0);
    gpu->SetUseJittering(0);
    gpu->SetImageSampleDistance(1.0f);
    // VTK's mappers as an application gets them: nothing set but the input and the blend
    // mode (composite is their default too).
    vtkNew<vtkFixedPointVolumeRayCastMapper> fpDefault;
    fpDefault->SetInputData(scene.Volume);
    vtkNew<vtkGPUVolumeRayCastMapper> gpuDefault;
    gpuDefault->SetInputData(scene.Volume);

    constexpr int mapperCount = 5;
    vtkVolumeMapper* mappers[mapperCount] = { om, fp, gpu, fpDefault, gpuDefault };
    vtkSmartPointer<vtkVolume> actors[mapperCount];
    for (int m = 0; m < mapperCount; ++m)
    {
      actors[m] = vtkSmartPointer<vtkVolume>::New();
      actors[m]->SetMapper(mappers[m]);
      actors[m]->SetProperty(scene.Property);
      actors[m]->SetVisibility(m == 0);
      ren->AddVolume(actors[m]);
    }
    ren->ResetCameraClippingRange();
    renWin->Render(); // creates the context
    if (GLRenderer.empty())
    {
      GLRenderer = voex::GLRendererName(renWin);
      std::cout << "OpenGL renderer: " << GLRenderer << "\n";
    }

    const char* lp = std::getenv("LP_NUM_THREADS");
    const int gpuThreads = lp && *lp ? std::atoi(lp) : voex::LogicalCpuCount();
    auto apply = [&](const Config& c, double distance) {
      const int m = c.Ours()           ? 0
        : c.K == Kind::FixedPoint      ? 1
        : c.K == Kind::Gpu             ? 2
        : c.K == Kind::FixedPointDefault ? 3
                                       : 4;
      for (int j = 0; j < mapperCount; ++j)
      {
        actors[j]->SetVisibility(j == m);
      }
      if (m == 0)
      {
        om->SetOpticalModel(c.K == Kind::AutoWindow ? vtkOM::AUTO : vtkOM::EMISSION_ABSORPTION);
        om->SetTargetError(c.K == Kind::AutoWindow ? c.Target : 1e-3);
        om->SetSampleDistance(distance);
        om->SetEarlyTerminationError(c.Error);
      }
      else if (m >= 3)
      {
        // Defaults: nothing to set.
      }
      else if (m == 1)
      {
        fp->SetSampleDistance(static_cast<float>(distance));
        fp->SetInteractiveSampleDistance(static_cast<float>(distance));
      }
      else
      {
        gpu->SetSampleDistance(static_cast<float>(distance));
      }
      return m;
    };
    const std::vector<Config> configs = WindowSweep(shortRun, parts);
    std::vector<Result> sweep(configs.size());
    FrameTimer timer;
    timer.MinCores = minWindowCores;
    for (int round = 0; round <= repeats; ++round)
    {
      for (std::size_t i = 0; i < configs.size(); ++i)
      {
        const Config& c = configs[i];
        Result& r = sweep[i];
        r.C = c;
        const int m = apply(c, c.StepVoxels * scene.Voxel);
        r.Threads = m == 0 ? ourThreads : m == 1 || m == 3 ? fp->GetNumberOfThreads() : gpuThreads;
        if (m == 3 || m == 4)
        {
          r.SampleDistance = mappers[m] == fpDefault.Get() ? fpDefault->GetSampleDistance()
                                                           : gpuDefault->GetSampleDistance();
        }
        else if (c.K != Kind::AutoWindow) // AUTO's comes from its plan
        {
          r.SampleDistance = c.StepVoxels * scene.Voxel;
        }
        // Untimed frames after switching mapper or setting (first-use costs, if any).
        for (int f = 0; f < switchFrames; ++f)
        {
          renWin->Render();
          renWin->WaitForCompletion();
        }
        if (!r.TimeInRound(round))
        {
          continue;
        }
        if (round == 0)
        {
          const double f0 = voex::NowMs();
          renWin->Render();
          renWin->WaitForCompletion();
          r.FirstMs = voex::NowMs() - f0;
          const voex::Rgb8Image shot = voex::ReadWindow(renWin);
          r.Err = voex::CompareToReference(shot, reference);
          if (m == 0)
          {
            r.Samples = static_cast<long long>(om->GetLastNumberOfSamples());
          }
          if (c.K == Kind::AutoWindow)
          {
            RecordPlan(r, om->GetLastPlan(), scene.Voxel);
          }
          if (c.StepVoxels == 1 && (m != 0 || c.Error == 1e-3))
          {
            const std::string base = outDir + "/" + scene.Name + "-" +
              (m == 0 ? "opticalmodel" : m == 1 ? "fixedpoint" : "gpu") + "-step1";
            voex::WritePNG(shot, base + ".png");
            voex::WritePNG(voex::ErrorMap(shot, reference, 16.0), base + "-error.png");
          }
        }
        else
        {
          r.Times.push_back(timer.Time([&]() {
            renWin->Render();
            renWin->WaitForCompletion();
          }));
          r.Cores.push_back(timer.LastCores);
        }
      }
      std::cout << "window round " << round << "/" << repeats << " done\n" << std::flush;
    }
    for (Result& r : sweep)
    {
      Summarise(r);
      results.push_back(r);
    }
    out.WindowTiming = timer.Text();
    std::cout << "window: " << out.WindowTiming << "\n";
  }
  MarkPareto(results);
  out.LoadAfter = voex::LoadAverage();
  out.Seconds = (voex::NowMs() - t0) / 1000;
  std::cout << "load average after: " << out.LoadAfter << "; scene took "
            << Fmt("%.1f", out.Seconds) << " s\n";
  return true;
}

// ------------------------------------------------------------------------------------
// Output: plots, CSV, summary tables.

void Plot(const SceneOutcome& o, const std::string& outDir, bool maxAbs, int repeats)
{
  using vostudy::PlotSeries;
  std::vector<PlotSeries> series;
  auto metric = [&](const Result& r) { return maxAbs ? r.Err.MaxAbs : r.Err.Rmse; };
  auto add = [&](const std::string& label, std::function<bool(const Result&)> pick,
               unsigned char r, unsigned char g, unsigned char b, int marker, float markerSize) {
    PlotSeries s;
    s.Label = label;
    s.Rgb[0] = r;
    s.Rgb[1] = g;
    s.Rgb[2] = b;
    s.Marker = marker;
    s.MarkerSize = markerSize;
    for (const Result& res : o.Results)
    {
      if (pick(res))
      {
        s.X.push_back(res.MedianMs);
        s.Y.push_back(metric(res));
      }
    }
    if (!s.X.empty())
    {
      series.push_back(s);
    }
  };
  auto eq = [](const Result& r) { return r.C.K == Kind::RayCaster && r.C.Traversal == vtkOM::EQUIDISTANT && !r.C.Jitter; };
  add("ours float: linear, midpoint",
    [&](const Result& r) { return eq(r) && r.C.Linear && r.C.Quadrature == vtkOM::MIDPOINT; }, 31, 119, 180, 4, 7);
  add("ours float: linear, trapezoid",
    [&](const Result& r) { return eq(r) && r.C.Linear && r.C.Quadrature == vtkOM::TRAPEZOID; }, 44, 160, 44, 3, 6);
  add("ours float: linear, Riemann",
    [&](const Result& r) { return eq(r) && r.C.Linear && r.C.Quadrature == vtkOM::RIEMANN; }, 148, 103, 189, 5, 7);
  add("ours float: nearest, midpoint", [&](const Result& r) { return eq(r) && !r.C.Linear; }, 150, 150, 150, 2, 7);
  add("ours float: linear, midpoint, jitter",
    [&](const Result& r) { return r.C.K == Kind::RayCaster && r.C.Jitter; }, 23, 190, 207, 1, 8);
  add("ours float: voxel walk (nearest)",
    [&](const Result& r) { return r.C.K == Kind::RayCaster && r.C.Traversal == vtkOM::VOXEL_WALK; }, 140, 86, 75, 3, 9);
  add("ours float: cell walk (trapezoid, midpoint)",
    [&](const Result& r) {
      return r.C.K == Kind::RayCaster && r.C.Traversal == vtkOM::CELL_WALK && r.C.Quadrature != vtkOM::ANALYTIC;
    }, 188, 189, 34, 5, 10);
  add("ours float: cell walk, analytic",
    [&](const Result& r) {
      return r.C.K == Kind::RayCaster && r.C.Traversal == vtkOM::CELL_WALK && r.C.Quadrature == vtkOM::ANALYTIC;
    }, 0, 0, 0, 2, 11);
  add("ours in window (8-bit): linear, midpoint",
    [&](const Result& r) { return r.C.K == Kind::OursWindow; }, 0, 0, 128, 4, 11);
  add("vtkFixedPointVolumeRayCastMapper (8-bit)",
    [&](const Result& r) { return r.C.K == Kind::FixedPoint; }, 214, 39, 40, 3, 10);
  add("vtkGPUVolumeRayCastMapper, llvmpipe (8-bit)",
    [&](const Result& r) { return r.C.K == Kind::Gpu; }, 255, 127, 14, 5, 11);
  add("vtkFixedPointVolumeRayCastMapper at its defaults (8-bit)",
    [&](const Result& r) { return r.C.K == Kind::FixedPointDefault; }, 214, 39, 40, 1, 18);
  add("vtkGPUVolumeRayCastMapper at its defaults, llvmpipe (8-bit)",
    [&](const Result& r) { return r.C.K == Kind::GpuDefault; }, 255, 127, 14, 1, 18);
  // AUTO at several target errors: a curve in the order of the targets.
  for (Kind k : { Kind::Auto, Kind::AutoWindow })
  {
    PlotSeries s;
    s.Label = k == Kind::Auto ? "AUTO, float: target 1e-1 .. 1e-4 (line)" : "AUTO in window (8-bit): target 1e-1 .. 1e-4 (line)";
    s.Rgb[0] = k == Kind::Auto ? 0 : 110;
    s.Rgb[1] = k == Kind::Auto ? 0 : 110;
    s.Rgb[2] = k == Kind::Auto ? 0 : 110;
    s.Marker = k == Kind::Auto ? 5 : 4;
    s.MarkerSize = 10;
    s.Line = true;
    for (const Result& res : o.Results)
    {
      if (res.C.K == k)
      {
        s.X.push_back(res.MedianMs);
        s.Y.push_back(metric(res));
      }
    }
    if (!s.X.empty())
    {
      series.push_back(s);
    }
  }

  auto front = [&](const std::string& label, std::function<bool(const Result&)> pick,
                 unsigned char r, unsigned char g, unsigned char b, bool dashed) {
    std::vector<const Result*> pts;
    for (const Result& res : o.Results)
    {
      if (pick(res))
      {
        pts.push_back(&res);
      }
    }
    std::sort(pts.begin(), pts.end(), [](const Result* a, const Result* b) { return a->MedianMs < b->MedianMs; });
    PlotSeries s;
    s.Label = label;
    s.Rgb[0] = r;
    s.Rgb[1] = g;
    s.Rgb[2] = b;
    s.Line = true;
    s.Dashed = dashed;
    s.Marker = 0;
    // A staircase: the lowest error reachable within each time budget.
    double best = std::numeric_limits<double>::infinity();
    for (const Result* p : pts)
    {
      if (metric(*p) < best)
      {
        if (!s.X.empty())
        {
          s.X.push_back(p->MedianMs);
          s.Y.push_back(best);
        }
        best = metric(*p);
        s.X.push_back(p->MedianMs);
        s.Y.push_back(best);
      }
    }
    if (s.X.size() >= 1)
    {
      series.push_back(s);
    }
  };
  front("Pareto front (staircase): ours, float", [](const Result& r) { return r.C.K == Kind::RayCaster; }, 31, 119, 180, false);
  front("Pareto front (staircase): ours, window", [](const Result& r) { return r.C.K == Kind::OursWindow; }, 0, 0, 128, true);
  front("Pareto front (staircase): VTK's mappers", [](const Result& r) { return !r.C.Ours(); }, 214, 39, 40, true);
  // The 8-bit floor: the reference itself rounded to 8 bits.
  {
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    for (const Result& r : o.Results)
    {
      lo = std::min(lo, r.MedianMs);
      hi = std::max(hi, r.MedianMs);
    }
    PlotSeries s;
    s.Label = "8-bit rounding of the reference";
    s.X = { lo, hi };
    const double floor = maxAbs ? o.Floor.MaxAbs : o.Floor.Rmse;
    s.Y = { floor, floor };
    s.Line = true;
    s.Dashed = true;
    s.Marker = 0;
    s.LineWidth = 1;
    s.Rgb[0] = s.Rgb[1] = s.Rgb[2] = 90;
    if (floor > 0)
    {
      series.push_back(s);
    }
  }
  const std::string yTitle = maxAbs ? "max abs error over pixels and channels (linear RGB over black, [0, 1])"
                                    : "RMSE (linear RGB over black, [0, 1])";
  const std::string path = outDir + "/" + o.Scene.Name + (maxAbs ? "-maxabs.png" : "-rmse.png");
  vostudy::WriteLogLogChart(path, o.Scene.Title + (maxAbs ? ": max abs error" : ": RMSE") + " against time",
    "time per frame (ms, median of " + std::to_string(repeats) + " rounds; " + std::to_string(o.Size) + "x" +
      std::to_string(o.Size) + ", " + std::to_string(voex::LogicalCpuCount()) + " cores)",
    yTitle, series, 1200, 720);
}

void WriteCsv(const std::vector<SceneOutcome>& outcomes, const std::string& path)
{
  std::ofstream out(path);
  out << "scene,renderer,family,traversal,quadrature,interpolation,jitter,step_voxels,"
         "sample_distance,early_termination_error,threads,median_ms,min_ms,max_ms,repeats,samples,"
         "ns_per_sample,rmse,max_abs,fraction_above_2_255,pareto_in_family,cores_busy,label,target_error,plan\n";
  for (const SceneOutcome& o : outcomes)
  {
    for (const Result& r : o.Results)
    {
      const bool ours = r.C.Ours();
      out << o.Scene.Name << "," << KindName(r.C.K) << "," << FamilyName(r.C.K) << ","
          << (ours ? TraversalName(r.C.Traversal) : "equidistant") << ","
          << (ours ? QuadratureName(r.C.Quadrature) : "") << ","
          << (r.C.Linear ? "linear" : "nearest") << "," << (r.C.Jitter ? 1 : 0) << ","
          << (r.C.StepVoxels > 0 ? Fmt("%g", r.C.StepVoxels) : "") << ","
          << (r.SampleDistance > 0 ? Fmt("%.6g", r.SampleDistance) : "") << ","
          << (ours ? Fmt("%g", r.C.Error) : "") << "," << r.Threads << ","
          << Fmt("%.3f", r.MedianMs) << "," << Fmt("%.3f", r.MinMs) << ","
          << Fmt("%.3f", r.MaxMs) << "," << r.Times.size() << ","
          << (r.Samples >= 0 ? std::to_string(r.Samples) : "") << ","
          << (r.NsPerSample() > 0 ? Fmt("%.3f", r.NsPerSample()) : "") << ","
          << Fmt("%.6e", r.Err.Rmse) << "," << Fmt("%.6e", r.Err.MaxAbs) << ","
          << Fmt("%.6f", r.Err.FractionAbove2) << "," << (r.Pareto ? 1 : 0) << ","
          << Fmt("%.2f", voex::Median(r.Cores)) << ",\""
          << r.C.Label() << "\"," << (IsAuto(r.C.K) ? Fmt("%g", r.C.Target) : "") << ",\"" << r.Plan
          << "\"\n";
    }
  }
  if (!out)
  {
    std::cerr << "error: could not write " << path << "\n";
  }
}

std::string Sci(double v)
{
  return Fmt(v < 1e-3 ? "%.2e" : "%.5f", v);
}

/// Geometric mean, min and max of ratios b / a over matched pairs.
struct RatioStats
{
  int Count = 0;
  double LogSum = 0, Min = std::numeric_limits<double>::infinity(), Max = 0;
  void Add(double v)
  {
    if (v > 0 && std::isfinite(v))
    {
      ++this->Count;
      this->LogSum += std::log(v);
      this->Min = std::min(this->Min, v);
      this->Max = std::max(this->Max, v);
    }
  }
  std::string Text() const
  {
    if (!this->Count)
    {
      return "n/a";
    }
    return Fmt("%.2f", std::exp(this->LogSum / this->Count)) + " (" + Fmt("%.2f", this->Min) + ".." +
      Fmt("%.2f", this->Max) + ")";
  }
};

const Result* Find(const std::vector<Result>& results, const Config& c)
{
  for (const Result& r : results)
  {
    if (r.C == c)
    {
      return &r;
    }
  }
  return nullptr;
}

struct Knob
{
  std::string Name;
  /// For a configuration "without" the knob, the configuration "with" it (false: no pair).
  std::function<bool(const Config& without, Config& with)> Partner;
};

std::vector<Knob> Knobs()
{
  auto isEq = [](const Config& c, bool linear, int q) {
    return c.K == Kind::RayCaster && c.Traversal == vtkOM::EQUIDISTANT && !c.Jitter &&
      c.Linear == linear && c.Quadrature == q;
  };
  std::vector<Knob> k;
  k.push_back({ "halve the step (equidistant, linear, midpoint)", [=](const Config& a, Config& b) {
                 b = a;
                 b.StepVoxels = a.StepVoxels / 2;
                 return isEq(a, true, vtkOM::MIDPOINT);
               } });
  k.push_back({ "halve the step (equidistant, nearest, midpoint)", [=](const Config& a, Config& b) {
                 b = a;
                 b.StepVoxels = a.StepVoxels / 2;
                 return isEq(a, false, vtkOM::MIDPOINT);
               } });
  k.push_back({ "trilinear instead of nearest (equidistant, same step, rule and E)",
    [](const Config& a, Config& b) {
      b = a;
      b.Linear = true;
      return a.K == Kind::RayCaster && a.Traversal == vtkOM::EQUIDISTANT && !a.Jitter && !a.Linear;
    } });
  k.push_back({ "midpoint instead of Riemann (equidistant, linear)", [=](const Config& a, Config& b) {
                 b = a;
                 b.Quadrature = vtkOM::MIDPOINT;
                 return isEq(a, true, vtkOM::RIEMANN);
               } });
  k.push_back({ "trapezoid instead of midpoint (equidistant, linear)", [=](const Config& a, Config& b) {
                 b = a;
                 b.Quadrature = vtkOM::TRAPEZOID;
                 return isEq(a, true, vtkOM::MIDPOINT);
               } });
  k.push_back({ "EarlyTerminationError 1e-3 instead of 0 (equidistant, linear, midpoint)",
    [=](const Config& a, Config& b) {
      b = a;
      b.Error = 1e-3;
      return isEq(a, true, vtkOM::MIDPOINT) && a.Error == 0;
    } });
  k.push_back({ "EarlyTerminationError 1e-2 instead of 1e-3 (equidistant, linear, midpoint)",
    [=](const Config& a, Config& b) {
      b = a;
      b.Error = 1e-2;
      return isEq(a, true, vtkOM::MIDPOINT) && a.Error == 1e-3;
    } });
  k.push_back({ "jitter on (equidistant, linear, midpoint, E 1e-3)", [=](const Config& a, Config& b) {
                 b = a;
                 b.Jitter = true;
                 return isEq(a, true, vtkOM::MIDPOINT) && a.Error == 1e-3;
               } });
  k.push_back({ "voxel walk instead of equidistant step 1 (nearest, midpoint, same E)",
    [=](const Config& a, Config& b) {
      b = a;
      b.Traversal = vtkOM::VOXEL_WALK;
      b.StepVoxels = 0;
      return isEq(a, false, vtkOM::MIDPOINT) && a.StepVoxels == 1;
    } });
  k.push_back({ "cell walk + trapezoid (bilinear on faces) instead of equidistant step 1 (linear, midpoint, same E)",
    [=](const Config& a, Config& b) {
      b = a;
      b.Traversal = vtkOM::CELL_WALK;
      b.Quadrature = vtkOM::TRAPEZOID;
      b.StepVoxels = 0;
      return isEq(a, true, vtkOM::MIDPOINT) && a.StepVoxels == 1;
    } });
  k.push_back({ "cell walk + midpoint (trilinear inside) instead of equidistant step 1 (linear, midpoint, same E)",
    [=](const Config& a, Config& b) {
      b = a;
      b.Traversal = vtkOM::CELL_WALK;
      b.StepVoxels = 0;
      return isEq(a, true, vtkOM::MIDPOINT) && a.StepVoxels == 1;
    } });
  k.push_back({ "cell walk + analytic instead of equidistant step 1 (linear, midpoint, same E)",
    [=](const Config& a, Config& b) {
      b = a;
      b.Traversal = vtkOM::CELL_WALK;
      b.Quadrature = vtkOM::ANALYTIC;
      b.StepVoxels = 0;
      return isEq(a, true, vtkOM::MIDPOINT) && a.StepVoxels == 1;
    } });
  k.push_back({ "in the render window (draw + 8-bit read-back) instead of the ray caster (linear, midpoint, same step and E)",
    [=](const Config& a, Config& b) {
      b = a;
      b.K = Kind::OursWindow;
      return isEq(a, true, vtkOM::MIDPOINT);
    } });
  return k;
}

/// The best (lowest-RMSE) result of `pick` with time <= budget; null if none.
const Result* BestWithin(const std::vector<Result>& rs, double budget, std::function<bool(const Result&)> pick)
{
  const Result* best = nullptr;
  for (const Result& r : rs)
  {
    if (pick(r) && r.MedianMs <= budget && (!best || r.Err.Rmse < best->Err.Rmse))
    {
      best = &r;
    }
  }
  return best;
}

/// The fastest result of `pick` with RMSE <= target; null if none.
const Result* FastestBelow(const std::vector<Result>& rs, double target, std::function<bool(const Result&)> pick)
{
  const Result* best = nullptr;
  for (const Result& r : rs)
  {
    if (pick(r) && r.Err.Rmse <= target && (!best || r.MedianMs < best->MedianMs))
    {
      best = &r;
    }
  }
  return best;
}

std::string Cell(const Result* r, bool withTime)
{
  if (!r)
  {
    return "none";
  }
  std::string s = Sci(r->Err.Rmse);
  if (withTime)
  {
    s = Fmt("%.1f ms", r->MedianMs) + ", RMSE " + s;
  }
  return s + " (" + r->C.Label() + ")";
}

void WriteSummary(const std::vector<SceneOutcome>& outcomes, const std::string& path,
  const std::string& header, bool print)
{
  std::ostringstream md;
  md << header;
  if (!GLRenderer.empty())
  {
    md << "- OpenGL renderer of the windows (vtkGPUVolumeRayCastMapper runs on it): " << GLRenderer << "\n";
  }
  auto oursFloat = [](const Result& r) { return r.C.K == Kind::RayCaster; };
  auto oursWin = [](const Result& r) { return r.C.K == Kind::OursWindow; };
  auto fixedPoint = [](const Result& r) { return r.C.K == Kind::FixedPoint || r.C.K == Kind::FixedPointDefault; };
  auto gpuPick = [](const Result& r) { return r.C.K == Kind::Gpu || r.C.K == Kind::GpuDefault; };
  auto vtkPick = [](const Result& r) { return !r.C.Ours(); };
  for (const SceneOutcome& o : outcomes)
  {
    const std::vector<Result>& rs = o.Results;
    md << "\n## " << o.Scene.Title << "\n\n"
       << o.Scene.Description << "\n\n"
       << "- Reference: " << o.ReferenceNote << ".\n"
       << "- 8-bit rounding of the reference against itself (the floor of every window "
          "read-back): RMSE "
       << Sci(o.Floor.Rmse) << ", max " << Sci(o.Floor.MaxAbs) << ".\n"
       << "- Load average (1, 5, 15 min) before " << o.LoadBefore << ", after " << o.LoadAfter
       << "; the scene took " << Fmt("%.0f", o.Seconds) << " s.\n"
       << "- Contention check (process CPU time / wall time of each timed frame, of "
       << voex::LogicalCpuCount() << " cores): ray caster " << o.CasterTiming << "; window "
       << (o.WindowTiming.empty() ? std::string("not run") : o.WindowTiming) << ".\n"
       << "- Plots: `" << o.Scene.Name << "-rmse.png`, `" << o.Scene.Name << "-maxabs.png`.\n";

    // Against each VTK configuration: the target.
    bool haveVtk = false;
    for (const Result& r : rs)
    {
      haveVtk = haveVtk || !r.C.Ours();
    }
    if (haveVtk)
    {
      md << "\n### Against each VTK mapper configuration (the target)\n\n"
         << "\"Ours, window\" is vtkOpticalModelVolumeMapper in the same window with the same "
            "8-bit read-back (like for like); \"ours, float\" is the window-free ray caster.\n\n"
         << "| VTK mapper, step (voxels) | ms | RMSE | ours, window: best RMSE within that time | "
            "ours, window: fastest at <= that RMSE | speed-up | ours, float: best RMSE within that "
            "time | ours, float: fastest at <= that RMSE | speed-up | target holds (window) |\n"
         << "|---|---:|---:|---|---|---:|---|---|---:|---|\n";
      for (const Result& v : rs)
      {
        if (v.C.Ours())
        {
          continue;
        }
        const Result* wBest = BestWithin(rs, v.MedianMs, oursWin);
        const Result* wFast = FastestBelow(rs, v.Err.Rmse, oursWin);
        const Result* fBest = BestWithin(rs, v.MedianMs, oursFloat);
        const Result* fFast = FastestBelow(rs, v.Err.Rmse, oursFloat);
        const bool lower = wBest && wBest->Err.Rmse < v.Err.Rmse;
        const bool faster = wFast && wFast->MedianMs < v.MedianMs;
        md << "| " << VtkShortName(v.C.K) << ", "
           << (v.C.StepVoxels > 0 ? StepName(v.C.StepVoxels) : std::string("defaults")) << " | " << Fmt("%.1f", v.MedianMs) << " | " << Sci(v.Err.Rmse)
           << " | " << Cell(wBest, false) << " | " << Cell(wFast, true) << " | "
           << (wFast ? Fmt("%.2fx", v.MedianMs / wFast->MedianMs) : "-") << " | "
           << Cell(fBest, false) << " | " << Cell(fFast, true) << " | "
           << (fFast ? Fmt("%.2fx", v.MedianMs / fFast->MedianMs) : "-") << " | "
           << (lower && faster ? "yes"
                 : std::string("NO") + (lower ? "" : ": not lower error at equal time") +
                   (faster ? "" : (lower ? ": " : "; ") + std::string("not faster at equal error")))
           << " |\n";
      }
    }

    // AUTO at several target errors, beside VTK's mappers at their defaults.
    bool haveAuto = false;
    for (const Result& r : rs)
    {
      haveAuto = haveAuto || IsAuto(r.C.K);
    }
    if (haveAuto)
    {
      md << "\n### AUTO at several target errors\n\n"
         << "TargetError bounds the largest absolute error of a displayed channel; the realised "
            "errors are against this scene's reference (the converged emission + absorption "
            "image, AUTO's default full model). Float: vtkOpticalModelRayCaster (its "
            "ErrorEstimate output off); window: vtkOpticalModelVolumeMapper, 8-bit read-back.\n\n"
         << "| target | plan (float) | plan's estimate | float ms | float RMSE | float max abs | "
            "max abs / target | window ms | window RMSE | window max abs |\n"
         << "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
      for (const Result& a : rs)
      {
        if (a.C.K != Kind::Auto)
        {
          continue;
        }
        Config wc = a.C;
        wc.K = Kind::AutoWindow;
        const Result* w = Find(rs, wc);
        md << "| " << Fmt("%g", a.C.Target) << " | " << a.Plan << " | "
           << (a.PlanEstimate >= 0 ? Sci(a.PlanEstimate) : "-") << " | " << Fmt("%.1f", a.MedianMs) << " | "
           << Sci(a.Err.Rmse) << " | " << Sci(a.Err.MaxAbs) << " | " << Fmt("%.2f", a.Err.MaxAbs / a.C.Target)
           << " | " << (w ? Fmt("%.1f", w->MedianMs) : "-") << " | " << (w ? Sci(w->Err.Rmse) : "-") << " | "
           << (w ? Sci(w->Err.MaxAbs) : "-") << " |\n";
      }
      auto autoWin = [](const Result& r) { return r.C.K == Kind::AutoWindow; };
      md << "\n| VTK mapper at its defaults | SampleDistance setting (world) | ms | RMSE | max abs | AUTO in "
            "window: best RMSE within that time | AUTO in window: fastest at <= that RMSE | speed-up |\n"
         << "|---|---:|---:|---:|---:|---|---|---:|\n";
      for (const Result& v : rs)
      {
        if (v.C.K != Kind::FixedPointDefault && v.C.K != Kind::GpuDefault)
        {
          continue;
        }
        const Result* best = BestWithin(rs, v.MedianMs, autoWin);
        const Result* fast = FastestBelow(rs, v.Err.Rmse, autoWin);
        md << "| " << KindName(v.C.K) << " | " << Fmt("%.4g", v.SampleDistance) << " | "
           << Fmt("%.1f", v.MedianMs) << " | " << Sci(v.Err.Rmse) << " | " << Sci(v.Err.MaxAbs) << " | "
           << Cell(best, false) << " | " << Cell(fast, true) << " | "
           << (fast ? Fmt("%.2fx", v.MedianMs / fast->MedianMs) : "-") << " |\n";
      }
    }

    // Time budgets.
    md << "\n### Best RMSE within a time budget\n\n"
       << "| budget (ms) | ours, float | ours, window | vtkFixedPointVolumeRayCastMapper | "
          "vtkGPUVolumeRayCastMapper |\n|---:|---|---|---|---|\n";
    for (double budget : { 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0 })
    {
      const Result* a = BestWithin(rs, budget, oursFloat);
      const Result* b = BestWithin(rs, budget, oursWin);
      const Result* c = BestWithin(rs, budget, fixedPoint);
      const Result* d = BestWithin(rs, budget, gpuPick);
      if (!a && !b && !c && !d)
      {
        continue;
      }
      md << "| " << budget << " | " << Cell(a, false) << " | " << Cell(b, false) << " | "
         << Cell(c, false) << " | " << Cell(d, false) << " |\n";
    }

    // Error targets.
    md << "\n### Fastest setting for a given RMSE\n\n"
       << "| RMSE <= | ours, float | ours, window | VTK's mappers |\n|---:|---|---|---|\n";
    for (double target : { 3e-2, 1e-2, 5e-3, 3e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4 })
    {
      const Result* a = FastestBelow(rs, target, oursFloat);
      const Result* b = FastestBelow(rs, target, oursWin);
      const Result* c = FastestBelow(rs, target, vtkPick);
      md << "| " << Fmt("%g", target) << " | " << Cell(a, true) << " | " << Cell(b, true) << " | "
         << Cell(c, true) << " |\n";
    }

    // Knobs.
    md << "\n### What each knob costs and buys (ratios with / without, geometric mean "
          "(min..max) over matched pairs)\n\n"
       << "| knob | pairs | time ratio | RMSE ratio | max-abs ratio |\n|---|---:|---:|---:|---:|\n";
    for (const Knob& k : Knobs())
    {
      RatioStats t, e, m;
      for (const Result& a : rs)
      {
        Config partner;
        if (!k.Partner(a.C, partner))
        {
          continue;
        }
        const Result* b = Find(rs, partner);
        if (!b)
        {
          continue;
        }
        t.Add(b->MedianMs / a.MedianMs);
        e.Add(b->Err.Rmse / a.Err.Rmse);
        m.Add(b->Err.MaxAbs / a.Err.MaxAbs);
      }
      md << "| " << k.Name << " | " << t.Count << " | " << t.Text() << " | " << e.Text() << " | "
         << m.Text() << " |\n";
    }

    // Pareto fronts.
    for (const char* family : { "ours-float", "ours-window", "vtk" })
    {
      std::vector<const Result*> front;
      for (const Result& r : rs)
      {
        if (r.Pareto && family == std::string(FamilyName(r.C.K)))
        {
          front.push_back(&r);
        }
      }
      if (front.empty())
      {
        continue;
      }
      std::sort(front.begin(), front.end(), [](const Result* a, const Result* b) { return a->MedianMs < b->MedianMs; });
      md << "\n### Pareto front: " << family << "\n\n"
         << "| configuration | ms (min..max) | samples | ns/sample | RMSE | max abs |\n"
         << "|---|---:|---:|---:|---:|---:|\n";
      for (const Result* r : front)
      {
        md << "| " << KindName(r->C.K) << ": " << r->C.Label() << " | " << Fmt("%.1f", r->MedianMs)
           << " (" << Fmt("%.1f", r->MinMs) << ".." << Fmt("%.1f", r->MaxMs) << ") | "
           << (r->Samples >= 0 ? std::to_string(r->Samples) : "-") << " | "
           << (r->NsPerSample() > 0 ? Fmt("%.2f", r->NsPerSample()) : "-") << " | "
           << Sci(r->Err.Rmse) << " | " << Sci(r->Err.MaxAbs) << " |\n";
      }
    }
  }
  std::ofstream out(path);
  out << md.str();
  if (!out)
  {
    std::cerr << "error: could not write " << path << "\n";
  }
  if (print)
  {
    std::cout << md.str();
  }
}

std::vector<std::string> SplitList(const std::string& s)
{
  std::vector<std::string> r;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
  {
    if (!item.empty())
    {
      r.push_back(item);
    }
  }
  return r;
}
} // namespace

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "short", "no-window", "no-caster", "help" });
  if (opt.Has("help"))
  {
    Usage();
    return 0;
  }
  if (!opt.CheckKnown({ "short", "data", "out", "scenes", "parts", "scattering-repeats", "auto-targets", "no-caster", "size", "repeats",
        "reference-fraction", "threads", "no-window", "switch-frames", "min-cores",
        "min-window-cores", "help" }) ||
    !opt.Positional().empty())
  {
    Usage();
    return 2;
  }
  const bool shortRun = opt.Has("short");
  const bool window = !opt.Has("no-window");
  const std::string dataDir = opt.Get("data", voex::DefaultDataDirectory());
  const std::string outDir = opt.Get("out", voex::DefaultOutputDirectory() + "/accuracy");
  const int size = opt.GetInt("size", shortRun ? 128 : 256);
  const int repeats = std::max(opt.GetInt("repeats", 5), 3);
  const double fraction = opt.GetDouble("reference-fraction", shortRun ? 16 : 32);
  const int threads = std::max(opt.GetInt("threads", 0), 0);
  const std::vector<std::string> sceneNames = SplitList(opt.Get("scenes", "analytic,ct,mri"));
  Parts parts;
  parts.Sweep = parts.Auto = parts.Scattering = false;
  bool partsOk = true;
  for (const std::string& p : SplitList(opt.Get("parts", "ea,auto,scattering")))
  {
    if (p != "ea" && p != "auto" && p != "scattering")
    {
      std::cerr << "error: --parts: '" << p << "' is not a part; the parts are: ea, auto, scattering\n";
      partsOk = false;
      continue;
    }
    bool& flag = p == "ea" ? parts.Sweep : p == "auto" ? parts.Auto : parts.Scattering;
    flag = true;
  }
  parts.Caster = !opt.Has("no-caster");
  for (const std::string& t :
    SplitList(opt.Get("auto-targets", shortRun ? "0.1,0.01" : "0.1,0.03,0.01,0.003,0.001,3e-4,1e-4")))
  {
    const double v = std::atof(t.c_str());
    if (!(v > 0))
    {
      std::cerr << "error: --auto-targets: '" << t << "' is not a positive error\n";
      partsOk = false;
    }
    parts.AutoTargets.push_back(v);
  }
  if (size < 16 || !(fraction >= 2) || sceneNames.empty() || !partsOk)
  {
    Usage();
    return 2;
  }
  if (!std::getenv("DISPLAY"))
  {
    std::cerr << "error: no X display (DISPLAY is unset). The plots (VTK charts) and the "
                 "render-window part need one (this VTK is X11 only); run under\n"
                 "  xvfb-run -a -s \"-screen 0 1024x768x24 -noreset\" "
              << argv[0] << " ...\n";
    return 1;
  }
  if (!voex::MakeDirectories(outDir))
  {
    return 1;
  }
  if (!std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    vtkSMPTools::SetBackend("STDThread");
  }

  std::ostringstream header;
  {
    const std::time_t now = std::time(nullptr);
    char date[64];
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    header << "# Accuracy against time: study output\n\n"
           << "Generated by `volumeoptics-accuracy-study" << (shortRun ? " --short" : "") << "` on "
           << date << "; read docs/accuracy.md for the discussion.\n\n"
           << "- Machine: " << voex::CpuModel() << ", nproc " << voex::LogicalCpuCount() << "\n"
           << "- VTK " << voex::VtkVersion()
           << " (" << (VTK_MAJOR_VERSION == 9 && VTK_MINOR_VERSION == 1 ? "Debian 12's release build, libvtk9-dev" : "ParaView 5.11's build")
           << "; VTK's mappers and ours come from it)\n"
           << "- Threads: vtkOpticalModel* " << (threads > 0 ? threads : vtkSMPTools::GetEstimatedNumberOfThreads())
           << " (vtkSMPTools " << vtkSMPTools::GetBackend()
           << "), vtkFixedPointVolumeRayCastMapper its default (vtkMultiThreader, one per core), "
              "llvmpipe "
           << (std::getenv("LP_NUM_THREADS") ? std::getenv("LP_NUM_THREADS") : "its default (one per core)")
           << "\n"
           << "- Image " << size << "x" << size << "; " << repeats
           << " timed rounds after one untimed round (a configuration whose first frame took over "
           << Fmt("%.1f", Result::SlowFrameMs / 1000) << " s: one timed round); every round renders every configuration "
              "once, so the median of a configuration spans the whole run\n"
           << "- Error: linear RGB composited over black, clamped to [0, 1], over all pixels and "
              "channels; window read-backs are 8-bit\n"
           << "- Time: wall ms of caster->Update() (ray caster) or renWin->Render() + glFinish "
              "(window); ns/sample = ms x threads / ray segments\n";
  }
  std::cout << header.str() << std::flush;

  std::vector<SceneOutcome> outcomes;
  bool ok = true;
  for (const std::string& name : parts.Sweep || parts.Auto ? sceneNames : std::vector<std::string>())
  {
    SceneOutcome o;
    SceneSetup& s = o.Scene;
    s.Name = name;
    s.Camera = vtkSmartPointer<vtkCamera>::New();
    if (name == "analytic")
    {
      s.Title = "Analytic scene";
      s.Volume = vostudy::analytic::MakeVolume();
      s.Property = vostudy::analytic::MakeProperty();
      vostudy::analytic::SetupCamera(s.Camera);
      s.Analytic = true;
      s.Description = "64^3 float field (spherical shell + two Gaussian blobs), spacing 1, "
                      "piecewise-linear TFs with a narrow opacity peak (0.012 -> 0.30 -> 0.012 "
                      "over 0.06 of the range), unit distance 1; parallel rays along -z (each "
                      "ray crosses 63 cells).";
    }
    else if (name == "ct")
    {
      s.Title = "CT head";
      s.Volume = voex::ReadCTHead(dataDir);
      s.Property = voex::MakeCTHeadProperty();
      if (s.Volume)
      {
        voex::SetupCTHeadCamera(s.Camera, s.Volume);
      }
      s.Description = "256x256x108 int16, spacing 0.957x0.957x1.5 mm, the examples' skin-and-bone "
                      "TFs (Examples/Common), unit distance 1 mm; the examples' camera (perspective, "
                      "30 degrees, face on).";
    }
    else if (name == "mri")
    {
      s.Title = "MRI head";
      s.Volume = vostudy::mri::ReadVolume(dataDir);
      s.Property = vostudy::mri::MakeProperty();
      if (s.Volume)
      {
        vostudy::mri::SetupCamera(s.Camera, s.Volume);
      }
      s.Description = "brainsmall.den: 128x128x84 uint8, spacing assumed 1x1x1, skin/brain/fat "
                      "TFs, unit distance 1 voxel; perspective, 30 degrees, 40 degrees off the "
                      "face's axis (oblique rays).";
    }
    else
    {
      std::cerr << "error: unknown scene '" << name << "' (analytic, ct, mri)\n";
      ok = false;
      continue;
    }
    if (!s.Volume)
    {
      ok = false;
      continue;
    }
    double spacing[3];
    s.Volume->GetSpacing(spacing);
    s.Voxel = std::min({ spacing[0], spacing[1], spacing[2] });
    if (!RunScene(o, opt, shortRun, parts, size, repeats, fraction, threads, window, outDir))
    {
      ok = false;
      continue;
    }
    Plot(o, outDir, false, repeats);
    Plot(o, outDir, true, repeats);
    outcomes.push_back(o);
    // Written after every scene, so an interrupted run leaves what it measured.
    WriteCsv(outcomes, outDir + "/accuracy.csv");
    WriteSummary(outcomes, outDir + "/summary.md", header.str(), false);
  }
  WriteSummary(outcomes, outDir + "/summary.md", header.str(), true);
  if (parts.Scattering)
  {
    vostudy::scattering::Options so;
    so.DataDir = dataDir;
    so.OutDir = outDir;
    so.Short = shortRun;
    so.Repeats = std::max(opt.GetInt("scattering-repeats", 3), 1);
    so.Threads = threads;
    std::string md;
    ok = vostudy::scattering::Run(so, md) && ok;
    std::ofstream(outDir + "/summary.md", std::ios::app) << md;
    std::cout << md;
  }
  std::cout << "\nwrote " << outDir << "/accuracy.csv, summary.md and the PNGs\n";
  return ok ? 0 : 1;
}
