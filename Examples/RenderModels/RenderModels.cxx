// volumeoptics-render-models: the CT head under each of N. Max's three optical models.
//
// Renders the standard CT head scene (Examples/Common) with emission only, absorption only
// and emission + absorption, once window-free through vtkOpticalModelRayCaster and once
// through vtkOpticalModelVolumeMapper in a render window, writes the images as PNGs and
// prints a timing table (median ms/frame, ray segments, ns per segment).
//
// Images are tone-mapped by clamping linear radiance to [0, 1] and rounding to 8 bits;
// absorption only (an X-ray of the background) is shown over white, the others over black.
#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace
{
struct Model
{
  int Id;
  const char* Name;
  const char* File;
  double Background[3];
};

const Model Models[] = {
  { vtkOpticalModelVolumeMapper::EMISSION_ONLY, "emission only", "emission-only", { 0, 0, 0 } },
  { vtkOpticalModelVolumeMapper::ABSORPTION_ONLY, "absorption only", "absorption-only",
    { 1, 1, 1 } },
  { vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION, "emission + absorption",
    "emission-absorption", { 0, 0, 0 } },
};

struct Row
{
  std::string Model;
  std::string Path;
  double Ms;
  double CpuMs;
  long long Samples;
  std::string Note;
};

void Usage()
{
  std::cout
    << "usage: volumeoptics-render-models [options] [data-dir [output-dir]]\n"
       "  --data DIR       directory holding ct-head/matrix.dat (default $VOLUMEOPTICS_DATA_DIR\n"
       "                   or <repo>/data; scripts/fetch-data.sh fetches it)\n"
       "  --output DIR     where the PNGs go, created if needed (default <repo>/output)\n"
       "  --runs N         timed renders per model and path, median reported (default 5)\n"
       "  --step MM        sample distance in mm (default 0.5)\n"
       "  --error E        EarlyTerminationError (default 1e-3)\n"
       "  --threads N      threads (default 0: all cores)\n"
       "  --no-simd        UseSimd off: the portable scalar path (same images)\n"
       "  --no-window      only the window-free ray caster\n"
       "  --onscreen       map the render window (default: offscreen, still needs X)\n";
}
}

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "no-simd", "no-window", "onscreen", "help" });
  if (opt.Has("help"))
  {
    Usage();
    return 0;
  }
  if (!opt.CheckKnown(
        { "data", "output", "runs", "step", "error", "threads", "no-simd", "no-window", "onscreen" }) ||
    opt.Positional().size() > 2)
  {
    Usage();
    return 2;
  }
  const std::vector<std::string>& args = opt.Positional();
  const std::string dataDir =
    opt.Get("data", args.size() > 0 ? args[0] : voex::DefaultDataDirectory());
  const std::string outDir =
    opt.Get("output", args.size() > 1 ? args[1] : voex::DefaultOutputDirectory());
  const int runs = std::max(opt.GetInt("runs", 5), 1);
  const double step = opt.GetDouble("step", 0.5);
  const double error = opt.GetDouble("error", 1e-3);
  const int threads = opt.GetInt("threads", 0);
  bool window = !opt.Has("no-window");
  if (window && !std::getenv("DISPLAY"))
  {
    std::cerr << "warning: no X display (DISPLAY is unset): rendering window-free only. Run "
                 "under xvfb-run -a -s \"-screen 0 1024x768x24\" for the render-window rows, "
                 "or pass --no-window.\n";
    window = false;
  }

  if (!std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    vtkSMPTools::SetBackend("STDThread"); // ParaView's VTK defaults to Sequential
  }

  vtkSmartPointer<vtkImageData> volume = voex::ReadCTHead(dataDir);
  if (!volume)
  {
    return 1;
  }
  if (!voex::MakeDirectories(outDir))
  {
    return 1;
  }
  vtkSmartPointer<vtkVolumeProperty> property = voex::MakeCTHeadProperty();
  vtkNew<vtkCamera> camera;
  voex::SetupCTHeadCamera(camera, volume);
  const int size = voex::ImageSize;

  std::cout << "# VolumeOptics: the CT head under three optical models\n\n"
            << "- data: " << dataDir << "/" << voex::CTHeadFile << "; images: " << outDir << "\n"
            << "- VTK " << voex::VtkVersion() << ", SMP backend "
            << vtkSMPTools::GetBackend() << " (" << vtkSMPTools::GetEstimatedNumberOfThreads()
            << " threads); CPU: " << voex::CpuModel() << ", nproc " << voex::LogicalCpuCount()
            << "; load average " << voex::LoadAverage() << "\n"
            << "- " << size << "x" << size << ", sample distance " << step
            << " mm, EarlyTerminationError " << error << ", trilinear, "
            << "ScalarOpacityUnitDistance " << voex::CTHeadOpacityUnitDistance() << " mm, "
            << "threads " << threads << " (0 = all), UseSimd "
            << (opt.Has("no-simd") ? "off" : "on") << " (AVX2 "
            << (vtkOpticalModelVolumeMapper::IsSimdAvailable() ? "available" : "not available")
            << " here), median of " << runs
            << " runs after 1 warm-up\n\n";

  std::vector<Row> rows;
  std::vector<voex::Rgb8Image> casterImages;

  // Window-free.
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(volume);
  caster->SetVolumeProperty(property);
  caster->SetCamera(camera);
  caster->SetOutputSize(size, size);
  caster->SetSampleDistance(step);
  caster->SetEarlyTerminationError(error);
  caster->SetNumberOfThreads(threads);
  caster->SetUseSimd(!opt.Has("no-simd"));
  for (const Model& m : Models)
  {
    caster->SetOpticalModel(m.Id);
    std::vector<double> times, cpu;
    for (int r = 0; r <= runs; ++r)
    {
      caster->Modified();
      const double c0 = voex::CpuMs();
      const double t0 = voex::NowMs();
      caster->Update();
      const double t1 = voex::NowMs();
      if (r > 0)
      {
        times.push_back(t1 - t0);
        cpu.push_back(voex::CpuMs() - c0);
      }
    }
    const voex::FloatImage image = voex::FromRayCasterOutput(caster->GetOutput());
    const voex::Rgb8Image png = voex::ToneMap(image, m.Background);
    const std::string path = outDir + "/ct-head-" + m.File + ".png";
    if (!voex::WritePNG(png, path))
    {
      return 1;
    }
    casterImages.push_back(png);
    rows.push_back({ m.Name, "vtkOpticalModelRayCaster", voex::Median(times), voex::Median(cpu),
      static_cast<long long>(caster->GetLastNumberOfSamples()), path });
  }

  // Through the mapper in a render window.
  std::string glRenderer;
  if (window)
  {
    vtkNew<vtkRenderWindow> renWin;
    renWin->SetSize(size, size);
    renWin->SetMultiSamples(0);
    renWin->SetOffScreenRendering(opt.Has("onscreen") ? 0 : 1);
    vtkNew<vtkRenderer> ren;
    renWin->AddRenderer(ren);
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(volume);
    mapper->SetSampleDistance(step);
    mapper->SetEarlyTerminationError(error);
    mapper->SetNumberOfThreads(threads);
    mapper->SetUseSimd(!opt.Has("no-simd"));
    vtkNew<vtkVolume> actor;
    actor->SetMapper(mapper);
    actor->SetProperty(property);
    ren->AddVolume(actor);
    ren->GetActiveCamera()->DeepCopy(camera);
    ren->ResetCameraClippingRange();
    for (std::size_t k = 0; k < std::size(Models); ++k)
    {
      const Model& m = Models[k];
      mapper->SetOpticalModel(m.Id);
      ren->SetBackground(m.Background[0], m.Background[1], m.Background[2]);
      std::vector<double> times, cpu;
      for (int r = 0; r <= runs; ++r)
      {
        const double c0 = voex::CpuMs();
        const double t0 = voex::NowMs();
        renWin->Render();
        renWin->WaitForCompletion();
        const double t1 = voex::NowMs();
        if (r > 0)
        {
          times.push_back(t1 - t0);
          cpu.push_back(voex::CpuMs() - c0);
        }
      }
      const long long samples = static_cast<long long>(mapper->GetLastNumberOfSamples());
      if (glRenderer.empty())
      {
        glRenderer = voex::GLRendererName(renWin);
      }
      const voex::Rgb8Image png = voex::ReadWindow(renWin);
      const std::string path = outDir + "/ct-head-" + m.File + "-window.png";
      if (!voex::WritePNG(png, path))
      {
        return 1;
      }
      // The window and the window-free path must agree up to 8-bit rounding.
      int maxDiff = 0;
      for (std::size_t i = 0; i < png.Rgb.size() && i < casterImages[k].Rgb.size(); ++i)
      {
        maxDiff = std::max(maxDiff, std::abs(int(png.Rgb[i]) - int(casterImages[k].Rgb[i])));
      }
      rows.push_back({ m.Name, "vtkOpticalModelVolumeMapper", voex::Median(times),
        voex::Median(cpu), samples,
        path + " (max diff to ray caster: " + std::to_string(maxDiff) + "/255)" });
    }
  }

  std::cout << "| model | path | ms/frame (median) | CPU ms/frame | samples | ns/sample |\n"
            << "|---|---|---:|---:|---:|---:|\n";
  char line[512];
  for (const Row& r : rows)
  {
    std::snprintf(line, sizeof line, "| %s | %s | %.1f | %.1f | %lld | %.2f |\n", r.Model.c_str(),
      r.Path.c_str(), r.Ms, r.CpuMs, r.Samples, r.Samples > 0 ? r.Ms * 1e6 / r.Samples : 0.0);
    std::cout << line;
  }
  std::cout << "\nImages:\n";
  for (const Row& r : rows)
  {
    std::cout << "- " << r.Note << "\n";
  }
  if (!glRenderer.empty())
  {
    std::cout << "\nOpenGL renderer of the window: " << glRenderer << "\n";
  }
  std::cout << "\nsamples: ray segments integrated in one frame (empty space skipped by the kernel "
               "is not counted); ns/sample: ms/frame / samples, all threads together (not per "
               "thread). Window rows: renWin->Render() + glFinish, including the depth read-back "
               "and the texture upload and draw.\n";
  return 0;
}
