// vtkVolumeMapper's blend modes, clipping planes and cropping regions through
// vtkOpticalModelVolumeMapper in a render window, against per-pixel closed forms.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkContourValues.h"
#include "vtkPlane.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_vtk_test;

namespace
{
constexpr int W = 64, H = 48;
// The window's pixels are 8 bit: 0.5/255 for the framebuffer's rounding of the blended
// result plus 0.5/255 for the blend itself in fixed point (as in TestMapper).
constexpr double Tol = 1.0 / 255 + 1e-6;

/// s = z on the box [0, 4] x [0, 3] x [0, 1].
vtkSmartPointer<vtkImageData> Ramp()
{
  const int n[3] = { 41, 31, 11 };
  const double sp[3] = { 0.1, 0.1, 0.1 }, origin[3] = { 0, 0, 0 };
  return MakeImage(n, sp, origin, [](double, double, double z) { return z; });
}

/// A parallel camera looking down -z whose pixels all see the box top: pixel (px, py) is
/// the vertical ray through x = 2 + (px - 31.5) / 20, y = 1.5 + (py - 23.5) / 20.
double PixelX(int px) { return 2 + (px - 31.5) * 0.05; }
double PixelY(int py) { return 1.5 + (py - 23.5) * 0.05; }

struct Scene
{
  vtkNew<vtkRenderWindow> RenWin;
  vtkNew<vtkRenderer> Ren;
  vtkNew<vtkOpticalModelVolumeMapper> Mapper;
  vtkNew<vtkVolume> Volume;
  explicit Scene(vtkVolumeProperty* property)
  {
    this->RenWin->SetSize(W, H);
    this->RenWin->SetMultiSamples(0);
    this->RenWin->OffScreenRenderingOn();
    this->RenWin->AddRenderer(this->Ren);
    this->Mapper->SetInputData(Ramp());
    this->Mapper->SetSampleDistance(0.03);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(property);
    this->Ren->AddVolume(this->Volume);
    vtkCamera* cam = this->Ren->GetActiveCamera();
    cam->ParallelProjectionOn();
    cam->SetParallelScale(1.2);
    cam->SetFocalPoint(2, 1.5, 0.5);
    cam->SetPosition(2, 1.5, 10);
    cam->SetViewUp(0, 1, 0);
    this->Ren->ResetCameraClippingRange();
  }
  /// RGB in [0, 1], row by row from the bottom.
  std::vector<float> Pixels() { return RenderedRgb(this->RenWin, W, H); }
  /// Every pixel against expected(px, py, rgb) over the black background.
  void Expect(const std::function<std::array<double, 3>(int, int)>& expected, const std::string& what)
  {
    const std::vector<float> rgb = this->Pixels();
    int bad = 0;
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        const std::array<double, 3> want = expected(px, py);
        for (int c = 0; c < 3; ++c)
        {
          const double got = rgb[3 * (py * W + px) + c];
          if (std::fabs(got - want[c]) > Tol && bad++ < 5)
          {
            ADD_FAILURE() << what << ": pixel " << px << ", " << py << " channel " << c << ": "
                          << got << " instead of " << want[c];
          }
        }
      }
    }
    EXPECT_EQ(bad, 0) << what;
  }
};

// The linear TF of the blend-mode tests: opacity a0 -> a1, colour c0 -> c1 over s in [0, 1].
constexpr double A0 = 0.2, A1 = 0.9;
const std::array<double, 3> C0{ 0.9, 0.2, 0.4 }, C1{ 0.1, 0.7, 0.5 };
vtkSmartPointer<vtkVolumeProperty> LinearTf(double a0 = A0, double a1 = A1, double unit = 1.0)
{
  return MakeProperty({ { 0, a0 }, { 1, a1 } }, { { 0, C0 }, { 1, C1 } }, unit);
}
std::array<double, 3> ColourTimesOpacity(double s)
{
  const double alpha = A0 + (A1 - A0) * s;
  std::array<double, 3> rgb;
  for (int c = 0; c < 3; ++c)
  {
    rgb[c] = (C0[c] + (C1[c] - C0[c]) * s) * alpha;
  }
  return rgb;
}
std::array<double, 3> Grey(double v) { return { v, v, v }; }

std::size_t Count(const MessageLog& log, const std::string& fragment)
{
  std::size_t n = 0;
  const std::string all = log.All();
  for (std::size_t at = all.find(fragment); at != std::string::npos; at = all.find(fragment, at + 1))
  {
    ++n;
  }
  return n;
}
}

// MIP of s = z clipped below the plane z = 0.6 + 0.2 (x - 2) is the TF at the plane's
// height; MinIP unclipped is the TF at the bottom, s = 0.
TEST(BlendClipCrop, MaximumAndMinimumIntensityWithAClippingPlane)
{
  auto prop = LinearTf();
  Scene scene(prop);
  vtkNew<vtkPlane> plane;
  plane->SetOrigin(2, 1.5, 0.6);
  plane->SetNormal(0.2, 0, -1); // keeps the side the normal points to: below
  scene.Mapper->AddClippingPlane(plane);
  scene.Mapper->SetBlendModeToMaximumIntensity();
  scene.Expect([](int px, int) { return ColourTimesOpacity(0.6 + 0.2 * (PixelX(px) - 2)); }, "MIP clipped");
  scene.Mapper->RemoveAllClippingPlanes();
  scene.Mapper->SetBlendModeToMinimumIntensity();
  scene.Expect([](int, int) { return ColourTimesOpacity(0.0); }, "MinIP");
}

// Average over AverageIPScalarRange of alpha s (constant alpha a, s = z) is a times the
// mean of s over the range; additive is a / u times the integral of s dz, 1/2.
TEST(BlendClipCrop, AverageAndAdditive)
{
  const double a = 0.6, unit = 2.0;
  auto prop = LinearTf(a, a, unit);
  Scene scene(prop);
  scene.Mapper->SetBlendModeToAverageIntensity();
  scene.Mapper->SetAverageIPScalarRange(0.2, 0.7);
  scene.Expect([&](int, int) { return Grey(a * 0.45); }, "average");
  scene.Mapper->SetBlendModeToAdditive();
  scene.Expect([&](int, int) { return Grey(a / unit * 0.5); }, "additive");
}

// Composite through a constant medium (white, opacity 1/2 per unit distance 1/2): each
// pixel is 1 - exp(-sigma L) with L the length of its vertical ray in the visible regions.
TEST(BlendClipCrop, CroppingRegionsAgainstTheVisibleLengthPerPixel)
{
  auto prop = MakeProperty({ { 0, 0.5 }, { 1, 0.5 } }, { { 0, { 1, 1, 1 } }, { 1, { 1, 1, 1 } } }, 0.5);
  const double sigma = -std::log(0.5) / 0.5;
  Scene scene(prop);
  const double planes[6] = { 1.21, 2.83, 0.87, 2.11, 0.33, 0.71 };
  const double slab[3] = { 0.33, 0.71 - 0.33, 1 - 0.71 };
  scene.Mapper->CroppingOn();
  scene.Mapper->SetCroppingRegionPlanes(planes);
  for (int flags : { VTK_CROP_SUBVOLUME, VTK_CROP_FENCE, VTK_CROP_INVERTED_FENCE, VTK_CROP_CROSS,
         VTK_CROP_INVERTED_CROSS, 0x1234567 })
  {
    scene.Mapper->SetCroppingRegionFlags(flags);
    scene.Expect(
      [&](int px, int py) {
        const double x = PixelX(px), y = PixelY(py);
        const int i = x < planes[0] ? 0 : x <= planes[1] ? 1 : 2;
        const int j = y < planes[2] ? 0 : y <= planes[3] ? 1 : 2;
        double length = 0;
        for (int k = 0; k < 3; ++k)
        {
          length += (flags >> (i + 3 * j + 9 * k) & 1) ? slab[k] : 0.0;
        }
        return Grey(1 - std::exp(-sigma * length));
      },
      "cropping flags " + std::to_string(flags));
  }
}

// Iso-surfaces 0.3 and 0.7 of s = z from above, clipped below z = 0.5 + 0.2 (x - 2): the
// ray meets those below the plane, the higher first, each composited with the TF there.
TEST(BlendClipCrop, IsoSurfacesWithAClippingPlane)
{
  auto prop = LinearTf();
  prop->GetIsoSurfaceValues()->SetValue(0, 0.3);
  prop->GetIsoSurfaceValues()->SetValue(1, 0.7);
  Scene scene(prop);
  vtkNew<vtkPlane> plane;
  plane->SetOrigin(2, 1.5, 0.5);
  plane->SetNormal(0.2, 0, -1);
  scene.Mapper->AddClippingPlane(plane);
  scene.Mapper->SetBlendModeToIsoSurface();
  scene.Expect(
    [](int px, int) {
      const double top = 0.5 + 0.2 * (PixelX(px) - 2);
      std::array<double, 3> rgb{ 0, 0, 0 };
      double t = 1;
      for (double v : { 0.7, 0.3 })
      {
        if (v < top)
        {
          const std::array<double, 3> surface = ColourTimesOpacity(v);
          for (int c = 0; c < 3; ++c)
          {
            rgb[c] += t * surface[c];
          }
          t *= 1 - (A0 + (A1 - A0) * v);
        }
      }
      return rgb;
    },
    "iso-surfaces clipped");
}

// The slice of s = z by the property's plane z = 0.6 - 0.25 (x - 2) is the TF there.
TEST(BlendClipCrop, SliceByThePropertysPlane)
{
  auto prop = LinearTf();
  vtkNew<vtkPlane> plane;
  plane->SetOrigin(2, 1.5, 0.6);
  plane->SetNormal(0.25, 0, 1);
  prop->SetSliceFunction(plane);
  Scene scene(prop);
  scene.Mapper->SetBlendModeToSlice();
  scene.Expect([](int px, int) { return ColourTimesOpacity(0.6 - 0.25 * (PixelX(px) - 2)); }, "slice");
}

// A blend mode that cannot be rendered is named once per change, with what is rendered.
TEST(BlendClipCrop, UnimplementedSettingsWarnOncePerChange)
{
  auto prop = LinearTf();
  Scene scene(prop);
  MessageLog log(scene.Mapper);
  scene.Mapper->SetBlendModeToSlice();
  scene.RenWin->Render();
  scene.Ren->GetActiveCamera()->Azimuth(1);
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "SLICE_BLEND needs a vtkPlane"), 1u) << "no SliceFunction\n" << log.All();
  EXPECT_TRUE(log.Has("rendering COMPOSITE_BLEND")) << log.All();
  scene.Mapper->SetBlendModeToComposite();
  scene.RenWin->Render();
  scene.Mapper->SetBlendModeToSlice();
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "SLICE_BLEND needs a vtkPlane"), 2u) << "a new change warns again\n" << log.All();
  scene.Mapper->SetBlendMode(42);
  scene.RenWin->Render();
  EXPECT_TRUE(log.Has("BlendMode 42 is not a vtkVolumeMapper blend mode")) << log.All();

  // Iso-surfaces without values render nothing, and say so once; Shade is not implemented.
  prop->GetIsoSurfaceValues()->SetNumberOfContours(0);
  scene.Mapper->SetBlendModeToIsoSurface();
  scene.RenWin->Render();
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "no finite iso-surface value"), 1u) << log.All();
  prop->GetIsoSurfaceValues()->SetValue(0, 0.5);
  prop->ShadeOn();
  scene.RenWin->Render();
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "Shade is not implemented for ISOSURFACE_BLEND"), 1u) << log.All();
  prop->ShadeOff();

  scene.Mapper->SetBlendModeToAverageIntensity();
  scene.Mapper->SetAverageIPScalarRange(1, 0);
  scene.RenWin->Render();
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "AverageIPScalarRange"), 1u) << log.All();

  vtkNew<vtkPlane> flat;
  flat->SetNormal(0, 0, 0);
  scene.Mapper->AddClippingPlane(flat);
  scene.RenWin->Render();
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "ClippingPlanes: plane 0"), 1u) << log.All();

  scene.Mapper->CroppingOn();
  scene.Mapper->SetCroppingRegionPlanes(1, 0, 0, 3, 0, 1); // x min > x max
  scene.RenWin->Render();
  scene.RenWin->Render();
  EXPECT_EQ(Count(log, "rendering without cropping"), 1u) << log.All();
}
