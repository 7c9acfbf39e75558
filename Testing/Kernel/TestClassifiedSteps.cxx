// Pre-classified (RGBA) voxels on the regular-step path (RenderSettings::RegularStepTable,
// src/ClassifiedOptics.h): the float opacity correction against the double formula
// within its derived bound, the AVX2 packet loop bit for bit the ray-by-ray loop, and the
// image within a derived tolerance of the exact (double) path.
#include "KernelScenes.h"
#include "src/Media.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>

using namespace vo_test;

namespace
{
float FromBits(std::uint32_t b)
{
  float x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

/// The float opacities in [0, 1] the bound tests take: every float in [dense, 1] (dense =
/// 1/4: where 1 - alpha is exact, and the first binade below, where it rounds; 1/2: the
/// exact part), every stride-th bit pattern below (subnormals included), and 0.
/// VOLUMEOPTICS_TEST_EXHAUSTIVE=1 takes every float in [0, 1] (about 10^9: minutes).
template <class Body>
void ForOpacities(float dense, std::uint32_t stride, Body&& body)
{
  const char* all = std::getenv("VOLUMEOPTICS_TEST_EXHAUSTIVE");
  if (all && std::strcmp(all, "1") == 0)
  {
    stride = 1;
  }
  std::uint32_t from, one = 0x3f800000u;
  std::memcpy(&from, &dense, sizeof from);
  for (std::uint32_t b = 0; b < from; b += stride)
  {
    body(FromBits(b));
  }
  for (std::uint32_t b = from; b <= one; ++b)
  {
    body(FromBits(b));
  }
}

/// The exact optics a step of r unit distances takes from opacity alpha (clamped to
/// [0, 1]), in double, written independently of the kernel: T = (1 - alpha)^r by pow, the
/// opacity 1 - T by expm1 (no cancellation), the colour weight (1 - T)/alpha (r at 0).
struct ExactStep
{
  double T, Opacity, Weight;
};
ExactStep Exact(double alpha, double r)
{
  const double a = std::min(std::max(alpha, 0.0), 1.0);
  ExactStep e;
  e.T = std::pow(1.0 - a, r);
  e.Opacity = a < 1.0 ? -std::expm1(r * std::log1p(-a)) : 1.0;
  e.Weight = a > 0.0 ? e.Opacity / a : r;
  return e;
}
} // namespace

// LogOneMinus against log1p: within its derived relative bound (ClassifiedOptics.h) over
// [1/4, 1) exhaustively and every 61st float below (log1p itself is within an ulp of
// double, far below the bound's 2^-24 scale).
TEST(ClassifiedSteps, LogOneMinusWithinItsBound)
{
  double worst = 0;
  std::int64_t checked = 0;
  ForOpacities(0.25f, 61, [&](float a) {
    if (!(a < 1.f))
    {
      return;
    }
    float got;
    vo::detail::LogOneMinus(a, got);
    const double want = std::log1p(-static_cast<double>(a));
    const double err = std::fabs(got - want);
    ASSERT_LE(err, vo::detail::LogOneMinusError * std::fabs(want)) << a;
    if (want != 0)
    {
      worst = std::max(worst, err / std::fabs(want));
    }
    ++checked;
  });
  EXPECT_GT(checked, 8000000);
  RecordProperty("WorstRelativeErrorIn2ToMinus24", std::to_string(worst / FloatEps));
  // The small-alpha digits survive: ln(1 - a) = -a to 2^-26 relative for a < 2^-25.
  for (float a : { 1e-30f, 1e-12f, 2.9e-8f, std::numeric_limits<float>::denorm_min() })
  {
    float got;
    vo::detail::LogOneMinus(a, got);
    EXPECT_EQ(got, -a);
  }
}

// ClassifiedStepOptics against the double formula for r from tiny to huge: transmittance
// within ClassifiedStepTransmittanceError (+ ExpNegative's 1.65e-38 floor), radiance within
// C (|dT| + 3 2^-24 (1 - T)), and for optical depths below 1/8 within 26 2^-24 of itself
// (ClassifiedOptics.h), for colours C of 0.3, 1 and 2.5; every float in [3/4, 1] (1 - alpha
// down to 2^-24) and every 1021st below (five r values, each about 3 10^6 opacities).
TEST(ClassifiedSteps, OpticsWithinTheirBound)
{
  const float colours[3] = { 0.3f, 1.f, 2.5f };
  for (float r : { 1e-6f, 0.26f, 1.7f, 40.f, 1e6f })
  {
    double worstT = 0;
    ForOpacities(0.75f, 1021, [&](float a) {
      float in[3], t, out[3];
      for (int c = 0; c < 3; ++c)
      {
        in[c] = a * colours[c];
      }
      vo::detail::ClassifiedStepOptics(a, in, r, t, out);
      const ExactStep e = Exact(a, r);
      const double depth = -r * std::log1p(-std::min(static_cast<double>(a), 1.0));
      const double dT = std::fabs(t - e.T);
      ASSERT_LE(dT, vo::detail::ClassifiedStepTransmittanceError + 1.65e-38) << a << " r " << r;
      worstT = std::max(worstT, dT);
      for (int c = 0; c < 3; ++c)
      {
        const double want = in[c] * e.Weight, colour = a > 0 ? in[c] / static_cast<double>(a) : 0.0;
        ASSERT_LE(std::fabs(out[c] - want),
          colour * (vo::detail::ClassifiedStepTransmittanceError + 3 * FloatEps * e.Opacity) + 1e-38)
          << a << " r " << r << " channel " << c;
        if (depth < 0.124) // the series branch (the float depth is within 2^-20 of it)
        {
          ASSERT_LE(std::fabs(out[c] - want), vo::detail::ClassifiedStepFaintRadianceError * want + 1e-38)
            << a << " r " << r << " channel " << c;
        }
      }
    });
    RecordProperty("WorstTransmittanceErrorIn2ToMinus24AtR" + std::to_string(r), std::to_string(worstT / FloatEps));
  }
}

// The ends: interpolation can leave alpha slightly outside [0, 1] (clamped, as the exact
// path clamps), alpha = 1 is opaque for any r (T exactly 0, the full colour), alpha -> 0
// weights the colour by r, NaN is empty space.
TEST(ClassifiedSteps, OpticsAtTheEnds)
{
  for (float r : { 1e-6f, 0.5f, 3.f, 1e6f })
  {
    float t, out[3];
    const float opaque[3] = { 0.25f, 0.5f, 1.f };
    for (float a : { 1.f, 1.0000001f, 1.5f })
    {
      vo::detail::ClassifiedStepOptics(a, opaque, r, t, out);
      EXPECT_EQ(t, 0.f);
      for (int c = 0; c < 3; ++c)
      {
        EXPECT_EQ(out[c], opaque[c]); // (alpha C)(1 - 0)/1
      }
    }
    const float faint[3] = { 1e-30f, 0.f, -1e-30f }; // alpha C of alpha = 1e-30, C = 1, 0, -1
    vo::detail::ClassifiedStepOptics(1e-30f, faint, r, t, out);
    EXPECT_EQ(t, 1.f);
    // the weight is r: (1 - T)/alpha -> r (ClassifiedStepFaintRadianceError)
    EXPECT_NEAR(out[0], 1e-30 * r, vo::detail::ClassifiedStepFaintRadianceError * 1e-30 * r);
    EXPECT_EQ(out[1], 0.f);
    EXPECT_EQ(out[2], 0.f); // negative colour taken as 0
    const float below[3] = { 0.f, 0.f, 0.f };
    for (float a : { 0.f, -0.f, -1e-7f })
    {
      vo::detail::ClassifiedStepOptics(a, below, r, t, out);
      EXPECT_EQ(t, 1.f);
      EXPECT_EQ(out[0], 0.f);
    }
    const float nan = std::numeric_limits<float>::quiet_NaN();
    // The largest r (ClassifiedMedium saturates step / unit there): empty stays empty.
    vo::detail::ClassifiedStepOptics(0.f, below, std::numeric_limits<float>::max(), t, out);
    EXPECT_EQ(t, 1.f);
    EXPECT_EQ(out[0], 0.f);
    const float nans[3] = { nan, nan, nan };
    vo::detail::ClassifiedStepOptics(nan, nans, r, t, out);
    EXPECT_EQ(t, 1.f);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_EQ(out[c], 0.f);
    }
  }
}

namespace
{
/// A random pre-classified volume of n^3 points in [0, 1]^3: a quarter empty, faint
/// (alpha < 1e-6), moderate (< 0.5), nearly opaque (0.999) and opaque (1) voxels, a few
/// NaN voxels, random colours; the corner of points 0..10 empty, so that the first block
/// (its 9^3 points and one beyond) is empty and empty-space skipping acts.
vo::ClassifiedVolume RandomClassified(unsigned seed, int n)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto vol = MakeClassified(n, n, n, { 1, 1, 1 }, [&](int i, int j, int k) {
    const double d = u(rng);
    const bool corner = i <= 10 && j <= 10 && k <= 10;
    const float alpha = corner ? 0.f
      : static_cast<float>(d < 0.25 ? 0.0 : d < 0.4 ? 1e-6 * u(rng) : d < 0.9 ? 0.5 * u(rng) : d < 0.97 ? 0.999 : 1.0);
    return std::array<float, 4>{ static_cast<float>(u(rng)), static_cast<float>(u(rng)),
      static_cast<float>(u(rng)), alpha };
  });
  std::vector<float> values(vol.Data(), vol.Data() + 4 * static_cast<std::size_t>(n) * n * n);
  for (int k = 0; k < 3; ++k)
  {
    const std::size_t p = static_cast<std::size_t>(u(rng) * n * n * n);
    std::fill_n(values.begin() + 4 * p, 4, std::numeric_limits<float>::quiet_NaN());
  }
  return vo::ClassifiedVolume(n, n, n, std::move(values), vol.WorldToIndex());
}

/// A perspective view whose corner rays miss the box and whose others enter and leave it
/// through different faces (29 x 17: columns not a multiple of 8).
vo::PixelRays PerspectiveView(int w, int h)
{
  return vo::PixelRays::LookAt({ 0.5, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, w, h);
}
} // namespace

// The packet loop gives every pixel the bits and the piece count of the ray-by-ray loop
// (RegularStepRay with ClassifiedMedium::Step) on every setting it covers: both models,
// both rules, jitter, skipping, termination on and off.
TEST(ClassifiedSteps, PacketsSameBitsAndPiecesAsTheScalarLoop)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build (or VOLUMEOPTICS_TEST_SIMD=0)";
  }
  const vo::ClassifiedVolume vol = RandomClassified(7, 20);
  ASSERT_EQ(vol.NonFiniteCount(), 3);
  const vo::Scene scene = ClassifiedScene(vol, 0.05, PerspectiveView(29, 17));
  const double step = 0.013;
  // The packet path does run here: the medium offers its view.
  const vo::detail::ClassifiedMedium<vo::OpticalModel::EmissionAbsorption, vo::Interpolation::Trilinear> medium(
    vol, 0.05, scene.ClassifiedMaxColour, true, step);
  ASSERT_NE(medium.PacketView(), nullptr);
  int compared = 0;
  for (auto model : { vo::OpticalModel::AbsorptionOnly, vo::OpticalModel::EmissionAbsorption })
  {
    for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Riemann })
    {
      for (int variant = 0; variant < 8; ++variant)
      {
        vo::RenderSettings s;
        s.Model = model;
        s.Rule = rule;
        s.SampleDistance = step;
        s.RegularStepTable = true;
        s.Jitter = variant & 1;
        s.JitterSeed = 3;
        s.SkipEmptySpace = variant & 2;
        s.EarlyTerminationError = variant & 4 ? 1e-3 : 0.0;
        const Toggled t = RenderToggled(scene, s, &vo::RenderSettings::Simd);
        EXPECT_TRUE(t.SameBits) << "model " << static_cast<int>(model) << " rule " << static_cast<int>(rule)
                                << " variant " << variant;
        EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
        EXPECT_GT(t.SegmentsOn, 5000); // the rays do cross the volume
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 32);
  // And on more threads, rows dealt out in odd blocks.
  vo::RenderSettings s;
  s.SampleDistance = step;
  s.RegularStepTable = true;
  s.EarlyTerminationError = 1e-3;
  const vo::Image serial = RenderImage(scene, s);
  EXPECT_TRUE(SameBits(serial, RenderImage(scene, s, ThreadedFor(3, 1))));
  for (float v : serial.Radiance)
  {
    ASSERT_TRUE(std::isfinite(v)); // NaN voxels are empty space
  }
}

// Empty-space skipping changes no bit on the regular-step path either (partial pieces in
// empty blocks add nothing), with and without SIMD, trilinear and nearest (the latter ray
// by ray only).
TEST(ClassifiedSteps, SkippingIsExact)
{
  const vo::ClassifiedVolume vol = RandomClassified(11, 20);
  const vo::Scene scene = ClassifiedScene(vol, 0.05, PerspectiveView(21, 13));
  for (auto interpolation : { vo::Interpolation::Trilinear, vo::Interpolation::Nearest })
  {
    for (bool simd : { false, true })
    {
      vo::RenderSettings s;
      s.SampleDistance = 0.011;
      s.RegularStepTable = true;
      s.Interp = interpolation;
      s.Simd = simd;
      const Toggled t = RenderToggled(scene, s, &vo::RenderSettings::SkipEmptySpace);
      EXPECT_TRUE(t.SameBits) << simd;
      EXPECT_LT(t.SegmentsOn, t.SegmentsOff);
    }
  }
}

// The regular-step image against the exact (double) path's, without termination (its
// float test may stop a step apart), on a ramp: alpha linear in x from 0.05 to 0.6,
// constant colour C = (0.9, 0.5, 0.2). Per step (ClassifiedOptics.h): |dT| <= 8.9 2^-24
// from the optics, plus the position: full steps sit at p0 + j dp in float, off from the
// exact path's once-rounded o + t d by at most (|p| + |p0| + 3 |j dp| + |p|) 2^-24 per
// axis, <= 112 2^-24 here (|p| <= 11 index units, |j dp| <= 127 steps of 0.16), which
// moves alpha by its slope 0.55/11 per index unit times that, 5.6 2^-24, and T by
// r (1 - alpha)^(r - 1) <= 0.26 0.4^-0.74 = 0.52 times that; float compositing adds
// 3 2^-24 (StepCompositor). The radiance term is C times the T term plus 3 2^-24 (the
// correction's roundings) plus 3 2^-24 compositing, C <= 0.9. Over a ray the terms add
// (factors and colours in [0, 1]): at most n of them, n the ray's pieces (<= the box
// diagonal over the step, plus the two partial pieces). With a clipping plane through the
// box (the ray-by-ray loop: packets take no clipping) the same bound holds.
TEST(ClassifiedSteps, RegularStepImageWithinBoundOfTheExactPath)
{
  const int n = 12;
  const auto vol = MakeClassified(n, n, n, { 1, 1, 1 }, [&](int i, int, int) {
    return std::array<float, 4>{ 0.9f, 0.5f, 0.2f, static_cast<float>(0.05 + 0.55 * i / (n - 1.0)) };
  });
  const double unit = 0.05, step = 0.013;
  const vo::Scene scene = ClassifiedScene(vol, unit, PerspectiveView(29, 17));
  const double positionT = 0.52 * 5.6; // 2^-24
  const double termT = 8.9 + positionT + 3;
  const double termL = 0.9 * (8.9 + positionT) + 3 + 3;
  const double pieces = std::ceil(std::sqrt(3.0) / step) + 2;
  std::int64_t unclippedSegments = 0;
  for (int variant = 0; variant < 3; ++variant)
  {
    const bool simd = variant == 1;
    vo::Scene clipped = scene;
    if (variant == 2)
    {
      clipped.Clip.Planes.push_back({ { 0.4, 0.5, 0.5 }, { 1, 0.3, -0.2 } });
    }
    vo::RenderSettings s;
    s.SampleDistance = step;
    s.EarlyTerminationError = 0.0;
    s.Simd = simd;
    vo::RenderStats exactStats, fastStats;
    const vo::Image exact = RenderImage(clipped, s, vo::SerialFor, &exactStats);
    s.RegularStepTable = true;
    const vo::Image fast = RenderImage(clipped, s, vo::SerialFor, &fastStats);
    EXPECT_EQ(exactStats.Segments, fastStats.Segments); // no empty blocks here
    if (variant == 0)
    {
      unclippedSegments = fastStats.Segments;
    }
    else if (variant == 2)
    {
      EXPECT_LT(fastStats.Segments, unclippedSegments * 0.9); // the plane does cut
    }
    double worstL = 0, worstT = 0;
    for (std::size_t p = 0; p < exact.Transmittance.size(); ++p)
    {
      worstT = std::max(worstT, std::fabs(static_cast<double>(exact.Transmittance[p]) - fast.Transmittance[p]));
      for (int c = 0; c < 3; ++c)
      {
        worstL = std::max(worstL, std::fabs(static_cast<double>(exact.Radiance[4 * p + c]) - fast.Radiance[4 * p + c]));
      }
    }
    EXPECT_LE(worstT, pieces * termT * FloatEps + FloatEps); // + the pixel's own rounding
    EXPECT_LE(worstL, pieces * termL * FloatEps + FloatEps);
    EXPECT_GT(worstT + worstL, 0.0); // the setting does act
    RecordProperty("WorstIn2ToMinus24Variant" + std::to_string(variant), std::to_string(std::max(worstT, worstL) / FloatEps));
  }
}
