// The three basic optical models against their closed forms (numerics.md), with every
// tolerance derived from the arithmetic the kernel does:
// - extinction is stored per TF entry as float: sigma has relative error <= 2^-24, so an
//   optical depth tau = sigma D has relative error <= 2^-24 and T = e^-tau has relative
//   error <= tau 2^-24;
// - per-segment radiances are stored as float (relative error <= 2^-24 each, all of
//   one sign for a homogeneous medium, so the sum keeps relative error <= 2^-24);
// - the ray accumulates in double: N segments add <= N 2^-53 relative;
// - the output is rounded to float: one more 2^-24 relative.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>

using namespace vo_test;

namespace
{
vo::RenderSettings Settings(vo::OpticalModel m, double step)
{
  vo::RenderSettings s;
  s.Model = m;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0.0; // closed forms are for the whole ray
  return s;
}

/// |got - want| within `rel` of want, or within the float subnormal spacing when the
/// value itself is below the normal float range (the output is a float).
void ExpectClose(double got, double want, double rel, const char* what)
{
  const double tol = std::max(rel * std::fabs(want), static_cast<double>(FLT_TRUE_MIN));
  EXPECT_NEAR(got, want, tol) << what << ": relative tolerance " << rel;
}

double Alpha(double tauPerUnit) { return -std::expm1(-tauPerUnit); }
}

// Absorption only: T = exp(-sigma D), over eight decades of optical depth and beyond
// the float and double underflow limits (tau = 100 is subnormal in float, 800 is 0 in
// double).
TEST(ClosedForms, BeerLambert)
{
  // VTK's opacity alpha holds at most ~36 optical depths per unit distance in double
  // (1 - e^-37 rounds to 1), so large tau is reached with a short unit distance.
  const double depth = 2.0, unit = depth / 400, step = 0.05;
  for (double tau : { 1e-8, 1e-3, 1.0, 10.0, 100.0, 800.0 })
  {
    const double alpha = Alpha(tau / depth * unit);
    auto scene = HomogeneousSlab(depth, alpha, { 1, 1, 1 }, unit);
    const vo::Image img = RenderImage(scene->View, Settings(vo::OpticalModel::AbsorptionOnly, step));
    const double n = depth / step + 2;
    // The stored sigma comes from alpha through log1p in double and one float rounding.
    const double rel = (tau + 2) * FloatEps + n * DoubleEps;
    ExpectClose(img.Transmittance[0], std::exp(-tau), rel, "transmittance");
    EXPECT_FLOAT_EQ(img.Radiance[0], 0.f);
    EXPECT_NEAR(img.Radiance[3], -std::expm1(-tau), rel + FloatEps);
    EXPECT_TRUE(std::isfinite(img.Transmittance[0]));
  }
}

// Emission only: L = integral of g with g = c alpha / u; for a constant medium, c alpha D / u.
TEST(ClosedForms, EmissionOnlyConstant)
{
  for (double alpha : { 1e-7, 0.01, 0.5, 1.0 })
  {
    const double depth = 3.0, unit = 0.7;
    auto scene = HomogeneousSlab(depth, alpha, { 0.2, 0.5, 1.0 }, unit);
    for (double step : { 0.01, 0.3, 1.0, 7.0 })
    {
      const vo::Image img = RenderImage(scene->View, Settings(vo::OpticalModel::EmissionOnly, step));
      const double rel = 3 * FloatEps + (depth / step + 2) * DoubleEps;
      const double c[3] = { 0.2, 0.5, 1.0 };
      for (int k = 0; k < 3; ++k)
      {
        ExpectClose(img.Radiance[k], c[k] * alpha * depth / unit, rel, "emission");
      }
      EXPECT_EQ(img.Transmittance[0], 1.f);
      EXPECT_EQ(img.Radiance[3], 0.f);
    }
  }
}

// Emission only is integrated by the midpoint rule per segment, which is exact for a
// glow linear along the ray: a linear field through a linear opacity TF.
TEST(ClosedForms, EmissionOnlyLinearRampIsExact)
{
  const double depth = 2.0, unit = 1.0;
  const vo::Vec3 size{ 1, 1, depth };
  // f = z / depth in [0, 1]; opacity TF alpha(f) = 0.1 + 0.8 f; colour 1.
  std::vector<double> alpha, rgb;
  const int n = 257;
  for (int i = 0; i < n; ++i)
  {
    alpha.push_back(0.1 + 0.8 * i / (n - 1.0));
    rgb.insert(rgb.end(), { 1.0, 1.0, 1.0 });
  }
  OwnedScene scene(MakeVolume(2, 2, 5, size, [&](double, double, double z) { return static_cast<float>(z / depth); }),
    vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit), TopDownCamera(size, 1, 1));
  // integral over z in [0, D] of (0.1 + 0.8 z / D) / u dz = D (0.1 + 0.4) / u
  const double want = depth * 0.5 / unit;
  for (double step : { 0.013, 0.1, 0.37, 1.0, 3.0 })
  {
    const vo::Image img = RenderImage(scene.View, Settings(vo::OpticalModel::EmissionOnly, step));
    // The field and the table are float-exact up to their own rounding (a few 2^-24).
    ExpectClose(img.Radiance[0], want, 8 * FloatEps + (depth / step + 2) * DoubleEps, "ramp");
  }
}

// Constant emission + absorption: L = c (1 - e^-x) = c x phi(x), x = sigma D, down to
// sigma -> 0 where the naive eps (1 - e^-x) / sigma form breaks.
TEST(ClosedForms, ConstantEmissionAbsorption)
{
  const double depth = 1.5, unit = 1.0, step = 0.1;
  const double colour[3] = { 0.9, 0.4, 0.1 };
  for (double sigma : { 0.0, 1e-12, 1e-6, 1e-3, 1.0, 10.0 })
  {
    auto scene = HomogeneousSlab(depth, Alpha(sigma * unit), { 0.9, 0.4, 0.1 }, unit);
    const vo::Image img = RenderImage(scene->View, Settings(vo::OpticalModel::EmissionAbsorption, step));
    const double x = sigma * depth;
    const double rel = (x + 4) * FloatEps + (depth / step + 2) * DoubleEps;
    for (int k = 0; k < 3; ++k)
    {
      const double want = colour[k] * -std::expm1(-x);
      ExpectClose(img.Radiance[k], want, rel, "emission-absorption");
      if (sigma == 0.0)
      {
        EXPECT_EQ(img.Radiance[k], 0.f);
      }
    }
    ExpectClose(img.Transmittance[0], std::exp(-x), rel, "transmittance");
  }
}

// VTK's opacity means "accumulated over the unit distance u": a slab of thickness D has
// T = (1 - alpha)^(D/u) whatever the step, including partial first and last steps.
TEST(ClosedForms, OpacityCorrectionInvariance)
{
  const double unit = 0.8, depth = 2.5 * unit;
  for (double alpha : { 1e-6, 1e-4, 0.5, 1 - 1e-6, 1.0 })
  {
    auto scene = HomogeneousSlab(depth, alpha, { 1, 1, 1 }, unit);
    const double wantT = alpha >= 1.0 ? 0.0 : std::exp(depth / unit * std::log1p(-alpha));
    const double tau = alpha >= 1.0 ? 0.0 : -depth / unit * std::log1p(-alpha);
    for (double stepInUnits : { 1.0 / 64, 1.0 / 16, 1.0 / 3, 0.5, 1.0, 2.0, 4.0 })
    {
      const double step = stepInUnits * unit;
      const double rel = (tau + 4) * FloatEps + (depth / step + 2) * DoubleEps;
      const vo::Image ea = RenderImage(scene->View, Settings(vo::OpticalModel::EmissionAbsorption, step));
      ExpectClose(ea.Transmittance[0], wantT, rel, "E+A transmittance");
      ExpectClose(ea.Radiance[0], 1.0 - wantT, rel, "E+A radiance");
      const vo::Image ao = RenderImage(scene->View, Settings(vo::OpticalModel::AbsorptionOnly, step));
      ExpectClose(ao.Transmittance[0], wantT, rel, "absorption transmittance");
    }
  }
}

// A million tiny steps: the double product does not drift (a float one would by percent).
TEST(ClosedForms, ManyTinyStepsDoNotDrift)
{
  const double depth = 1.0, unit = 1.0, tau = 2.0, step = 1e-6;
  auto scene = HomogeneousSlab(depth, Alpha(tau * unit / depth), { 1, 1, 1 }, unit);
  vo::RenderStats stats;
  const vo::Image img = RenderImage(scene->View, Settings(vo::OpticalModel::EmissionAbsorption, step),
    vo::SerialFor, &stats);
  EXPECT_GE(stats.Segments, 1000000);
  const double rel = (tau + 4) * FloatEps + (depth / step + 2) * DoubleEps;
  ExpectClose(img.Transmittance[0], std::exp(-tau), rel, "transmittance");
  ExpectClose(img.Radiance[0], -std::expm1(-tau), rel, "radiance");
}
