// The scattering models through VTK: vtkLight semantics (irradiance = intensity * colour),
// the property's anisotropy, AddLight / RemoveAllLights, the RadianceStdError output, bad
// albedo, and the mapper's renderer lights and progressive accumulation.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkFloatArray.h"
#include "vtkLight.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVersionMacros.h"
#include "vtkVolume.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_vtk_test;

namespace
{
const int SlabDims[3] = { 3, 3, 5 };
const double SlabSpacing[3] = { 1.0, 1.0, 0.5 }; // [0, 2]^3
const double Zero[3] = { 0, 0, 0 };
constexpr double Pi = 3.14159265358979323846;

/// A ray caster of the slab volume `img` seen from above (TopDown), 5 x 5 pixels, no
/// early termination.
vtkSmartPointer<vtkOpticalModelRayCaster> SlabCaster(vtkImageData* img, vtkVolumeProperty* p)
{
  auto rc = MakeCaster(img, p, TopDown(1.0, 1.0, 2.0), 5, 5);
  rc->SetSampleDistance(0.02);
  rc->SetEarlyTerminationError(0.0);
  return rc;
}

/// A homogeneous slab, its opacity `alpha` per unit distance 1, albedo `albedo`.
vtkSmartPointer<vtkOpticalModelRayCaster> ScatteringSlab(double alpha, const std::array<double, 3>& albedo)
{
  auto img = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 5.0; });
  auto p = MakeProperty({ { 0, alpha }, { 10, alpha } }, { { 0, albedo }, { 10, albedo } }, 1.0);
  return SlabCaster(img, p);
}

/// A directional vtkLight below the slab shining up (+z), towards the camera.
vtkSmartPointer<vtkLight> Backlight(double intensity, const std::array<double, 3>& colour)
{
  auto light = vtkSmartPointer<vtkLight>::New();
  light->SetPositional(false);
  light->SetPosition(1, 1, -10);
  light->SetFocalPoint(1, 1, 0);
  light->SetIntensity(intensity);
  light->SetColor(colour[0], colour[1], colour[2]);
  return light;
}

std::vector<float> StdErrorOf(vtkOpticalModelRayCaster* rc)
{
  auto* a = vtkFloatArray::SafeDownCast(rc->GetOutput()->GetPointData()->GetArray("RadianceStdError"));
  if (!a)
  {
    return {};
  }
  EXPECT_EQ(a->GetNumberOfComponents(), 3);
  return std::vector<float>(a->GetPointer(0), a->GetPointer(0) + 3 * a->GetNumberOfTuples());
}
} // namespace

// The backlit slab (numerics.md) through VTK objects: irradiance E = intensity * colour,
// albedo = colour TF, g = ScatteringAnisotropy. Without shadows L = omega p(0) E (1 - e^-tau),
// with shadows omega p(0) E tau e^-tau. Tolerance: the midpoint rule's (sigma h)^2 / 24 on the
// shadowed slab (4e-6 here) and float rounding, 2e-5 relative in all.
TEST(ScatteringVtk, BacklitSlabThroughVtkLightsAndProperty)
{
  const double alpha = 0.5, intensity = 1.5;
  const std::array<double, 3> albedo{ 0.2, 0.6, 1.0 }, colour{ 1.0, 0.5, 0.25 };
  auto rc = ScatteringSlab(alpha, albedo);
  double g = 0.0;
#if VTK_VERSION_NUMBER >= VTK_VERSION_CHECK(9, 2, 0)
  g = 0.5;
  rc->GetVolumeProperty()->SetScatteringAnisotropy(g);
#endif
  rc->AddLight(Backlight(intensity, colour));
  const double tau = -2.0 * std::log1p(-alpha);
  const double p0 = (1 + g) / (4 * Pi * (1 - g) * (1 - g));
  for (int model : { 3, 4 })
  {
    rc->SetOpticalModel(model);
    const Output o = Execute(rc);
    ASSERT_EQ(o.W, 5);
    for (int c = 0; c < 3; ++c)
    {
      const double e = intensity * colour[c];
      const double expected = albedo[c] * p0 * e * (model == 3 ? -std::expm1(-tau) : tau * std::exp(-tau));
      EXPECT_NEAR(o.Rgba[4 * 12 + c], expected, 2e-5 * expected) << "model " << model << " channel " << c;
    }
    EXPECT_NEAR(o.T[12], std::exp(-tau), 1e-6);
  }
  // No lights: single scattering has nothing to scatter.
  rc->RemoveAllLights();
  rc->SetOpticalModelToSingleScattering();
  const Output dark = Execute(rc);
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_EQ(dark.Rgba[4 * 12 + c], 0.f);
  }
  // A light switched off is no light.
  auto off = Backlight(intensity, colour);
  off->SwitchOff();
  rc->AddLight(off);
  EXPECT_EQ(Execute(rc).Rgba[4 * 12], 0.f);
}

TEST(ScatteringVtk, AlbedoAboveOneIsAnError)
{
  auto rc = ScatteringSlab(0.5, { 1.5, 0.5, 0.5 });
  rc->AddLight(Backlight(1.0, { 1, 1, 1 }));
  rc->SetOpticalModelToSingleScattering();
  MessageLog log(rc);
  const Output o = Execute(rc);
  EXPECT_TRUE(Transparent(o));
  EXPECT_EQ(log.Count("albedo"), 1u) << log.All();
}

// The standard error output means what it says: two renders with different seeds differ
// per pixel by a normal deviate of variance se1^2 + se2^2; pooled over the lit pixels and
// channels, the mean squared standardised difference is 1 within 4 standard errors
// (its standard error is sqrt(2 / m) for m values).
TEST(ScatteringVtk, RadianceStdErrorOfMultipleScattering)
{
  auto rc = ScatteringSlab(0.6, { 0.9, 0.8, 0.7 });
  rc->AddLight(Backlight(2.0, { 1, 1, 1 }));
  rc->SetBackgroundRadiance(0.5, 0.5, 0.5);
  rc->SetOpticalModelToMultipleScattering();
  rc->SetOutputSize(8, 8);
  rc->SetSamplesPerPixel(64);
  rc->SetSeed(1);
  const Output a = Execute(rc);
  const std::vector<float> seA = StdErrorOf(rc);
  rc->SetSeed(2);
  const Output b = Execute(rc);
  const std::vector<float> seB = StdErrorOf(rc);
  ASSERT_EQ(seA.size(), 3u * 64);
  double sum = 0;
  int m = 0;
  for (int p = 0; p < 64; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double var = seA[3 * p + c] * seA[3 * p + c] + seB[3 * p + c] * seB[3 * p + c];
      ASSERT_GT(var, 0.0);
      const double d = a.Rgba[4 * p + c] - b.Rgba[4 * p + c];
      sum += d * d / var;
      ++m;
    }
  }
  EXPECT_NEAR(sum / m, 1.0, 4 * std::sqrt(2.0 / m));
  // The same seed with another thread count: the same bits.
  rc->SetSeed(1);
  rc->SetNumberOfThreads(1);
  const Output one = Execute(rc);
  rc->SetNumberOfThreads(3);
  const Output three = Execute(rc);
  EXPECT_EQ(one.Rgba, a.Rgba);
  EXPECT_EQ(three.Rgba, a.Rgba);
  // The other models have no such array.
  rc->SetOpticalModelToEmissionAbsorption();
  rc->Update();
  EXPECT_EQ(rc->GetOutput()->GetPointData()->GetArray("RadianceStdError"), nullptr);
}

// The mapper lights with the renderer's lights and refines still frames of an unchanged
// scene; a camera change restarts the accumulation.
TEST(ScatteringVtk, MapperUsesRendererLightsAndAccumulates)
{
  vtkNew<vtkRenderWindow> renWin;
  vtkNew<vtkRenderer> ren;
  renWin->SetSize(24, 24);
  renWin->SetMultiSamples(0);
  renWin->OffScreenRenderingOn();
  renWin->AddRenderer(ren);
  ren->SetBackground(0, 0, 0);
  auto img = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double) { return 5.0; });
  auto p = MakeProperty({ { 0, 0.5 }, { 10, 0.5 } }, { { 0, { 0.9, 0.9, 0.9 } }, { 10, { 0.9, 0.9, 0.9 } } }, 1.0);
  vtkNew<vtkOpticalModelVolumeMapper> mapper;
  mapper->SetInputData(img);
  mapper->SetOpticalModelToMultipleScattering();
  mapper->SetSamplesPerPixel(2);
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(p);
  ren->AddVolume(vol);
  ren->ResetCamera();
  ren->AutomaticLightCreationOff();
  ren->AddLight(Backlight(0.0, { 1, 1, 1 })); // a dark light: a black image
  std::vector<float> rgb = RenderedRgb(renWin, 24, 24); // renders
  EXPECT_EQ(*std::max_element(rgb.begin(), rgb.end()), 0.f);
  EXPECT_EQ(mapper->GetAccumulatedSamples(), 2);

  ren->RemoveAllLights();
  vtkNew<vtkLight> headlight; // lights the volume from the camera
  headlight->SetLightTypeToHeadlight();
  headlight->SetIntensity(3.0);
  ren->AddLight(headlight);
  rgb = RenderedRgb(renWin, 24, 24);
  EXPECT_EQ(mapper->GetAccumulatedSamples(), 2); // the lights changed: a restart
  EXPECT_GT(*std::max_element(rgb.begin(), rgb.end()), 0.01f);
  renWin->Render();
  renWin->Render();
  EXPECT_EQ(mapper->GetAccumulatedSamples(), 6);
  ren->GetActiveCamera()->Azimuth(10);
  renWin->Render();
  EXPECT_EQ(mapper->GetAccumulatedSamples(), 2);
}

// Shade on in single scattering: Phong with gradient normals and the property's
// coefficients, and no "Shade" warning. Field f = z, light straight down onto the slab
// from the eye's side (normal and half vector along the light): with Ka = 0, Kd = 0.6,
// Ks = 0.3, L = (omega Kd E + Ks E) (1 - e^-tau), float rounding only (1e-5 relative).
TEST(ScatteringVtk, ShadeOnIsPhongInSingleScattering)
{
  const double alpha = 0.5, intensity = 2.0;
  const std::array<double, 3> albedo{ 0.2, 0.6, 1.0 };
  auto img = MakeImage(SlabDims, SlabSpacing, Zero, [](double, double, double z) { return z; });
  auto p = MakeProperty({ { 0, alpha }, { 2, alpha } }, { { 0, albedo }, { 2, albedo } }, 1.0);
  p->ShadeOn();
  p->SetAmbient(0.0);
  p->SetDiffuse(0.6);
  p->SetSpecular(0.3);
  p->SetSpecularPower(20);
  auto rc = SlabCaster(img, p);
  rc->SetOpticalModelToSingleScattering();
  auto light = vtkSmartPointer<vtkLight>::New();
  light->SetPositional(false);
  light->SetPosition(1, 1, 10);
  light->SetFocalPoint(1, 1, 0);
  light->SetIntensity(intensity);
  rc->AddLight(light);
  MessageLog log(rc);
  const Output o = Execute(rc);
  EXPECT_EQ(log.Count("Shade"), 0u) << log.All();
  const double tau = -2.0 * std::log1p(-alpha);
  for (int c = 0; c < 3; ++c)
  {
    const double expected = (albedo[c] * 0.6 + 0.3) * intensity * -std::expm1(-tau);
    EXPECT_NEAR(o.Rgba[4 * 12 + c], expected, 1e-5 * expected) << c;
  }
}
