// The analytic quadrature at a bounded cost (src/Preintegration.h): the table's running
// integrals against independent quadrature, the bounded rule against splitting at every
// entry (the rule before the bound) within its stated error bound, and the adversarial
// case (a random 8-bit volume, a random 4096-entry table, unit distance 1e-6).
#include "KernelScenes.h"
#include "src/Preintegration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <random>

using namespace vo_test;
using vo::detail::PreintegratedOptics;
using vo::detail::PreintegrationCost;

namespace
{
using Model = vo::OpticalModel;

/// A random table: runs of transparent entries, a few opaque ones, random colours.
vo::TransferFunctionTable RandomTable(std::mt19937_64& rng, int n, double unit)
{
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> alpha(n), rgb(3 * n);
  bool transparentRun = false;
  for (int i = 0; i < n; ++i)
  {
    if (u(rng) < 0.05)
    {
      transparentRun = !transparentRun;
    }
    const double d = u(rng);
    alpha[i] = transparentRun ? 0.0 : d < 0.02 ? 1.0 : d < 0.1 ? 0.999 : 0.3 * u(rng);
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = u(rng);
    }
  }
  return vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit);
}

/// The largest running-integral magnitude of a field over the table (for the rounding
/// term: a running sum of i terms is within i double roundings of its value).
double LargestIntegral(const vo::TransferFunctionTable& tf, double vo::TableIntegral::*field)
{
  return tf.IntegralTo(tf.Size() - 1).*field;
}
double LargestSource(const vo::TransferFunctionTable& tf)
{
  const vo::TableIntegral& last = tf.IntegralTo(tf.Size() - 1);
  return std::max({ last.Source[0], last.Source[1], last.Source[2] });
}
} // namespace

// The running integrals agree with 16-point Gauss-Legendre per entry interval of the
// table's interpolated medium (AtCoordinate), an independent quadrature that is exact for
// the cubic integrands there.
TEST(Preintegration, RunningIntegralsMatchQuadratureOfTheTable)
{
  std::mt19937_64 rng(11);
  const vo::TransferFunctionTable tf = RandomTable(rng, 300, 0.37);
  // 16-point rule from the 8-point one on the two halves.
  auto quadrature = [&](double x0, double x1, double out[7]) {
    std::fill(out, out + 7, 0.0);
    for (double start = std::floor(x0); start < x1; ++start)
    {
      const double a = std::max(start, x0), b = std::min(start + 1, x1);
      for (int half = 0; half < 2; ++half)
      {
        for (int g = 0; g < 8; ++g)
        {
          const double h = 0.5 * (b - a), x = a + h * (half + vo::detail::GaussLegendre8::X[g]);
          const double w = h * vo::detail::GaussLegendre8::W[g];
          // The interpolated medium in double (AtCoordinate rounds to float).
          const int i = std::min(static_cast<int>(x), tf.Size() - 2);
          const double f = x - i;
          const vo::MediumSample &ea = tf.Entry(i), &eb = tf.Entry(i + 1);
          auto lerp = [f](double p, double q) { return p + f * (q - p); };
          const double sigma = lerp(ea.Extinction, eb.Extinction), glow = lerp(ea.Glow, eb.Glow);
          out[0] += w * sigma;
          for (int c = 0; c < 3; ++c)
          {
            const double colour = lerp(ea.Color[c], eb.Color[c]);
            out[1 + c] += w * sigma * colour;
            out[4 + c] += w * glow * colour;
          }
        }
      }
    }
  };
  std::uniform_real_distribution<double> u(0.0, tf.Size() - 1.0);
  // Both sums run over at most 299 intervals, each term exact to a few roundings: the
  // difference of two running sums is within 2 * 300 roundings of the largest one.
  const double tolDepth = 600 * DoubleEps * LargestIntegral(tf, &vo::TableIntegral::Depth);
  const double tolSource = 600 * DoubleEps * LargestSource(tf);
  for (int trial = 0; trial < 200; ++trial)
  {
    double x0 = u(rng), x1 = u(rng);
    if (x0 > x1)
    {
      std::swap(x0, x1);
    }
    double q[7];
    quadrature(x0, x1, q);
    const vo::TableIntegral between = tf.IntegralBetween(x0, x1);
    EXPECT_NEAR(between.Depth, q[0], tolDepth);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(between.Source[c], q[1 + c], tolSource);
      EXPECT_NEAR(between.Emission[c], q[4 + c], tolSource);
    }
  }
}

// LinearPieceOptics against the same integral by the 8-point rule on 64 equal parts (an
// independent subdivision: its error is below 1e-15 relative for these depths): within
// 1e-8 relative, a sixth of the float rounding of the radiance it returns (2^-24).
TEST(Preintegration, LinearPieceIsExactToFloatRounding)
{
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (double depth : { 1e-6, 1.0 / 64, 1.0 / 16, 0.07, 0.5, 3.0, 30.0 })
  {
    for (int trial = 0; trial < 2000; ++trial)
    {
      vo::MediumSample m0, m1;
      m0.Extinction = static_cast<float>(u(rng) < 0.3 ? 0.0 : std::pow(u(rng), 3));
      m1.Extinction = static_cast<float>(u(rng) < 0.3 ? 0.0 : std::pow(u(rng), 3));
      if (m0.Extinction + m1.Extinction == 0.f)
      {
        continue;
      }
      for (int c = 0; c < 3; ++c)
      {
        m0.Color[c] = static_cast<float>(u(rng));
        m1.Color[c] = static_cast<float>(u(rng) < 0.3 ? 0.0 : u(rng));
      }
      const double l = depth / (0.5 * (static_cast<double>(m0.Extinction) + m1.Extinction));
      const double s0 = m0.Extinction, ds = static_cast<double>(m1.Extinction) - m0.Extinction;
      double ref[3] = { 0, 0, 0 };
      const int parts = 64;
      for (int k = 0; k < parts; ++k)
      {
        for (int g = 0; g < 8; ++g)
        {
          const double v = (k + vo::detail::GaussLegendre8::X[g]) / parts, x = v * l;
          const double w = l / parts * vo::detail::GaussLegendre8::W[g] * (s0 + ds * v) *
            std::exp(-x * (s0 + 0.5 * ds * v));
          for (int c = 0; c < 3; ++c)
          {
            ref[c] += w * (m0.Color[c] + (static_cast<double>(m1.Color[c]) - m0.Color[c]) * v);
          }
        }
      }
      const vo::SegmentOptics s = vo::detail::LinearPieceOptics<Model::EmissionAbsorption>(m0, m1, l);
      for (int c = 0; c < 3; ++c)
      {
        // Plus the float rounding of the result itself.
        EXPECT_NEAR(s.Radiance[c], ref[c], (1e-8 + FloatEps) * ref[c]) << depth;
      }
      // The opacity, accurate relative to itself (8 roundings: l from depth, tau, the series).
      EXPECT_NEAR(s.Opacity, -std::expm1(-depth), 8 * DoubleEps * s.Opacity);
    }
  }
}

// CoordinateAfterDepth inverts IntegralBetween in both directions: the depth between the
// start and the returned coordinate is the one asked for, to the rounding of the running
// sums (pieces crossing entries) or of the quadratic's root (within one entry, relative).
TEST(Preintegration, CoordinateAfterDepthInvertsTheDepth)
{
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (double unit : { 1e-6, 0.3, 50.0 })
  {
    const vo::TransferFunctionTable tf = RandomTable(rng, 500, unit);
    const double last = tf.Size() - 1.0;
    const double scale = LargestIntegral(tf, &vo::TableIntegral::Depth);
    float steepest = 0.f; // largest extinction: depth per coordinate
    for (int i = 0; i < tf.Size(); ++i)
    {
      steepest = std::max(steepest, tf.Entry(i).Extinction);
    }
    for (int trial = 0; trial < 600; ++trial)
    {
      const double start = u01(rng) * last;
      const bool forward = trial % 2 == 0;
      // A depth reached within start's entry (a third of the trials) or anywhere.
      const double end = trial % 3 == 0 ? (forward ? std::min(std::floor(start) + 1, last) : std::floor(start))
                                        : (forward ? last : 0.0);
      const double available =
        tf.IntegralBetween(std::min(start, end), std::max(start, end)).Depth;
      const double depth = u01(rng) * available;
      const double x = tf.CoordinateAfterDepth(start, depth, forward);
      ASSERT_TRUE(forward ? (x >= start && x <= end) : (x <= start && x >= end)) << x;
      const double got = tf.IntegralBetween(std::min(start, x), std::max(start, x)).Depth;
      // Running sums of 500 terms, two per difference: 1000 roundings of the largest
      // depth; 8 roundings of the result (the root and the interval's polynomial); and
      // x - start, rounded to 2 ulps of the coordinate, times the steepest extinction.
      const double tol = (trial % 3 == 0 ? 0.0 : 1000 * DoubleEps * scale) + 8 * DoubleEps * depth +
        4 * DoubleEps * last * steepest;
      EXPECT_NEAR(got, depth, tol) << unit << " " << start << " " << forward;
    }
  }
}

// Property test: on random tables (unit distances 1e-6 .. 10) and random pieces, the
// bounded rule is the unbounded split (the rule before this change) bit for bit where the
// piece crosses few entries, and within the stated bound elsewhere:
//   |L - L_split| <= R (1 - e^-tau') min(1, tau' / 2K) + e^-40 C_max + rounding,
// R the colour range over the entries the piece touches, tau' = min(tau, 40).
TEST(Preintegration, BoundedRuleAgreesWithSplittingWithinItsBound)
{
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int approximated = 0, tight = 0;
  for (int trial = 0; trial < 400; ++trial)
  {
    const int n = 2 + static_cast<int>(u(rng) * 3000);
    const double unit = std::pow(10.0, -6 + 7 * u(rng));
    const vo::TransferFunctionTable tf = RandomTable(rng, n, unit);
    const double last = n - 1.0;
    // Short pieces (within an entry or two) and long ones (across most of the table).
    // Float coordinates, as the renderer passes them (the split reads the medium at the
    // ends in float).
    const double xa = static_cast<float>(u(rng) * last);
    const double xb = static_cast<float>(std::clamp(xa + (u(rng) < 0.5 ? 3 : last) * (2 * u(rng) - 1), 0.0, last));
    const double length = std::pow(10.0, -3 + 4 * u(rng));
    PreintegrationCost splitCost;
    const vo::SegmentOptics split =
      PreintegratedOptics<Model::EmissionAbsorption>(tf, xa, xb, length, &splitCost, INT_MAX);
    const vo::SegmentOptics bounded = PreintegratedOptics<Model::EmissionAbsorption>(tf, xa, xb, length);
    const double lo = std::min(xa, xb), hi = std::max(xa, xb);
    const double crossed = std::max(std::ceil(hi) - std::floor(lo) - 1.0, 0.0);
    if (crossed < vo::detail::MaxExactSubPieces)
    {
      EXPECT_EQ(bounded.Transmittance, split.Transmittance);
      for (int c = 0; c < 3; ++c)
      {
        EXPECT_EQ(bounded.Radiance[c], split.Radiance[c]);
      }
      continue;
    }
    ++approximated;
    const double perEntry = length / (hi - lo);
    const double tau = tf.IntegralBetween(lo, hi).Depth * perEntry;
    const double tauEmit = std::min(tau, vo::detail::DepthCutoff);
    const double brightest = tf.MaxSourceRadiance();
    // Rounding: running sums of n terms (n roundings of the largest integral each, two per
    // difference) give each part's depth within dTau and source within dSource; a part's
    // radiance moves by at most C_max dTau + dSource, over K parts. The split reference
    // adds float radiances once per sub-piece (2^-24 of C_max each).
    // The split reads the medium at the piece's ends in float (a + w (b - a): three
    // roundings of the larger entry), which moves its depth by up to the end entries'
    // extinction times that over at most one entry each.
    auto endSigma = [&](double x) {
      const int i = std::min(static_cast<int>(x), n - 2);
      return std::max(tf.Entry(i).Extinction, tf.Entry(i + 1).Extinction);
    };
    const double dTau = 2 * n * DoubleEps * LargestIntegral(tf, &vo::TableIntegral::Depth) * perEntry +
      3 * FloatEps * (endSigma(xa) + endSigma(xb)) * perEntry;
    const double dSource = 2 * n * DoubleEps * LargestSource(tf) * perEntry;
    const int K = vo::detail::ApproximatePartCount(tauEmit);
    const double rounding =
      (K + 1) * (brightest * dTau + dSource) + (splitCost.SubPieces + 2) * FloatEps * brightest;
    for (int c = 0; c < 3; ++c)
    {
      float cMin = tf.Entry(static_cast<int>(lo)).Color[c], cMax = cMin;
      for (int i = static_cast<int>(lo); i <= static_cast<int>(std::ceil(hi)); ++i)
      {
        cMin = std::min(cMin, tf.Entry(i).Color[c]);
        cMax = std::max(cMax, tf.Entry(i).Color[c]);
      }
      const double bound = (cMax - cMin) * -std::expm1(-tauEmit) * std::min(1.0, tauEmit / (2 * K)) +
        vo::detail::TransmittanceCutoff * brightest;
      EXPECT_NEAR(bounded.Radiance[c], split.Radiance[c], bound + rounding)
        << "trial " << trial << " n " << n << " unit " << unit << " tau " << tau;
      tight += std::min(1.0, tauEmit / (2 * K)) <= vo::detail::SourceErrorFactor;
    }
    // The transmittance is exact in both: the running depth's rounding only (and the
    // split's product of sub-piece transmittances, one rounding each).
    EXPECT_NEAR(bounded.Transmittance, split.Transmittance,
      split.Transmittance * (dTau + (splitCost.SubPieces + 2) * DoubleEps) + 1e-300);
  }
  // Both regimes are exercised: approximated pieces, many with a bound at most
  // SourceErrorFactor of the trivial one (R times the opacity).
  EXPECT_GT(approximated, 100);
  EXPECT_GT(tight, 30); // a coverage check: at least 10 pieces (3 channels each)
}

// Emission only has no e^-tau weight: the running integral is exact for any piece.
TEST(Preintegration, EmissionOnlyIsExactForLongPieces)
{
  std::mt19937_64 rng(14);
  const vo::TransferFunctionTable tf = RandomTable(rng, 2000, 0.2);
  const double length = 0.7;
  const vo::SegmentOptics split = PreintegratedOptics<Model::EmissionOnly>(tf, 3.25, 1890.5, length, nullptr, INT_MAX);
  const vo::SegmentOptics bounded = PreintegratedOptics<Model::EmissionOnly>(tf, 3.25, 1890.5, length);
  for (int c = 0; c < 3; ++c)
  {
    // Float sums over ~1900 sub-pieces in the split, 2^-24 relative each.
    EXPECT_NEAR(bounded.Radiance[c], split.Radiance[c], 2000 * FloatEps * split.Radiance[c]);
  }
}

// Huge optical depth per piece (alpha = 1 with a tiny unit distance): finite, opaque, and
// the source is the colour where the piece enters the medium, since it is absorbed within
// a vanishing fraction of an entry.
TEST(Preintegration, HugeOpticalDepthIsStable)
{
  const int n = 1000;
  std::vector<double> alpha(n, 1.0), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    rgb[3 * i] = static_cast<double>(i) / (n - 1); // a colour ramp: red = coordinate / (n-1)
    rgb[3 * i + 1] = 0.5;
    rgb[3 * i + 2] = 1.0 - rgb[3 * i];
  }
  const vo::TransferFunctionTable tf(0.0, 1.0, alpha, rgb, 1e-30);
  for (auto [xa, xb] : { std::pair{ 10.5, 900.25 }, std::pair{ 700.75, 2.0 }, std::pair{ 40.5, 41.0 } })
  {
    for (double length : { 1e-3, 1.0, 1e3 })
    {
      PreintegrationCost cost;
      const vo::SegmentOptics s = PreintegratedOptics<Model::EmissionAbsorption>(tf, xa, xb, length, &cost);
      ASSERT_TRUE(std::isfinite(s.Transmittance));
      EXPECT_EQ(s.Transmittance, 0.0);
      EXPECT_EQ(s.Opacity, 1.0);
      // The entry colour, to float rounding of the table (sigma = 1e34 per unit length:
      // the depth cutoff is reached within 1e-25 of an entry, below a coordinate's ulp).
      const double red = xa / (n - 1);
      EXPECT_NEAR(s.Radiance[0], red, 4 * FloatEps);
      EXPECT_NEAR(s.Radiance[1], 0.5, 4 * FloatEps);
      EXPECT_NEAR(s.Radiance[2], 1.0 - red, 4 * FloatEps);
      EXPECT_LE(cost.SubPieces, std::max(vo::detail::MaxExactSubPieces, vo::detail::ApproximateSubPieces));
      EXPECT_LE(cost.GaussParts, 2 * vo::detail::DepthCutoff + vo::detail::MaxExactSubPieces);
    }
  }
}

// A piece of zero length is the identity under every model, whatever it crosses.
TEST(Preintegration, EmptyPieceIsTheIdentity)
{
  std::mt19937_64 rng(17);
  const vo::TransferFunctionTable tf = RandomTable(rng, 100, 1e-6);
  for (auto [xa, xb] : { std::pair{ 3.5, 3.5 }, std::pair{ 2.25, 2.75 }, std::pair{ 90.0, 10.0 } })
  {
    const vo::SegmentOptics ea = PreintegratedOptics<Model::EmissionAbsorption>(tf, xa, xb, 0.0);
    const vo::SegmentOptics ao = PreintegratedOptics<Model::AbsorptionOnly>(tf, xa, xb, 0.0);
    const vo::SegmentOptics eo = PreintegratedOptics<Model::EmissionOnly>(tf, xa, xb, 0.0);
    for (const vo::SegmentOptics& s : { ea, ao, eo })
    {
      EXPECT_EQ(s.Transmittance, 1.0);
      EXPECT_EQ(s.Opacity, 0.0);
      EXPECT_EQ(s.Radiance[0] + s.Radiance[1] + s.Radiance[2], 0.f);
    }
  }
}

// The adversarial case of issue 11: a random 8-bit 32^3 volume, a random 4096-entry table,
// unit distance 1e-6. Every piece of every ray stays within the stated cost bound (counted,
// not timed), and the rendered frame is finite.
TEST(Preintegration, AdversarialVolumeHasBoundedCostAndFinitePixels)
{
  std::mt19937_64 rng(15);
  std::uniform_int_distribution<int> byte(0, 255);
  const vo::Vec3 size{ 1, 1, 1 };
  vo::ScalarVolume volume = MakeVolume(32, 32, 32, size, [&](double, double, double) {
    return static_cast<float>(byte(rng));
  });
  std::vector<double> alpha(4096), rgb(3 * 4096);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 4096; ++i)
  {
    alpha[i] = u(rng);
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = u(rng);
    }
  }
  const vo::TransferFunctionTable table(0.0, 255.0, alpha, rgb, 1e-6);

  // The cost of every piece between two random voxel values, at the lengths of a step.
  PreintegrationCost worst;
  for (int trial = 0; trial < 2000; ++trial)
  {
    PreintegrationCost cost;
    const double xa = table.Coordinate(static_cast<float>(byte(rng)));
    const double xb = table.Coordinate(static_cast<float>(byte(rng)));
    const vo::SegmentOptics s =
      PreintegratedOptics<Model::EmissionAbsorption>(table, xa, xb, 1.0 / 62 * (0.5 + u(rng)), &cost);
    ASSERT_TRUE(std::isfinite(s.Radiance[0]) && std::isfinite(s.Transmittance));
    worst.SubPieces = std::max(worst.SubPieces, cost.SubPieces);
    worst.GaussParts = std::max(worst.GaussParts, cost.GaussParts);
  }
  EXPECT_LE(worst.SubPieces, std::max(vo::detail::MaxExactSubPieces, vo::detail::ApproximateSubPieces));
  EXPECT_LE(worst.GaussParts, 2 * vo::detail::DepthCutoff + vo::detail::MaxExactSubPieces);

  OwnedScene scene(std::move(volume), table,
    vo::PixelRays::LookAt({ 0.5, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, 64, 64));
  for (auto walk : { vo::Traversal::Equidistant, vo::Traversal::CellWalk })
  {
    vo::RenderSettings s;
    s.Rule = vo::Quadrature::Analytic;
    s.Walk = walk;
    s.SampleDistance = 1.0 / 62;
    s.EarlyTerminationError = 0; // every piece of every ray, no termination
    vo::RenderStats stats;
    const vo::Image img = RenderImage(scene.View, s, vo::SerialFor, &stats);
    EXPECT_GT(stats.Rays, 1000);
    for (float v : img.Radiance)
    {
      ASSERT_TRUE(std::isfinite(v));
    }
    for (float t : img.Transmittance)
    {
      ASSERT_TRUE(std::isfinite(t));
    }
  }
}
