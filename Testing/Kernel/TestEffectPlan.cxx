// The effect plan (vo/EffectPlan.h): designed scenes, one per branch, each checked for the
// decision and for the realised error of the planned render against a converged render of
// the full model; then random scenes.
#include "KernelScenes.h"

#include "vo/EffectPlan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

} // namespace
