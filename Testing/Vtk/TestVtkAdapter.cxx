// The VTK adapter (vtkOpticalModelRenderCore) through the ray caster: transfer-function
// tables over the TF's own domain, cache keys, moving a volume without rebuilding it, the
// eye inside the volume, singular cameras, messages, automatic sample distance, settings
// that are warned about, vector and cell scalars, and the input array to process.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkCellDataToPointData.h"
#include "vtkMatrix4x4.h"
#include "vtkShortArray.h"
#include "vtkTransform.h"

#include <gtest/gtest.h>

#include <cstring>

using namespace vo_vtk_test;

namespace
{
constexpr double FloatEps = 5.9604644775390625e-08; // 2^-24
const double Zero[3] = { 0, 0, 0 };
const double Unit[3] = { 1, 1, 1 };

bool SameBits(const Output& a, const Output& b)
{
  return a.Rgba.size() == b.Rgba.size() && a.T.size() == b.T.size() &&
    std::memcmp(a.Rgba.data(), b.Rgba.data(), a.Rgba.size() * sizeof(float)) == 0 &&
    std::memcmp(a.T.data(), b.T.data(), a.T.size() * sizeof(float)) == 0;
}

/// A caster over `img` with `p`, seen from an oblique perspective camera.
vtkSmartPointer<vtkOpticalModelRayCaster> ObliqueCaster(vtkImageData* img, vtkVolumeProperty* p)
{
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->SetFocalPoint(5, 5, 5);
  cam->SetPosition(14, 11, 28);
  cam->SetViewUp(0, 1, 0);
  auto rc = MakeCaster(img, p, cam, 32, 24);
  rc->SetSampleDistance(0.3);
  return rc;
}

/// A ray caster seeing `img` straight down from above onto a 5 x 5 image (TopDown).
vtkSmartPointer<vtkOpticalModelRayCaster> TopDownCaster(vtkImageData* img, vtkVolumeProperty* p)
{
  return MakeCaster(img, p, TopDown(1, 1, 2), 5, 5);
}

double Blob(double x, double y, double z)
{
  return 100.0 * std::exp(-((x - 5) * (x - 5) + (y - 5.5) * (y - 5.5) + (z - 4.5) * (z - 4.5)) / 10.0);
}

vtkSmartPointer<vtkVolumeProperty> BlobProperty(double unit = 1.0)
{
  return MakeProperty({ { 0, 0.0 }, { 20, 0.05 }, { 60, 0.4 }, { 100, 0.9 } },
    { { 0, { 0.1, 0.2, 1.0 } }, { 50, { 1.0, 0.6, 0.2 } }, { 100, { 1.0, 1.0, 0.9 } } }, unit);
}
}

// ---- item 2: the table spans the TF's nodes, not the data ------------------------------

// One voxel far outside the TF domain (and transparent under it) changes only the pixels
// whose rays pass through a cell that touches it, and those bit for bit nowhere else.
TEST(VtkAdapter, DataOutlierChangesOnlyPixelsNearIt)
{
  const int n[3] = { 11, 11, 11 };
  auto p = BlobProperty();
  auto clean = MakeImage(n, Unit, Zero, Blob);
  auto outlier = MakeImage(n, Unit, Zero, Blob);
  vtkFloatArray::SafeDownCast(outlier->GetPointData()->GetScalars())->SetValue(0, -1.0e6f);
  auto camera = TopDown(5, 5, 10);
  camera->SetParallelScale(6);
  auto a = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  auto b = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  for (auto* rc : { a.Get(), b.Get() })
  {
    rc->SetVolumeProperty(p);
    rc->SetCamera(camera);
    rc->SetOutputSize(48, 48);
    rc->SetSampleDistance(0.25);
  }
  a->SetInputData(clean);
  b->SetInputData(outlier);
  const Output oa = Execute(a), ob = Execute(b);
  int compared = 0;
  for (int py = 0; py < 48; ++py)
  {
    for (int px = 0; px < 48; ++px)
    {
      // Pixel centre in the world (parallel, looking down -z, half height 6, square).
      const double x = 5 + (2 * (px + 0.5) / 48 - 1) * 6, y = 5 + (2 * (py + 0.5) / 48 - 1) * 6;
      if (x < 1 && y < 1)
      {
        continue; // the ray crosses the cells around voxel (0, 0, 0)
      }
      const int i = py * 48 + px;
      ++compared;
      ASSERT_EQ(oa.T[i], ob.T[i]) << px << " " << py;
      for (int c = 0; c < 4; ++c)
      {
        ASSERT_EQ(oa.Rgba[4 * i + c], ob.Rgba[4 * i + c]) << px << " " << py;
      }
    }
  }
  EXPECT_GT(compared, 2000);
  double signal = 0;
  for (float v : oa.Rgba)
  {
    signal += v;
  }
  EXPECT_GT(signal, 10.0) << "the volume must be in view";
}

// A TF with a single node is constant (VTK clamps), so a slab of any value has the closed
// form T = (1 - alpha)^(D / u); nodes spanning only [0, 1e-36] do not crash and give a
// finite image. Tolerance as in FollowsVtkOpacityUnitDistance: (tau + 4) 2^-24.
TEST(VtkAdapter, SingleNodeAndTinyTransferFunctionDomains)
{
  const int n[3] = { 3, 3, 5 };
  const double sp[3] = { 1, 1, 0.5 }; // 2 world units thick
  const double alpha = 0.3, unit = 0.8;
  for (double value : { -50.0, 7.0, 1e6 })
  {
    auto img = MakeImage(n, sp, Zero, [value](double, double, double) { return value; });
    auto p = MakeProperty({ { 7, alpha } }, { { 7, { 1, 0.5, 0.25 } } }, unit);
    auto rc = TopDownCaster(img, p);
    rc->SetEarlyTerminationError(0);
    const Output o = Execute(rc);
    const double tau = -2.0 / unit * std::log1p(-alpha), t = std::exp(-tau);
    EXPECT_NEAR(o.T[12], t, (tau + 4) * FloatEps * t) << value;
    EXPECT_NEAR(o.Rgba[4 * 12], 1 - t, (tau + 4) * FloatEps) << value;
  }
  auto img = MakeImage(n, sp, Zero, [](double, double, double z) { return z > 1 ? 1e-36 : 0.0; });
  auto p = MakeProperty({ { 0, 0.0 }, { 1e-36, 0.8 } }, { { 0, { 1, 1, 1 } }, { 1e-36, { 1, 0, 0 } } }, 1.0);
  auto rc = TopDownCaster(img, p);
  const Output o = Execute(rc);
  ASSERT_TRUE(AllFinite(o));
  for (float t : o.T)
  {
    EXPECT_GE(t, 0.f);
    EXPECT_LE(t, 1.f);
  }
}

// Clamping off: outside its nodes a VTK function is 0, so a slab beyond the nodes is
// transparent exactly; with clamping on it has the end node's opacity.
TEST(VtkAdapter, UnclampedTransferFunctionsAreZeroOutsideTheirNodes)
{
  const int n[3] = { 3, 3, 5 };
  const double sp[3] = { 1, 1, 0.5 };
  const double alpha = 0.5;
  for (bool clamp : { false, true })
  {
    for (double value : { 1.0, 9.0 })
    {
      auto img = MakeImage(n, sp, Zero, [value](double, double, double) { return value; });
      auto p = MakeProperty({ { 2, alpha }, { 8, alpha } }, { { 2, { 1, 1, 1 } }, { 8, { 1, 1, 1 } } }, 1.0);
      p->GetScalarOpacity()->SetClamping(clamp);
      p->GetRGBTransferFunction()->SetClamping(clamp);
      auto rc = TopDownCaster(img, p);
      rc->SetEarlyTerminationError(0);
      const Output o = Execute(rc);
      const double tau = -2.0 * std::log1p(-alpha), t = clamp ? std::exp(-tau) : 1.0;
      EXPECT_NEAR(o.T[12], t, (tau + 4) * FloatEps) << clamp << " " << value;
      if (!clamp)
      {
        EXPECT_TRUE(Transparent(o)) << value;
      }
    }
  }
}

// Pre-classified RGBA: the fourth component goes through the opacity TF over the TF's
// domain: a +Inf or NaN component is empty space, and does not change the other voxels.
TEST(VtkAdapter, PreClassifiedNonFiniteOpacityIsEmptySpace)
{
  const int n[3] = { 5, 5, 5 };
  auto make = [&](float bad) {
    auto img = vtkSmartPointer<vtkImageData>::New();
    img->SetDimensions(n);
    img->AllocateScalars(VTK_FLOAT, 4);
    vtkDataArray* s = img->GetPointData()->GetScalars();
    for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
    {
      s->SetTuple4(i, 0.2, 0.6, 1.0, 0.4);
    }
    s->SetComponent(0, 3, bad); // corner voxel (0, 0, 0)
    return img;
  };
  auto p = MakeProperty({ { 0, 0.0 }, { 1, 0.6 } }, { { 0, { 1, 1, 1 } } }, 1.0);
  p->IndependentComponentsOff();
  auto camera = TopDown(2, 2, 4);
  camera->SetParallelScale(3);
  const Output ref = [&]() {
    auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
    rc->SetInputData(make(0.4f));
    rc->SetVolumeProperty(p);
    rc->SetCamera(camera);
    rc->SetOutputSize(24, 24);
    return Execute(rc);
  }();
  for (float bad : { INFINITY, std::nanf("") })
  {
    auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
    rc->SetInputData(make(bad));
    rc->SetVolumeProperty(p);
    rc->SetCamera(camera);
    rc->SetOutputSize(24, 24);
    MessageLog log(rc);
    const Output o = Execute(rc);
    ASSERT_TRUE(AllFinite(o));
    int same = 0;
    for (int py = 0; py < 24; ++py)
    {
      for (int px = 0; px < 24; ++px)
      {
        const double x = 2 + (2 * (px + 0.5) / 24 - 1) * 3, y = 2 + (2 * (py + 0.5) / 24 - 1) * 3;
        const int i = py * 24 + px;
        if (x < 1 && y < 1)
        {
          if (x > 0 && y > 0)
          {
            EXPECT_GT(o.T[i], ref.T[i]) << "the cell touching the bad voxel is empty space";
          }
          continue;
        }
        EXPECT_EQ(o.T[i], ref.T[i]) << px << " " << py;
        same += o.T[i] == ref.T[i];
      }
    }
    EXPECT_GT(same, 400) << bad;
  }
}

// ---- item 3: every cache keyed on what it depends on ------------------------------------

// Two properties share their TF objects, with different unit distances; the TFs are
// modified last, so both properties have the same MTime. Swapped on one caster, each
// gives the image a fresh caster gives it, bit for bit.
TEST(VtkAdapter, CachesFollowUnitDistanceAndSharedFunctions)
{
  const int n[3] = { 11, 11, 11 };
  auto img = MakeImage(n, Unit, Zero, Blob);
  vtkNew<vtkPiecewiseFunction> opacity;
  vtkNew<vtkColorTransferFunction> colour;
  vtkNew<vtkVolumeProperty> first, second;
  first->SetScalarOpacity(opacity);
  first->SetColor(colour);
  first->SetScalarOpacityUnitDistance(0.5);
  second->SetScalarOpacity(opacity);
  second->SetColor(colour);
  second->SetScalarOpacityUnitDistance(2.0);
  opacity->AddPoint(0, 0);
  opacity->AddPoint(100, 0.8);
  colour->AddRGBPoint(0, 0, 0, 1);
  colour->AddRGBPoint(100, 1, 1, 0);
  ASSERT_EQ(first->GetMTime(), second->GetMTime()) << "the scene this test needs";

  auto fresh = [&](vtkVolumeProperty* p) { return Execute(ObliqueCaster(img, p)); };
  const Output refFirst = fresh(first), refSecond = fresh(second);
  ASSERT_FALSE(SameBits(refFirst, refSecond));
  auto rc = ObliqueCaster(img, first);
  EXPECT_TRUE(SameBits(Execute(rc), refFirst));
  rc->SetVolumeProperty(second);
  EXPECT_TRUE(SameBits(Execute(rc), refSecond));
  rc->SetVolumeProperty(first);
  EXPECT_TRUE(SameBits(Execute(rc), refFirst));

  // The data changed in place (and marked modified): the volume is rebuilt.
  auto* s = vtkFloatArray::SafeDownCast(img->GetPointData()->GetScalars());
  for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
  {
    s->SetValue(i, 100.0f - s->GetValue(i));
  }
  s->Modified();
  EXPECT_TRUE(SameBits(Execute(rc), fresh(first)));
}

// ---- item 4: moving the volume moves it, and copies nothing -----------------------------

TEST(VtkAdapter, MovingTheVolumeDoesNotRebuildIt)
{
  const int n[3] = { 11, 11, 11 };
  for (bool isFloat : { true, false })
  {
    auto img = MakeImage(n, Unit, Zero, Blob);
    if (!isFloat)
    {
      vtkNew<vtkShortArray> shorts;
      shorts->DeepCopy(img->GetPointData()->GetScalars());
      img->GetPointData()->SetScalars(shorts);
    }
    auto rc = ObliqueCaster(img, BlobProperty());
    Execute(rc);
    EXPECT_EQ(rc->GetNumberOfVolumeBuilds(), 1);
    EXPECT_EQ(rc->GetReadsInputInPlace(), isFloat) << "only a float input is read in place";

    vtkNew<vtkTransform> move;
    move->Translate(1.5, -2, 0.5);
    move->RotateWXYZ(25, 0.2, 1, 0.3);
    rc->SetVolumeMatrix(move->GetMatrix());
    const Output moved = Execute(rc);
    EXPECT_EQ(rc->GetNumberOfVolumeBuilds(), 1) << "a placement change rebuilds nothing";
    EXPECT_EQ(rc->GetReadsInputInPlace(), isFloat);

    auto other = ObliqueCaster(img, BlobProperty());
    other->SetVolumeMatrix(move->GetMatrix());
    EXPECT_TRUE(SameBits(moved, Execute(other))) << isFloat;
    EXPECT_FALSE(SameBits(moved, Execute(ObliqueCaster(img, BlobProperty()))));

    // A new array (new storage) is a new volume.
    auto copy = MakeImage(n, Unit, Zero, Blob);
    rc->SetInputData(copy);
    Execute(rc);
    EXPECT_EQ(rc->GetNumberOfVolumeBuilds(), 2);
  }
}

// ---- item 7: the eye inside the volume ----------------------------------------------------

// A perspective camera inside a constant medium sees T = exp(-sigma d) per pixel, d the
// distance from the eye to where the pixel's ray leaves the box (the medium between the
// eye and the near plane included). Tolerance as the slab tests: (tau + 4) 2^-24
// relative, plus the rounding of the ray set-up (1e-12).
TEST(VtkAdapter, EyeInsideTheVolumeIntegratesFromTheEye)
{
  const int n[3] = { 11, 11, 11 }; // [0, 10]^3
  auto img = MakeImage(n, Unit, Zero, [](double, double, double) { return 5.0; });
  const double alpha = 0.2;
  auto p = MakeProperty({ { 0, alpha }, { 10, alpha } }, { { 0, { 1, 1, 1 } }, { 10, { 1, 1, 1 } } }, 1.0);
  const double sigma = -std::log1p(-alpha);
  const double eye[3] = { 4, 5, 3 };
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->SetPosition(eye);
  cam->SetFocalPoint(4.5, 6, 8);
  cam->SetViewUp(0, 1, 0);
  cam->SetViewAngle(50);
  const int w = 9, h = 7;
  auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  rc->SetInputData(img);
  rc->SetVolumeProperty(p);
  rc->SetCamera(cam);
  rc->SetOutputSize(w, h);
  rc->SetEarlyTerminationError(0);
  const Output o = Execute(rc);

  // The camera's frame, computed independently of the renderer.
  double f[3], up[3], right[3];
  cam->GetDirectionOfProjection(f);
  cam->GetViewUp(up);
  vtkMath::Cross(f, up, right);
  vtkMath::Normalize(right);
  vtkMath::Cross(right, f, up);
  const double tanHalf = std::tan(vtkMath::RadiansFromDegrees(25.0)), aspect = double(w) / h;
  for (int py = 0; py < h; ++py)
  {
    for (int px = 0; px < w; ++px)
    {
      const double sx = (2 * (px + 0.5) / w - 1) * tanHalf * aspect, sy = (2 * (py + 0.5) / h - 1) * tanHalf;
      double d[3];
      for (int a = 0; a < 3; ++a)
      {
        d[a] = f[a] + sx * right[a] + sy * up[a];
      }
      vtkMath::Normalize(d);
      double exit = 1e300;
      for (int a = 0; a < 3; ++a)
      {
        if (d[a] != 0)
        {
          exit = std::min(exit, ((d[a] > 0 ? 10.0 : 0.0) - eye[a]) / d[a]);
        }
      }
      const double tau = sigma * exit, t = std::exp(-tau);
      EXPECT_NEAR(o.T[py * w + px], t, (tau + 4) * FloatEps * t + 1e-12) << px << " " << py;
    }
  }
}

// ---- item 10: singular cameras and volumes behind the eye -------------------------------

TEST(VtkAdapter, SingularCameraIsRefusedAndAVolumeBehindTheEyeIsNothing)
{
  const int n[3] = { 11, 11, 11 };
  auto img = MakeImage(n, Unit, Zero, Blob);
  for (bool parallel : { false, true })
  {
    auto rc = ObliqueCaster(img, BlobProperty());
    rc->GetCamera()->SetParallelProjection(parallel);
    rc->GetCamera()->SetParallelScale(8);
    ASSERT_FALSE(Transparent(Execute(rc))) << "the volume is in view";

    // A projection with no inverse: zero height (parallel), an explicit zero matrix
    // (perspective). (A view-up parallel to the view direction is not one in VTK 9.2:
    // vtkCamera then picks another up vector.)
    auto singular = ObliqueCaster(img, BlobProperty());
    singular->GetCamera()->SetParallelProjection(parallel);
    vtkNew<vtkMatrix4x4> zero;
    zero->Zero();
    if (parallel)
    {
      singular->GetCamera()->SetParallelScale(0);
    }
    else
    {
      singular->GetCamera()->SetExplicitProjectionTransformMatrix(zero);
      singular->GetCamera()->UseExplicitProjectionTransformMatrixOn();
    }
    MessageLog log(singular);
    EXPECT_TRUE(Transparent(Execute(singular))) << parallel;
    EXPECT_TRUE(log.Has("camera's projection cannot be inverted")) << log.All();
    EXPECT_EQ(log.Count(), 1u) << log.All();

    // Looking away from the volume.
    auto away = ObliqueCaster(img, BlobProperty());
    away->GetCamera()->SetParallelProjection(parallel);
    away->GetCamera()->SetPosition(5, 5, 30);
    away->GetCamera()->SetFocalPoint(5, 5, 40);
    away->GetCamera()->SetViewUp(0, 1, 0);
    MessageLog awayLog(away);
    EXPECT_TRUE(Transparent(Execute(away))) << parallel;
    EXPECT_EQ(awayLog.Count(), 0u) << awayLog.All();
  }
}

// ---- item 12: messages that say what is rendered ------------------------------------------

TEST(VtkAdapter, MessagesNameTheValueUsedAndAppearOncePerChange)
{
  // A needle: the automatic distance (half of 1e-6) would take 2^22 steps.
  const int n[3] = { 3, 3, 3 };
  const double sp[3] = { 1e-6, 1, 1 };
  auto img = MakeImage(n, sp, Zero, [](double, double, double) { return 5.0; });
  auto p = MakeProperty({ { 0, 0.3 }, { 10, 0.3 } }, { { 0, { 1, 1, 1 } }, { 10, { 1, 1, 1 } } }, 1.0);
  auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  rc->SetInputData(img);
  rc->SetVolumeProperty(p);
  rc->SetCamera(TopDown(1e-6, 1, 2));
  rc->SetOutputSize(4, 4);
  rc->SetSampleDistance(std::nan(""));
  MessageLog log(rc);
  Execute(rc);
  rc->Modified();
  Execute(rc);
  EXPECT_EQ(log.Count("SampleDistance nan is not finite"), 1u) << log.All();
  EXPECT_EQ(log.Count("The automatic sample distance 5e-07 would take more than 2^20"), 1u)
    << log.All();
  EXPECT_FALSE(log.Has("nan would take")) << log.All();
  rc->SetSampleDistance(HUGE_VAL);
  Execute(rc);
  EXPECT_EQ(log.Count("SampleDistance inf is not finite"), 1u) << log.All();

  // A size that is not positive along one axis: exactly the 1 x 1 transparent image.
  auto sized = ObliqueCaster(MakeImage(n, Unit, Zero, Blob), BlobProperty());
  sized->SetOutputSize(5, 0);
  MessageLog sizeLog(sized);
  const Output o = Execute(sized);
  EXPECT_TRUE(sizeLog.Has("OutputSize 5 x 0 is not positive; producing a 1 x 1 transparent image"))
    << sizeLog.All();
  EXPECT_EQ(o.W, 1);
  EXPECT_EQ(o.H, 1);
  EXPECT_TRUE(Transparent(o));
}

// ---- item 14: automatic sample distance ---------------------------------------------------

// Data in metres (spacing 1 cm): the default is half the smallest spacing, the image that
// SampleDistance 0.005 gives, bit for bit, and it prints nothing.
TEST(VtkAdapter, DefaultSampleDistanceIsHalfTheSmallestSpacing)
{
  const int n[3] = { 5, 5, 9 };
  const double sp[3] = { 0.01, 0.01, 0.0125 };
  auto img = MakeImage(n, sp, Zero, [](double x, double y, double z) { return 100 * (x + y + z); });
  auto p = MakeProperty({ { 0, 0.0 }, { 20, 0.9 } }, { { 0, { 1, 0, 0 } }, { 20, { 0, 0, 1 } } }, 0.01);
  auto make = [&]() {
    auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
    rc->SetInputData(img);
    rc->SetVolumeProperty(p);
    auto cam = vtkSmartPointer<vtkCamera>::New();
    cam->SetFocalPoint(0.02, 0.02, 0.05);
    cam->SetPosition(0.1, 0.07, 0.3);
    rc->SetCamera(cam);
    rc->SetOutputSize(16, 16);
    return rc;
  };
  auto automatic = make();
  EXPECT_LE(automatic->GetSampleDistance(), 0) << "automatic by default";
  MessageLog log(automatic);
  const Output a = Execute(automatic);
  auto zero = make();
  zero->SetSampleDistance(0);
  const Output z = Execute(zero);
  auto explicitHalf = make();
  explicitHalf->SetSampleDistance(0.005);
  const Output e = Execute(explicitHalf);
  EXPECT_TRUE(SameBits(a, e));
  EXPECT_TRUE(SameBits(z, e));
  EXPECT_EQ(log.Count(), 0u) << log.All();
  EXPECT_FALSE(Transparent(a));
}

// ---- settings that are not implemented: warned once per change ---------------------------

TEST(VtkAdapter, IgnoredSettingsAreWarnedOncePerChange)
{
  const int n[3] = { 11, 11, 11 };
  auto img = MakeImage(n, Unit, Zero, Blob);
  struct Case
  {
    const char* Fragment;
    std::function<void(vtkVolumeProperty*, bool)> Set;
  };
  vtkNew<vtkPiecewiseFunction> gradient;
  gradient->AddPoint(0, 0);
  gradient->AddPoint(10, 1);
  const std::vector<Case> cases = {
    { "Shade is on", [](vtkVolumeProperty* p, bool on) { p->SetShade(on); } },
    { "gradient opacity is not implemented",
      [&](vtkVolumeProperty* p, bool on) {
        p->SetGradientOpacity(gradient);
        p->SetDisableGradientOpacity(!on);
      } },
    { "Label-map transfer functions are set",
      [&](vtkVolumeProperty* p, bool on) {
        if (on)
        {
          p->SetLabelScalarOpacity(1, gradient);
        }
        else
        {
          p->SetLabelScalarOpacity(1, nullptr);
        }
      } },
    { "TransferFunctionMode is 2D",
      [](vtkVolumeProperty* p, bool on) {
        p->SetTransferFunctionMode(on ? vtkVolumeProperty::TF_2D : vtkVolumeProperty::TF_1D);
      } },
  };
  for (const Case& c : cases)
  {
    auto p = BlobProperty();
    auto rc = ObliqueCaster(img, p);
    const Output plain = Execute(rc);
    MessageLog log(rc);
    c.Set(p, true);
    const Output warned = Execute(rc);
    rc->Modified();
    Execute(rc);
    EXPECT_EQ(log.Count(c.Fragment), 1u) << log.All();
    EXPECT_TRUE(SameBits(plain, warned)) << c.Fragment << ": rendered without the setting";
    c.Set(p, false);
    Execute(rc);
    c.Set(p, true);
    Execute(rc);
    EXPECT_EQ(log.Count(c.Fragment), 2u) << "again after a change: " << log.All();
  }
}

// A gradient opacity function that is 1 everywhere changes nothing, so it is not warned
// about: VTK 9.1's GetGradientOpacity() creates one, and a property shared with VTK's own
// mappers has it. With clamping off the same nodes give 0 outside their range: warned.
TEST(VtkAdapter, IdentityGradientOpacityIsNotWarned)
{
  const int n[3] = { 11, 11, 11 };
  auto img = MakeImage(n, Unit, Zero, Blob);
  auto p = BlobProperty();
  vtkNew<vtkPiecewiseFunction> one;
  one->AddPoint(0, 1);
  one->AddPoint(255, 1);
  p->SetGradientOpacity(one);
  p->SetDisableGradientOpacity(false);
  auto rc = ObliqueCaster(img, p);
  MessageLog log(rc);
  Execute(rc);
  EXPECT_EQ(log.Count("gradient opacity"), 0u) << log.All();
  one->ClampingOff();
  rc->Modified();
  Execute(rc);
  EXPECT_EQ(log.Count("gradient opacity"), 1u) << log.All();
}

// ---- vector and cell scalars, and the input array to process --------------------------------

// VectorMode MAGNITUDE renders |v| and COMPONENT renders v[k], bit for bit as the same
// values given as a one-component float array (the norm is summed in double, in
// component order, as below).
TEST(VtkAdapter, VectorMagnitudeAndComponentEqualPrecomputedScalars)
{
  const int n[3] = { 11, 11, 11 };
  auto img = MakeImage(n, Unit, Zero, Blob);
  vtkNew<vtkFloatArray> vectors;
  vectors->SetName("v");
  vectors->SetNumberOfComponents(3);
  vectors->SetNumberOfTuples(img->GetNumberOfPoints());
  vtkNew<vtkFloatArray> magnitude, component;
  magnitude->SetNumberOfTuples(img->GetNumberOfPoints());
  component->SetNumberOfTuples(img->GetNumberOfPoints());
  auto* f = vtkFloatArray::SafeDownCast(img->GetPointData()->GetScalars());
  for (vtkIdType i = 0; i < img->GetNumberOfPoints(); ++i)
  {
    const float v[3] = { 0.6f * f->GetValue(i), 0.3f * f->GetValue(i), 40.0f - 0.4f * f->GetValue(i) };
    vectors->SetTypedTuple(i, v);
    double sum = 0;
    for (float c : v)
    {
      sum += double(c) * c;
    }
    magnitude->SetValue(i, static_cast<float>(std::sqrt(sum)));
    component->SetValue(i, v[2]);
  }
  auto render = [&](vtkDataArray* scalars, int mode, int k) {
    auto copy = vtkSmartPointer<vtkImageData>::New();
    copy->CopyStructure(img);
    copy->GetPointData()->SetScalars(scalars);
    auto rc = ObliqueCaster(copy, BlobProperty());
    rc->SetVectorMode(mode);
    rc->SetVectorComponent(k);
    return Execute(rc);
  };
  EXPECT_TRUE(SameBits(render(vectors, 0, 0), render(magnitude, -1, 0)));
  EXPECT_TRUE(SameBits(render(vectors, 1, 2), render(component, -1, 0)));
  EXPECT_FALSE(SameBits(render(magnitude, -1, 0), render(component, -1, 0)));

  // DISABLED (the default), or a component that does not exist: an error naming the
  // setting, and a transparent image.
  for (int k : { -1, 3 })
  {
    auto copy = vtkSmartPointer<vtkImageData>::New();
    copy->CopyStructure(img);
    copy->GetPointData()->SetScalars(vectors);
    auto rc = ObliqueCaster(copy, BlobProperty());
    rc->SetVectorMode(k < 0 ? -1 : 1);
    rc->SetVectorComponent(k);
    MessageLog log(rc);
    EXPECT_TRUE(Transparent(Execute(rc)));
    EXPECT_TRUE(log.Has(k < 0 ? "VectorMode" : "VectorComponent 3")) << log.All();
  }
}

// Cell scalars are rendered as the point scalars vtkCellDataToPointData makes of them
// (the mean of the cells around each point). Both round a mean of float values; one
// float ulp of a scalar <= 100 (8e-6) moves a pixel by at most ulp * max|dalpha/ds| *
// path / u = 8e-6 * 0.02 * 20 < 1e-5, the tolerance.
TEST(VtkAdapter, CellScalarsRenderAsPointConverted)
{
  const int n[3] = { 12, 12, 12 };
  auto cells = vtkSmartPointer<vtkImageData>::New();
  cells->SetDimensions(n);
  vtkNew<vtkFloatArray> values;
  values->SetName("c");
  values->SetNumberOfTuples(cells->GetNumberOfCells());
  for (int k = 0, id = 0; k < n[2] - 1; ++k)
  {
    for (int j = 0; j < n[1] - 1; ++j)
    {
      for (int i = 0; i < n[0] - 1; ++i, ++id)
      {
        values->SetValue(id, static_cast<float>(Blob(i + 0.5, j + 0.5, k + 0.5)));
      }
    }
  }
  cells->GetCellData()->SetScalars(values);
  vtkNew<vtkCellDataToPointData> convert;
  convert->SetInputData(cells);
  convert->Update();
  auto fromCells = ObliqueCaster(cells, BlobProperty());
  MessageLog castLog(fromCells);
  const Output a = Execute(fromCells);
  const Output b = Execute(ObliqueCaster(vtkImageData::SafeDownCast(convert->GetOutput()), BlobProperty()));
  EXPECT_EQ(castLog.Count(), 0u) << castLog.All();
  double worst = 0, signal = 0;
  for (std::size_t i = 0; i < a.Rgba.size(); ++i)
  {
    worst = std::max(worst, std::fabs(double(a.Rgba[i]) - b.Rgba[i]));
    signal += b.Rgba[i];
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(signal, 10.0);
}

// SetInputArrayToProcess selects the scalars: a non-active array renders as if active.
TEST(VtkAdapter, RayCasterRendersTheInputArrayToProcess)
{
  const int n[3] = { 11, 11, 11 };
  auto img = MakeImage(n, Unit, Zero, Blob);
  auto other = MakeImage(n, Unit, Zero, [](double x, double y, double z) { return 10 * (x + y) - z; });
  vtkDataArray* g = other->GetPointData()->GetScalars();
  g->SetName("g");
  img->GetPointData()->AddArray(g);
  auto chosen = ObliqueCaster(img, BlobProperty());
  chosen->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "g");
  const Output a = Execute(chosen);
  const Output b = Execute(ObliqueCaster(other, BlobProperty()));
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_FALSE(SameBits(a, Execute(ObliqueCaster(img, BlobProperty()))));
}
