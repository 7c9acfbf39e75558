// The scattering part of the accuracy study (issue 9); see ScatteringStudy.h.
//
// Single scattering (deterministic): error against time as the sample distance falls, each
// method against a converged reference of its model, rendered with shadow rays for both
// shadow methods (they are two ways of computing one model). The reference's own error is
// measured by step doubling (the reference against the next coarser step), as the
// emission + absorption part does. Multiple scattering (Monte Carlo): RMSE against a
// many-sample reference of another seed, the reference's own variance subtracted, against
// samples per pixel and time. Errors are of the linear RGB radiance, not clamped (the
// scattering images go above 1 where the light is bright; clamping would bias the N^-1/2
// law).
#include "ScatteringStudy.h"

#include "CTHeadScene.h"
#include "StudyPlot.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkNew.h"
#include "vtkOpenDXReader.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkVersionMacros.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

namespace vostudy
{
namespace scattering
{
namespace
{
using vtkOM = vtkOpticalModelVolumeMapper;

std::string Num(const char* format, double v)
{
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string Step(double voxels)
{
  return voxels >= 1 ? Num("%g", voxels) : "1/" + Num("%g", 1.0 / voxels);
}

/// A scene of this part and what it sweeps.
struct Scene
{
  std::string Name, Title, Description, LightNote;
  vtkSmartPointer<vtkImageData> Volume;
  vtkSmartPointer<vtkVolumeProperty> Property;
  vtkNew<vtkCamera> Camera;
  double Voxel = 1;                     ///< smallest spacing (world units)
  double LightFrom[3] = { -1, -1, 1.5 }; ///< direction from the focal point to the light
  double Irradiance = 6;                ///< of the directional light (radiance units)
  int Size = 64;                        ///< image width = height
  std::vector<double> Steps;            ///< single scattering, voxels
  std::vector<double> ShadowSteps;      ///< single scattering with shadows, voxels
  double ReferenceStep = 1.0 / 16;      ///< single scattering's reference, voxels
  double ShadowReferenceStep = 1.0 / 8; ///< with shadows (shadow rays cost the step squared)
  std::vector<int> Spp;                 ///< multiple scattering
  int ReferenceSpp = 1024;
};

/// One directional light from LightFrom, as vtkLight defines one: travelling from its
/// position towards its focal point.
vtkSmartPointer<vtkLight> MakeLight(const Scene& s)
{
  auto light = vtkSmartPointer<vtkLight>::New();
  const double* f = s.Camera->GetFocalPoint();
  light->SetPositional(false);
  light->SetFocalPoint(f[0], f[1], f[2]);
  light->SetPosition(f[0] + s.LightFrom[0], f[1] + s.LightFrom[1], f[2] + s.LightFrom[2]);
  light->SetIntensity(s.Irradiance);
  light->SetColor(1, 1, 1);
  return light;
}

bool SetupCTHead(Scene& s, const std::string& dataDir, bool shortRun)
{
  s.Volume = voex::ReadCTHead(dataDir);
  if (!s.Volume)
  {
    return false;
  }
  s.Name = "ct";
  s.Title = "CT head";
  s.Property = voex::MakeCTHeadProperty(); // its colour TF (<= 1) is read as the albedo
  voex::SetupCTHeadCamera(s.Camera, s.Volume);
  s.Description = "the examples' CT head, TFs and camera (colour TF read as the albedo, "
                  "isotropic phase function)";
  s.LightNote = "one directional light from the viewer's upper left (direction to the light "
                "(-1, -1, 1.5) from the focal point: image left, towards the viewer, up), "
                "irradiance 6";
  s.Size = shortRun ? 32 : 64;
  s.Steps = { 4, 2, 1, 0.5, 0.25 };
  s.ShadowSteps = { 4, 2, 1, 0.5 };
  s.ReferenceStep = 1.0 / 16;
  s.ShadowReferenceStep = 0.25;
  s.Spp = shortRun ? std::vector<int>{ 1, 4, 16 } : std::vector<int>{ 1, 2, 4, 8, 16, 32, 64, 128, 256 };
  s.ReferenceSpp = shortRun ? 256 : 1024;
  return true;
}

/// The storm simulation's cloud water (OpenDX's sample data, 25 x 14 x 8 points on a
/// 100 x 30 x 54 km box): a real cloud, small enough for fine steps.
bool SetupStorm(Scene& s, const std::string& dataDir, bool shortRun)
{
  const std::string path = dataDir + "/storm/cloudwater.dx";
  if (!std::ifstream(path))
  {
    std::cerr << "error: " << path << " is missing (scripts/fetch-data.sh fetches it)\n";
    return false;
  }
  vtkNew<vtkOpenDXReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  s.Volume = vtkSmartPointer<vtkImageData>::New();
  s.Volume->ShallowCopy(reader->GetOutput());
  if (!s.Volume->GetPointData()->GetScalars())
  {
    std::cerr << "error: no scalars in " << path << "\n";
    return false;
  }
  s.Name = "storm";
  s.Title = "Storm cloud water";
  s.Property = vtkSmartPointer<vtkVolumeProperty>::New();
  vtkNew<vtkPiecewiseFunction> opacity; // per km of cloud: extinction up to 0.9 / km
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(0.02, 0.0);
  opacity->AddPoint(0.1, 0.05);
  opacity->AddPoint(1.0, 0.3);
  opacity->AddPoint(4.2, 0.6);
  vtkNew<vtkColorTransferFunction> albedo;
  albedo->AddRGBPoint(0.0, 0.95, 0.95, 0.95);
  albedo->AddRGBPoint(4.2, 0.95, 0.95, 0.95);
  s.Property->SetScalarOpacity(opacity);
  s.Property->SetColor(albedo);
  s.Property->SetScalarOpacityUnitDistance(1000); // m
  s.Property->SetInterpolationTypeToLinear();
#if VTK_VERSION_NUMBER >= VTK_VERSION_CHECK(9, 2, 0)
  s.Property->SetScatteringAnisotropy(0.6); // water droplets scatter forward
  const char* phase = "Henyey-Greenstein g = 0.6";
#else
  const char* phase = "isotropic phase function (this VTK has no ScatteringAnisotropy)";
#endif
  // The camera frames the cloud (the points above the opacity TF's first non-zero node):
  // the cloud fills a small part of the simulation's box.
  double b[6] = { 1e300, -1e300, 1e300, -1e300, 1e300, -1e300 };
  vtkDataArray* water = s.Volume->GetPointData()->GetScalars();
  for (vtkIdType p = 0; p < water->GetNumberOfTuples(); ++p)
  {
    if (water->GetComponent(p, 0) > 0.02)
    {
      double x[3];
      s.Volume->GetPoint(p, x);
      for (int a = 0; a < 3; ++a)
      {
        b[2 * a] = std::min(b[2 * a], x[a]);
        b[2 * a + 1] = std::max(b[2 * a + 1], x[a]);
      }
    }
  }
  if (b[0] > b[1])
  {
    s.Volume->GetBounds(b);
  }
  const double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  // From the front, a little to the side and 35 degrees above (y is up); the cloud's widest
  // side about fills the 30-degree view.
  const double half = 0.5 * std::max({ b[1] - b[0], b[3] - b[2], b[5] - b[4] });
  double dir[3] = { 0.3, 0.8, 1.0 };
  const double n = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  const double distance = half + 0.9 * half / std::tan(15.0 * 3.14159265358979323846 / 180.0);
  s.Camera->SetFocalPoint(c);
  s.Camera->SetPosition(c[0] + distance * dir[0] / n, c[1] + distance * dir[1] / n, c[2] + distance * dir[2] / n);
  s.Camera->SetViewUp(0, 1, 0);
  s.Camera->SetViewAngle(30);
  s.Description = std::string("OpenDX's cloudwater.dx (25 x 14 x 8 float, 4.2 x 2.2 x 4.2 km "
                              "spacing, y up), read with vtkOpenDXReader; albedo 0.95, ") +
    phase + ", opacity 0.05-0.6 per km (0.1-4.2 g/kg)";
  s.LightFrom[0] = -0.5; // the sun high on the left, behind the storm: forward scattering
  s.LightFrom[1] = 0.8;  // towards the camera (the silver lining)
  s.LightFrom[2] = -1.0;
  s.Irradiance = 30;
  s.LightNote = "one directional light (the sun) high on the left behind the storm "
                "(direction to the light (-0.5, 0.8, -1) from the focal point, y up, the camera "
                "at +z), irradiance 30";
  double spacing[3];
  s.Volume->GetSpacing(spacing);
  s.Voxel = std::min({ spacing[0], spacing[1], spacing[2] });
  s.Size = shortRun ? 32 : 128;
  s.Steps = shortRun ? std::vector<double>{ 1, 0.5 } : std::vector<double>{ 2, 1, 0.5, 0.25, 0.125 };
  s.ShadowSteps = shortRun ? std::vector<double>{ 1, 0.5 } : std::vector<double>{ 2, 1, 0.5, 0.25 };
  s.ReferenceStep = shortRun ? 0.125 : 1.0 / 32;
  s.ShadowReferenceStep = shortRun ? 0.25 : 1.0 / 16;
  s.Spp = shortRun ? std::vector<int>{ 1, 4, 16 } : std::vector<int>{ 1, 2, 4, 8, 16, 32, 64, 128, 256 };
  s.ReferenceSpp = shortRun ? 256 : 1024;
  return true;
}

/// One configuration and what it measured.
struct Row
{
  std::string Model;  ///< "single scattering", "shadow rays", "light volume", "multiple scattering"
  double StepVoxels = 0;
  int Spp = 0;        ///< multiple scattering only
  double FirstMs = 0; ///< the first frame (the light volume is computed in it)
  double MedianMs = 0;
  int Frames = 0;
  long long Samples = 0;
  double Rmse = 0, MaxAbs = 0;
};

struct Image
{
  std::vector<float> Rgb;
  double MeanVariance = 0; ///< mean over values of RadianceStdError^2 (multiple scattering)
};

Image Read(vtkOpticalModelRayCaster* caster)
{
  Image img;
  vtkImageData* out = caster->GetOutput();
  vtkDataArray* radiance = out->GetPointData()->GetArray("Radiance");
  vtkDataArray* stdError = out->GetPointData()->GetArray("RadianceStdError");
  const vtkIdType n = radiance ? radiance->GetNumberOfTuples() : 0;
  img.Rgb.resize(3 * n);
  double var = 0;
  for (vtkIdType p = 0; p < n; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      img.Rgb[3 * p + c] = static_cast<float>(radiance->GetComponent(p, c));
      const double e = stdError ? stdError->GetComponent(p, c) : 0;
      var += e * e;
    }
  }
  img.MeanVariance = n > 0 ? var / (3.0 * n) : 0;
  return img;
}

/// RMSE and max abs difference of the RGB radiance; `subtractVariance` (the reference's
/// own mean variance) is taken off the mean square, as an independent reference adds it.
void Compare(const Image& a, const Image& ref, double subtractVariance, Row& row)
{
  double sq = 0, mx = 0;
  for (std::size_t i = 0; i < a.Rgb.size() && i < ref.Rgb.size(); ++i)
  {
    const double d = static_cast<double>(a.Rgb[i]) - ref.Rgb[i];
    sq += d * d;
    mx = std::max(mx, std::abs(d));
  }
  const double mse = a.Rgb.empty() ? 0 : sq / a.Rgb.size();
  row.Rmse = std::sqrt(std::max(mse - subtractVariance, 0.0));
  row.MaxAbs = mx;
}

/// A ray caster set up for the scene, its light and the model.
void Configure(vtkOpticalModelRayCaster* caster, const Scene& s, int model, int shadowMethod,
  double stepVoxels, int spp, int seed, int threads)
{
  caster->SetInputData(s.Volume);
  caster->SetVolumeProperty(s.Property);
  caster->SetCamera(s.Camera);
  caster->SetOutputSize(s.Size, s.Size);
  caster->SetNumberOfThreads(threads);
  caster->SetOpticalModel(model);
  caster->SetShadowMethod(shadowMethod);
  caster->SetSampleDistance(stepVoxels * s.Voxel);
  caster->SetEarlyTerminationError(0); // converged references: nothing cut
  caster->SetSamplesPerPixel(spp);
  caster->SetSeed(seed);
  caster->RemoveAllLights();
  caster->AddLight(MakeLight(s));
}

/// Renders once for the image (timed: the first frame) and then up to `repeats` - 1 more
/// timed frames while the frames take under a second each; the median of all is the time.
Image Measure(vtkOpticalModelRayCaster* caster, int repeats, Row& row)
{
  std::vector<double> ms;
  double t0 = voex::NowMs();
  caster->Modified();
  caster->Update();
  ms.push_back(voex::NowMs() - t0);
  row.FirstMs = ms.back();
  Image img = Read(caster);
  row.Samples = static_cast<long long>(caster->GetLastNumberOfSamples());
  // A light volume is kept between frames: the later frames show the cost of reusing it.
  const bool reuse = caster->GetShadowMethod() == vtkOM::LIGHT_VOLUME &&
    caster->GetOpticalModel() == vtkOM::SINGLE_SCATTERING_SHADOWS;
  const int frames = ms.back() < 1000 || reuse ? repeats : 1;
  for (int f = 1; f < frames + (reuse ? 1 : 0); ++f)
  {
    t0 = voex::NowMs();
    caster->Modified();
    caster->Update();
    ms.push_back(voex::NowMs() - t0);
  }
  if (reuse && ms.size() > 1)
  {
    ms.erase(ms.begin()); // the reuse time; FirstMs keeps the first
  }
  row.MedianMs = voex::Median(ms);
  row.Frames = static_cast<int>(ms.size());
  return img;
}

struct Outcome
{
  std::string Notes; ///< markdown list of the references and their own errors
  std::vector<Row> Rows;
  double SppSlope = 0; ///< least-squares log-log slope of RMSE against samples per pixel
};

double LogLogSlope(const std::vector<Row>& rows)
{
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const Row& r : rows)
  {
    if (r.Spp > 0 && r.Rmse > 0)
    {
      const double x = std::log(r.Spp), y = std::log(r.Rmse);
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      ++n;
    }
  }
  return n >= 2 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : 0;
}

Outcome RunScene(Scene& s, const Options& opt)
{
  Outcome out;
  std::cout << "\n## scattering: " << s.Title << " (" << s.Size << "x" << s.Size << ")\n" << std::flush;
  vtkNew<vtkOpticalModelRayCaster> caster;
  const int threads = opt.Threads;

  // --- Single scattering, no shadows, and its reference.
  const double black[3] = { 0, 0, 0 };
  auto reference = [&](int model, double step, const char* what, const char* file) {
    Row r, coarse;
    Configure(caster, s, model, vtkOM::SHADOW_RAYS, step, 1, 1, threads);
    const Image ref = Measure(caster, 1, r);
    voex::WritePNG(voex::ToneMap(voex::FromRayCasterOutput(caster->GetOutput()), black),
      opt.OutDir + "/" + s.Name + "-" + file + "-reference.png");
    Configure(caster, s, model, vtkOM::SHADOW_RAYS, 2 * step, 1, 1, threads);
    const Image twice = Measure(caster, 1, coarse);
    Compare(twice, ref, 0, coarse);
    std::ostringstream line;
    line << "- " << what << " reference: step 1/" << Num("%g", 1 / step) << " voxel (" << Num("%.4g", step * s.Voxel)
         << " world units), EarlyTerminationError 0, " << Num("%.0f", r.FirstMs)
         << " ms; step doubling: step 1/" << Num("%g", 0.5 / step) << " differs from it by RMSE "
         << Num("%.2e", coarse.Rmse) << " (max " << Num("%.2e", coarse.MaxAbs)
         << "); a second-order rule leaves the reference about a third of that (1/(2^2 - 1)).\n";
    out.Notes += line.str();
    std::cout << line.str() << std::flush;
    return ref;
  };
  const Image ssRef = reference(vtkOM::SINGLE_SCATTERING, s.ReferenceStep, "Single scattering", "ss");
  for (double step : s.Steps)
  {
    Row r;
    r.Model = "single scattering";
    r.StepVoxels = step;
    Configure(caster, s, vtkOM::SINGLE_SCATTERING, vtkOM::SHADOW_RAYS, step, 1, 1, threads);
    Compare(Measure(caster, opt.Repeats, r), ssRef, 0, r);
    out.Rows.push_back(r);
  }
  // --- With shadows: shadow rays and the light volume against one reference (shadow rays).
  const Image shRef =
    reference(vtkOM::SINGLE_SCATTERING_SHADOWS, s.ShadowReferenceStep, "Single scattering with shadows", "ss-shadows");
  for (int method : { vtkOM::SHADOW_RAYS, vtkOM::LIGHT_VOLUME })
  {
    for (double step : s.ShadowSteps)
    {
      Row r;
      r.Model = method == vtkOM::SHADOW_RAYS ? "shadow rays" : "light volume";
      r.StepVoxels = step;
      // A new caster per light-volume configuration: its first frame pays for the volume.
      vtkNew<vtkOpticalModelRayCaster> own;
      vtkOpticalModelRayCaster* c = method == vtkOM::LIGHT_VOLUME ? own.Get() : caster.Get();
      Configure(c, s, vtkOM::SINGLE_SCATTERING_SHADOWS, method, step, 1, 1, threads);
      Compare(Measure(c, opt.Repeats, r), shRef, 0, r);
      out.Rows.push_back(r);
      std::cout << r.Model << ", step " << Step(step) << ": " << Num("%.0f", r.MedianMs) << " ms, RMSE "
                << Num("%.2e", r.Rmse) << "\n" << std::flush;
    }
  }
  // --- Multiple scattering against samples per pixel (step 1 voxel: delta tracking does
  // not use it; it sets the majorant grid's and the estimators' lookups only).
  Row refRow;
  Configure(caster, s, vtkOM::MULTIPLE_SCATTERING, vtkOM::SHADOW_RAYS, 1, s.ReferenceSpp, 987654, threads);
  const Image msRef = Measure(caster, 1, refRow);
  voex::WritePNG(voex::ToneMap(voex::FromRayCasterOutput(caster->GetOutput()), black),
    opt.OutDir + "/" + s.Name + "-ms-reference.png");
  for (int spp : s.Spp)
  {
    Row r;
    r.Model = "multiple scattering";
    r.StepVoxels = 1;
    r.Spp = spp;
    Configure(caster, s, vtkOM::MULTIPLE_SCATTERING, vtkOM::SHADOW_RAYS, 1, spp, spp, threads);
    Compare(Measure(caster, opt.Repeats, r), msRef, msRef.MeanVariance, r);
    out.Rows.push_back(r);
    std::cout << "multiple scattering, " << spp << " spp: " << Num("%.0f", r.MedianMs) << " ms, RMSE "
              << Num("%.2e", r.Rmse) << "\n" << std::flush;
  }
  std::vector<Row> ms;
  for (const Row& r : out.Rows)
  {
    if (r.Spp > 0)
    {
      ms.push_back(r);
    }
  }
  out.SppSlope = LogLogSlope(ms);
  out.Notes += "- Multiple scattering reference: " + std::to_string(s.ReferenceSpp) +
    " samples per pixel (seed 987654; each row uses its spp as seed), " + Num("%.0f", refRow.FirstMs) +
    " ms; its own standard error (RadianceStdError, RMS over values) " + Num("%.2e", std::sqrt(msRef.MeanVariance)) +
    ", whose square is subtracted from every mean square error.\n";
  return out;
}

void PlotScene(const Scene& s, const Outcome& o, const std::string& outDir)
{
  using vostudy::PlotSeries;
  struct Style
  {
    const char* Model;
    const char* Label;
    unsigned char Rgb[3];
    int Marker;
  };
  const Style styles[] = {
    { "single scattering", "single scattering (finer steps to the right)", { 31, 119, 180 }, 4 },
    { "shadow rays", "with shadows: shadow rays", { 214, 39, 40 }, 3 },
    { "light volume", "with shadows: light volume (frame reusing it)", { 44, 160, 44 }, 5 },
    { "multiple scattering", "multiple scattering (spp grow to the right)", { 148, 103, 189 }, 2 },
  };
  std::vector<PlotSeries> series;
  for (const Style& st : styles)
  {
    PlotSeries p;
    p.Label = st.Label;
    std::copy(st.Rgb, st.Rgb + 3, p.Rgb);
    p.Marker = st.Marker;
    p.Line = true;
    for (const Row& r : o.Rows)
    {
      if (r.Model == st.Model)
      {
        p.X.push_back(r.MedianMs);
        p.Y.push_back(r.Rmse);
      }
    }
    series.push_back(p);
  }
  {
    PlotSeries p; // the light volume's first frame, which computes the volume
    p.Label = "with shadows: light volume (first frame, computes it)";
    p.Rgb[0] = 44;
    p.Rgb[1] = 160;
    p.Rgb[2] = 44;
    p.Marker = 1;
    p.Line = true;
    p.Dashed = true;
    for (const Row& r : o.Rows)
    {
      if (r.Model == "light volume")
      {
        p.X.push_back(r.FirstMs);
        p.Y.push_back(r.Rmse);
      }
    }
    series.push_back(p);
  }
  const std::string size = std::to_string(s.Size) + "x" + std::to_string(s.Size);
  vostudy::WriteLogLogChart(outDir + "/" + s.Name + "-scattering-time.png",
    s.Title + ", scattering models: RMSE against time (" + size + ")",
    "time per frame (ms, median; " + std::to_string(voex::LogicalCpuCount()) + " cores)",
    "RMSE of linear RGB radiance against the model's reference", series, 1200, 720);

  PlotSeries msSeries, law;
  msSeries.Label = "multiple scattering: RMSE";
  msSeries.Rgb[0] = 148;
  msSeries.Rgb[1] = 103;
  msSeries.Rgb[2] = 189;
  msSeries.Line = true;
  law.Label = "N^-1/2 through the 1-sample point";
  law.Line = true;
  law.Dashed = true;
  law.Marker = 0;
  law.Rgb[0] = law.Rgb[1] = law.Rgb[2] = 90;
  double first = 0;
  for (const Row& r : o.Rows)
  {
    if (r.Spp > 0)
    {
      first = first > 0 ? first : r.Rmse * std::sqrt(r.Spp);
      msSeries.X.push_back(r.Spp);
      msSeries.Y.push_back(r.Rmse);
      law.X.push_back(r.Spp);
      law.Y.push_back(first / std::sqrt(r.Spp));
    }
  }
  vostudy::WriteLogLogChart(outDir + "/" + s.Name + "-ms-spp.png",
    s.Title + ", multiple scattering: RMSE against samples per pixel (" + size + ")",
    "samples per pixel", "RMSE of linear RGB radiance against the reference", { msSeries, law }, 1000, 640);
}
} // namespace

bool Run(const Options& opt, std::string& markdown)
{
  std::vector<std::unique_ptr<Scene>> scenes;
  bool ok = true;
  if (!opt.Short)
  {
    auto ct = std::make_unique<Scene>();
    if (SetupCTHead(*ct, opt.DataDir, opt.Short))
    {
      double spacing[3];
      ct->Volume->GetSpacing(spacing);
      ct->Voxel = std::min({ spacing[0], spacing[1], spacing[2] });
      scenes.push_back(std::move(ct));
    }
    else
    {
      ok = false;
    }
  }
  auto storm = std::make_unique<Scene>();
  if (SetupStorm(*storm, opt.DataDir, opt.Short))
  {
    scenes.push_back(std::move(storm));
  }
  else
  {
    ok = false;
  }

  std::ostringstream md;
  std::ofstream csv(opt.OutDir + "/scattering.csv");
  csv << "scene,model,step_voxels,spp,first_ms,median_ms,frames,samples,rmse,max_abs\n";
  md << "\n## Scattering models (window-free, vtkOpticalModelRayCaster)\n\n"
     << "Errors: RMSE and max abs difference of the linear RGB radiance (not clamped) against "
        "the model's reference; times: wall ms of Update(), the median of up to "
     << opt.Repeats << " frames (one when a frame takes over a second). Load average at the start: "
     << voex::LoadAverage() << ".\n";
  for (auto& sp : scenes)
  {
    Scene& s = *sp;
    const Outcome o = RunScene(s, opt);
    PlotScene(s, o, opt.OutDir);
    md << "\n### " << s.Title << " (" << s.Size << "x" << s.Size << ")\n\n- " << s.Description << ".\n- Light: "
       << s.LightNote << "; black background (no environment light).\n"
       << o.Notes << "- Multiple scattering: log-log slope of RMSE against samples per pixel "
       << Num("%.3f", o.SppSlope) << " (N^-1/2: -0.5).\n- Plots: `" << s.Name << "-scattering-time.png`, `"
       << s.Name << "-ms-spp.png`.\n\n"
       << "| model | step (voxels) | spp | ms (median) | first frame ms | samples | RMSE | max abs |\n"
       << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Row& r : o.Rows)
    {
      md << "| " << r.Model << " | " << Step(r.StepVoxels) << " | " << (r.Spp > 0 ? std::to_string(r.Spp) : "-")
         << " | " << Num("%.1f", r.MedianMs) << " | " << Num("%.1f", r.FirstMs) << " | " << r.Samples << " | "
         << Num("%.3e", r.Rmse) << " | " << Num("%.3e", r.MaxAbs) << " |\n";
      csv << s.Name << "," << r.Model << "," << Num("%g", r.StepVoxels) << "," << r.Spp << ","
          << Num("%.3f", r.FirstMs) << "," << Num("%.3f", r.MedianMs) << "," << r.Frames << "," << r.Samples
          << "," << Num("%.6e", r.Rmse) << "," << Num("%.6e", r.MaxAbs) << "\n";
    }
  }
  md << "\nLoad average at the end: " << voex::LoadAverage() << ".\n";
  markdown = md.str();
  std::ofstream(opt.OutDir + "/scattering.md") << "# Accuracy against time: the scattering models\n"
                                               << markdown;
  return ok;
}

} // namespace scattering
} // namespace vostudy
