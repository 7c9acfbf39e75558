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

// ---------------------------------------------------------------------------------------
// Item 5 of the brief (issue 8, item 5): the early-termination bound.

namespace
{
/// Largest error termination added, against the promised bound. Both renders composite
/// the same pieces in the same order up to the cut, so the accumulators agree there
/// exactly; the unterminated ray then adds at most T_cut * maxSource to each radiance
/// channel and T_cut to A and T, where T_cut (maxSource + background) <= e. The colours
/// read are float interpolants of table (or voxel) values and the segment radiances float
/// roundings, each within 2^-24 relative, so maxSource is exceeded by at most 4 2^-24
/// relative. Each output is rounded to float once (2^-24 of either value), and the pixel
/// over the background is formed here from those floats (same rounding of both terms).
double WorstTerminationExcess(const vo::Image& full, const vo::Image& cut, double e, double background)
{
  double worst = -1;
  for (std::size_t p = 0; p < full.Transmittance.size(); ++p)
  {
    const double t0 = full.Transmittance[p], t1 = cut.Transmittance[p];
    auto excess = [&](double a, double b, double rounding) {
      worst = std::max(worst, std::fabs(a - b) - (e * (1 + 4 * FloatEps) + rounding));
    };
    for (int c = 0; c < 4; ++c)
    {
      const double a = full.Radiance[4 * p + c], b = cut.Radiance[4 * p + c];
      excess(a, b, FloatEps * (std::fabs(a) + std::fabs(b)));
      if (c < 3)
      {
        excess(a + t0 * background, b + t1 * background,
          FloatEps * (std::fabs(a) + std::fabs(b) + (t0 + t1) * background));
      }
    }
    excess(t0, t1, FloatEps * (t0 + t1));
  }
  return worst;
}
}

// Random TFs (fixed seeds) in which bright transparent entries (colour up to 50) sit next
// to absorbing ones, so that interpolation reads the bright colour with nonzero
// extinction: the terminated image stays within the promised error of the unterminated
// one for every quadrature and traversal (the bound once counted only absorbing entries'
// colours and was exceeded 25-45 fold).
TEST(EarlyTermination, BoundHoldsForAdversarialTransferFunctions)
{
  const double background = 1.0;
  double worstRatio = 0;
  for (unsigned seed = 1; seed <= 24; ++seed)
  {
    auto scene = RandomScene(100 + seed, 20, 16, 0.05, 9);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int n = 8 + static_cast<int>(24 * u(rng));
    std::vector<double> alpha(n), rgb(3 * n);
    for (int i = 0; i < n; ++i)
    {
      const bool transparent = u(rng) < 0.5;
      alpha[i] = transparent ? 0.0 : 0.3 + 0.7 * u(rng);
      for (int c = 0; c < 3; ++c)
      {
        rgb[3 * i + c] = transparent ? 50.0 * u(rng) : u(rng);
      }
    }
    OwnedScene adversarial(vo::ScalarVolume(9, 9, 9,
                             std::vector<float>(scene->Volume.Data(), scene->Volume.Data() + 729),
                             scene->Volume.WorldToIndex()),
      vo::TransferFunctionTable(0.0, 2.5, alpha, rgb, 0.05), scene->View.Rays);
    for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid,
           vo::Quadrature::Analytic })
    {
      for (auto walk : { vo::Traversal::Equidistant, vo::Traversal::CellWalk })
      {
        for (double e : { 1e-2, 1e-3 })
        {
          auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01);
          s.Rule = rule;
          s.Walk = walk;
          s.BackgroundRadianceBound = background;
          const vo::Image full = RenderImage(adversarial.View, s);
          s.EarlyTerminationError = e;
          const vo::Image cut = RenderImage(adversarial.View, s);
          EXPECT_LE(WorstTerminationExcess(full, cut, e, background), 0.0)
            << "seed " << seed << " rule " << static_cast<int>(rule) << " walk "
            << static_cast<int>(walk) << " error " << e;
          double largest = 0;
          for (std::size_t i = 0; i < full.Radiance.size(); ++i)
          {
            largest = std::max(largest, static_cast<double>(std::fabs(full.Radiance[i] - cut.Radiance[i])));
          }
          worstRatio = std::max(worstRatio, largest / e);
        }
      }
    }
  }
  // The scenes must exercise termination: some pixel loses a visible part of the bound.
  EXPECT_GT(worstRatio, 0.05);
}

// Pre-classified voxels: the bound (MaxUnweightedColour) covers every colour the medium
// reads, also for stored opacities above 1 (read as opacity 1 with colour alpha C) and
// for points with colour but no opacity (stored as vacuum, so the bound stays finite).
TEST(EarlyTermination, BoundHoldsForClassifiedVoxels)
{
  const double background = 1.0;
  for (unsigned seed = 1; seed <= 12; ++seed)
  {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const bool colourWithoutOpacity = seed % 4 == 0;
    const int n = 9;
    std::vector<float> v;
    for (int p = 0; p < n * n * n; ++p)
    {
      const double kind = u(rng);
      // Opacity above 1 with a bright colour, an ordinary voxel, or (some seeds) colour
      // without opacity; stored opacity-weighted as the adapter stores them.
      const float a = kind < 0.15 ? static_cast<float>(1 + 40 * u(rng)) : static_cast<float>(0.3 * u(rng));
      for (int c = 0; c < 3; ++c)
      {
        v.push_back(static_cast<float>(a * u(rng)));
      }
      v.push_back(colourWithoutOpacity && kind > 0.9 ? 0.f : a);
    }
    const vo::Mat4 w2i = MakeVolume(n, n, n, { 1, 1, 1 }, [](double, double, double) { return 0.f; }).WorldToIndex();
    const vo::ClassifiedVolume vol(n, n, n, std::move(v), w2i);
    auto rays = vo::PixelRays::LookAt({ 0.5, 0.4, 3 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30, false, 1, 1, 5, 20, 16);
    const vo::Scene scene = ClassifiedScene(vol, 0.05, rays);
    EXPECT_TRUE(std::isfinite(scene.ClassifiedMaxColour)) << "colour without opacity is vacuum";
    for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid })
    {
      auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01);
      s.Rule = rule;
      s.BackgroundRadianceBound = background;
      const vo::Image full = RenderImage(scene, s);
      s.EarlyTerminationError = 1e-3;
      const vo::Image cut = RenderImage(scene, s);
      ASSERT_TRUE(AllFiniteAndPhysical(cut));
      EXPECT_LE(WorstTerminationExcess(full, cut, 1e-3, background), 0.0) << "seed " << seed;
    }
  }
}

// MaxUnweightedColour on single-cell volumes: colour over min(alpha, 1); points with
// colour but no opacity, or a negative opacity, are stored as vacuum and bound nothing.
TEST(EarlyTermination, MaxUnweightedColourCases)
{
  auto bound = [](std::array<float, 4> a, std::array<float, 4> b) {
    std::vector<float> v;
    for (int p = 0; p < 8; ++p)
    {
      const auto& x = p % 2 ? b : a;
      v.insert(v.end(), x.begin(), x.end());
    }
    return vo::MaxUnweightedColour(vo::ClassifiedVolume(2, 2, 2, std::move(v), vo::Mat4()));
  };
  EXPECT_DOUBLE_EQ(bound({ 0.1f, 0.2f, 0.3f, 0.5f }, { 0, 0, 0, 0 }), static_cast<double>(0.3f) / 0.5);
  EXPECT_DOUBLE_EQ(bound({ 6.f, 0, 0, 3.f }, { 0, 0, 0, 0.f }), 6.0) << "opacity above 1 reads as 1";
  EXPECT_DOUBLE_EQ(bound({ 0.5f, 0, 0, 0.f }, { 0.1f, 0.1f, 0.1f, 0.5f }), static_cast<double>(0.1f) / 0.5);
  EXPECT_DOUBLE_EQ(bound({ 0, 0, 0, -0.5f }, { 0.1f, 0.1f, 0.1f, 0.5f }), static_cast<double>(0.1f) / 0.5);
  EXPECT_DOUBLE_EQ(bound({ INFINITY, 0, 0, 0.5f }, { 0.1f, 0.1f, 0.1f, 0.5f }), static_cast<double>(0.1f) / 0.5)
    << "non-finite: empty";
}

// A bound that is not finite disables termination instead of stopping every ray at once.
TEST(EarlyTermination, NonFiniteBoundsDisableTermination)
{
  EXPECT_EQ(vo::TerminationTransmittance(1e-3, HUGE_VAL, 1.0), 1e-300);
  EXPECT_EQ(vo::TerminationTransmittance(1e-3, std::nan(""), 1.0), 1e-300);
  EXPECT_EQ(vo::TerminationTransmittance(1e-3, 1.0, std::nan("")), 1e-300);
  EXPECT_DOUBLE_EQ(vo::TerminationTransmittance(1e-3, 4.0, 1.0), 1e-3 / 5.0);
}

// ---------------------------------------------------------------------------------------
// Issue 8, item 6 (kernel side): one +Inf (or NaN) component in a pre-classified volume.

// The point is empty space: pixels whose rays meet no cell with that point as a corner
// keep every bit of the clean volume's image, the image is finite, and the termination
// bound is the clean volume's. Both the owning and the in-place constructor.
TEST(ClassifiedNonFinite, InfiniteComponentIsEmptySpace)
{
  const int n = 9;
  auto clean = MakeClassified(n, n, n, { 1, 1, 1 }, [](int i, int j, int k) {
    return std::array<float, 4>{ 0.2f + 0.1f * (i % 3), 0.5f, 0.3f + 0.05f * j, 0.05f + 0.02f * k };
  });
  const std::size_t bad = 4 * (4 + n * (4 + n * 4));
  auto rays = vo::PixelRays::LookAt({ 0.5, 0.4, 3 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30, false, 1, 1, 5, 32, 24);
  const vo::Scene cleanScene = ClassifiedScene(clean, 0.1, rays);
  std::vector<float> emptied(clean.Data(), clean.Data() + 4 * n * n * n);
  std::fill(emptied.begin() + bad, emptied.begin() + bad + 4, 0.f);
  const double boundWithoutPoint =
    vo::MaxUnweightedColour(vo::ClassifiedVolume(n, n, n, emptied, clean.WorldToIndex()));
  for (int component : { 3, 0 })
  {
    for (float value : { INFINITY, -INFINITY, std::nanf("") })
    {
      std::vector<float> values(clean.Data(), clean.Data() + 4 * n * n * n);
      values[bad + component] = value;
      const vo::ClassifiedVolume owned(n, n, n, values, clean.WorldToIndex());
      const vo::ClassifiedVolume borrowed(n, n, n, values.data(), clean.WorldToIndex());
      for (const vo::ClassifiedVolume* dirty : { &owned, &borrowed })
      {
        const vo::Scene scene = ClassifiedScene(*dirty, 0.1, rays);
        EXPECT_EQ(scene.ClassifiedMaxColour, boundWithoutPoint);
        for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid })
        {
          auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01, 1e-3);
          s.Rule = rule;
          const vo::Image a = RenderImage(cleanScene, s), b = RenderImage(scene, s);
          ASSERT_TRUE(AllFiniteAndPhysical(b));
          int kept = 0;
          for (int py = 0; py < 24; ++py)
          {
            for (int px = 0; px < 32; ++px)
            {
              const vo::Ray r = rays.Generate(px, py);
              const vo::Vec3 o = vo::TransformPoint(clean.WorldToIndex(), r.Origin);
              const vo::Vec3 d = vo::TransformVector(clean.WorldToIndex(), r.Direction);
              double t0 = r.TMin, t1 = r.TMax;
              if (vo::ClipToBox(o, d, { 3, 3, 3 }, { 5, 5, 5 }, t0, t1))
              {
                continue; // may meet a cell with the bad corner
              }
              const std::size_t p = static_cast<std::size_t>(py) * 32 + px;
              ++kept;
              EXPECT_EQ(a.Transmittance[p], b.Transmittance[p]);
              for (int c = 0; c < 4; ++c)
              {
                EXPECT_EQ(a.Radiance[4 * p + c], b.Radiance[4 * p + c]);
              }
            }
          }
          EXPECT_GT(kept, 300) << "most of the image is far from the bad point";
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Issue 8, item 9: the opacity of nearly transparent rays.

// tau = 1e-10 over 1e5 steps: 1 - T kept only the digits of T's rounding (each step's
// T = 1 - 1e-15 is 1 ulp-level in double; 2.3% off). A is now accumulated from the
// segments' opacities. Reference: -expm1(-tau) of the optical depth the kernel integrates
// (the stored float sigma times the length). Error budget: the series/expm1 per segment
// and the double accumulation add <= 4 N 2^-53 relative, the float output 2^-24.
TEST(OpacityPrecision, NearlyTransparentRays)
{
  const double depth = 1.0, unit = 1.0, tau = 1e-10, step = depth / 1e5;
  auto slab = HomogeneousSlab(depth, -std::expm1(-tau * unit / depth), { 1, 1, 1 }, unit);
  const double sigma = slab->Table.Entry(0).Extinction; // as stored (float)
  const double want = -std::expm1(-sigma * depth);
  const double n = depth / step + 2;
  for (auto model : { vo::OpticalModel::AbsorptionOnly, vo::OpticalModel::EmissionAbsorption })
  {
    for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
    {
      for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid,
             vo::Quadrature::Analytic })
      {
        auto s = Settings(model, step);
        s.Order = order;
        s.Rule = rule;
        const vo::Image img = RenderImage(slab->View, s);
        const double rel = std::fabs(img.Radiance[3] - want) / want;
        EXPECT_LE(rel, FloatEps + 4 * n * DoubleEps)
          << "model " << static_cast<int>(model) << " order " << static_cast<int>(order) << " rule "
          << static_cast<int>(rule);
        // And A = 1 - T still holds to float rounding.
        EXPECT_NEAR(img.Radiance[3], 1.0 - img.Transmittance[0], 2 * FloatEps);
      }
    }
  }
}

// Opaque rays: A agrees with 1 - T to float rounding, and A never exceeds 1.
TEST(OpacityPrecision, DenseRaysStayConsistent)
{
  for (double alpha : { 0.3, 0.999, 1.0 })
  {
    auto slab = HomogeneousSlab(2.0, alpha, { 1, 1, 1 }, 0.05);
    for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
    {
      auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01);
      s.Order = order;
      const vo::Image img = RenderImage(slab->View, s);
      EXPECT_LE(img.Radiance[3], 1.f);
      EXPECT_NEAR(img.Radiance[3], 1.0 - img.Transmittance[0], 2 * FloatEps + 200 * DoubleEps) << alpha;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Issue 8, item 11 (kernel part): finite inputs give finite, non-negative outputs.

// Emission colour 1e30 with unit distance 1e-9 (glow 5e8 per world unit): the true
// radiance 5e38 exceeds float, so the pixel saturates at exactly FLT_MAX, whether the
// excess comes from one segment (a step longer than the slab) or from the sum of many.
// Unit distance 1e-40 makes the table's extinction and glow overflow float (they
// saturate); emission + absorption then gives exactly the colour (an opaque slab).
TEST(Saturation, HugeEmissionGivesFltMax)
{
  for (double step : { 0.01, 5.0 })
  {
    auto bright = HomogeneousSlab(1.0, 0.5, { 1e30, 1e30, 1.0 }, 1e-9);
    for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid,
           vo::Quadrature::Analytic })
    {
      for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
      {
        auto s = Settings(vo::OpticalModel::EmissionOnly, step);
        s.Rule = rule;
        s.Order = order;
        const vo::Image img = RenderImage(bright->View, s);
        ASSERT_TRUE(AllFiniteAndPhysical(img));
        EXPECT_EQ(img.Radiance[0], FLT_MAX) << "rule " << static_cast<int>(rule) << " step " << step;
        // Blue: 1 * 5e8 * 1 = 5e8, far from saturation (float rounding of the sum).
        EXPECT_NEAR(img.Radiance[2], 0.5 / 1e-9, 1e-5 * 0.5 / 1e-9);
      }
    }
  }
  auto dense = HomogeneousSlab(1.0, 1.0, { 2.0, 1e30, 0.0 }, 1e-40);
  EXPECT_EQ(dense->Table.Entry(0).Extinction, FLT_MAX);
  EXPECT_EQ(dense->Table.Entry(0).Glow, FLT_MAX);
  for (auto model : { vo::OpticalModel::EmissionOnly, vo::OpticalModel::EmissionAbsorption,
         vo::OpticalModel::AbsorptionOnly })
  {
    for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid,
           vo::Quadrature::Analytic })
    {
      for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
      {
        auto s = Settings(model, 0.01, 1e-3);
        s.Rule = rule;
        s.Order = order;
        const vo::Image img = RenderImage(dense->View, s);
        ASSERT_TRUE(AllFiniteAndPhysical(img)) << static_cast<int>(model) << " " << static_cast<int>(rule);
        if (model == vo::OpticalModel::EmissionOnly)
        {
          EXPECT_EQ(img.Radiance[0], FLT_MAX);
        }
        if (model == vo::OpticalModel::EmissionAbsorption)
        {
          EXPECT_EQ(img.Radiance[0], 2.f) << "an opaque slab shows its colour";
          EXPECT_EQ(img.Radiance[1], 1e30f);
          EXPECT_EQ(img.Radiance[3], 1.f);
        }
        if (model != vo::OpticalModel::EmissionOnly)
        {
          EXPECT_EQ(img.Transmittance[0], 0.f);
        }
      }
    }
  }
}

// Pre-classified colours near FLT_MAX: opacity-weighted colour 3.4e38 at opacity 0.5 is
// an unweighted colour of 6.8e38; an opaque slab of it must show FLT_MAX, not +inf.
TEST(Saturation, ClassifiedColoursNearFltMax)
{
  const float huge = 3.4e38f;
  std::vector<float> v;
  for (int p = 0; p < 2 * 2 * 3; ++p)
  {
    v.insert(v.end(), { huge, 0.25f, 0.f, 0.5f });
  }
  vo::Mat4 w2i;
  w2i(2, 2) = 1.0; // z in [0, 2]
  const vo::ClassifiedVolume vol(2, 2, 3, std::move(v), w2i);
  const vo::Scene scene = ClassifiedScene(vol, 0.01, TopDownCamera({ 1, 1, 2 }, 1, 1));
  EXPECT_TRUE(std::isfinite(scene.ClassifiedMaxColour));
  for (auto model : { vo::OpticalModel::EmissionOnly, vo::OpticalModel::EmissionAbsorption })
  {
    for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid })
    {
      for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
      {
        auto s = Settings(model, 0.01, 1e-3);
        s.Rule = rule;
        s.Order = order;
        const vo::Image img = RenderImage(scene, s);
        ASSERT_TRUE(AllFiniteAndPhysical(img));
        EXPECT_EQ(img.Radiance[0], FLT_MAX) << static_cast<int>(model) << " " << static_cast<int>(rule);
        // Green: unweighted 0.5; opaque (200 unit distances at alpha 0.5) for E + A, and
        // alpha C D / u = 0.25 * 200 = 50 for emission only.
        const double green = model == vo::OpticalModel::EmissionOnly ? 50.0 : 0.5;
        EXPECT_NEAR(img.Radiance[1], green, 1e-5 * green);
      }
    }
  }
}

// Neighbouring scalars -2.9e38 and +2.9e38: b - a overflows float in a linear
// interpolation (+inf, and 0 * inf = NaN at a weight of 0). Such a volume interpolates
// halved values (exact scaling), so trilinear samples match the double-precision
// interpolant, and the image equals bit for bit that of the same scene scaled by 2^-127
// (power-of-two scaling of values, table range and interpolation), with and without SIMD.
TEST(TableCoordinates, OppositeHugeNeighboursInterpolate)
{
  const int n = 9;
  const double factor = std::ldexp(1.0, 127);
  auto checker = [](int i, int j, int k) { return ((i + j + k) % 2 ? 1.7f : -1.7f) * (1.f + 0.01f * i); };
  std::vector<float> small, huge;
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int i = 0; i < n; ++i)
      {
        small.push_back(checker(i, j, k));
        huge.push_back(static_cast<float>(checker(i, j, k) * factor));
      }
    }
  }
  const vo::Mat4 w2i = MakeVolume(n, n, n, { 1, 1, 1 }, [](double, double, double) { return 0.f; }).WorldToIndex();
  auto rays = vo::PixelRays::LookAt({ 0.5, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, 24, 20);
  OwnedScene a(vo::ScalarVolume(n, n, n, small, w2i), RampTable(-1.9, 1.9, 256), rays);
  OwnedScene b(vo::ScalarVolume(n, n, n, huge, w2i), RampTable(-1.9 * factor, 1.9 * factor, 256), rays);
  EXPECT_FALSE(a.Volume.InterpolatesHalved());
  ASSERT_TRUE(b.Volume.InterpolatesHalved());
  // Samples against the double trilinear interpolant: each of the 7 lerps rounds by
  // 2^-24 of values <= 1.72 * 2^127, and the halving and doubling are exact.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.f, n - 1.f);
  for (int t = 0; t < 1000; ++t)
  {
    const float p[3] = { u(rng), u(rng), u(rng) };
    double want = 0;
    const int i0[3] = { std::min(static_cast<int>(p[0]), n - 2), std::min(static_cast<int>(p[1]), n - 2),
      std::min(static_cast<int>(p[2]), n - 2) };
    for (int corner = 0; corner < 8; ++corner)
    {
      double w = 1;
      int idx[3];
      for (int ax = 0; ax < 3; ++ax)
      {
        const int bit = (corner >> ax) & 1;
        const double f = p[ax] - i0[ax];
        w *= bit ? f : 1 - f;
        idx[ax] = i0[ax] + bit;
      }
      want += w * huge[idx[0] + n * (idx[1] + n * idx[2])];
    }
    const float got = b.Volume.Scalar<vo::Interpolation::Trilinear>(p);
    ASSERT_TRUE(std::isfinite(got));
    EXPECT_NEAR(got, want, 8 * FloatEps * 1.72 * factor);
  }
  for (auto interp : { vo::Interpolation::Trilinear, vo::Interpolation::Nearest })
  {
    for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid })
    {
      for (bool simd : { false, true })
      {
        auto s = Settings(vo::OpticalModel::EmissionAbsorption, 0.01, 1e-3);
        s.Interp = interp;
        s.Rule = rule;
        s.Simd = simd;
        const vo::Image ia = RenderImage(a.View, s), ib = RenderImage(b.View, s);
        ASSERT_TRUE(AllFiniteAndPhysical(ib));
        EXPECT_TRUE(SameBits(ia, ib)) << "rule " << static_cast<int>(rule) << " simd " << simd;
      }
    }
  }
}
