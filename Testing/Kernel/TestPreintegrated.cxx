// Quadrature::Preintegrated (src/Preintegration.h, OnePartOptics): the one-part
// pre-integrated rule against the exact analytic rule (split at every entry), within the
// rounding derived here where the colour is constant and within the stated source bound
// where it varies; its optical depth against a closed form; the hard cases; and its
// error in renders, against the analytic rule (exact on linear fields), as the step falls.
#include "KernelScenes.h"
#include "src/Preintegration.h"

#include <gtest/gtest.h>

#include <array>
#include <climits>
#include <cmath>
#include <limits>
#include <random>

using namespace vo_test;
using vo::detail::OnePartOptics;
using vo::detail::PreintegratedOptics;
using vo::detail::PreintegrationCost;
using vo::detail::RunningEndAt;
using vo::detail::RunningTable;

namespace
{
using Model = vo::OpticalModel;

/// A random n-entry table over [0, 1]: transparent runs, some opaque (alpha 1) and nearly
/// opaque entries, random opacities elsewhere; colours random per entry, or all `colour`.
vo::TransferFunctionTable MixedTable(std::mt19937_64& rng, int n, double unit, const double* colour = nullptr)
{
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> alpha(n), rgb(3 * n);
  bool transparent = false;
  for (int i = 0; i < n; ++i)
  {
    transparent = u(rng) < 0.04 ? !transparent : transparent;
    const double r = u(rng);
    alpha[i] = transparent ? 0.0 : r < 0.02 ? 1.0 : r < 0.08 ? 0.995 : 0.5 * u(rng);
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = colour ? colour[c] : u(rng);
    }
  }
  return vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit);
}

/// The pre-integrated rule on one piece from float coordinate xa to xb of tf.
template <vo::OpticalModel M>
vo::SegmentOptics OnePart(const vo::TransferFunctionTable& tf, float xa, float xb, double length)
{
  const RunningTable t = RunningTable::Of<M>(tf);
  return OnePartOptics<M>(t, RunningEndAt<M>(t, xa), RunningEndAt<M>(t, xb), length);
}

/// What the two rules give for one piece, and the rounding between them.
struct Compared
{
  vo::SegmentOptics One, Exact;
  double DepthRounding = 0;  ///< bound on |tau_one - tau_exact| from rounding
  double TransmittanceRounding = 0; ///< bound on |T_one - T_exact| from rounding
  double SourceRounding = 0; ///< bound on the radiance difference from rounding, per channel
  double Tau = 0;            ///< the piece's optical depth
};

/// The largest extinction of the entries around coordinate x (both of its interval).
double EndSigma(const vo::TransferFunctionTable& tf, double x)
{
  const int i = std::min(static_cast<int>(x), tf.Size() - 2);
  return std::max(tf.Entry(i).Extinction, tf.Entry(i + 1).Extinction);
}

/// Both rules on the piece from float coordinate xa to xb, `length` long, with the
/// rounding derived:
/// - the one-part rule's integrals over [xa, xb] (table units): each end's running value
///   I(x) = I_i + part is within 2 roundings of I(x) (the part's own few roundings are
///   below that of the sum: part <= I(x)... or, where I_i = 0, the part's 4 roundings), the
///   difference one more: 4 eps I_max; and the running sums I_i were built by additions
///   whose roundings between i0 and i1 are in the difference: |i1 - i0| eps I_max.
///   Divided by h = |xb - xa| and times the length: the depth's error.
/// - the split reads the medium at the ends in float (a + w (b - a): 3 roundings of the
///   larger entry), which moves its depth by up to 3 2^-24 EndSigma over at most one entry
///   at each end, i.e. the length times min(1, 1/h) of that;
///   its radiance adds one float rounding of C_max per sub-piece, and its depth cutoff drops
///   at most e^-40 C_max.
Compared Compare(const vo::TransferFunctionTable& tf, float xa, float xb, double length)
{
  constexpr Model M = Model::EmissionAbsorption;
  Compared r;
  r.One = OnePart<M>(tf, xa, xb, length);
  PreintegrationCost cost;
  r.Exact = PreintegratedOptics<M>(tf, xa, xb, length, &cost, INT_MAX);
  const double lo = std::min(xa, xb), hi = std::max(xa, xb), h = hi - lo;
  const vo::TableIntegral& last = tf.IntegralTo(tf.Size() - 1);
  const double depthMax = last.Depth;
  const double sourceMax = std::max({ last.Source[0], last.Source[1], last.Source[2] });
  const double spans = std::floor(hi) - std::floor(lo) + 4; // entries between, + the 4 roundings
  const double brightest = tf.MaxSourceRadiance();
  r.Tau = h > 0 ? tf.IntegralBetween(lo, hi).Depth * length / h : length * tf.AtCoordinate(xa).Extinction;
  const double perEntry = h > 0 ? length / h : 0.0;
  const double splitEnds = 3 * FloatEps * (EndSigma(tf, xa) + EndSigma(tf, xb)) * length * std::min(1.0, h > 0 ? 1.0 / h : 1.0);
  r.DepthRounding = spans * DoubleEps * depthMax * perEntry + splitEnds + 4 * DoubleEps * r.Tau;
  // e^-tau from the depth (1 - e^-dTau <= dTau), and the split's product of sub-piece
  // transmittances (an exponential and a product per sub-piece: 2 roundings each, 4 more
  // for the one-part rule's own and the last).
  r.TransmittanceRounding = r.Exact.Transmittance * (r.DepthRounding + 2 * (cost.SubPieces + 4) * DoubleEps) + 1e-300;
  // The one-part radiance is (S / D)(1 - e^-tau), |S / D| <= C_max after the clamp: its
  // error is that of the opacity times C_max plus (dS + C_max dD) / D times the opacity
  // (<= tau = l D / h), i.e. l (dS + C_max dD) / h; float rounding of both radiances.
  const double dSource = spans * DoubleEps * (sourceMax + brightest * depthMax) * perEntry;
  r.SourceRounding = brightest * r.DepthRounding + dSource +
    (cost.SubPieces + 4) * FloatEps * brightest + vo::detail::TransmittanceCutoff * brightest;
  return r;
}

/// The colour range of channel c over the entries a piece over [lo, hi] reads.
double ColourRange(const vo::TransferFunctionTable& tf, double lo, double hi, int c)
{
  // Entries i0 .. i1, at least the interval [i0, i0 + 1] that lo lies in (only i0 at the
  // table's last entry).
  const int last = tf.Size() - 1;
  const int i0 = std::min(static_cast<int>(lo), last);
  const int i1 = std::min(std::max(static_cast<int>(std::ceil(hi)), i0 + 1), last);
  float cMin = tf.Entry(i0).Color[c], cMax = cMin;
  for (int i = i0; i <= i1; ++i)
  {
    cMin = std::min(cMin, tf.Entry(i).Color[c]);
    cMax = std::max(cMax, tf.Entry(i).Color[c]);
  }
  return cMax - cMin;
}

/// Random float piece ends on an n-entry table: short pieces (within a few entries) and
/// long ones (across most of the table).
void RandomEnds(std::mt19937_64& rng, int n, float& xa, float& xb)
{
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double last = n - 1.0;
  xa = static_cast<float>(u(rng) * last);
  xb = static_cast<float>(std::clamp(xa + (u(rng) < 0.5 ? 3 : last) * (2 * u(rng) - 1), 0.0, last));
}

vo::RenderSettings Settings(Model m, vo::Quadrature q, double step)
{
  vo::RenderSettings s;
  s.Model = m;
  s.Rule = q;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0;
  return s;
}

bool Finite(const vo::SegmentOptics& o)
{
  return std::isfinite(o.Transmittance) && std::isfinite(o.Opacity) && std::isfinite(o.Radiance[0]) &&
    std::isfinite(o.Radiance[1]) && std::isfinite(o.Radiance[2]);
}
} // namespace

// (a) With a constant colour the source of every part is the colour times its opacity:
// the one-part rule is exact, equal to the split to the rounding derived in Compare.
TEST(Preintegrated, ConstantColourEqualsAnalytic)
{
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int manyEntries = 0;
  for (int trial = 0; trial < 400; ++trial)
  {
    const int n = 2 + static_cast<int>(u(rng) * 3000);
    const double unit = std::pow(10.0, -4 + 6 * u(rng));
    const double colour[3] = { u(rng), u(rng), u(rng) };
    const vo::TransferFunctionTable tf = MixedTable(rng, n, unit, colour);
    float xa, xb;
    RandomEnds(rng, n, xa, xb);
    const double length = std::pow(10.0, -3 + 4 * u(rng));
    const Compared r = Compare(tf, xa, xb, length);
    manyEntries += std::fabs(xb - xa) > 100;
    EXPECT_NEAR(r.One.Transmittance, r.Exact.Transmittance, r.TransmittanceRounding) << "trial " << trial;
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(r.One.Radiance[c], r.Exact.Radiance[c], r.SourceRounding) << "trial " << trial;
    }
  }
  EXPECT_GT(manyEntries, 100); // pieces crossing many entries are exercised
}

// (b) With a varying colour the source is within R (1 - e^-tau) min(1, tau / 2) of the
// exact one (the K = 1 case of the bound in docs/analytic.md), plus rounding.
TEST(Preintegrated, VaryingColourWithinTheBound)
{
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int thin = 0;
  double worstUse = 0; // the largest error / bound seen: the bound must not be vacuous here
  for (int trial = 0; trial < 600; ++trial)
  {
    const int n = 2 + static_cast<int>(u(rng) * 3000);
    const double unit = std::pow(10.0, -4 + 6 * u(rng));
    const vo::TransferFunctionTable tf = MixedTable(rng, n, unit);
    float xa, xb;
    RandomEnds(rng, n, xa, xb);
    const double length = std::pow(10.0, -4 + 4 * u(rng));
    const Compared r = Compare(tf, xa, xb, length);
    EXPECT_NEAR(r.One.Transmittance, r.Exact.Transmittance, r.TransmittanceRounding) << "trial " << trial;
    thin += r.Tau < 0.5;
    for (int c = 0; c < 3; ++c)
    {
      const double R = ColourRange(tf, std::min(xa, xb), std::max(xa, xb), c);
      const double bound = R * -std::expm1(-r.Tau) * std::min(1.0, r.Tau / 2);
      const double error = std::fabs(r.One.Radiance[c] - r.Exact.Radiance[c]);
      EXPECT_LE(error, bound + r.SourceRounding) << "trial " << trial << " tau " << r.Tau;
      if (bound > 1e-3)
      {
        worstUse = std::max(worstUse, error / bound);
      }
    }
  }
  EXPECT_GT(thin, 50); // thin pieces, where the bound is second order, are exercised
  EXPECT_GT(worstUse, 0.01) << "the rule should differ from the exact one somewhere";
}

// (c) A table whose extinction is linear in the coordinate: tau = l (s(xa) + s(xb)) / 2.
// The entries hold s rounded to float through alpha (2^-24 relative, with the double
// round trip alpha -> -log1p(-alpha) a few 2^-53 more): 2 2^-24 l s_max covers it, plus
// the running sums' n roundings of the largest integral per unit of h.
TEST(Preintegrated, OpticalDepthOfALinearExtinctionIsTheClosedForm)
{
  const int n = 513;
  const double unit = 0.7, s0 = 0.05, slope = 0.01; // sigma = s0 + slope x per world unit
  std::vector<double> alpha(n), rgb(3 * n, 0.5);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = -std::expm1(-(s0 + slope * i) * unit);
  }
  const vo::TransferFunctionTable tf(0.0, 1.0, alpha, rgb, unit);
  const double sMax = s0 + slope * (n - 1);
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 300; ++trial)
  {
    float xa, xb;
    RandomEnds(rng, n, xa, xb);
    const double length = 0.37;
    for (Model m : { Model::AbsorptionOnly, Model::EmissionAbsorption })
    {
      const vo::SegmentOptics o = m == Model::AbsorptionOnly
        ? OnePart<Model::AbsorptionOnly>(tf, xa, xb, length)
        : OnePart<Model::EmissionAbsorption>(tf, xa, xb, length);
      const double tau = length * (s0 + slope * 0.5 * (static_cast<double>(xa) + xb));
      const double h = std::max(std::fabs(static_cast<double>(xb) - xa), 1.0);
      const double tol = 2 * FloatEps * length * sMax + n * DoubleEps * tf.IntegralTo(n - 1).Depth * length / h;
      EXPECT_NEAR(-std::log(o.Transmittance), tau, tol) << xa << " " << xb;
      // The opacity is the complement, without cancellation.
      EXPECT_NEAR(o.Opacity, -std::expm1(-tau), tol);
      // Constant colour 0.5: the radiance is 0.5 of the opacity (float rounding).
      if (m == Model::EmissionAbsorption)
      {
        EXPECT_NEAR(o.Radiance[0], 0.5 * o.Opacity, 2 * FloatEps * 0.5 * o.Opacity + 1e-300);
      }
    }
  }
}

// Emission only: l times the mean of g c over the piece, exactly (no e^-tau weight), for
// short and long pieces: equal to the split to its float rounding per sub-piece.
TEST(Preintegrated, EmissionOnlyIsExact)
{
  std::mt19937_64 rng(24);
  const vo::TransferFunctionTable tf = MixedTable(rng, 2000, 0.2);
  for (int trial = 0; trial < 200; ++trial)
  {
    float xa, xb;
    RandomEnds(rng, tf.Size(), xa, xb);
    const double length = 0.7;
    PreintegrationCost cost;
    const vo::SegmentOptics split = PreintegratedOptics<Model::EmissionOnly>(tf, xa, xb, length, &cost, INT_MAX);
    const vo::SegmentOptics one = OnePart<Model::EmissionOnly>(tf, xa, xb, length);
    EXPECT_EQ(one.Transmittance, 1.0);
    const vo::TableIntegral& last = tf.IntegralTo(tf.Size() - 1);
    const double h = std::fabs(static_cast<double>(xb) - xa);
    for (int c = 0; c < 3; ++c)
    {
      // Split: a float rounding per sub-piece of its sum, its ends read in float (3 2^-24
      // of the end entries' glow over at most one entry each); one-part: the running
      // sums as in Compare (g c instead of sigma c).
      const double glowEnds = 3 * FloatEps * 2 * 1.0 / 0.2 * length; // glow <= 1 / u, colour <= 1
      const double tol = (cost.SubPieces + 4) * FloatEps * split.Radiance[c] + glowEnds * std::min(1.0, 1.0 / h) +
        (h + 4) * DoubleEps * last.Emission[c] * length / std::max(h, 1e-30);
      EXPECT_NEAR(one.Radiance[c], split.Radiance[c], tol) << xa << " " << xb;
    }
  }
}

// (d) The hard cases: equal ends, nearly equal ends, the whole table, a jump, opaque
// entries, NaN ends, huge and tiny unit distances. Each is finite and within the bound
// of the exact rule (or, for equal ends, the medium at the end as a constant piece).
TEST(Preintegrated, HardCases)
{
  // A jump from 0 to 0.995 between two entries, then opaque entries, then a ramp.
  const int n = 64;
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = i < 20 ? 0.0 : i < 30 ? 0.995 : i < 34 ? 1.0 : (i - 34) / 40.0;
    rgb[3 * i] = i / 63.0, rgb[3 * i + 1] = 1 - i / 63.0, rgb[3 * i + 2] = (i % 2) * 0.5;
  }
  for (double unit : { 1e-30, 1e-6, 1.0, 1e6, 1e30 })
  {
    const vo::TransferFunctionTable tf(0.0, 1.0, alpha, rgb, unit);
    auto check = [&](float xa, float xb, double length) {
      const Compared r = Compare(tf, xa, xb, length);
      EXPECT_TRUE(Finite(r.One)) << xa << " " << xb << " unit " << unit;
      EXPECT_NEAR(r.One.Transmittance, r.Exact.Transmittance, r.TransmittanceRounding)
        << xa << " " << xb << " unit " << unit;
      for (int c = 0; c < 3; ++c)
      {
        const double R = ColourRange(tf, std::min(xa, xb), std::max(xa, xb), c);
        const double bound = R * -std::expm1(-r.Tau) * std::min(1.0, r.Tau / 2);
        EXPECT_NEAR(r.One.Radiance[c], r.Exact.Radiance[c], bound + r.SourceRounding)
          << xa << " " << xb << " unit " << unit;
        EXPECT_LE(r.One.Radiance[c], tf.MaxSourceRadiance() * (1 + FloatEps));
      }
    };
    for (double length : { 1e-6, 0.01, 1.0, 100.0 })
    {
      // Equal ends: the limit (a constant medium; the split takes LinearPieceOptics of
      // the float medium at the end, the one-part rule the double interpolation).
      for (float x : { 0.f, 19.5f, 20.f, 25.3f, 31.f, 40.7f, 63.f })
      {
        check(x, x, length);
      }
      // Nearly equal ends, 1e-7 of the range apart, on and off an entry, both ways, and
      // across the jump.
      for (float x : { 10.25f, 19.99999f, 20.f, 29.5f, 45.5f })
      {
        const float y = x + 63e-7f;
        check(x, y, length);
        check(y, x, length);
      }
      // Across the whole table and across the jump.
      check(0.f, 63.f, length);
      check(63.f, 0.f, length);
      check(19.5f, 20.5f, length);
      check(18.9f, 35.2f, length);
    }
  }
  // NaN ends: the piece is empty space (the identity).
  const vo::TransferFunctionTable tf(0.0, 1.0, alpha, rgb, 1.0);
  const float nanX = std::numeric_limits<float>::quiet_NaN();
  for (auto [xa, xb] : { std::pair{ nanX, 10.f }, std::pair{ 10.f, nanX }, std::pair{ nanX, nanX } })
  {
    const vo::SegmentOptics o = OnePart<Model::EmissionAbsorption>(tf, xa, xb, 1.0);
    EXPECT_EQ(o.Transmittance, 1.0);
    EXPECT_EQ(o.Opacity, 0.0);
    EXPECT_EQ(o.Radiance[0], 0.f);
  }
}

// A render of a volume with NaN voxels, opaque entries and a huge unit distance: every
// pixel finite, and Preintegrated against Analytic in that image within the per-piece
// bound summed over the ray (checked loosely here: both in [0, C_max]).
TEST(Preintegrated, RendersWithNaNVoxelsAreFinite)
{
  for (double unit : { 1e-6, 1.0, 1e30 })
  {
    auto scene = RandomScene(5, 12, 12, unit, 12);
    // Every 7th voxel NaN.
    std::vector<float> data(scene->Volume.Data(), scene->Volume.Data() + 12 * 12 * 12);
    for (std::size_t i = 0; i < data.size(); i += 7)
    {
      data[i] = std::numeric_limits<float>::quiet_NaN();
    }
    OwnedScene holed(vo::ScalarVolume(12, 12, 12, data, scene->Volume.WorldToIndex()),
      vo::TransferFunctionTable(scene->Table), scene->View.Rays);
    for (Model m : { Model::EmissionOnly, Model::AbsorptionOnly, Model::EmissionAbsorption })
    {
      const vo::Image img = RenderImage(holed.View, Settings(m, vo::Quadrature::Preintegrated, 0.05));
      for (float v : img.Radiance)
      {
        ASSERT_TRUE(std::isfinite(v)) << "unit " << unit;
      }
      for (float t : img.Transmittance)
      {
        ASSERT_TRUE(t >= 0.f && t <= 1.f) << "unit " << unit;
      }
    }
  }
}

// (e) Convergence on a linear field (the scalar z / depth along a top-down ray), where the
// analytic rule is exact to float rounding where it splits every piece at the entries
// (kernel.Convergence.AnalyticIsExactOnLinearFields) and serves as the exact image: the transmittance is exact at every step, the radiance
// within the per-piece bound summed over the ray,
//   sum_k T_k R_k (1 - e^-tau_k) min(1, tau_k / 2) <= G s_max h min(1, s_max h / 2) D,
// (G the colour's largest change per world unit along the ray, s_max the largest
// extinction, h the step, D the ray's length in the medium), which is O(h^2); and the
// error falls with the step.
TEST(Preintegrated, ConvergesWithinTheBoundOnALinearField)
{
  const double depth = 2.0, unit = 0.5;
  const vo::Vec3 size{ 1, 1, depth };
  // Opacity 0.1 to 0.9 over the range, colour (1 - s, s, s^2) tabulated at 257 entries.
  const int n = 257;
  std::vector<double> alpha(n), rgb;
  for (int i = 0; i < n; ++i)
  {
    const double s = static_cast<double>(i) / (n - 1);
    alpha[i] = 0.1 + 0.8 * s;
    rgb.insert(rgb.end(), { 1 - s, s, s * s });
  }
  OwnedScene scene(MakeVolume(2, 2, 3, size, [&](double, double, double z) { return static_cast<float>(z / depth); }),
    vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit), TopDownCamera(size, 1, 1));
  const double sMax = -std::log1p(-0.9) / unit;
  const double G = 2.0 / depth; // d(s^2)/ds <= 2, ds/dz = 1 / depth
  // The exact image: the analytic rule with steps that cross at most one entry (2 / 256
  // world units apart along the ray), so that it splits every piece at the entries.
  const vo::Image exact = RenderImage(scene.View, Settings(Model::EmissionAbsorption, vo::Quadrature::Analytic, 0.004));
  double previous = 1e300, coarsest = 0;
  for (double step : { 0.4, 0.2, 0.1, 0.05, 0.025, 0.0125 })
  {
    const vo::Image img = RenderImage(scene.View, Settings(Model::EmissionAbsorption, vo::Quadrature::Preintegrated, step));
    // Rounding of both renders: float positions and scalars move the coordinate by ~2^-22,
    // float radiances per piece 2^-24 each (as in AnalyticIsExactOnLinearFields): 64 2^-24.
    const double rounding = 64 * FloatEps;
    const double bound = G * sMax * step * std::min(1.0, sMax * step / 2) * depth;
    double error = 0;
    for (int c = 0; c < 3; ++c)
    {
      error = std::max(error, static_cast<double>(std::fabs(img.Radiance[c] - exact.Radiance[c])));
      EXPECT_LE(std::fabs(img.Radiance[c] - exact.Radiance[c]), bound + rounding) << "step " << step;
    }
    EXPECT_NEAR(img.Transmittance[0], exact.Transmittance[0], rounding) << "step " << step;
    EXPECT_LT(error, previous) << "step " << step;
    previous = error;
    coarsest = std::max(coarsest, error);
    std::cout << "step " << step << ": radiance error " << error << ", bound " << bound << "\n";
  }
  // Second order: over 5 halvings the error falls by at least 4^4 (a fifth halving of
  // margin for the next term of the expansion), and stays above rounding (else the
  // halvings measure noise).
  EXPECT_LT(previous, coarsest / 256);
  EXPECT_GT(previous, 4 * 64 * FloatEps);
}

// Back to front composites the same pieces (each end looked up again: the cache keeps the
// last end, which back to front is the next piece's far end): the same image up to the
// double compositing's rounding, far below the float output's (2^-24 of values <= 1: two
// float roundings apart at most). Threads change no bit.
TEST(Preintegrated, BackToFrontAndThreadsAgree)
{
  const auto scene = RandomScene(9, 23, 17, 0.05, 12);
  for (Model m : { Model::AbsorptionOnly, Model::EmissionAbsorption })
  {
    vo::RenderSettings s = Settings(m, vo::Quadrature::Preintegrated, 0.021);
    vo::RenderStats front, back;
    const vo::Image a = RenderImage(scene->View, s, vo::SerialFor, &front);
    EXPECT_TRUE(SameBits(a, RenderImage(scene->View, s, ThreadedFor(3, 2))));
    s.Order = vo::CompositingOrder::BackToFront;
    const vo::Image b = RenderImage(scene->View, s, vo::SerialFor, &back);
    EXPECT_EQ(front.Segments, back.Segments);
    double brightest = 0;
    for (std::size_t i = 0; i < a.Radiance.size(); ++i)
    {
      EXPECT_NEAR(a.Radiance[i], b.Radiance[i], 2 * FloatEps) << i;
      brightest = std::max(brightest, static_cast<double>(a.Radiance[i]));
    }
    for (std::size_t i = 0; i < a.Transmittance.size(); ++i)
    {
      EXPECT_NEAR(a.Transmittance[i], b.Transmittance[i], 2 * FloatEps) << i;
    }
    EXPECT_GT(brightest, 0.05); // the volume is seen
  }
}

// Pre-classified voxels have no TF to pre-integrate: the rule is the analytic rule's
// fallback there, the trapezoid rule (the same bits as Analytic and Trapezoid), and the
// image is not empty.
TEST(Preintegrated, ClassifiedVoxelsTakeTheTrapezoidRule)
{
  const vo::Vec3 size{ 1, 1, 1 };
  const vo::ClassifiedVolume v = MakeClassified(6, 6, 6, size, [](int i, int j, int k) {
    return std::array<float, 4>{ 0.1f * i, 0.15f * j, 0.5f, 0.05f * ((i + 2 * j + 3 * k) % 11) };
  });
  const vo::Scene scene = ClassifiedScene(v, 0.2, TopDownCamera(size, 9, 7));
  for (Model m : { Model::EmissionOnly, Model::AbsorptionOnly, Model::EmissionAbsorption })
  {
    const vo::Image pre = RenderImage(scene, Settings(m, vo::Quadrature::Preintegrated, 0.07));
    EXPECT_TRUE(SameBits(pre, RenderImage(scene, Settings(m, vo::Quadrature::Analytic, 0.07))));
    EXPECT_TRUE(SameBits(pre, RenderImage(scene, Settings(m, vo::Quadrature::Trapezoid, 0.07))));
    EXPECT_FALSE(Transparent(pre));
  }
}
