// The effect plan on 1000 random scenes (issue 10): random volumes and boxes, transfer
// functions, cameras, lights (directional and positional), albedo, phase anisotropy,
// background, full model and target error. OpticalModel AUTO's realised error against the
// converged full model never exceeds the plan's estimate; for Monte Carlo images the
// statement is probabilistic and the tolerance is in standard errors (see below).
#include "KernelScenes.h"

#include "vo/EffectPlan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace
{
using namespace vo_test;

struct RandomCase
{
  std::unique_ptr<OwnedScene> Scene;
  vo::RenderSettings Full; ///< the full model, the image AUTO must reproduce
  double Target = 1e-3;
  double Voxel = 1;       ///< the smallest voxel side, world units
  std::string Summary;    ///< what was drawn, for the failure message
};

RandomCase MakeCase(unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<unsigned>(n)); };
  RandomCase c;
  // The box: 4-8 points per axis over 0.5-1.5 world units per axis.
  const int nx = 4 + pick(5), ny = 4 + pick(5), nz = 4 + pick(5);
  const vo::Vec3 size{ 0.5 + u(rng), 0.5 + u(rng), 0.5 + u(rng) };
  c.Voxel = std::min({ size.x / (nx - 1), size.y / (ny - 1), size.z / (nz - 1) });
  // The field: three Gaussian blobs of random widths, in the box's unit coordinates.
  std::array<double, 12> blob;
  for (int i = 0; i < 3; ++i)
  {
    blob[4 * i] = u(rng), blob[4 * i + 1] = u(rng), blob[4 * i + 2] = u(rng);
    blob[4 * i + 3] = 3.0 + 30.0 * u(rng);
  }
  auto field = [=](double x, double y, double z) {
    double s = 0;
    for (int i = 0; i < 3; ++i)
    {
      const double dx = x / size.x - blob[4 * i], dy = y / size.y - blob[4 * i + 1],
                   dz = z / size.z - blob[4 * i + 2];
      s += std::exp(-blob[4 * i + 3] * (dx * dx + dy * dy + dz * dz));
    }
    return static_cast<float>(s);
  };
  // The TF: 8-64 entries over a random part of the field's range; the opacity of one of
  // four kinds (the plan's branches: mixed with nearly opaque entries, thin, a smooth ramp,
  // transparent), colours random or all zero (dark).
  const int n = 8 + pick(57);
  const double lo = -0.5 + u(rng), hi = lo + 0.3 + 2.5 * u(rng);
  const int kind = pick(4);
  const bool dark = u(rng) < 0.15;
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    const double x = static_cast<double>(i) / (n - 1);
    alpha[i] = kind == 0 ? (u(rng) < 0.1 ? 0.999 : 0.3 * u(rng))
      : kind == 1        ? 1e-4 * u(rng)
      : kind == 2        ? 0.8 * x * x
                         : (u(rng) < 0.9 ? 0.0 : 0.5 * u(rng));
    for (int ch = 0; ch < 3; ++ch)
    {
      rgb[3 * i + ch] = dark ? 0.0 : u(rng);
    }
  }
  const double unit = 0.02 * std::pow(50.0, u(rng)); // 0.02 to 1 world units
  // The camera: from a random direction, perspective or parallel, 5-8 pixels a side.
  const vo::Vec3 centre{ 0.5 * size.x, 0.5 * size.y, 0.5 * size.z };
  const double radius = 0.5 * Length(size);
  vo::Vec3 dir{ u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5 };
  dir = (1.0 / std::max(Length(dir), 1e-3)) * dir;
  const double distance = radius * (2.5 + 2.0 * u(rng));
  const bool parallel = u(rng) < 0.3;
  const vo::Vec3 up = std::abs(dir.y) < 0.9 ? vo::Vec3{ 0, 1, 0 } : vo::Vec3{ 1, 0, 0 };
  const int w = 5 + pick(4), h = 5 + pick(4);
  const auto rays = vo::PixelRays::LookAt(centre + distance * dir, centre, up, 20.0 + 20.0 * u(rng),
    parallel, radius * (0.6 + 0.6 * u(rng)), distance - 2 * radius, distance + 2 * radius, w, h);
  c.Scene = std::make_unique<OwnedScene>(
    MakeVolume(nx, ny, nz, size, field), vo::TransferFunctionTable(lo, hi, alpha, rgb, unit), rays);
  vo::Scene& view = c.Scene->View;
  // The full model (0-5), lights, phase, background.
  c.Full.Model = static_cast<vo::OpticalModel>(pick(6));
  const int lights = pick(3);
  for (int l = 0; l < lights; ++l)
  {
    vo::Light light;
    vo::Vec3 d{ u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5 };
    d = (1.0 / std::max(Length(d), 1e-3)) * d;
    if (u(rng) < 0.5)
    {
      light.Direction = d;
    }
    else // outside the box's bounding sphere: irradiance at most Irradiance / radius^2
    {
      light.Type = vo::Light::Kind::Positional;
      light.Position = centre + radius * (1.2 + 1.5 * u(rng)) * d;
      light.Direction = -1.0 * d;
    }
    for (double& e : light.Irradiance)
    {
      e = 1.5 * u(rng);
    }
    view.Lights.push_back(light);
  }
  view.PhaseAnisotropy = -0.8 + 1.6 * u(rng);
  const bool background = u(rng) < 0.5;
  for (double& b : view.BackgroundRadiance)
  {
    b = background ? u(rng) : 0.0;
  }
  c.Full.BackgroundRadianceBound = vo::IsScattering(c.Full.Model)
    ? std::max({ 1.0, view.BackgroundRadiance[0], view.BackgroundRadiance[1], view.BackgroundRadiance[2] })
    : (u(rng) < 0.3 ? 0.0 : 1.0);
  const bool single = c.Full.Model == vo::OpticalModel::SingleScattering ||
    c.Full.Model == vo::OpticalModel::SingleScatteringShadows;
  c.Full.Scattering.Shading.Enabled = single && u(rng) < 0.3;
  c.Full.Scattering.Seed = seed;
  c.Target = 1e-3 * std::pow(30.0, u(rng)); // 1e-3 to 3e-2
  std::ostringstream s;
  s << "seed " << seed << ": " << nx << "x" << ny << "x" << nz << " points, TF kind " << kind
    << (dark ? " dark" : "") << ", unit " << unit << ", model " << static_cast<int>(c.Full.Model)
    << ", " << lights << " lights, g " << view.PhaseAnisotropy << ", shading "
    << c.Full.Scattering.Shading.Enabled << ", target " << c.Target << ", " << w << "x" << h
    << (parallel ? " parallel" : " perspective");
  c.Summary = s.str();
  return c;
}

/// Largest error of a displayed channel RGB + T B over B in [0, bg], pixel p (computed
/// here, independently of the plan's own helper).
/// Less the float rounding of the two images' stored values: each within FloatEps
/// relative (double sums rounded once to float), so 2 FloatEps of their magnitudes covers
/// that and the renderers' own rounding (both far below every bound but the tiniest).
double DisplayedError(const vo::Image& a, const vo::Image& b, double bg, std::size_t p)
{
  double worst = 0;
  const double ta = a.Transmittance[p], tb = b.Transmittance[p];
  for (int c = 0; c < 3; ++c)
  {
    const double la = a.Radiance[4 * p + c], lb = b.Radiance[4 * p + c];
    const double rounding = 2 * FloatEps * (std::abs(la) + std::abs(lb) + bg * (ta + tb));
    const double d = std::max(std::abs(la - lb), std::abs(la + bg * ta - (lb + bg * tb)));
    worst = std::max(worst, d - rounding);
  }
  return worst;
}

double DisplayedError(const vo::Image& a, const vo::Image& b, double bg)
{
  double worst = 0;
  for (std::size_t p = 0; p < a.Transmittance.size(); ++p)
  {
    worst = std::max(worst, DisplayedError(a, b, bg, p));
  }
  return worst;
}

/// Per pixel, the largest standard error of a displayed channel (radiance + bg * T).
std::vector<double> DisplayedStdError(const vo::RadianceAccumulator& acc, double bg)
{
  std::vector<double> se(static_cast<std::size_t>(acc.Width()) * acc.Height());
  for (std::size_t p = 0; p < se.size(); ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      se[p] = std::max(se[p], acc.StdError(p, c) + bg * acc.StdError(p, 3));
    }
  }
  return se;
}

/// The error bound of the skipped effect `name` (0 if it was not skipped).
double SkipBound(const vo::EffectPlan& plan, const std::string& name)
{
  for (const vo::PlannedEffect& e : plan.Effects)
  {
    if (e.Name == name && !e.On)
    {
      return e.ErrorBound;
    }
  }
  return 0.0;
}

constexpr int Scenes = 1000;
constexpr int ReferencePaths = 256; // multiple-scattering reference, paths per pixel

TEST(EffectPlanRandom, NoiseQuantileIsTheGaussianQuantile)
{
  // Tabulated two-sided quantiles: 1.959964 (95 %), 2.575829 (99 %).
  EXPECT_NEAR(vo::NoiseQuantile(0.95, 1), 1.959964, 1e-6);
  EXPECT_NEAR(vo::NoiseQuantile(0.99, 1), 2.575829, 1e-6);
  EXPECT_NEAR(vo::NoiseQuantile(0.99, 10), vo::NoiseQuantile(0.999, 1), 1e-9);
}

TEST(EffectPlanRandom, RealisedErrorNeverAboveTheEstimateOn1000Scenes)
{
  int deterministic = 0, monteCarlo = 0, planOverTarget = 0, misses = 0, missesWithoutRange = 0,
      forecastMissed = 0, plannedMcFrames = 0;
  double plannedPaths = 0;
  std::array<int, 6> chosen{};
  for (unsigned seed = 1; seed <= Scenes; ++seed)
  {
    RandomCase c = MakeCase(seed);
    const vo::Scene& scene = c.Scene->View;
    const double bg = c.Full.BackgroundRadianceBound;
    vo::EffectPlanRequest req;
    req.TargetError = c.Target;
    req.MaxSamplesPerPixel = 256; // keeps the test short; the estimate then says so
    vo::EffectPlan plan = vo::PlanEffects(scene, c.Full, req);
    ASSERT_TRUE(plan.EstimatedTotalError >= 0) << c.Summary << "\n" << plan.Describe();
    ++chosen[static_cast<int>(plan.Settings.Model)];
    vo::Image planned;
    vo::RadianceAccumulator plannedSamples;
    const bool plannedMc = plan.Settings.Model == vo::OpticalModel::MultipleScattering;
    if (plannedMc)
    {
      plannedPaths += plan.Settings.Scattering.SamplesPerPixel;
      ++plannedMcFrames;
      vo::RenderScatteringSamples(scene, plan.Settings, plannedSamples);
      plannedSamples.Write(planned);
      vo::SettleNoise(plan, scene, plannedSamples);
    }
    else
    {
      planned = RenderImage(scene, plan.Settings);
      vo::SettleTermination(plan, scene, planned);
    }
    // The plan says when it could not meet the target: at the most samples allowed, or at
    // the finest step tried.
    const std::string why = c.Summary + "\n" + plan.Describe();
    const bool capped = why.find("above its budget") != std::string::npos;
    if (plan.EstimatedTotalError > c.Target * (1 + 1e-12) && !capped)
    {
      // Monte Carlo: the samples were chosen from the pilot's forecast, the settled bound
      // from the render's own samples; the forecast can miss (counted, not a failure).
      ++(plannedMc ? forecastMissed : planOverTarget);
      std::cout << "over the target: " << why;
    }
    const bool full = c.Full.Model != vo::OpticalModel::MultipleScattering;
    if (full || !plannedMc)
    {
      // The converged full model: midpoint, no termination, a quarter of the planned step
      // (at most 1/4 voxel; half of it with shadow rays, whose cost is the square); its own
      // error from step doubling (second order: |I_2h - I_h| / 3) is allowed for. Where
      // multiple scattering was dropped, the converged single scattering with shadows, less
      // the bound of the orders >= 2 dropped (checked against Monte Carlo below).
      vo::RenderSettings ref = c.Full;
      if (!full)
      {
        ref.Model = vo::OpticalModel::SingleScatteringShadows;
      }
      const bool shadowRays = ref.Model == vo::OpticalModel::SingleScatteringShadows;
      ref.Rule = vo::Quadrature::Midpoint;
      ref.EarlyTerminationError = 0;
      ref.SampleDistance = std::min(plan.Settings.SampleDistance / (shadowRays ? 2 : 4), c.Voxel / 4);
      const vo::Image converged = RenderImage(scene, ref);
      ref.SampleDistance *= 2;
      // (First order for Phong-shaded single scattering, whose source has kinks: then the
      // whole change, |I_2h - I_h| / (2^1 - 1).)
      const bool kinked = ref.Scattering.Shading.Enabled && vo::IsScattering(ref.Model);
      const double own = DisplayedError(RenderImage(scene, ref), converged, bg) / (kinked ? 1.0 : 3.0);
      const double err = DisplayedError(planned, converged, bg);
      const double multiple = SkipBound(plan, "multiple scattering");
      EXPECT_LE(err, plan.EstimatedTotalError - (full ? 0.0 : multiple) + own) << why << "\nrealised " << err;
      ++deterministic;
      if (full)
      {
        continue;
      }
    }
    // Multiple scattering: the reference radiance is a Monte Carlo mean (another seed); per
    // pixel the difference's standard error is sqrt(se_planned^2 + se_ref^2). Its view
    // transmittance is not: the ratio-tracking estimate's Russian roulette makes a small T
    // a rare event (all 256 paths can return 0 with a zero spread), so the reference's T is
    // the converged deterministic one (absorption only: the same e^-tau), its own error
    // from step doubling allowed for, as above.
    vo::RenderSettings ref = c.Full;
    ref.Scattering.SamplesPerPixel = ReferencePaths;
    ref.Scattering.Seed = 0x5eed0000u + seed;
    vo::RadianceAccumulator refSamples;
    vo::RenderScatteringSamples(scene, ref, refSamples);
    vo::Image reference;
    refSamples.Write(reference);
    vo::RenderSettings absorption = c.Full;
    absorption.Model = vo::OpticalModel::AbsorptionOnly;
    absorption.EarlyTerminationError = 0;
    absorption.SampleDistance = std::min(plan.Settings.SampleDistance / 4, c.Voxel / 64);
    const vo::Image tau = RenderImage(scene, absorption);
    absorption.SampleDistance *= 2;
    const vo::Image tau2 = RenderImage(scene, absorption);
    double ownT = 0;
    for (std::size_t p = 0; p < tau.Transmittance.size(); ++p)
    {
      reference.Transmittance[p] = tau.Transmittance[p];
      ownT = std::max(ownT, bg * std::abs(double(tau2.Transmittance[p]) - tau.Transmittance[p]) / 3.0);
    }
    // The reference's radiance noise is bounded as the plan bounds its own: the empirical-
    // Bernstein bound with the proven path range, per pixel, at confidence 1 - 1e-3 (its T
    // is deterministic: no background term).
    vo::EffectPlan refPlan;
    refPlan.Settings = ref;
    refPlan.Settings.BackgroundRadianceBound = 0;
    refPlan.NoiseConfidence = 1 - 1e-3;
    vo::SettleNoise(refPlan, scene, refSamples);
    const std::vector<double> seRef = DisplayedStdError(refSamples, 0.0);
    // The planned image's bound per pixel: a deterministic plan's estimate (skips, step,
    // termination; the step's an estimate), a Monte Carlo plan's ErrorEstimate (skips plus
    // its per-pixel noise bound).
    std::vector<double> plannedBound(planned.Transmittance.size(), plan.EstimatedTotalError);
    std::vector<double> sePlanned(planned.Transmittance.size(), 0.0);
    if (plannedMc)
    {
      const std::vector<float> pixel = vo::PixelErrorEstimate(scene, plan, planned);
      sePlanned = DisplayedStdError(plannedSamples, bg);
      for (std::size_t p = 0; p < pixel.size(); ++p)
      {
        plannedBound[p] = pixel[p];
      }
    }
    bool exceeded = false, exceededWithoutRange = false;
    double worstExcess = -1e300; // the largest realised error less its bound, for the log
    for (std::size_t p = 0; p < planned.Transmittance.size(); ++p)
    {
      const double err = DisplayedError(planned, reference, bg, p) - ownT;
      worstExcess = std::max(worstExcess, err - plannedBound[p] - refPlan.PixelNoiseBound[p]);
      exceeded = exceeded || err > plannedBound[p] + refPlan.PixelNoiseBound[p];
      // The same without the range terms: the deviations alone (a Gaussian-like bound).
      const double gaussian = plan.SkippedEffectsBound + (plannedMc ? plan.NoiseDeviations * sePlanned[p] : plannedBound[p]);
      exceededWithoutRange = exceededWithoutRange || err > gaussian + refPlan.NoiseDeviations * seRef[p];
    }
    if (exceeded)
    {
      std::cout << "beyond the bound by " << worstExcess << ": " << why;
    }
    missesWithoutRange += exceededWithoutRange;
    misses += exceeded;
    monteCarlo += 1;
  }
  // A deterministic plan met its target wherever it did not say it could not.
  EXPECT_EQ(planOverTarget, 0);
  // Against a Monte Carlo reference the statement is per frame and probabilistic: a frame
  // misses only if the plan's noise bound fails (probability <= 0.01, its NoiseConfidence)
  // or the reference's does (<= 1e-3), so the misses are at most Binomial(frames, 0.011)
  // in distribution; the allowance is its quantile for a false failure below 1e-4 (the
  // exact tail, summed here).
  const double rate = 0.011;
  int allowance = 0;
  for (double tail = 1; allowance <= monteCarlo; ++allowance)
  {
    // P(X > allowance) = 1 - sum_{k <= allowance} C(n, k) r^k (1 - r)^(n - k)
    double cdf = 0;
    for (int k = 0; k <= allowance; ++k)
    {
      cdf += std::exp(std::lgamma(monteCarlo + 1.0) - std::lgamma(k + 1.0) - std::lgamma(monteCarlo - k + 1.0) +
        k * std::log(rate) + (monteCarlo - k) * std::log1p(-rate));
    }
    tail = 1 - cdf;
    if (tail <= 1e-4)
    {
      break;
    }
  }
  EXPECT_LE(misses, allowance) << misses << " of " << monteCarlo;
  // Without the range terms (the sample deviations alone, as a Gaussian bound would have
  // it) the same frames miss well beyond that: the range term is what covers the paths
  // that rarely reach a light (all of a pixel's paths return 0 with a spread of 0).
  EXPECT_GT(missesWithoutRange, allowance) << missesWithoutRange << " of " << monteCarlo;
  std::cout << "Monte Carlo frames: " << misses << " of " << monteCarlo << " missed (allowed "
            << allowance << "), " << missesWithoutRange << " without the range terms; planned Monte Carlo: "
            << plannedMcFrames << " frames, mean " << (plannedMcFrames ? plannedPaths / plannedMcFrames : 0.0)
            << " paths per pixel\n";
  // Every branch was exercised: each model chosen at least once, both kinds of reference.
  for (int m = 0; m < 6; ++m)
  {
    EXPECT_GT(chosen[m], 0) << "model " << m << " never chosen";
  }
  EXPECT_GT(monteCarlo, 20);
  std::cout << deterministic << " frames against a converged deterministic reference, "
            << monteCarlo << " against a Monte Carlo one (" << misses << " missed), " << forecastMissed
            << " Monte Carlo plans over the target after the render; models chosen:";
  for (int m = 0; m < 6; ++m)
  {
    std::cout << " " << chosen[m];
  }
  std::cout << "\n";
}

} // namespace
