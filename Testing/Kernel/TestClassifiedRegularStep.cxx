// Pre-classified (RGBA) voxels on the regular-step path (RenderSettings::RegularStepTable,
// src/Media.h ClassifiedMedium): the optical depth from OpacityDepth instead of log1p, the
// opacity from Attenuation instead of exp and expm1, against the exact path.
#include "KernelScenes.h"
#include "src/Media.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace vo_test;

namespace
{
/// OpacityDepth's stated accuracy relative to -log1p(-alpha) (Media.h): 16 times 2^-52.
constexpr double DepthRelativeError = 16 * 2 * DoubleEps;

/// A random classified volume: empty, faint, dense and fully opaque voxels, random colours.
vo::ClassifiedVolume RandomClassified(std::mt19937_64& rng, const vo::Vec3& size)
{
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return MakeClassified(9, 8, 7, size, [&](int, int, int) {
    const double d = u(rng);
    const float alpha = static_cast<float>(d < 0.2 ? 0.0 : d < 0.4 ? 1e-6 * u(rng) : d < 0.9 ? 0.5 * u(rng)
        : d < 0.97 ? 0.999 : 1.0);
    return std::array<float, 4>{ static_cast<float>(u(rng)), static_cast<float>(u(rng)),
      static_cast<float>(u(rng)), alpha };
  });
}
} // namespace

// OpacityDepth against log1p over floats spread over [0, 1): uniformly, log-uniformly down
// to 2^-40, and near 1 (1 - alpha log-uniform down to 2^-24), plus the ends.
TEST(ClassifiedRegularStep, OpacityDepthMatchesLog1p)
{
  const vo::detail::OpacityDepth& depth = vo::detail::OpacityDepth::Instance();
  EXPECT_EQ(depth(0.0), 0.0);
  EXPECT_EQ(depth(1.0), std::numeric_limits<double>::infinity());
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 300000; ++k)
  {
    const int mode = k % 3;
    const float alpha = static_cast<float>(mode == 0 ? u(rng)
        : mode == 1                                  ? std::pow(2.0, -40 * u(rng))
                                                     : 1 - std::pow(2.0, -24 * u(rng)));
    if (!(alpha < 1.f))
    {
      continue;
    }
    const double want = -std::log1p(-static_cast<double>(alpha));
    // log1p itself is within an ulp: the stated bound plus that.
    ASSERT_NEAR(depth(alpha), want, (DepthRelativeError + 2 * DoubleEps) * want) << alpha;
  }
}

// Piece by piece, the regular-step medium against the exact one at random points and
// lengths. Derivation: the depth x = r d moves by x (DepthRelativeError + a rounding), so
// the transmittance e^-x by that relative, the opacity 1 - e^-x by at most the same
// relative (x e^-x / (1 - e^-x) <= 1); the series, exp and expm1 each add a few roundings
// (8 DoubleEps in all). The radiance, colour times opacity / alpha in double, is within
// the same relative before it is rounded to float: the two floats are at most one float
// ulp apart (2 FloatEps relative).
TEST(ClassifiedRegularStep, PiecesAgreeWithTheExactPath)
{
  std::mt19937_64 rng(22);
  const vo::Vec3 size{ 1, 1, 1 };
  const vo::ClassifiedVolume volume = RandomClassified(rng, size);
  const double unit = 0.3, maxColour = vo::MaxUnweightedColour(volume);
  using Medium = vo::detail::ClassifiedMedium<vo::OpticalModel::EmissionAbsorption, vo::Interpolation::Trilinear>;
  const Medium exact(volume, unit, maxColour, false), regular(volume, unit, maxColour, true);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int dense = 0, thin = 0;
  for (int k = 0; k < 20000; ++k)
  {
    const float p[3] = { static_cast<float>(8 * u(rng)), static_cast<float>(7 * u(rng)), static_cast<float>(6 * u(rng)) };
    const double length = std::pow(10.0, -3 + 3 * u(rng));
    const vo::SegmentOptics a = exact.Piece(p, length), b = regular.Piece(p, length);
    const double x = a.Transmittance > 0 ? -std::log(a.Transmittance) : 0.0;
    const double rel = (DepthRelativeError + 2 * DoubleEps) * x + 8 * DoubleEps;
    EXPECT_NEAR(b.Transmittance, a.Transmittance, rel * a.Transmittance);
    EXPECT_NEAR(b.Opacity, a.Opacity, rel * a.Opacity);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(b.Radiance[c], a.Radiance[c], 2 * FloatEps * a.Radiance[c]);
    }
    dense += a.Opacity > 0.5; // the exp() branch of Attenuation
    thin += a.Opacity > 0 && a.Opacity < 0.1; // the series branch of Attenuation
  }
  EXPECT_GT(dense, 500) << thin; // coverage: dense pieces
  EXPECT_GT(thin, 1000);  // and faint ones
}

// Whole images, emission + absorption and absorption only, midpoint and Riemann: the
// regular-step path against the exact path. Per pixel, the n pieces' transmittance
// products move by the sum of their relative errors, (DepthRelativeError + 2 DoubleEps)
// tau + 8 n DoubleEps (tau the pixel's optical depth; 745 where it is opaque, since
// factors past double's e^-745 change nothing), and each piece's float radiance by one
// float ulp (2 FloatEps); the pixel's float outputs add one rounding each.
TEST(ClassifiedRegularStep, ImagesAgreeWithTheExactPath)
{
  std::mt19937_64 rng(23);
  const vo::Vec3 size{ 1, 1, 1 };
  const vo::ClassifiedVolume volume = RandomClassified(rng, size);
  const vo::Scene scene = ClassifiedScene(volume, 0.2,
    vo::PixelRays::LookAt({ 0.6, 0.45, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, 24, 24));
  for (auto model : { vo::OpticalModel::EmissionAbsorption, vo::OpticalModel::AbsorptionOnly })
  {
    for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Riemann })
    {
      for (double step : { 0.013, 0.07 })
      {
        vo::RenderSettings s;
        s.Model = model;
        s.Rule = rule;
        s.SampleDistance = step;
        s.EarlyTerminationError = 0; // no termination decision to differ
        const vo::Image exact = RenderImage(scene, s);
        s.RegularStepTable = true;
        const vo::Image regular = RenderImage(scene, s);
        const double pieces = std::sqrt(3.0) / step + 2; // the longest chord of the unit cube
        for (std::size_t px = 0; px < exact.Transmittance.size(); ++px)
        {
          const double t = exact.Transmittance[px];
          const double tau = t > 0 ? -std::log(t) : 745.0;
          const double rel = (DepthRelativeError + 2 * DoubleEps) * tau + 8 * pieces * DoubleEps;
          EXPECT_NEAR(regular.Transmittance[px], t, (rel + 2 * FloatEps) * t + 1e-37);
          for (int c = 0; c < 3; ++c)
          {
            const double l = exact.Radiance[4 * px + c];
            EXPECT_NEAR(regular.Radiance[4 * px + c], l, (rel + 4 * FloatEps) * l);
          }
        }
      }
    }
  }
}
