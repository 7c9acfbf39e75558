// Numerical robustness of the kernel (issue 8): scalar ranges from denormal to 1e38, the
// early-termination bound under adversarial transfer functions, non-finite classified
// voxels, the opacity of nearly transparent rays, and saturation instead of +inf.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <random>

using namespace vo_test;

namespace
{
vo::RenderSettings Settings(vo::OpticalModel m, double step, double error = 0.0)
{
  vo::RenderSettings s;
  s.Model = m;
  s.SampleDistance = step;
  s.EarlyTerminationError = error;
  return s;
}

/// A ramp TF of n entries: opacity rising from 0, colour varying per channel.
vo::TransferFunctionTable RampTable(double lo, double hi, int n, double unit = 0.1)
{
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    const double f = static_cast<double>(i) / (n - 1);
    alpha[i] = 0.8 * f;
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = 0.2 + 0.3 * c + 0.5 * f;
    }
  }
  return vo::TransferFunctionTable(lo, hi, alpha, rgb, unit);
}

/// The same scene with every scalar and the table range multiplied by `factor`.
std::unique_ptr<OwnedScene> ScaledScalars(
  const OwnedScene& scene, double factor, double lo, double hi, int entries)
{
  const int* d = scene.Volume.Dimensions();
  std::vector<float> values(scene.Volume.Data(), scene.Volume.Data() + d[0] * d[1] * d[2]);
  for (float& v : values)
  {
    v = static_cast<float>(v * factor);
  }
  return std::make_unique<OwnedScene>(vo::ScalarVolume(d[0], d[1], d[2], values, scene.Volume.WorldToIndex()),
    RampTable(lo * factor, hi * factor, entries), scene.View.Rays);
}

bool AllFiniteAndPhysical(const vo::Image& img)
{
  for (float v : img.Radiance)
  {
    if (!std::isfinite(v) || v < 0.f)
    {
      return false;
    }
  }
  for (float t : img.Transmittance)
  {
    if (!(t >= 0.f && t <= 1.f))
    {
      return false;
    }
  }
  return true;
}
} // namespace

// ---------------------------------------------------------------------------------------
// Item 1: table coordinates for any finite range.

// Coordinate(s) against (N-1)(s - lo)/(hi - lo) in double, clamped. Error budget of the
// four float operations (s * 2^p is exact): Origin = fl(lo 2^p) and the difference each
// round by 2^-24 of their size, Scale and the product by 2^-24 relative, so in table
// units |x - x_ref| <= 2^-24 (N-1) (|lo| + |s - lo|) / (hi - lo) + 2 2^-24 x_ref; taken as
// 4 2^-24 (N-1) (1 + |lo| / (hi - lo)).
TEST(TableCoordinates, AccurateAndFiniteForAnyFiniteRange)
{
  const double big = FLT_MAX;
  const std::vector<std::pair<double, double>> ranges = { { 0, 1e-39 }, { 0, 1e-36 },
    { -1e-39, 1e-39 }, { 1e-38, 1.5e-38 }, { -3e38, 3e38 }, { -big, big }, { 1e38, 3.4e38 },
    { -2e38, -1e38 }, { 0, 4095 }, { -1024, 3071 }, { 1e-45, 3e-45 } };
  std::mt19937 rng(5);
  for (const auto& [lo, hi] : ranges)
  {
    for (int n : { 2, 256, 1024, 4096 })
    {
      const vo::TransferFunctionTable tf = RampTable(lo, hi, n);
      std::vector<float> probes = { static_cast<float>(lo), static_cast<float>(hi), 0.f, -0.f,
        FLT_MAX, -FLT_MAX, FLT_TRUE_MIN, -FLT_TRUE_MIN, FLT_MIN, 1.f, -1.f };
      std::uniform_real_distribution<double> inside(lo, hi);
      for (int k = 0; k < 200; ++k)
      {
        probes.push_back(static_cast<float>(inside(rng)));
      }
      const double last = n - 1;
      for (float s : probes)
      {
        const float x = tf.Coordinate(s);
        ASSERT_TRUE(x >= 0.f && x <= static_cast<float>(last))
          << "range [" << lo << ", " << hi << "], n " << n << ", s " << s << ": x " << x;
        const double ref = std::clamp(last * ((static_cast<double>(s) - lo) / (hi - lo)), 0.0, last);
        const double tol = 4 * FloatEps * last * (1 + std::fabs(lo) / (hi - lo));
        EXPECT_NEAR(x, ref, tol) << "range [" << lo << ", " << hi << "], n " << n << ", s " << s;
        int i;
        float w;
        ASSERT_TRUE(vo::SplitTableCoordinate(x, n, i, w));
        ASSERT_TRUE(i >= 0 && i <= n - 2 && w >= 0.f && w <= 1.f);
      }
      EXPECT_TRUE(std::isnan(tf.Coordinate(std::nanf(""))));
    }
  }
}

// The old formula is kept bit for bit where it was safe: ordinary ranges (the CT head's
// [-1024, 3071] at the mapper's table sizes) give the same float coordinate as before.
TEST(TableCoordinates, OrdinaryRangesKeepTheFloatFormula)
{
  for (auto [lo, hi] : { std::pair<double, double>{ -1024, 3071 }, { 0, 255 }, { 0, 1 }, { -0.5, 2.5 } })
  {
    for (int n : { 256, 1024, 4096 })
    {
      const vo::TransferFunctionTable tf = RampTable(lo, hi, n);
      const float lof = static_cast<float>(lo), inv = static_cast<float>((n - 1) / (hi - lo));
      for (double s = lo - 100; s <= hi + 100; s += (hi - lo) / 997)
      {
        const float sf = static_cast<float>(s);
        float old = (sf - lof) * inv;
        old = old < 0.f ? 0.f : (old > n - 1.f ? n - 1.f : old);
        ASSERT_EQ(tf.Coordinate(sf), old) << lo << " " << hi << " " << n << " " << s;
      }
    }
  }
}

// hi == lo: a constant TF; every finite scalar reads entry 0, even +-FLT_MAX (where
// s - lo overflowed to inf and inf * 0 gave NaN, i.e. a hole in the volume).
TEST(TableCoordinates, ConstantRange)
{
  for (double lo : { 0.0, 1e-39, -3e38, 3.4e38 })
  {
    const vo::TransferFunctionTable tf = RampTable(lo, lo, 256);
    for (float s : { 0.f, FLT_MAX, -FLT_MAX, 1.f, static_cast<float>(lo) })
    {
      EXPECT_EQ(tf.Coordinate(s), 0.f) << lo << " " << s;
    }
  }
}

// Any coordinate, even far outside the table, splits into a valid entry and weight.
TEST(TableCoordinates, SplitClampsAnyCoordinate)
{
  int i = -7;
  float w = -7.f;
  for (float x : { -1e30f, -INFINITY, -1.f, 1e30f, INFINITY, 300.f })
  {
    ASSERT_TRUE(vo::SplitTableCoordinate(x, 256, i, w));
    EXPECT_TRUE(i >= 0 && i <= 254 && w >= 0.f && w <= 1.f) << x;
    EXPECT_EQ(static_cast<float>(i) + w, x < 0 ? 0.f : 255.f) << x;
  }
  EXPECT_FALSE(vo::SplitTableCoordinate(std::nanf(""), 256, i, w));
}

// The crash: an all-zero volume with one voxel of 1e-36 or 1e-39 (denormal), the
// table over the data range: (N-1)/(hi-lo) overflowed float, 0 * inf = NaN, and
// floor(NaN) became an INT_MIN index in empty-space skipping. Now the voxel is rendered,
// the same with and without skipping and SIMD, and nothing else is.
TEST(TableCoordinates, TinyDataRangeRenders)
{
  for (float tiny : { 1e-36f, 1e-39f })
  {
    std::vector<float> values(9 * 9 * 9, 0.f);
    values[4 + 9 * (4 + 9 * 4)] = tiny;
    auto grid = MakeVolume(9, 9, 9, { 1, 1, 1 }, [](double, double, double) { return 0.f; });
    OwnedScene scene(vo::ScalarVolume(9, 9, 9, values, grid.WorldToIndex()),
      RampTable(0.0, tiny, 1024), TopDownCamera({ 1, 1, 1 }, 9, 9));
    ASSERT_EQ(scene.Volume.RangeMax(), tiny);
    auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01, 1e-3);
    s.Interp = vo::Interpolation::Nearest;
    const vo::Image img = RenderImage(scene.View, s);
    ASSERT_TRUE(AllFiniteAndPhysical(img));
    // The centre pixel's ray passes through the voxel's nearest-neighbour cell (0.125
    // thick, opacity 0.8 per 0.1): T = 0.2^(0.125/0.1) up to the sample lattice.
    EXPECT_LT(img.Transmittance[4 + 9 * 4], 0.5f) << tiny;
    EXPECT_EQ(img.Transmittance[0], 1.f) << tiny;
    EXPECT_TRUE(RenderToggled(scene.View, s, &vo::RenderSettings::SkipEmptySpace).SameBits);
    EXPECT_TRUE(RenderToggled(scene.View, s, &vo::RenderSettings::Simd).SameBits);
  }
}

// Scaling every scalar and the table range by a power of two changes no float operation
// of the coordinate map but its exponents, so the image must be bit for bit the same:
// at 2^127 (range +-2.1e38, where s - lo overflowed float) with either interpolant, and at
// 2^-120 with 1024 entries (scale (N-1)/(hi - lo) beyond FLT_MAX) with nearest sampling
// (trilinear weights would round differently in the subnormal range).
TEST(TableCoordinates, ScalarAxisScaleInvariance)
{
  auto base = RandomScene(21, 24, 20, 0.05, 9);
  struct Case
  {
    double Factor, Offset, Lo, Hi;
    int Entries;
    bool Trilinear;
  };
  for (const Case& c : { Case{ std::ldexp(1.0, 127), -1.25, -1.25, 1.25, 64, true },
         Case{ std::ldexp(1.0, -120), 1.0, 1.0, 3.5, 1024, false } })
  {
    // Shift the field first (exactly representable results: base values are O(1)).
    const int* d = base->Volume.Dimensions();
    std::vector<float> shifted(base->Volume.Data(), base->Volume.Data() + d[0] * d[1] * d[2]);
    for (float& v : shifted)
    {
      v = static_cast<float>(v + c.Offset);
    }
    OwnedScene unscaled(vo::ScalarVolume(d[0], d[1], d[2], shifted, base->Volume.WorldToIndex()),
      RampTable(c.Lo, c.Hi, c.Entries), base->View.Rays);
    auto scaled = ScaledScalars(unscaled, c.Factor, c.Lo, c.Hi, c.Entries);
    for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
    {
      for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid, vo::Quadrature::Analytic })
      {
        auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01, 1e-3);
        s.Order = order;
        s.Rule = rule;
        s.Interp = c.Trilinear ? vo::Interpolation::Trilinear : vo::Interpolation::Nearest;
        const vo::Image a = RenderImage(unscaled.View, s);
        const vo::Image b = RenderImage(scaled->View, s);
        EXPECT_TRUE(SameBits(a, b)) << "factor " << c.Factor << " rule " << static_cast<int>(rule);
        double opacity = 0;
        for (float t : a.Transmittance)
        {
          opacity += 1 - t;
        }
        EXPECT_GT(opacity, 1.0) << "the scene must be visible";
      }
    }
  }
}
