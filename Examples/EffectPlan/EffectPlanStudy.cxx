// What the effect plan (OpticalModel AUTO) decides on real scenes, what it costs and what
// error it realises: for each scene and target error, the plan chosen, the time of a frame
// under AUTO (plan included), the time of the same settings set by hand (the plan's
// overhead), the time of the full model at a converged setting, the realised error against
// that converged render, and the plan's estimate; and the time the full physical model,
// multiple scattering lit by the sun, would take to get its noise within AUTO's realised
// error (extrapolated from its measured time per path and per-path deviation). The CT head also lit by a sun, with and
// without Phong shading (full model: single scattering). Then, through
// vtkOpticalModelVolumeMapper in an off-screen window, AUTO's frames against the same
// settings set by hand. Writes a Markdown table (stdout and --out FILE) and a CSV beside it.
//
//   volumeoptics-effect-plan-study [--data DIR] [--out docs/effect-plan-table.md]
//                                  [--size 256] [--threads 2] [--repeats 3]
//                                  [--ms-frames 8] [--ms-paths 8]
#include "CTHeadScene.h"
#include "StudyScenes.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkNew.h"
#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "vo/EffectPlan.h" // NoiseQuantile

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

namespace
{

struct StudyScene
{
  std::string Name;
  vtkSmartPointer<vtkImageData> Volume;
  vtkSmartPointer<vtkVolumeProperty> Property;
  vtkNew<vtkCamera> Camera;
  double Voxel = 1; ///< smallest spacing, world units
  int FullModel = vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION;
  bool Lit = false; ///< one directional light (the scattering models read it)
};

/// A copy of `p` with Phong shading on (the single-scattering models' surface variant).
vtkSmartPointer<vtkVolumeProperty> ShadedCopy(vtkVolumeProperty* p)
{
  auto shaded = vtkSmartPointer<vtkVolumeProperty>::New();
  shaded->DeepCopy(p);
  shaded->ShadeOn();
  return shaded;
}

/// The CT head's bone seen as an X-ray plate: opacity of the standard TF, colour black.
vtkSmartPointer<vtkVolumeProperty> DarkCopy(vtkVolumeProperty* p)
{
  auto dark = vtkSmartPointer<vtkVolumeProperty>::New();
  dark->DeepCopy(p);
  vtkNew<vtkColorTransferFunction> black;
  black->AddRGBPoint(-1024, 0, 0, 0);
  black->AddRGBPoint(3000, 0, 0, 0);
  dark->SetColor(black);
  return dark;
}

/// A procedural cloud: a sum of Gaussian puffs on 96^3 points, spacing 1, a faint white
/// haze (opacity up to 0.004 per voxel) -- optically thin.
vtkSmartPointer<vtkImageData> Cloud()
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  const int n = 96;
  img->SetDimensions(n, n, n);
  vtkNew<vtkFloatArray> s;
  s->SetNumberOfTuples(img->GetNumberOfPoints());
  const double puffs[6][4] = { { 40, 48, 50, 14 }, { 58, 46, 44, 12 }, { 48, 56, 52, 10 },
    { 30, 44, 46, 9 }, { 66, 52, 54, 9 }, { 50, 40, 40, 11 } };
  vtkIdType id = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i, ++id)
      {
        double v = 0;
        for (const auto& p : puffs)
        {
          const double r2 = (i - p[0]) * (i - p[0]) + (j - p[1]) * (j - p[1]) + (k - p[2]) * (k - p[2]);
          v += std::exp(-r2 / (2 * p[3] * p[3]));
        }
        s->SetValue(id, static_cast<float>(std::min(v, 1.0)));
      }
  img->GetPointData()->SetScalars(s);
  return img;
}

vtkSmartPointer<vtkVolumeProperty> CloudProperty(double maxOpacity)
{
  auto p = vtkSmartPointer<vtkVolumeProperty>::New();
  vtkNew<vtkPiecewiseFunction> o;
  o->AddPoint(0, 0);
  o->AddPoint(0.2, 0);
  o->AddPoint(1, maxOpacity);
  vtkNew<vtkColorTransferFunction> c;
  c->AddRGBPoint(0, 0.8, 0.85, 0.95);
  c->AddRGBPoint(1, 1, 1, 1);
  p->SetScalarOpacity(o);
  p->SetColor(c);
  p->SetScalarOpacityUnitDistance(1);
  p->SetInterpolationTypeToLinear();
  return p;
}

void CloudCamera(vtkCamera* cam)
{
  cam->SetFocalPoint(47.5, 47.5, 47.5);
  cam->SetPosition(47.5 + 60, 47.5 - 150, 47.5 + 70);
  cam->SetViewUp(0, 0, 1);
  cam->SetViewAngle(30);
}

vtkSmartPointer<vtkOpticalModelRayCaster> Caster(const StudyScene& s, int size, int threads, bool sunlit)
{
  auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  rc->SetInputData(s.Volume);
  rc->SetVolumeProperty(s.Property);
  rc->SetCamera(s.Camera);
  rc->SetOutputSize(size, size);
  rc->SetNumberOfThreads(threads);
  if (sunlit)
  {
    // The sun from the upper left front, irradiance 1, towards the focal point.
    vtkNew<vtkLight> sun;
    const double* f = s.Camera->GetFocalPoint();
    const double* e = s.Camera->GetPosition();
    sun->SetPositional(false);
    sun->SetFocalPoint(f[0], f[1], f[2]);
    sun->SetPosition(e[0] - 0.5 * (e[2] - f[2]), e[1] + 0.5 * (e[2] - f[2]), e[2]);
    sun->SetIntensity(1.0);
    rc->AddLight(sun);
  }
  return rc;
}

/// Median time of `repeats` executions (each forced by Modified), ms.
double TimeMs(vtkOpticalModelRayCaster* rc, int repeats)
{
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r)
  {
    rc->Modified();
    const double t0 = voex::NowMs();
    rc->Update();
    t.push_back(voex::NowMs() - t0);
  }
  return voex::Median(t);
}

/// Largest error of a displayed channel RGB + T B over B in [0, 1], over all pixels.
double MaxDisplayedError(const voex::FloatImage& a, const voex::FloatImage& b)
{
  double worst = 0;
  for (std::size_t p = 0; p < a.Transmittance.size(); ++p)
  {
    const double dt = double(a.Transmittance[p]) - b.Transmittance[p];
    for (int c = 0; c < 3; ++c)
    {
      const double d = double(a.Rgb[3 * p + c]) - b.Rgb[3 * p + c];
      worst = std::max(worst, std::max(std::abs(d), std::abs(d + dt)));
    }
  }
  return worst;
}

const char* ModelName(int m)
{
  static const char* names[] = { "emission only", "absorption only", "emission + absorption",
    "single scattering", "single scattering with shadows", "multiple scattering" };
  return m >= 0 && m <= 5 ? names[m] : "?";
}

/// Median time of `repeats` frames of `renWin` after one unmeasured frame, ms; the first
/// frame's time in `first` (AUTO plans there; later frames reuse the plan).
double TimeFramesMs(vtkRenderWindow* renWin, int repeats, double* first)
{
  std::vector<double> t;
  for (int r = 0; r <= repeats; ++r)
  {
    const double t0 = voex::NowMs();
    renWin->Render();
    renWin->WaitForCompletion();
    const double ms = voex::NowMs() - t0;
    if (r > 0)
    {
      t.push_back(ms);
    }
    else if (first)
    {
      *first = ms;
    }
  }
  return voex::Median(t);
}

/// What the full physical model costs on a scene: multiple scattering (its shadows are
/// part of it) lit by the same sun, measured at `spp` paths per pixel over `frames` seeds.
struct MultipleScatteringCost
{
  double MsPerPath = 0; ///< median frame time per path per pixel, ms
  double Deviation = 0; ///< largest per-path standard deviation of a displayed channel
};

MultipleScatteringCost MeasureMultipleScattering(const StudyScene& s, int size, int threads, int frames, int spp)
{
  auto rc = Caster(s, size, threads, true);
  rc->SetOpticalModel(vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING);
  rc->SetSamplesPerPixel(spp);
  std::vector<voex::FloatImage> images;
  std::vector<double> ms, radianceVariance; // per path, pooled over the frames
  for (int f = 0; f < frames; ++f)
  {
    rc->SetSeed(f + 1);
    const double t0 = voex::NowMs();
    rc->Update();
    ms.push_back(voex::NowMs() - t0);
    images.push_back(voex::FromRayCasterOutput(rc->GetOutput()));
    auto* se = vtkFloatArray::SafeDownCast(rc->GetOutput()->GetPointData()->GetArray("RadianceStdError"));
    radianceVariance.resize(images.back().Rgb.size(), 0.0);
    for (std::size_t i = 0; se && i < radianceVariance.size(); ++i)
    {
      radianceVariance[i] += spp * double(se->GetValue(i)) * se->GetValue(i) / frames;
    }
  }
  MultipleScatteringCost cost;
  cost.MsPerPath = voex::Median(ms) / spp;
  // A displayed channel RGB + T B (B up to 1) deviates by at most the sum of the two
  // deviations: the radiance's from the frames' own standard errors, the transmittance's
  // (not an output array) from its spread over the frames.
  const std::size_t pixels = images[0].Transmittance.size();
  for (std::size_t p = 0; p < pixels; ++p)
  {
    double mean = 0, square = 0;
    for (const auto& img : images)
    {
      mean += img.Transmittance[p] / frames;
      square += double(img.Transmittance[p]) * img.Transmittance[p] / frames;
    }
    const double deviationT = std::sqrt(std::max(square - mean * mean, 0.0) * frames / (frames - 1) * spp);
    for (int c = 0; c < 3; ++c)
    {
      cost.Deviation = std::max(cost.Deviation, std::sqrt(radianceVariance[3 * p + c]) + deviationT);
    }
  }
  return cost;
}

} // namespace

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv);
  if (!opt.CheckKnown({ "data", "out", "size", "threads", "repeats", "ms-frames", "ms-paths" }))
  {
    return 2;
  }
  const std::string data = opt.Get("data", voex::DefaultDataDirectory());
  const std::string out = opt.Get("out", "");
  const int size = opt.GetInt("size", 256), threads = opt.GetInt("threads", 2);
  const int repeats = opt.GetInt("repeats", 3);

  std::vector<std::unique_ptr<StudyScene>> scenes;
  auto ct = voex::ReadCTHead(data);
  if (ct)
  {
    auto s = std::make_unique<StudyScene>();
    s->Name = "CT head, skin and bone";
    s->Volume = ct;
    s->Property = voex::MakeCTHeadProperty();
    voex::SetupCTHeadCamera(s->Camera, ct);
    s->Voxel = 0.9570312;
    auto dark = std::make_unique<StudyScene>();
    dark->Name = "CT head, black (an X-ray)";
    dark->Volume = ct;
    dark->Property = DarkCopy(s->Property);
    voex::SetupCTHeadCamera(dark->Camera, ct);
    dark->Voxel = s->Voxel;
    for (bool shade : { false, true })
    {
      auto lit = std::make_unique<StudyScene>();
      lit->Name = shade ? "CT head, lit and shaded (Phong)" : "CT head, lit";
      lit->Volume = ct;
      lit->Property = shade ? ShadedCopy(s->Property) : voex::MakeCTHeadProperty();
      voex::SetupCTHeadCamera(lit->Camera, ct);
      lit->Voxel = s->Voxel;
      lit->FullModel = vtkOpticalModelVolumeMapper::SINGLE_SCATTERING;
      lit->Lit = true;
      scenes.push_back(std::move(lit));
    }
    scenes.push_back(std::move(s));
    scenes.push_back(std::move(dark));
  }
  auto mri = vostudy::mri::ReadVolume(data);
  if (mri)
  {
    auto s = std::make_unique<StudyScene>();
    s->Name = "MRI head";
    s->Volume = mri;
    s->Property = vostudy::mri::MakeProperty();
    vostudy::mri::SetupCamera(s->Camera, mri);
    scenes.push_back(std::move(s));
  }
  for (double alpha : { 0.0002, 0.05 })
  {
    auto s = std::make_unique<StudyScene>();
    s->Name = alpha < 0.001 ? "cloud, thin haze" : "cloud, dense";
    s->Volume = Cloud();
    s->Property = CloudProperty(alpha);
    CloudCamera(s->Camera);
    scenes.push_back(std::move(s));
  }

  const int msFrames = opt.GetInt("ms-frames", 8), msPaths = opt.GetInt("ms-paths", 8);
  const double zFrame = vo::NoiseQuantile(0.99, 3.0 * size * size);
  std::ostringstream md, csv;
  md << "Machine: " << voex::CpuModel() << ", " << voex::LogicalCpuCount() << " CPUs, load "
     << voex::LoadAverage() << "; VTK " << voex::VtkVersion() << "; " << size << " x " << size
     << ", " << threads << " threads, median of " << repeats << ".\n\n";
  md << "The last three columns: multiple scattering lit by the same sun (the full physical model; its "
        "shadows are part of it), extrapolated from measured numbers: its time per path per pixel "
        "(median of " << msFrames << " frames of " << msPaths << " paths) times the paths per pixel "
        "whose noise at 99 % over the frame's channels (Gaussian, z = " << zFrame << ") is within AUTO's "
        "realised error, from the largest per-path deviation of a displayed channel measured on "
        "those frames; and the same for its noise to be within the target.\n\n";
  md << "| scene | full model | target | model chosen | step (voxels) | AUTO first frame ms (plans) | AUTO next frames ms (plan reused) | same by hand ms | converged full model ms (step) | realised error | estimate | estimate / realised | multiple scattering to AUTO's realised error ms, extrapolated (paths per pixel) | that / AUTO next frames | multiple scattering to the target ms, extrapolated (paths per pixel) |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "scene,full_model,target,model,step_voxels,auto_first_ms,auto_ms,by_hand_ms,converged_ms,realised,estimate,ms_ms_extrapolated,ms_paths,ms_target_ms_extrapolated,ms_target_paths\n";
  const std::vector<double> targets = { 1e-2, 1e-3, 1e-4 };
  for (const auto& s : scenes)
  {
    struct Planned
    {
      double Target, FirstMs, AutoMs, HandMs;
      int Model;
      double Step, Estimate;
      std::string Description;
      voex::FloatImage Image;
    };
    std::vector<Planned> rows;
    double finest = s->Voxel / 32;
    for (double target : targets)
    {
      auto rc = Caster(*s, size, threads, s->Lit);
      rc->SetOpticalModelToAuto();
      rc->SetFullModel(s->FullModel);
      rc->SetTargetError(target);
      rc->ComputeErrorEstimateOff(); // the frame as a mapper renders it
      Planned r;
      r.Target = target;
      r.FirstMs = TimeMs(rc, 1);
      r.AutoMs = TimeMs(rc, repeats);
      vtkOpticalModelEffectPlan* plan = rc->GetLastPlan();
      r.Model = plan->GetOpticalModel();
      r.Step = plan->GetSampleDistance();
      r.Estimate = plan->GetEstimatedTotalError();
      r.Description = plan->GetDescription();
      r.Image = voex::FromRayCasterOutput(rc->GetOutput());
      auto hand = Caster(*s, size, threads, s->Lit);
      hand->SetOpticalModel(r.Model);
      hand->SetSampleDistance(r.Step);
      hand->SetEarlyTerminationError(plan->GetEarlyTerminationError());
      r.HandMs = TimeMs(hand, repeats);
      finest = std::min(finest, r.Step / 4);
      rows.push_back(std::move(r));
    }
    // The converged full model, midpoint at a quarter of the finest planned step (at most
    // 1/32 voxel), no termination; its own error by step doubling (second order: a third of
    // the change; first order with Phong, whose source has kinks: all of it) is printed.
    auto ref = Caster(*s, size, threads, s->Lit);
    ref->SetOpticalModel(s->FullModel);
    ref->SetSampleDistance(finest);
    ref->SetEarlyTerminationError(0);
    const double refMs = TimeMs(ref, 1);
    const voex::FloatImage converged = voex::FromRayCasterOutput(ref->GetOutput());
    ref->SetSampleDistance(2 * finest);
    ref->Update();
    const double refOwn = MaxDisplayedError(voex::FromRayCasterOutput(ref->GetOutput()), converged) /
      (s->Property->GetShade(0) ? 1 : 3);
    const MultipleScatteringCost full = MeasureMultipleScattering(*s, size, threads, msFrames, msPaths);
    for (const Planned& r : rows)
    {
      const double realised = MaxDisplayedError(r.Image, converged);
      // Paths per pixel for the full model's noise to be within AUTO's realised error.
      auto pathsFor = [&](double error) {
        return std::ceil(std::pow(zFrame * full.Deviation / std::max(error, 1e-300), 2.0));
      };
      const double paths = pathsFor(realised), targetPaths = pathsFor(r.Target);
      const double fullMs = paths * full.MsPerPath;
      char row[640];
      std::snprintf(row, sizeof row,
        "| %s | %s | %g | %s | %.3g | %.0f | %.0f | %.0f | %.0f (%.3g voxel, own error %.1e) | %.2e | %.2e | %.1f | %.2g (%.2g) | %.2g | %.2g (%.2g) |\n",
        s->Name.c_str(), ModelName(s->FullModel), r.Target, ModelName(r.Model), r.Step / s->Voxel,
        r.FirstMs, r.AutoMs, r.HandMs, refMs, finest / s->Voxel, refOwn, realised, r.Estimate,
        realised > 0 ? r.Estimate / realised : 0.0, fullMs, paths, fullMs / r.AutoMs,
        targetPaths * full.MsPerPath, targetPaths);
      md << row;
      csv << '"' << s->Name << "\"," << ModelName(s->FullModel) << ',' << r.Target << ','
          << ModelName(r.Model) << ',' << r.Step / s->Voxel << ',' << r.FirstMs << ',' << r.AutoMs
          << ',' << r.HandMs << ',' << refMs << ',' << realised << ',' << r.Estimate << ','
          << fullMs << ',' << paths << ',' << targetPaths * full.MsPerPath << ',' << targetPaths << "\n";
      std::cout << s->Name << " @ " << r.Target << ":\n" << r.Description << std::flush;
    }
  }
  // The mapper in an off-screen window (the scenes without lights: the window's default
  // light would light the scattering ones differently): AUTO against the plan's settings
  // set by hand, median frame times, the first AUTO frame (it plans) apart.
  md << "\nThrough vtkOpticalModelVolumeMapper in an off-screen window, " << size << " x " << size
     << ", target 1e-3, median of " << repeats << " frames after one:\n\n";
  md << "| scene | model chosen | AUTO first frame ms (plans) | AUTO frames ms (plan reused) | same by hand ms | AUTO / by hand |\n";
  md << "|---|---|---|---|---|---|\n";
  for (const auto& s : scenes)
  {
    if (s->Lit)
    {
      continue;
    }
    vtkNew<vtkRenderWindow> renWin;
    renWin->SetSize(size, size);
    renWin->SetMultiSamples(0);
    renWin->SetOffScreenRendering(1);
    vtkNew<vtkRenderer> ren;
    renWin->AddRenderer(ren);
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(s->Volume);
    mapper->SetNumberOfThreads(threads);
    vtkNew<vtkVolume> actor;
    actor->SetMapper(mapper);
    actor->SetProperty(s->Property);
    ren->AddVolume(actor);
    ren->GetActiveCamera()->DeepCopy(s->Camera);
    ren->ResetCameraClippingRange();
    mapper->SetOpticalModelToAuto();
    mapper->SetTargetError(1e-3);
    double firstMs = 0;
    const double autoMs = TimeFramesMs(renWin, repeats, &firstMs);
    vtkOpticalModelEffectPlan* plan = mapper->GetLastPlan();
    const int model = plan->GetOpticalModel();
    mapper->SetOpticalModel(model);
    mapper->SetSampleDistance(plan->GetSampleDistance());
    mapper->SetEarlyTerminationError(plan->GetEarlyTerminationError());
    const double handMs = TimeFramesMs(renWin, repeats, nullptr);
    char row[512];
    std::snprintf(row, sizeof row, "| %s | %s | %.0f | %.0f | %.0f | %.2f |\n", s->Name.c_str(),
      ModelName(model), firstMs, autoMs, handMs, autoMs / handMs);
    md << row;
    csv << "mapper,\"" << s->Name << "\"," << ModelName(model) << ',' << firstMs << ',' << autoMs
        << ',' << handMs << "\n";
  }
  std::cout << "\n" << md.str();
  if (!out.empty())
  {
    std::ofstream(out) << md.str();
    std::ofstream(out + ".csv") << csv.str();
  }
  return 0;
}
