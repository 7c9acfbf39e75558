// The effect plan (vo/EffectPlan.h): designed scenes, one per branch, each checked for the
// decision and for the realised error of the planned render against a converged render of
// the full model; then random scenes.
#include "KernelScenes.h"

#include "vo/EffectPlan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <tuple>

namespace
{
using namespace vo_test;

/// A Gaussian blob on 17^3 points over [0, 1]^3 (voxel 1/16), scalars in (0, 1].
vo::ScalarVolume Blob()
{
  return MakeVolume(17, 17, 17, { 1, 1, 1 }, [](double x, double y, double z) {
    const double r2 = (x - 0.5) * (x - 0.5) + (y - 0.45) * (y - 0.45) + (z - 0.55) * (z - 0.55);
    return static_cast<float>(std::exp(-6.0 * r2));
  });
}

vo::PixelRays Camera(int w = 24, int h = 24)
{
  return vo::PixelRays::LookAt(
    { 0.6, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, w, h);
}

/// A table over [lo, hi] from opacity(s) and a grey colour(s), n entries.
vo::TransferFunctionTable Table(double lo, double hi, int n, double unit,
  const std::function<double(double)>& opacity, const std::function<double(double)>& colour)
{
  std::vector<double> a(n), c(3 * n);
  for (int i = 0; i < n; ++i)
  {
    const double s = lo + (hi - lo) * i / (n - 1);
    a[i] = opacity(s);
    c[3 * i] = c[3 * i + 1] = c[3 * i + 2] = colour(s);
  }
  return vo::TransferFunctionTable(lo, hi, a, c, unit);
}

/// Largest error of a displayed channel RGB + T B, B in [0, bg] (computed here, not by
/// the plan's own helper).
double DisplayedError(const vo::Image& a, const vo::Image& b, double bg)
{
  double worst = 0;
  for (std::size_t p = 0; p < a.Transmittance.size(); ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double d0 = std::abs(double(a.Radiance[4 * p + c]) - b.Radiance[4 * p + c]);
      const double d1 = std::abs(double(a.Radiance[4 * p + c]) + bg * a.Transmittance[p] -
        (double(b.Radiance[4 * p + c]) + bg * b.Transmittance[p]));
      worst = std::max(worst, std::max(d0, d1));
    }
  }
  return worst;
}

struct Reference
{
  vo::Image Image;
  double OwnError = 0; ///< its own error, estimated by step doubling
};

/// The requested model converged: midpoint rule at 1/256 voxel or a quarter of the planned
/// step if that is finer, no termination. Its own error is estimated from the render at
/// twice the step (second order: |I_2h - I_h| / 3) and counted in the tests' allowance, so
/// that the check does not depend on the reference being exact.
Reference Converged(const vo::Scene& scene, vo::OpticalModel model, double step, double bg)
{
  vo::RenderSettings s;
  s.Model = model;
  s.Rule = vo::Quadrature::Midpoint;
  s.EarlyTerminationError = 0;
  s.BackgroundRadianceBound = bg;
  s.SampleDistance = step;
  Reference r;
  r.Image = RenderImage(scene, s);
  s.SampleDistance = 2 * step;
  r.OwnError = DisplayedError(RenderImage(scene, s), r.Image, bg) / 3.0;
  return r;
}

const vo::PlannedEffect* Find(const vo::EffectPlan& plan, const std::string& name)
{
  for (const auto& e : plan.Effects)
  {
    if (e.Name == name)
    {
      return &e;
    }
  }
  return nullptr;
}

/// Plans `scene` for `model` at `target`, renders with the plan, and checks the realised
/// error against the converged full model: within the plan's estimated total (plus the
/// reference's own error), every pixel and channel.
vo::EffectPlan PlanAndCheck(const vo::Scene& scene, vo::OpticalModel model, double target,
  double bg = 1.0, double* realised = nullptr)
{
  vo::RenderSettings requested;
  requested.Model = model;
  requested.BackgroundRadianceBound = bg;
  vo::EffectPlanRequest req;
  req.TargetError = target;
  vo::EffectPlan plan = vo::PlanEffects(scene, requested, req);
  const vo::Image planned = RenderImage(scene, plan.Settings);
  vo::SettleTermination(plan, scene, planned);
  const Reference ref =
    Converged(scene, model, std::min(1.0 / 16 / 256, plan.Settings.SampleDistance / 4), bg);
  const double err = DisplayedError(planned, ref.Image, bg);
  EXPECT_LE(err, plan.EstimatedTotalError + ref.OwnError) << plan.Describe();
  EXPECT_LE(plan.EstimatedTotalError, target) << plan.Describe();
  if (realised)
  {
    *realised = err;
  }
  return plan;
}

TEST(EffectPlan, TransparentOverTheDataRangeRendersNothing)
{
  // The TF is opaque only above 2.5; the data stay in (0, 1].
  OwnedScene sc(Blob(),
    Table(0, 4, 64, 0.1, [](double s) { return s > 2.5 ? 0.8 : 0.0; }, [](double) { return 1.0; }),
    Camera());
  const vo::EffectPlan plan = PlanAndCheck(sc.View, vo::OpticalModel::EmissionAbsorption, 1e-3);
  ASSERT_NE(Find(plan, "medium"), nullptr);
  EXPECT_FALSE(Find(plan, "medium")->On);
  EXPECT_EQ(plan.EstimatedTotalError, 0.0);
  const vo::Image img = RenderImage(sc.View, plan.Settings);
  for (float t : img.Transmittance)
  {
    ASSERT_EQ(t, 1.f);
  }
}

TEST(EffectPlan, DarkMediumIsAbsorptionOnly)
{
  OwnedScene sc(Blob(), Table(0, 1, 64, 0.2, [](double s) { return 0.4 * s; }, [](double) { return 0.0; }),
    Camera());
  const vo::EffectPlan plan = PlanAndCheck(sc.View, vo::OpticalModel::EmissionAbsorption, 1e-3);
  EXPECT_EQ(plan.Settings.Model, vo::OpticalModel::AbsorptionOnly);
  ASSERT_NE(Find(plan, "emission"), nullptr);
  EXPECT_FALSE(Find(plan, "emission")->On);
  EXPECT_EQ(Find(plan, "emission")->ErrorBound, 0.0);
}

TEST(EffectPlan, ThinGlowIsEmissionOnlyWithinItsBound)
{
  // sigma <= -ln(1 - 1e-4) / 1 on a chord of sqrt(3): tau < 2e-4, bound ~ 2e-4 (B = 1).
  OwnedScene sc(Blob(), Table(0, 1, 64, 1.0, [](double s) { return 1e-4 * s; }, [](double) { return 1.0; }),
    Camera());
  double realised = 0;
  const vo::EffectPlan plan =
    PlanAndCheck(sc.View, vo::OpticalModel::EmissionAbsorption, 1e-3, 1.0, &realised);
  EXPECT_EQ(plan.Settings.Model, vo::OpticalModel::EmissionOnly) << plan.Describe();
  ASSERT_NE(Find(plan, "absorption"), nullptr);
  EXPECT_FALSE(Find(plan, "absorption")->On);
  EXPECT_GT(Find(plan, "absorption")->ErrorBound, 0.0);
  // Useful, not only safe: the bound is within 10x of what dropping absorption did.
  EXPECT_LE(plan.EstimatedTotalError, 10.0 * realised) << plan.Describe();
}

TEST(EffectPlan, ThickMediumKeepsAbsorption)
{
  OwnedScene sc(Blob(), Table(0, 1, 64, 0.1, [](double s) { return 0.6 * s; }, [](double s) { return s; }),
    Camera());
  const vo::EffectPlan plan = PlanAndCheck(sc.View, vo::OpticalModel::EmissionAbsorption, 1e-3);
  EXPECT_EQ(plan.Settings.Model, vo::OpticalModel::EmissionAbsorption);
  EXPECT_TRUE(Find(plan, "absorption")->On);
}

TEST(EffectPlan, TighterTargetsGiveSmallerStepsAndSmallerErrors)
{
  OwnedScene sc(Blob(), Table(0, 1, 64, 0.1, [](double s) { return 0.6 * s * s; }, [](double s) { return s; }),
    Camera());
  double lastStep = 1e300, lastErr = 1e300;
  bool shrank = false;
  for (double target : { 3e-2, 3e-3, 3e-4, 3e-5 })
  {
    double realised = 0;
    const vo::EffectPlan plan =
      PlanAndCheck(sc.View, vo::OpticalModel::EmissionAbsorption, target, 1.0, &realised);
    EXPECT_LE(plan.Settings.SampleDistance, lastStep);
    shrank = shrank || plan.Settings.SampleDistance < lastStep;
    lastStep = plan.Settings.SampleDistance;
    EXPECT_LE(realised, lastErr * 1.0000001);
    lastErr = realised;
  }
  EXPECT_TRUE(shrank);
}

TEST(EffectPlan, SharpTransferFunctionNeedsAFinerStep)
{
  auto smooth = [](double s) { return 0.5 * s; };
  auto sharp = [](double s) { return std::abs(s - 0.6) < 0.02 ? 0.5 : 0.0; };
  OwnedScene a(Blob(), Table(0, 1, 256, 0.1, smooth, [](double) { return 1.0; }), Camera());
  OwnedScene b(Blob(), Table(0, 1, 256, 0.1, sharp, [](double) { return 1.0; }), Camera());
  const vo::EffectPlan pa = PlanAndCheck(a.View, vo::OpticalModel::EmissionAbsorption, 1e-3);
  const vo::EffectPlan pb = PlanAndCheck(b.View, vo::OpticalModel::EmissionAbsorption, 1e-3);
  EXPECT_LT(pb.Settings.SampleDistance, pa.Settings.SampleDistance)
    << pa.Describe() << pb.Describe();
}

TEST(EffectPlan, TerminationCostsNothingWhereNoRayStops)
{
  // A faint medium: no ray's transmittance reaches the cutoff, so the termination share
  // is not spent; an opaque one: rays stop, and it stays.
  OwnedScene faint(Blob(), Table(0, 1, 64, 1.0, [](double s) { return 0.05 * s; }, [](double s) { return s; }),
    Camera());
  OwnedScene opaque(Blob(), Table(0, 1, 64, 0.01, [](double s) { return s; }, [](double s) { return s; }),
    Camera());
  for (auto* sc : { &faint, &opaque })
  {
    vo::EffectPlan plan = vo::PlanEffects(sc->View, {}, {});
    const double granted = plan.TerminationBound;
    ASSERT_GT(granted, 0.0);
    vo::SettleTermination(plan, sc->View, RenderImage(sc->View, plan.Settings));
    EXPECT_EQ(plan.TerminationBound, sc == &faint ? 0.0 : granted);
    EXPECT_EQ(plan.EstimatedTotalError,
      plan.SkippedEffectsBound + plan.TerminationBound + plan.StepErrorEstimate);
  }
}

TEST(EffectPlan, ProjectionsAndClassifiedVoxelsAreNotPlanned)
{
  OwnedScene sc(Blob(), Table(0, 1, 64, 0.1, [](double s) { return s; }, [](double s) { return s; }),
    Camera());
  vo::RenderSettings mip;
  mip.Blend = vo::BlendMode::MaximumIntensity;
  mip.SampleDistance = 0.01;
  const vo::EffectPlan plan = vo::PlanEffects(sc.View, mip, {});
  EXPECT_EQ(plan.Settings.Blend, vo::BlendMode::MaximumIntensity);
  EXPECT_EQ(plan.Settings.SampleDistance, 0.01);
  EXPECT_TRUE(std::isnan(plan.EstimatedTotalError));
  EXPECT_NE(plan.Describe().find("planning"), std::string::npos);
}

TEST(EffectPlan, RealisedErrorWithinTheEstimateOnRandomScenes)
{
  // Random fields and TFs with nearly opaque entries (KernelScenes.h), perspective views.
  int planned = 0;
  for (unsigned seed = 1; seed <= 24; ++seed)
  {
    auto sc = RandomScene(seed, 16, 16, 0.05, 9);
    vo::RenderSettings requested;
    vo::EffectPlanRequest req;
    req.TargetError = 1e-3;
    vo::EffectPlan plan = vo::PlanEffects(sc->View, requested, req);
    const vo::Image image = RenderImage(sc->View, plan.Settings);
    vo::SettleTermination(plan, sc->View, image);
    const double voxel = 1.0 / 8;
    const Reference ref = Converged(
      sc->View, requested.Model, std::min(voxel / 256, plan.Settings.SampleDistance / 4), 1.0);
    const double err = DisplayedError(image, ref.Image, 1.0);
    EXPECT_LE(err, plan.EstimatedTotalError + ref.OwnError) << "seed " << seed << "\n" << plan.Describe();
    planned += plan.EstimatedTotalError <= req.TargetError;
  }
  EXPECT_EQ(planned, 24);
}

/// Per-pixel error of a displayed channel (the largest of the three, over B in [0, bg]).
std::vector<double> PixelErrors(const vo::Image& a, const vo::Image& b, double bg)
{
  std::vector<double> e(a.Transmittance.size());
  for (std::size_t p = 0; p < e.size(); ++p)
  {
    vo::Image pa, pb; // one-pixel views, to reuse DisplayedError's definition
    pa.Radiance.assign(a.Radiance.begin() + 4 * p, a.Radiance.begin() + 4 * p + 4);
    pa.Transmittance = { a.Transmittance[p] };
    pb.Radiance.assign(b.Radiance.begin() + 4 * p, b.Radiance.begin() + 4 * p + 4);
    pb.Transmittance = { b.Transmittance[p] };
    e[p] = DisplayedError(pa, pb, bg);
  }
  return e;
}

TEST(EffectPlan, PixelEstimatesCoverAlmostEveryPixel)
{
  std::size_t totalExceeded = 0, totalPixels = 0;
  std::vector<std::unique_ptr<OwnedScene>> scenes;
  scenes.push_back(std::make_unique<OwnedScene>(Blob(),
    Table(0, 1, 64, 0.1, [](double s) { return 0.6 * s * s; }, [](double s) { return s; }), Camera()));
  scenes.push_back(std::make_unique<OwnedScene>(Blob(),
    Table(0, 1, 256, 0.1, [](double s) { return std::abs(s - 0.6) < 0.02 ? 0.5 : 0.0; },
      [](double) { return 1.0; }), Camera()));
  for (unsigned seed = 100; seed < 106; ++seed)
  {
    scenes.push_back(RandomScene(seed, 16, 16, 0.05, 9));
  }
  for (const auto& sc : scenes)
  {
    vo::RenderSettings requested;
    vo::EffectPlan plan = vo::PlanEffects(sc->View, requested, {});
    const vo::Image img = RenderImage(sc->View, plan.Settings);
    vo::SettleTermination(plan, sc->View, img);
    const std::vector<float> estimate = vo::PixelErrorEstimate(sc->View, plan, img);
    // The reference's own per-pixel error, from its own step doubling (as in Converged).
    vo::RenderSettings r = requested;
    r.EarlyTerminationError = 0;
    r.SampleDistance = plan.Settings.SampleDistance / 8;
    const vo::Image ref = RenderImage(sc->View, r);
    r.SampleDistance *= 2;
    const std::vector<double> refOwn = PixelErrors(RenderImage(sc->View, r), ref, 1.0);
    const std::vector<double> err = PixelErrors(img, ref, 1.0);
    // Step doubling per pixel is an asymptotic estimate: where a sharp feature falls between
    // the samples of both steps it can miss (measured: 3 of 2432 pixels here, by up to 8.8x).
    // What must hold: every pixel within the frame's estimate (the plan's promise), and the
    // per-pixel estimate exceeded at fewer than 1 pixel in 100.
    double worstRatio = 0;
    std::size_t exceeded = 0;
    for (std::size_t p = 0; p < err.size(); ++p)
    {
      ASSERT_LE(err[p], plan.EstimatedTotalError + refOwn[p] / 3.0) << "pixel " << p << "\n" << plan.Describe();
      exceeded += err[p] > estimate[p] + refOwn[p] / 3.0;
      worstRatio = std::max(worstRatio, err[p] / estimate[p]);
    }
    totalExceeded += exceeded;
    totalPixels += err.size();
    // And not everywhere far above the realised error.
    EXPECT_GT(worstRatio, 0.01) << plan.Describe();
  }
  EXPECT_LT(100 * totalExceeded, totalPixels) << totalExceeded << " of " << totalPixels;
}

// The scattering models: a directional light from above-left, the Blob as the medium.
vo::Light Sun(double irradiance = 1.0)
{
  vo::Light l;
  l.Direction = { 0.3, -1.0, -0.4 };
  l.Irradiance[0] = l.Irradiance[1] = l.Irradiance[2] = irradiance;
  return l;
}

struct ScatteringCase
{
  std::unique_ptr<OwnedScene> Scene;
  vo::RenderSettings Requested;
};

ScatteringCase Scattering(vo::OpticalModel model, double alpha, double albedo, bool light, double bg = 0)
{
  ScatteringCase c;
  c.Scene = std::make_unique<OwnedScene>(Blob(),
    Table(0, 1, 64, 0.1, [=](double s) { return alpha * s; }, [=](double) { return albedo; }), Camera(16, 16));
  if (light)
  {
    c.Scene->View.Lights.push_back(Sun());
  }
  for (double& b : c.Scene->View.BackgroundRadiance)
  {
    b = bg;
  }
  c.Requested.Model = model;
  c.Requested.BackgroundRadianceBound = std::max(bg, 1.0);
  return c;
}

TEST(EffectPlan, ScatteringWithoutLightOrAlbedoIsAbsorptionOnly)
{
  for (bool light : { false, true })
  {
    auto c = Scattering(vo::OpticalModel::SingleScatteringShadows, 0.3, light ? 0.0 : 0.8, light);
    vo::EffectPlan plan = vo::PlanEffects(c.Scene->View, c.Requested, {});
    EXPECT_EQ(plan.Settings.Model, vo::OpticalModel::AbsorptionOnly) << plan.Describe();
    ASSERT_NE(Find(plan, "scattering"), nullptr);
    EXPECT_FALSE(Find(plan, "scattering")->On);
    // The requested model at the planned step has no source either: the same radiance
    // (zero) and the transmittance of the same pieces, to float rounding of e^-tau.
    vo::RenderSettings same = c.Requested;
    same.SampleDistance = plan.Settings.SampleDistance;
    same.EarlyTerminationError = plan.Settings.EarlyTerminationError;
    const vo::Image a = RenderImage(c.Scene->View, plan.Settings);
    const vo::Image b = RenderImage(c.Scene->View, same);
    EXPECT_LE(DisplayedError(a, b, 1.0), 1e-6 + plan.EstimatedTotalError) << plan.Describe();
  }
}

TEST(EffectPlan, ThinMediumDropsShadowsWithinItsBound)
{
  auto thin = Scattering(vo::OpticalModel::SingleScatteringShadows, 0.002, 0.9, true);
  vo::EffectPlanRequest req;
  req.TargetError = 1e-3;
  vo::EffectPlan plan = vo::PlanEffects(thin.Scene->View, thin.Requested, req);
  EXPECT_EQ(plan.Settings.Model, vo::OpticalModel::SingleScattering) << plan.Describe();
  ASSERT_NE(Find(plan, "shadows"), nullptr);
  EXPECT_FALSE(Find(plan, "shadows")->On);
  // Realised against the converged requested model (shadow rays, a quarter of the planned
  // step, no termination; its own error from step doubling allowed for).
  const Reference ref = Converged(thin.Scene->View, thin.Requested.Model, plan.Settings.SampleDistance / 4, 1.0);
  const double err = DisplayedError(RenderImage(thin.Scene->View, plan.Settings), ref.Image, 1.0);
  EXPECT_LE(err, plan.EstimatedTotalError + ref.OwnError) << plan.Describe();
  EXPECT_LE(plan.EstimatedTotalError, req.TargetError);

  auto thick = Scattering(vo::OpticalModel::SingleScatteringShadows, 0.5, 0.9, true);
  const vo::EffectPlan kept = vo::PlanEffects(thick.Scene->View, thick.Requested, req);
  EXPECT_EQ(kept.Settings.Model, vo::OpticalModel::SingleScatteringShadows) << kept.Describe();
}

TEST(EffectPlan, MultipleScatteringKeptOnlyWhereHigherOrdersMatter)
{
  vo::EffectPlanRequest req;
  req.TargetError = 1e-3;
  // Thin and dark: orders >= 2 below the budget -> single scattering (with or without shadows).
  auto thin = Scattering(vo::OpticalModel::MultipleScattering, 0.002, 0.3, true);
  vo::EffectPlan plan = vo::PlanEffects(thin.Scene->View, thin.Requested, req);
  EXPECT_TRUE(plan.Settings.Model == vo::OpticalModel::SingleScattering ||
    plan.Settings.Model == vo::OpticalModel::SingleScatteringShadows) << plan.Describe();
  EXPECT_FALSE(Find(plan, "multiple scattering")->On);
  // Realised against multiple scattering itself, 4096 paths per pixel: within the estimate
  // plus four standard errors of the reference (its noise, Gaussian to a good approximation
  // at this count). The background is black, so the displayed pixel is the radiance.
  vo::RenderSettings ms = thin.Requested;
  ms.Scattering.SamplesPerPixel = 4096;
  vo::RadianceAccumulator acc;
  vo::RenderScatteringSamples(thin.Scene->View, ms, acc);
  vo::Image reference;
  std::vector<float> stdError;
  acc.Write(reference, &stdError);
  const vo::Image planned = RenderImage(thin.Scene->View, plan.Settings);
  for (std::size_t p = 0; p < planned.Transmittance.size(); ++p)
  {
    for (int ch = 0; ch < 3; ++ch)
    {
      const double d = std::abs(double(planned.Radiance[4 * p + ch]) - reference.Radiance[4 * p + ch]);
      ASSERT_LE(d, plan.EstimatedTotalError + 4.0 * stdError[3 * p + ch])
        << "pixel " << p << "\n" << plan.Describe();
    }
  }
  // Thick and white: higher orders matter; kept, and its samples per pixel are planned.
  auto thick = Scattering(vo::OpticalModel::MultipleScattering, 0.5, 0.95, true, 0.5);
  const vo::EffectPlan kept = vo::PlanEffects(thick.Scene->View, thick.Requested, req);
  EXPECT_EQ(kept.Settings.Model, vo::OpticalModel::MultipleScattering) << kept.Describe();
  EXPECT_TRUE(Find(kept, "multiple scattering")->On);
  ASSERT_NE(Find(kept, "samples per pixel"), nullptr);
}

/// Renders a plan's multiple scattering and a 2048-path reference of another seed;
/// returns the largest over pixels of |planned - reference| - K se_reference, K from the
/// union bound over the image's channels at a false-failure rate of 1e-3.
double NoiseExcess(const ScatteringCase& c, vo::EffectPlan& plan)
{
  const vo::Scene& scene = c.Scene->View;
  const double bg = c.Requested.BackgroundRadianceBound;
  vo::RadianceAccumulator planned, reference;
  vo::RenderScatteringSamples(scene, plan.Settings, planned);
  vo::SettleNoise(plan, scene, planned);
  vo::RenderSettings ref = c.Requested;
  ref.Scattering.SamplesPerPixel = 2048;
  ref.Scattering.Seed = 12345;
  vo::RenderScatteringSamples(scene, ref, reference);
  vo::Image a, b;
  planned.Write(a);
  reference.Write(b);
  const std::size_t n = a.Transmittance.size();
  const double k = vo::NoiseQuantile(1 - 1e-3, 3.0 * n);
  double excess = -1e300;
  for (std::size_t p = 0; p < n; ++p)
  {
    for (int ch = 0; ch < 3; ++ch)
    {
      const double d = std::abs(double(a.Radiance[4 * p + ch]) - b.Radiance[4 * p + ch]) +
        bg * std::abs(double(a.Transmittance[p]) - b.Transmittance[p]);
      const double se = reference.StdError(p, ch) + bg * reference.StdError(p, 3);
      excess = std::max(excess, d - k * se - plan.EstimatedTotalError);
    }
  }
  return excess;
}

TEST(EffectPlan, MultipleScatteringSamplesArePlannedForTheNoiseBudget)
{
  // A thick white medium lit from above over a grey background: multiple scattering kept.
  auto c = Scattering(vo::OpticalModel::MultipleScattering, 0.5, 0.95, true, 0.5);
  for (double target : { 0.3, 0.15 })
  {
    vo::EffectPlanRequest req;
    req.TargetError = target;
    req.MaxSamplesPerPixel = 1 << 20;
    vo::EffectPlan plan = vo::PlanEffects(c.Scene->View, c.Requested, req);
    ASSERT_EQ(plan.Settings.Model, vo::OpticalModel::MultipleScattering) << plan.Describe();
    const int n = plan.Settings.Scattering.SamplesPerPixel;
    // The a-priori bound meets the target, and n is the least count that does: allowed one
    // sample fewer, the plan (same pilot: same seed) says it cannot.
    EXPECT_LE(plan.EstimatedTotalError, target) << plan.Describe();
    req.MaxSamplesPerPixel = n - 1;
    const vo::EffectPlan fewer = vo::PlanEffects(c.Scene->View, c.Requested, req);
    EXPECT_GT(fewer.EstimatedTotalError, target) << fewer.Describe();
    EXPECT_NE(fewer.Describe().find("above its budget"), std::string::npos) << fewer.Describe();
    // The empirical-Bernstein deviations: sqrt(2 ln(4 / delta)), delta = (1 - 0.99) / 2
    // over the 16 x 16 x 3 channels of the frame.
    EXPECT_NEAR(plan.NoiseDeviations, std::sqrt(2 * std::log(4 / (0.005 / (16 * 16 * 3)))), 1e-12);
    // Realised: within the settled bound plus the reference's own noise, every channel.
    EXPECT_LE(NoiseExcess(c, plan), 0.0) << plan.Describe();
    // The settled bound (the render's own standard errors and the same range term) agrees
    // with the pilot's forecast: the pilot's 16-path deviations are uncertain by
    // 1 / sqrt(2 x 16) = 18 % each, its largest over the check rays more; a factor 2
    // either way is far outside.
    EXPECT_LE(plan.NoiseBound, 2 * target) << plan.Describe();
    EXPECT_GE(plan.NoiseBound, 0.5 * target) << plan.Describe();
    std::cout << "target " << target << ": " << n << " paths per pixel, range term "
              << plan.NoiseRangeTerm << ", path range " << plan.PathRange << " below "
              << plan.PathEvents << " events\n";
  }
}

TEST(EffectPlan, PathRangeBoundsEveryPath)
{
  // One path per pixel and seed: each pixel's sample is one path's displayed value, which
  // the derived range must bound (a path of PathEvents or more events, beyond it, has a
  // probability below 0.005 over all of them). Thick and white (long paths), thin, with a
  // forward-peaked phase and a background (the escape term).
  for (const auto& [alpha, albedo, g] : { std::tuple{ 0.5, 0.95, 0.0 }, std::tuple{ 0.9, 1.0, 0.0 },
         std::tuple{ 0.05, 0.7, 0.8 } })
  {
    auto c = Scattering(vo::OpticalModel::MultipleScattering, alpha, albedo, true, 0.5);
    c.Scene->View.PhaseAnisotropy = g;
    vo::EffectPlan plan = vo::PlanEffects(c.Scene->View, c.Requested, {});
    ASSERT_EQ(plan.Settings.Model, vo::OpticalModel::MultipleScattering) << plan.Describe();
    vo::RenderSettings one = plan.Settings;
    one.Scattering.SamplesPerPixel = 1;
    const double bg = c.Requested.BackgroundRadianceBound;
    vo::RadianceAccumulator all;
    double largest = 0;
    for (std::uint32_t seed = 0; seed < 64; ++seed)
    {
      one.Scattering.Seed = seed;
      vo::RadianceAccumulator path;
      vo::RenderScatteringSamples(c.Scene->View, one, path);
      vo::Image img;
      path.Write(img);
      for (std::size_t p = 0; p < img.Transmittance.size(); ++p)
      {
        for (int ch = 0; ch < 3; ++ch)
        {
          largest = std::max(largest, double(img.Radiance[4 * p + ch]) + bg * img.Transmittance[p]);
        }
      }
      if (seed == 0)
      {
        all = path;
      }
      else
      {
        all.Merge(path, 1);
      }
    }
    vo::SettleNoise(plan, c.Scene->View, all); // the terms for 64 x 256 paths
    EXPECT_LE(largest, plan.PathRange) << plan.Describe();
    std::cout << "alpha " << alpha << ", albedo " << albedo << ", g " << g << ": largest path "
              << largest << ", range " << plan.PathRange << " (" << plan.PathEvents << " events)\n";
  }
}

TEST(EffectPlan, MultipleScatteringPixelBoundHoldsWhereFewPathsCollide)
{
  // Thin (optical depth ~0.03), so most of a pixel's 64 paths never collide and return
  // 0 with a spread of 0: the sample standard error alone says nothing there. The
  // reference is deterministic: the converged single scattering with shadows S; the true
  // multiple-scattering image is in [S, S + the bound of the orders >= 2] (black
  // background: no environment term), that bound taken from a plan that drops them.
  auto c = Scattering(vo::OpticalModel::MultipleScattering, 0.01, 0.9, true);
  vo::EffectPlanRequest loose;
  loose.TargetError = 1e-1;
  const vo::EffectPlan dropped = vo::PlanEffects(c.Scene->View, c.Requested, loose);
  ASSERT_NE(Find(dropped, "multiple scattering"), nullptr);
  ASSERT_FALSE(Find(dropped, "multiple scattering")->On) << dropped.Describe();
  const double orders = Find(dropped, "multiple scattering")->ErrorBound;
  vo::EffectPlanRequest req;
  req.TargetError = 1e-2 * orders; // too tight to drop them: multiple scattering kept
  req.MaxSamplesPerPixel = 64;     // and the samples capped: the rare-path regime
  vo::EffectPlan plan = vo::PlanEffects(c.Scene->View, c.Requested, req);
  ASSERT_EQ(plan.Settings.Model, vo::OpticalModel::MultipleScattering) << plan.Describe();
  ASSERT_EQ(plan.Settings.Scattering.SamplesPerPixel, 64) << plan.Describe();
  vo::RadianceAccumulator samples;
  vo::RenderScatteringSamples(c.Scene->View, plan.Settings, samples);
  vo::Image planned;
  samples.Write(planned);
  vo::SettleNoise(plan, c.Scene->View, samples);
  const std::vector<float> estimate = vo::PixelErrorEstimate(c.Scene->View, plan, planned);
  const Reference ref = Converged(c.Scene->View, vo::OpticalModel::SingleScatteringShadows, 1.0 / 64, 1.0);
  const double bg = c.Requested.BackgroundRadianceBound;
  // The statement: with probability 0.99 no pixel's channel is off by more than its bound,
  // so at this fixed seed no pixel may miss (a false failure has probability <= 1 %). The
  // bound without its range term (the deviations alone, a Gaussian-like bound) is shown to
  // miss in many pixels: the range term is what covers the paths that rarely collide.
  int misses = 0, missesWithoutRange = 0, zeroSpread = 0;
  for (std::size_t p = 0; p < estimate.size(); ++p)
  {
    ASSERT_TRUE(std::isfinite(estimate[p])) << "pixel " << p;
    double err = 0, se = 0;
    for (int ch = 0; ch < 3; ++ch)
    {
      for (double b : { 0.0, bg })
      {
        const double got = double(planned.Radiance[4 * p + ch]) + b * planned.Transmittance[p];
        const double lo = double(ref.Image.Radiance[4 * p + ch]) + b * ref.Image.Transmittance[p];
        // Distance to the interval [lo, lo + orders], the reference's own error allowed for.
        err = std::max(err, std::max(lo - got, got - lo - orders) - ref.OwnError);
      }
      se = std::max(se, samples.StdError(p, ch) + bg * samples.StdError(p, 3));
    }
    zeroSpread += se == 0;
    misses += err > estimate[p];
    missesWithoutRange += err > plan.NoiseDeviations * se;
  }
  EXPECT_EQ(misses, 0) << plan.Describe();
  EXPECT_GT(missesWithoutRange, 0.01 * estimate.size()) << plan.Describe();
  std::cout << "thin multiple scattering, 64 paths: " << zeroSpread << " of " << estimate.size()
            << " pixels with zero spread; " << missesWithoutRange
            << " pixels miss the bound without its range term, " << misses << " with it (range term "
            << plan.NoiseRangeTerm << ")\n";
}

TEST(EffectPlan, SingleScatteringTerminationIsSettledAfterTheRender)
{
  // Thin: no view ray reaches the cutoff and no path is deep enough for a shadow ray to
  // stop: the termination share is returned.
  auto thin = Scattering(vo::OpticalModel::SingleScatteringShadows, 0.02, 0.9, true);
  vo::EffectPlanRequest req;
  req.TargetError = 1e-3;
  vo::EffectPlan plan = vo::PlanEffects(thin.Scene->View, thin.Requested, req);
  ASSERT_GT(plan.TerminationBound, 0.0);
  const vo::Image image = RenderImage(thin.Scene->View, plan.Settings);
  vo::SettleTermination(plan, thin.Scene->View, image);
  EXPECT_EQ(plan.TerminationBound, 0.0) << plan.Describe();
  EXPECT_EQ(plan.EstimatedTotalError, plan.SkippedEffectsBound + plan.StepErrorEstimate);
  // Against the converged requested model (as in ThinMediumDropsShadowsWithinItsBound).
  const Reference ref = Converged(thin.Scene->View, thin.Requested.Model, plan.Settings.SampleDistance / 4, 1.0);
  const double err = DisplayedError(image, ref.Image, 1.0);
  EXPECT_LE(err, plan.EstimatedTotalError + ref.OwnError) << plan.Describe();
  std::cout << "thin single scattering: estimate " << plan.EstimatedTotalError << ", realised "
            << err << "\n";
  // Opaque: view rays stop; the view share stays (and with it the shadow share: deep).
  auto opaque = Scattering(vo::OpticalModel::SingleScatteringShadows, 0.999, 0.9, true);
  vo::EffectPlan kept = vo::PlanEffects(opaque.Scene->View, opaque.Requested, req);
  const double granted = kept.TerminationBound;
  vo::SettleTermination(kept, opaque.Scene->View, RenderImage(opaque.Scene->View, kept.Settings));
  EXPECT_EQ(kept.TerminationBound, granted) << kept.Describe();
}

} // namespace
