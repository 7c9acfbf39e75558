// OpticalModel AUTO on the VTK classes: the plan object, the ray caster's per-pixel
// "ErrorEstimate" array, the realised error against a converged render of the full model,
// bad targets, and the mapper in a window.
#include "VtkTestUtilities.h"

#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

namespace
{
using namespace vo_vtk_test;

/// A Gaussian blob on 21^3 points, spacing 0.05 (world box [0, 1]^3), scalars in (0, 1].
vtkSmartPointer<vtkImageData> Blob()
{
  const int n[3] = { 21, 21, 21 };
  const double spacing[3] = { 0.05, 0.05, 0.05 }, origin[3] = { 0, 0, 0 };
  return MakeImage(n, spacing, origin, [](double x, double y, double z) {
    return std::exp(-6.0 * ((x - 0.5) * (x - 0.5) + (y - 0.45) * (y - 0.45) + (z - 0.5) * (z - 0.5)));
  });
}

vtkSmartPointer<vtkCamera> View()
{
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->SetFocalPoint(0.5, 0.5, 0.5);
  cam->SetPosition(0.9, 0.2, 3.2);
  cam->SetViewUp(0, 1, 0);
  cam->SetViewAngle(30);
  return cam;
}

vtkSmartPointer<vtkOpticalModelRayCaster> Caster(vtkImageData* image, vtkVolumeProperty* p)
{
  return MakeCaster(image, p, View(), 32, 32);
}

/// The blob's warm-to-cool emission + absorption TF.
vtkSmartPointer<vtkVolumeProperty> WarmProperty()
{
  return MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 1, 0.5, 0.2 } }, { 1, { 0.2, 0.6, 1 } } }, 0.1);
}

/// A ray caster on OpticalModel AUTO at `target`.
vtkSmartPointer<vtkOpticalModelRayCaster> AutoCaster(vtkImageData* image, vtkVolumeProperty* p, double target)
{
  auto rc = Caster(image, p);
  rc->SetOpticalModelToAuto();
  rc->SetTargetError(target);
  return rc;
}

/// Largest error of a displayed channel RGB + T B, B in {0, 1} (the caster's default
/// BackgroundRadianceBound), pixel by pixel.
std::vector<double> PixelErrors(const Output& a, const Output& b)
{
  std::vector<double> e(a.T.size());
  for (std::size_t p = 0; p < e.size(); ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double d = double(a.Rgba[4 * p + c]) - b.Rgba[4 * p + c];
      const double dt = double(a.T[p]) - b.T[p];
      e[p] = std::max(e[p], std::max(std::abs(d), std::abs(d + dt)));
    }
  }
  return e;
}

TEST(EffectPlanVtk, RayCasterAutoMeetsItsEstimateEveryPixel)
{
  auto image = Blob();
  auto prop = WarmProperty();
  auto rc = AutoCaster(image, prop, 1e-3);
  const Output planned = Execute(rc);
  vtkOpticalModelEffectPlan* plan = rc->GetLastPlan();
  ASSERT_TRUE(plan->GetValid());
  EXPECT_EQ(plan->GetOpticalModel(), vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  EXPECT_LE(plan->GetEstimatedTotalError(), 1e-3) << plan->GetDescription();
  EXPECT_GT(plan->GetNumberOfEffects(), 0);
  auto* estimate =
    vtkFloatArray::SafeDownCast(rc->GetOutput()->GetPointData()->GetArray("ErrorEstimate"));
  ASSERT_NE(estimate, nullptr);
  ASSERT_EQ(estimate->GetNumberOfTuples(), 32 * 32);

  // Converged: the full model at an eighth of the planned step, no termination; its own
  // error from doubling its step (second order: a third of the change) is allowed for.
  auto ref = Caster(image, prop);
  ref->SetEarlyTerminationError(0);
  ref->SetSampleDistance(plan->GetSampleDistance() / 8);
  const Output converged = Execute(ref);
  ref->SetSampleDistance(plan->GetSampleDistance() / 4);
  const std::vector<double> refOwn = PixelErrors(Execute(ref), converged);
  const std::vector<double> err = PixelErrors(planned, converged);
  for (std::size_t p = 0; p < err.size(); ++p)
  {
    const float e = estimate->GetValue(static_cast<vtkIdType>(p));
    ASSERT_TRUE(std::isfinite(e) && e >= 0);
    ASSERT_LE(err[p], e + refOwn[p] / 3.0) << "pixel " << p << "\n" << plan->GetDescription();
    ASSERT_LE(err[p], plan->GetEstimatedTotalError() + refOwn[p] / 3.0);
  }
  std::ostringstream printed;
  rc->Print(printed);
  EXPECT_NE(printed.str().find("sampling step"), std::string::npos) << printed.str();
}

TEST(EffectPlanVtk, APlanIsReusedWhileTheSceneIsUnchanged)
{
  auto image = Blob();
  auto prop = WarmProperty();
  auto rc = AutoCaster(image, prop, 1e-3);
  const Output first = Execute(rc);
  vtkOpticalModelEffectPlan* plan = rc->GetLastPlan();
  EXPECT_FALSE(plan->GetReused());
  EXPECT_EQ(plan->GetNumberOfPlannings(), 1);
  const double step = plan->GetSampleDistance();
  // The same frame again (the filter re-executes): no planning work, the same image.
  rc->Modified();
  const Output second = Execute(rc);
  plan = rc->GetLastPlan();
  EXPECT_TRUE(plan->GetReused());
  EXPECT_EQ(plan->GetNumberOfPlannings(), 1);
  EXPECT_EQ(plan->GetSampleDistance(), step);
  EXPECT_EQ(first.Rgba, second.Rgba);
  EXPECT_EQ(first.T, second.T);
  // Each change the plan depends on re-plans: the TF, the camera, the target, the size.
  const std::vector<std::function<void()>> changes = {
    [&]() { prop->GetScalarOpacity()->AddPoint(0.5, 0.9); },
    [&]() { rc->GetCamera()->Azimuth(10); },
    [&]() { rc->SetTargetError(1e-2); },
    [&]() { rc->SetOutputSize(24, 24); },
  };
  vtkIdType plannings = 1;
  for (const auto& change : changes)
  {
    change();
    rc->Modified();
    Execute(rc);
    plan = rc->GetLastPlan();
    EXPECT_FALSE(plan->GetReused()) << "change " << plannings;
    EXPECT_EQ(plan->GetNumberOfPlannings(), ++plannings);
  }
  // And the re-made plan is the one a fresh renderer makes of the changed scene.
  auto fresh = MakeCaster(image, prop, rc->GetCamera(), 24, 24);
  fresh->SetOpticalModelToAuto();
  fresh->SetTargetError(1e-2);
  EXPECT_EQ(Execute(fresh).Rgba, Execute(rc).Rgba);
  EXPECT_EQ(fresh->GetLastPlan()->GetSampleDistance(), rc->GetLastPlan()->GetSampleDistance());
}

TEST(EffectPlanVtk, ShadeIsHonouredUnderAutoOfSingleScattering)
{
  // AUTO renders what its full model shows: Shade is honoured (no warning) when the full
  // model is single scattering, and warned about (once) when it is emission + absorption.
  auto image = Blob();
  auto prop = WarmProperty();
  prop->ShadeOn();
  for (int full : { vtkOpticalModelVolumeMapper::SINGLE_SCATTERING,
         vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION })
  {
    auto rc = AutoCaster(image, prop, 1e-2);
    rc->SetFullModel(full);
    MessageLog log(rc);
    Execute(rc);
    EXPECT_EQ(log.Count("Shade is on"), full == vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION ? 1u : 0u)
      << log.All();
  }
}

TEST(EffectPlanVtk, DarkMediumIsPlannedAsAbsorptionOnly)
{
  auto image = Blob();
  auto prop = MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 0, 0, 0 } }, { 1, { 0, 0, 0 } } }, 0.1);
  auto rc = Caster(image, prop);
  rc->SetOpticalModelToAuto();
  Execute(rc);
  vtkOpticalModelEffectPlan* plan = rc->GetLastPlan();
  ASSERT_TRUE(plan->GetValid());
  EXPECT_EQ(plan->GetOpticalModel(), vtkOpticalModelVolumeMapper::ABSORPTION_ONLY);
  bool emissionSkipped = false;
  for (int i = 0; i < plan->GetNumberOfEffects(); ++i)
  {
    if (std::string(plan->GetEffectName(i)) == "emission")
    {
      emissionSkipped = !plan->GetEffectOn(i) && plan->GetEffectErrorBound(i) == 0.0;
    }
  }
  EXPECT_TRUE(emissionSkipped) << plan->GetDescription();
}

TEST(EffectPlanVtk, FixedModelsAreNotPlanned)
{
  auto image = Blob();
  auto prop = MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 1, 1, 1 } }, { 1, { 1, 1, 1 } } }, 0.1);
  auto rc = Caster(image, prop);
  rc->SetOpticalModelToAuto();
  Execute(rc);
  ASSERT_TRUE(rc->GetLastPlan()->GetValid());
  rc->SetOpticalModel(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  Execute(rc);
  EXPECT_FALSE(rc->GetLastPlan()->GetValid());
  EXPECT_EQ(rc->GetOutput()->GetPointData()->GetArray("ErrorEstimate"), nullptr);
}

TEST(EffectPlanVtk, NonFiniteTargetIsReportedAndReplaced)
{
  auto image = Blob();
  auto prop = MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 1, 1, 1 } }, { 1, { 1, 1, 1 } } }, 0.1);
  auto rc = Caster(image, prop);
  MessageLog log(rc);
  rc->SetOpticalModelToAuto();
  rc->SetTargetError(std::numeric_limits<double>::quiet_NaN());
  const Output o = Execute(rc);
  EXPECT_TRUE(log.Has("TargetError")) << log.All();
  EXPECT_TRUE(AllFinite(o));
  EXPECT_EQ(rc->GetLastPlan()->GetTargetError(), 1e-3);
}

TEST(EffectPlanVtk, MapperAutoInAWindow)
{
  auto image = Blob();
  auto prop = MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 1, 0.5, 0.2 } }, { 1, { 0.2, 0.6, 1 } } }, 0.1);
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputData(image);
  mapper->SetOpticalModelToAuto();
  mapper->SetTargetError(1e-2);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  ren->SetActiveCamera(View());
  vtkNew<vtkRenderWindow> win;
  win->SetOffScreenRendering(1);
  win->AddRenderer(ren);
  win->SetSize(48, 48);
  win->Render();
  vtkOpticalModelEffectPlan* plan = mapper->GetLastPlan();
  ASSERT_TRUE(plan->GetValid());
  EXPECT_EQ(plan->GetTargetError(), 1e-2);
  EXPECT_LE(plan->GetEstimatedTotalError(), 1e-2) << plan->GetDescription();
  std::ostringstream printed;
  mapper->Print(printed);
  EXPECT_NE(printed.str().find("LastPlan"), std::string::npos);
}

TEST(EffectPlanVtk, FullModelMultipleScatteringWithoutLightsIsAbsorptionOnly)
{
  auto image = Blob();
  auto prop = MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 0.9, 0.9, 0.9 } }, { 1, { 0.9, 0.9, 0.9 } } }, 0.1);
  auto rc = Caster(image, prop);
  rc->SetOpticalModelToAuto();
  rc->SetFullModel(vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING);
  const Output o = Execute(rc); // no lights, background radiance 0: nothing to scatter
  vtkOpticalModelEffectPlan* plan = rc->GetLastPlan();
  ASSERT_TRUE(plan->GetValid());
  EXPECT_EQ(plan->GetOpticalModel(), vtkOpticalModelVolumeMapper::ABSORPTION_ONLY) << plan->GetDescription();
  EXPECT_TRUE(AllFinite(o));
}

TEST(EffectPlanVtk, MultipleScatteringErrorEstimateIsItsPerPixelBound)
{
  // A thick, light grey medium under a sun: multiple scattering kept; its "ErrorEstimate"
  // is the skipped effects' bound plus the pixel's own noise bound (kernel:
  // EffectPlan.MultipleScatteringPixelBoundHoldsWhereFewPathsCollide checks it against a
  // reference): finite everywhere, its largest the plan's total.
  auto image = Blob();
  auto prop = MakeProperty({ { 0, 0 }, { 1, 0.6 } }, { { 0, { 0.9, 0.9, 0.9 } }, { 1, { 0.9, 0.9, 0.9 } } }, 0.1);
  auto rc = MakeCaster(image, prop, View(), 8, 8); // small: the bound's range term wants many paths
  vtkNew<vtkLight> sun;
  sun->SetPositional(false);
  sun->SetPosition(0.5, 3, 0.5);
  sun->SetFocalPoint(0.5, 0.5, 0.5);
  sun->SetIntensity(1.0);
  rc->AddLight(sun);
  rc->SetOpticalModelToAuto();
  rc->SetFullModel(vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING);
  rc->SetTargetError(0.1);
  const Output o = Execute(rc);
  vtkOpticalModelEffectPlan* plan = rc->GetLastPlan();
  ASSERT_TRUE(plan->GetValid());
  ASSERT_EQ(plan->GetOpticalModel(), vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING) << plan->GetDescription();
  EXPECT_TRUE(AllFinite(o));
  auto* estimate =
    vtkFloatArray::SafeDownCast(rc->GetOutput()->GetPointData()->GetArray("ErrorEstimate"));
  ASSERT_NE(estimate, nullptr);
  ASSERT_EQ(estimate->GetNumberOfTuples(), 8 * 8);
  double largest = 0;
  for (vtkIdType p = 0; p < estimate->GetNumberOfTuples(); ++p)
  {
    const float e = estimate->GetValue(p);
    ASSERT_TRUE(std::isfinite(e) && e > 0) << "pixel " << p;
    largest = std::max(largest, double(e));
  }
  // Float rounding (up) of each pixel's value: a relative 2^-23.
  EXPECT_NEAR(largest, plan->GetEstimatedTotalError(), 2.4e-7 * largest) << plan->GetDescription();
}

} // namespace
