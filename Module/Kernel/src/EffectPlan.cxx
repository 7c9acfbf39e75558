#include "vo/EffectPlan.h"

#include "vo/Phase.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace vo
{

namespace
{

/// What the transfer function can do over the scalars the volume holds: linear
/// interpolation between table entries never leaves the range of the entries it mixes, so
/// maxima over the entries the data's scalar range reaches bound every value read.
struct MediumReach
{
  double MaxExtinction = 0.0;   ///< sigma_max, per world unit
  double MaxGlow = 0.0;         ///< g_max = (alpha / u)_max, per world unit
  double MaxGlowDeficit = 0.0;  ///< max (sigma - g) >= 0: what emission only under-counts
  double MaxSourceColour = 0.0; ///< largest colour channel weighted by a nonzero sigma or g
};

MediumReach ReachOf(const TransferFunctionTable& table, const ScalarVolume& volume)
{
  MediumReach r;
  const int n = table.Size();
  const float x0 = table.Coordinate(static_cast<float>(volume.RangeMin()));
  const float x1 = table.Coordinate(static_cast<float>(volume.RangeMax()));
  if (!(x0 == x0) || !(x1 == x1))
  {
    return r; // no finite voxel: all empty space
  }
  const int i0 = std::max(0, static_cast<int>(std::floor(x0)));
  const int i1 = std::min(n - 1, static_cast<int>(std::ceil(x1)));
  auto weighted = [&](int i) {
    const MediumSample& m = table.Entry(i);
    return m.Extinction > 0.f || m.Glow > 0.f;
  };
  for (int i = i0; i <= i1; ++i)
  {
    const MediumSample& m = table.Entry(i);
    r.MaxExtinction = std::max(r.MaxExtinction, static_cast<double>(m.Extinction));
    r.MaxGlow = std::max(r.MaxGlow, static_cast<double>(m.Glow));
    r.MaxGlowDeficit =
      std::max(r.MaxGlowDeficit, static_cast<double>(m.Extinction) - static_cast<double>(m.Glow));
    // Interpolating between a weighted entry and its neighbour reads the neighbour's colour.
    const bool read = weighted(i) || (i > i0 && weighted(i - 1)) || (i < i1 && weighted(i + 1));
    if (read)
    {
      for (double c : m.Color)
      {
        r.MaxSourceColour = std::max(r.MaxSourceColour, c);
      }
    }
  }
  return r;
}

/// World length of the longest segment inside the volume's box (its longest diagonal), and
/// the smallest world distance between neighbouring points (the voxel size).
void BoxLengths(const ScalarVolume& volume, double& chord, double& voxel)
{
  Mat4 i2w;
  if (!Invert(volume.WorldToIndex(), i2w))
  {
    chord = std::numeric_limits<double>::infinity();
    voxel = 0.0;
    return;
  }
  const Vec3 hi = volume.IndexBoxMax();
  chord = 0.0;
  for (int c = 0; c < 4; ++c) // the four diagonals of the box, corner c to its opposite
  {
    const Vec3 a{ (c & 1) ? hi.x : 0.0, (c & 2) ? hi.y : 0.0, 0.0 };
    const Vec3 b{ hi.x - a.x, hi.y - a.y, hi.z };
    chord = std::max(chord, Length(TransformPoint(i2w, b) - TransformPoint(i2w, a)));
  }
  voxel = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
  {
    Vec3 e;
    e[a] = 1.0;
    voxel = std::min(voxel, Length(TransformVector(i2w, e)));
  }
}

/// The a-priori part of the step: for each extinction peak of the table (a local maximum,
/// its scalar interval between the points where it falls to half its height, entries
/// interpolated linearly), its width over the field's largest rate of change along a ray in
/// the cells whose values reach that interval; the shortest such length (world units). A
/// step no longer than it puts a sample where the peak is above half its height on every ray
/// that crosses it, so step halving sees it; a coarser one can step over it on both the steps
/// compared. +inf where the table has no such peak.
double NarrowestPeakLength(const TransferFunctionTable& table, const ScalarVolume& volume)
{
  const int n = table.Size();
  const float x0 = table.Coordinate(static_cast<float>(volume.RangeMin()));
  const float x1 = table.Coordinate(static_cast<float>(volume.RangeMax()));
  constexpr double none = std::numeric_limits<double>::infinity();
  if (!(x0 == x0) || !(x1 == x1) || n < 3)
  {
    return none;
  }
  const int i0 = std::max(0, static_cast<int>(std::floor(x0)));
  const int i1 = std::min(n - 1, static_cast<int>(std::ceil(x1)));
  auto sigma = [&](int i) { return static_cast<double>(table.Entry(i).Extinction); };
  const double entry = (table.Hi() - table.Lo()) / (n - 1); // scalar units per entry
  struct Peak
  {
    double Lo, Hi, Rate = 0; // the half-height interval (scalar units); largest rate there
  };
  std::vector<Peak> peaks;
  for (int i = i0; i <= i1; ++i)
  {
    const double peak = sigma(i);
    if (!(peak > 0) || (i > 0 && sigma(i - 1) > peak) || (i + 1 < n && sigma(i + 1) > peak))
    {
      continue;
    }
    // The half-height crossings on each side (a side that never falls to half: no peak).
    double left = -1, right = -1;
    for (int j = i; j > 0 && left < 0; --j)
    {
      if (sigma(j - 1) <= 0.5 * peak)
      {
        left = (j - 1) + (sigma(j - 1) < sigma(j) ? (0.5 * peak - sigma(j - 1)) / (sigma(j) - sigma(j - 1)) : 0.0);
      }
    }
    for (int j = i; j + 1 < n && right < 0; ++j)
    {
      if (sigma(j + 1) <= 0.5 * peak)
      {
        right = j + (sigma(j) > sigma(j + 1) ? (sigma(j) - 0.5 * peak) / (sigma(j) - sigma(j + 1)) : 1.0);
      }
    }
    if (left >= 0 && right >= 0)
    {
      peaks.push_back({ table.Lo() + left * entry, table.Lo() + right * entry });
    }
  }
  if (peaks.empty())
  {
    return none;
  }
  // The field's rate of change along a world ray in a trilinear cell: each index derivative
  // is an interpolation of the cell's four edge differences along its axis, so at most the
  // largest of them; the world gradient is W2I^T times the index one, at most the Frobenius
  // norm of W2I's linear part times it.
  const int* d = volume.Dimensions();
  for (int k = 0; k + 1 < d[2]; ++k)
  {
    for (int j = 0; j + 1 < d[1]; ++j)
    {
      for (int i = 0; i + 1 < d[0]; ++i)
      {
        double v[8];
        for (int c = 0; c < 8; ++c)
        {
          v[c] = volume.Value(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
        }
        const double lo = *std::min_element(v, v + 8), hi = *std::max_element(v, v + 8);
        double g[3] = { 0, 0, 0 };
        for (int c = 0; c < 8; ++c)
        {
          for (int a = 0; a < 3; ++a)
          {
            if (!(c & (1 << a)))
            {
              g[a] = std::max(g[a], std::abs(v[c | (1 << a)] - v[c]));
            }
          }
        }
        const double rate = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        for (Peak& p : peaks)
        {
          if (hi >= p.Lo && lo <= p.Hi)
          {
            p.Rate = std::max(p.Rate, rate);
          }
        }
      }
    }
  }
  const Mat4& w2i = volume.WorldToIndex();
  double frobenius = 0;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      frobenius += w2i(r, c) * w2i(r, c);
    }
  }
  double shortest = none;
  for (const Peak& p : peaks)
  {
    if (p.Rate > 0)
    {
      shortest = std::min(shortest, (p.Hi - p.Lo) / (std::sqrt(frobenius) * p.Rate));
    }
  }
  return shortest;
}

/// The frame's rays resampled on a sparse grid, with the depth of the nearest full pixel.
struct CheckGrid
{
  Scene View;
  std::vector<float> Depth;
};

CheckGrid MakeCheckGrid(const Scene& scene, int maxRays)
{
  CheckGrid g;
  g.View = scene;
  const int w = scene.Rays.Width(), h = scene.Rays.Height();
  const int cw = std::max(1, std::min(w, maxRays)), ch = std::max(1, std::min(h, maxRays));
  g.View.Rays = scene.Rays.Resampled(cw, ch);
  g.View.Depth = nullptr;
  if (scene.Depth)
  {
    g.Depth.resize(static_cast<std::size_t>(cw) * ch);
    for (int j = 0; j < ch; ++j)
    {
      const int py = std::min(h - 1, static_cast<int>((j + 0.5) * h / ch));
      for (int i = 0; i < cw; ++i)
      {
        const int px = std::min(w - 1, static_cast<int>((i + 0.5) * w / cw));
        g.Depth[static_cast<std::size_t>(j) * cw + i] =
          scene.Depth[static_cast<std::size_t>(py) * w + px];
      }
    }
    g.View.Depth = g.Depth.data();
  }
  return g;
}

/// Largest change of a displayed channel RGB + T * B of pixel p between two images, over
/// B in [0, bg].
double DisplayedDifference(const Image& a, const Image& b, double bg, std::size_t p)
{
  double d = 0.0;
  const double dt = std::abs(static_cast<double>(a.Transmittance[p]) - b.Transmittance[p]);
  for (int c = 0; c < 3; ++c)
  {
    const double dl = std::abs(static_cast<double>(a.Radiance[4 * p + c]) - b.Radiance[4 * p + c]);
    d = std::max(d, dl + bg * dt);
  }
  return d;
}

/// The same, the largest over all pixels.
double DisplayedDifference(const Image& a, const Image& b, double bg)
{
  double d = 0.0;
  for (std::size_t p = 0; p < a.Transmittance.size(); ++p)
  {
    d = std::max(d, DisplayedDifference(a, b, bg, p));
  }
  return d;
}

// The midpoint rule is second order: I_h - I = (4/3) (I_h - I_{h/2}) = (I_2h - I_h) / 3
// asymptotically; the estimates double that for safety.
constexpr double StepSafety = 2.0;

/// The order p of the step error (I_h - I ~ h^p) the Richardson estimates assume: 2 for the
/// midpoint rule of a smooth integrand; 1 for Phong-shaded single scattering, whose source
/// has kinks (max(n.l, 0), the highlight's power, normals that flip) where the midpoint rule
/// is only first order. Then I_h - I = (I_h - I_{h/2}) / (1 - 2^-p) = (I_2h - I_h) / (2^p - 1).
int RuleOrder(const RenderSettings& s)
{
  return s.Scattering.Shading.Enabled && IsScattering(s.Model) ? 1 : 2;
}

std::string Str(double v)
{
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

const char* ModelName(OpticalModel m)
{
  switch (m)
  {
    case OpticalModel::EmissionOnly:
      return "emission only";
    case OpticalModel::AbsorptionOnly:
      return "absorption only";
    case OpticalModel::SingleScattering:
      return "single scattering";
    case OpticalModel::SingleScatteringShadows:
      return "single scattering with shadows";
    case OpticalModel::MultipleScattering:
      return "multiple scattering";
    default:
      return "emission + absorption";
  }
}

/// The lights' summed irradiance (largest channel) anywhere inside the volume's box of
/// longest diagonal `chord`: a directional light's own; a positional one's at most
/// I / (d - R)^2, d its distance from the box's centre and R = chord / 2, if it is outside
/// that sphere; else unbounded near it (`bounded` false, that light counted as 0).
double IrradianceBound(const Scene& scene, double chord, bool& bounded)
{
  double irradiance = 0;
  bounded = true;
  Mat4 i2w;
  const bool placed = Invert(scene.Volume->WorldToIndex(), i2w);
  const Vec3 centre = TransformPoint(i2w, 0.5 * scene.Volume->IndexBoxMax());
  for (const Light& light : scene.Lights)
  {
    double falloff = 1.0; // irradiance per unit Irradiance, at most, inside the box
    if (light.Type == Light::Kind::Positional)
    {
      const double clearance = Length(light.Position - centre) - 0.5 * chord;
      bounded = bounded && placed && clearance > 0;
      falloff = clearance > 0 ? 1.0 / (clearance * clearance) : 0.0;
    }
    irradiance += falloff * *std::max_element(light.Irradiance, light.Irradiance + 3);
  }
  return irradiance;
}

/// The scattering models' skips (bounds from ../shared/notes/numerics.md). The source is
/// scattered light only: albedo omega <= omega_max (the colour TF where the medium
/// absorbs), lights of summed irradiance E (directional: its own; positional: at most
/// I / (d - R)^2 inside the box, d its distance from the box's centre and R half the
/// longest diagonal, if it is outside that sphere; else unbounded near it and nothing is
/// skipped), background/environment radiance B, phase at most
/// p_max. Single scattering's source per unit extinction is at most S = omega_max p_max E,
/// shaded (Phong, where a normal is defined) at most omega_max (k_a B + k_d E) + k_s E. With
/// tau = sigma_max chord on the longest chord and a = 1 - e^-tau:
/// - single scattering of the lights L1 <= S a (int sigma T_view <= a);
/// - dropping shadows changes it by at most L1 a (each light's transmittance >= e^-tau);
/// - multiple scattering (unshaded) adds the environment's single scattering Le <= omega_max
///   B a and the orders >= 2 of both, at most (L1 + Le) q / (1 - q) with q = omega_max a.
/// Returns the bound spent; sets the model and records the effects.
double PlanScattering(EffectPlan& plan, const Scene& scene, const MediumReach& reach,
  double tauMax, double chord, double budget)
{
  RenderSettings& s = plan.Settings;
  const double omega = reach.MaxSourceColour;
  bool bounded = true;
  const double irradiance = IrradianceBound(scene, chord, bounded);
  const double b = *std::max_element(scene.BackgroundRadiance, scene.BackgroundRadiance + 3);
  const double* emitted = s.Scattering.EmissionRadiance;
  const bool emits = std::max(emitted[0], std::max(emitted[1], emitted[2])) > 0;
  const bool multiple = s.Model == OpticalModel::MultipleScattering;
  if (multiple)
  {
    s.Scattering.Shading.Enabled = false; // multiple scattering ignores it: so must its skips
  }
  const PhongShading& phong = s.Scattering.Shading;
  const double pMax = HenyeyGreenstein(scene.PhaseAnisotropy).MaxDensity();
  double source = omega * pMax * irradiance; // per unit extinction
  if (phong.Enabled)
  {
    source = std::max(source,
      omega * (phong.Ambient * b + phong.Diffuse * irradiance) + phong.Specular * irradiance);
  }
  const bool environment = multiple && b > 0 && omega > 0;
  if (!emits && !environment && source == 0)
  {
    s.Model = OpticalModel::AbsorptionOnly; // no source: the background attenuated
    s.Scattering.Shading.Enabled = false;
    plan.Effects.push_back({ "scattering", false,
      omega == 0 ? "the albedo is zero wherever the medium absorbs"
                 : "no light reaches the medium (no lights, no environment)",
      0.0 });
    return 0.0;
  }
  if (!bounded || emits)
  {
    plan.Effects.push_back({ "scattering", true,
      !bounded ? "a positional light in the box's bounding sphere: its irradiance is unbounded near it, no skip is bounded"
               : "the medium emits (EmissionRadiance): no skip is planned",
      0.0 });
    return 0.0;
  }
  const double a = -std::expm1(-tauMax);
  const double single = source * a;
  double spent = 0;
  if (multiple)
  {
    const double q = omega * a;
    const double le = omega * b * a;
    const double bound = q < 1 ? le + (single + le) * q / (1 - q) : std::numeric_limits<double>::infinity();
    if (bound <= 0.5 * budget)
    {
      s.Model = OpticalModel::SingleScatteringShadows;
      spent += bound;
      plan.Effects.push_back({ "multiple scattering", false,
        "orders >= 2 and the environment bounded by albedo " + Str(omega) + " and optical depth " + Str(tauMax),
        bound });
    }
    else
    {
      plan.Effects.push_back({ "multiple scattering", true,
        "orders >= 2 and the environment could add " + Str(bound), 0.0 });
      return spent;
    }
  }
  if (s.Model == OpticalModel::SingleScatteringShadows)
  {
    const double bound = single * a;
    if (spent + bound <= 0.5 * budget)
    {
      s.Model = OpticalModel::SingleScattering;
      spent += bound;
      plan.Effects.push_back({ "shadows", false,
        "optical depth towards the lights <= " + Str(tauMax) + " on the longest chord", bound });
    }
    else
    {
      plan.Effects.push_back({ "shadows", true, "dropping them could change the image by " + Str(bound), 0.0 });
    }
  }
  plan.Effects.push_back({ "single scattering", true,
    "lights of irradiance " + Str(irradiance) + ", albedo up to " + Str(omega) +
      (phong.Enabled ? ", Phong-shaded where a normal is defined" : ""),
    0.0 });
  return spent;
}

/// What one light path of multiple scattering (Scattering.cxx, MultipleScatteringRows) can
/// carry, from the scene alone. With omega the largest albedo, E the lights' irradiance
/// bound, p_max the phase maximum, e_max the largest EmissionRadiance channel, b the
/// background (environment) radiance, a = 1 - e^-tau (tau on the box's longest chord), the
/// roulette's cap s_max = 0.95 and gamma = max(1, omega / s_max):
/// - the throughput's largest channel before event j is P_j <= gamma^j: P_0 = 1; the albedo
///   multiplies it by at most omega (Q_j <= omega P_j); from event RouletteFrom - 1 on the
///   roulette divides by min(Q_j, s_max), giving max(1, Q_j / s_max) <= gamma P_j;
/// - event j adds P_j e_max (emission) + Q_j E p_max (next-event estimation, transmittance
///   <= 1) <= gamma^j C, C = e_max + omega p_max E; an escape after N >= 1 events adds at
///   most gamma^N b: a path of N events carries X_N <= C sum_{j < N} gamma^j + b gamma^N;
/// - each event needs a real collision, at most a likely from any point in any direction
///   (delta tracking samples the free flight exactly), and from event RouletteFrom on a
///   roulette survival, at most s = min(omega, s_max) (P_j = 1 when omega <= s_max), so
///   P(N >= k) <= a^k s^max(0, k - RouletteFrom); N <= MaxEvents always.
/// The displayed channel adds B t, t the ratio-tracked view transmittance in [0, 1].
struct PathReach
{
  double Source = 0;     ///< C, per event
  double Escape = 0;     ///< b
  double Displayed = 0;  ///< B (BackgroundRadianceBound)
  double LogCollide = 0; ///< ln a
  double LogSurvive = 0; ///< ln s
  double LogGrowth = 0;  ///< ln gamma
  bool Bounded = true;   ///< false: a light inside the box's bounding sphere
};

PathReach PathReachOf(const Scene& scene, const RenderSettings& settings)
{
  PathReach r;
  const MediumReach reach = ReachOf(*scene.TransferFunction, *scene.Volume);
  double chord = 0, voxel = 0;
  BoxLengths(*scene.Volume, chord, voxel);
  const double omega = std::min(reach.MaxSourceColour, 1.0);
  const double irradiance = IrradianceBound(scene, chord, r.Bounded);
  const double* emitted = settings.Scattering.EmissionRadiance;
  r.Source = std::max({ emitted[0], emitted[1], emitted[2], 0.0 }) +
    omega * HenyeyGreenstein(scene.PhaseAnisotropy).MaxDensity() * irradiance;
  r.Escape = std::max(*std::max_element(scene.BackgroundRadiance, scene.BackgroundRadiance + 3), 0.0);
  r.Displayed = std::max(settings.BackgroundRadianceBound, 0.0);
  r.LogCollide = std::log(-std::expm1(-reach.MaxExtinction * chord));
  r.LogSurvive = std::log(std::min(omega, MultipleScatteringMaxSurvival));
  r.LogGrowth = std::log(std::max(1.0, omega / MultipleScatteringMaxSurvival));
  return r;
}

/// ln P(N >= k) (bound above).
double LogEventsTail(const PathReach& r, int k)
{
  if (k > MultipleScatteringMaxEvents)
  {
    return -std::numeric_limits<double>::infinity();
  }
  return k * r.LogCollide + std::max(0, k - MultipleScatteringRouletteFrom) * r.LogSurvive;
}

/// The largest radiance a path of n events carries, X_n above.
double PathValueBound(const PathReach& r, int n)
{
  double sum = 0, growth = 1; // gamma^j
  for (int j = 0; j < n; ++j)
  {
    sum += growth * r.Source;
    growth *= std::exp(r.LogGrowth);
  }
  return sum + (n > 0 ? growth * r.Escape : 0.0);
}

/// The noise terms for `samples` paths per pixel over `pixels` pixels at `confidence`:
/// sets PathEvents, PathRange, NoiseDeviations and NoiseRangeTerm of `plan`.
void NoiseTerms(EffectPlan& plan, const PathReach& r, double pixels, double samples, double confidence)
{
  const double alpha = std::clamp(1.0 - confidence, 1.0e-300, 1.0);
  // Half of alpha: that some path of the frame has PathEvents events or more.
  const double logTail = std::log(0.5 * alpha) - std::log(std::max(pixels * samples, 1.0));
  int k = 1;
  while (LogEventsTail(r, k) > logTail)
  {
    ++k;
  }
  plan.PathEvents = k;
  // The truncated paths (N < k) are within [0, PathRange]; the expected radiance of those
  // with N >= k, the truncation's bias, is at most sum_{n >= k} P(N >= n) X_n.
  plan.PathRange = PathValueBound(r, k - 1) + r.Displayed;
  double bias = 0;
  const double growthPerEvent = std::exp(r.LogGrowth);
  double growth = std::exp((k - 1) * r.LogGrowth);      // gamma^(n - 1)
  double sources = PathValueBound(r, k - 1) - (k > 1 ? growth * r.Escape : 0.0); // C sum_{j < n - 1}
  for (int n = k; n <= MultipleScatteringMaxEvents; ++n)
  {
    sources += growth * r.Source; // now C sum_{j < n} gamma^j
    growth *= growthPerEvent;     // gamma^n
    const double value = sources + growth * r.Escape;
    // (A tail that underflows where the value overflows: 0 * inf, taken as unbounded.)
    const double term = value < std::numeric_limits<double>::infinity()
      ? std::exp(LogEventsTail(r, n)) * value
      : std::numeric_limits<double>::infinity();
    bias += term;
    if (!(term > 1.0e-18 * bias) || !std::isfinite(bias))
    {
      break; // the terms fall geometrically (ratio at most a omega) once they are this small
    }
  }
  // The other half over the 3 channels of every pixel, two-sided (Maurer and Pontil 2009,
  // Theorem 4, each side at delta / 2): |mean - E| <= sqrt(2 V ln(4 / delta) / n) +
  // 7 R ln(4 / delta) / (3 (n - 1)), V the sample variance.
  const double delta = 0.5 * alpha / (3.0 * std::max(pixels, 1.0));
  const double log4 = std::log(4.0 / delta);
  plan.NoiseDeviations = std::sqrt(2.0 * log4);
  plan.NoiseRangeTerm = samples >= 2 && r.Bounded
    ? 7.0 * plan.PathRange * log4 / (3.0 * (samples - 1.0)) + bias
    : std::numeric_limits<double>::infinity();
}

/// The standard error of pixel p's displayed channel c, radiance + B transmittance (the two
/// sample deviations added: the deviation of a sum is at most the sum of the deviations).
double DisplayedStdError(const RadianceAccumulator& samples, double bg, std::size_t p, int c)
{
  return samples.StdError(p, c) + bg * samples.StdError(p, 3);
}

/// The largest displayed standard error over the pixels of `samples`.
double LargestDisplayedStdError(const RadianceAccumulator& samples, double bg)
{
  double worst = 0;
  const std::size_t n = static_cast<std::size_t>(samples.Width()) * samples.Height();
  for (std::size_t p = 0; p < n; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      worst = std::max(worst, DisplayedStdError(samples, bg, p, c));
    }
  }
  return worst;
}

/// Multiple scattering kept: the least samples per pixel whose bound meets the noise
/// budget, from the largest per-ray standard deviation of a pilot on the check grid
/// (sigma / sqrt(n) per pixel) and the proven path range (which needs no pilot).
void PlanNoise(EffectPlan& plan, const Scene& scene, const EffectPlanRequest& request,
  double bg, const ParallelFor& parallelFor)
{
  RenderSettings& s = plan.Settings;
  CheckGrid grid = MakeCheckGrid(scene, request.CheckRays);
  plan.CheckRayCount = grid.View.Rays.Width() * grid.View.Rays.Height();
  RenderSettings pilot = s;
  const int pilotSamples = std::max(request.PilotSamples, 2);
  pilot.Scattering.SamplesPerPixel = pilotSamples;
  pilot.Scattering.Seed = s.Scattering.Seed ^ 0x9e3779b9u; // not the frame's own paths
  RadianceAccumulator samples;
  RenderScatteringSamples(grid.View, pilot, samples, parallelFor);
  plan.CheckRenders = 1;
  const double sigma = std::sqrt(static_cast<double>(pilotSamples)) * LargestDisplayedStdError(samples, bg);
  const double pixels = static_cast<double>(scene.Rays.Width()) * scene.Rays.Height();
  const PathReach reach = PathReachOf(scene, s);
  plan.NoiseConfidence = request.NoiseConfidence;
  const double budget = plan.TargetError - plan.SkippedEffectsBound;
  auto bound = [&](int n) {
    NoiseTerms(plan, reach, pixels, n, request.NoiseConfidence);
    return plan.NoiseDeviations * sigma / std::sqrt(static_cast<double>(n)) + plan.NoiseRangeTerm;
  };
  // At least the pilot's count: fewer samples give too unreliable a standard error. The
  // bound falls with n (the range term as ln(n) / n): the least n by bisection.
  const int maxSamples = std::max(request.MaxSamplesPerPixel, pilotSamples);
  int lo = pilotSamples, hi = maxSamples;
  if (bound(lo) > budget)
  {
    while (hi - lo > 1)
    {
      const int mid = lo + (hi - lo) / 2;
      (bound(mid) > budget ? lo : hi) = mid;
    }
  }
  else
  {
    hi = lo;
  }
  const int n = hi;
  s.Scattering.SamplesPerPixel = n;
  plan.NoiseBound = bound(n);
  plan.Effects.push_back({ "samples per pixel", true,
    std::to_string(n) + " light paths (pilot: " + std::to_string(pilotSamples) + " on " +
      std::to_string(plan.CheckRayCount) + " rays, largest deviation " + Str(sigma) +
      "; a path carries at most " + Str(plan.PathRange) + " below " + std::to_string(plan.PathEvents) +
      " events), noise <= " + Str(plan.NoiseBound) + " with confidence " + Str(request.NoiseConfidence) +
      (plan.NoiseBound > budget ? ": above its budget " + Str(budget) + " at the most samples allowed" : ""),
    0.0 });
  plan.EstimatedTotalError = plan.SkippedEffectsBound + plan.NoiseBound;
}

} // namespace

std::string EffectPlan::Describe() const
{
  std::ostringstream s;
  s.precision(3);
  s << "model: " << ModelName(this->Settings.Model) << "\n";
  for (const PlannedEffect& e : this->Effects)
  {
    s << e.Name << ": " << (e.On ? "on" : "skipped") << " (" << e.Why << ")";
    if (!e.On)
    {
      s << ", error bound " << e.ErrorBound;
    }
    s << "\n";
  }
  s << "sample distance: " << this->Settings.SampleDistance
    << ", early-termination error: " << this->Settings.EarlyTerminationError << "\n";
  s << "target error " << this->TargetError << ": skipped effects <= "
    << this->SkippedEffectsBound << ", termination <= " << this->TerminationBound
    << ", step ~ " << this->StepErrorEstimate << " (" << this->CheckRayCount << " check rays, "
    << this->CheckRenders << " renders)";
  if (this->Settings.Model == OpticalModel::MultipleScattering)
  {
    s << ", noise <= " << this->NoiseBound << " (" << this->Settings.Scattering.SamplesPerPixel
      << " samples per pixel: " << this->NoiseDeviations << " standard errors + " << this->NoiseRangeTerm
      << " for paths of at most " << this->PathRange << ", at confidence " << this->NoiseConfidence << ")";
  }
  s << ", total ~ " << this->EstimatedTotalError << "\n";
  return s.str();
}

EffectPlan PlanEffects(const Scene& scene, const RenderSettings& requested,
  const EffectPlanRequest& request, const ParallelFor& parallelFor)
{
  EffectPlan plan;
  plan.Settings = requested;
  plan.TargetError = request.TargetError;
  const bool planned = requested.Blend == BlendMode::Composite && !scene.Classified &&
    Validate(scene, requested).empty() && request.TargetError > 0 &&
    std::isfinite(request.TargetError);
  if (!planned)
  {
    plan.StepErrorEstimate = std::numeric_limits<double>::quiet_NaN();
    plan.EstimatedTotalError = plan.StepErrorEstimate;
    plan.Effects.push_back({ "planning", false,
      "only the composite blend of a valid scalar volume with a finite positive target error is "
      "planned: the requested settings are used as they are",
      plan.StepErrorEstimate });
    return plan;
  }

  const double e = request.TargetError;
  const double bg = std::max(requested.BackgroundRadianceBound, 0.0);
  const MediumReach reach = ReachOf(*scene.TransferFunction, *scene.Volume);
  double chord = 0, voxel = 0;
  BoxLengths(*scene.Volume, chord, voxel);
  const double tauMax = reach.MaxExtinction * chord; // optical depth of the longest chord

  RenderSettings& s = plan.Settings;
  s.Walk = Traversal::Equidistant;
  s.Rule = Quadrature::Midpoint;
  if (IsScattering(requested.Model))
  {
    if (reach.MaxExtinction == 0)
    {
      s.Model = OpticalModel::AbsorptionOnly; // L = 0, T = 1: nothing scatters
      plan.Effects.push_back({ "medium", false,
        "the transfer function is transparent over the data's scalar range: nothing to integrate", 0.0 });
      s.SampleDistance = voxel;
      s.EarlyTerminationError = 0.0;
      return plan;
    }
    plan.SkippedEffectsBound = PlanScattering(plan, scene, reach, tauMax, chord, e);
  }
  const bool emits = !IsScattering(requested.Model) && requested.Model != OpticalModel::AbsorptionOnly;
  const bool absorbs = !IsScattering(requested.Model) && requested.Model != OpticalModel::EmissionOnly;
  const bool visible = (absorbs && reach.MaxExtinction > 0) ||
    (emits && (absorbs ? reach.MaxExtinction : reach.MaxGlow) > 0 && reach.MaxSourceColour > 0);
  if (!visible && !IsScattering(requested.Model))
  {
    // Nothing the data reaches absorbs or emits: L = 0, T = 1 whatever the step (emission
    // only never absorbs: kept, its source is zero; otherwise nothing has extinction).
    s.Model = absorbs ? OpticalModel::AbsorptionOnly : OpticalModel::EmissionOnly;
    plan.Effects.push_back({ "medium", false,
      "the transfer function is transparent (and dark) over the data's scalar range "
      "[" + Str(scene.Volume->RangeMin()) + ", " + Str(scene.Volume->RangeMax()) + "]: nothing to integrate",
      0.0 });
    s.SampleDistance = voxel;
    s.EarlyTerminationError = 0.0;
    plan.CheckRayCount = 0;
    plan.EstimatedTotalError = 0.0;
    return plan;
  }
  if (emits && reach.MaxSourceColour == 0)
  {
    s.Model = OpticalModel::AbsorptionOnly; // exact: the source term c sigma is zero
    plan.Effects.push_back({ "emission", false,
      "the colour is zero wherever the medium absorbs: absorption only is the same image", 0.0 });
  }
  else if (emits)
  {
    plan.Effects.push_back({ "emission", true, "the medium's colour reaches " + Str(reach.MaxSourceColour), 0.0 });
  }
  if (absorbs && s.Model == OpticalModel::EmissionAbsorption)
  {
    // Emission only instead: radiance off by at most c_max max(tau^2 / 2, (sigma - g)_max
    // chord) (the attenuated source int c sigma (1 - e^-tau) <= c tau^2 / 2, and g <= sigma
    // under-counts by at most that deficit), and the background shows through with T = 1
    // instead of e^-tau >= 1 - tau: B tau more.
    const double bound = reach.MaxSourceColour *
        std::max(0.5 * tauMax * tauMax, reach.MaxGlowDeficit * chord) + bg * tauMax;
    if (bound <= 0.5 * e)
    {
      s.Model = OpticalModel::EmissionOnly;
      plan.SkippedEffectsBound += bound;
      plan.Effects.push_back({ "absorption", false,
        "optically thin: optical depth <= " + Str(tauMax) + " on the longest chord", bound });
    }
    else
    {
      plan.Effects.push_back({ "absorption", true,
        "optical depth up to " + Str(tauMax) + ": emission only could be off by " + Str(bound), 0.0 });
    }
  }
  else if (absorbs)
  {
    plan.Effects.push_back({ "absorption", true, "optical depth up to " + Str(tauMax), 0.0 });
  }
  if (s.Scattering.Shading.Enabled && IsScattering(s.Model))
  {
    plan.Effects.push_back({ "gradients", true, "Phong shading reads the normals", 0.0 });
  }
  else
  {
    plan.Effects.push_back({ "gradients", false,
      "nothing in this render reads them (no shading, no gradient opacity)", 0.0 });
  }
  if (s.Model == OpticalModel::MultipleScattering)
  {
    // Monte Carlo: no sampling step (tracking is exact, unbiased), the error is noise.
    PlanNoise(plan, scene, request, bg, parallelFor);
    return plan;
  }

  // The rest of the budget: a quarter to early termination (a rigorous bound), the rest to
  // the step (an estimate, below).
  const double rest = e - plan.SkippedEffectsBound;
  s.EarlyTerminationError = 0.25 * rest;
  plan.TerminationBound = s.EarlyTerminationError;
  const double stepBudget = rest - plan.TerminationBound;

  // Step search on the check grid, coarse to fine from one voxel (coarser steps alias
  // the trilinear field, whose features are a voxel wide). The check
  // renders terminate with a negligible error so that termination noise does not pose as
  // step error.
  CheckGrid grid = MakeCheckGrid(scene, request.CheckRays);
  plan.CheckRayCount = grid.View.Rays.Width() * grid.View.Rays.Height();
  RenderSettings check = s;
  check.Jitter = false;
  check.EarlyTerminationError = 1.0e-3 * stepBudget;
  constexpr int finestLevel = 10; // 1/1024 voxel
  const double richardson = 1.0 / (1.0 - std::pow(0.5, RuleOrder(s)));
  Image coarse, fine;
  // The ladder starts at one voxel or, below that, at the step that resolves the narrowest
  // extinction peak (a-priori, see NarrowestPeakLength).
  const double peakLength = NarrowestPeakLength(*scene.TransferFunction, *scene.Volume);
  int firstLevel = 0;
  double h = voxel;
  while (h > peakLength && firstLevel < finestLevel)
  {
    h *= 0.5;
    ++firstLevel;
  }
  check.SampleDistance = h;
  Render(grid.View, check, coarse, parallelFor);
  plan.CheckRenders = 1;
  double estimate = std::numeric_limits<double>::infinity();
  for (int level = firstLevel; level < finestLevel; ++level)
  {
    check.SampleDistance = 0.5 * h;
    Render(grid.View, check, fine, parallelFor);
    ++plan.CheckRenders;
    estimate = StepSafety * richardson * DisplayedDifference(coarse, fine, bg);
    if (estimate <= stepBudget)
    {
      break;
    }
    h *= 0.5;
    std::swap(coarse, fine);
  }
  s.SampleDistance = h;
  plan.StepErrorEstimate = estimate;
  plan.Effects.push_back({ "sampling step", true,
    Str(h / voxel) + " voxel (" + Str(h) + " world units" +
      (firstLevel > 0 ? "; the narrowest extinction peak is " + Str(peakLength / voxel) + " voxel long" : "") +
      "), estimated error " + Str(estimate) +
      (estimate <= stepBudget ? "" : ": above its budget " + Str(stepBudget) + " at the finest step tried"),
    0.0 });
  plan.EstimatedTotalError = plan.SkippedEffectsBound + plan.TerminationBound + plan.StepErrorEstimate;
  return plan;
}

namespace
{
/// Whether pixel p's ray may have been stopped early: its transmittance reached the cutoff
/// (the float pixel compared with a margin of float rounding).
bool MayHaveStopped(const Image& image, std::size_t p, double cutoff)
{
  return image.Transmittance[p] <= cutoff * (1.0 + 1.0e-6);
}

/// How the termination error granted splits between the view rays (spent only where a
/// pixel's transmittance reached ViewCutoff) and the shadow rays (spent anywhere).
struct TerminationShares
{
  double View = 0, Shadow = 0, ViewCutoff = 0;
};

TerminationShares SharesOf(const EffectPlan& plan, const Scene& scene)
{
  TerminationShares t;
  const RenderSettings& s = plan.Settings;
  const double granted = s.EarlyTerminationError;
  // The renderers' cutoff is share / max(S + B, 1) with S >= 0 the largest source the
  // model can have (a bound that depends on the model), so share / max(B, 1) bounds it from
  // above whatever S is: a ray that stopped has a transmittance below that.
  if (!IsScattering(s.Model))
  {
    t.View = granted;
    t.ViewCutoff = TerminationTransmittance(granted, 0.0, s.BackgroundRadianceBound);
    return t;
  }
  // Single scattering: with shadows the view and the shadow rays get half each.
  const bool shadows = s.Model == OpticalModel::SingleScatteringShadows;
  t.View = shadows ? 0.5 * granted : granted;
  t.ViewCutoff = TerminationTransmittance(t.View, 0.0, s.BackgroundRadianceBound);
  if (shadows)
  {
    // A shadow ray stops only once its transmittance is below the cutoff; no ray through
    // the box gets below e^-tau on its longest chord.
    double chord = 0, voxel = 0;
    BoxLengths(*scene.Volume, chord, voxel);
    const double tauMax = ReachOf(*scene.TransferFunction, *scene.Volume).MaxExtinction * chord;
    t.Shadow = std::exp(-tauMax) > t.ViewCutoff ? 0.0 : 0.5 * granted;
  }
  return t;
}
} // namespace

void SettleTermination(EffectPlan& plan, const Scene& scene, const Image& image)
{
  if (!(plan.StepErrorEstimate >= 0) || plan.TerminationBound == 0 || !scene.TransferFunction ||
    !scene.Volume || plan.Settings.Model == OpticalModel::MultipleScattering)
  {
    return;
  }
  const TerminationShares t = SharesOf(plan, scene);
  bool stopped = false;
  for (std::size_t p = 0; p < image.Transmittance.size() && !stopped; ++p)
  {
    stopped = MayHaveStopped(image, p, t.ViewCutoff);
  }
  plan.TerminationBound = std::min(plan.TerminationBound, (stopped ? t.View : 0.0) + t.Shadow);
  plan.EstimatedTotalError = plan.SkippedEffectsBound + plan.TerminationBound + plan.StepErrorEstimate;
}

void SettleNoise(EffectPlan& plan, const Scene& scene, const RadianceAccumulator& samples)
{
  plan.PixelNoiseBound.clear();
  if (plan.Settings.Model != OpticalModel::MultipleScattering || !(plan.NoiseConfidence > 0) ||
    !(plan.NoiseConfidence < 1) || !scene.TransferFunction || !scene.Volume)
  {
    return;
  }
  const std::size_t pixels = static_cast<std::size_t>(samples.Width()) * samples.Height();
  const double bg = std::max(plan.Settings.BackgroundRadianceBound, 0.0);
  // The terms for the frame rendered: its pixels and its own sample count.
  NoiseTerms(plan, PathReachOf(scene, plan.Settings), static_cast<double>(pixels), samples.Samples(),
    plan.NoiseConfidence);
  plan.PixelNoiseBound.resize(pixels);
  plan.NoiseBound = 0;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    double se = 0;
    for (int c = 0; c < 3; ++c)
    {
      se = std::max(se, DisplayedStdError(samples, bg, p, c));
    }
    const double bound = plan.NoiseDeviations * se + plan.NoiseRangeTerm;
    // Rounded up to float: the stored bound is never below the one derived.
    plan.PixelNoiseBound[p] = std::nextafter(static_cast<float>(bound), std::numeric_limits<float>::infinity());
    plan.NoiseBound = std::max(plan.NoiseBound, bound);
  }
  plan.EstimatedTotalError = plan.SkippedEffectsBound + plan.NoiseBound;
}

double NoiseQuantile(double confidence, double comparisons)
{
  const double tail = std::max(1.0 - confidence, 1.0e-300) / std::max(comparisons, 1.0);
  double lo = 0, hi = 40; // erfc(40 / sqrt 2) underflows: far beyond any tail asked for
  for (int i = 0; i < 100; ++i)
  {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > tail ? lo : hi) = mid;
  }
  return hi;
}

std::vector<float> PixelErrorEstimate(
  const Scene& scene, const EffectPlan& plan, const Image& image, const ParallelFor& parallelFor)
{
  const std::size_t n = image.Transmittance.size();
  if (plan.Settings.Model == OpticalModel::MultipleScattering && plan.PixelNoiseBound.size() == n)
  {
    std::vector<float> out(n);
    for (std::size_t p = 0; p < n; ++p)
    {
      out[p] = std::nextafter(static_cast<float>(plan.SkippedEffectsBound + plan.PixelNoiseBound[p]),
        std::numeric_limits<float>::infinity());
    }
    return out;
  }
  if (!(plan.StepErrorEstimate >= 0) || plan.Settings.Model == OpticalModel::MultipleScattering)
  {
    return std::vector<float>(n, std::numeric_limits<float>::quiet_NaN());
  }
  const TerminationShares t = SharesOf(plan, scene);
  auto exact = [&](std::size_t p) {
    const double termination = (MayHaveStopped(image, p, t.ViewCutoff) ? t.View : 0.0) + t.Shadow;
    return plan.SkippedEffectsBound + std::min(plan.TerminationBound, termination);
  };
  std::vector<float> out(n);
  if (plan.CheckRayCount == 0)
  {
    for (std::size_t p = 0; p < n; ++p)
    {
      out[p] = static_cast<float>(exact(p)); // nothing visible: no step error
    }
    return out;
  }
  const int order = RuleOrder(plan.Settings);
  RenderSettings doubled = plan.Settings;
  doubled.SampleDistance *= 2.0;
  Image coarse;
  Render(scene, doubled, coarse, parallelFor);
  const double bg = std::max(plan.Settings.BackgroundRadianceBound, 0.0);
  // A pixel's own change can vanish where its error changes sign between the two steps;
  // the error varies smoothly across pixels, so the largest change of the 3 x 3
  // neighbourhood is taken.
  const int w = image.Width, h = image.Height;
  std::vector<double> change(n);
  for (std::size_t p = 0; p < n; ++p)
  {
    change[p] = DisplayedDifference(coarse, image, bg, p);
  }
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      double c = 0.0;
      for (int j = std::max(y - 1, 0); j <= std::min(y + 1, h - 1); ++j)
      {
        for (int i = std::max(x - 1, 0); i <= std::min(x + 1, w - 1); ++i)
        {
          c = std::max(c, change[static_cast<std::size_t>(j) * w + i]);
        }
      }
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      out[p] = static_cast<float>(exact(p) + StepSafety * c / (std::pow(2.0, order) - 1.0));
    }
  }
  return out;
}

} // namespace vo
