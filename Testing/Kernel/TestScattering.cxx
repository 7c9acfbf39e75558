// The scattering optical models: the majorant grid, delta and ratio tracking, single
// scattering against the backlit-slab closed form, multiple scattering against the white
// and grey furnaces, convergence as N^-1/2, and the determinism contracts.
#include "KernelScenes.h"

#include "src/Majorant.h"
#include "vo/Phase.h"
#include "vo/Sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace
{

using vo_test::MakeVolume;
using vo_test::OwnedScene;

/// The opacity over unit distance u of extinction sigma (the inverse of the table's
/// sigma = -log1p(-alpha) / u).
double OpacityOf(double sigma, double unit)
{
  return -std::expm1(-sigma * unit);
}

// ---------------------------------------------------------------------------------------
// Majorant grid

TEST(MajorantGrid, NeverBelowTheExtinctionOnAnyRay)
{
  // Random fields (some NaN points) and random non-monotonic TFs, both interpolants: the
  // extinction at random points of every segment the grid walk gives is at most its mu.
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial)
  {
    const int n = 5 + trial % 4 * 7; // 5 .. 26 points: one to four blocks per axis
    std::vector<float> values(static_cast<std::size_t>(n) * n * n);
    for (float& v : values)
    {
      v = u(rng) < 0.01 ? NAN : static_cast<float>(4.0 * u(rng) - 1.0);
    }
    vo::Mat4 w2i;
    for (int a = 0; a < 3; ++a)
    {
      w2i(a, a) = 1.0 / (0.5 + u(rng));
    }
    const vo::ScalarVolume volume(n, n, n, values, w2i);
    std::vector<double> alpha(3 + trial), rgb(3 * alpha.size(), 0.5);
    for (double& a : alpha)
    {
      a = u(rng) < 0.3 ? 0.0 : u(rng);
    }
    const vo::TransferFunctionTable tf(-0.5, 2.5, alpha, rgb, 0.3 + u(rng));
    const vo::detail::MajorantGrid grid(volume, tf);
    for (int ray = 0; ray < 200; ++ray)
    {
      const vo::Vec3 o{ -1.0, (n - 1) * u(rng), (n - 1) * u(rng) };
      const vo::Vec3 target{ n * 1.0, (n - 1) * u(rng), (n - 1) * u(rng) };
      const vo::Vec3 d = target - o;
      double t0 = 0, t1 = 1e9;
      if (!vo::ClipToBox(o, d, { 0, 0, 0 }, volume.IndexBoxMax(), t0, t1))
      {
        continue;
      }
      vo::detail::MajorantSegments segments(grid, o, d, t0, t1);
      for (vo::detail::MajorantSegment s; segments.Next(s);)
      {
        for (int k = 0; k <= 8; ++k)
        {
          const double t = s.T0 + (s.T1 - s.T0) * k / 8.0;
          const float p[3] = { static_cast<float>(o.x + t * d.x), static_cast<float>(o.y + t * d.y),
            static_cast<float>(o.z + t * d.z) };
          const double trilinear = tf.Lookup(volume.Scalar<vo::Interpolation::Trilinear>(p)).Extinction;
          const double nearest = tf.Lookup(volume.Scalar<vo::Interpolation::Nearest>(p)).Extinction;
          ASSERT_LE(trilinear, s.Mu) << "trial " << trial;
          ASSERT_LE(nearest, s.Mu) << "trial " << trial;
        }
      }
    }
  }
}

TEST(MajorantGrid, EmptyWhereTheTransferFunctionIsTransparent)
{
  // Scalars 0 in one half, 1 in the other; the TF is transparent below 0.5: the blocks of
  // the zero half have mu = 0 (so they are skipped), the others mu >= sigma(1).
  const vo::ScalarVolume volume =
    MakeVolume(33, 9, 9, { 32, 8, 8 }, [](double x, double, double) { return x < 15.5 ? 0.f : 1.f; });
  const vo::TransferFunctionTable tf(0.0, 1.0, { 0, 0, 0, 0.5, 0.5 }, std::vector<double>(15, 1.0), 1.0);
  const vo::detail::MajorantGrid grid(volume, tf);
  EXPECT_EQ(grid.At(0, 0, 0), 0.f);
  EXPECT_GE(grid.At(3, 0, 0), tf.Entry(4).Extinction);
}

// ---------------------------------------------------------------------------------------
// Delta and ratio tracking on a ray of linear extinction sigma(t) = a + b t, t in [0, D]:
// T = exp(-(a D + b D^2 / 2)).

struct TrackingEstimate
{
  double Mean, StdError;
};

template <class Majorant, class Sigma>
TrackingEstimate Track(bool delta, const Majorant& majorant, vo::Vec3 o, vo::Vec3 d, double t0,
  double t1, Sigma sigma, int n, std::uint32_t seed)
{
  const std::vector<vo::detail::RayRange> ranges{ { t0, t1 } };
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i)
  {
    vo::PixelSampler random(seed, 0, i);
    const double x = delta
      ? (vo::detail::DeltaTrack(majorant, o, d, ranges, random, sigma) < INFINITY ? 0.0 : 1.0)
      : vo::detail::RatioTrack(majorant, o, d, ranges, random, sigma);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  return { mean, std::sqrt(std::max(sum2 / n - mean * mean, 0.0) / (n - 1)) };
}

TEST(Tracking, DeltaAndRatioTrackingMatchLinearExtinction)
{
  const double a = 0.4, b = 0.6, D = 2.0; // sigma from 0.4 to 1.6, tau = 1.6
  const double exact = std::exp(-(a * D + b * D * D / 2));
  auto sigma = [&](double t) { return a + b * t; };
  const vo::detail::ConstantMajorant majorant{ a + b * D };
  const int n = 100000;
  for (bool delta : { true, false })
  {
    const TrackingEstimate e = Track(delta, majorant, {}, {}, 0.0, D, sigma, n, 1);
    EXPECT_NEAR(e.Mean, exact, 4 * e.StdError) << (delta ? "delta" : "ratio");
  }
  // The same through the renderer's own majorant grid: a volume whose scalar is z and a
  // two-entry TF, so sigma_t is linear along a ray up the z axis.
  const double unit = 1.0;
  const vo::ScalarVolume volume =
    MakeVolume(3, 3, 17, { 1, 1, D }, [](double, double, double z) { return static_cast<float>(z); });
  const vo::TransferFunctionTable tf(
    0.0, D, { OpacityOf(a, unit), OpacityOf(a + b * D, unit) }, std::vector<double>(6, 1.0), unit);
  const vo::detail::MajorantGrid grid(volume, tf);
  const vo::Vec3 o{ 1, 1, 0 }, d{ 0, 0, 16 / D }; // index space: t in world units
  auto gridSigma = [&](double t) {
    const float p[3] = { 1.f, 1.f, static_cast<float>(t * 16 / D) };
    return tf.Lookup(volume.Scalar<vo::Interpolation::Trilinear>(p)).Extinction;
  };
  // Extinction is stored in float: tau off by < 1e-6 relative, far below 4 SE (~1.5e-3).
  for (bool delta : { true, false })
  {
    const TrackingEstimate e = Track(delta, grid, o, d, 0.0, D, gridSigma, n, 2);
    EXPECT_NEAR(e.Mean, exact, 4 * e.StdError) << (delta ? "delta (grid)" : "ratio (grid)");
  }
}

TEST(Tracking, LowMajorantBiasesDeltaTrackingButNotRatioTracking)
{
  // A majorant at half the largest extinction: delta tracking treats sigma > mu as
  // sigma = mu (a real collision at every tentative one) and so overestimates T; ratio
  // tracking stays unbiased (its factors go negative, the variance grows).
  const double a = 0.4, b = 0.6, D = 2.0;
  const double exact = std::exp(-(a * D + b * D * D / 2));
  auto sigma = [&](double t) { return a + b * t; };
  const vo::detail::ConstantMajorant low{ 0.5 * (a + b * D) };
  const int n = 100000;
  const TrackingEstimate delta = Track(true, low, {}, {}, 0.0, D, sigma, n, 3);
  const TrackingEstimate ratio = Track(false, low, {}, {}, 0.0, D, sigma, n, 4);
  // Delta tracking here estimates exp(-integral of min(sigma, mu)) = exp(-1.13) = 0.32
  // instead of 0.20: a bias of about 80 standard errors.
  EXPECT_GT(delta.Mean - exact, 20 * delta.StdError);
  EXPECT_NEAR(ratio.Mean, exact, 4 * ratio.StdError);
}

// ---------------------------------------------------------------------------------------
// Single scattering: a homogeneous slab of thickness D, albedo omega, a directional light
// of irradiance E behind it, looking straight at the light. With shadows,
// L = omega p(0) E tau e^-tau; without, L = omega p(0) E (1 - e^-tau), where
// p(0) = (1 + g) / (4 pi (1 - g)^2) (numerics.md).

struct Slab
{
  std::unique_ptr<OwnedScene> Owned;
  double Albedo[3] = { 0.8, 0.5, 0.2 };
};

/// A slab [0, 4] x [0, 4] x [0, D] of optical depth tau, seen from below (the camera looks
/// up +z) by a parallel camera, lit by a directional light travelling down -z.
Slab BacklitSlab(double tau, double g, double irradiance)
{
  const double D = 2.0, unit = 1.0;
  Slab slab;
  const std::vector<double> rgb(slab.Albedo, slab.Albedo + 3);
  const vo::Vec3 size{ 4, 4, D };
  slab.Owned = std::make_unique<OwnedScene>(
    MakeVolume(2, 2, 2, size, [](double, double, double) { return 0.5f; }),
    vo_test::ConstantTable(OpacityOf(tau / D, unit), rgb, unit),
    vo::PixelRays::LookAt({ 2, 2, -10 }, { 2, 2, 0 }, { 0, 1, 0 }, 30, true, 0.5, 1.0, 30.0, 3, 3));
  vo::Light light;
  light.Direction = { 0, 0, -1 };
  light.Irradiance[0] = light.Irradiance[1] = light.Irradiance[2] = irradiance;
  slab.Owned->View.Lights = { light };
  slab.Owned->View.PhaseAnisotropy = g;
  return slab;
}

vo::RenderSettings SlabSettings(vo::OpticalModel model, double step)
{
  vo::RenderSettings s;
  s.Model = model;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0; // the thick slab's answer is below any useful cutoff
  return s;
}

TEST(SingleScattering, BacklitSlabClosedForms)
{
  const double E = 2.0, step = 0.01;
  for (double g : { -0.9, 0.0, 0.9 })
  {
    const double p0 = (1 + g) / (4 * vo::Pi * (1 - g) * (1 - g));
    for (double tau : { 0.01, 1.0, 10.0 })
    {
      const Slab slab = BacklitSlab(tau, g, E);
      const double sigma = tau / 2.0;
      // Without shadows the pieces telescope to 1 - e^-tau exactly: only float rounding
      // (the extinction and the stored radiance, a few 1e-7 relative). With shadows each
      // piece of length l gives 2 sinh(sigma l / 2) / (sigma l) times its exact share
      // (midpoint rule): relative error at most (sigma step)^2 / 24 (1 + 1e-2).
      const double x = sigma * step;
      const double tolShadows = x * x / 24 * 1.01 + 1e-6, tolNone = 1e-6;
      const vo::Image off =
        vo_test::RenderImage(slab.Owned->View, SlabSettings(vo::OpticalModel::SingleScattering, step));
      const vo::Image on = vo_test::RenderImage(
        slab.Owned->View, SlabSettings(vo::OpticalModel::SingleScatteringShadows, step));
      ASSERT_EQ(off.Width, 3);
      for (int c = 0; c < 3; ++c)
      {
        const double omegaPE = slab.Albedo[c] * p0 * E;
        const double withShadows = omegaPE * tau * std::exp(-tau);
        const double without = omegaPE * -std::expm1(-tau);
        const int centre = 4; // pixel (1, 1)
        EXPECT_NEAR(off.Radiance[4 * centre + c], without, tolNone * without) << g << " " << tau;
        EXPECT_NEAR(on.Radiance[4 * centre + c], withShadows, tolShadows * withShadows) << g << " " << tau;
        EXPECT_NEAR(on.Transmittance[centre], std::exp(-tau), 1e-6 * std::exp(-tau));
        if (tau < 0.1)
        {
          // Optically thin: the shadows change the result only at first order in tau.
          EXPECT_LT(std::fabs(on.Radiance[4 * centre + c] / off.Radiance[4 * centre + c] - 1), tau);
        }
        else if (tau > 5)
        {
          // Thick: the shadowed slab is far darker (tau e^-tau / (1 - e^-tau) = 4.5e-4).
          EXPECT_LT(on.Radiance[4 * centre + c], 1e-3 * off.Radiance[4 * centre + c]);
        }
      }
    }
  }
}

TEST(SingleScattering, ClippedMediumIsVacuumForShadowRaysToo)
{
  // A clip plane keeping z < D / 2 of the backlit slab (the light comes from z > D): the
  // clipped half is vacuum for the shadow rays as well, so the image is the closed form of
  // a slab of half the optical depth, with the same tolerance as BacklitSlabClosedForms.
  const double E = 2.0, step = 0.01, tau = 4.0;
  Slab slab = BacklitSlab(tau, 0.0, E);
  slab.Owned->View.Clip.Planes.push_back({ { 0, 0, 1.0 }, { 0, 0, -1 } });
  const vo::Image on = vo_test::RenderImage(
    slab.Owned->View, SlabSettings(vo::OpticalModel::SingleScatteringShadows, step));
  const double half = tau / 2, sigma = tau / 2.0, x = sigma * step;
  for (int c = 0; c < 3; ++c)
  {
    const double expected = slab.Albedo[c] * vo::InverseFourPi * E * half * std::exp(-half);
    EXPECT_NEAR(on.Radiance[4 * 4 + c], expected, (x * x / 24 * 1.01 + 1e-6) * expected);
  }
}

TEST(SingleScattering, PhongShadingWithGradientNormals)
{
  // The backlit slab's geometry, but the scalar rises with z (normal -z, towards the eye,
  // exact for a linear field) and the TF is constant; a directional light on the eye's side
  // at theta = 30 degrees off the normal. Shade on replaces the phase function by Phong:
  // source = omega (Ka B + Kd cos(theta) E) + Ks cos(theta / 2)^p E (the half vector is
  // theta / 2 off the normal). Without shadows L = source (1 - e^-tau) (telescoping: float
  // rounding only, 1e-5). With shadow rays the lit part is attenuated by e^(-sigma z / cos):
  // L = omega Ka B (1 - e^-tau) + S_lit (1 - e^(-tau k)) / k, k = 1 + 1 / cos(theta), to the
  // midpoint rule's (k sigma h)^2 / 24 (each view piece sees an exponential of rate k sigma).
  const double D = 2.0, tau = 1.5, sigma = tau / D, E = 2.0, step = 0.01, theta = vo::Pi / 6;
  const double albedo[3] = { 0.8, 0.5, 0.2 }, B = 0.25;
  const vo::Vec3 size{ 4, 4, D };
  OwnedScene slab(MakeVolume(2, 2, 9, size, [&](double, double, double z) { return static_cast<float>(z / D); }),
    vo_test::ConstantTable(OpacityOf(sigma, 1.0), { albedo[0], albedo[1], albedo[2] }, 1.0),
    vo::PixelRays::LookAt({ 2, 2, -10 }, { 2, 2, 0 }, { 0, 1, 0 }, 30, true, 0.5, 1.0, 30.0, 3, 3));
  vo::Light light;
  light.Direction = { -std::sin(theta), 0, std::cos(theta) }; // travels up, away from the eye
  light.Irradiance[0] = light.Irradiance[1] = light.Irradiance[2] = E;
  slab.View.Lights = { light };
  for (double& b : slab.View.BackgroundRadiance)
  {
    b = B;
  }
  vo::RenderSettings s = SlabSettings(vo::OpticalModel::SingleScattering, step);
  s.Scattering.Shading.Enabled = true;
  const vo::PhongShading& ph = s.Scattering.Shading;
  const vo::Image off = vo_test::RenderImage(slab.View, s);
  s.Model = vo::OpticalModel::SingleScatteringShadows;
  const vo::Image on = vo_test::RenderImage(slab.View, s);
  const double k = 1 + 1 / std::cos(theta), x = k * sigma * step;
  for (int c = 0; c < 3; ++c)
  {
    const double ambient = albedo[c] * ph.Ambient * B;
    const double lit = albedo[c] * ph.Diffuse * std::cos(theta) * E +
      ph.Specular * std::pow(std::cos(theta / 2), ph.SpecularPower) * E;
    const double unshadowed = (ambient + lit) * -std::expm1(-tau);
    EXPECT_NEAR(off.Radiance[4 * 4 + c], unshadowed, 1e-5 * unshadowed) << c;
    const double shadowed = ambient * -std::expm1(-tau) + lit * -std::expm1(-tau * k) / k;
    EXPECT_NEAR(on.Radiance[4 * 4 + c], shadowed, (x * x / 24 * 1.01 + 1e-5) * shadowed) << c;
  }
  // A light behind the surface (n . l < 0) adds nothing but the ambient term.
  slab.View.Lights[0].Direction = { 0, 0, -1 };
  s.Model = vo::OpticalModel::SingleScattering;
  const vo::Image behind = vo_test::RenderImage(slab.View, s);
  EXPECT_NEAR(behind.Radiance[4 * 4], albedo[0] * ph.Ambient * B * -std::expm1(-tau), 1e-6);
}

TEST(SingleScattering, LightVolumeAgainstShadowRays)
{
  // The light volume interpolates T = e^(-sigma (D - z)) linearly between lattice points
  // Delta apart: the interpolant of a convex function lies above it, by a factor of at most
  // cosh(sigma Delta / 2) (at a cell's middle). So the light-volume radiance lies between
  // the shadow rays' and that factor times it (plus float rounding, 1e-6 relative). The
  // slab's 2-point volume gets the minimum lattice, 9 points: Delta = D / 8.
  const double E = 2.0, step = 0.01, D = 2.0, delta = D / 8;
  for (double tau : { 0.01, 1.0, 10.0 })
  {
    Slab slab = BacklitSlab(tau, 0.5, E);
    vo::RenderSettings s = SlabSettings(vo::OpticalModel::SingleScatteringShadows, step);
    const vo::Image rays = vo_test::RenderImage(slab.Owned->View, s);
    s.Scattering.Shadows = vo::ShadowMethod::LightVolume;
    vo::LightVolumeCache cache;
    slab.Owned->View.LightVolumes = &cache;
    const vo::Image volume = vo_test::RenderImage(slab.Owned->View, s);
    const double bound = std::cosh(tau / D * delta / 2);
    for (int c = 0; c < 3; ++c)
    {
      const double r = rays.Radiance[4 * 4 + c], v = volume.Radiance[4 * 4 + c];
      EXPECT_GE(v, r * (1 - 1e-6)) << tau;
      EXPECT_LE(v, r * bound * (1 + 1e-6)) << tau;
    }
    // Computed once: a second render, or a change of irradiance only, reuses it; a new
    // light direction or extinction recomputes it.
    EXPECT_EQ(cache.Builds(), 1);
    vo_test::RenderImage(slab.Owned->View, s);
    slab.Owned->View.Lights[0].Irradiance[1] = 5;
    vo_test::RenderImage(slab.Owned->View, s);
    EXPECT_EQ(cache.Builds(), 1);
    slab.Owned->View.Lights[0].Direction = { 0.1, 0, -1 };
    vo_test::RenderImage(slab.Owned->View, s);
    EXPECT_EQ(cache.Builds(), 2);
    slab.Owned->Table = vo_test::ConstantTable(OpacityOf(0.1, 1.0), { 0.5, 0.5, 0.5 }, 1.0);
    vo_test::RenderImage(slab.Owned->View, s);
    EXPECT_EQ(cache.Builds(), 3);
  }
}

TEST(SingleScattering, SwitchedOffEffectsChangeNoBit)
{
  // A light of zero irradiance, and lights or scattering settings in a scene rendered with
  // an emission-absorption model, change no bit.
  Slab slab = BacklitSlab(1.0, 0.5, 2.0);
  vo::Scene& scene = slab.Owned->View;
  const vo::RenderSettings s = SlabSettings(vo::OpticalModel::SingleScatteringShadows, 0.05);
  const vo::Image one = vo_test::RenderImage(scene, s);
  vo::Light dark;
  dark.Irradiance[0] = dark.Irradiance[1] = dark.Irradiance[2] = 0;
  scene.Lights.push_back(dark);
  EXPECT_TRUE(vo_test::SameBits(one, vo_test::RenderImage(scene, s)));

  vo::RenderSettings ea = s;
  ea.Model = vo::OpticalModel::EmissionAbsorption;
  const vo::Image withLights = vo_test::RenderImage(scene, ea);
  scene.Lights.clear();
  scene.PhaseAnisotropy = 0;
  ea.Scattering = {};
  EXPECT_TRUE(vo_test::SameBits(withLights, vo_test::RenderImage(scene, ea)));
}

TEST(SingleScattering, RefusesAlbedoAboveOneAndPreclassifiedVoxels)
{
  const vo::Vec3 size{ 1, 1, 1 };
  OwnedScene bright(MakeVolume(2, 2, 2, size, [](double, double, double) { return 0.5f; }),
    vo_test::ConstantTable(0.5, { 1.5, 0.5, 0.5 }, 1.0), vo_test::TopDownCamera(size, 2, 2));
  vo::RenderSettings s;
  s.Model = vo::OpticalModel::SingleScattering;
  EXPECT_NE(vo::Validate(bright.View, s).find("albedo"), std::string::npos);
  const vo::Image img = vo_test::RenderImage(bright.View, s);
  for (float t : img.Transmittance)
  {
    EXPECT_EQ(t, 1.f); // a defined, transparent result
  }
  s.Model = vo::OpticalModel::EmissionAbsorption; // the same colours are fine as emission
  EXPECT_EQ(vo::Validate(bright.View, s), "");
}

// ---------------------------------------------------------------------------------------
// Multiple scattering

/// A closed heterogeneous medium (extinction 0.5 .. 3 per world unit everywhere in the
/// box, never zero) under uniform environment radiance, seen in perspective.
std::unique_ptr<OwnedScene> FurnaceScene(double albedo, int w, int h)
{
  const vo::Vec3 size{ 2, 2, 2 };
  auto field = [](double x, double y, double z) {
    return static_cast<float>(0.5 + 0.5 * std::sin(3 * x) * std::cos(2 * y + z));
  };
  const int n = 17;
  std::vector<double> alpha(n), rgb(3 * n, albedo);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = OpacityOf(0.5 + 2.5 * i / (n - 1.0) * (i % 3 == 0 ? 0.3 : 1.0), 1.0);
  }
  auto scene = std::make_unique<OwnedScene>(MakeVolume(9, 9, 9, size, field),
    vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, 1.0),
    vo::PixelRays::LookAt({ 1.2, 0.8, 6 }, { 1, 1, 1 }, { 0, 1, 0 }, 20, false, 1, 1, 20, w, h));
  scene->View.BackgroundRadiance[0] = 1.0;
  scene->View.BackgroundRadiance[1] = 0.5;
  scene->View.BackgroundRadiance[2] = 0.25;
  scene->View.PhaseAnisotropy = 0.6;
  return scene;
}

/// Renders multiple scattering and checks that every pixel's total radiance
/// RGB + T B equals the environment's B within 4 standard errors (the RGB and T estimates
/// use disjoint random numbers, so their variances add), and the pooled mean within 4 too.
void ExpectFurnace(const vo::Scene& scene, const vo::RenderSettings& s)
{
  vo::RadianceAccumulator acc;
  vo::RenderScatteringSamples(scene, s, acc);
  vo::Image img;
  acc.Write(img);
  ASSERT_EQ(acc.Samples(), static_cast<std::uint32_t>(s.Scattering.SamplesPerPixel));
  const double* B = scene.BackgroundRadiance;
  int hit = 0;
  for (int c = 0; c < 3; ++c)
  {
    double pooled = 0, pooledVar = 0;
    int pixels = 0;
    for (std::size_t p = 0; p < img.Transmittance.size(); ++p)
    {
      if (img.Transmittance[p] == 1.f)
      {
        continue; // missed the box
      }
      const double total = img.Radiance[4 * p + c] + img.Transmittance[p] * B[c];
      const double se = std::hypot(acc.StdError(p, c), B[c] * acc.StdError(p, 3));
      EXPECT_NEAR(total, B[c], 4 * se + 1e-6 * B[c]) << "pixel " << p << " channel " << c;
      pooled += total - B[c];
      pooledVar += se * se;
      ++pixels;
    }
    EXPECT_NEAR(pooled, 0.0, 4 * std::sqrt(pooledVar));
    hit = pixels;
  }
  EXPECT_GT(hit, 8);
}

/// Multiple scattering with n samples per pixel and a seed.
vo::RenderSettings MultipleScatteringSettings(int samples, std::uint32_t seed)
{
  vo::RenderSettings s;
  s.Model = vo::OpticalModel::MultipleScattering;
  s.Scattering.SamplesPerPixel = samples;
  s.Scattering.Seed = seed;
  return s;
}

TEST(MultipleScattering, WhiteFurnace)
{
  const auto scene = FurnaceScene(1.0, 4, 4);
  ExpectFurnace(scene->View, MultipleScatteringSettings(400, 9));
}

TEST(MultipleScattering, GreyFurnace)
{
  // Albedo 1/2: with emission sigma_a B (Kirchhoff) the answer is B again.
  const auto scene = FurnaceScene(0.5, 4, 4);
  vo::RenderSettings s = MultipleScatteringSettings(400, 10);
  for (int c = 0; c < 3; ++c)
  {
    s.Scattering.EmissionRadiance[c] = scene->View.BackgroundRadiance[c];
  }
  ExpectFurnace(scene->View, s);
}

/// A cloud-like scene lit by a directional light and the environment.
std::unique_ptr<OwnedScene> LitCloud(int w, int h)
{
  auto scene = FurnaceScene(0.9, w, h);
  vo::Light sun;
  sun.Direction = { -0.3, -1, -0.2 };
  sun.Irradiance[0] = 3;
  sun.Irradiance[1] = 2.5;
  sun.Irradiance[2] = 2;
  scene->View.Lights = { sun };
  return scene;
}

TEST(MultipleScattering, IndependentOfThreadsAndProgressive)
{
  const auto scene = LitCloud(6, 5);
  vo::RenderSettings s = MultipleScatteringSettings(8, 3);
  const vo::Image serial = vo_test::RenderImage(scene->View, s);
  EXPECT_TRUE(vo_test::SameBits(serial, vo_test::RenderImage(scene->View, s, vo_test::ThreadedFor(3, 1))));
  // Two passes of 4 are the same samples as one of 8 (only the order of the sums differs).
  vo::RadianceAccumulator acc;
  s.Scattering.SamplesPerPixel = 4;
  vo::RenderScatteringSamples(scene->View, s, acc);
  vo::RenderScatteringSamples(scene->View, s, acc);
  vo::Image twice;
  acc.Write(twice);
  EXPECT_EQ(acc.Samples(), 8u);
  for (std::size_t i = 0; i < serial.Radiance.size(); ++i)
  {
    EXPECT_NEAR(twice.Radiance[i], serial.Radiance[i], 1e-6 * (1 + serial.Radiance[i]));
  }
  // Another seed gives another (noisy) image.
  s.Scattering.SamplesPerPixel = 8;
  s.Scattering.Seed = 4;
  EXPECT_FALSE(vo_test::SameBits(serial, vo_test::RenderImage(scene->View, s)));
}

TEST(MultipleScattering, AbortAddsNothing)
{
  const auto scene = LitCloud(4, 16);
  const vo::RenderSettings s = MultipleScatteringSettings(1, 0);
  vo::RadianceAccumulator acc;
  int progress = 0;
  vo::RenderControl control;
  control.Progress = [&](double) { ++progress; };
  control.Abort = [&] { return progress >= 2; };
  const vo::RenderStats stats = vo::RenderScatteringSamples(scene->View, s, acc, vo::SerialFor, control);
  EXPECT_TRUE(stats.Aborted);
  EXPECT_EQ(acc.Samples(), 0u);
  vo::Image img;
  acc.Write(img);
  for (float t : img.Transmittance)
  {
    EXPECT_EQ(t, 1.f);
  }
}

TEST(MultipleScattering, ErrorFallsAsInverseSquareRootOfSamples)
{
  // RMSE against a 16384-sample reference at N = 1, 4, ..., 1024 samples (each its own
  // seed). E[RMSE^2] = s^2 / N + (the reference's own variance), so the reference's
  // variance (from its standard errors) is subtracted. The least-squares slope of
  // log RMSE over log N must be -1/2 within 0.05: with 8 x 8 pixels x 3 channels the RMSE
  // of each N is known to about 1 / sqrt(2 * 192) = 5%, so the slope to about 0.01.
  const auto scene = LitCloud(8, 8);
  vo::RenderSettings s = MultipleScatteringSettings(16384, 1000);
  vo::RadianceAccumulator reference;
  vo::RenderScatteringSamples(scene->View, s, reference, vo_test::ThreadedFor(2, 1));
  vo::Image ref;
  reference.Write(ref);
  double refVariance = 0;
  const std::size_t pixels = ref.Transmittance.size();
  for (std::size_t p = 0; p < pixels; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      refVariance += reference.StdError(p, c) * reference.StdError(p, c);
    }
  }
  refVariance /= 3.0 * pixels;
  std::vector<double> logN, logRmse, relSe;
  for (int n = 1; n <= 1024; n *= 4)
  {
    s.Scattering.SamplesPerPixel = n;
    s.Scattering.Seed = static_cast<std::uint32_t>(n);
    const vo::Image img = vo_test::RenderImage(scene->View, s, vo_test::ThreadedFor(2, 1));
    double sq = 0, sq2 = 0;
    const double m = 3.0 * pixels;
    for (std::size_t p = 0; p < pixels; ++p)
    {
      for (int c = 0; c < 3; ++c)
      {
        const double e = img.Radiance[4 * p + c] - ref.Radiance[4 * p + c];
        sq += e * e;
        sq2 += e * e * e * e;
      }
    }
    const double mse = sq / m - refVariance;
    ASSERT_GT(mse, 0.0);
    // The MSE's own standard error, from the spread of the squared errors (heavy-tailed
    // errors make it larger than the Gaussian sqrt(2 / m)).
    const double seMse = std::sqrt(std::max(sq2 / m - (sq / m) * (sq / m), 0.0) / (m - 1));
    logN.push_back(std::log(double(n)));
    logRmse.push_back(0.5 * std::log(mse));
    relSe.push_back(0.5 * seMse / mse); // of log RMSE
  }
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < logN.size(); ++i)
  {
    mx += logN[i] / logN.size();
    my += logRmse[i] / logN.size();
  }
  double sxy = 0, sxx = 0, slopeVar = 0;
  for (std::size_t i = 0; i < logN.size(); ++i)
  {
    sxy += (logN[i] - mx) * (logRmse[i] - my);
    sxx += (logN[i] - mx) * (logN[i] - mx);
  }
  for (std::size_t i = 0; i < logN.size(); ++i)
  {
    slopeVar += std::pow((logN[i] - mx) / sxx * relSe[i], 2);
  }
  const double slope = sxy / sxx;
  RecordProperty("slope", std::to_string(slope));
  EXPECT_NEAR(slope, -0.5, 0.05) << "slope standard error " << std::sqrt(slopeVar);
  // No plateau: the last step (256 -> 1024 samples) still halves the error, within 4
  // standard errors of the two log RMSEs.
  const std::size_t k = logRmse.size() - 1;
  EXPECT_NEAR(logRmse[k] - logRmse[k - 1], std::log(0.5), 4 * std::hypot(relSe[k], relSe[k - 1]))
    << "slope " << slope;
}

} // namespace
