// VolumeOptics kernel: the effect plan -- simulate only what a scene calls for, to an
// error the user sets (VTK-free).
//
// Given a scene and a target error e (largest absolute error per channel of the displayed
// pixel RGB + T * B, over any background B in [0, BackgroundRadianceBound]), PlanEffects
// decides before rendering:
// - the optical model: effects whose omission changes no pixel are dropped exactly
//   (emission where the medium's source radiance is zero; everything where it is
//   transparent), an effect whose omission is bounded by a small part of e is dropped with
//   that bound (absorption in an optically thin medium);
// - the discretisation: equidistant traversal, midpoint rule, and the largest step of a
//   ladder (from one voxel, or from the length of the narrowest extinction peak along a ray
//   if shorter) whose error, estimated a posteriori on a sparse grid of the frame's rays by
//   step halving (Richardson), is within the step's share of e; the early-termination error;
//   for multiple scattering, the samples per pixel from the noise of a pilot.
// The plan says what it kept, what it skipped and why, each skip's error bound, and the
// estimated total. Skips and termination are bounded rigorously; the step's share is an
// estimate (see StepErrorEstimate); multiple scattering's noise is a bound held with a
// stated confidence (see NoiseBound).
#pragma once

#include "vo/Render.h"

#include <string>
#include <vector>

namespace vo
{

struct EffectPlanRequest
{
  /// Largest absolute error per channel of the displayed pixel (linear radiance units).
  double TargetError = 1.0e-3;
  /// The check grid is at most CheckRays x CheckRays rays spread over the frame.
  int CheckRays = 24;
  /// Multiple scattering kept: the samples (light paths) per pixel are chosen from the
  /// noise of a pilot of PilotSamples per check ray, at most MaxSamplesPerPixel (above that
  /// the plan says its estimate exceeds the target).
  int PilotSamples = 16;
  int MaxSamplesPerPixel = 4096;
  /// The probability that no displayed channel of any pixel is off by more than the plan's
  /// noise bound (an empirical-Bernstein bound with a proven per-path range: see NoiseBound).
  double NoiseConfidence = 0.99;
};

/// One effect the plan considered.
struct PlannedEffect
{
  std::string Name; ///< e.g. "absorption", "emission", "sampling step"
  bool On = true;
  std::string Why;         ///< the reason, in words, with the numbers it was decided from
  double ErrorBound = 0.0; ///< what skipping it may cost per channel (0: exact; on: 0)
};

struct EffectPlan
{
  /// The settings to render with: the requested ones with the model, traversal, rule,
  /// sample distance and early-termination error chosen by the plan.
  RenderSettings Settings;
  std::vector<PlannedEffect> Effects;
  double TargetError = 0.0;
  /// Rigorous bounds of the parts of the error the plan controls exactly.
  double SkippedEffectsBound = 0.0; ///< sum of the skipped effects' bounds
  double TerminationBound = 0.0;    ///< the early-termination error granted
  /// The step's error, estimated on the check rays as the Richardson extrapolation of the
  /// change from halving the step, times a safety factor of 2; 0 when nothing is visible.
  /// An estimate, not a bound: a feature thinner than the check grid's spacing is not seen.
  double StepErrorEstimate = 0.0;
  /// Multiple scattering kept: the largest over the frame's displayed channels (radiance +
  /// B transmittance, B = BackgroundRadianceBound) of the empirical-Bernstein bound
  /// NoiseDeviations * se + NoiseRangeTerm, se the channel's standard error (Maurer and
  /// Pontil 2009, two-sided, each channel at (1 - NoiseConfidence) / 2 / (3 pixels), union
  /// bound) for paths truncated at PathEvents scattering events, whose displayed value is
  /// in [0, PathRange]; the other half of 1 - NoiseConfidence is the chance that any path
  /// of the frame has more events, whose expected share is in NoiseRangeTerm (derivation:
  /// docs/effect-plan.md). With that confidence no channel's noise exceeds it, even where
  /// every path of a pixel returned 0. Planned from the pilot, settled from the render's
  /// own samples by SettleNoise. 0 for the deterministic models.
  double NoiseBound = 0.0;
  double NoiseDeviations = 0.0; ///< sqrt(2 ln(4 / delta)): the standard errors counted
  double NoiseRangeTerm = 0.0;  ///< 7 PathRange ln(4 / delta) / (3 (n - 1)) + the tail's bias
  double PathRange = 0.0;       ///< largest displayed value of a path with < PathEvents events
  int PathEvents = 0;           ///< the truncation (paths of fewer events are in range)
  double NoiseConfidence = 0.0; ///< the request's, kept for SettleNoise (0: not planned)
  /// Per pixel (largest displayed channel) the bound of NoiseBound with the pixel's own
  /// standard error; filled by SettleNoise (row-major, the samples' size), else empty.
  std::vector<float> PixelNoiseBound;
  double EstimatedTotalError = 0.0; ///< the four above added
  int CheckRayCount = 0;            ///< rays of the a-posteriori check
  int CheckRenders = 0;             ///< renders of the check grid the step search took
  /// The plan in words, one effect per line (what PrintSelf of the VTK classes prints).
  std::string Describe() const;
};

/// Plans the render of `scene` from the settings the user asked for (their model is what
/// the user wants seen; Blend, Interp, Order, Jitter, SkipEmptySpace and Simd are kept).
/// Only the composite blend of a scalar volume is planned; otherwise (projections,
/// pre-classified voxels) the requested settings are returned with the effects listed as
/// on and the step error not estimated (NaN). The check renders run through parallelFor.
EffectPlan PlanEffects(const Scene& scene, const RenderSettings& requested,
  const EffectPlanRequest& request, const ParallelFor& parallelFor = SerialFor);

/// After `image` was rendered with plan.Settings: early termination cost nothing where no ray
/// stopped early, i.e. where a pixel's transmittance stayed above the cutoff. If no pixel
/// reached it, TerminationBound becomes 0 and EstimatedTotalError shrinks accordingly.
/// Single scattering: the view rays' share so; the shadow rays' share (half, with shadows)
/// is 0 when no path through the box is optically deep enough for a shadow ray to stop.
void SettleTermination(EffectPlan& plan, const Scene& scene, const Image& image);

/// After the multiple-scattering render of plan.Settings into `samples`: NoiseBound and
/// PixelNoiseBound from the render's own per-pixel standard errors and sample count (see
/// EffectPlan::NoiseBound). `scene` is the one rendered (the path range is derived from it).
void SettleNoise(EffectPlan& plan, const Scene& scene, const RadianceAccumulator& samples);

/// z with P(|N(0, 1)| > z) = (1 - confidence) / comparisons: by the union bound, that many
/// Gaussian errors are all within z standard deviations with at least `confidence`.
double NoiseQuantile(double confidence, double comparisons);

/// A per-pixel error estimate of `image`, the render of `scene` with plan.Settings: the
/// plan's rigorous parts (skipped effects; termination where the pixel's ray may have
/// stopped early) plus, for the step, twice the
/// Richardson estimate |I_2h - I_h| / 3 of the largest change in the pixel's 3 x 3
/// neighbourhood when the step is doubled (one more render at half the samples). One float per pixel, the largest over the
/// displayed channels; NaN where the plan did not estimate the step. Multiple scattering
/// (no step, no termination: tracking is exact): the skipped effects' bound plus the
/// pixel's PixelNoiseBound (SettleNoise must have run on the render of `image`; NaN if not).
std::vector<float> PixelErrorEstimate(const Scene& scene, const EffectPlan& plan,
  const Image& image, const ParallelFor& parallelFor = SerialFor);

} // namespace vo
