// The random numbers, phase functions and lights of the scattering models: statistical
// tests with fixed seeds, tolerances in standard errors.
#include "vo/Lights.h"
#include "vo/Phase.h"
#include "vo/Sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace
{

/// The chi-square quantile with k degrees of freedom at upper tail probability `alpha`
/// (Wilson-Hilferty: accurate to a few percent for k >= 3, far less than the margin between
/// a correct sampler's statistic and a wrong one's at these sample sizes). z is the normal
/// quantile of alpha.
double ChiSquareQuantile(int k, double z)
{
  const double a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}

/// Pearson's statistic of counts against expected counts, adjacent bins pooled until each
/// expects at least 5 (the usual validity condition); returns the degrees of freedom too.
double ChiSquare(const std::vector<double>& observed, const std::vector<double>& expected, int& dof)
{
  double stat = 0, o = 0, e = 0;
  int bins = 0;
  for (std::size_t i = 0; i < observed.size(); ++i)
  {
    o += observed[i];
    e += expected[i];
    if (e >= 5.0 || i + 1 == observed.size())
    {
      stat += (o - e) * (o - e) / e;
      ++bins;
      o = e = 0;
    }
  }
  dof = bins - 1;
  return stat;
}

// z for an upper tail of 1e-4 per test: with the ~20 chi-square tests here, a correct
// implementation fails one with probability below 0.2% (fixed seeds make it deterministic).
constexpr double ZChi = 3.719;

TEST(ScatteringSampler, ReplaysAnyOrderAndSeparatesKeys)
{
  // The same (seed, pixel, sample, dimension) gives the same number whenever it is asked.
  vo::PixelSampler a(7, 123, 5);
  std::vector<double> forward;
  for (int d = 0; d < 16; ++d)
  {
    forward.push_back(a.Next());
  }
  for (int d = 15; d >= 0; --d)
  {
    EXPECT_EQ(forward[d], vo::CounterUniform(7, 123, 5, d));
  }
  // Another seed, pixel or sample index gives other numbers.
  EXPECT_NE(forward[0], vo::CounterUniform(8, 123, 5, 0));
  EXPECT_NE(forward[0], vo::CounterUniform(7, 124, 5, 0));
  EXPECT_NE(forward[0], vo::CounterUniform(7, 123, 6, 0));
}

TEST(ScatteringSampler, UniformAndUncorrelated)
{
  // 64 bins over [0, 1) for numbers keyed on many pixels, samples and dimensions; and the
  // correlation of neighbouring dimensions, pixels and samples, each within 4 standard
  // errors of 0 (SE = 1 / sqrt(n) for the correlation of independent uniforms).
  const int bins = 64;
  std::vector<double> count(bins, 0.0);
  double sumXY[3] = { 0, 0, 0 };
  int n = 0;
  for (std::uint64_t pixel = 0; pixel < 200; ++pixel)
  {
    for (std::uint32_t sample = 0; sample < 50; ++sample)
    {
      for (std::uint32_t dim = 0; dim < 10; ++dim)
      {
        const double u = vo::CounterUniform(3, pixel, sample, dim);
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        count[static_cast<int>(u * bins)] += 1;
        const double x = u - 0.5;
        sumXY[0] += x * (vo::CounterUniform(3, pixel, sample, dim + 1) - 0.5);
        sumXY[1] += x * (vo::CounterUniform(3, pixel + 1, sample, dim) - 0.5);
        sumXY[2] += x * (vo::CounterUniform(3, pixel, sample + 1, dim) - 0.5);
        ++n;
      }
    }
  }
  int dof = 0;
  const double stat = ChiSquare(count, std::vector<double>(bins, n / double(bins)), dof);
  EXPECT_LT(stat, ChiSquareQuantile(dof, ZChi));
  for (double s : sumXY)
  {
    const double correlation = s / n * 12.0; // Var(u) = 1/12
    EXPECT_LT(std::fabs(correlation), 4.0 / std::sqrt(double(n)));
  }
}

/// The HG cumulative distribution of cos theta, written out here independently of the
/// sampler's inversion: F(mu) = (1 - g^2) / (2g) (1 / sqrt(1 + g^2 - 2 g mu) - 1 / (1 + g)).
double HgCdf(double g, double mu)
{
  if (g == 0)
  {
    return 0.5 * (mu + 1.0);
  }
  return (1 - g * g) / (2 * g) * (1.0 / std::sqrt(1 + g * g - 2 * g * mu) - 1.0 / (1 + g));
}

class HenyeyGreensteinTest : public ::testing::TestWithParam<double>
{
};

TEST_P(HenyeyGreensteinTest, NormalisedOverTheSphere)
{
  // 2 pi times the integral over mu in [-1, 1], by the midpoint rule on 2e5 pieces graded
  // towards the peak (mu = 1 - 2 v^2 or its mirror): the rule's error is below 1e-6 even for
  // |g| = 0.99, whose peak is 0.01 wide.
  const double g = GetParam();
  const vo::HenyeyGreenstein hg(g);
  const int n = 200000;
  double integral = 0;
  for (int i = 0; i < n; ++i)
  {
    const double v0 = double(i) / n, v1 = double(i + 1) / n, v = 0.5 * (v0 + v1);
    const double mu = g >= 0 ? 1 - 2 * v * v : -1 + 2 * v * v;
    integral += 2 * vo::Pi * hg.Density(mu) * 4 * v * (v1 - v0);
  }
  EXPECT_NEAR(integral, 1.0, 1e-6);
  EXPECT_NEAR(hg.MaxDensity(), hg.Density(g >= 0 ? 1.0 : -1.0), 1e-12 * hg.MaxDensity());
}

TEST_P(HenyeyGreensteinTest, SampledMomentsAndDistribution)
{
  const double g = GetParam();
  const vo::HenyeyGreenstein hg(g);
  const int n = 400000;
  const int bins = 100;
  std::vector<double> count(bins, 0.0);
  double s1 = 0, s2 = 0, s4 = 0;
  const vo::Vec3 w = vo::Vec3{ 0.3, -0.5, 0.8 };
  const vo::Vec3 wn = (1.0 / vo::Length(w)) * w;
  for (int i = 0; i < n; ++i)
  {
    const double u1 = vo::CounterUniform(11, 0, i, 0), u2 = vo::CounterUniform(11, 0, i, 1);
    const vo::Vec3 out = hg.Sample(wn, u1, u2);
    ASSERT_NEAR(vo::Length(out), 1.0, 1e-12);
    const double mu = vo::Dot(out, wn);
    ASSERT_NEAR(mu, hg.SampleCosine(u1), 1e-12); // the direction carries the sampled cosine
    s1 += mu;
    s2 += mu * mu;
    s4 += mu * mu * mu * mu;
    count[std::min(bins - 1, static_cast<int>((mu + 1) * 0.5 * bins))] += 1;
  }
  // E[cos] = g and E[cos^2] = (1 + 2 g^2) / 3, within 4 standard errors (sample variances).
  const double m1 = s1 / n, m2 = s2 / n;
  const double se1 = std::sqrt((m2 - m1 * m1) / n), se2 = std::sqrt((s4 / n - m2 * m2) / n);
  EXPECT_NEAR(m1, g, 4 * se1);
  EXPECT_NEAR(m2, (1 + 2 * g * g) / 3, 4 * se2);
  // Chi-square against the closed-form distribution, 100 bins in mu.
  std::vector<double> expected(bins);
  for (int b = 0; b < bins; ++b)
  {
    expected[b] = n * (HgCdf(g, -1 + 2.0 * (b + 1) / bins) - HgCdf(g, -1 + 2.0 * b / bins));
  }
  int dof = 0;
  const double stat = ChiSquare(count, expected, dof);
  EXPECT_LT(stat, ChiSquareQuantile(dof, ZChi)) << "g = " << g << ", dof " << dof;
}

INSTANTIATE_TEST_SUITE_P(Anisotropies, HenyeyGreensteinTest,
  ::testing::Values(-0.99, -0.5, 0.0, 1e-4, 0.5, 0.99));

TEST(HenyeyGreenstein, AzimuthUniformAndFrameOrthonormal)
{
  // The azimuth about w, measured in a frame built here (not the sampler's), is uniform.
  const vo::HenyeyGreenstein hg(0.5);
  const vo::Vec3 ws[] = { { 0, 0, 1 }, { 0, 0, -1 }, { 1, 0, 0 }, { 0.6, 0, -0.8 } };
  for (const vo::Vec3& w : ws)
  {
    vo::Vec3 t, b;
    vo::OrthonormalFrame(w, t, b);
    EXPECT_NEAR(vo::Dot(t, w), 0, 1e-15);
    EXPECT_NEAR(vo::Dot(b, w), 0, 1e-15);
    EXPECT_NEAR(vo::Dot(t, b), 0, 1e-15);
    EXPECT_NEAR(vo::Length(t), 1, 1e-15);
    EXPECT_NEAR(vo::Dot(vo::Cross(t, b), w), 1, 1e-15); // right-handed
    const vo::Vec3 helper = std::fabs(w.x) < 0.9 ? vo::Vec3{ 1, 0, 0 } : vo::Vec3{ 0, 1, 0 };
    vo::Vec3 e1 = helper - vo::Dot(helper, w) * w;
    e1 = (1.0 / vo::Length(e1)) * e1;
    const vo::Vec3 e2 = vo::Cross(w, e1);
    const int bins = 16, n = 64000;
    std::vector<double> count(bins, 0.0);
    for (int i = 0; i < n; ++i)
    {
      const vo::Vec3 out =
        hg.Sample(w, vo::CounterUniform(5, 1, i, 0), vo::CounterUniform(5, 1, i, 1));
      const double phi = std::atan2(vo::Dot(out, e2), vo::Dot(out, e1)) + vo::Pi;
      count[std::min(bins - 1, static_cast<int>(phi / (2 * vo::Pi) * bins))] += 1;
    }
    int dof = 0;
    const double stat = ChiSquare(count, std::vector<double>(bins, n / double(bins)), dof);
    EXPECT_LT(stat, ChiSquareQuantile(dof, ZChi));
  }
}

TEST(HenyeyGreenstein, ForwardMeansOnwards)
{
  // Positive g scatters on in the direction of travel: the density is larger at cos = 1.
  EXPECT_GT(vo::HenyeyGreenstein(0.5).Density(1.0), vo::HenyeyGreenstein(0.5).Density(-1.0));
  EXPECT_DOUBLE_EQ(vo::HenyeyGreenstein(0.0).Density(0.3), vo::InverseFourPi);
  // |g| = 1 is clamped (a delta has no density): finite everywhere.
  EXPECT_TRUE(std::isfinite(vo::HenyeyGreenstein(1.0).Density(1.0)));
  EXPECT_TRUE(std::isfinite(vo::HenyeyGreenstein(1.0).SampleCosine(0.0)));
}

TEST(Lights, DirectionalIrradianceIsIntensityTimesColour)
{
  vo::Light light;
  light.Irradiance[0] = 2.0 * 1.0;
  light.Irradiance[1] = 2.0 * 0.5;
  light.Irradiance[2] = 0.0;
  light.Direction = { 0, 0, -3 };
  vo::LightArrival a;
  ASSERT_TRUE(vo::Arrive(light, { 5, -7, 100 }, a));
  EXPECT_EQ(a.Irradiance[0], 2.0);
  EXPECT_EQ(a.Irradiance[1], 1.0);
  EXPECT_EQ(a.Irradiance[2], 0.0);
  EXPECT_NEAR(a.ToLight.z, 1.0, 1e-15);
  EXPECT_TRUE(std::isinf(a.Distance));
}

TEST(Lights, PositionalFallsOffAsInverseSquareAndHonoursTheCone)
{
  vo::Light light;
  light.Type = vo::Light::Kind::Positional;
  light.Position = { 0, 0, 0 };
  light.Direction = { 0, 0, 1 };
  light.Irradiance[0] = light.Irradiance[1] = light.Irradiance[2] = 8.0;
  vo::LightArrival a;
  ASSERT_TRUE(vo::Arrive(light, { 0, 0, 2 }, a));
  EXPECT_DOUBLE_EQ(a.Irradiance[0], 2.0); // 8 / 2^2
  EXPECT_DOUBLE_EQ(a.Distance, 2.0);
  EXPECT_DOUBLE_EQ(a.ToLight.z, -1.0);
  ASSERT_TRUE(vo::Arrive(light, { 0, 0, -4 }, a)); // no cone: every direction
  EXPECT_DOUBLE_EQ(a.Irradiance[0], 0.5);
  // A 30-degree cone: a point 29 degrees off the axis is lit, 31 degrees is not.
  light.ConeAngleDegrees = 30;
  const double d29 = 29 * vo::Pi / 180, d31 = 31 * vo::Pi / 180;
  EXPECT_TRUE(vo::Arrive(light, { std::sin(d29), 0, std::cos(d29) }, a));
  EXPECT_NEAR(a.Irradiance[0], 8.0, 1e-12);
  EXPECT_FALSE(vo::Arrive(light, { std::sin(d31), 0, std::cos(d31) }, a));
  EXPECT_EQ(a.Irradiance[0], 0.0);
  EXPECT_FALSE(vo::Arrive(light, { 0, 0, -1 }, a)); // behind the spot
  // The spot exponent scales by cos^e inside the cone.
  light.SpotExponent = 2;
  ASSERT_TRUE(vo::Arrive(light, { std::sin(d29), 0, std::cos(d29) }, a));
  EXPECT_NEAR(a.Irradiance[0], 8.0 * std::cos(d29) * std::cos(d29), 1e-12);
  // At the light's own position nothing is defined: no light, no NaN.
  EXPECT_FALSE(vo::Arrive(light, { 0, 0, 0 }, a));
}

} // namespace
