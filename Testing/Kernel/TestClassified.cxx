// Levoy's pre-classified voxels (classify, then interpolate opacity-weighted colours).
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_test;

namespace
{
vo::RenderSettings Exact(vo::OpticalModel m, double step)
{
  vo::RenderSettings s;
  s.Model = m;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0;
  return s;
}
}

// A homogeneous pre-classified slab gives the same closed forms as the transfer-function
// path: T = (1 - alpha)^(D/u), L = C (1 - T) (E+A), C alpha D / u (emission only).
// Tolerance: alpha and alpha C are stored in float (2^-24 relative each), which moves
// tau = -(D/u) ln(1 - alpha) by tau 2^-24 alpha / ((1 - alpha) |ln(1 - alpha)|) <= a few
// 2^-24 for these alphas; plus double accumulation and one float output rounding.
TEST(Classified, HomogeneousSlabClosedForms)
{
  const double depth = 2.0, unit = 0.8;
  const vo::Vec3 size{ 1, 1, depth };
  for (float alpha : { 1e-6f, 0.01f, 0.5f, 0.99f, 1.0f })
  {
    const auto vol = MakeClassified(2, 2, 3, size, [&](int, int, int) { return std::array<float, 4>{ 0.3f, 0.6f, 0.9f, alpha }; });
    const vo::Scene scene = ClassifiedScene(vol, unit, TopDownCamera(size, 1, 1));
    const double a = alpha; // as stored
    const double wantT = a >= 1 ? 0.0 : std::exp(depth / unit * std::log1p(-a));
    const double tau = a >= 1 ? 0.0 : -depth / unit * std::log1p(-a);
    for (double step : { 0.01, 0.3, 1.1 })
    {
      const double rel = (tau + 8) * FloatEps + (depth / step + 2) * DoubleEps;
      const vo::Image ea = RenderImage(scene, Exact(vo::OpticalModel::EmissionAbsorption, step));
      EXPECT_NEAR(ea.Transmittance[0], wantT, rel * wantT + 1e-30) << alpha << " " << step;
      EXPECT_NEAR(ea.Radiance[1], 0.6 * (1 - wantT), rel * 0.6) << alpha << " " << step;
      const vo::Image eo = RenderImage(scene, Exact(vo::OpticalModel::EmissionOnly, step));
      EXPECT_NEAR(eo.Radiance[2], 0.9 * a * depth / unit, rel * 0.9 * a * depth / unit);
      const vo::Image ao = RenderImage(scene, Exact(vo::OpticalModel::AbsorptionOnly, step));
      EXPECT_NEAR(ao.Transmittance[0], wantT, rel * wantT + 1e-30);
      EXPECT_EQ(ao.Radiance[0], 0.f);
    }
  }
}

// Levoy's erratum: between an opaque red voxel and a transparent green one the medium is
// half as dense and still pure red; interpolating unweighted colours would give yellow.
TEST(Classified, InterpolatesOpacityWeightedColours)
{
  const double depth = 1.0, unit = 1.0;
  const vo::Vec3 size{ 1, 1, depth };
  // x = 0: red, alpha 0.8; x = 1: green, alpha 0. The top-down ray runs at x = 0.5.
  const auto vol = MakeClassified(2, 2, 2, size, [](int i, int, int) {
    return i == 0 ? std::array<float, 4>{ 1, 0, 0, 0.8f } : std::array<float, 4>{ 0, 1, 0, 0.0f };
  });
  const vo::Scene scene = ClassifiedScene(vol, unit, TopDownCamera(size, 1, 1));
  const vo::Image img = RenderImage(scene, Exact(vo::OpticalModel::EmissionAbsorption, 0.1));
  const double t = std::pow(1 - 0.4, depth / unit); // interpolated alpha 0.4
  EXPECT_NEAR(img.Transmittance[0], t, 1e-6);
  EXPECT_NEAR(img.Radiance[0], 1 - t, 1e-6);
  EXPECT_EQ(img.Radiance[1], 0.f) << "no green: it has no opacity to carry it";
}

// Pre- and post-classification agree wherever classification commutes with
// interpolation: a constant medium.
TEST(Classified, AgreesWithTransferFunctionPathOnAConstantMedium)
{
  const double depth = 1.7, unit = 0.5, alpha = 0.3;
  const vo::Vec3 size{ 1, 1, depth };
  auto post = HomogeneousSlab(depth, alpha, { 0.2, 0.4, 0.8 }, unit);
  const auto vol = MakeClassified(2, 2, 4, size, [&](int, int, int) { return std::array<float, 4>{ 0.2f, 0.4f, 0.8f, static_cast<float>(alpha) }; });
  const vo::Scene pre = ClassifiedScene(vol, unit, TopDownCamera(size, 1, 1));
  const auto s = Exact(vo::OpticalModel::EmissionAbsorption, 0.07);
  const vo::Image a = RenderImage(post->View, s), b = RenderImage(pre, s);
  for (int c = 0; c < 4; ++c)
  {
    // Both are within (tau + 8) 2^-24 of the closed form, tau = 1.2 here.
    EXPECT_NEAR(a.Radiance[c], b.Radiance[c], 20 * FloatEps);
  }
}

TEST(Classified, NaNVoxelsAreEmptyAndSkippingIsExact)
{
  const vo::Vec3 size{ 1, 1, 1 };
  const int n = 33;
  auto vol = MakeClassified(n, n, n, size, [&](int i, int j, int k) {
    const float r = std::hypot(i - 16.f, j - 16.f, k - 16.f) / 16.f;
    const float a = r < 0.5f ? 0.2f : 0.f;
    return std::array<float, 4>{ r, 1 - r, 0.5f, a };
  });
  std::vector<float> values(vol.Data(), vol.Data() + 4 * n * n * n);
  values[4 * (16 + n * (16 + n * 16)) + 3] = std::nanf("");
  const vo::ClassifiedVolume withNaN(n, n, n, values, vol.WorldToIndex());
  EXPECT_EQ(withNaN.NonFiniteCount(), 1);
  auto rays = vo::PixelRays::LookAt({ 0.5, 0.6, 3 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 25, false, 1, 1, 5, 40, 30);
  const vo::Scene scene = ClassifiedScene(withNaN, 0.1, rays);
  for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
  {
    auto s = Exact(vo::OpticalModel::EmissionAbsorption, 0.01);
    s.Order = order;
    const Toggled t = RenderToggled(scene, s, &vo::RenderSettings::SkipEmptySpace);
    EXPECT_TRUE(t.SameBits);
    EXPECT_LT(t.SegmentsOn, t.SegmentsOff);
    const vo::Image b = RenderImage(scene, s);
    for (float v : b.Radiance)
    {
      ASSERT_TRUE(std::isfinite(v));
    }
  }
}

// A point with colour but no opacity is vacuum for every rule and for empty-space
// skipping (found by RandomScenes, seed 1322: one-sample rules emitted its colour, the
// trapezoid rule and skipping did not, so skipping changed the image). The image must be
// bit for bit that of the same volume with the colour removed: transparent.
TEST(Classified, ColourWithoutOpacityIsVacuumForEveryRule)
{
  const vo::Vec3 size{ 1, 1, 1 };
  auto colourOnly = MakeClassified(2, 2, 2, size, [](int i, int j, int k) {
    return std::array<float, 4>{ (i == 1 && j == 1 && k == 0) ? 0.5f : 0.f, 0, 0, 0 };
  });
  EXPECT_EQ(colourOnly.Point(1, 1, 0)[0], 0.f) << "stored as vacuum";
  EXPECT_EQ(colourOnly.NonFiniteCount(), 0);
  std::vector<float> raw(32, 0.f);
  raw[4 * 3] = 0.5f; // the same point, borrowed: copied to store it as vacuum
  const vo::ClassifiedVolume borrowed(2, 2, 2, raw.data(), colourOnly.WorldToIndex());
  EXPECT_FALSE(borrowed.ReadsInPlace());
  EXPECT_EQ(borrowed.Point(1, 1, 0)[0], 0.f);
  EXPECT_EQ(vo::MaxUnweightedColour(colourOnly), 0.0);

  const vo::Scene scene = ClassifiedScene(colourOnly, 1.0, TopDownCamera(size, 3, 3));
  for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid,
         vo::Quadrature::Analytic })
  {
    auto s = Exact(vo::OpticalModel::EmissionAbsorption, 0.1);
    s.Rule = rule;
    s.SkipEmptySpace = false;
    const vo::Image img = RenderImage(scene, s);
    for (std::size_t p = 0; p < img.Transmittance.size(); ++p)
    {
      EXPECT_EQ(img.Transmittance[p], 1.f);
      for (int c = 0; c < 4; ++c)
      {
        EXPECT_EQ(img.Radiance[4 * p + c], 0.f);
      }
    }
  }
}
