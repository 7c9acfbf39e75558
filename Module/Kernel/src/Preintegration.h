// VolumeOptics kernel (internal): the analytic (pre-integrated) quadrature -- the optics of
// a ray piece along which the scalar is linear, through the TF table, at a bounded cost.
//
// What is integrated: the table as rendered, i.e. extinction, glow and colour linear in
// the table coordinate between entries (the reference of every rule in this kernel; see
// docs/analytic.md for why not the TF's own nodes). A piece crossing at most
// MaxExactSubPieces - 1 entries is split at them and each sub-piece integrated exactly
// (LinearPieceOptics). A piece crossing more is cut into K <= ApproximateSubPieces parts
// of equal optical depth (K from the depth: ApproximatePartCount), found from the table's
// running integrals (TableIntegral): the transmittance of the piece and the optical depth
// and source integral of every part are exact; only the weighting of the source by e^-tau
// inside a part is approximated, with the part's mean colour. Error bound of that approximation, per channel:
//   |L - L_exact| <= R (1 - e^-tau') min(1, tau' / (2 K)) + e^-DepthCutoff C_max,
// R the colour's range over the piece, tau' = min(tau, DepthCutoff), K the part count,
// C_max the table's largest source radiance (derivation in docs/analytic.md).
//
// Also Quadrature::Preintegrated (the end of this file): the whole piece as one such part,
// its integrals from the running integrals at its two ends (RunningTable, RunningLanes,
// OnePartLanes), one definition for the ray-by-ray loop and the AVX2 packet loop.
#pragma once

#include "Batch.h" // PieceLanes
#include "vo/Render.h"
#include "vo/TransferFunction.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace vo
{
namespace detail
{

/// Work done by PreintegratedOptics, counted for tests and benchmarks.
struct PreintegrationCost
{
  long long SubPieces = 0; ///< sub-pieces integrated (exact or approximate)
  long long GaussParts = 0; ///< Gauss-Legendre parts (4 or 8 exponentials each)
};

/// A piece that crosses fewer entries than this is split at every one and integrated
/// exactly; beyond, at most ApproximateSubPieces parts of equal optical depth.
constexpr int MaxExactSubPieces = 4;
constexpr int ApproximateSubPieces = 8;
/// The parts of a piece of (emitting) optical depth tau' are as few as keep the source
/// error bound's factor min(1, tau' / 2K) at or below this, up to ApproximateSubPieces
/// (the error then is at most SourceErrorFactor times the colour range times the opacity).
constexpr double SourceErrorFactor = 1.0 / 8;
/// Optical depth beyond which the rest of a piece is only absorbed: its source would add
/// at most e^-40 < 4.3e-18 of the brightest colour.
constexpr double DepthCutoff = 40.0;
constexpr double TransmittanceCutoff = 4.248354255291589e-18; // e^-DepthCutoff

/// The part count for an emitting optical depth tau' (see SourceErrorFactor).
inline int ApproximatePartCount(double emittingDepth)
{
  const double wanted = std::ceil(emittingDepth / (2.0 * SourceErrorFactor));
  return static_cast<int>(std::clamp(wanted, 1.0, static_cast<double>(ApproximateSubPieces)));
}

/// Gauss-Legendre rules on [0, 1], exact for polynomials of degree 2n - 1. On the
/// integrands below (a quadratic times e^-tau, tau quadratic) the measured worst relative
/// error over 200000 random ends (docs/analytic.md) is 3e-12 for the 8-point rule on a
/// part of depth 1 and 2e-15 at depth 1/8; 6e-9 for the 4-point rule on a piece of depth
/// <= 1/16 (FewPointsDepth) -- a tenth of the float rounding of the radiance returned.
struct GaussLegendre8
{
  static constexpr int N = 8;
  static constexpr double X[8] = { 0.019855071751231856, 0.10166676129318664,
    0.2372337950418355, 0.4082826787521751, 0.5917173212478249, 0.7627662049581645,
    0.8983332387068134, 0.9801449282487681 };
  static constexpr double W[8] = { 0.05061426814518813, 0.11119051722668724,
    0.15685332293894363, 0.18134189168918100, 0.18134189168918100, 0.15685332293894363,
    0.11119051722668724, 0.05061426814518813 };
};
struct GaussLegendre4
{
  static constexpr int N = 4;
  static constexpr double X[4] = { 0.06943184420297371, 0.33000947820757187,
    0.6699905217924281, 0.9305681557970263 };
  static constexpr double W[4] = { 0.17392742256872692, 0.3260725774312731,
    0.3260725774312731, 0.17392742256872692 };
};
/// Largest optical depth of a linear piece integrated by GaussLegendre4.
constexpr double FewPointsDepth = 1.0 / 16;

/// Exact optics of a piece of length l along which extinction, glow and colour vary
/// linearly from m0 to m1. tau is quadratic in closed form; the emission integral
/// int sigma c e^-tau is split where tau reaches 1, 2, ... (up to DepthCutoff: beyond,
/// less than e^-40 of the source is left) and each part integrated by Gauss-Legendre.
template <OpticalModel M>
SegmentOptics LinearPieceOptics(const MediumSample& m0, const MediumSample& m1, double l,
  PreintegrationCost* cost = nullptr)
{
  SegmentOptics out;
  if constexpr (M == OpticalModel::EmissionOnly)
  {
    // int_0^1 (g0 + dg u)(c0 + dc u) du, exactly.
    const double g0 = m0.Glow, dg = static_cast<double>(m1.Glow) - m0.Glow;
    for (int c = 0; c < 3; ++c)
    {
      const double c0 = m0.Color[c], dc = static_cast<double>(m1.Color[c]) - m0.Color[c];
      out.Radiance[c] = SaturatedFloat(l * (g0 * c0 + 0.5 * (g0 * dc + c0 * dg) + dg * dc / 3.0));
    }
    return out;
  }
  const double s0 = m0.Extinction, ds = static_cast<double>(m1.Extinction) - m0.Extinction;
  const double qa = ds / (2.0 * l); // tau(x) = s0 x + qa x^2, increasing since sigma >= 0
  auto tau = [&](double x) { return x * (s0 + qa * x); };
  const double total = tau(l);
  Attenuation(total, out.Transmittance, out.Opacity);
  if constexpr (M == OpticalModel::EmissionAbsorption)
  {
    if (ds == 0 && std::equal(m0.Color, m0.Color + 3, m1.Color))
    {
      // Constant extinction and colour (a TF plateau): L = c (1 - e^-tau), one
      // exponential instead of 8 per part.
      for (int c = 0; c < 3; ++c)
      {
        out.Radiance[c] = SaturatedFloat(m0.Color[c] * out.Opacity);
      }
      return out;
    }
    double L[3] = { 0, 0, 0 };
    // The source over [x0, x1] by the rule R.
    auto part = [&](auto rule, double x0, double x1) {
      using R = decltype(rule);
      const double h = x1 - x0;
      const double perLength = 1.0 / l;
      for (int g = 0; g < R::N; ++g)
      {
        const double x = x0 + h * R::X[g], u = x * perLength;
        const double w = h * R::W[g] * (s0 + ds * u) * std::exp(-tau(x));
        for (int c = 0; c < 3; ++c)
        {
          L[c] += w * (m0.Color[c] + (static_cast<double>(m1.Color[c]) - m0.Color[c]) * u);
        }
      }
    };
    const int parts = static_cast<int>(std::min(std::ceil(total), DepthCutoff));
    if (total <= FewPointsDepth)
    {
      part(GaussLegendre4{}, 0.0, l);
    }
    else
    {
      double x0 = 0;
      for (int k = 1; k <= parts; ++k)
      {
        // Where tau = k, in the cancellation-free root of qa x^2 + s0 x - k = 0.
        const double disc = std::max(s0 * s0 + 4.0 * qa * k, 0.0); // >= 0 up to rounding
        const double x1 = (k >= parts) ? l : std::min(2.0 * k / (s0 + std::sqrt(disc)), l);
        part(GaussLegendre8{}, x0, x1);
        x0 = x1;
      }
    }
    if (cost)
    {
      cost->GaussParts += std::max(parts, 1); // a 4-point part counted as one
    }
    for (int c = 0; c < 3; ++c)
    {
      out.Radiance[c] = SaturatedFloat(L[c]);
    }
  }
  return out;
}

/// Light through `first` then `second` (in ray order), as one piece.
inline SegmentOptics Then(const SegmentOptics& first, const SegmentOptics& second)
{
  SegmentOptics s;
  s.Transmittance = first.Transmittance * second.Transmittance;
  s.Opacity = first.Opacity + first.Transmittance * second.Opacity;
  for (int c = 0; c < 3; ++c)
  {
    s.Radiance[c] = SaturatedFloat(first.Radiance[c] + first.Transmittance * second.Radiance[c]);
  }
  return s;
}

/// The piece split at every entry it crosses (exact for the table's linear
/// interpolation); once its optical depth passes DepthCutoff the rest is only absorbed,
/// with the depth from the running integrals.
template <OpticalModel M>
SegmentOptics SplitAtEntries(const TransferFunctionTable& tf, double xa, double xb, double length,
  PreintegrationCost* cost)
{
  SegmentOptics total;
  double u0 = 0, x0 = xa;
  MediumSample m0 = tf.AtCoordinate(static_cast<float>(xa));
  bool absorbedOnly = false; // past the depth cutoff
  auto piece = [&](double x, double u1) {
    if (absorbedOnly)
    {
      return;
    }
    const MediumSample m1 = tf.AtCoordinate(static_cast<float>(x));
    if (u1 > u0 && (M == OpticalModel::EmissionOnly ? m0.Glow > 0.f || m1.Glow > 0.f
                                                     : m0.Extinction > 0.f || m1.Extinction > 0.f))
    {
      // A sub-piece with neither absorption nor glow at its ends has none inside: it is
      // the identity and skipped.
      total = Then(total, LinearPieceOptics<M>(m0, m1, (u1 - u0) * length, cost));
      if (cost)
      {
        ++cost->SubPieces;
      }
    }
    m0 = m1;
    u0 = u1;
    x0 = x;
    if (M != OpticalModel::EmissionOnly && u1 < 1.0 && total.Transmittance < TransmittanceCutoff)
    {
      absorbedOnly = true;
      const double rest =
        tf.IntegralBetween(std::min(x0, xb), std::max(x0, xb), IntegralFields::Depth).Depth *
        (length / std::fabs(xb - xa));
      total.Transmittance *= std::exp(-rest);
      total.Opacity = 1.0 - total.Transmittance; // T < e^-40: no cancellation
    }
  };
  if (xa < xb)
  {
    for (double node = std::floor(xa) + 1; node < xb; ++node)
    {
      piece(node, (node - xa) / (xb - xa));
    }
  }
  else if (xa > xb)
  {
    for (double node = std::ceil(xa) - 1; node > xb; --node)
    {
      piece(node, (xa - node) / (xa - xb));
    }
  }
  piece(xb, 1.0);
  return total;
}

/// The extinction-weighted mean colour int sigma c / int sigma of a part, from those two
/// integrals (over the same interval, in any common unit; `depth` <= 0: no absorption, mean
/// 0). Rounding of differences of running integrals can push the quotient outside the
/// colours the part reads: it is clamped to [0, brightest] (the table's MaxSourceRadiance),
/// which bounds every such colour.
/// One definition for one part (V = double) and for SIMD lanes of parts (GCC vector types,
/// whose comparisons and ?: act per lane); the ?: are std::max(x, 0) and std::min(x,
/// brightest) operation for operation.
template <class V>
VO_INLINE void MeanColour(const V source[3], const V& depth, double brightest, V mean[3])
{
  const V zero = V{}, upper = zero + brightest, perDepth = depth > zero ? 1.0 / depth : zero;
  for (int c = 0; c < 3; ++c)
  {
    const V quotient = (source[c] < zero ? zero : source[c]) * perDepth;
    mean[c] = upper < quotient ? upper : quotient;
  }
}

/// The piece cut into ApproximatePartCount(tau') parts of equal optical depth (tau' the
/// depth up to DepthCutoff), each with
/// its exact depth and source integral from the running integrals, the source emitted
/// with the part's extinction-weighted mean colour; the transmittance is exact.
template <OpticalModel M>
SegmentOptics EqualDepthParts(const TransferFunctionTable& tf, double xa, double xb, double length,
  PreintegrationCost* cost)
{
  SegmentOptics out;
  const bool forward = xb > xa;
  const double lo = std::min(xa, xb), hi = std::max(xa, xb);
  const double perEntry = length / (hi - lo); // world length per table coordinate
  constexpr IntegralFields fields = M == OpticalModel::EmissionOnly ? IntegralFields::All
    : M == OpticalModel::EmissionAbsorption                          ? IntegralFields::Source
                                                                     : IntegralFields::Depth;
  auto between = [&](double x0, double x1) {
    return tf.IntegralBetween(std::min(x0, x1), std::max(x0, x1), fields);
  };
  const TableIntegral whole = between(xa, xb);
  if constexpr (M == OpticalModel::EmissionOnly)
  {
    // The emission-only integral has no e^-tau weight: the running integral is exact.
    for (int c = 0; c < 3; ++c)
    {
      out.Radiance[c] = SaturatedFloat(std::max(whole.Emission[c], 0.0) * perEntry);
    }
    return out;
  }
  const double depth = std::max(whole.Depth, 0.0) * perEntry;
  Attenuation(depth, out.Transmittance, out.Opacity);
  if constexpr (M == OpticalModel::EmissionAbsorption)
  {
    if (!(depth > 0))
    {
      return out; // no absorption, so no source either
    }
    const double emitting = std::min(depth, DepthCutoff);
    const int parts = ApproximatePartCount(emitting);
    if (cost)
    {
      cost->SubPieces += parts;
    }
    const double brightest = tf.MaxSourceRadiance();
    double L[3] = { 0, 0, 0 };
    double T = 1.0;
    double x0 = xa;
    for (int k = 1; k <= parts; ++k)
    {
      // The next boundary one part's depth on (from the last one: no cancellation against
      // large running depths), clamped to the piece.
      double x1 = xb;
      if (k < parts || emitting < depth)
      {
        x1 = tf.CoordinateAfterDepth(x0, emitting / parts / perEntry, forward, xb);
        x1 = std::clamp(x1, lo, hi);
      }
      const TableIntegral part = x0 == xa && x1 == xb ? whole : between(x0, x1);
      double partDepth = std::max(part.Depth, 0.0) * perEntry;
      double mean[3];
      MeanColour(part.Source, part.Depth, brightest, mean);
      if (x1 == x0 && x0 != xb)
      {
        // The part is shorter than the coordinate's resolution (an extinction so large
        // that its depth is reached within an ulp): the medium at x0 over the whole part.
        const MediumSample m = tf.AtCoordinate(static_cast<float>(x0));
        partDepth = emitting / parts;
        std::copy(m.Color, m.Color + 3, mean);
      }
      double t = out.Transmittance, opacity = out.Opacity; // one part: the piece's own
      if (partDepth != depth)
      {
        Attenuation(partDepth, t, opacity);
      }
      for (int c = 0; c < 3; ++c)
      {
        L[c] += T * mean[c] * opacity;
      }
      T *= t;
      x0 = x1;
    }
    for (int c = 0; c < 3; ++c)
    {
      out.Radiance[c] = SaturatedFloat(L[c]);
    }
  }
  return out;
}

/// The optics of a piece of length `length` along which the table coordinate goes
/// linearly from xa to xb (both in [0, N-1]): exact by splitting when it crosses fewer
/// than `maxExact` entries, otherwise EqualDepthParts.
/// Cost per piece, whatever the TF and unit distance: at most max(maxExact, K) sub-pieces
/// and 2 DepthCutoff + maxExact Gauss-Legendre parts (the sub-pieces before the one that
/// passes the cutoff hold a depth <= DepthCutoff, at most one part per unit of it plus one
/// each; that one at most DepthCutoff parts).
template <OpticalModel M>
SegmentOptics PreintegratedOptics(const TransferFunctionTable& tf, double xa, double xb,
  double length, PreintegrationCost* cost = nullptr, int maxExact = MaxExactSubPieces)
{
  if (!(length > 0))
  {
    return {}; // an empty piece does nothing (and would divide by zero below)
  }
  const double lo = std::min(xa, xb), hi = std::max(xa, xb);
  const double crossed = std::max(std::ceil(hi) - std::floor(lo) - 1.0, 0.0); // entries strictly inside
  if (crossed < maxExact)
  {
    return SplitAtEntries<M>(tf, xa, xb, length, cost);
  }
  return EqualDepthParts<M>(tf, xa, xb, length, cost);
}

/// A piece end for Quadrature::Preintegrated: its table coordinate and the table's running
/// integrals from coordinate 0 to it, in double (see OnePartOptics for why double).
/// Consecutive pieces share an end, so each end is computed once.
struct RunningEnd
{
  float X = 0.f;                 ///< table coordinate in [0, N-1]; NaN: empty space
  double Depth = 0;              ///< int_0^X sigma dx (per world unit of path)
  double Source[3] = { 0, 0, 0 }; ///< int_0^X sigma c dx; emission only: int_0^X g c dx
};

/// The running integrals that model M reads (emission only: the glow's source in Source).
template <OpticalModel M>
constexpr IntegralFields RunningFields()
{
  return M == OpticalModel::EmissionOnly ? IntegralFields::All
    : M == OpticalModel::EmissionAbsorption ? IntegralFields::Source
                                            : IntegralFields::Depth;
}

/// The TF table as Quadrature::Preintegrated reads it, for model M: per entry interval i
/// one 64-byte record (one cache line) holding what a piece end in it needs -- the
/// running integrals to entry i (TransferFunctionTable::IntegralTo, the same doubles) and
/// the media of entries i and i + 1 (density: extinction, or glow for emission only;
/// colour). On the CT head's iso-like table (34340 entries, 2.2 MB) an end read from the
/// table's own arrays touched 2-3 cache lines (the 20-byte entries and the 56-byte
/// integrals), and the renders waited on them.
class RunningTable
{
public:
  struct alignas(64) Record
  {
    double Depth;       ///< int_0^i sigma dx
    double Source[3];   ///< int_0^i sigma c dx (emission only: int_0^i g c dx)
    float Medium[2][4]; ///< entries i and i + 1: density, colour
  };

  template <OpticalModel M>
  static RunningTable Of(const TransferFunctionTable& tf)
  {
    RunningTable t;
    t.Tf = &tf;
    const int n = tf.Size();
    t.Records.resize(n - 1);
    for (int i = 0; i + 1 < n; ++i)
    {
      Record& r = t.Records[i];
      const TableIntegral& to = tf.IntegralTo(i);
      r.Depth = to.Depth;
      for (int c = 0; c < 3; ++c)
      {
        r.Source[c] = M == OpticalModel::EmissionOnly ? to.Emission[c] : to.Source[c];
      }
      for (int k = 0; k < 2; ++k)
      {
        const MediumSample& e = tf.Entry(i + k);
        r.Medium[k][0] = M == OpticalModel::EmissionOnly ? e.Glow : e.Extinction;
        std::copy(e.Color, e.Color + 3, r.Medium[k] + 1);
      }
    }
    return t;
  }

  const TransferFunctionTable& Table() const { return *this->Tf; }
  int Size() const { return static_cast<int>(this->Records.size()) + 1; }
  const Record& At(int i) const { return this->Records[i]; }
  /// Starts loading the record of coordinate x (the packet loop issues its lanes' loads
  /// together before using any: their cache misses overlap).
  VO_INLINE void Prefetch(float x) const
  {
    int i;
    float w;
    if (SplitTableCoordinate(x, this->Size(), i, w))
    {
      __builtin_prefetch(&this->Records[i]);
    }
  }
  /// Entry k (0 or 1) of record r as a medium (the density in the field model M reads).
  template <OpticalModel M>
  static MediumSample Entry(const Record& r, int k)
  {
    MediumSample m;
    (M == OpticalModel::EmissionOnly ? m.Glow : m.Extinction) = r.Medium[k][0];
    std::copy(r.Medium[k] + 1, r.Medium[k] + 4, m.Color);
    return m;
  }

private:
  const TransferFunctionTable* Tf = nullptr;
  std::vector<Record> Records;
};

/// The running integrals at a coordinate in entry interval i, w of the way to entry i + 1:
/// `to` those to entry i (Depth, Source[3] of the record), plus TableIntegral::OfInterval
/// from 0 to w (the same operations; e0, e1 the entries' density and colour, as doubles).
/// One definition for one end (V = double) and for SIMD lanes of ends (BatchAvx2.cxx).
template <OpticalModel M, class V>
VO_INLINE void RunningLanes(const V& w, const V e0[4], const V e1[4], const V to[4], V out[4])
{
  const V h = w;
  const V ds = e1[0] - e0[0], s0 = e0[0] + 0.0 * ds;
  out[0] = to[0] + h * (s0 + 0.5 * h * ds);
  for (int c = 0; M != OpticalModel::AbsorptionOnly && c < 3; ++c)
  {
    const V dc = e1[1 + c] - e0[1 + c], c0 = e0[1 + c] + 0.0 * dc;
    out[1 + c] = to[1 + c] + h * (s0 * c0 + h * (0.5 * (s0 * dc + c0 * ds) + h * (ds * dc * (1.0 / 3.0))));
  }
}

/// The running integrals at table coordinate x, from its entry interval's record.
template <OpticalModel M>
VO_INLINE RunningEnd RunningEndAt(const RunningTable& t, float x)
{
  RunningEnd e;
  e.X = x;
  int i;
  float w;
  if (!SplitTableCoordinate(x, t.Size(), i, w))
  {
    return e; // NaN: the piece is empty space
  }
  const RunningTable::Record& r = t.At(i);
  double e0[4], e1[4], to[4] = { r.Depth, r.Source[0], r.Source[1], r.Source[2] }, out[4] = {};
  for (int f = 0; f < 4; ++f)
  {
    e0[f] = r.Medium[0][f];
    e1[f] = r.Medium[1][f];
  }
  RunningLanes<M>(static_cast<double>(w), e0, e1, to, out);
  e.Depth = out[0];
  std::copy(out + 1, out + 4, e.Source);
  return e;
}

/// Quadrature::Preintegrated: a piece of length l (world units) along which the table
/// coordinate goes linearly from a.X to b.X, as one part (EqualDepthParts with K = 1, its
/// integrals from the ends' running integrals instead of IntegralBetween):
/// - optical depth tau = l (I(xb) - I(xa)) / (xb - xa), exact for the table as rendered;
/// - source radiance: the extinction-weighted mean colour over [xa, xb] times
///   (1 - e^-tau), exact where the colour is constant over the piece; per channel
///   |L - L_exact| <= R (1 - e^-tau) min(1, tau / 2), R the colour's range over
///   [xa, xb] (docs/analytic.md, the K = 1 case of EqualDepthParts' bound);
/// - emission only: l times the mean of g c over [xa, xb], exact.
/// xb == xa exactly: the limit, the medium at xa (`limit`: density and colour there, in
/// double). Rounding (derived in docs/analytic.md, "Quadrature::Preintegrated"): any two
/// distinct float coordinates are at least 2^-24 max(xa, xb) apart and I(x) <= x
/// sigma_max, so the double difference loses at most 2^-28 l sigma_max of tau (plus the
/// running sums' own N 2^-53 l sigma_max): no switch-over before xb == xa is needed.
/// h = xb - xa, difference[4] = the running integrals at b minus those at a. One
/// definition for one piece (V = double) and for SIMD lanes of pieces (BatchAvx2.cxx).
template <OpticalModel M, class V>
VO_INLINE void OnePartLanes(const V& h, const V difference[4], const V limit[4], const V& length,
  double brightest, V& transmittance, V& opacity, typename PieceLanes<V>::Float radiance[3])
{
  using Lanes = PieceLanes<V>;
  const V zero = V{};
  const auto moving = h != zero;
  const V perEntry = 1.0 / h; // negative when the coordinate decreases: signs cancel
  // Integrals over [xa, xb] (in either direction) per table unit.
  const V depth = moving ? difference[0] * perEntry : limit[0];
  V source[3];
  for (int c = 0; c < 3; ++c)
  {
    source[c] = moving ? difference[1 + c] * perEntry : limit[0] * limit[1 + c];
  }
  if constexpr (M == OpticalModel::EmissionOnly)
  {
    transmittance = zero + 1.0;
    opacity = zero;
    for (int c = 0; c < 3; ++c)
    {
      radiance[c] = Lanes::Saturated((source[c] < zero ? zero : source[c]) * length); // std::max(, 0)
    }
    return;
  }
  Lanes::Attenuation((depth < zero ? zero : depth) * length, transmittance, opacity);
  for (int c = 0; c < 3; ++c)
  {
    radiance[c] = typename Lanes::Float{};
  }
  if constexpr (M == OpticalModel::EmissionAbsorption)
  {
    V mean[3];
    MeanColour(source, depth, brightest, mean);
    for (int c = 0; c < 3; ++c)
    {
      radiance[c] = Lanes::Saturated(mean[c] * opacity);
    }
  }
}

/// OnePartLanes for one piece; a piece touching a NaN voxel is empty space, an empty piece
/// does nothing.
template <OpticalModel M>
VO_INLINE SegmentOptics OnePartOptics(const RunningTable& t, const RunningEnd& a, const RunningEnd& b, double length)
{
  SegmentOptics out;
  if (!(a.X == a.X) || !(b.X == b.X) || !(length > 0))
  {
    return out;
  }
  const double h = static_cast<double>(b.X) - a.X;
  const double difference[4] = { b.Depth - a.Depth, b.Source[0] - a.Source[0], b.Source[1] - a.Source[1],
    b.Source[2] - a.Source[2] };
  double limit[4] = { 0, 0, 0, 0 };
  if (h == 0)
  {
    int i;
    float w;
    SplitTableCoordinate(a.X, t.Size(), i, w);
    const RunningTable::Record& r = t.At(i);
    for (int f = 0; f < 4; ++f)
    {
      limit[f] = r.Medium[0][f] + w * (static_cast<double>(r.Medium[1][f]) - r.Medium[0][f]);
    }
  }
  OnePartLanes<M>(h, difference, limit, length, t.Table().MaxSourceRadiance(), out.Transmittance, out.Opacity,
    out.Radiance);
  return out;
}

} // namespace detail
} // namespace vo
