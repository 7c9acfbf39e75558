// vtkOpticalModelRayCaster: VTK's property semantics, placement, outputs and bad input.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkTransform.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cstring>
#include <sstream>

using namespace vo_vtk_test;

namespace
{
constexpr double FloatEps = 5.9604644775390625e-08; // 2^-24

const int SlabDims[3] = { 3, 3, 5 };
const double SlabSpacing[3] = { 1.0, 1.0, 0.5 }; // 2 world units thick along z
const double Zero[3] = { 0, 0, 0 };

vtkSmartPointer<vtkOpticalModelRayCaster> SlabCaster(vtkImageData* img, vtkVolumeProperty* p)
{
  auto rc = MakeCaster(img, p, TopDown(1.0, 1.0, 2.0), 5, 5);
  rc->SetSampleDistance(0.07);
  rc->SetEarlyTerminationError(0.0);
  // The closed-form tolerances below are derived for the exact path's double
  // compositing; the regular-step fast path (float) has its own closed-form tests
  // (kernel.Packets.RegularStepTable*).
  rc->SetRegularStepTable(false);
  return rc;
}

}

// VTK's opacity alpha is per ScalarOpacityUnitDistance u: a slab of thickness D has
// T = (1 - alpha)^(D / u); emission + absorption gives c (1 - T). Tolerance as in the
// kernel's closed-form tests: (tau + 4) 2^-24 relative (float extinction and output).
TEST(RayCaster, FollowsVtkOpacityUnitDistance)
{
  for (double unit : { 0.3, 1.0, 2.5 })
  {
    const double alpha = 0.3;
    auto img = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 5.0; });
    auto p = MakeProperty({ { 0, alpha }, { 10, alpha } }, { { 0, { 0.2, 0.6, 1.0 } }, { 10, { 0.2, 0.6, 1.0 } } }, unit);
    auto rc = SlabCaster(img, p);
    const Output o = Execute(rc);
    ASSERT_EQ(o.W, 5);
    ASSERT_EQ(o.H, 5);
    const double tau = -2.0 / unit * std::log1p(-alpha);
    const double t = std::exp(-tau), rel = (tau + 4) * FloatEps;
    const std::size_t centre = 2 * 5 + 2;
    EXPECT_NEAR(o.T[centre], t, rel * t);
    EXPECT_NEAR(o.Rgba[4 * centre + 0], 0.2 * (1 - t), rel);
    EXPECT_NEAR(o.Rgba[4 * centre + 2], 1.0 * (1 - t), rel);
    EXPECT_NEAR(o.Rgba[4 * centre + 3], 1 - t, rel);
  }
}

// The direction matrix, the origin and the volume matrix place the volume; rotating the
// volume and the camera together leaves the image unchanged.
TEST(RayCaster, HonoursDirectionMatrixOriginAndVolumeMatrix)
{
  const int n[3] = { 9, 7, 6 };
  const double sp[3] = { 0.3, 0.4, 0.5 };
  auto field = [](double x, double y, double z) { return std::exp(-((x - 1.2) * (x - 1.2) + (y - 1.1) * (y - 1.3) + (z - 1.0) * (z - 1.0))); };
  auto p = MakeProperty({ { 0, 0.0 }, { 1, 0.6 } }, { { 0, { 1, 0.5, 0 } }, { 1, { 0, 0.5, 1 } } }, 0.5);

  auto camera = vtkSmartPointer<vtkCamera>::New();
  camera->SetFocalPoint(1.2, 1.2, 1.25);
  camera->SetPosition(4, 3, 6);
  camera->SetViewUp(0, 1, 0);
  camera->SetViewAngle(35);

  auto reference = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  reference->SetInputData(MakeImage(n, sp, Zero, field));
  reference->SetVolumeProperty(p);
  reference->SetCamera(camera);
  reference->SetOutputSize(40, 30);
  reference->SetSampleDistance(0.05);
  const Output ref = Execute(reference);

  // World placement M = translate(o) * rotate: apply it once as direction + origin, once
  // as a volume matrix, and move the camera by M as well.
  vtkNew<vtkTransform> m;
  m->Translate(-3, 2, 7);
  m->RotateWXYZ(37, 0.3, -0.5, 0.8);
  vtkMatrix4x4* mm = m->GetMatrix();
  auto moved = vtkSmartPointer<vtkCamera>::New();
  moved->DeepCopy(camera);
  moved->ApplyTransform(m);

  auto directed = MakeImage(n, sp, Zero, field);
  vtkNew<vtkMatrix3x3> dir;
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      dir->SetElement(i, j, mm->GetElement(i, j));
    }
  }
  directed->SetDirectionMatrix(dir);
  directed->SetOrigin(mm->GetElement(0, 3), mm->GetElement(1, 3), mm->GetElement(2, 3));
  auto viaDirection = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  viaDirection->SetInputData(directed);
  viaDirection->SetVolumeProperty(p);
  viaDirection->SetCamera(moved);
  viaDirection->SetOutputSize(40, 30);
  viaDirection->SetSampleDistance(0.05);
  const Output a = Execute(viaDirection);

  auto viaMatrix = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  viaMatrix->SetInputData(MakeImage(n, sp, Zero, field));
  viaMatrix->SetVolumeProperty(p);
  viaMatrix->SetCamera(moved);
  viaMatrix->SetVolumeMatrix(mm);
  viaMatrix->SetOutputSize(40, 30);
  viaMatrix->SetSampleDistance(0.05);
  const Output b = Execute(viaMatrix);

  // Same rays up to double rounding of the moved geometry (|coordinates| <= 10, so
  // ~1e-14 world units); in float index space that moves samples by ~2^-24 of the
  // grid size, so values agree to a few float ulps of the radiance.
  double worst = 0, sum = 0;
  for (std::size_t i = 0; i < ref.Rgba.size(); ++i)
  {
    worst = std::max({ worst, std::fabs(double(ref.Rgba[i]) - a.Rgba[i]), std::fabs(double(ref.Rgba[i]) - b.Rgba[i]) });
    sum += ref.Rgba[i];
  }
  EXPECT_GT(sum, 10.0) << "the volume must be in view";
  EXPECT_LT(worst, 1e-4);
}

TEST(RayCaster, OutputsFiniteRadianceAndTransmittance)
{
  const int n[3] = { 8, 8, 8 };
  const double sp[3] = { 1, 1, 1 };
  auto img = MakeImage(n, sp, Zero, [](double x, double y, double z) { return x + y + z; });
  auto p = MakeProperty({ { 0, 0.0 }, { 21, 0.9 } }, { { 0, { 1, 0, 0 } }, { 21, { 0, 0, 1 } } }, 1.0);
  auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  rc->SetInputData(img);
  rc->SetVolumeProperty(p);
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->SetFocalPoint(3.5, 3.5, 3.5);
  cam->SetPosition(12, 10, 20);
  rc->SetCamera(cam);
  rc->SetOutputSize(33, 17);
  for (int model = 0; model < 3; ++model)
  {
    rc->SetOpticalModel(model);
    const Output o = Execute(rc);
    ASSERT_EQ(o.W, 33);
    ASSERT_EQ(o.H, 17);
    ASSERT_TRUE(AllFinite(o));
    for (std::size_t px = 0; px < o.T.size(); ++px)
    {
      EXPECT_GE(o.T[px], 0.f);
      EXPECT_LE(o.T[px], 1.f);
      // A = 1 - T is rounded from double once, 1.f - T twice: within 2^-24.
      EXPECT_NEAR(o.Rgba[4 * px + 3], 1.f - o.T[px], FloatEps);
    }
    EXPECT_GT(rc->GetLastNumberOfSamples(), 0);
  }
  std::ostringstream s;
  rc->Print(s);
  EXPECT_NE(s.str().find("OpticalModel: EmissionAbsorption"), std::string::npos);
  EXPECT_NE(s.str().find("EarlyTerminationError"), std::string::npos);
  EXPECT_NE(s.str().find("UseSimd: On"), std::string::npos);
}

// Pixels are independent and computed in a fixed order, so the image is the same bits
// for any thread count, and with or without the AVX2 path (UseSimd), which repeats the
// scalar arithmetic.
TEST(RayCaster, ImagesIdenticalForAnyThreadCountAndUseSimd)
{
  const int n[3] = { 20, 20, 20 };
  const double sp[3] = { 1, 1, 1 };
  auto img = MakeImage(n, sp, Zero, [](double x, double y, double z) { return std::sin(x * 0.4) * std::cos(y * 0.3) + z * 0.05; });
  auto p = MakeProperty({ { -1, 0.0 }, { 0.5, 0.2 }, { 2, 0.8 } }, { { -1, { 1, 1, 0 } }, { 2, { 0, 1, 1 } } }, 1.0);
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->SetFocalPoint(10, 10, 10);
  cam->SetPosition(30, 25, 60);
  std::vector<float> first;
  for (int run = 0; run < 8; ++run)
  {
    const int threads = (run % 4 == 3) ? 0 : 1 + run % 4;
    const bool simd = run < 4;
    auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
    rc->SetInputData(img);
    rc->SetVolumeProperty(p);
    rc->SetCamera(cam);
    rc->SetOutputSize(64, 48);
    rc->SetNumberOfThreads(threads);
    rc->SetUseSimd(simd);
    const Output o = Execute(rc);
    if (first.empty())
    {
      first = o.Rgba;
    }
    else
    {
      ASSERT_EQ(first.size(), o.Rgba.size());
      EXPECT_EQ(0, std::memcmp(first.data(), o.Rgba.data(), first.size() * sizeof(float)))
        << threads << " threads, UseSimd " << simd;
    }
  }
}

// Four dependent components are pre-classified voxels (VTK's convention: RGB colour,
// unsigned char scaled to [0, 1], the fourth component through the scalar opacity TF).
// A homogeneous slab gives T = (1 - alpha)^(D/u) and L = C (1 - T).
TEST(RayCaster, RendersPreClassifiedRgbaVolumes)
{
  for (int type : { VTK_FLOAT, VTK_UNSIGNED_CHAR })
  {
    auto img = vtkSmartPointer<vtkImageData>::New();
    img->SetDimensions(SlabDims);
    img->SetSpacing(SlabSpacing);
    img->AllocateScalars(type, 4);
    vtkDataArray* s = img->GetPointData()->GetScalars();
    const double full = type == VTK_UNSIGNED_CHAR ? 255.0 : 1.0;
    for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
    {
      s->SetTuple4(i, 0.2 * full, 0.6 * full, 1.0 * full, 0.4 * full); // 8-bit exact
    }
    // Opacity TF maps the fourth component to alpha = 0.6 * A / full (a ramp through 0).
    auto p = MakeProperty({ { 0, 0.0 }, { full, 0.6 } }, { { 0, { 1, 1, 1 } } }, 0.9);
    p->IndependentComponentsOff();
    auto rc = SlabCaster(img, p);
    const Output o = Execute(rc);
    const double alpha = 0.6 * 0.4, t = std::pow(1 - alpha, 2.0 / 0.9);
    const std::size_t centre = 2 * 5 + 2;
    // The 8-bit values are exact (51, 153, 255, 102); tau = 0.6 here, so the float bound of
    // the slab test, (tau + 8) 2^-24, is below 16 2^-24.
    const double rel = 16 * FloatEps;
    EXPECT_NEAR(o.T[centre], t, rel) << type;
    EXPECT_NEAR(o.Rgba[4 * centre + 0], 0.2 * (1 - t), rel) << type;
    EXPECT_NEAR(o.Rgba[4 * centre + 1], 0.6 * (1 - t), rel) << type;
    EXPECT_NEAR(o.Rgba[4 * centre + 2], 1.0 * (1 - t), rel) << type;
  }
}

// ---- bad input: a clear message and a defined, finite result -------------------------

TEST(RayCasterBadInput, NonFiniteVoxelsWarnAndStayFinite)
{
  const int n[3] = { 6, 6, 6 };
  const double sp[3] = { 1, 1, 1 };
  auto img = MakeImage(n, sp, Zero, [](double x, double, double) { return x; });
  auto* s = vtkFloatArray::SafeDownCast(img->GetPointData()->GetScalars());
  s->SetValue(43, std::nanf(""));
  s->SetValue(100, INFINITY);
  s->SetValue(101, -INFINITY);
  auto p = MakeProperty({ { 0, 0.2 }, { 5, 0.9 } }, { { 0, { 1, 1, 1 } }, { 5, { 1, 0, 0 } } }, 1.0);
  auto rc = SlabCaster(img, p);
  rc->SetCamera(TopDown(2.5, 2.5, 5));
  rc->GetCamera()->SetParallelScale(3);
  MessageLog log(rc);
  const Output o = Execute(rc);
  EXPECT_TRUE(log.Has("NaN or infinite")) << log.All();
  EXPECT_TRUE(AllFinite(o));
  EXPECT_FALSE(Transparent(o)) << "the finite part is still rendered";
}

TEST(RayCasterBadInput, EmptyThinOrScalarlessVolumes)
{
  auto p = MakeProperty({ { 0, 0.5 }, { 1, 0.5 } }, { { 0, { 1, 1, 1 } }, { 1, { 1, 1, 1 } } }, 1.0);
  struct Case
  {
    const char* Name;
    vtkSmartPointer<vtkImageData> Image;
    const char* Message;
  };
  std::vector<Case> cases;
  cases.push_back({ "empty", vtkSmartPointer<vtkImageData>::New(), "empty" });
  const int thin[3] = { 4, 4, 1 };
  cases.push_back({ "one voxel thick", MakeImage(thin, SlabSpacing, Zero, [](double, double, double) { return 1; }), "one point thick" });
  auto noScalars = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 1; });
  noScalars->GetPointData()->SetScalars(nullptr);
  noScalars->GetPointData()->RemoveArray("f");
  cases.push_back({ "no scalars", noScalars, "no point scalars" });
  auto rgb = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 1; });
  vtkNew<vtkFloatArray> three;
  three->SetNumberOfComponents(3);
  three->SetNumberOfTuples(rgb->GetNumberOfPoints());
  three->Fill(0.5);
  rgb->GetPointData()->SetScalars(three);
  cases.push_back({ "three components", rgb, "3 components" });
  auto independent = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 1; });
  vtkNew<vtkFloatArray> four;
  four->SetNumberOfComponents(4);
  four->SetNumberOfTuples(independent->GetNumberOfPoints());
  four->Fill(0.5);
  independent->GetPointData()->SetScalars(four);
  cases.push_back({ "four independent components", independent, "4 components" });
  for (const Case& c : cases)
  {
    auto rc = SlabCaster(c.Image, p);
    MessageLog log(rc);
    const Output o = Execute(rc);
    EXPECT_TRUE(log.Has(c.Message)) << c.Name << ": " << log.All();
    EXPECT_TRUE(Transparent(o)) << c.Name;
  }
}

TEST(RayCasterBadInput, AbsurdParameters)
{
  auto img = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 5.0; });
  auto p = MakeProperty({ { 0, 0.3 }, { 10, 0.3 } }, { { 0, { 1, 1, 1 } }, { 10, { 1, 1, 1 } } }, 1.0);

  // A sample distance <= 0 is the automatic one, half the smallest spacing, silently; a
  // non-finite one falls back to it with an error. Both bit for bit.
  auto reference = SlabCaster(img, p);
  reference->SetSampleDistance(0.25);
  const Output ref = Execute(reference);
  for (double step : { 0.0, -1.0, std::nan(""), HUGE_VAL })
  {
    auto rc = SlabCaster(img, p);
    rc->SetSampleDistance(step);
    MessageLog log(rc);
    const Output o = Execute(rc);
    EXPECT_EQ(log.Has("SampleDistance"), !std::isfinite(step)) << step << log.All();
    ASSERT_TRUE(AllFinite(o));
    EXPECT_EQ(0, std::memcmp(o.Rgba.data(), ref.Rgba.data(), ref.Rgba.size() * sizeof(float))) << step;
  }

  // A step that would take forever is raised to a bounded count, with a warning.
  auto tiny = SlabCaster(img, p);
  tiny->SetSampleDistance(1e-12);
  MessageLog tinyLog(tiny);
  const Output t = Execute(tiny);
  EXPECT_TRUE(tinyLog.Has("2^20")) << tinyLog.All();
  EXPECT_TRUE(AllFinite(t));

  // Bad unit distance, NaN termination error, no camera, no property, zero size.
  auto badUnit = SlabCaster(img, p);
  vtkNew<vtkVolumeProperty> q;
  q->DeepCopy(p);
  q->SetScalarOpacityUnitDistance(0, std::nan(""));
  badUnit->SetVolumeProperty(q);
  badUnit->SetEarlyTerminationError(std::nan(""));
  MessageLog unitLog(badUnit);
  EXPECT_TRUE(AllFinite(Execute(badUnit)));
  EXPECT_TRUE(unitLog.Has("EarlyTerminationError")) << unitLog.All();

  auto noCamera = SlabCaster(img, p);
  noCamera->SetCamera(nullptr);
  MessageLog camLog(noCamera);
  EXPECT_TRUE(Transparent(Execute(noCamera)));
  EXPECT_TRUE(camLog.Has("camera"));

  auto noProperty = SlabCaster(img, p);
  noProperty->SetVolumeProperty(nullptr);
  MessageLog propLog(noProperty);
  EXPECT_TRUE(Transparent(Execute(noProperty)));
  EXPECT_TRUE(propLog.Has("property"));

  auto zero = SlabCaster(img, p);
  zero->SetOutputSize(0, -3);
  MessageLog sizeLog(zero);
  const Output z = Execute(zero);
  EXPECT_EQ(z.W, 1);
  EXPECT_EQ(z.H, 1);
  EXPECT_TRUE(Transparent(z));
  EXPECT_TRUE(sizeLog.Has("OutputSize"));
}
