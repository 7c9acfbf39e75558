#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkImageReader2.h"
#include "vtkNew.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPNGWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVersion.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <sys/stat.h>
#include <thread>
#include <time.h>
#include <unistd.h>

#ifndef VOLUMEOPTICS_SOURCE_DIR
#error "VOLUMEOPTICS_SOURCE_DIR must be defined (the repository root)"
#endif

namespace voex
{

std::string DefaultDataDirectory()
{
  const char* env = std::getenv("VOLUMEOPTICS_DATA_DIR");
  if (env && *env)
  {
    return env;
  }
  return std::string(VOLUMEOPTICS_SOURCE_DIR) + "/data";
}

std::string DefaultOutputDirectory()
{
  return std::string(VOLUMEOPTICS_SOURCE_DIR) + "/output";
}

vtkSmartPointer<vtkImageData> ReadCTHead(const std::string& dataDir)
{
  const std::string path = dataDir + "/" + CTHeadFile;
  const long long expected = 2LL * CTHeadDimensions[0] * CTHeadDimensions[1] * CTHeadDimensions[2];
  std::ifstream probe(path, std::ios::binary | std::ios::ate);
  if (!probe)
  {
    std::cerr << "error: the CT head is missing: " << path << " does not exist.\n"
              << "  Run scripts/fetch-data.sh (it downloads and checks the data into "
              << VOLUMEOPTICS_SOURCE_DIR << "/data),\n"
              << "  or point --data / VOLUMEOPTICS_DATA_DIR at the directory holding " << CTHeadFile
              << ".\n";
    return nullptr;
  }
  const long long size = static_cast<long long>(probe.tellg());
  if (size != expected)
  {
    std::cerr << "error: " << path << " has " << size << " bytes, expected " << expected
              << " (256 x 256 x 108 int16). Run scripts/fetch-data.sh again: it checks "
                 "the SHA-256 and re-fetches a damaged file.\n";
    return nullptr;
  }

  vtkNew<vtkImageReader2> reader;
  reader->SetFileName(path.c_str());
  reader->SetFileDimensionality(3);
  reader->SetDataScalarTypeToShort();
  reader->SetDataByteOrderToLittleEndian();
  reader->SetNumberOfScalarComponents(1);
  reader->SetDataExtent(
    0, CTHeadDimensions[0] - 1, 0, CTHeadDimensions[1] - 1, 0, CTHeadDimensions[2] - 1);
  reader->SetDataSpacing(CTHeadSpacing[0], CTHeadSpacing[1], CTHeadSpacing[2]);
  reader->SetDataOrigin(0, 0, 0);
  // The rows of InVesalius' matrix.dat run bottom-up in the DICOM sense (the face at the
  // end of each slice); vtkImageReader2's default (FileLowerLeft off) reverses them, which
  // puts the face at -y and gives a right-handed patient frame (LPS). The camera, not the
  // data, is chosen to show the face.
  reader->FileLowerLeftOff();
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!image || image->GetNumberOfPoints() != expected / 2 || !image->GetPointData()->GetScalars())
  {
    std::cerr << "error: vtkImageReader2 could not read " << path << ".\n";
    return nullptr;
  }
  vtkSmartPointer<vtkImageData> result = vtkSmartPointer<vtkImageData>::New();
  result->ShallowCopy(image);
  return result;
}

double CTHeadOpacityUnitDistance()
{
  return 1.0; // mm: about one voxel, so an opacity reads as "per voxel crossed"
}

vtkSmartPointer<vtkVolumeProperty> MakeCTHeadProperty()
{
  // Hounsfield units: air -1000, fat about -100, soft tissue 0..80, bone 400..3000.
  // Skin: the air/tissue boundary and soft tissue, semi-transparent and skin-coloured, so
  // the skull shows through the face. Bone: bright ivory and much more opaque.
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(-1024, 0.00, 0.00, 0.00);
  color->AddRGBPoint(-500, 0.55, 0.25, 0.15);
  color->AddRGBPoint(-200, 0.88, 0.58, 0.45);
  color->AddRGBPoint(200, 0.90, 0.66, 0.52);
  color->AddRGBPoint(400, 0.95, 0.90, 0.80);
  color->AddRGBPoint(1200, 1.00, 1.00, 0.92);
  color->AddRGBPoint(3000, 1.00, 1.00, 1.00);

  vtkNew<vtkPiecewiseFunction> opacity; // per CTHeadOpacityUnitDistance() = 1 mm
  opacity->AddPoint(-1024, 0.0);
  opacity->AddPoint(-500, 0.0);
  opacity->AddPoint(-350, 0.08); // the skin surface (partial-volume voxels at the boundary)
  opacity->AddPoint(-150, 0.004);
  opacity->AddPoint(200, 0.002); // soft tissue: a faint haze
  opacity->AddPoint(400, 0.01);
  opacity->AddPoint(1200, 0.04);
  opacity->AddPoint(3000, 0.08);

  vtkSmartPointer<vtkVolumeProperty> property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(CTHeadOpacityUnitDistance());
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  return property;
}

void SetupCTHeadCamera(vtkCamera* camera, vtkImageData* volume)
{
  double b[6];
  volume->GetBounds(b);
  const double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  const double half[3] = { 0.5 * (b[1] - b[0]), 0.5 * (b[3] - b[2]), 0.5 * (b[5] - b[4]) };
  const double viewAngle = 30.0;
  // The front face of the bounding box (y = ymin) fills the view with a 5% margin.
  const double t = std::tan(0.5 * viewAngle * 3.14159265358979323846 / 180.0);
  const double distance = half[1] + 1.05 * std::max(half[0], half[2]) / t;
  camera->SetViewAngle(viewAngle);
  camera->SetFocalPoint(c[0], c[1], c[2]);
  // The face is at -y (see ReadCTHead); the camera looks along +y with +z (superior) up,
  // so the patient's left (+x) is on the right of the image, as when facing a person.
  camera->SetPosition(c[0], c[1] - distance, c[2]);
  camera->SetViewUp(0, 0, 1);
  const double radius = std::sqrt(half[0] * half[0] + half[1] * half[1] + half[2] * half[2]);
  camera->SetClippingRange(std::max(distance - radius, 1.0), distance + radius);
}

double NowMs()
{
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double, std::milli>(clock::now().time_since_epoch()).count();
}

double Median(std::vector<double> values)
{
  if (values.empty())
  {
    return 0.0;
  }
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

FloatImage RenderReference(vtkImageData* volume, vtkVolumeProperty* property, vtkCamera* camera,
  int size, double step, int threads, bool resetClippingRange, double& ms, long long& samples,
  int quadrature)
{
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(volume);
  caster->SetVolumeProperty(property);
  caster->SetCamera(camera);
  caster->SetResetClippingRange(resetClippingRange);
  caster->SetOutputSize(size, size);
  caster->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  caster->SetSampleDistance(step);
  caster->SetQuadrature(quadrature);
  caster->SetEarlyTerminationError(0.0);
  caster->SetRegularStepTable(false); // the exact path (double compositing) for the reference
  caster->SetNumberOfThreads(threads);
  const double t0 = NowMs();
  caster->Update();
  ms = NowMs() - t0;
  samples = static_cast<long long>(caster->GetLastNumberOfSamples());
  return FromRayCasterOutput(caster->GetOutput());
}

FloatImage FromRayCasterOutput(vtkImageData* output)
{
  FloatImage r;
  int dims[3];
  output->GetDimensions(dims);
  r.Width = dims[0];
  r.Height = dims[1];
  const std::size_t n = static_cast<std::size_t>(r.Width) * r.Height;
  r.Rgb.assign(3 * n, 0.f);
  r.Transmittance.assign(n, 1.f);
  vtkDataArray* radiance = output->GetPointData()->GetArray("Radiance");
  vtkDataArray* transmittance = output->GetPointData()->GetArray("Transmittance");
  if (!radiance || !transmittance || radiance->GetNumberOfTuples() != static_cast<vtkIdType>(n))
  {
    std::cerr << "error: the ray caster's output lacks Radiance/Transmittance arrays.\n";
    return r;
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      r.Rgb[3 * i + c] = static_cast<float>(radiance->GetComponent(static_cast<vtkIdType>(i), c));
    }
    r.Transmittance[i] =
      static_cast<float>(transmittance->GetComponent(static_cast<vtkIdType>(i), 0));
  }
  return r;
}

namespace
{
unsigned char To8Bit(double v)
{
  v = std::min(std::max(v, 0.0), 1.0);
  return static_cast<unsigned char>(std::lround(v * 255.0));
}
double Clamp01(double v)
{
  return std::min(std::max(v, 0.0), 1.0);
}
}

Rgb8Image ToneMap(const FloatImage& image, const double background[3])
{
  Rgb8Image r;
  r.Width = image.Width;
  r.Height = image.Height;
  const std::size_t n = static_cast<std::size_t>(r.Width) * r.Height;
  r.Rgb.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      r.Rgb[3 * i + c] = To8Bit(image.Rgb[3 * i + c] + image.Transmittance[i] * background[c]);
    }
  }
  return r;
}

Rgb8Image ReadWindow(vtkRenderWindow* window)
{
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOn();
  grab->Update();
  vtkImageData* image = grab->GetOutput();
  Rgb8Image r;
  int dims[3];
  image->GetDimensions(dims);
  r.Width = dims[0];
  r.Height = dims[1];
  vtkUnsignedCharArray* pixels =
    vtkUnsignedCharArray::SafeDownCast(image->GetPointData()->GetScalars());
  const std::size_t n = static_cast<std::size_t>(r.Width) * r.Height;
  r.Rgb.assign(3 * n, 0);
  if (pixels && pixels->GetNumberOfComponents() == 3)
  {
    std::copy(pixels->GetPointer(0), pixels->GetPointer(0) + 3 * n, r.Rgb.begin());
  }
  return r;
}

bool WritePNG(const Rgb8Image& image, const std::string& path)
{
  vtkNew<vtkImageData> data;
  data->SetDimensions(image.Width, image.Height, 1);
  vtkNew<vtkUnsignedCharArray> pixels;
  pixels->SetNumberOfComponents(3);
  pixels->SetNumberOfTuples(static_cast<vtkIdType>(image.Width) * image.Height);
  std::copy(image.Rgb.begin(), image.Rgb.end(), pixels->GetPointer(0));
  data->GetPointData()->SetScalars(pixels);
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputData(data);
  writer->SetFileName(path.c_str());
  writer->Write();
  if (writer->GetErrorCode() != 0)
  {
    std::cerr << "error: could not write " << path << "\n";
    return false;
  }
  return true;
}

namespace
{
struct ErrorAccumulator
{
  double Sum2 = 0, Max = 0;
  std::size_t Count = 0, Above = 0;
  void Add(double d)
  {
    d = std::fabs(d);
    this->Sum2 += d * d;
    this->Max = std::max(this->Max, d);
    this->Above += d > 2.0 / 255.0 + 1e-9 ? 1 : 0;
    ++this->Count;
  }
  ImageError Result() const
  {
    ImageError e;
    if (this->Count)
    {
      e.Rmse = std::sqrt(this->Sum2 / this->Count);
      e.MaxAbs = this->Max;
      e.FractionAbove2 = static_cast<double>(this->Above) / this->Count;
    }
    return e;
  }
};
}

ImageError CompareToReference(const Rgb8Image& image, const FloatImage& reference)
{
  if (image.Width != reference.Width || image.Height != reference.Height)
  {
    std::cerr << "error: image sizes differ (" << image.Width << "x" << image.Height << " vs "
              << reference.Width << "x" << reference.Height << ")\n";
    return { 1, 1, 1 };
  }
  ErrorAccumulator acc;
  for (std::size_t i = 0; i < image.Rgb.size(); ++i)
  {
    acc.Add(image.Rgb[i] / 255.0 - Clamp01(reference.Rgb[i]));
  }
  return acc.Result();
}

ImageError CompareFloat(const FloatImage& a, const FloatImage& b)
{
  if (a.Width != b.Width || a.Height != b.Height)
  {
    return { 1, 1, 1 };
  }
  ErrorAccumulator acc;
  for (std::size_t i = 0; i < a.Rgb.size(); ++i)
  {
    acc.Add(Clamp01(a.Rgb[i]) - Clamp01(b.Rgb[i]));
  }
  return acc.Result();
}

Rgb8Image ErrorMap(const Rgb8Image& image, const FloatImage& reference, double gain)
{
  Rgb8Image r;
  if (image.Width != reference.Width || image.Height != reference.Height)
  {
    return r;
  }
  r.Width = image.Width;
  r.Height = image.Height;
  r.Rgb.assign(image.Rgb.size(), 0);
  for (std::size_t p = 0; 3 * p < image.Rgb.size(); ++p)
  {
    double e = 0;
    for (int c = 0; c < 3; ++c)
    {
      e = std::max(e, std::fabs(image.Rgb[3 * p + c] / 255.0 - Clamp01(reference.Rgb[3 * p + c])));
    }
    const unsigned char v = To8Bit(gain * e);
    r.Rgb[3 * p] = r.Rgb[3 * p + 1] = r.Rgb[3 * p + 2] = v;
  }
  return r;
}

bool MakeDirectories(const std::string& path)
{
  std::string partial;
  std::size_t pos = 0;
  while (pos != std::string::npos)
  {
    pos = path.find('/', pos + 1);
    partial = path.substr(0, pos);
    if (partial.empty())
    {
      continue;
    }
    struct stat st;
    if (stat(partial.c_str(), &st) == 0)
    {
      if (!S_ISDIR(st.st_mode))
      {
        std::cerr << "error: " << partial << " exists and is not a directory\n";
        return false;
      }
      continue;
    }
    if (mkdir(partial.c_str(), 0755) != 0)
    {
      std::cerr << "error: cannot create directory " << partial << "\n";
      return false;
    }
  }
  return true;
}

std::string VtkVersion()
{
  const std::string full = vtkVersion::GetVTKVersionFull();
  return full.empty() ? std::string(vtkVersion::GetVTKVersion()) : full;
}

std::string CpuModel()
{
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
  {
    if (line.rfind("model name", 0) == 0)
    {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos)
      {
        std::string v = line.substr(colon + 1);
        v.erase(0, v.find_first_not_of(" \t"));
        return v;
      }
    }
  }
  return "unknown";
}

int LogicalCpuCount()
{
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : static_cast<int>(std::thread::hardware_concurrency());
}

std::string LoadAverage()
{
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  if (!(in >> a >> b >> c))
  {
    return "unknown";
  }
  return a + ", " + b + ", " + c;
}

double CpuMs()
{
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

std::string GLRendererName(vtkRenderWindow* window)
{
  const char* caps = window ? window->ReportCapabilities() : nullptr;
  if (!caps)
  {
    return "unknown";
  }
  std::istringstream in(caps);
  std::string line;
  const std::string key = "OpenGL renderer string:";
  while (std::getline(in, line))
  {
    if (line.rfind(key, 0) == 0)
    {
      line = line.substr(key.size());
      line.erase(0, line.find_first_not_of(" \t"));
      return line;
    }
  }
  return "unknown";
}

Options::Options(int argc, char* argv[], const std::vector<std::string>& switches)
{
  for (int i = 1; i < argc; ++i)
  {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0 || a.size() == 2)
    {
      this->Args.push_back(a);
      continue;
    }
    a = a.substr(2);
    const std::size_t eq = a.find('=');
    if (eq != std::string::npos)
    {
      this->Named.emplace_back(a.substr(0, eq), a.substr(eq + 1));
    }
    else if (std::find(switches.begin(), switches.end(), a) != switches.end() || i + 1 >= argc)
    {
      this->Named.emplace_back(a, "1");
    }
    else
    {
      this->Named.emplace_back(a, argv[++i]);
    }
  }
}

bool Options::Has(const std::string& name) const
{
  for (const auto& kv : this->Named)
  {
    if (kv.first == name)
    {
      return true;
    }
  }
  return false;
}

std::string Options::Get(const std::string& name, const std::string& fallback) const
{
  std::string v = fallback;
  for (const auto& kv : this->Named)
  {
    if (kv.first == name)
    {
      v = kv.second; // the last one wins
    }
  }
  return v;
}

double Options::GetDouble(const std::string& name, double fallback) const
{
  const std::string v = this->Get(name, "");
  if (v.empty())
  {
    return fallback;
  }
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (!end || *end)
  {
    std::cerr << "warning: --" << name << " " << v << " is not a number; using " << fallback
              << "\n";
    return fallback;
  }
  return d;
}

namespace
{
int GetIntChecked(const std::string& name, const std::string& v, int fallback)
{
  char* end = nullptr;
  const long d = std::strtol(v.c_str(), &end, 10);
  if (!end || *end)
  {
    std::cerr << "warning: --" << name << " " << v << " is not an integer; using " << fallback
              << "\n";
    return fallback;
  }
  return static_cast<int>(d);
}
}

int Options::GetInt(const std::string& name, int fallback) const
{
  const std::string v = this->Get(name, "");
  return v.empty() ? fallback : GetIntChecked(name, v, fallback);
}

bool Options::CheckKnown(const std::vector<std::string>& known) const
{
  bool ok = true;
  for (const auto& kv : this->Named)
  {
    if (std::find(known.begin(), known.end(), kv.first) == known.end())
    {
      std::cerr << "error: unknown option --" << kv.first << "\n";
      ok = false;
    }
  }
  return ok;
}

} // namespace voex
