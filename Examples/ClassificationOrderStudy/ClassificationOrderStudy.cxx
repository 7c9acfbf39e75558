// volumeoptics-classification-order-study: the two orders of Levoy's pipeline, compared.
//
//   pre  (classify, then interpolate; Levoy 1988): vtkLevoyClassifier (isovalue contours)
//        -> vtkLevoyShader -> 4-component RGBA volume, rendered by vtkOpticalModelRayCaster
//        with IndependentComponents off and an identity scalar-opacity function on [0, 1];
//   post (interpolate, then classify; VTK's mappers): the scalar volume rendered with a
//        1-D transfer function: per contour a triangle of half-width r G around f_v
//        (G a typical |grad f| on that surface), combined as 1 - prod(1 - alpha), and the
//        same colour transfer function.
//
// Shading is off on both sides (vtkLevoyShader with Ambient 1, Diffuse 0, Specular 0, so
// C = c(f) per voxel): the numbers compare the order of classification and interpolation
// only. A shaded pre-classified image is written too, as what that order offers in
// addition; the post-classified path of this renderer has no shading to compare with.
//
// Scenes and references (docs/classification-order.md explains the choices):
//   - an analytic sphere, f = |x| on a grid over [-1, 1]^3, contour at |x| = R: here
//     |grad f| = 1, Levoy's classification IS a 1-D transfer function, and the exact image
//     (the classification of the continuous field, integrated along each pixel's ray to
//     double precision, independently of the renderer) is the reference of both orders;
//   - the CT head with skin (-500 HU) and bone (500 HU) contours. Reference: the 1-D
//     classification of the trilinear field F of the data, i.e. post-classification at a
//     step of 1/16 mm (the 1/8 mm row shows how far from converged that is). The same
//     1-D classification done per voxel ("pre, 1-D") isolates the order; Levoy's
//     gradient-dependent classification is compared with itself on a 2x trilinearly
//     upsampled volume (F exactly, one refinement).
//
// Run time: about 2 minutes on an otherwise idle 2-core machine; peak memory 2.8 GB (the
// 2x head; --no-upsample skips it).
//
// Output: a Markdown report on stdout, optional CSV, PNGs (clamped linear RGB over black).
#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLevoyClassifier.h"
#include "vtkLevoyShader.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSMPTools.h"
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace
{

void Usage()
{
  std::cout
    << "usage: volumeoptics-classification-order-study [options]\n"
       "  --data DIR        directory holding ct-head/matrix.dat (default\n"
       "                    $VOLUMEOPTICS_DATA_DIR or <repo>/data)\n"
       "  --images DIR      where the PNGs go (default <repo>/output/classification-order;\n"
       "                    the committed ones are in docs/classification-order)\n"
       "  --csv FILE        also write every measured row as CSV\n"
       "  --sphere-size N   sphere images N x N pixels (default 256)\n"
       "  --head-size N     CT head images N x N pixels (default 320)\n"
       "  --repeats N       timed frames per timed setting, median reported (default 5)\n"
       "  --threads N       threads of the ray caster and the filters (default 0: all)\n"
       "  --no-sphere | --no-head | --no-upsample   skip parts\n";
}

constexpr double Pi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------
// Classifications

struct IsoContour
{
  const char* Name;
  double Value;     // f_v
  double Opacity;   // alpha_v (per ScalarOpacityUnitDistance)
  double Thickness; // r, world units
};

/// The 1-D transfer-function equivalent of Levoy's isovalue contours: contour n becomes a
/// triangle of half-width W_n = r_n G_n around f_v (Levoy's profile wherever |grad f| =
/// G_n), combined as 1 - prod(1 - alpha_n) like the classifier combines them.
struct OneDClassification
{
  std::vector<IsoContour> Contours;
  std::vector<double> HalfWidths;

  double Opacity(double f) const
  {
    double a = 0;
    for (std::size_t n = 0; n < this->Contours.size(); ++n)
    {
      // Exactly 0 from the ends of the triangle on (f_v - W - f_v rounds: a residue of
      // 1e-16 at the ends would make the whole range below them "not empty" for the
      // renderer's empty-space skipping).
      const double w = this->HalfWidths[n];
      const double u = 1.0 - std::fabs(f - this->Contours[n].Value) / w;
      if (u > 1e-9)
      {
        const double an = this->Contours[n].Opacity * u;
        a += an * (1.0 - a);
      }
    }
    return a;
  }

  /// A vtkPiecewiseFunction exact at every kink (f_v, f_v +- W); where two triangles
  /// overlap, their product is sampled at 1/256 of the narrower width.
  vtkSmartPointer<vtkPiecewiseFunction> Function(double lo, double hi) const
  {
    std::vector<double> x = { lo, hi };
    double minWidth = 1e300;
    for (std::size_t n = 0; n < this->Contours.size(); ++n)
    {
      const double v = this->Contours[n].Value, w = this->HalfWidths[n];
      x.insert(x.end(), { v - w, v, v + w });
      minWidth = std::min(minWidth, w);
    }
    for (std::size_t n = 0; n < this->Contours.size(); ++n)
    {
      for (std::size_t m = n + 1; m < this->Contours.size(); ++m)
      {
        const double a = std::max(this->Contours[n].Value - this->HalfWidths[n],
          this->Contours[m].Value - this->HalfWidths[m]);
        const double b = std::min(this->Contours[n].Value + this->HalfWidths[n],
          this->Contours[m].Value + this->HalfWidths[m]);
        for (double s = a; s < b; s += minWidth / 256)
        {
          x.push_back(s);
        }
      }
    }
    std::sort(x.begin(), x.end());
    x.erase(std::unique(x.begin(), x.end()), x.end());
    auto f = vtkSmartPointer<vtkPiecewiseFunction>::New();
    for (double s : x)
    {
      if (s >= lo && s <= hi)
      {
        f->AddPoint(s, this->Opacity(s));
      }
    }
    return f;
  }
};

/// Unshaded (C = c(f)) or Phong-shaded per-voxel colours of the shader.
struct Shading
{
  bool Phong = false;
  double Ambient = 0.25, Diffuse = 0.65, Specular = 0.3, Power = 20;
};

struct Timed
{
  double Ms = 0;
  double CpuMs = 0;
};

/// Repeats `work` (after `prepare`), returns the medians of wall and process CPU time.
template <typename Prepare, typename Work>
Timed TimeMedian(int repeats, Prepare prepare, Work work)
{
  std::vector<double> wall, cpu;
  for (int i = 0; i < repeats; ++i)
  {
    prepare();
    const double c0 = voex::CpuMs(), t0 = voex::NowMs();
    work();
    wall.push_back(voex::NowMs() - t0);
    cpu.push_back(voex::CpuMs() - c0);
  }
  return { voex::Median(wall), voex::Median(cpu) };
}

/// A pre-classified RGBA volume and what it cost to make it.
struct PreClassified
{
  vtkSmartPointer<vtkImageData> Rgba;
  Timed Classify; // vtkLevoyClassifier (or the 1-D opacity per voxel)
  Timed Shade;    // vtkLevoyShader
};

void ConfigureShader(vtkLevoyShader* shader, vtkColorTransferFunction* colour,
  const Shading& shading, vtkCamera* camera, int threads)
{
  shader->SetColorTransferFunction(colour);
  shader->SetNumberOfThreads(threads);
  if (shading.Phong)
  {
    shader->SetAmbient(shading.Ambient);
    shader->SetDiffuse(shading.Diffuse);
    shader->SetSpecular(shading.Specular);
    shader->SetSpecularPower(shading.Power);
    shader->SetCamera(camera); // the view direction; with no light, a white headlight
  }
  else
  {
    shader->SetAmbient(1.0);
    shader->SetDiffuse(0.0);
    shader->SetSpecular(0.0);
  }
}

/// Order 1 as Levoy: vtkLevoyClassifier -> vtkLevoyShader.
PreClassified LevoyPipeline(vtkImageData* field, const std::vector<IsoContour>& contours,
  vtkColorTransferFunction* colour, const Shading& shading, vtkCamera* camera, int threads,
  int repeats)
{
  vtkNew<vtkLevoyClassifier> classifier;
  classifier->SetInputData(field);
  classifier->SetNumberOfThreads(threads);
  for (const IsoContour& c : contours)
  {
    classifier->AddIsoValue(c.Value, c.Opacity, c.Thickness);
  }
  PreClassified r;
  r.Classify = TimeMedian(
    repeats, [&] { classifier->Modified(); }, [&] { classifier->Update(); });
  vtkNew<vtkLevoyShader> shader;
  shader->SetInputConnection(classifier->GetOutputPort());
  ConfigureShader(shader, colour, shading, camera, threads);
  r.Shade = TimeMedian(
    repeats, [&] { shader->Modified(); }, [&] { shader->Update(); });
  r.Rgba = vtkSmartPointer<vtkImageData>::New();
  r.Rgba->ShallowCopy(shader->GetOutput());
  return r;
}

/// Order 1 with the 1-D classification per voxel (alpha_i = TF(f_i)): the same
/// classification as the post-classified rendering, only the order differs.
PreClassified OneDPipeline(vtkImageData* field, const OneDClassification& tf,
  vtkColorTransferFunction* colour, int threads, int repeats)
{
  vtkDataArray* scalars = field->GetPointData()->GetScalars();
  const vtkIdType n = scalars->GetNumberOfTuples();
  vtkNew<vtkFloatArray> opacity;
  opacity->SetName("Opacity");
  opacity->SetNumberOfTuples(n);
  PreClassified r;
  r.Classify = TimeMedian(
    repeats, [] {},
    [&]
    {
      vtkSMPTools::For(0, n,
        [&](vtkIdType b, vtkIdType e)
        {
          for (vtkIdType i = b; i < e; ++i)
          {
            opacity->SetValue(i, static_cast<float>(tf.Opacity(scalars->GetComponent(i, 0))));
          }
        });
    });
  vtkNew<vtkImageData> withOpacity;
  withOpacity->ShallowCopy(field);
  withOpacity->GetPointData()->AddArray(opacity);
  vtkNew<vtkLevoyShader> shader;
  shader->SetInputData(withOpacity);
  ConfigureShader(shader, colour, Shading{}, nullptr, threads);
  r.Shade = TimeMedian(
    repeats, [&] { shader->Modified(); }, [&] { shader->Update(); });
  r.Rgba = vtkSmartPointer<vtkImageData>::New();
  r.Rgba->ShallowCopy(shader->GetOutput());
  return r;
}

/// Opacity-weighted median of |grad f| (central differences, world units) over the
/// voxels that Levoy's contour makes non-transparent: the gradient at which the 1-D
/// triangle reproduces Levoy's profile, weighted as the voxels contribute.
struct GradientStats
{
  double Median = 1, P99 = 1, Max = 1; // opacity-weighted median; 99th percentile and max
};

GradientStats TypicalGradient(vtkImageData* field, const IsoContour& contour, int threads)
{
  vtkNew<vtkLevoyClassifier> classifier;
  classifier->SetInputData(field);
  classifier->SetNumberOfThreads(threads);
  classifier->AddIsoValue(contour.Value, contour.Opacity, contour.Thickness);
  classifier->ComputeGradientMagnitudeOn();
  classifier->Update();
  vtkDataArray* alpha = classifier->GetOutput()->GetPointData()->GetArray("Opacity");
  vtkDataArray* grad = classifier->GetOutput()->GetPointData()->GetArray("GradientMagnitude");
  std::vector<std::pair<double, double>> gw;
  double total = 0;
  for (vtkIdType i = 0; i < alpha->GetNumberOfTuples(); ++i)
  {
    const double a = alpha->GetComponent(i, 0);
    if (a > 0)
    {
      gw.emplace_back(grad->GetComponent(i, 0), a);
      total += a;
    }
  }
  GradientStats st;
  if (gw.empty())
  {
    return st;
  }
  std::sort(gw.begin(), gw.end());
  double acc = 0;
  for (const auto& p : gw)
  {
    acc += p.second;
    if (acc >= 0.5 * total)
    {
      st.Median = p.first;
      break;
    }
  }
  st.P99 = gw[static_cast<std::size_t>(0.99 * (gw.size() - 1))].first;
  st.Max = gw.back().first;
  return st;
}

// ---------------------------------------------------------------------------------------
// Rendering

vtkSmartPointer<vtkVolumeProperty> ClassifiedProperty(double unit)
{
  // Dependent components: RGB from components 0-2, the 4th through the scalar opacity
  // function, here the identity on [0, 1] so that the classifier's opacity is used as is.
  vtkNew<vtkPiecewiseFunction> identity;
  identity->AddPoint(0.0, 0.0);
  identity->AddPoint(1.0, 1.0);
  vtkNew<vtkColorTransferFunction> white;
  white->AddRGBPoint(0.0, 1, 1, 1);
  auto p = vtkSmartPointer<vtkVolumeProperty>::New();
  p->IndependentComponentsOff();
  p->SetScalarOpacity(identity);
  p->SetColor(white);
  p->SetScalarOpacityUnitDistance(unit);
  p->SetInterpolationTypeToLinear();
  p->ShadeOff();
  return p;
}

vtkSmartPointer<vtkVolumeProperty> TransferFunctionProperty(
  vtkColorTransferFunction* colour, vtkPiecewiseFunction* opacity, double unit)
{
  auto p = vtkSmartPointer<vtkVolumeProperty>::New();
  p->SetColor(colour);
  p->SetScalarOpacity(opacity);
  p->SetScalarOpacityUnitDistance(unit);
  p->SetInterpolationTypeToLinear();
  p->ShadeOff();
  return p;
}

/// One ray caster per (volume, property, camera); the render core keeps the converted
/// volume and TF table between frames, so only the first frame pays for them.
class Caster
{
public:
  Caster(vtkImageData* input, vtkVolumeProperty* property, vtkCamera* camera, int size, int threads)
  {
    this->C->SetInputData(input);
    this->C->SetVolumeProperty(property);
    this->C->SetCamera(camera);
    this->C->SetOutputSize(size, size);
    this->C->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
    this->C->SetNumberOfThreads(threads);
  }
  void Set(double step, int quadrature, double terminationError)
  {
    this->C->SetSampleDistance(step);
    this->C->SetQuadrature(quadrature);
    this->C->SetEarlyTerminationError(terminationError);
  }
  /// Renders once; the first call's time includes the volume conversion.
  voex::FloatImage Render(double* ms = nullptr)
  {
    this->C->Modified();
    const double t0 = voex::NowMs();
    this->C->Update();
    if (ms)
    {
      *ms = voex::NowMs() - t0;
    }
    return voex::FromRayCasterOutput(this->C->GetOutput());
  }
  Timed Time(int repeats)
  {
    return TimeMedian(
      repeats, [&] { this->C->Modified(); }, [&] { this->C->Update(); });
  }
  long long Samples() const { return static_cast<long long>(this->C->GetLastNumberOfSamples()); }

private:
  vtkNew<vtkOpticalModelRayCaster> C;
};

constexpr int Midpoint = vtkOpticalModelVolumeMapper::MIDPOINT;
constexpr int Analytic = vtkOpticalModelVolumeMapper::ANALYTIC;
constexpr double ReferenceTermination = 1e-5;
constexpr double FrameTermination = 1e-3; // the default

// ---------------------------------------------------------------------------------------
// Images

const double Black[3] = { 0, 0, 0 };

voex::Rgb8Image ToRgb8(const voex::FloatImage& f)
{
  return voex::ToneMap(f, Black);
}

/// Images side by side, separated by a grey gutter.
voex::Rgb8Image Beside(const std::vector<voex::Rgb8Image>& parts, int gutter = 4)
{
  voex::Rgb8Image r;
  if (parts.empty())
  {
    return r;
  }
  r.Height = parts[0].Height;
  for (const auto& p : parts)
  {
    r.Width += p.Width;
  }
  r.Width += gutter * static_cast<int>(parts.size() - 1);
  r.Rgb.assign(3 * static_cast<std::size_t>(r.Width) * r.Height, 96);
  int x0 = 0;
  for (const auto& p : parts)
  {
    for (int y = 0; y < std::min(p.Height, r.Height); ++y)
    {
      std::copy(p.Rgb.begin() + 3 * static_cast<std::size_t>(y) * p.Width,
        p.Rgb.begin() + 3 * static_cast<std::size_t>(y + 1) * p.Width,
        r.Rgb.begin() + 3 * (static_cast<std::size_t>(y) * r.Width + x0));
    }
    x0 += p.Width + gutter;
  }
  return r;
}

/// |image - reference| (largest channel, clamped linear RGB over black) x gain, grey.
voex::Rgb8Image Difference(const voex::FloatImage& image, const voex::FloatImage& ref, double gain)
{
  return voex::ErrorMap(ToRgb8(image), ref, gain);
}

constexpr double ErrorGain = 8.0;

// ---------------------------------------------------------------------------------------
// Results

struct Row
{
  std::string Scene, Config, Order, Note;
  double Step = 0;
  std::string Quadrature = "midpoint";
  voex::ImageError Error;     // against the scene's reference
  voex::ImageError SelfError; // against the same order at a converged step
  bool HasSelf = false;
  double Ms = -1, CpuMs = -1;
  long long Samples = 0;
};

std::string Fixed(double v, int digits)
{
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string Sig(double v, int digits = 3)
{
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

void PrintRows(
  const std::vector<Row>& rows, const std::string& refName, const std::string& selfName)
{
  std::cout << "| config | order | step | quadrature | RMSE vs " << refName << " | max vs "
            << refName << " | RMSE vs " << selfName
            << " | median ms/frame (CPU ms) | samples | note |\n"
            << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows)
  {
    std::cout << "| " << r.Config << " | " << r.Order << " | " << Sig(r.Step, 4) << " | "
              << r.Quadrature << " | " << Fixed(r.Error.Rmse, 4) << " | "
              << Fixed(r.Error.MaxAbs, 3) << " | "
              << (r.HasSelf ? Fixed(r.SelfError.Rmse, 4) : std::string("-")) << " | "
              << (r.Ms >= 0 ? Fixed(r.Ms, 1) + " (" + Fixed(r.CpuMs, 0) + ")" : std::string("-"))
              << " | " << r.Samples << " | " << r.Note << " |\n";
  }
  std::cout << "\n";
}

void WriteCsv(const std::vector<Row>& rows, const std::string& path)
{
  std::ofstream out(path);
  if (!out)
  {
    std::cerr << "error: cannot write " << path << "\n";
    return;
  }
  out << "scene,config,order,step,quadrature,rmse_ref,max_ref,frac_above_2_255,rmse_self,"
         "max_self,median_ms,median_cpu_ms,samples,note\n";
  for (const Row& r : rows)
  {
    out << r.Scene << ",\"" << r.Config << "\",\"" << r.Order << "\"," << r.Step << ","
        << r.Quadrature << "," << r.Error.Rmse << "," << r.Error.MaxAbs << ","
        << r.Error.FractionAbove2 << "," << (r.HasSelf ? std::to_string(r.SelfError.Rmse) : "")
        << "," << (r.HasSelf ? std::to_string(r.SelfError.MaxAbs) : "") << "," << r.Ms << ","
        << r.CpuMs << "," << r.Samples << ",\"" << r.Note << "\"\n";
  }
}

// ---------------------------------------------------------------------------------------
// The analytic sphere

struct SphereShell
{
  double Radius = 0.6;      // R: the contour |x| = R
  double Thickness = 0.025; // r (world), also Levoy's r
  double Alpha = 0.6;       // alpha_v
  double Unit = 0.025;  // ScalarOpacityUnitDistance = r: the shell's opacity does not depend on r
  double Ramp = 0.0025; // colour ramp width at R (0.1 r)
  double Inner[3] = { 1.0, 0.55, 0.15 }; // colour for f < R (orange)
  double Outer[3] = { 0.15, 0.45, 1.0 }; // colour for f > R (blue)

  double Opacity(double f) const
  {
    const double d = std::fabs(f - this->Radius);
    return d <= this->Thickness ? this->Alpha * (1.0 - d / this->Thickness) : 0.0;
  }
  void Colour(double f, double c[3]) const
  {
    const double lo = this->Radius - 0.5 * this->Ramp, hi = this->Radius + 0.5 * this->Ramp;
    const double w = f <= lo ? 0.0 : f >= hi ? 1.0 : (f - lo) / (hi - lo);
    for (int k = 0; k < 3; ++k)
    {
      c[k] = this->Inner[k] + w * (this->Outer[k] - this->Inner[k]);
    }
  }
  vtkSmartPointer<vtkColorTransferFunction> ColourFunction() const
  {
    auto c = vtkSmartPointer<vtkColorTransferFunction>::New();
    c->SetColorSpaceToRGB();
    c->AddRGBPoint(0.0, this->Inner[0], this->Inner[1], this->Inner[2]);
    c->AddRGBPoint(this->Radius - 0.5 * this->Ramp, this->Inner[0], this->Inner[1], this->Inner[2]);
    c->AddRGBPoint(this->Radius + 0.5 * this->Ramp, this->Outer[0], this->Outer[1], this->Outer[2]);
    c->AddRGBPoint(2.0, this->Outer[0], this->Outer[1], this->Outer[2]);
    return c;
  }
  OneDClassification OneD() const
  {
    OneDClassification tf;
    tf.Contours = { { "shell", this->Radius, this->Alpha, this->Thickness } };
    tf.HalfWidths = { this->Thickness * 1.0 }; // |grad f| = 1 exactly
    return tf;
  }
};

/// f = |x| at the points of an n^3 grid over [-1, 1]^3 (float).
vtkSmartPointer<vtkImageData> SphereField(int n)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(n, n, n);
  const double h = 2.0 / (n - 1);
  image->SetSpacing(h, h, h);
  image->SetOrigin(-1, -1, -1);
  vtkNew<vtkFloatArray> f;
  f->SetName("f");
  f->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * n);
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int i = 0; i < n; ++i)
      {
        const double x = -1 + i * h, y = -1 + j * h, z = -1 + k * h;
        f->SetValue((static_cast<vtkIdType>(k) * n + j) * n + i,
          static_cast<float>(std::sqrt(x * x + y * y + z * z)));
      }
    }
  }
  image->GetPointData()->SetScalars(f);
  return image;
}

/// The exact image of the shell: for every pixel's ray (the ray caster's: through the
/// pixel centre, unprojected through the camera's composite projection), f(t) =
/// sqrt(b^2 + s^2) along it; split at the radii where the opacity or colour has a kink,
/// each piece integrated in sub-steps of at most r / 64 with the exact constant-medium
/// optics at their midpoints, in double (second order in the sub-step: ~1e-4 relative).
voex::FloatImage SphereTruth(const SphereShell& shell, vtkCamera* camera, int size)
{
  vtkNew<vtkMatrix4x4> clipToWorld;
  clipToWorld->DeepCopy(camera->GetCompositeProjectionTransformMatrix(1.0, -1, 1));
  clipToWorld->Invert();
  auto unproject = [&](double x, double y, double z, double p[3])
  {
    const double in[4] = { x, y, z, 1.0 };
    double out[4];
    clipToWorld->MultiplyPoint(in, out);
    for (int k = 0; k < 3; ++k)
    {
      p[k] = out[k] / out[3];
    }
  };
  voex::FloatImage img;
  img.Width = img.Height = size;
  img.Rgb.assign(3 * static_cast<std::size_t>(size) * size, 0.f);
  img.Transmittance.assign(static_cast<std::size_t>(size) * size, 1.f);
  const double R = shell.Radius, r = shell.Thickness;
  const double radii[5] = { R - r, R - 0.5 * shell.Ramp, R, R + 0.5 * shell.Ramp, R + r };
  vtkSMPTools::For(0, size,
    [&](vtkIdType y0, vtkIdType y1)
    {
      for (vtkIdType py = y0; py < y1; ++py)
      {
        for (int px = 0; px < size; ++px)
        {
          const double nx = 2.0 * (px + 0.5) / size - 1.0, ny = 2.0 * (py + 0.5) / size - 1.0;
          double o[3], far[3], d[3];
          unproject(nx, ny, -1.0, o);
          unproject(nx, ny, 1.0, far);
          double len = 0;
          for (int k = 0; k < 3; ++k)
          {
            d[k] = far[k] - o[k];
            len += d[k] * d[k];
          }
          len = std::sqrt(len);
          double od = 0, oo = 0;
          for (int k = 0; k < 3; ++k)
          {
            d[k] /= len;
            od += o[k] * d[k];
            oo += o[k] * o[k];
          }
          const double b2 = std::max(oo - od * od, 0.0);
          const double outer = R + r;
          if (b2 >= outer * outer)
          {
            continue;
          }
          std::vector<double> s = { 0.0 };
          for (double F : radii)
          {
            if (F * F > b2)
            {
              const double sf = std::sqrt(F * F - b2);
              s.push_back(-sf);
              s.push_back(sf);
            }
          }
          std::sort(s.begin(), s.end());
          double L[3] = { 0, 0, 0 }, T = 1.0;
          for (std::size_t i = 0; i + 1 < s.size(); ++i)
          {
            const double a = s[i], bnd = s[i + 1];
            if (!(bnd > a))
            {
              continue;
            }
            const double mid = 0.5 * (a + bnd);
            if (std::sqrt(b2 + mid * mid) < R - r)
            {
              continue; // inside the shell: empty
            }
            const int steps = std::max(16, static_cast<int>(std::ceil((bnd - a) / (r / 64))));
            const double ds = (bnd - a) / steps;
            for (int k = 0; k < steps; ++k)
            {
              const double sm = a + (k + 0.5) * ds;
              const double f = std::sqrt(b2 + sm * sm);
              const double alpha = shell.Opacity(f);
              if (alpha <= 0)
              {
                continue;
              }
              const double sigma = -std::log1p(-alpha) / shell.Unit;
              const double t = std::exp(-sigma * ds);
              double c[3];
              shell.Colour(f, c);
              for (int ch = 0; ch < 3; ++ch)
              {
                L[ch] += T * c[ch] * (1.0 - t);
              }
              T *= t;
            }
          }
          const std::size_t p = static_cast<std::size_t>(py) * size + px;
          for (int ch = 0; ch < 3; ++ch)
          {
            img.Rgb[3 * p + ch] = static_cast<float>(L[ch]);
          }
          img.Transmittance[p] = static_cast<float>(T);
        }
      }
    });
  return img;
}

void SphereCameras(const SphereShell& shell, vtkCamera* full, vtkCamera* closeup)
{
  full->SetPosition(0, 0, 3.2);
  full->SetFocalPoint(0, 0, 0);
  full->SetViewUp(0, 1, 0);
  full->SetViewAngle(30);
  full->SetClippingRange(1.0, 6.0);
  // A quarter of the way round the silhouette, 6x closer: the rim at the pixel scale.
  const double c = shell.Radius / std::sqrt(2.0);
  closeup->SetPosition(c, c, 3.2);
  closeup->SetFocalPoint(c, c, 0);
  closeup->SetViewUp(0, 1, 0);
  closeup->SetViewAngle(5);
  closeup->SetClippingRange(1.0, 6.0);
}

struct Settings
{
  std::string ImagesDir;
  int SphereSize = 256;
  int HeadSize = 320;
  int Repeats = 5;
  int Threads = 0;
  bool Upsample = true;
};

bool Write(const voex::Rgb8Image& image, const Settings& s, const std::string& name)
{
  return voex::WritePNG(image, s.ImagesDir + "/" + name);
}

/// One grid of one shell: both orders at the steps h, h/2, h/4, h/8 and step-converged,
/// against the exact image; images at the standard step h/2.
struct SphereCase
{
  int N;
  bool Sweep = true;     // all steps, else the standard step only
  bool Analytic = false; // also post with the analytic quadrature
  bool Images = true;
  bool Shaded = false;
};

void RunSphereCase(const Settings& set, const SphereShell& shell, const std::string& colourName,
  const SphereCase& sc, vtkCamera* full, vtkCamera* closeup, const voex::FloatImage& truth,
  const voex::FloatImage& truthClose, std::vector<Row>& rows)
{
  const int n = sc.N;
  const double r = shell.Thickness;
  const double h = 2.0 / (n - 1);
  const std::string config = "N=" + std::to_string(n) + " r=" + Sig(r) + " (r/h=" + Sig(r / h, 2) +
    ")" + (colourName.empty() ? "" : ", " + colourName);
  const std::string tag =
    "sphere-N" + std::to_string(n) + "-r" + Sig(r) + (colourName.empty() ? "" : "-" + colourName);
  auto colour = shell.ColourFunction();
  const OneDClassification tf = shell.OneD();
  auto postProperty = TransferFunctionProperty(colour, tf.Function(0.0, 2.0), shell.Unit);
  auto preProperty = ClassifiedProperty(shell.Unit);

  vtkSmartPointer<vtkImageData> field = SphereField(n);
  const double gMeasured = TypicalGradient(field, tf.Contours[0], set.Threads).Median;
  PreClassified pre =
    LevoyPipeline(field, tf.Contours, colour, Shading{}, nullptr, set.Threads, set.Repeats);
  std::cout << "- " << config << ": grid " << n << "^3, h = " << Sig(h, 4)
            << "; typical |grad f| measured as for the head " << Sig(gMeasured, 5)
            << " (exact 1); classify " << Fixed(pre.Classify.Ms, 1) << " ms, shade "
            << Fixed(pre.Shade.Ms, 1) << " ms\n"
            << std::flush;

  Caster preCaster(pre.Rgba, preProperty, full, set.SphereSize, set.Threads);
  Caster postCaster(field, postProperty, full, set.SphereSize, set.Threads);
  // Step-converged images of each order at this grid: step min(h, r) / 16.
  const double fine = std::min(h, r) / 16;
  preCaster.Set(fine, Midpoint, ReferenceTermination);
  postCaster.Set(fine, Midpoint, ReferenceTermination);
  const voex::FloatImage preLimit = preCaster.Render();
  const voex::FloatImage postLimit = postCaster.Render();
  {
    Row row{ "sphere", config, "pre (Levoy)", "step-converged at this grid" };
    row.Step = fine;
    row.Error = voex::CompareFloat(preLimit, truth);
    rows.push_back(row);
    row.Order = "post (1-D TF)";
    row.Error = voex::CompareFloat(postLimit, truth);
    rows.push_back(row);
  }

  std::vector<voex::FloatImage> standard(2);
  voex::FloatImage postFiner;
  std::vector<double> steps = { h / 2 };
  if (sc.Sweep)
  {
    steps = { h, h / 2, h / 4, h / 8 };
  }
  for (double step : steps)
  {
    const bool isStandard = step == h / 2;
    for (int o = 0; o < 2; ++o)
    {
      Caster& c = o == 0 ? preCaster : postCaster;
      c.Set(step, Midpoint, FrameTermination);
      const voex::FloatImage img = c.Render();
      Row row{ "sphere", config, o == 0 ? "pre (Levoy)" : "post (1-D TF)" };
      row.Step = step;
      row.Error = voex::CompareFloat(img, truth);
      row.SelfError = voex::CompareFloat(img, o == 0 ? preLimit : postLimit);
      row.HasSelf = true;
      const int repeats = isStandard ? set.Repeats : std::min(3, set.Repeats);
      const Timed t = c.Time(repeats);
      row.Ms = t.Ms;
      row.CpuMs = t.CpuMs;
      row.Note = std::string(isStandard ? "standard step h/2; " : "") + "time: median of " +
        std::to_string(repeats);
      if (isStandard)
      {
        standard[o] = img;
      }
      row.Samples = c.Samples();
      if (o == 1 && step == h / 8)
      {
        postFiner = img;
      }
      rows.push_back(row);
    }
  }
  if (sc.Analytic)
  {
    // Pre-integration on the fly: the analytic quadrature integrates the TF exactly along
    // pieces on which the field is linear, which lifts the step bound of post-classification.
    postCaster.Set(h / 2, Analytic, FrameTermination);
    double ms = 0;
    const voex::FloatImage img = postCaster.Render(&ms);
    Row row{ "sphere", config, "post (1-D TF)", "analytic quadrature; time: one frame" };
    row.Step = h / 2;
    row.Quadrature = "analytic";
    row.Error = voex::CompareFloat(img, truth);
    row.SelfError = voex::CompareFloat(img, postLimit);
    row.HasSelf = true;
    row.Ms = ms;
    row.Samples = postCaster.Samples();
    rows.push_back(row);
  }
  if (!sc.Images)
  {
    return;
  }
  // [pre | post | exact] at the standard step; errors x gain of pre, post, post at h/8.
  Write(Beside({ ToRgb8(standard[0]), ToRgb8(standard[1]), ToRgb8(truth) }), set, tag + ".png");
  if (!postFiner.Rgb.empty())
  {
    Write(Beside({ Difference(standard[0], truth, ErrorGain),
            Difference(standard[1], truth, ErrorGain), Difference(postFiner, truth, ErrorGain) }),
      set, tag + "-error.png");
  }

  // The close-up of the rim: pre and post at h/2, post at h/8, exact.
  Caster preClose(pre.Rgba, preProperty, closeup, set.SphereSize, set.Threads);
  Caster postClose(field, postProperty, closeup, set.SphereSize, set.Threads);
  preClose.Set(h / 2, Midpoint, FrameTermination);
  postClose.Set(h / 2, Midpoint, FrameTermination);
  const voex::FloatImage pc = preClose.Render(), qc = postClose.Render();
  postClose.Set(h / 8, Midpoint, FrameTermination);
  const voex::FloatImage qc8 = postClose.Render();
  Write(
    Beside({ ToRgb8(pc), ToRgb8(qc), ToRgb8(qc8), ToRgb8(truthClose) }), set, tag + "-closeup.png");
  {
    Row row{ "sphere-closeup", config, "pre (Levoy)", "rim close-up" };
    row.Step = h / 2;
    row.Error = voex::CompareFloat(pc, truthClose);
    rows.push_back(row);
    row.Order = "post (1-D TF)";
    row.Error = voex::CompareFloat(qc, truthClose);
    rows.push_back(row);
    row.Step = h / 8;
    row.Error = voex::CompareFloat(qc8, truthClose);
    rows.push_back(row);
  }

  // What the pre-classified order also gives: Phong shading with per-voxel normals.
  if (sc.Shaded)
  {
    PreClassified shaded =
      LevoyPipeline(field, tf.Contours, colour, Shading{ true }, full, set.Threads, 1);
    Caster c(shaded.Rgba, preProperty, full, set.SphereSize, set.Threads);
    c.Set(h / 2, Midpoint, FrameTermination);
    Write(Beside({ ToRgb8(standard[0]), ToRgb8(c.Render()) }), set, tag + "-shaded.png");
  }
}

void RunSphere(const Settings& set, std::vector<Row>& rows)
{
  std::cout << "## Analytic sphere\n\n";
  vtkNew<vtkCamera> full, closeup;
  voex::FloatImage validation[2];
  const double thicknesses[2] = { 0.025, 0.1 };
  for (int ti = 0; ti < 2; ++ti)
  {
    for (int variant = 0; variant < 2; ++variant)
    {
      SphereShell shell;
      shell.Thickness = thicknesses[ti];
      shell.Unit = shell.Thickness;
      shell.Ramp = 0.1 * shell.Thickness;
      std::string colourName;
      if (variant == 1)
      {
        // One colour: no colour transition, so only the opacity's reconstruction differs.
        for (int k = 0; k < 3; ++k)
        {
          shell.Inner[k] = shell.Outer[k] = 0.8;
        }
        colourName = "grey";
      }
      SphereCameras(shell, full, closeup);
      const double t0 = voex::NowMs();
      const voex::FloatImage truth = SphereTruth(shell, full, set.SphereSize);
      const voex::FloatImage truthClose = SphereTruth(shell, closeup, set.SphereSize);
      std::cout << "Shell R = " << shell.Radius << ", r = " << shell.Thickness
                << ", alpha_v = " << shell.Alpha << ", unit distance " << shell.Unit << ", "
                << (variant == 0 ? "orange inside R, blue outside" : "one colour (grey)")
                << ": exact images in " << Fixed(voex::NowMs() - t0, 0) << " ms\n\n"
                << std::flush;
      if (variant == 0)
      {
        for (int n : { 33, 65, 129 })
        {
          SphereCase sc{ n };
          sc.Analytic = n == 65 && ti == 0; // one frame costs seconds: once is enough
          sc.Shaded = n == 65;
          RunSphereCase(set, shell, colourName, sc, full, closeup, truth, truthClose, rows);
        }
      }
      else
      {
        SphereCase sc{ 65 };
        sc.Sweep = false;
        sc.Images = false;
        RunSphereCase(set, shell, colourName, sc, full, closeup, truth, truthClose, rows);
      }
      std::cout << "\n";
    }
  }
  std::cout << "Validation of the exact image: post (1-D TF), step-converged on the 129^3 grid, "
               "differs from it only by the trilinear interpolation of |x| (radial error "
               "below h^2 / (8 R) = "
            << Sig(std::pow(2.0 / 128, 2) / (8 * 0.6), 2) << "):";
  for (const Row& r : rows)
  {
    if (r.Scene == "sphere" && r.Config.rfind("N=129", 0) == 0 && r.Order == "post (1-D TF)" &&
      !r.HasSelf)
    {
      std::cout << " [" << r.Config << ": RMSE " << Fixed(r.Error.Rmse, 5) << ", max "
                << Fixed(r.Error.MaxAbs, 4) << "]";
    }
  }
  std::cout << "\n\n" << std::flush;
}

// ---------------------------------------------------------------------------------------
// The CT head

/// Trilinear 2x upsampling to (2n - 1) points per axis, float: at the new points the
/// trilinear interpolant F of the input, so the trilinear interpolant of the output is F
/// again (a fine cell lies in one coarse cell, where F is trilinear).
vtkSmartPointer<vtkImageData> Upsample2x(vtkImageData* in)
{
  int d[3];
  in->GetDimensions(d);
  double sp[3], org[3];
  in->GetSpacing(sp);
  in->GetOrigin(org);
  vtkDataArray* s = in->GetPointData()->GetScalars();
  std::vector<float> v(static_cast<std::size_t>(s->GetNumberOfTuples()));
  for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
  {
    v[i] = static_cast<float>(s->GetComponent(i, 0));
  }
  const int D[3] = { 2 * d[0] - 1, 2 * d[1] - 1, 2 * d[2] - 1 };
  auto out = vtkSmartPointer<vtkImageData>::New();
  out->SetDimensions(D);
  out->SetSpacing(sp[0] / 2, sp[1] / 2, sp[2] / 2);
  out->SetOrigin(org);
  vtkNew<vtkFloatArray> f;
  f->SetName("f");
  f->SetNumberOfTuples(static_cast<vtkIdType>(D[0]) * D[1] * D[2]);
  float* o = f->GetPointer(0);
  auto at = [&](int i, int j, int k)
  { return static_cast<double>(v[(static_cast<std::size_t>(k) * d[1] + j) * d[0] + i]); };
  vtkSMPTools::For(0, D[2],
    [&](vtkIdType k0, vtkIdType k1)
    {
      for (vtkIdType K = k0; K < k1; ++K)
      {
        const int k = static_cast<int>(K / 2), kk = std::min(k + static_cast<int>(K & 1), d[2] - 1);
        const double wk = (K & 1) ? 0.5 : 0.0;
        for (int J = 0; J < D[1]; ++J)
        {
          const int j = J / 2, jj = std::min(j + (J & 1), d[1] - 1);
          const double wj = (J & 1) ? 0.5 : 0.0;
          for (int I = 0; I < D[0]; ++I)
          {
            const int i = I / 2, ii = std::min(i + (I & 1), d[0] - 1);
            const double wi = (I & 1) ? 0.5 : 0.0;
            auto lerp = [](double a, double b, double w) { return a + w * (b - a); };
            const double c00 = lerp(at(i, j, k), at(ii, j, k), wi);
            const double c10 = lerp(at(i, jj, k), at(ii, jj, k), wi);
            const double c01 = lerp(at(i, j, kk), at(ii, j, kk), wi);
            const double c11 = lerp(at(i, jj, kk), at(ii, jj, kk), wi);
            o[(static_cast<std::size_t>(K) * D[1] + J) * D[0] + I] =
              static_cast<float>(lerp(lerp(c00, c10, wj), lerp(c01, c11, wj), wk));
          }
        }
      }
    });
  out->GetPointData()->SetScalars(f);
  return out;
}

void RunHead(const Settings& set, vtkImageData* head, std::vector<Row>& rows)
{
  std::cout << "## CT head\n\n";
  const double unit = voex::CTHeadOpacityUnitDistance();
  // r = 0.75 mm: the widest r for which the 1-D triangles (W = r G, about 400 HU) stay
  // clear of the soft-tissue plateau (0..80 HU); with r = 1 mm the bone triangle reaches
  // down to about 10 HU and fills the head with fog (Levoy's gradient factor is what
  // keeps homogeneous tissue transparent).
  const std::vector<IsoContour> contours = { { "skin", -500.0, 0.3, 0.75 },
    { "bone", 500.0, 0.8, 0.75 } };
  vtkSmartPointer<vtkVolumeProperty> headProperty = voex::MakeCTHeadProperty();
  vtkColorTransferFunction* colour = headProperty->GetRGBTransferFunction(0);
  double range[2];
  head->GetPointData()->GetScalars()->GetRange(range);

  OneDClassification tf;
  tf.Contours = contours;
  std::cout << "Contours (f_v HU, alpha_v, r mm) and their 1-D triangles (half-width W = r G, "
               "G the opacity-weighted median of |grad f| over the voxels Levoy's contour "
               "makes visible):\n\n";
  for (const IsoContour& c : contours)
  {
    const GradientStats gs = TypicalGradient(head, c, set.Threads);
    const double g = gs.Median;
    tf.HalfWidths.push_back(c.Thickness * g);
    std::cout << "- " << c.Name << ": f_v = " << c.Value << ", alpha_v = " << c.Opacity
              << ", r = " << c.Thickness << " mm; G = " << Fixed(g, 1)
              << " HU/mm, W = " << Fixed(c.Thickness * g, 1) << " HU: triangle ["
              << Fixed(c.Value - c.Thickness * g, 0) << ", " << Fixed(c.Value + c.Thickness * g, 0)
              << "] HU. |grad f| on the visible "
              << "voxels: 99th percentile " << Fixed(gs.P99, 0) << ", max " << Fixed(gs.Max, 0)
              << " HU/mm; Bergner's bound W / (2 |grad f|) at the 99th percentile: "
              << Sig(c.Thickness * g / (2 * gs.P99), 2) << " mm\n";
  }
  std::cout << "- colour: the CT head scene's colour TF; ScalarOpacityUnitDistance " << unit
            << " mm; data range [" << range[0] << ", " << range[1] << "] HU\n\n"
            << std::flush;

  vtkNew<vtkCamera> camera;
  voex::SetupCTHeadCamera(camera, head);
  vtkNew<vtkCamera> closeup;
  closeup->DeepCopy(camera);
  closeup->Zoom(2.5); // eyes and nose

  auto postProperty = TransferFunctionProperty(colour, tf.Function(range[0], range[1]), unit);
  auto preProperty = ClassifiedProperty(unit);

  PreClassified levoy =
    LevoyPipeline(head, contours, colour, Shading{}, nullptr, set.Threads, set.Repeats);
  PreClassified oneD = OneDPipeline(head, tf, colour, set.Threads, set.Repeats);
  std::cout << "One-off per-voxel work (median of " << set.Repeats << ", "
            << head->GetNumberOfPoints() << " voxels; wall ms, CPU ms in brackets): "
            << "vtkLevoyClassifier " << Fixed(levoy.Classify.Ms, 1) << " ("
            << Fixed(levoy.Classify.CpuMs, 0) << "), vtkLevoyShader " << Fixed(levoy.Shade.Ms, 1)
            << " (" << Fixed(levoy.Shade.CpuMs, 0) << "); the 1-D opacity per voxel "
            << Fixed(oneD.Classify.Ms, 1) << ", its shading " << Fixed(oneD.Shade.Ms, 1) << "\n\n"
            << std::flush;

  Caster post(head, postProperty, camera, set.HeadSize, set.Threads);
  Caster preLevoy(levoy.Rgba, preProperty, camera, set.HeadSize, set.Threads);
  Caster pre1D(oneD.Rgba, preProperty, camera, set.HeadSize, set.Threads);

  // First frames at the standard step: they include the one-off conversion of the input
  // (RGBA -> opacity-weighted float volume; scalars -> float volume and TF table).
  {
    double first[3];
    Caster* c[3] = { &preLevoy, &pre1D, &post };
    for (int i = 0; i < 3; ++i)
    {
      c[i]->Set(0.5, Midpoint, FrameTermination);
      c[i]->Render(&first[i]);
    }
    std::cout << "First frames at 0.5 mm (with the renderer's one-off conversion of its input): "
                 "pre Levoy "
              << Fixed(first[0], 0) << " ms, pre 1-D " << Fixed(first[1], 0) << " ms, post "
              << Fixed(first[2], 0) << " ms (steady-state frames are in the table)\n"
              << std::flush;
  }

  // The reference: the 1-D classification of F, i.e. post-classification, step-converged.
  const double refStep = 1.0 / 16;
  post.Set(refStep, Midpoint, ReferenceTermination);
  double firstPost = 0;
  const voex::FloatImage truth = post.Render(&firstPost);
  preLevoy.Set(refStep, Midpoint, ReferenceTermination);
  pre1D.Set(refStep, Midpoint, ReferenceTermination);
  double firstLevoy = 0, first1D = 0;
  const voex::FloatImage levoyLimit = preLevoy.Render(&firstLevoy);
  const voex::FloatImage oneDLimit = pre1D.Render(&first1D);
  std::cout << "Step-converged images at " << refStep << " mm, termination error 1e-5: post "
            << Fixed(firstPost, 0) << " ms, pre Levoy " << Fixed(firstLevoy, 0) << " ms, pre 1-D "
            << Fixed(first1D, 0) << " ms\n"
            << std::flush;
  {
    Row row{ "head", "1x", "pre (1-D TF)", "step-converged at this grid" };
    row.Step = refStep;
    row.Error = voex::CompareFloat(oneDLimit, truth);
    rows.push_back(row);
    row.Order = "pre (Levoy)";
    row.Note = "step-converged, vs the 1-D reference: the classifications differ";
    row.Error = voex::CompareFloat(levoyLimit, truth);
    rows.push_back(row);
  }

  // The pre-classified orders on a 2x grid holding F exactly: how they approach their
  // limits as the voxels shrink.
  voex::FloatImage levoyUp, oneDUp;
  bool haveUp = false;
  const double upStep = 1.0 / 8;
  if (set.Upsample)
  {
    double t0 = voex::NowMs();
    vtkSmartPointer<vtkImageData> up = Upsample2x(head);
    std::cout << "Upsampled 2x (" << up->GetNumberOfPoints() << " points) in "
              << Fixed(voex::NowMs() - t0, 0) << " ms\n"
              << std::flush;
    {
      PreClassified p = OneDPipeline(up, tf, colour, set.Threads, 1);
      Caster c(p.Rgba, preProperty, camera, set.HeadSize, set.Threads);
      c.Set(upStep, Midpoint, ReferenceTermination);
      oneDUp = c.Render();
    }
    {
      PreClassified p = LevoyPipeline(up, contours, colour, Shading{}, nullptr, set.Threads, 1);
      std::cout << "  Levoy on the 2x grid: classify " << Fixed(p.Classify.Ms, 0) << " ms, shade "
                << Fixed(p.Shade.Ms, 0) << " ms\n"
                << std::flush;
      Caster c(p.Rgba, preProperty, camera, set.HeadSize, set.Threads);
      c.Set(upStep, Midpoint, ReferenceTermination);
      levoyUp = c.Render();
    }
    haveUp = true;
    Row row{ "head", "2x grid", "pre (1-D TF)", "step-converged on the 2x grid" };
    row.Step = upStep;
    row.Error = voex::CompareFloat(oneDUp, truth);
    rows.push_back(row);
    row.Order = "pre (Levoy)";
    row.Note = "2x grid, vs the 1-D reference: the classifications differ";
    row.Error = voex::CompareFloat(levoyUp, truth);
    rows.push_back(row);
    row.Config = "1x";
    row.Step = refStep;
    row.Note = "1x step-converged vs Levoy on the 2x grid (Levoy's own reference)";
    row.Error = voex::CompareFloat(levoyLimit, levoyUp);
    rows.push_back(row);
    std::cout << "\n";
  }

  // Frames at the usual steps; the standard step 0.5 mm (about h/2) is timed.
  const double steps[4] = { 1.0, 0.5, 0.25, 0.125 };
  voex::FloatImage std1D, stdLevoy, stdPost, finePost;
  for (double step : steps)
  {
    struct Order
    {
      Caster* C;
      const char* Name;
      const voex::FloatImage* Limit;
      const voex::FloatImage* Ref;
      voex::FloatImage* Keep;
    };
    const Order orders[3] = { { &preLevoy, "pre (Levoy)", &levoyLimit,
                                haveUp ? &levoyUp : &levoyLimit, &stdLevoy },
      { &pre1D, "pre (1-D TF)", &oneDLimit, &truth, &std1D },
      { &post, "post (1-D TF)", &truth, &truth, &stdPost } };
    for (const Order& o : orders)
    {
      o.C->Set(step, Midpoint, FrameTermination);
      const voex::FloatImage img = o.C->Render();
      Row row{ "head", "1x", o.Name };
      row.Step = step;
      row.Error = voex::CompareFloat(img, *o.Ref);
      row.SelfError = voex::CompareFloat(img, *o.Limit);
      row.HasSelf = true;
      if (o.C == &preLevoy)
      {
        row.Note = haveUp ? "error vs Levoy on the 2x grid; " : "error vs its own limit; ";
      }
      const int repeats = step == 0.5 ? set.Repeats : std::min(3, set.Repeats);
      const Timed t = o.C->Time(repeats);
      row.Ms = t.Ms;
      row.CpuMs = t.CpuMs;
      row.Note += std::string(step == 0.5 ? "standard step; " : "") + "time: median of " +
        std::to_string(repeats);
      if (step == 0.5)
      {
        *o.Keep = img;
      }
      row.Samples = o.C->Samples();
      if (step == 0.125 && o.C == &post)
      {
        finePost = img;
      }
      rows.push_back(row);
    }
  }
  {
    post.Set(0.5, Analytic, FrameTermination);
    double ms = 0;
    const voex::FloatImage img = post.Render(&ms);
    Row row{ "head", "1x", "post (1-D TF)", "analytic quadrature; time: one frame" };
    row.Step = 0.5;
    row.Quadrature = "analytic";
    row.Error = voex::CompareFloat(img, truth);
    row.SelfError = row.Error;
    row.HasSelf = true;
    row.Ms = ms;
    row.Samples = post.Samples();
    rows.push_back(row);
  }

  // [pre Levoy | pre 1-D | post | reference] at 0.5 mm; errors of pre Levoy against its
  // 2x reference, of pre 1-D and post against the reference, and of post at 1/8 mm.
  Write(
    Beside({ ToRgb8(stdLevoy), ToRgb8(std1D), ToRgb8(stdPost), ToRgb8(truth) }), set, "head.png");
  Write(Beside({ Difference(stdLevoy, haveUp ? levoyUp : levoyLimit, ErrorGain),
          Difference(std1D, truth, ErrorGain), Difference(stdPost, truth, ErrorGain),
          Difference(finePost, truth, ErrorGain) }),
    set, "head-error.png");
  if (haveUp)
  {
    Write(Beside({ ToRgb8(levoyUp), ToRgb8(oneDUp) }), set, "head-2x.png");
  }

  // Close-up of the face at the standard step: the four images again.
  {
    Caster a(levoy.Rgba, preProperty, closeup, set.HeadSize, set.Threads);
    Caster b(oneD.Rgba, preProperty, closeup, set.HeadSize, set.Threads);
    Caster c(head, postProperty, closeup, set.HeadSize, set.Threads);
    a.Set(0.5, Midpoint, FrameTermination);
    b.Set(0.5, Midpoint, FrameTermination);
    c.Set(0.5, Midpoint, FrameTermination);
    const voex::FloatImage ia = a.Render(), ib = b.Render(), ic = c.Render();
    c.Set(refStep, Midpoint, ReferenceTermination);
    const voex::FloatImage ref = c.Render();
    Write(Beside({ ToRgb8(ia), ToRgb8(ib), ToRgb8(ic), ToRgb8(ref) }), set, "head-closeup.png");
    const char* names[2] = { "pre (1-D TF)", "post (1-D TF)" };
    const voex::FloatImage* imgs[2] = { &ib, &ic };
    for (int i = 0; i < 2; ++i)
    {
      Row row{ "head-closeup", "1x", names[i], "face close-up vs post at 1/16 mm" };
      row.Step = 0.5;
      row.Error = voex::CompareFloat(*imgs[i], ref);
      rows.push_back(row);
    }
  }

  // What the pre-classified order adds: Phong shading with per-voxel normals (headlight),
  // at this r and at r = 1.5 mm (about 1.5 voxels, the thickness Levoy's classification is
  // meant for, and one that no 1-D TF can match on this data).
  for (double r : { 0.75, 1.5 })
  {
    std::vector<IsoContour> c = contours;
    for (IsoContour& k : c)
    {
      k.Thickness = r;
    }
    PreClassified shaded = LevoyPipeline(head, c, colour, Shading{ true }, camera, set.Threads, 1);
    Caster full(shaded.Rgba, preProperty, camera, set.HeadSize, set.Threads);
    full.Set(0.5, Midpoint, FrameTermination);
    Caster zoom(shaded.Rgba, preProperty, closeup, set.HeadSize, set.Threads);
    zoom.Set(0.5, Midpoint, FrameTermination);
    std::vector<voex::Rgb8Image> parts = { ToRgb8(full.Render()), ToRgb8(zoom.Render()) };
    if (r != 0.75)
    {
      PreClassified flat = LevoyPipeline(head, c, colour, Shading{}, nullptr, set.Threads, 1);
      Caster f(flat.Rgba, preProperty, camera, set.HeadSize, set.Threads);
      f.Set(0.5, Midpoint, FrameTermination);
      parts.insert(parts.begin(), ToRgb8(f.Render()));
    }
    const std::string name = r == 0.75 ? "head-shaded.png" : "head-levoy-r1.5.png";
    Write(Beside(parts), set, name);
    std::cout << "Shaded pre-classified head, r = " << r << " mm: classify "
              << Fixed(shaded.Classify.Ms, 0) << " ms, shade (Phong) " << Fixed(shaded.Shade.Ms, 0)
              << " ms -> " << name << "\n"
              << std::flush;
  }

  // Why r = 0.75 mm: at r = 1 mm the 1-D triangles reach the soft-tissue plateau.
  {
    std::vector<IsoContour> c = contours;
    OneDClassification wide;
    for (IsoContour& k : c)
    {
      k.Thickness = 1.0;
      wide.Contours.push_back(k);
      wide.HalfWidths.push_back(k.Thickness * TypicalGradient(head, k, set.Threads).Median);
    }
    PreClassified flat = LevoyPipeline(head, c, colour, Shading{}, nullptr, set.Threads, 1);
    Caster a(flat.Rgba, preProperty, camera, set.HeadSize, set.Threads);
    a.Set(0.5, Midpoint, FrameTermination);
    auto wideProperty = TransferFunctionProperty(colour, wide.Function(range[0], range[1]), unit);
    Caster b(head, wideProperty, camera, set.HeadSize, set.Threads);
    b.Set(0.5, Midpoint, FrameTermination);
    Write(Beside({ ToRgb8(a.Render()), ToRgb8(b.Render()) }), set, "head-r1.png");
    std::cout << "r = 1 mm (head-r1.png, pre Levoy | post 1-D): triangles";
    for (std::size_t n = 0; n < c.size(); ++n)
    {
      std::cout << " " << c[n].Name << " [" << Fixed(c[n].Value - wide.HalfWidths[n], 0) << ", "
                << Fixed(c[n].Value + wide.HalfWidths[n], 0) << "] HU";
    }
    std::cout << "; the 1-D opacity at 40 HU (soft tissue) is " << Sig(wide.Opacity(40.0), 2)
              << " per mm (at r = 0.75 mm: " << Sig(tf.Opacity(40.0), 2) << ")\n"
              << std::flush;
  }
  std::cout << "\n";
}

} // namespace

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "no-sphere", "no-head", "no-upsample", "help" });
  if (opt.Has("help"))
  {
    Usage();
    return 0;
  }
  if (!opt.CheckKnown({ "data", "images", "csv", "sphere-size", "head-size", "repeats", "threads",
        "no-sphere", "no-head", "no-upsample", "help" }))
  {
    Usage();
    return 2;
  }
  Settings set;
  set.ImagesDir = opt.Get("images", voex::DefaultOutputDirectory() + "/classification-order");
  set.SphereSize = std::max(16, opt.GetInt("sphere-size", 256));
  set.HeadSize = std::max(16, opt.GetInt("head-size", 320));
  set.Repeats = std::max(1, opt.GetInt("repeats", 5));
  set.Threads = std::max(0, opt.GetInt("threads", 0));
  set.Upsample = !opt.Has("no-upsample");
  const std::string dataDir = opt.Get("data", voex::DefaultDataDirectory());
  if (!voex::MakeDirectories(set.ImagesDir))
  {
    return 1;
  }
  // ParaView's VTK defaults to the Sequential SMP backend; the filters and the ray caster
  // would pick STDThread themselves, this makes it explicit (and threads the study's own
  // loops).
  if (!std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    vtkSMPTools::SetBackend("STDThread");
  }
  if (set.Threads > 0)
  {
    vtkSMPTools::Initialize(set.Threads);
  }

  const double start = voex::NowMs();
  const std::string loadBefore = voex::LoadAverage();
  std::cout
    << "# Classification order study (classify-then-interpolate vs interpolate-then-classify)\n\n"
    << "- CPU: " << voex::CpuModel() << "; nproc " << voex::LogicalCpuCount() << "\n"
    << "- VTK " << voex::VtkVersion() << "\n"
    << "- vtkSMPTools backend " << vtkSMPTools::GetBackend() << ", "
    << vtkSMPTools::GetEstimatedNumberOfThreads() << " threads (NumberOfThreads " << set.Threads
    << (set.Threads == 0 ? " = all" : "") << ")\n"
    << "- load average at start (1, 5, 15 min): " << loadBefore << "\n"
    << "- emission + absorption, front-to-back, equidistant traversal, trilinear; frames "
       "with EarlyTerminationError 1e-3, references 1e-5; times are medians of "
    << set.Repeats << " frames (wall, and process CPU over all threads)\n"
    << "- errors: RGB radiance over black, each channel clamped to [0, 1], over all "
       "pixels and channels\n\n";

  std::vector<Row> sphereRows, headRows;
  if (!opt.Has("no-sphere"))
  {
    RunSphere(set, sphereRows);
    PrintRows(sphereRows, "exact", "same order, step-converged");
    std::cout << std::flush;
  }
  if (!opt.Has("no-head"))
  {
    vtkSmartPointer<vtkImageData> head = voex::ReadCTHead(dataDir);
    if (!head)
    {
      return 1;
    }
    RunHead(set, head, headRows);
    PrintRows(headRows, "reference", "same order, step-converged");
  }
  std::cout << "Load average at the end: " << voex::LoadAverage() << "; total "
            << Fixed((voex::NowMs() - start) / 1000.0, 1) << " s\n";
  std::cout << "Images in " << set.ImagesDir << "\n";
  if (opt.Has("csv"))
  {
    std::vector<Row> all = sphereRows;
    all.insert(all.end(), headRows.begin(), headRows.end());
    WriteCsv(all, opt.Get("csv", ""));
  }
  return 0;
}
