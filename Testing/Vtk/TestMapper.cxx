// vtkOpticalModelVolumeMapper in a real render window (run under Xvfb): the ray
// caster's pixels, depth compositing with opaque geometry, agreement with VTK's
// fixed-point mapper, and bad input.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkActor.h"
#include "vtkColorTransferFunction.h"
#include "vtkLevoyClassifier.h"
#include "vtkLevoyShader.h"
#include "vtkCamera.h"
#include "vtkCullerCollection.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkFloatArray.h"
#include "vtkPlaneSource.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"

#include <gtest/gtest.h>

#include <iostream>
#include <sstream>

using namespace vo_vtk_test;

namespace
{
constexpr int W = 160, H = 120;
const double Zero[3] = { 0, 0, 0 };

struct Window
{
  vtkNew<vtkRenderWindow> RenWin;
  vtkNew<vtkRenderer> Ren;
  Window(double r = 0, double g = 0, double b = 0)
  {
    this->RenWin->SetSize(W, H);
    this->RenWin->SetMultiSamples(0);
    this->RenWin->OffScreenRenderingOn();
    this->RenWin->AddRenderer(this->Ren);
    this->Ren->SetBackground(r, g, b);
  }
  /// Puts a volume with this mapper and property in the scene, seen as in LookAtBlob.
  void Show(vtkVolumeMapper* mapper, vtkVolumeProperty* property);

  /// RGB of the rendered frame, row by row from the bottom, in [0, 1].
  std::vector<float> Pixels() { return RenderedRgb(this->RenWin, W, H); }
};

vtkSmartPointer<vtkImageData> Blob()
{
  return MapperBlob();
}

vtkSmartPointer<vtkVolumeProperty> BlobProperty()
{
  return MapperBlobProperty();
}

void LookAtBlob(vtkCamera* cam)
{
  LookAtMapperBlob(cam);
}
}

void Window::Show(vtkVolumeMapper* mapper, vtkVolumeProperty* property)
{
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(property);
  this->Ren->AddVolume(vol);
  LookAtBlob(this->Ren->GetActiveCamera());
  this->Ren->ResetCameraClippingRange();
}

/// The largest difference between the window's pixels and the ray caster's image of the
/// same scene (input, property, the window's camera) composited over `background`, and
/// the summed |image - background| (to check that something is visible).
std::pair<double, double> CompareWithRayCaster(const std::vector<float>& window, Window& win,
  vtkImageData* input, vtkVolumeProperty* property, int model, double step, double background)
{
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(input);
  caster->SetVolumeProperty(property);
  caster->SetCamera(win.Ren->GetActiveCamera());
  caster->SetOutputSize(W, H);
  caster->SetOpticalModel(model);
  caster->SetSampleDistance(step);
  caster->Update();
  auto* rad = vtkFloatArray::SafeDownCast(caster->GetOutput()->GetPointData()->GetArray("Radiance"));
  auto* tr = vtkFloatArray::SafeDownCast(caster->GetOutput()->GetPointData()->GetArray("Transmittance"));
  double worst = 0, signal = 0;
  for (int i = 0; i < W * H; ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double want = std::min(1.0, rad->GetValue(4 * i + c) + tr->GetValue(i) * background);
      worst = std::max(worst, std::fabs(window[3 * i + c] - want));
      signal += std::fabs(want - background);
    }
  }
  return { worst, signal };
}

// The same kernel path: window pixels are the ray caster's, quantised to 8 bits.
// Tolerance 1/255: 0.5/255 for the framebuffer's rounding of the blended result plus
// 0.5/255 for the blend itself in 8-bit fixed point.
TEST(Mapper, MatchesTheRayCasterInARenderWindow)
{
  auto img = Blob();
  auto prop = BlobProperty();
  for (int model = 0; model < 3; ++model)
  {
    // Absorption only shows the background, so give it one.
    const double bg = model == vtkOpticalModelVolumeMapper::ABSORPTION_ONLY ? 1.0 : 0.0;
    Window win(bg, bg, bg);
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(img);
    mapper->SetOpticalModel(model);
    mapper->SetSampleDistance(0.2);
    win.Show(mapper, prop);
    const std::vector<float> window = win.Pixels();
    EXPECT_GT(mapper->GetLastNumberOfSamples(), 0);
    const auto [worst, signal] = CompareWithRayCaster(window, win, img, prop, model, 0.2, bg);
    EXPECT_GT(signal, 100.0) << "model " << model << ": the volume must be visible";
    EXPECT_LE(worst, 1.0 / 255 + 1e-6) << "model " << model;
  }
}

// Levoy's pipeline (classify and shade per voxel, then interpolate opacity-weighted
// colours) through the mapper gives the ray caster's pixels: the same kernel path.
TEST(Mapper, LevoyPipelineMatchesTheRayCaster)
{
  vtkNew<vtkLevoyClassifier> classify;
  classify->SetInputData(Blob());
  classify->AddIsoValue(50.0, 0.6, 2.0);
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(0, 0.9, 0.5, 0.3);
  colour->AddRGBPoint(100, 1.0, 1.0, 0.9);
  vtkNew<vtkLevoyShader> shade;
  shade->SetInputConnection(classify->GetOutputPort());
  shade->SetColorTransferFunction(colour);
  shade->AddLightDirection(-0.3, 0.5, 1.0);
  shade->Update();
  ASSERT_EQ(shade->GetOutput()->GetPointData()->GetScalars()->GetNumberOfComponents(), 4);

  // Dependent components: RGB is the colour, the 4th component goes through the opacity
  // function -- here the identity, so the classifier's opacity is used as is.
  auto prop = MakeProperty({ { 0, 0.0 }, { 1, 1.0 } }, { { 0, { 1, 1, 1 } } }, 1.0);
  prop->IndependentComponentsOff();

  Window win;
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputConnection(shade->GetOutputPort());
  mapper->SetSampleDistance(0.2);
  win.Show(mapper, prop);
  const std::vector<float> window = win.Pixels();
  const auto [worst, signal] = CompareWithRayCaster(window, win, shade->GetOutput(), prop,
    vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION, 0.2, 0.0);
  EXPECT_GT(signal, 50.0) << "the iso-surface must be visible";
  EXPECT_LE(worst, 1.0 / 255 + 1e-6); // as in MatchesTheRayCasterInARenderWindow
}

// Opaque geometry inside the volume ends the rays: an unlit green plane halfway through
// a homogeneous slab shows as c (1 - T) + T green with T = (1 - alpha)^((D/2)/u).
// Tolerance: 1/255 of 8-bit rounding, plus the 24-bit depth buffer's error in the
// stopping distance (range / 2^24, ~1e-6 world units: negligible).
TEST(Mapper, CompositesWithOpaqueGeometryByDepth)
{
  const int n[3] = { 5, 5, 9 };
  const double sp[3] = { 1, 1, 0.5 }; // 4 world units thick
  auto img = MakeImage(n, sp, Zero, [](double, double, double) { return 1.0; });
  const double alpha = 0.4, unit = 1.0, colour[3] = { 1.0, 0.2, 0.2 };
  auto prop = MakeProperty({ { 0, alpha }, { 2, alpha } }, { { 0, { 1.0, 0.2, 0.2 } }, { 2, { 1.0, 0.2, 0.2 } } }, unit);

  Window win;
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputData(img);
  mapper->SetSampleDistance(0.1);
  mapper->SetEarlyTerminationError(0);
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(prop);
  win.Ren->AddVolume(vol);

  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(-1, -1, 2.0);
  plane->SetPoint1(5, -1, 2.0);
  plane->SetPoint2(-1, 5, 2.0);
  vtkNew<vtkPolyDataMapper> pm;
  pm->SetInputConnection(plane->GetOutputPort());
  vtkNew<vtkActor> actor;
  actor->SetMapper(pm);
  actor->GetProperty()->LightingOff();
  actor->GetProperty()->SetColor(0, 1, 0);
  win.Ren->AddActor(actor);

  vtkCamera* cam = win.Ren->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetParallelScale(1.0);
  cam->SetFocalPoint(2, 2, 0);
  cam->SetPosition(2, 2, 20);
  cam->SetViewUp(0, 1, 0);
  win.Ren->ResetCameraClippingRange();
  const std::vector<float> px = win.Pixels();

  const double t = std::pow(1 - alpha, 2.0 / unit);
  const double want[3] = { colour[0] * (1 - t), colour[1] * (1 - t) + t, colour[2] * (1 - t) };
  const int centre = (H / 2) * W + W / 2;
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_NEAR(px[3 * centre + c], want[c], 1.0 / 255 + 1e-6) << "channel " << c;
  }
}

// Both mappers integrate emission + absorption with VTK's opacity semantics. Where the
// images differ it is by VTK's known display step (the ray image is drawn as a
// bilinear texture magnified by N/(N-1): up to half a pixel of shift) and its 15-bit
// arithmetic. Per-pixel tolerance: 2/255 (two 8-bit roundings) + half the largest
// difference to a neighbouring pixel in our image (the half-pixel shift) + N 2^-15 for
// N steps of 15-bit rounding.
TEST(Mapper, AgreesWithVtkFixedPointMapper)
{
  auto img = Blob();
  auto prop = BlobProperty();
  const double step = 0.1;
  std::vector<float> ours, theirs;
  {
    Window win;
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(img);
    mapper->SetSampleDistance(step);
    win.Show(mapper, prop);
    ours = win.Pixels();
  }
  {
    Window win;
    vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
    mapper->SetInputData(img);
    mapper->SetSampleDistance(step);
    mapper->SetInteractiveSampleDistance(step);
    mapper->AutoAdjustSampleDistancesOff();
    mapper->SetImageSampleDistance(1.0);
    mapper->LockSampleDistanceToInputSpacingOff();
    win.Show(mapper, prop);
    theirs = win.Pixels();
  }
  const double steps = 25.0 / step; // the blob's diagonal over the step
  int outside = 0;
  double rmse = 0, signal = 0;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      for (int c = 0; c < 3; ++c)
      {
        const int i = 3 * (y * W + x) + c;
        double grad = 0;
        for (int dy = -1; dy <= 1; ++dy)
        {
          for (int dx = -1; dx <= 1; ++dx)
          {
            const int xx = std::clamp(x + dx, 0, W - 1), yy = std::clamp(y + dy, 0, H - 1);
            grad = std::max(grad, static_cast<double>(std::fabs(ours[3 * (yy * W + xx) + c] - ours[i])));
          }
        }
        const double tol = 2.0 / 255 + 0.5 * grad + steps / 32768.0;
        const double d = std::fabs(ours[i] - theirs[i]);
        outside += d > tol;
        rmse += d * d;
        signal += ours[i];
      }
    }
  }
  rmse = std::sqrt(rmse / (3.0 * W * H));
  std::cout << "RMSE against vtkFixedPointVolumeRayCastMapper: " << rmse << "\n";
  EXPECT_GT(signal, 100.0);
  EXPECT_EQ(outside, 0) << "RMSE " << rmse;
}

TEST(Mapper, BadInputRendersNothingAndSaysWhy)
{
  auto prop = BlobProperty();
  auto nan = Blob();
  vtkFloatArray::SafeDownCast(nan->GetPointData()->GetScalars())->SetValue(1234, std::nanf(""));
  const int thin[3] = { 6, 6, 1 };
  const double sp[3] = { 1, 1, 1 };
  auto flat = MakeImage(thin, sp, Zero, [](double, double, double) { return 50; });
  struct Case
  {
    vtkSmartPointer<vtkImageData> Image;
    double Step;
    const char* Message;
    bool Visible;
  };
  for (const Case& c : { Case{ nan, 0.2, "NaN", true }, Case{ flat, 0.2, "one point thick", false },
         Case{ Blob(), std::nan(""), "SampleDistance", true } })
  {
    Window win;
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(c.Image);
    mapper->SetSampleDistance(c.Step);
    MessageLog log(mapper);
    win.Show(mapper, prop);
    const std::vector<float> px = win.Pixels();
    EXPECT_TRUE(log.Has(c.Message)) << log.All();
    double sum = 0;
    for (float v : px)
    {
      ASSERT_TRUE(std::isfinite(v));
      sum += v;
    }
    EXPECT_EQ(sum > 0, c.Visible) << c.Message;
  }

  std::ostringstream s;
  vtkNew<vtkOpticalModelVolumeMapper> m;
  m->SetCompositingOrderToBackToFront();
  m->SetOpticalModelToAbsorptionOnly();
  m->Print(s);
  EXPECT_NE(s.str().find("CompositingOrder: BackToFront"), std::string::npos);
  EXPECT_NE(s.str().find("OpticalModel: AbsorptionOnly"), std::string::npos);
}

/// The sum of the frame's RGB (the background is black: 0 means nothing was drawn).
double Brightness(const std::vector<float>& px)
{
  double sum = 0;
  for (float v : px)
  {
    EXPECT_TRUE(std::isfinite(v));
    sum += v;
  }
  return sum;
}

// A camera whose projection cannot be inverted is refused with an error that says so, and
// nothing is drawn. A volume behind the eye is simply not drawn.
TEST(Mapper, SingularCameraIsRefusedAndAVolumeBehindTheEyeIsNothing)
{
  {
    Window win;
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(Blob());
    MessageLog log(mapper);
    win.Show(mapper, BlobProperty());
    ASSERT_GT(Brightness(win.Pixels()), 100.0) << "the volume is in view";
    // A parallel camera of zero height: its projection has no inverse.
    vtkCamera* cam = win.Ren->GetActiveCamera();
    cam->ParallelProjectionOn();
    cam->SetParallelScale(0);
    // The renderer's frustum culler would drop the volume before the mapper sees the
    // camera; without it the mapper is asked to render, and must refuse.
    win.Ren->GetCullers()->RemoveAllItems();
    EXPECT_EQ(Brightness(win.Pixels()), 0.0);
    EXPECT_TRUE(log.Has("camera's projection cannot be inverted")) << log.All();
  }
  {
    Window win;
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    mapper->SetInputData(Blob());
    MessageLog log(mapper);
    win.Show(mapper, BlobProperty());
    vtkCamera* cam = win.Ren->GetActiveCamera();
    cam->SetPosition(5.8, 5.7, 30);
    cam->SetFocalPoint(5.8, 5.7, 40); // looking away
    win.Ren->ResetCameraClippingRange();
    EXPECT_EQ(Brightness(win.Pixels()), 0.0);
    EXPECT_EQ(log.Count(), 0u) << log.All();
  }
}

// TimeToDraw is the time of the last Render call on every path: an early return (a thin
// volume) takes microseconds, not the previous frame's milliseconds.
TEST(Mapper, TimeToDrawIsSetOnEveryPath)
{
  Window win;
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputData(Blob());
  mapper->SetSampleDistance(0.01); // a slow frame
  MessageLog log(mapper);
  win.Show(mapper, BlobProperty());
  win.Pixels();
  const double full = mapper->GetTimeToDraw();
  ASSERT_GT(full, 0.0);
  const int thin[3] = { 6, 6, 1 };
  const double sp[3] = { 1, 1, 1 };
  mapper->SetInputData(MakeImage(thin, sp, Zero, [](double, double, double) { return 50; }));
  win.Pixels();
  EXPECT_TRUE(log.Has("one point thick"));
  EXPECT_LT(mapper->GetTimeToDraw(), full);
}

// The mapper shares the ray caster's adapter: an unimplemented setting is warned once per
// change over several renders, and the default sample distance is automatic.
TEST(Mapper, IgnoredSettingsAreWarnedOncePerChange)
{
  Window win;
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  EXPECT_LE(mapper->GetSampleDistance(), 0.0) << "automatic by default";
  mapper->SetInputData(Blob());
  MessageLog log(mapper);
  auto prop = BlobProperty();
  prop->ShadeOn();
  win.Show(mapper, prop);
  win.Pixels();
  win.Pixels();
  EXPECT_EQ(log.Count("Shade is on"), 1u) << log.All();
  prop->ShadeOff();
  win.Pixels();
  prop->ShadeOn();
  win.Pixels();
  EXPECT_EQ(log.Count("Shade is on"), 2u) << log.All();
  EXPECT_EQ(log.Count(), 2u) << log.All();
}

// AutoAdjustSampleDistances: while the window asks for interactive frame rates the sample
// distance is InteractiveSampleDistanceFactor times coarser; still renders (and the
// setting off) use the automatic distance, half the smallest spacing (0.25 here).
TEST(Mapper, AutoAdjustSampleDistancesCoarsensInteractiveRenders)
{
  Window win;
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputData(Blob());
  win.Show(mapper, BlobProperty());
  const std::vector<float> still = win.Pixels();
  EXPECT_EQ(mapper->GetLastSampleDistance(), 0.25);
  win.RenWin->SetDesiredUpdateRate(15); // what vtkRenderWindowInteractor sets while interacting
  win.Pixels();
  EXPECT_EQ(mapper->GetLastSampleDistance(), 0.5);
  mapper->AutoAdjustSampleDistancesOff();
  EXPECT_EQ(win.Pixels(), still);
  EXPECT_EQ(mapper->GetLastSampleDistance(), 0.25);
}
