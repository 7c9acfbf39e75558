// vtkLevoyClassifier and vtkLevoyShader: Levoy's closed forms through VTK images
// (spacing, origin, extent, direction matrix, scalar types), outputs, bad input, lights,
// threads. Tolerances are derived in comments; u_f = 2^-24 and u_d = 2^-53.
#include "VtkTestUtilities.h"
#include "vtkLevoyClassifier.h"
#include "vtkLevoyShader.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkCommand.h"
#include "vtkDoubleArray.h"
#include "vtkExtentTranslator.h"
#include "vtkImageAlgorithm.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkLight.h"
#include "vtkMatrix3x3.h"
#include "vtkObjectFactory.h"
#include "vtkShortArray.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTransform.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

using namespace vo_vtk_test;

namespace
{
constexpr double FloatEps = 5.9604644775390625e-08;   // 2^-24
constexpr double DoubleEps = 1.1102230246251565e-16;  // 2^-53
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();

struct Geometry
{
  int Dims[3] = { 5, 4, 3 };
  int ExtentStart[3] = { 0, 0, 0 };
  double Spacing[3] = { 1, 1, 1 };
  double Origin[3] = { 0, 0, 0 };
  double Direction[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
};

/// An image with point scalars f(world position) of the given VTK type (float, double or
/// short); positions come from VTK's own TransformIndexToPhysicalPoint.
vtkSmartPointer<vtkImageData> MakeField(
  const Geometry& g, const std::function<double(const double*)>& f, int type = VTK_FLOAT)
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetExtent(g.ExtentStart[0], g.ExtentStart[0] + g.Dims[0] - 1, g.ExtentStart[1],
    g.ExtentStart[1] + g.Dims[1] - 1, g.ExtentStart[2], g.ExtentStart[2] + g.Dims[2] - 1);
  img->SetSpacing(g.Spacing);
  img->SetOrigin(g.Origin);
  img->SetDirectionMatrix(g.Direction);
  vtkSmartPointer<vtkDataArray> s;
  if (type == VTK_DOUBLE)
  {
    s = vtkSmartPointer<vtkDoubleArray>::New();
  }
  else if (type == VTK_SHORT)
  {
    s = vtkSmartPointer<vtkShortArray>::New();
  }
  else
  {
    s = vtkSmartPointer<vtkFloatArray>::New();
  }
  s->SetName("f");
  s->SetNumberOfTuples(img->GetNumberOfPoints());
  vtkIdType id = 0;
  for (int k = 0; k < g.Dims[2]; ++k)
  {
    for (int j = 0; j < g.Dims[1]; ++j)
    {
      for (int i = 0; i < g.Dims[0]; ++i, ++id)
      {
        double x[3];
        img->TransformIndexToPhysicalPoint(
          g.ExtentStart[0] + i, g.ExtentStart[1] + j, g.ExtentStart[2] + k, x);
        s->SetComponent(id, 0, f(x));
      }
    }
  }
  img->GetPointData()->SetScalars(s);
  return img;
}

std::vector<float> Array(vtkImageData* img, const char* name, int components)
{
  auto* a = vtkFloatArray::SafeDownCast(img->GetPointData()->GetArray(name));
  EXPECT_NE(a, nullptr) << name;
  if (!a)
  {
    return {};
  }
  EXPECT_EQ(a->GetNumberOfComponents(), components) << name;
  EXPECT_EQ(a->GetNumberOfTuples(), img->GetNumberOfPoints()) << name;
  const float* p = a->GetPointer(0);
  return std::vector<float>(p, p + a->GetNumberOfValues());
}

bool AllFinite(const std::vector<float>& v)
{
  for (float x : v)
  {
    if (!std::isfinite(x))
    {
      return false;
    }
  }
  return true;
}

bool AllZero(const std::vector<float>& v)
{
  for (float x : v)
  {
    if (x != 0.f)
    {
      return false;
    }
  }
  return true;
}

vtkSmartPointer<vtkColorTransferFunction> Ramp(double lo, double hi)
{
  auto c = vtkSmartPointer<vtkColorTransferFunction>::New();
  c->AddRGBPoint(lo, 0.0, 0.2, 1.0);
  c->AddRGBPoint(hi, 1.0, 0.6, 0.0);
  return c;
}

/// A rotation (row-major 3x3) with no special angles.
std::array<double, 9> Rotation()
{
  vtkNew<vtkTransform> t;
  t->RotateX(63.0);
  t->RotateY(-40.0);
  t->RotateZ(17.0);
  std::array<double, 9> r{};
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      r[3 * i + j] = t->GetMatrix()->GetElement(i, j);
    }
  }
  return r;
}
}

// ---------------------------------------------------------------------------------------
// Classifier: Levoy's closed forms

// f = f_v everywhere gives alpha_v, for float, double and short scalars (the isovalue is
// compared at float precision, so 0.1 in double matches 0.1 stored as double and read as
// float), and the shaded colours are finite: ambient only (zero gradient).
TEST(LevoyClassifier, ConstantAtTheIsoValueGivesItsOpacity)
{
  Geometry g;
  g.Spacing[0] = 0.3;
  g.Spacing[2] = 2.5;
  for (auto [type, value] : { std::pair<int, double>{ VTK_FLOAT, 0.1 }, { VTK_DOUBLE, 0.1 }, { VTK_SHORT, 100.0 } })
  {
    auto img = MakeField(g, [&](const double*) { return value; }, type);
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(value, 0.45, 0.7);
    c->ComputeNormalsOn();
    c->ComputeGradientMagnitudeOn();
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputConnection(c->GetOutputPort());
    auto ctf = Ramp(0, 200);
    sh->SetColorTransferFunction(ctf);
    sh->AddLightDirection(0.3, -1, -0.5);
    MessageLog logC(c), logS(sh);
    sh->Update();
    EXPECT_EQ(logC.Count(), 0u) << logC.All();
    EXPECT_EQ(logS.Count(), 0u) << logS.All();
    const auto opacity = Array(c->GetOutput(), "Opacity", 1);
    const auto magnitude = Array(c->GetOutput(), "GradientMagnitude", 1);
    const auto normals = Array(c->GetOutput(), "Normals", 3);
    for (float a : opacity)
    {
      EXPECT_EQ(a, 0.45f) << "type " << type;
    }
    EXPECT_TRUE(AllZero(magnitude));
    EXPECT_TRUE(AllZero(normals));
    const auto rgba = Array(sh->GetOutput(), "RGBA", 4);
    double colour[3];
    ctf->GetColor(static_cast<float>(value), colour); // the TF at the voxel's float value
    for (std::size_t p = 0; p < opacity.size(); ++p)
    {
      EXPECT_EQ(rgba[4 * p + 3], 0.45f);
      for (int ch = 0; ch < 3; ++ch)
      {
        EXPECT_TRUE(std::isfinite(rgba[4 * p + ch]));
        // Ambient only: ka c with the one-entry table of a constant volume (c = the TF at
        // the value, rounded to float): u_f relative twice (entry, output).
        EXPECT_NEAR(rgba[4 * p + ch], 0.1 * colour[ch], 2 * FloatEps * 0.1 * colour[ch] + 1e-300);
      }
    }
  }
}

TEST(LevoyClassifier, ConstantOffTheIsoValueGivesZero)
{
  Geometry g;
  auto img = MakeField(g, [](const double*) { return 7.0; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->AddIsoValue(7.001, 1.0, 1e3);
  c->AddIsoValue(6.5, 0.5, 2.0);
  c->Update();
  EXPECT_TRUE(AllZero(Array(c->GetOutput(), "Opacity", 1)));
}

// A ramp f = a x in world coordinates, on an image with anisotropic spacing, an origin
// and an extent that does not start at 0: the exact triangle of half-width r a around
// f_v. With a = 0.25 and dyadic spacing and origin, grid values, differences and the
// gradient are exact; the kernel and the reference each round 3 times (ratio, 1 - ratio,
// product; values <= 1): 6 u_d, then u_f alpha for the float output.
TEST(LevoyClassifier, RampGivesTheExactTriangularProfile)
{
  Geometry g;
  g.Dims[0] = 40;
  g.Dims[1] = 3;
  g.Dims[2] = 2;
  g.ExtentStart[0] = 5;
  g.ExtentStart[1] = -2;
  g.ExtentStart[2] = 7;
  g.Spacing[0] = 0.5;
  g.Spacing[1] = 2.0;
  g.Spacing[2] = 3.0;
  g.Origin[0] = -4.0;
  g.Origin[1] = 1.0;
  g.Origin[2] = 2.0;
  const double a = 0.25, fv = 2.5, r = 2.0, alphaV = 0.9;
  auto img = MakeField(g, [&](const double* x) { return a * x[0]; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->AddIsoValue(fv, alphaV, r);
  c->ComputeGradientMagnitudeOn();
  c->Update();
  const auto opacity = Array(c->GetOutput(), "Opacity", 1);
  const auto magnitude = Array(c->GetOutput(), "GradientMagnitude", 1);
  auto* s = img->GetPointData()->GetScalars();
  int nonzero = 0;
  for (vtkIdType p = 0; p < img->GetNumberOfPoints(); ++p)
  {
    const double f = s->GetComponent(p, 0);
    const double want = alphaV * std::max(0.0, 1.0 - std::fabs(f - fv) / (r * a));
    EXPECT_NEAR(opacity[p], want, FloatEps * want + 6 * DoubleEps) << "f = " << f;
    EXPECT_EQ(magnitude[p], static_cast<float>(a));
    nonzero += opacity[p] > 0;
  }
  // |f - f_v| < r a = 0.5 with f in steps of a h = 0.125: 7 values, 6 points each.
  EXPECT_EQ(nonzero, 7 * 6);
}

// Region boundaries through VTK: the piecewise profile scaled by GradientScale |grad f|.
// Each side rounds about 6 times: 12 u_d, then u_f.
TEST(LevoyClassifier, RegionBoundariesGiveThePiecewiseProfile)
{
  Geometry g;
  g.Dims[0] = 33;
  g.Dims[1] = 2;
  g.Dims[2] = 2;
  g.Spacing[0] = 0.25;
  const double a = 0.5; // f from 0 to 4 in steps of 0.125
  auto img = MakeField(g, [&](const double* x) { return a * x[0]; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->SetClassificationModeToRegionBoundaries();
  c->AddTissue(1.0, 0.2);
  c->AddTissue(2.0, 0.8);
  c->AddTissue(3.0, 0.4);
  c->SetGradientScale(1.5);
  c->AddIsoValue(2.0, 1.0, 1.0); // not used in this mode
  c->Update();
  const auto opacity = Array(c->GetOutput(), "Opacity", 1);
  auto* s = img->GetPointData()->GetScalars();
  for (vtkIdType p = 0; p < img->GetNumberOfPoints(); ++p)
  {
    const double f = s->GetComponent(p, 0);
    double blend = 0;
    if (f >= 1 && f <= 2)
    {
      blend = 0.8 * (f - 1) + 0.2 * (2 - f);
    }
    else if (f > 2 && f <= 3)
    {
      blend = 0.4 * (f - 2) + 0.8 * (3 - f);
    }
    const double want = std::min(1.0, 1.5 * a * blend);
    EXPECT_NEAR(opacity[p], want, FloatEps * want + 12 * DoubleEps) << "f = " << f;
  }
}

// Gradients on a rotated, anisotropic grid: the world gradient c of f = c . x + b.
// The voxels hold f rounded to float (error <= u_f F, F = max |f| over the grid), so an
// index difference (central: half the sum of two errors; one-sided: the sum) is within
// 2 u_f F, and A^-T (rows of norm 1 / s_a per column) turns that into
// 2 u_f F sum_a 1 / s_a per component; the double arithmetic adds < 1e-13 relative and the
// output rounding u_f |g_c|. Normals: 2 |dg| / |c| + u_f per component.
TEST(LevoyClassifier, GradientsHonourSpacingAndRotatedDirection)
{
  Geometry g;
  g.Dims[0] = 6;
  g.Dims[1] = 5;
  g.Dims[2] = 4;
  g.ExtentStart[0] = -3;
  g.Spacing[0] = 0.4;
  g.Spacing[1] = 1.1;
  g.Spacing[2] = 2.3;
  g.Origin[0] = 0.5;
  g.Origin[1] = -0.25;
  g.Origin[2] = 0.75;
  const auto r = Rotation();
  std::copy(r.begin(), r.end(), g.Direction);
  const double cw[3] = { 0.8, -1.3, 0.45 }, b = 0.3;
  auto img = MakeField(g, [&](const double* x) { return b + cw[0] * x[0] + cw[1] * x[1] + cw[2] * x[2]; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->AddIsoValue(0.0, 1.0, 1.0);
  c->ComputeGradientMagnitudeOn();
  c->ComputeNormalsOn();
  c->SetNumberOfThreads(2);
  c->Update();
  const auto magnitude = Array(c->GetOutput(), "GradientMagnitude", 1);
  const auto normals = Array(c->GetOutput(), "Normals", 3);
  ASSERT_NE(c->GetOutput()->GetPointData()->GetNormals(), nullptr);
  double F = 0;
  auto* s = img->GetPointData()->GetScalars();
  for (vtkIdType p = 0; p < img->GetNumberOfPoints(); ++p)
  {
    F = std::max(F, std::fabs(s->GetComponent(p, 0)));
  }
  const double cn = std::sqrt(cw[0] * cw[0] + cw[1] * cw[1] + cw[2] * cw[2]);
  const double dg = 2 * FloatEps * F * (1 / g.Spacing[0] + 1 / g.Spacing[1] + 1 / g.Spacing[2]) + 1e-13 * cn;
  for (vtkIdType p = 0; p < img->GetNumberOfPoints(); ++p)
  {
    EXPECT_NEAR(magnitude[p], cn, std::sqrt(3.0) * dg + FloatEps * cn) << p;
    for (int e = 0; e < 3; ++e)
    {
      EXPECT_NEAR(normals[3 * p + e], cw[e] / cn, 2 * std::sqrt(3.0) * dg / cn + FloatEps) << p;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Bad voxels and bad input

// A NaN voxel changes only its stencil: itself and its axis neighbours get 0 in every
// output (opacity, gradient magnitude, normals, RGBA), all other points are bit-for-bit
// those of the clean volume; one warning gives the count.
TEST(LevoyFilters, NaNVoxelAffectsOnlyItsStencil)
{
  Geometry g;
  g.Dims[0] = 6;
  g.Dims[1] = 5;
  g.Dims[2] = 4;
  g.Spacing[1] = 0.5;
  const auto r = Rotation();
  std::copy(r.begin(), r.end(), g.Direction);
  auto f = [](const double* x) { return std::sin(x[0]) + 0.3 * x[1] * x[1] - 0.1 * x[2]; };
  auto run = [&](vtkImageData* img, std::vector<float>* out, vtkIdType* bad, MessageLog** logOut) {
    auto c = vtkSmartPointer<vtkLevoyClassifier>::New();
    c->SetInputData(img);
    c->AddIsoValue(0.5, 0.8, 1.0);
    c->ComputeGradientMagnitudeOn();
    c->ComputeNormalsOn();
    auto sh = vtkSmartPointer<vtkLevoyShader>::New();
    sh->SetInputConnection(c->GetOutputPort());
    sh->SetColorTransferFunction(Ramp(-2, 3));
    auto* log = new MessageLog(c);
    MessageLog shaderLog(sh); // the same NaN warning, kept off stderr
    sh->Update();
    out[0] = Array(c->GetOutput(), "Opacity", 1);
    out[1] = Array(c->GetOutput(), "GradientMagnitude", 1);
    out[2] = Array(c->GetOutput(), "Normals", 3);
    out[3] = Array(sh->GetOutput(), "RGBA", 4);
    bad[0] = c->GetLastNumberOfBadStencils();
    bad[1] = sh->GetLastNumberOfBadStencils();
    *logOut = log;
  };
  auto clean = MakeField(g, f);
  std::vector<float> ref[4], got[4];
  vtkIdType badRef[2], badGot[2];
  MessageLog *logRef = nullptr, *logGot = nullptr;
  run(clean, ref, badRef, &logRef);
  EXPECT_EQ(badRef[0], 0);
  auto dirty = MakeField(g, f);
  const int bi = 2, bj = 0, bk = 1; // on a face
  const vtkIdType badId = bi + 6 * (bj + 5 * bk);
  dirty->GetPointData()->GetScalars()->SetComponent(badId, 0, NaN);
  run(dirty, got, badGot, &logGot);
  EXPECT_TRUE(logGot->Has("1 voxels are NaN or infinite")) << logGot->All();
  EXPECT_EQ(badGot[0], 6); // itself, 2 neighbours in x, 1 in y (face), 2 in z
  EXPECT_EQ(badGot[1], 6);
  const int widths[4] = { 1, 1, 3, 4 };
  for (int k = 0; k < 4; ++k)
  {
    for (int j = 0; j < 5; ++j)
    {
      for (int i = 0; i < 6; ++i)
      {
        const vtkIdType p = i + 6 * (j + 5 * k);
        const int d = std::abs(i - bi) + std::abs(j - bj) + std::abs(k - bk);
        for (int a = 0; a < 4; ++a)
        {
          const int w = widths[a];
          if (d <= 1)
          {
            for (int e = 0; e < w; ++e)
            {
              EXPECT_EQ(got[a][w * p + e], 0.f) << "array " << a << " point " << p;
            }
          }
          else
          {
            EXPECT_EQ(0, std::memcmp(&got[a][w * p], &ref[a][w * p], w * sizeof(float)))
              << "array " << a << " point " << p;
          }
        }
      }
    }
  }
  for (const auto& v : got)
  {
    EXPECT_TRUE(AllFinite(v));
  }
  delete logRef;
  delete logGot;
}

// Each bad input gets an error or warning saying what is wrong, and a defined output of
// the right size: zeros for what cannot be computed.
TEST(LevoyFilters, BadInputHasDefinedOutput)
{
  Geometry g;
  auto good = MakeField(g, [](const double* x) { return x[0]; });

  { // no scalars
    auto img = vtkSmartPointer<vtkImageData>::New();
    img->SetDimensions(3, 3, 3);
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(1, 1, 1);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("no point scalars")) << log.All();
    const auto o = Array(c->GetOutput(), "Opacity", 1);
    EXPECT_EQ(o.size(), 27u);
    EXPECT_TRUE(AllZero(o));
    EXPECT_EQ(c->GetLastNumberOfBadStencils(), 27);
  }
  { // multi-component scalars
    auto img = vtkSmartPointer<vtkImageData>::New();
    img->SetDimensions(3, 3, 3);
    vtkNew<vtkFloatArray> v;
    v->SetNumberOfComponents(3);
    v->SetNumberOfTuples(27);
    v->Fill(1.0);
    img->GetPointData()->SetScalars(v);
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(1, 1, 1);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("3 components")) << log.All();
    EXPECT_TRUE(AllZero(Array(c->GetOutput(), "Opacity", 1)));
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputData(img);
    sh->SetColorTransferFunction(Ramp(0, 1));
    MessageLog logS(sh);
    sh->Update();
    EXPECT_TRUE(logS.Has("3 components")) << logS.All();
    EXPECT_TRUE(AllZero(Array(sh->GetOutput(), "RGBA", 4)));
  }
  { // cell scalars chosen explicitly
    auto img = vtkSmartPointer<vtkImageData>::New();
    img->SetDimensions(3, 3, 3);
    vtkNew<vtkFloatArray> v;
    v->SetName("cells");
    v->SetNumberOfTuples(8);
    v->Fill(1.0);
    img->GetCellData()->SetScalars(v);
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_CELLS, "cells");
    c->AddIsoValue(1, 1, 1);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("Cell scalars are not supported")) << log.All();
    EXPECT_TRUE(AllZero(Array(c->GetOutput(), "Opacity", 1)));
  }
  { // empty image
    auto img = vtkSmartPointer<vtkImageData>::New();
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputData(img);
    sh->SetColorTransferFunction(Ramp(0, 1));
    MessageLog log(sh);
    sh->Update();
    EXPECT_TRUE(log.Has("empty")) << log.All();
    EXPECT_EQ(sh->GetOutput()->GetNumberOfPoints(), 0);
  }
  { // a single voxel: no gradient at all, opacity alpha_v where f = f_v
    Geometry one;
    one.Dims[0] = one.Dims[1] = one.Dims[2] = 1;
    auto img = MakeField(one, [](const double*) { return 3.0; });
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(3.0, 0.6, 1.0);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("one point thick along axis 2")) << log.All();
    EXPECT_EQ(Array(c->GetOutput(), "Opacity", 1)[0], 0.6f);
  }
  { // a slab one point thick: zero derivative across it, the in-plane gradient exact
    Geometry slab;
    slab.Dims[2] = 1;
    slab.Spacing[0] = 0.5;
    auto img = MakeField(slab, [](const double* x) { return 0.25 * x[0]; });
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(0.25, 1.0, 1.0);
    c->ComputeNormalsOn();
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("one point thick along axis 2")) << log.All();
    const auto n = Array(c->GetOutput(), "Normals", 3);
    for (std::size_t p = 0; p < n.size() / 3; ++p)
    {
      EXPECT_EQ(n[3 * p], 1.f);
      EXPECT_EQ(n[3 * p + 2], 0.f);
    }
  }
  { // singular spacing
    auto img = MakeField(g, [](const double* x) { return x[0]; });
    img->SetSpacing(1, 0, 1);
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(1, 1, 1);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("singular")) << log.All();
    EXPECT_TRUE(AllZero(Array(c->GetOutput(), "Opacity", 1)));
  }
  { // absurd contours: reported, dropped or clamped; the valid one still works
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(good);
    c->AddIsoValue(1, 0.5, 0.0);
    c->AddIsoValue(1, 0.5, -1.0);
    c->AddIsoValue(1, 0.5, NaN);
    c->AddIsoValue(NaN, 0.5, 1.0);
    c->AddIsoValue(1, 7.0, 1.0);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("Isovalue 0") && log.Has("Isovalue 1") && log.Has("Isovalue 2") &&
      log.Has("Isovalue 3") && log.Has("Isovalue 4"))
      << log.All();
    const auto o = Array(c->GetOutput(), "Opacity", 1);
    EXPECT_TRUE(AllFinite(o));
    EXPECT_EQ(o[1], 1.f); // x = 1 = f_v with alpha_v clamped to 1
  }
  { // no contours at all
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(good);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("No valid isovalue")) << log.All();
    EXPECT_TRUE(AllZero(Array(c->GetOutput(), "Opacity", 1)));
  }
  { // tissues out of order
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(good);
    c->SetClassificationModeToRegionBoundaries();
    c->AddTissue(2, 0.5);
    c->AddTissue(1, 0.5);
    MessageLog log(c);
    c->Update();
    EXPECT_TRUE(log.Has("strictly increasing")) << log.All();
    EXPECT_TRUE(AllZero(Array(c->GetOutput(), "Opacity", 1)));
  }
  { // shader: no colour transfer function
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputData(good);
    MessageLog log(sh);
    sh->Update();
    EXPECT_TRUE(log.Has("No colour transfer function")) << log.All();
    EXPECT_TRUE(AllZero(Array(sh->GetOutput(), "RGBA", 4)));
  }
  { // shader: no opacity array gives opaque voxels; a malformed one transparent voxels
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputData(good);
    sh->SetColorTransferFunction(Ramp(0, 4));
    MessageLog log(sh);
    sh->Update();
    EXPECT_TRUE(log.Has("no point array \"Opacity\"")) << log.All();
    const auto rgba = Array(sh->GetOutput(), "RGBA", 4);
    for (std::size_t p = 0; p < rgba.size() / 4; ++p)
    {
      EXPECT_EQ(rgba[4 * p + 3], 1.f);
    }
    auto withBad = MakeField(g, [](const double* x) { return x[0]; });
    vtkNew<vtkFloatArray> op;
    op->SetName("Opacity");
    op->SetNumberOfComponents(2);
    op->SetNumberOfTuples(withBad->GetNumberOfPoints());
    op->Fill(0.5);
    withBad->GetPointData()->AddArray(op);
    sh->SetInputData(withBad);
    sh->Update();
    EXPECT_TRUE(log.Has("one per point is needed")) << log.All();
    const auto rgba2 = Array(sh->GetOutput(), "RGBA", 4);
    for (std::size_t p = 0; p < rgba2.size() / 4; ++p)
    {
      EXPECT_EQ(rgba2[4 * p + 3], 0.f);
    }
  }
  { // shader: NaN parameters pass the clamp macros and are replaced
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputData(good);
    sh->SetColorTransferFunction(Ramp(0, 4));
    sh->SetAmbient(NaN);
    sh->SetViewDirection(0, 0, 0);
    sh->AddLightDirection(NaN, 0, 0);
    sh->AddLightDirection(0, 0, -1, -2.0);
    sh->DepthCueingOn();
    sh->SetDepthCueConstant(-1.0); // clamped to 0, which the kernel refuses
    MessageLog log(sh);
    sh->Update();
    EXPECT_TRUE(log.Has("Ambient") && log.Has("view direction") && log.Has("Light 0") &&
      log.Has("Light 1") && log.Has("Depth cueing needs k1 > 0"))
      << log.All();
    EXPECT_TRUE(AllFinite(Array(sh->GetOutput(), "RGBA", 4)));
  }
}

// ---------------------------------------------------------------------------------------
// Shader

// Output layout: "RGBA", 4 float components, the active scalars, non-premultiplied:
// C is independent of alpha (the same voxel with a different opacity has the same colour).
TEST(LevoyShader, OutputIsNonPremultipliedRGBAScalars)
{
  Geometry g;
  g.Dims[0] = 9;
  auto img = MakeField(g, [](const double* x) { return 0.5 * x[0] + 0.1 * x[1]; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->AddIsoValue(2.0, 1.0, 1.0);
  vtkNew<vtkLevoyShader> sh;
  sh->SetInputConnection(c->GetOutputPort());
  sh->SetColorTransferFunction(Ramp(0, 5));
  sh->Update();
  vtkImageData* out = sh->GetOutput();
  vtkDataArray* scalars = out->GetPointData()->GetScalars();
  ASSERT_NE(scalars, nullptr);
  EXPECT_STREQ(scalars->GetName(), "RGBA");
  EXPECT_EQ(scalars->GetNumberOfComponents(), 4);
  EXPECT_EQ(scalars->GetDataType(), VTK_FLOAT);
  EXPECT_NE(out->GetPointData()->GetArray("Opacity"), nullptr); // passed through
  EXPECT_NE(out->GetPointData()->GetArray("f"), nullptr);
  const auto a = Array(out, "RGBA", 4);

  // The same scalars with every opacity halved: same colours, halved alpha.
  vtkNew<vtkLevoyClassifier> c2;
  c2->SetInputData(img);
  c2->AddIsoValue(2.0, 0.5, 1.0);
  sh->SetInputConnection(c2->GetOutputPort());
  sh->Update();
  const auto b = Array(sh->GetOutput(), "RGBA", 4);
  int partial = 0;
  for (std::size_t p = 0; p < a.size() / 4; ++p)
  {
    for (int ch = 0; ch < 3; ++ch)
    {
      EXPECT_EQ(a[4 * p + ch], b[4 * p + ch]);
    }
    EXPECT_EQ(b[4 * p + 3], static_cast<float>(0.5 * a[4 * p + 3]));
    partial += a[4 * p + 3] > 0 && a[4 * p + 3] < 1;
  }
  EXPECT_GT(partial, 0);
}

// Integer scalars get one colour-table entry per value: the colour of voxel value v is
// the transfer function at v (rounded to float), to u_f, for a TF with nodes between
// integers (no interpolation error).
TEST(LevoyShader, IntegerScalarsLookUpTheTransferFunctionExactly)
{
  Geometry g;
  g.Dims[0] = 40;
  g.Dims[1] = 2;
  g.Dims[2] = 2;
  auto img = MakeField(g, [](const double* x) { return -7 + 3 * x[0]; }, VTK_SHORT);
  vtkNew<vtkColorTransferFunction> ctf;
  ctf->AddRGBPoint(-10.5, 0.0, 0.0, 0.0);
  ctf->AddRGBPoint(33.3, 1.0, 0.2, 0.5);
  ctf->AddRGBPoint(120.7, 0.1, 0.9, 0.3);
  vtkNew<vtkLevoyShader> sh;
  sh->SetInputData(img);
  sh->SetColorTransferFunction(ctf);
  sh->SetAmbient(1.0);
  sh->SetDiffuse(0.0);
  sh->SetSpecular(0.0);
  MessageLog log(sh);
  sh->Update();
  const auto rgba = Array(sh->GetOutput(), "RGBA", 4);
  auto* s = img->GetPointData()->GetScalars();
  for (vtkIdType p = 0; p < img->GetNumberOfPoints(); ++p)
  {
    double c[3];
    ctf->GetColor(s->GetComponent(p, 0), c);
    for (int ch = 0; ch < 3; ++ch)
    {
      EXPECT_NEAR(rgba[4 * p + ch], c[ch], 2 * FloatEps * c[ch]) << p; // entry and output roundings
    }
  }
}

// A vtkLight from Position to FocalPoint equals the same direction given as a parameter;
// switched-off lights are ignored; positional lights warn; a headlight follows the view
// direction; a camera light needs a camera, and with one, a camera light at (0, 0, 1)
// looking at the origin is a headlight.
// Issue 8, item 11: a tiny but valid DepthCueConstant (4.9e-324, 1e-300) gave NaN or
// huge negative colours, two lights whose finite intensities add past DBL_MAX gave NaN.
// Every output is finite and >= 0; the front of the volume (d = 0), where 1/k1 exceeds
// float, saturates at FLT_MAX; a colour channel that is 0 stays 0.
TEST(LevoyShader, ExtremeFiniteSettingsGiveFiniteNonNegativeColours)
{
  Geometry g;
  g.Dims[0] = 6;
  g.Spacing[0] = 0.5;
  auto img = MakeField(g, [](const double* x) { return 0.25 * x[1]; }); // grad f along +y
  auto colour = vtkSmartPointer<vtkColorTransferFunction>::New();
  colour->AddRGBPoint(0, 1.0, 0.5, 0.0);
  colour->AddRGBPoint(10, 1.0, 0.5, 0.0);
  struct Case
  {
    double K1, Intensity;
  };
  for (const Case& t : { Case{ 4.9e-324, 1.0 }, Case{ 1e-300, 1.0 }, Case{ 1.0, 1e308 } })
  {
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputData(img);
    sh->SetColorTransferFunction(colour);
    sh->SetDiffuse(1.0);
    sh->SetSpecular(0.0);
    sh->SetViewDirection(-1, 0, 0);          // the front is the face i = 5
    sh->AddLightDirection(0, -1, 0, t.Intensity); // travelling along -y: N.L = 1
    sh->AddLightDirection(0, -1, 0, t.Intensity);
    sh->DepthCueingOn();
    sh->SetDepthCueConstant(t.K1);
    sh->SetDepthCueSlope(0.25);
    MessageLog log(sh);
    sh->Update();
    EXPECT_EQ(log.Count(), 1u) << log.All(); // only the "no opacity array" warning
    EXPECT_EQ(sh->GetDepthCueConstant(), t.K1);
    const auto rgba = Array(sh->GetOutput(), "RGBA", 4);
    for (std::size_t p = 0; p < rgba.size() / 4; ++p)
    {
      const int i = static_cast<int>(p % 6);
      for (int ch = 0; ch < 4; ++ch)
      {
        EXPECT_TRUE(std::isfinite(rgba[4 * p + ch]) && rgba[4 * p + ch] >= 0.f)
          << "k1 " << t.K1 << " I " << t.Intensity << " point " << p << " " << rgba[4 * p + ch];
      }
      EXPECT_EQ(rgba[4 * p + 2], 0.f) << "blue is 0 in the transfer function";
      if (t.Intensity > 1.0 || i == 5)
      {
        // 2e308 / (1 + 0.25 d) > FLT_MAX everywhere; 2 / k1 > FLT_MAX at d = 0.
        EXPECT_EQ(rgba[4 * p + 0], FLT_MAX) << p;
        EXPECT_EQ(rgba[4 * p + 1], FLT_MAX) << p;
      }
      else
      {
        // The k1 -> 0 limit: ka c + 2 kd c / (k2 d), d = 0.5 (5 - i); k1 is below
        // k2 d u_d. Float rounding of the output (u_f) and a few u_d of double work.
        const double d = 0.5 * (5 - i);
        const double want = 0.1 + 2.0 / (0.25 * d);
        EXPECT_NEAR(rgba[4 * p + 0], want, (FloatEps + 16 * DoubleEps) * want) << p;
      }
    }
  }
}

TEST(LevoyShader, LightsFromVtkLights)
{
  Geometry g;
  g.Dims[0] = g.Dims[1] = g.Dims[2] = 5;
  auto img = MakeField(g, [](const double* x) { return 0.3 * x[0] - 0.2 * x[1] + 0.1 * x[2] * x[2]; });
  auto ctf = Ramp(-2, 3);
  auto shade = [&](const std::function<void(vtkLevoyShader*)>& setup, MessageLog** log = nullptr) {
    auto sh = vtkSmartPointer<vtkLevoyShader>::New();
    sh->SetInputData(img);
    sh->SetColorTransferFunction(ctf);
    sh->SetSpecular(0.5);
    sh->SetViewDirection(0.2, -0.1, -1);
    setup(sh);
    MessageLog* l = new MessageLog(sh);
    sh->Update();
    if (log)
    {
      *log = l;
    }
    else
    {
      delete l;
    }
    return Array(sh->GetOutput(), "RGBA", 4);
  };
  const auto byDirection = shade([](vtkLevoyShader* s) { s->AddLightDirection(-1, -2, -3, 0.8); });
  const auto byLight = shade([](vtkLevoyShader* s) {
    vtkNew<vtkLight> l;
    l->SetLightTypeToSceneLight();
    l->SetPosition(1, 2, 3);
    l->SetFocalPoint(0, 0, 0);
    l->SetIntensity(0.8);
    s->AddLight(l);
    vtkNew<vtkLight> off;
    off->SwitchOff();
    off->SetPosition(0, 0, 1);
    s->AddLight(off);
  });
  EXPECT_EQ(byDirection, byLight);

  MessageLog* log = nullptr;
  const auto positional = shade(
    [](vtkLevoyShader* s) {
      vtkNew<vtkLight> l;
      l->SetLightTypeToSceneLight();
      l->PositionalOn();
      l->SetPosition(1, 2, 3);
      l->SetFocalPoint(0, 0, 0);
      l->SetIntensity(0.8);
      s->AddLight(l);
    },
    &log);
  EXPECT_TRUE(log->Has("positional")) << log->All();
  EXPECT_EQ(positional, byDirection);
  delete log;

  const auto alongView = shade([](vtkLevoyShader* s) { s->AddLightDirection(0.2, -0.1, -1); });
  const auto headlight = shade([](vtkLevoyShader* s) {
    vtkNew<vtkLight> l;
    l->SetLightTypeToHeadlight();
    s->AddLight(l);
  });
  const auto automatic = shade([](vtkLevoyShader*) {}); // no light: a headlight
  EXPECT_EQ(alongView, headlight);
  EXPECT_EQ(alongView, automatic);

  const auto noCamera = shade(
    [](vtkLevoyShader* s) {
      vtkNew<vtkLight> l;
      l->SetLightTypeToCameraLight();
      s->AddLight(l);
    },
    &log);
  EXPECT_TRUE(log->Has("no Camera")) << log->All();
  delete log;
  vtkNew<vtkCamera> cam;
  cam->SetPosition(3, -2, 10);
  cam->SetFocalPoint(1, 1, 1);
  cam->SetViewUp(0, 1, 0);
  const auto cameraLight = shade([&](vtkLevoyShader* s) {
    vtkNew<vtkLight> l;
    l->SetLightTypeToCameraLight();
    l->SetPosition(0, 0, 1);
    l->SetFocalPoint(0, 0, 0);
    s->AddLight(l);
    s->SetCamera(cam);
  });
  const auto cameraHeadlight = shade([&](vtkLevoyShader* s) {
    vtkNew<vtkLight> l;
    l->SetLightTypeToHeadlight();
    s->AddLight(l);
    s->SetCamera(cam);
  });
  // The camera light's direction goes through a 4x4 transform: a few u_d relative,
  // then the same shading arithmetic; compared to u_f of values <= 2.
  ASSERT_EQ(cameraLight.size(), cameraHeadlight.size());
  for (std::size_t e = 0; e < cameraLight.size(); ++e)
  {
    EXPECT_NEAR(cameraLight[e], cameraHeadlight[e], 4 * FloatEps) << e;
  }
}

// Modifying the colour TF, a light or the camera re-executes the shader (GetMTime).
TEST(LevoyShader, ReExecutesWhenItsObjectsChange)
{
  Geometry g;
  auto img = MakeField(g, [](const double* x) { return x[0] + x[1]; });
  auto ctf = Ramp(0, 8);
  vtkNew<vtkLight> light;
  light->SetPosition(0, 0, 1);
  light->SetFocalPoint(0, 0, 0);
  vtkNew<vtkLevoyShader> sh;
  sh->SetInputData(img);
  sh->SetColorTransferFunction(ctf);
  sh->AddLight(light);
  MessageLog log(sh); // no opacity array: a warning each time
  sh->Update();
  const auto a = Array(sh->GetOutput(), "RGBA", 4);
  ctf->AddRGBPoint(4, 1, 1, 1);
  sh->Update();
  const auto b = Array(sh->GetOutput(), "RGBA", 4);
  EXPECT_NE(a, b);
  light->SetPosition(1, 0, 0);
  sh->Update();
  const auto c = Array(sh->GetOutput(), "RGBA", 4);
  EXPECT_NE(b, c);
}

// Re-executing reuses the output arrays only when nothing else holds them: an array
// kept from an earlier output keeps its values.
TEST(LevoyFilters, KeptOutputArraysAreNotOverwritten)
{
  Geometry g;
  g.Dims[0] = 9;
  auto img = MakeField(g, [](const double* x) { return x[0]; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->AddIsoValue(2.0, 1.0, 1.0);
  c->Update();
  vtkSmartPointer<vtkDataArray> kept = c->GetOutput()->GetPointData()->GetArray("Opacity");
  const auto before = Array(c->GetOutput(), "Opacity", 1);
  c->RemoveAllIsoValues();
  c->AddIsoValue(6.0, 0.5, 1.0);
  c->Update();
  const auto after = Array(c->GetOutput(), "Opacity", 1);
  EXPECT_NE(before, after);
  ASSERT_EQ(kept->GetNumberOfTuples(), static_cast<vtkIdType>(before.size()));
  for (vtkIdType p = 0; p < kept->GetNumberOfTuples(); ++p)
  {
    EXPECT_EQ(kept->GetComponent(p, 0), before[p]);
  }
  // Not kept: the next execution may reuse the array, and the values are the new ones.
  kept = nullptr;
  c->RemoveAllIsoValues();
  c->AddIsoValue(2.0, 1.0, 1.0);
  c->Update();
  EXPECT_EQ(Array(c->GetOutput(), "Opacity", 1), before);
}

// ---------------------------------------------------------------------------------------
// Pieces (streaming, MPI): a ghost layer, exactly the requested extent

namespace
{
/// A source that produces exactly the requested update extent of a smooth non-linear
/// field f (sin, cos and a quadratic term, so one-sided and central differences differ),
/// as a reader of a distributed volume does; it records the extents asked of it.
class PieceSource : public vtkImageAlgorithm
{
public:
  static PieceSource* New();
  vtkTypeMacro(PieceSource, vtkImageAlgorithm);
  int Whole[6] = { -3, 14, 0, 10, 2, 13 };
  double Spacing[3] = { 0.5, 0.75, 1.25 };
  double Origin[3] = { 1.5, -2.0, 0.25 };
  int ScalarType = VTK_FLOAT;
  bool WithNaN = false; ///< a NaN at (6, 5, 8), on a face of the 2-piece splits along x and z
  bool SplitsPieces = true; ///< produce a requested piece only (CAN_PRODUCE_SUB_EXTENT)
  bool ShortOfTheRequest = false; ///< produce one layer less than requested along z
  std::vector<std::array<int, 6>> Requests;

protected:
  PieceSource() { this->SetNumberOfInputPorts(0); }
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector* out) override
  {
    vtkInformation* info = out->GetInformationObject(0);
    info->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), this->Whole, 6);
    info->Set(vtkDataObject::SPACING(), this->Spacing, 3);
    info->Set(vtkDataObject::ORIGIN(), this->Origin, 3);
    vtkDataObject::SetPointDataActiveScalarInfo(info, this->ScalarType, 1);
    if (this->SplitsPieces)
    {
      info->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1);
    }
    else
    {
      info->Remove(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT());
    }
    return 1;
  }
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector* out) override
  {
    vtkInformation* info = out->GetInformationObject(0);
    vtkImageData* img = vtkImageData::GetData(info);
    std::array<int, 6> e;
    info->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), e.data());
    this->Requests.push_back(e);
    if (this->ShortOfTheRequest)
    {
      e[5] = std::max(e[4], e[5] - 1);
    }
    img->SetExtent(e.data());
    img->SetSpacing(this->Spacing);
    img->SetOrigin(this->Origin);
    img->AllocateScalars(this->ScalarType, 1);
    vtkDataArray* s = img->GetPointData()->GetScalars();
    s->SetName("f");
    vtkIdType id = 0;
    for (int k = e[4]; k <= e[5]; ++k)
    {
      for (int j = e[2]; j <= e[3]; ++j)
      {
        for (int i = e[0]; i <= e[1]; ++i, ++id)
        {
          double x[3];
          img->TransformIndexToPhysicalPoint(i, j, k, x);
          const bool nan = this->WithNaN && i == 6 && j == 5 && k == 8;
          s->SetComponent(id, 0,
            nan ? std::numeric_limits<double>::quiet_NaN()
            : this->ScalarType == VTK_SHORT
              ? std::round(300 * std::sin(0.7 * x[0]) * std::cos(0.4 * x[1]) + 4 * x[2] * x[2])
              : 30 * std::sin(0.7 * x[0]) * std::cos(0.4 * x[1]) + 0.4 * x[2] * x[2]);
        }
      }
    }
    return 1;
  }
};
vtkStandardNewMacro(PieceSource);

/// The pieces of `whole` split into `count` slabs along `axis` (as vtkExtentTranslator's
/// block mode splits along one axis).
std::vector<std::array<int, 6>> Slabs(const int whole[6], int axis, int count)
{
  std::vector<std::array<int, 6>> pieces;
  const int lo = whole[2 * axis], n = whole[2 * axis + 1] - lo + 1;
  for (int p = 0; p < count; ++p)
  {
    std::array<int, 6> e;
    std::copy(whole, whole + 6, e.begin());
    e[2 * axis] = lo + n * p / count;
    e[2 * axis + 1] = lo + n * (p + 1) / count - 1;
    pieces.push_back(e);
  }
  return pieces;
}

/// Runs `filter` for the whole extent, then piece by piece, and checks that each piece
/// has exactly the requested extent and, on every one of its points, the whole run's
/// values bit for bit in each of `arrays` (name, components). Every algorithm of
/// `chain` (the source first) re-executes for each piece, as on the ranks of an MPI run
/// (a data object that already covers a request is otherwise reused).
void ExpectPiecesEqualWhole(vtkAlgorithm* filter, PieceSource* source,
  const std::vector<vtkAlgorithm*>& chain, const std::vector<std::pair<const char*, int>>& arrays)
{
  filter->UpdateWholeExtent();
  vtkNew<vtkImageData> whole;
  whole->DeepCopy(vtkImageData::SafeDownCast(filter->GetOutputDataObject(0)));
  const int* w = source->Whole;
  ASSERT_EQ(whole->GetNumberOfPoints(), (w[1] - w[0] + 1) * (w[3] - w[2] + 1) * (w[5] - w[4] + 1));
  for (const auto& a : arrays)
  {
    Array(whole, a.first, a.second); // present, float, one tuple per point
  }
  for (int axis : { 0, 2 })
  {
    for (int count : { 2, 3, 4 })
    {
      for (const auto& e : Slabs(source->Whole, axis, count))
      {
        source->Requests.clear();
        for (vtkAlgorithm* a : chain)
        {
          a->Modified();
        }
        filter->UpdateExtent(e.data());
        vtkImageData* piece = vtkImageData::SafeDownCast(filter->GetOutputDataObject(0));
        std::array<int, 6> got;
        piece->GetExtent(got.data());
        const std::string where = "axis " + std::to_string(axis) + ", " + std::to_string(count) +
          " pieces, piece z " + std::to_string(e[4]) + ".." + std::to_string(e[5]) + ", x " +
          std::to_string(e[0]) + ".." + std::to_string(e[1]);
        ASSERT_EQ(got, e) << where; // exactly the requested extent, not the enlarged one
        // The source was asked for the piece grown by one layer, clamped to the whole.
        ASSERT_FALSE(source->Requests.empty()) << where;
        for (int s = 0; s < 6; s += 2)
        {
          EXPECT_LE(source->Requests.front()[s], std::max(e[s] - 1, source->Whole[s])) << where;
          EXPECT_GE(source->Requests.front()[s + 1], std::min(e[s + 1] + 1, source->Whole[s + 1]))
            << where;
        }
        for (const auto& a : arrays)
        {
          auto* pa = vtkFloatArray::SafeDownCast(piece->GetPointData()->GetArray(a.first));
          auto* wa = vtkFloatArray::SafeDownCast(whole->GetPointData()->GetArray(a.first));
          ASSERT_NE(pa, nullptr) << where << " " << a.first;
          ASSERT_EQ(pa->GetNumberOfTuples(), piece->GetNumberOfPoints()) << where << " " << a.first;
          std::size_t differing = 0;
          for (int k = e[4]; k <= e[5]; ++k)
          {
            for (int j = e[2]; j <= e[3]; ++j)
            {
              for (int i = e[0]; i <= e[1]; ++i)
              {
                int ijk[3] = { i, j, k };
                const vtkIdType pp = piece->ComputePointId(ijk), wp = whole->ComputePointId(ijk);
                differing += std::memcmp(pa->GetPointer(a.second * pp),
                               wa->GetPointer(a.second * wp), a.second * sizeof(float)) != 0;
              }
            }
          }
          EXPECT_EQ(differing, 0u) << where << " " << a.first;
        }
      }
    }
  }
}
}

// The defect: a piece's gradients at its faces were one-sided (no neighbour
// layer was requested), and the output was not the requested extent.
TEST(LevoyFilters, PiecesEqualTheWholeExtentBitForBit)
{
  vtkNew<PieceSource> source;
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputConnection(source->GetOutputPort());
  c->AddIsoValue(5.0, 0.8, 2.0);
  c->AddIsoValue(20.0, 0.5, 1.0);
  c->ComputeGradientMagnitudeOn();
  c->ComputeNormalsOn();
  ExpectPiecesEqualWhole(
    c, source, { source, c }, { { "Opacity", 1 }, { "GradientMagnitude", 1 }, { "Normals", 3 } });
  // Not trivially equal: the contours are visible on the piece faces.
  c->UpdateWholeExtent();
  const auto o = Array(c->GetOutput(), "Opacity", 1);
  EXPECT_GT(std::count_if(o.begin(), o.end(), [](float a) { return a > 0.1f; }), 100);

  c->SetClassificationModeToRegionBoundaries();
  c->AddTissue(-10, 0.2);
  c->AddTissue(10, 0.9);
  c->AddTissue(40, 0.5);
  c->SetGradientScale(0.05);
  ExpectPiecesEqualWhole(c, source, { source, c }, { { "Opacity", 1 } });

  // The shader after the classifier: each filter asks for its own ghost layer. The
  // colour table spans the finite data range of the input, so with float scalars only a
  // constant colour is piece-independent (see docs/levoy.md); integer scalars are
  // tabulated per value (exact), and there a ramp is tested too.
  auto constant = vtkSmartPointer<vtkColorTransferFunction>::New();
  constant->AddRGBPoint(-100, 0.3, 0.6, 0.9);
  constant->AddRGBPoint(100, 0.3, 0.6, 0.9);
  c->SetClassificationModeToIsoValueContours();
  vtkNew<vtkLevoyShader> sh;
  sh->SetInputConnection(c->GetOutputPort());
  sh->SetColorTransferFunction(constant);
  sh->AddLightDirection(1, -1, -1, 0.8);
  sh->AddLightDirection(-0.3, 0.2, -1, 0.5);
  sh->SetViewDirection(0.4, -0.7, -1); // every corner of the volume has a different depth
  sh->DepthCueingOn();
  sh->SetDepthCueSlope(0.15);
  ExpectPiecesEqualWhole(sh, source, { source, c, sh }, { { "RGBA", 4 } });

  source->ScalarType = VTK_SHORT;
  source->Modified();
  sh->SetColorTransferFunction(Ramp(-400, 500));
  c->RemoveAllIsoValues();
  c->AddIsoValue(50.0, 0.8, 2.0);
  ExpectPiecesEqualWhole(sh, source, { source, c, sh }, { { "RGBA", 4 }, { "Opacity", 1 } });
}

// Pieces requested by number, as ParaView and MPI runs do (UpdatePiece): the executive
// turns them into extents with vtkExtentTranslator; each is produced exactly and equals
// the whole run bit for bit.
TEST(LevoyFilters, PiecesByNumberEqualTheWholeExtent)
{
  vtkNew<PieceSource> source;
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputConnection(source->GetOutputPort());
  c->AddIsoValue(5.0, 0.8, 2.0);
  c->ComputeNormalsOn();
  c->UpdateWholeExtent();
  vtkNew<vtkImageData> whole;
  whole->DeepCopy(c->GetOutput());
  vtkNew<vtkExtentTranslator> translator;
  for (int pieces : { 2, 3, 5, -2, -3 }) // < 0: a source that always gives the whole extent
  {
    source->SplitsPieces = pieces > 0;
    source->Modified();
    pieces = std::abs(pieces);
    for (int p = 0; p < pieces; ++p)
    {
      source->Modified();
      source->Requests.clear();
      c->UpdatePiece(p, pieces, 0);
      std::array<int, 6> want, got;
      translator->PieceToExtentThreadSafe(p, pieces, 0, source->Whole, want.data(),
        vtkExtentTranslator::BLOCK_MODE, 0);
      c->GetOutput()->GetExtent(got.data());
      ASSERT_EQ(got, want) << p << " of " << pieces;
      // A source that splits produced the piece with the classifier's ghost layer (one
      // that does not is not even re-executed for pieces > 0: its whole output is reused).
      if (source->SplitsPieces)
      {
        ASSERT_EQ(source->Requests.size(), 1u);
        std::array<int, 6> withGhost;
        translator->PieceToExtentThreadSafe(p, pieces, 1, source->Whole, withGhost.data(),
          vtkExtentTranslator::BLOCK_MODE, 0);
        EXPECT_EQ(source->Requests.front(), withGhost) << p << " of " << pieces;
      }
      for (const char* name : { "Opacity", "Normals" })
      {
        auto* pa = vtkFloatArray::SafeDownCast(c->GetOutput()->GetPointData()->GetArray(name));
        auto* wa = vtkFloatArray::SafeDownCast(whole->GetPointData()->GetArray(name));
        ASSERT_NE(pa, nullptr);
        const int nc = pa->GetNumberOfComponents();
        std::size_t differing = 0;
        for (int k = want[4]; k <= want[5]; ++k)
        {
          for (int j = want[2]; j <= want[3]; ++j)
          {
            for (int i = want[0]; i <= want[1]; ++i)
            {
              int ijk[3] = { i, j, k };
              differing += std::memcmp(pa->GetPointer(nc * c->GetOutput()->ComputePointId(ijk)),
                             wa->GetPointer(nc * whole->ComputePointId(ijk)), nc * sizeof(float)) != 0;
            }
          }
        }
        EXPECT_EQ(differing, 0u) << name << " piece " << p << " of " << pieces;
      }
    }
  }
}

// Bad input in pieces: a NaN voxel on a piece face zeroes the same stencils as in the
// whole run (it sits in the neighbouring piece's ghost layer), and a volume one point
// thick along y stays one point thick (no ghost layer beyond the whole extent).
TEST(LevoyFilters, PiecesWithBadInputEqualTheWholeExtent)
{
  vtkNew<PieceSource> source;
  source->WithNaN = true;
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputConnection(source->GetOutputPort());
  c->AddIsoValue(5.0, 0.8, 2.0);
  c->ComputeNormalsOn();
  vtkNew<vtkCallbackCommand> noop; // the NaN warning, once per execution
  c->AddObserver(vtkCommand::WarningEvent, noop);
  c->UpdateWholeExtent();
  EXPECT_EQ(c->GetLastNumberOfBadStencils(), 7); // the NaN and its six neighbours
  ExpectPiecesEqualWhole(c, source, { source, c }, { { "Opacity", 1 }, { "Normals", 3 } });

  source->WithNaN = false;
  source->Whole[2] = source->Whole[3] = 4;
  source->Modified();
  ExpectPiecesEqualWhole(c, source, { source, c }, { { "Opacity", 1 }, { "Normals", 3 } });
}

// Progress and abort for a piece, for both filters: progress rises to 1 over the piece's
// own rows, and an abort from an observer stops the work after the first chunk.
TEST(LevoyFilters, ProgressAndAbortForAPiece)
{
  vtkNew<PieceSource> source;
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputConnection(source->GetOutputPort());
  c->AddIsoValue(5.0, 0.8, 2.0);
  vtkNew<vtkLevoyShader> sh;
  sh->SetInputConnection(c->GetOutputPort());
  sh->SetColorTransferFunction(Ramp(-100, 100));
  const int piece[6] = { -3, 14, 0, 10, 8, 13 }; // 6 slices x 11 rows = 66 rows
  for (vtkAlgorithm* filter : { static_cast<vtkAlgorithm*>(c), static_cast<vtkAlgorithm*>(sh) })
  {
    std::vector<double> progress;
    vtkNew<vtkCallbackCommand> cb;
    cb->SetClientData(&progress);
    cb->SetCallback([](vtkObject* caller, unsigned long, void* data, void*) {
      static_cast<std::vector<double>*>(data)->push_back(
        static_cast<vtkAlgorithm*>(caller)->GetProgress());
    });
    const unsigned long tag = filter->AddObserver(vtkCommand::ProgressEvent, cb);
    source->Modified();
    filter->UpdateExtent(piece);
    filter->RemoveObserver(tag);
    ASSERT_GE(progress.size(), 20u) << filter->GetClassName(); // one per kernel chunk, and 1
    EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end())) << filter->GetClassName();
    EXPECT_EQ(progress.back(), 1.0) << filter->GetClassName();

    int calls = 0;
    vtkNew<vtkCallbackCommand> stop;
    stop->SetClientData(&calls);
    stop->SetCallback([](vtkObject* caller, unsigned long, void* data, void*) {
      ++*static_cast<int*>(data);
      static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
    });
    const unsigned long stopTag = filter->AddObserver(vtkCommand::ProgressEvent, stop);
    filter->Modified();
    filter->UpdateExtent(piece);
    filter->RemoveObserver(stopTag);
    filter->SetAbortExecute(0);
    // The kernel stopped after its first chunk: the executive's 0 and 1, that chunk's
    // event and the filter's final 1 (a full run has 20 chunks).
    EXPECT_LE(calls, 4) << filter->GetClassName();
  }
}

// An input that does not hold the requested extent (a misbehaving source): an error
// naming both extents, and the output is their intersection, computed as for a piece.
TEST(LevoyFilters, InputShortOfTheRequestIsReported)
{
  vtkNew<PieceSource> source;
  source->ShortOfTheRequest = true;
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputConnection(source->GetOutputPort());
  c->AddIsoValue(5.0, 0.8, 2.0);
  MessageLog log(c);
  c->UpdateWholeExtent();
  EXPECT_TRUE(log.Has("does not contain the requested update extent (-3 14 0 10 2 13)"))
    << log.All();
  std::array<int, 6> got;
  c->GetOutput()->GetExtent(got.data());
  EXPECT_EQ(got, (std::array<int, 6>{ -3, 14, 0, 10, 2, 12 }));
  EXPECT_TRUE(AllFinite(Array(c->GetOutput(), "Opacity", 1)));
}

// An empty piece of a non-empty volume (more pieces than slabs) is an empty output,
// without a message.
TEST(LevoyFilters, EmptyPieceIsEmptyAndSilent)
{
  vtkNew<PieceSource> source;
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputConnection(source->GetOutputPort());
  c->AddIsoValue(5.0, 0.8, 2.0);
  MessageLog log(c);
  const int empty[6] = { 0, -1, 0, -1, 0, -1 };
  c->UpdateExtent(empty);
  EXPECT_EQ(c->GetOutput()->GetNumberOfPoints(), 0);
  EXPECT_EQ(log.Count(), 0u) << log.All();
}

// ---------------------------------------------------------------------------------------
// Threads, progress, PrintSelf

TEST(LevoyFilters, IdenticalForAnyThreadCount)
{
  Geometry g;
  g.Dims[0] = 64;
  g.Dims[1] = 48;
  g.Dims[2] = 40;
  g.Spacing[2] = 1.5;
  const auto r = Rotation();
  std::copy(r.begin(), r.end(), g.Direction);
  auto img = MakeField(g, [](const double* x) { return std::sin(0.2 * x[0]) * std::cos(0.15 * x[1]) + 0.02 * x[2]; });
  img->GetPointData()->GetScalars()->SetComponent(1000, 0, NaN);
  std::vector<float> ref[2];
  for (int threads : { 1, 2, 4, 0 })
  {
    vtkNew<vtkLevoyClassifier> c;
    c->SetInputData(img);
    c->AddIsoValue(0.3, 0.7, 2.0);
    c->AddIsoValue(-0.4, 0.4, 1.0);
    c->SetNumberOfThreads(threads);
    vtkNew<vtkLevoyShader> sh;
    sh->SetInputConnection(c->GetOutputPort());
    sh->SetColorTransferFunction(Ramp(-1.5, 2));
    sh->AddLightDirection(1, -1, -1);
    sh->DepthCueingOn();
    sh->SetDepthCueSlope(0.02);
    sh->SetNumberOfThreads(threads);
    vtkNew<vtkCallbackCommand> noop;
    sh->AddObserver(vtkCommand::WarningEvent, noop);
    c->AddObserver(vtkCommand::WarningEvent, noop);
    sh->Update();
    const auto o = Array(c->GetOutput(), "Opacity", 1);
    const auto rgba = Array(sh->GetOutput(), "RGBA", 4);
    if (threads == 1)
    {
      ref[0] = o;
      ref[1] = rgba;
    }
    else
    {
      EXPECT_EQ(0, std::memcmp(o.data(), ref[0].data(), o.size() * sizeof(float))) << threads;
      EXPECT_EQ(0, std::memcmp(rgba.data(), ref[1].data(), rgba.size() * sizeof(float))) << threads;
    }
  }
}

TEST(LevoyFilters, ProgressAndAbort)
{
  Geometry g;
  g.Dims[0] = 16;
  g.Dims[1] = 40;
  g.Dims[2] = 3;
  auto img = MakeField(g, [](const double* x) { return 0.1 * x[0] + 0.05 * x[1]; });
  vtkNew<vtkLevoyClassifier> c;
  c->SetInputData(img);
  c->AddIsoValue(1.0, 1.0, 100.0);
  std::vector<double> progress;
  vtkNew<vtkCallbackCommand> cb;
  cb->SetClientData(&progress);
  cb->SetCallback([](vtkObject* caller, unsigned long, void* data, void*) {
    static_cast<std::vector<double>*>(data)->push_back(
      static_cast<vtkAlgorithm*>(caller)->GetProgress());
  });
  c->AddObserver(vtkCommand::ProgressEvent, cb);
  c->Update();
  ASSERT_GE(progress.size(), 2u);
  EXPECT_EQ(progress.back(), 1.0);

  // Aborting from a progress observer stops the work; what was computed stays finite.
  vtkNew<vtkLevoyClassifier> a;
  a->SetInputData(img);
  a->AddIsoValue(1.0, 1.0, 100.0);
  int calls = 0;
  vtkNew<vtkCallbackCommand> stop;
  stop->SetClientData(&calls);
  stop->SetCallback([](vtkObject* caller, unsigned long, void* data, void*) {
    ++*static_cast<int*>(data);
    static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
  });
  a->AddObserver(vtkCommand::ProgressEvent, stop);
  a->Update();
  // The kernel stopped after its first chunk: the first progress event, then the final 1.
  EXPECT_LT(calls, static_cast<int>(progress.size())) << calls;
  vtkDataArray* o = a->GetOutput()->GetPointData()->GetArray("Opacity");
  if (o) // the executive may also have emptied the aborted output
  {
    for (vtkIdType p = 0; p < o->GetNumberOfTuples(); ++p)
    {
      EXPECT_TRUE(std::isfinite(o->GetComponent(p, 0)));
    }
  }
}

TEST(LevoyFilters, PrintSelfListsTheParameters)
{
  vtkNew<vtkLevoyClassifier> c;
  c->AddIsoValue(1.5, 0.25, 2.0);
  c->AddTissue(3.0, 0.5);
  std::ostringstream s;
  c->Print(s);
  for (const char* what : { "ClassificationMode: IsoValueContours", "(1.5, 0.25, 2)", "(3, 0.5)",
         "GradientScale", "ComputeNormals", "NumberOfThreads" })
  {
    EXPECT_NE(s.str().find(what), std::string::npos) << what;
  }
  double contour[3];
  EXPECT_TRUE(c->GetIsoValue(0, contour));
  EXPECT_EQ(contour[2], 2.0);
  EXPECT_FALSE(c->GetIsoValue(1, contour));
  vtkNew<vtkLevoyShader> sh;
  sh->AddLightDirection(0, 0, -1, 0.5);
  std::ostringstream t;
  sh->Print(t);
  for (const char* what : { "Ambient: 0.1", "Diffuse: 0.7", "Specular: 0.2", "SpecularPower: 10",
         "(0, 0, -1), 0.5", "TwoSidedLighting: 1", "DepthCueing: 0", "OpacityArrayName: Opacity" })
  {
    EXPECT_NE(t.str().find(what), std::string::npos) << what;
  }
}
