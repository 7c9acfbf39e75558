#include "StudyScenes.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkImageReader2.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSMPTools.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <vector>

namespace vostudy
{
namespace analytic
{
namespace
{
constexpr double Centre = 0.5 * (Points - 1);
constexpr double UnitDistance = 1.0;

/// The TFs, as node lists: the property is built from them, and the exact integrator
/// evaluates them itself (linear between nodes, clamped outside, as VTK defines them).
struct OpacityNode
{
  double S, Alpha;
};
struct ColourNode
{
  double S, R, G, B;
};
const OpacityNode OpacityNodes[] = { { 0.00, 0.0 }, { 0.12, 0.0 }, { 0.30, 0.03 },
  { 0.50, 0.012 }, { 0.60, 0.012 }, { 0.63, 0.30 }, { 0.66, 0.012 }, { 0.85, 0.06 },
  { 1.00, 0.25 } };
const ColourNode ColourNodes[] = { { 0.00, 0.10, 0.20, 0.80 }, { 0.30, 0.20, 0.50, 1.00 },
  { 0.55, 0.30, 0.90, 0.50 }, { 0.63, 1.00, 0.85, 0.30 }, { 0.80, 1.00, 0.45, 0.20 },
  { 1.00, 1.00, 1.00, 1.00 } };

double Field(double x, double y, double z)
{
  auto sq = [](double v) { return v * v; };
  const double r = std::sqrt(sq(x - Centre) + sq(y - Centre) + sq(z - Centre));
  const double shell = 0.55 * std::exp(-0.5 * sq((r - 22.0) / 2.0));
  const double a = 0.95 * std::exp(-(sq(x - 25) + sq(y - 27) + sq(z - 30)) / (2 * sq(7.0)));
  const double b = 0.80 * std::exp(-(sq(x - 41) + sq(y - 38) + sq(z - 35)) / (2 * sq(4.5)));
  return std::min(1.0, shell + a + b);
}

double OpacityAt(double s)
{
  const int n = static_cast<int>(sizeof(OpacityNodes) / sizeof(OpacityNodes[0]));
  if (s <= OpacityNodes[0].S)
  {
    return OpacityNodes[0].Alpha;
  }
  for (int i = 1; i < n; ++i)
  {
    if (s <= OpacityNodes[i].S)
    {
      const OpacityNode& a = OpacityNodes[i - 1];
      const OpacityNode& b = OpacityNodes[i];
      return a.Alpha + (b.Alpha - a.Alpha) * (s - a.S) / (b.S - a.S);
    }
  }
  return OpacityNodes[n - 1].Alpha;
}

std::array<double, 3> ColourAt(double s)
{
  const int n = static_cast<int>(sizeof(ColourNodes) / sizeof(ColourNodes[0]));
  auto rgb = [](const ColourNode& c) { return std::array<double, 3>{ c.R, c.G, c.B }; };
  if (s <= ColourNodes[0].S)
  {
    return rgb(ColourNodes[0]);
  }
  for (int i = 1; i < n; ++i)
  {
    if (s <= ColourNodes[i].S)
    {
      const ColourNode& a = ColourNodes[i - 1];
      const ColourNode& b = ColourNodes[i];
      const double f = (s - a.S) / (b.S - a.S);
      return { a.R + (b.R - a.R) * f, a.G + (b.G - a.G) * f, a.B + (b.B - a.B) * f };
    }
  }
  return rgb(ColourNodes[n - 1]);
}

/// Integral over [0, h] of -ln(w0 - k t) dt (the optical depth, times the unit distance,
/// of a piece on which the opacity 1 - w is linear), without cancellation: a series in
/// x = k h / w0 when |x| is small, the antiderivative w ln w - w otherwise.
double MinusLogIntegral(double w0, double k, double h)
{
  const double x = k * h / w0;
  if (std::fabs(x) < 0.05)
  {
    double sum = 0, xn = 1;
    for (int n = 1; n <= 14; ++n)
    {
      xn *= x;
      sum += xn / (n * (n + 1.0));
    }
    return h * (-std::log(w0) + sum);
  }
  const double w1 = w0 - k * h;
  auto F = [](double w) { return w * std::log(w) - w; };
  return (F(w1) - F(w0)) / k;
}

/// 16-point Gauss-Legendre on [-1, 1] (positive half; symmetric), computed by Newton's
/// method on P16 in double precision (the weights sum to 1 to 1e-16).
const double GLx[8] = { 0.09501250983763744, 0.2816035507792589, 0.45801677765722737,
  0.6178762444026438, 0.755404408355003, 0.8656312023878318, 0.9445750230732326,
  0.9894009349916499 };
const double GLw[8] = { 0.18945061045506847, 0.1826034150449236, 0.16915651939500256,
  0.14959598881657682, 0.12462897125553395, 0.0951585116824929, 0.062253523938647776,
  0.027152459411754058 };

struct RayState
{
  double L[3] = { 0, 0, 0 };
  double Tau = 0;
};

/// Adds the piece [0, h] on which the field goes linearly from s0 to s1 and no TF node is
/// crossed (opacity and colour linear in t): exact optical depth, Gauss-Legendre radiance.
void AddSmoothPiece(RayState& ray, double s0, double s1, double h)
{
  if (!(h > 0))
  {
    return;
  }
  const double a0 = OpacityAt(s0), a1 = OpacityAt(s1);
  const std::array<double, 3> c0 = ColourAt(s0), c1 = ColourAt(s1);
  const double w0 = 1 - a0, k = (a1 - a0) / h; // w(t) = w0 - k t
  const double pieceTau = MinusLogIntegral(w0, k, h) / UnitDistance;
  // Keep each Gauss-Legendre panel below optical depth 1/2 (never needed with these TFs,
  // whose extinction stays below 0.3 per unit; kept for safety).
  const int panels = std::max(1, static_cast<int>(std::ceil(pieceTau / 0.5)));
  const double ph = h / panels;
  for (int p = 0; p < panels; ++p)
  {
    const double ta = p * ph;
    const double tauA = ray.Tau + MinusLogIntegral(w0, k, ta) / UnitDistance;
    const double wa = w0 - k * ta;
    for (int g = 0; g < 16; ++g)
    {
      const double xi = g < 8 ? -GLx[7 - g] : GLx[g - 8];
      const double wt = g < 8 ? GLw[7 - g] : GLw[g - 8];
      const double dt = 0.5 * ph * (xi + 1); // from the panel start
      const double t = ta + dt;
      const double alpha = a0 + k * t;
      const double sigma = -std::log1p(-alpha) / UnitDistance;
      const double tau = tauA + MinusLogIntegral(wa, k, dt) / UnitDistance;
      const double weight = 0.5 * ph * wt * sigma * std::exp(-tau);
      const double f = t / h;
      for (int c = 0; c < 3; ++c)
      {
        ray.L[c] += weight * (c0[c] + (c1[c] - c0[c]) * f);
      }
    }
  }
  ray.Tau += pieceTau;
}

/// Adds a cell's piece of length h along which the field is linear from s0 to s1, cut
/// where it crosses a node of either TF.
void AddCellPiece(RayState& ray, double s0, double s1, double h, const std::vector<double>& nodes)
{
  std::vector<double> cuts{ 0.0 };
  if (s1 != s0)
  {
    for (double node : nodes)
    {
      const double f = (node - s0) / (s1 - s0);
      if (f > 0 && f < 1)
      {
        cuts.push_back(f);
      }
    }
  }
  cuts.push_back(1.0);
  std::sort(cuts.begin(), cuts.end());
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i)
  {
    const double fa = cuts[i], fb = cuts[i + 1];
    AddSmoothPiece(ray, s0 + (s1 - s0) * fa, s0 + (s1 - s0) * fb, (fb - fa) * h);
  }
}
} // namespace

vtkSmartPointer<vtkImageData> MakeVolume()
{
  vtkSmartPointer<vtkImageData> image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(Points, Points, Points);
  image->SetSpacing(1, 1, 1);
  image->SetOrigin(0, 0, 0);
  vtkNew<vtkFloatArray> values;
  values->SetName("f");
  values->SetNumberOfTuples(static_cast<vtkIdType>(Points) * Points * Points);
  vtkIdType id = 0;
  for (int k = 0; k < Points; ++k)
  {
    for (int j = 0; j < Points; ++j)
    {
      for (int i = 0; i < Points; ++i)
      {
        values->SetValue(id++, static_cast<float>(Field(i, j, k)));
      }
    }
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

vtkSmartPointer<vtkVolumeProperty> MakeProperty()
{
  vtkNew<vtkPiecewiseFunction> opacity;
  for (const OpacityNode& n : OpacityNodes)
  {
    opacity->AddPoint(n.S, n.Alpha);
  }
  vtkNew<vtkColorTransferFunction> colour;
  colour->SetColorSpaceToRGB();
  for (const ColourNode& n : ColourNodes)
  {
    colour->AddRGBPoint(n.S, n.R, n.G, n.B);
  }
  vtkSmartPointer<vtkVolumeProperty> property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(colour);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(UnitDistance);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  return property;
}

namespace
{
constexpr double ParallelScale = 32.0; // half height of the view, world units
}

void SetupCamera(vtkCamera* camera)
{
  camera->ParallelProjectionOn();
  camera->SetParallelScale(ParallelScale);
  camera->SetFocalPoint(Centre, Centre, Centre);
  camera->SetPosition(Centre, Centre, Centre + 200.0);
  camera->SetViewUp(0, 1, 0);
  camera->SetClippingRange(100.0, 300.0);
}

voex::FloatImage ExactImage(vtkImageData* volume, int width, int height)
{
  voex::FloatImage image;
  image.Width = width;
  image.Height = height;
  image.Rgb.assign(3 * static_cast<std::size_t>(width) * height, 0.f);
  image.Transmittance.assign(static_cast<std::size_t>(width) * height, 1.f);
  vtkFloatArray* values = vtkFloatArray::SafeDownCast(volume->GetPointData()->GetScalars());
  if (!values)
  {
    std::cerr << "error: the analytic volume has no float scalars\n";
    return image;
  }
  const float* v = values->GetPointer(0);
  const int n = Points;
  auto at = [&](int i, int j, int k) {
    return static_cast<double>(v[(static_cast<std::size_t>(k) * n + j) * n + i]);
  };
  std::vector<double> nodes;
  for (const OpacityNode& o : OpacityNodes)
  {
    nodes.push_back(o.S);
  }
  for (const ColourNode& c : ColourNodes)
  {
    nodes.push_back(c.S);
  }
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());

  // Pixel centres of the parallel camera of SetupCamera: the view is 2 ParallelScale high,
  // width / height * that wide, centred on the focal point; camera right = +x, up = +y.
  const double pixel = 2 * ParallelScale / height;
  vtkSMPTools::For(0, height, [&](vtkIdType rowBegin, vtkIdType rowEnd) {
    std::vector<double> s(n);
    for (vtkIdType py = rowBegin; py < rowEnd; ++py)
    {
      for (int px = 0; px < width; ++px)
      {
        const double x = Centre + (px + 0.5 - 0.5 * width) * pixel;
        const double y = Centre + (py + 0.5 - 0.5 * height) * pixel;
        if (x < 0 || x > n - 1 || y < 0 || y > n - 1)
        {
          continue;
        }
        const int i0 = std::min(static_cast<int>(std::floor(x)), n - 2);
        const int j0 = std::min(static_cast<int>(std::floor(y)), n - 2);
        const double fx = x - i0, fy = y - j0;
        for (int k = 0; k < n; ++k)
        {
          s[k] = (1 - fx) * (1 - fy) * at(i0, j0, k) + fx * (1 - fy) * at(i0 + 1, j0, k) +
            (1 - fx) * fy * at(i0, j0 + 1, k) + fx * fy * at(i0 + 1, j0 + 1, k);
        }
        RayState ray;
        for (int k = n - 1; k >= 1; --k) // front to back: the camera is above, at +z
        {
          AddCellPiece(ray, s[k], s[k - 1], 1.0, nodes);
        }
        const std::size_t p = static_cast<std::size_t>(py) * width + px;
        for (int c = 0; c < 3; ++c)
        {
          image.Rgb[3 * p + c] = static_cast<float>(ray.L[c]);
        }
        image.Transmittance[p] = static_cast<float>(std::exp(-ray.Tau));
      }
    }
  });
  return image;
}
} // namespace analytic

namespace mri
{
vtkSmartPointer<vtkImageData> ReadVolume(const std::string& dataDir)
{
  const std::string path = dataDir + "/" + File;
  const long long expected = 62LL + 1LL * Dimensions[0] * Dimensions[1] * Dimensions[2];
  std::ifstream probe(path, std::ios::binary | std::ios::ate);
  if (!probe)
  {
    std::cerr << "error: the MRI head is missing: " << path << " does not exist.\n"
              << "  Run scripts/fetch-data.sh (it fetches and checks it), or point --data at "
                 "the directory holding "
              << File << ".\n";
    return nullptr;
  }
  if (static_cast<long long>(probe.tellg()) != expected)
  {
    std::cerr << "error: " << path << " has " << static_cast<long long>(probe.tellg())
              << " bytes, expected " << expected
              << " (62-byte header + 128 x 128 x 84 uint8). Run scripts/fetch-data.sh again.\n";
    return nullptr;
  }
  vtkNew<vtkImageReader2> reader;
  reader->SetFileName(path.c_str());
  reader->SetFileDimensionality(3);
  reader->SetHeaderSize(62);
  reader->SetDataScalarTypeToUnsignedChar();
  reader->SetNumberOfScalarComponents(1);
  reader->SetDataExtent(0, Dimensions[0] - 1, 0, Dimensions[1] - 1, 0, Dimensions[2] - 1);
  reader->SetDataSpacing(1, 1, 1);
  reader->SetDataOrigin(0, 0, 0);
  reader->FileLowerLeftOn(); // keep the rows as stored: y runs superior -> inferior
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!image || !image->GetPointData()->GetScalars() ||
    image->GetNumberOfPoints() != expected - 62)
  {
    std::cerr << "error: vtkImageReader2 could not read " << path << ".\n";
    return nullptr;
  }
  vtkSmartPointer<vtkImageData> result = vtkSmartPointer<vtkImageData>::New();
  result->ShallowCopy(image);
  return result;
}

vtkSmartPointer<vtkVolumeProperty> MakeProperty()
{
  // uint8 T1 MRI intensities: background noise below ~25, CSF and soft tissue 30..60,
  // brain 60..90, fat (scalp, orbits, marrow) 100..160. A faint tissue haze and a
  // sharper, much more opaque fat layer that outlines the head like a skin surface.
  vtkNew<vtkPiecewiseFunction> opacity; // per unit distance 1 voxel
  opacity->AddPoint(0, 0.0);
  opacity->AddPoint(30, 0.0);
  opacity->AddPoint(45, 0.012);
  opacity->AddPoint(90, 0.02);
  opacity->AddPoint(110, 0.20);
  opacity->AddPoint(160, 0.50);
  opacity->AddPoint(255, 0.50);
  vtkNew<vtkColorTransferFunction> colour;
  colour->SetColorSpaceToRGB();
  colour->AddRGBPoint(0, 0.0, 0.0, 0.0);
  colour->AddRGBPoint(30, 0.70, 0.35, 0.30);
  colour->AddRGBPoint(70, 0.95, 0.75, 0.65);
  colour->AddRGBPoint(100, 0.95, 0.80, 0.65);
  colour->AddRGBPoint(160, 1.00, 0.98, 0.90);
  colour->AddRGBPoint(255, 1.00, 1.00, 1.00);
  vtkSmartPointer<vtkVolumeProperty> property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(colour);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(1.0);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  return property;
}

void SetupCamera(vtkCamera* camera, vtkImageData* volume)
{
  double b[6];
  volume->GetBounds(b);
  const double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  const double half[3] = { 0.5 * (b[1] - b[0]), 0.5 * (b[3] - b[2]), 0.5 * (b[5] - b[4]) };
  const double radius = std::sqrt(half[0] * half[0] + half[1] * half[1] + half[2] * half[2]);
  const double viewAngle = 30.0;
  const double pi = 3.14159265358979323846;
  const double distance = 0.62 * radius / std::tan(0.5 * viewAngle * pi / 180.0);
  // The face is at low x; look at it from in front (-x), 40 degrees towards +z.
  const double az = 40.0 * pi / 180.0;
  camera->SetViewAngle(viewAngle);
  camera->SetFocalPoint(c[0], c[1], c[2]);
  camera->SetPosition(
    c[0] - distance * std::cos(az), c[1], c[2] + distance * std::sin(az));
  camera->SetViewUp(0, -1, 0); // y runs towards the feet
  camera->SetClippingRange(std::max(distance - radius, 1.0), distance + radius);
}
} // namespace mri

} // namespace vostudy
