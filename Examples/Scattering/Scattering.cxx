// volumeoptics-scattering: the six optical models on the CT head and on a procedural cloud.
//
// Renders, window-free (vtkOpticalModelRayCaster), emission only, absorption only,
// emission + absorption, single scattering, single scattering with shadows and multiple
// scattering of both scenes at the same image size, writes one PNG per scene and model and
// a markdown table of the cost (median ms per frame over --runs, ray pieces or collisions,
// the load average). For multiple scattering it also measures the error against samples
// per pixel (RMSE against a many-sample reference, whose own variance is subtracted).
//
// Lighting (the scattering models): one directional light (the sun: irradiance 6 on the
// head, 12 on the cloud, times --irradiance-scale), and a uniform sky (background radiance) that multiple scattering
// sees as environment light. The colour TF is the albedo, the opacity TF the extinction.
// Images: pixel = RGB + T * background, clamped to [0, 1], 8 bits, linear (docs images).
#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkNew.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkVersionMacros.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
struct Model
{
  int Id;
  const char* Name;
  const char* File;
};

const Model Models[] = {
  { vtkOpticalModelVolumeMapper::EMISSION_ONLY, "emission only", "emission-only" },
  { vtkOpticalModelVolumeMapper::ABSORPTION_ONLY, "absorption only", "absorption-only" },
  { vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION, "emission + absorption", "emission-absorption" },
  { vtkOpticalModelVolumeMapper::SINGLE_SCATTERING, "single scattering", "single-scattering" },
  { vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS, "single scattering, shadow rays",
    "single-scattering-shadows" },
  { vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING, "multiple scattering", "multiple-scattering" },
};

/// A scene: volume, property (colour = emission or albedo, opacity = extinction), camera,
/// the sky radiance, and the sample distance.
struct SceneSetup
{
  std::string Name, File;
  vtkSmartPointer<vtkImageData> Volume;
  vtkSmartPointer<vtkVolumeProperty> Property;
  vtkNew<vtkCamera> Camera;
  double Sky[3] = { 0, 0, 0 };
  double Step = 1.0;
  double SunFrom[3] = { -1, -1, 1.5 }; ///< where the sun is, from the focal point
  double Irradiance = 6.0;              ///< of the sun
};

/// A procedural cumulus-like cloud: a few overlapping Gaussian puffs, flattened at the
/// bottom, modulated by two octaves of smooth sine noise; density in [0, ~1.5].
vtkSmartPointer<vtkImageData> MakeCloud(int n)
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(n, n, n);
  img->SetSpacing(1.0 / (n - 1), 1.0 / (n - 1), 1.0 / (n - 1));
  vtkNew<vtkFloatArray> d;
  d->SetName("density");
  d->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * n);
  const double puffs[][4] = { { 0.5, 0.5, 0.42, 0.22 }, { 0.33, 0.45, 0.38, 0.15 },
    { 0.66, 0.55, 0.40, 0.16 }, { 0.48, 0.40, 0.60, 0.14 }, { 0.58, 0.62, 0.55, 0.12 } };
  vtkIdType id = 0;
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int i = 0; i < n; ++i, ++id)
      {
        const double x = double(i) / (n - 1), y = double(j) / (n - 1), z = double(k) / (n - 1);
        double v = 0;
        for (const auto& p : puffs)
        {
          const double r2 = (x - p[0]) * (x - p[0]) + (y - p[1]) * (y - p[1]) + (z - p[2]) * (z - p[2]);
          v += std::exp(-r2 / (p[3] * p[3]));
        }
        const double noise = 0.5 + 0.25 * std::sin(23 * x + 3 * std::sin(17 * z)) * std::sin(19 * y + 2 * z) +
          0.125 * std::sin(53 * x + 41 * y) * std::sin(47 * z + 13 * x);
        const double base = z < 0.3 ? std::exp(-(0.3 - z) * (0.3 - z) / 0.002) : 1.0;
        d->SetValue(id, static_cast<float>(std::max(0.0, v * noise * base - 0.15)));
      }
    }
  }
  img->GetPointData()->SetScalars(d);
  return img;
}

void SetupCloud(SceneSetup& s, int n)
{
  s.Name = "procedural cloud";
  s.File = "cloud";
  s.Volume = MakeCloud(n);
  s.Property = vtkSmartPointer<vtkVolumeProperty>::New();
  vtkNew<vtkPiecewiseFunction> opacity; // extinction: up to about 40 per unit (the box)
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(0.05, 0.01);
  opacity->AddPoint(1.5, 0.12);
  vtkNew<vtkColorTransferFunction> albedo;
  albedo->AddRGBPoint(0.0, 0.97, 0.97, 0.97);
  albedo->AddRGBPoint(1.5, 0.97, 0.97, 0.97);
  s.Property->SetScalarOpacity(opacity);
  s.Property->SetColor(albedo);
  s.Property->SetScalarOpacityUnitDistance(0.01);
  s.Property->SetInterpolationTypeToLinear();
#if VTK_VERSION_NUMBER >= VTK_VERSION_CHECK(9, 2, 0)
  s.Property->SetScatteringAnisotropy(0.6); // water droplets scatter forward
#endif
  s.Camera->SetFocalPoint(0.5, 0.5, 0.45);
  s.Camera->SetPosition(0.5, -1.8, 0.75);
  s.Camera->SetViewUp(0, 0, 1);
  s.Camera->SetViewAngle(30);
  s.Sky[0] = 0.25;
  s.Sky[1] = 0.35;
  s.Sky[2] = 0.55;
  s.Step = 0.5 / (n - 1);
  s.SunFrom[0] = -1.5; // from the left, a little behind the cloud, high
  s.SunFrom[1] = 1.0;
  s.SunFrom[2] = 1.5;
  s.Irradiance = 12.0;
}

std::string Fixed(double v, int digits)
{
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

struct Result
{
  voex::FloatImage Image;
  double Ms = 0;
  long long Samples = 0;
};

Result RenderOnce(SceneSetup& s, int model, int size, int spp, int seed, int threads, double scale,
  vtkOpticalModelRayCaster* reuse = nullptr, int shadowMethod = 0)
{
  vtkSmartPointer<vtkOpticalModelRayCaster> rc = reuse;
  if (!rc)
  {
    rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  }
  rc->SetShadowMethod(shadowMethod);
  rc->SetInputData(s.Volume);
  rc->SetVolumeProperty(s.Property);
  rc->SetCamera(s.Camera);
  rc->SetOutputSize(size, size);
  rc->SetSampleDistance(s.Step);
  rc->SetNumberOfThreads(threads);
  rc->SetOpticalModel(model);
  rc->SetSamplesPerPixel(spp);
  rc->SetSeed(seed);
  rc->SetBackgroundRadiance(s.Sky);
  vtkNew<vtkLight> sun; // from the upper left front, travelling towards the focal point
  const double* f = s.Camera->GetFocalPoint();
  sun->SetPositional(false);
  sun->SetFocalPoint(f[0], f[1], f[2]);
  sun->SetPosition(f[0] + s.SunFrom[0], f[1] + s.SunFrom[1], f[2] + s.SunFrom[2]);
  sun->SetIntensity(scale * s.Irradiance);
  rc->RemoveAllLights();
  rc->AddLight(sun);
  Result r;
  const double t0 = voex::NowMs();
  rc->Update();
  r.Ms = voex::NowMs() - t0;
  r.Samples = rc->GetLastNumberOfSamples();
  r.Image = voex::FromRayCasterOutput(rc->GetOutput());
  return r;
}

double Rmse(const voex::FloatImage& a, const voex::FloatImage& b)
{
  double sq = 0;
  for (std::size_t i = 0; i < a.Rgb.size(); ++i)
  {
    sq += (a.Rgb[i] - b.Rgb[i]) * (a.Rgb[i] - b.Rgb[i]);
  }
  return std::sqrt(sq / a.Rgb.size());
}
} // namespace

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "help", "no-head", "no-study" });
  if (opt.Has("help"))
  {
    std::cout << "usage: volumeoptics-scattering [--data DIR] [--output DIR] [--size N] [--runs N]\n"
                 "  [--spp N] [--threads N] [--irradiance-scale F] [--cloud-points N] [--no-head] [--no-study]\n"
                 "Writes DIR/<scene>-<model>.png and DIR/scattering-table.md (default docs/scattering).\n";
    return 0;
  }
  if (!opt.CheckKnown({ "data", "output", "size", "runs", "spp", "threads", "irradiance-scale",
        "cloud-points", "help", "no-head", "no-study" }))
  {
    return 2;
  }
  const std::string dataDir = opt.Get("data", voex::DefaultDataDirectory());
  const std::string outDir = opt.Get("output", std::string(VOLUMEOPTICS_SOURCE_DIR) + "/docs/scattering");
  const int size = opt.GetInt("size", 256), runs = opt.GetInt("runs", 3), spp = opt.GetInt("spp", 16);
  const int threads = opt.GetInt("threads", 0);
  const double irradiance = opt.GetDouble("irradiance-scale", 1.0);
  if (!voex::MakeDirectories(outDir))
  {
    return 1;
  }

  const double black[3] = { 0, 0, 0 };
  std::vector<std::unique_ptr<SceneSetup>> scenes;
  if (!opt.Has("no-head"))
  {
    auto head = std::make_unique<SceneSetup>();
    head->Volume = voex::ReadCTHead(dataDir);
    if (!head->Volume)
    {
      return 1;
    }
    head->Name = "CT head";
    head->File = "ct-head";
    head->Property = voex::MakeCTHeadProperty();
    voex::SetupCTHeadCamera(head->Camera, head->Volume);
    head->Sky[0] = head->Sky[1] = head->Sky[2] = 0.1;
    head->Step = 1.0; // mm: 1.05 samples per voxel along x
    scenes.push_back(std::move(head));
  }
  auto cloud = std::make_unique<SceneSetup>();
  SetupCloud(*cloud, opt.GetInt("cloud-points", 96));
  scenes.push_back(std::move(cloud));

  std::ostringstream table;
  table << "Window-free renders (vtkOpticalModelRayCaster) at " << size << " x " << size
        << ", median of " << runs << " runs; " << spp << " samples per pixel for multiple "
        << "scattering; " << (threads ? std::to_string(threads) : std::string("all")) << " threads on "
        << voex::LogicalCpuCount() << " CPUs (" << voex::CpuModel() << "), VTK " << voex::VtkVersion()
        << ", load average " << voex::LoadAverage() << " at the start.\n\n"
        << "| scene | model | ms / frame | pieces or collisions | ns / piece | image |\n"
        << "|---|---|---:|---:|---:|---|\n";
  for (auto& scene : scenes)
  {
    for (const Model& m : Models)
    {
      std::vector<double> ms;
      Result last;
      for (int r = 0; r < runs; ++r)
      {
        last = RenderOnce(*scene, m.Id, size, spp, 1, threads, irradiance);
        ms.push_back(last.Ms);
      }
      const double median = voex::Median(ms);
      const double* bg = m.Id == vtkOpticalModelVolumeMapper::ABSORPTION_ONLY ? nullptr : scene->Sky;
      const double white[3] = { 1, 1, 1 };
      const bool emissive = m.Id == vtkOpticalModelVolumeMapper::EMISSION_ONLY ||
        m.Id == vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION;
      const std::string png = scene->File + "-" + m.File + ".png";
      voex::WritePNG(voex::ToneMap(last.Image, bg ? (emissive ? black : bg) : white), outDir + "/" + png);
      table << "| " << scene->Name << " | " << m.Name << " | " << Fixed(median, 0) << " | "
            << last.Samples << " | " << Fixed(last.Samples > 0 ? 1e6 * median / last.Samples : 0, 1)
            << " | ![](" << png << ") |\n";
      std::cout << scene->Name << ", " << m.Name << ": " << Fixed(median, 0) << " ms, " << last.Samples
                << " pieces\n";
    }
  }
  // The light volume against shadow rays: time of the first render (which computes the
  // light volume), of a second one (which reuses it), and the error of its image.
  table << "\nSingle scattering with shadows: light volume against shadow rays (same size and step)\n\n"
        << "| scene | shadow rays ms | light volume ms, first render | light volume ms, next render | "
           "RMSE against shadow rays | max abs error | image | error x10 |\n"
        << "|---|---:|---:|---:|---:|---:|---|---|\n";
  for (auto& scene : scenes)
  {
    const Result rays = RenderOnce(*scene, vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS, size,
      spp, 1, threads, irradiance);
    vtkNew<vtkOpticalModelRayCaster> caster;
    const Result first = RenderOnce(*scene, vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS,
      size, spp, 1, threads, irradiance, caster, vtkOpticalModelVolumeMapper::LIGHT_VOLUME);
    caster->Modified();
    const Result next = RenderOnce(*scene, vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS,
      size, spp, 1, threads, irradiance, caster, vtkOpticalModelVolumeMapper::LIGHT_VOLUME);
    const voex::ImageError e = voex::CompareFloat(next.Image, rays.Image);
    const std::string png = scene->File + "-single-scattering-light-volume.png";
    const std::string err = scene->File + "-light-volume-error.png";
    voex::WritePNG(voex::ToneMap(next.Image, scene->Sky), outDir + "/" + png);
    voex::WritePNG(voex::ErrorMap(voex::ToneMap(next.Image, black), rays.Image, 10.0), outDir + "/" + err);
    table << "| " << scene->Name << " | " << Fixed(rays.Ms, 0) << " | " << Fixed(first.Ms, 0) << " | "
          << Fixed(next.Ms, 0) << " | " << Fixed(e.Rmse, 5) << " | " << Fixed(e.MaxAbs, 4) << " | ![](" << png
          << ") | ![](" << err << ") |\n";
  }
  table << "\nEmission only and emission + absorption read the colour TF as emitted radiance "
           "(shown over black); absorption only is shown over white; the scattering models "
           "over their sky. Load average at the end: "
        << voex::LoadAverage() << ".\n";

  if (!opt.Has("no-study"))
  {
    // Multiple scattering of the cloud: error against samples per pixel and time.
    SceneSetup& c = *scenes.back();
    const int studySize = std::max(size / 4, 16), refSpp = 1024;
    const Result ref = RenderOnce(c, vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING, studySize,
      refSpp, 12345, threads, irradiance);
    table << "\nMultiple scattering of the cloud at " << studySize << " x " << studySize
          << ": RMSE of the radiance against a " << refSpp << "-sample reference (another seed; "
          << "its own noise, about RMSE(1) / 32, is included)\n\n"
          << "| samples per pixel | RMSE | ms |\n|---:|---:|---:|\n";
    for (int n = 1; n <= 256; n *= 4)
    {
      const Result r = RenderOnce(c, vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING, studySize, n,
        n, threads, irradiance);
      table << "| " << n << " | " << Fixed(Rmse(r.Image, ref.Image), 5) << " | " << Fixed(r.Ms, 0) << " |\n";
    }
  }
  std::ofstream(outDir + "/scattering-table.md") << table.str();
  std::cout << table.str();
  return 0;
}
