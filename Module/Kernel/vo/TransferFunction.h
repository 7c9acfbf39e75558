// VolumeOptics kernel: transfer functions as tables of physical quantities.
#pragma once

#include "vo/Volume.h" // VO_INLINE

#include <algorithm>
#include <cmath>
#include <vector>

namespace vo
{

/// What one ray segment of length l does to the light passing through it:
/// L_out = Radiance + Transmittance * L_in. Radiance is in the units of the colour
/// transfer function (linear RGB), transmittance is dimensionless.
/// Opacity is 1 - Transmittance computed without cancellation (accurate relative to
/// itself for nearly transparent segments, where 1 - T would lose the digits).
struct SegmentOptics
{
  double Transmittance = 1.0;
  double Opacity = 0.0;
  float Radiance[3] = { 0.f, 0.f, 0.f };
};

/// A radiance (or any non-negative physical value) stored as float: values beyond the
/// float range saturate at FLT_MAX instead of becoming +inf (an inf would turn into NaN
/// at the next 0 * inf). Identical to static_cast<float> wherever that is finite.
VO_INLINE float SaturatedFloat(double v)
{
  constexpr double largest = 3.4028234663852886e38; // FLT_MAX
  return static_cast<float>(v < largest ? v : largest);
}

/// How a scalar s becomes a continuous table coordinate:
///   x = (s * Prescale - Origin) * Scale, clamped to [0, Last]; NaN stays NaN.
/// For ordinary ranges Prescale = 1, Origin = lo and Scale = (N-1) / (hi - lo), all
/// rounded to float. For ranges where that would overflow (hi - lo beyond FLT_MAX / 2, or
/// a scale beyond FLT_MAX for a tiny or denormal hi - lo) Prescale is a power of two that
/// brings the range near 1; multiplying by it is exact, so the map stays accurate. A
/// constant map (hi == lo) has Prescale 0. Origin and Scale are always finite and Scale >=
/// 0, so no 0 * inf or inf - inf occurs for any float s: every finite scalar gets a
/// coordinate in [0, Last] (an overflow to +-inf clamps to the correct end).
/// The AVX2 batch path (BatchAvx2.cxx) does these same four float operations.
struct TableCoordinateMap
{
  float Prescale = 0.f;
  float Origin = 0.f;
  float Scale = 0.f;
  float Last = 0.f; ///< N - 1

  /// The map of an N-entry table over [lo, hi] (see TransferFunctionTable).
  static TableCoordinateMap Of(double lo, double hi, int n);

  VO_INLINE float operator()(float s) const
  {
    float x = (s * this->Prescale - this->Origin) * this->Scale;
    x = x < 0.f ? 0.f : x;
    return x > this->Last ? this->Last : x;
  }
};

/// Splits a continuous table coordinate x into the entry i below it and the weight w of
/// entry i + 1 of an n-entry table (n >= 2), x clamped to [0, n-1] first; returns false for
/// a NaN coordinate (empty space).
VO_INLINE bool SplitTableCoordinate(float x, int n, int& i, float& w)
{
  if (!(x == x))
  {
    return false;
  }
  const float last = static_cast<float>(n - 1);
  x = x < 0.f ? 0.f : x;
  x = x > last ? last : x;
  i = static_cast<int>(x);
  i = i > n - 2 ? n - 2 : i;
  w = x - static_cast<float>(i);
  return true;
}

/// Medium properties at one scalar value, in physical units.
struct MediumSample
{
  float Extinction = 0.f;            ///< sigma, per world unit
  float Glow = 0.f;                  ///< alpha / u: emission-only density factor, per world unit
  float Color[3] = { 0.f, 0.f, 0.f }; ///< colour TF value: source radiance of the medium
};

/// Integrals of a table's linearly interpolated medium over its coordinate x (entries one
/// apart), from entry 0 to some x: what the analytic quadrature needs to know the optical
/// depth and the source of a piece crossing many entries at a bounded cost.
/// Which integrals of a TableIntegral to compute (the others stay 0): each model needs
/// fewer than all.
enum class IntegralFields
{
  Depth,  ///< Depth only (absorption; the search for a depth)
  Source, ///< Depth and Source (emission + absorption)
  All     ///< Depth, Source and Emission
};

struct TableIntegral
{
  double Depth = 0;                ///< int sigma dx: optical depth per world unit of path per entry
  double Source[3] = { 0, 0, 0 };  ///< int sigma c dx (emission + absorption source), same units
  double Emission[3] = { 0, 0, 0 }; ///< int g c dx (emission-only source), same units

  /// The integrals over [w0, w1] (0 <= w0 <= w1 <= 1) of the entry interval from a to b,
  /// exactly (polynomials of degree <= 3), computed from w0 (no difference of two).
  static TableIntegral OfInterval(const MediumSample& a, const MediumSample& b, double w0, double w1,
    IntegralFields fields = IntegralFields::All);
  /// This plus the integrals over [0, w] of the interval from a to b.
  TableIntegral Plus(const MediumSample& a, const MediumSample& b, double w) const;
};

/// A colour and a scalar-opacity transfer function sampled at N equidistant scalar
/// values over [lo, hi], converted to physical units.
///
/// VTK's opacity alpha is "the opacity accumulated over ScalarOpacityUnitDistance u",
/// so the extinction is sigma = -ln(1 - alpha) / u (computed as -log1p(-alpha), exact for
/// tiny alpha). alpha = 1 has no finite sigma; it is stored as an optical depth of
/// OpaqueOpticalDepth per unit distance, which makes any step longer than u / 100 opaque
/// to within e^-100, and keeps every product finite (no inf * 0 anywhere downstream).
/// Lookups interpolate linearly between entries and clamp outside [lo, hi], as VTK's
/// transfer functions clamp; a NaN scalar is empty space.
class TransferFunctionTable
{
public:
  static constexpr double OpaqueOpticalDepth = 1.0e4;

  TransferFunctionTable() = default;
  /// opacity[i] and rgb[3 i .. 3 i + 2] are the TF values at lo + i (hi - lo) / (N - 1),
  /// for any finite lo <= hi (hi == lo: every scalar reads entry 0; ends beyond the float
  /// range of the scalars are clamped to +-FLT_MAX). Opacities are clamped to [0, 1] and
  /// colours to [0, FLT_MAX]; non-finite entries become 0. Extinction and glow beyond
  /// FLT_MAX (a tiny unit distance) saturate at FLT_MAX. A single entry is a constant TF
  /// (stored twice, so that lookups always interpolate).
  TransferFunctionTable(double lo, double hi, const std::vector<double>& opacity,
    const std::vector<double>& rgb, double unitDistance);

  int Size() const { return static_cast<int>(this->Medium.size()); }
  double Lo() const { return this->RangeLo; }
  double Hi() const { return this->RangeHi; }
  double UnitDistance() const { return this->Unit; }
  const MediumSample& Entry(int i) const { return this->Medium[i]; }
  /// The integrals from coordinate 0 to entry i (see TableIntegral), summed in double
  /// when the table is built: running sums of i terms, each within i double roundings.
  const TableIntegral& IntegralTo(int i) const { return this->Integrals[i]; }
  /// The integrals from x0 to x1 (x0 <= x1, both clamped to [0, N-1]), exact for the
  /// linear interpolation between entries up to rounding: within one entry
  /// interval directly (no cancellation against the running sums, which matters where
  /// the sums are huge: tiny unit distances), across entries as a difference of running
  /// sums plus the two partial intervals.
  TableIntegral IntegralBetween(double x0, double x1, IntegralFields fields = IntegralFields::All) const;
  /// The coordinate x, from `start` towards higher coordinates (forward) or lower ones,
  /// where the depth IntegralBetween(start, x) (or (x, start)) reaches `depth` >= 0; the
  /// table's end if it never does. Within start's entry by the quadratic's root, beyond
  /// by a binary search over the running depths. Where that coordinate lies beyond `limit`
  /// (in the direction of travel) the result is only known to lie at or beyond it too
  /// (the search stops there): callers that clamp to limit get the same value.
  double CoordinateAfterDepth(double start, double depth, bool forward, double limit) const;
  double CoordinateAfterDepth(double start, double depth, bool forward) const
  {
    return this->CoordinateAfterDepth(start, depth, forward, forward ? this->Size() - 1.0 : 0.0);
  }
  /// Largest colour channel the integrator can weight by a nonzero extinction: over the
  /// entries with nonzero extinction and their two neighbours, since linear
  /// interpolation between an absorbing entry and a transparent one reads the
  /// transparent entry's colour (and every quadrature mixes only such interpolated
  /// values). A bound on the source radiance of any part of the medium.
  float MaxSourceRadiance() const { return this->MaxRadiance; }

  const TableCoordinateMap& CoordinateMap() const { return this->Map; }
  /// Continuous table coordinate of a scalar, clamped to [0, N-1]; NaN stays NaN.
  VO_INLINE float Coordinate(float s) const { return this->Map(s); }

  VO_INLINE MediumSample Lookup(float s) const { return this->AtCoordinate(this->Coordinate(s)); }
  /// The medium at continuous table coordinate x (linear between entries); NaN: vacuum.
  VO_INLINE MediumSample AtCoordinate(float x) const
  {
    const int n = this->Size();
    int i;
    float w;
    if (!SplitTableCoordinate(x, n, i, w))
    {
      return {};
    }
    const MediumSample& a = this->Medium[i];
    const MediumSample& b = this->Medium[i + 1];
    MediumSample r;
    r.Extinction = a.Extinction + w * (b.Extinction - a.Extinction);
    r.Glow = a.Glow + w * (b.Glow - a.Glow);
    for (int c = 0; c < 3; ++c)
    {
      r.Color[c] = a.Color[c] + w * (b.Color[c] - a.Color[c]);
    }
    return r;
  }

private:
  std::vector<MediumSample> Medium;
  std::vector<TableIntegral> Integrals; // Integrals[i]: from entry 0 to entry i
  // Integrals[i].Depth packed: CoordinateAfterDepth's search reads 8 bytes per entry, not 56.
  std::vector<double> Depths;
  double RangeLo = 0, RangeHi = 1, Unit = 1;
  TableCoordinateMap Map;
  float MaxRadiance = 0.f;
};

// The running integrals, inline: the analytic quadrature evaluates them several times per
// ray piece (Preintegration.h).
inline TableIntegral TableIntegral::OfInterval(
  const MediumSample& a, const MediumSample& b, double w0, double w1, IntegralFields fields)
{
  // The entry's medium restarted at w0 in double: p(t) = p(w0) + t dp for t in [0, h],
  // and int_0^h (p0 + t dp)(q0 + t dq) dt = p0 q0 h + (p0 dq + q0 dp) h^2 / 2 + dp dq h^3 / 3.
  const double h = w1 - w0;
  auto at = [w0](double p, double dp) { return p + w0 * dp; };
  auto product = [h](double p0, double dp, double q0, double dq) {
    return h * (p0 * q0 + h * (0.5 * (p0 * dq + q0 * dp) + h * (dp * dq * (1.0 / 3.0))));
  };
  const double ds = static_cast<double>(b.Extinction) - a.Extinction, s0 = at(a.Extinction, ds);
  const double dg = static_cast<double>(b.Glow) - a.Glow, g0 = at(a.Glow, dg);
  TableIntegral r;
  r.Depth = h * (s0 + 0.5 * h * ds);
  for (int c = 0; fields != IntegralFields::Depth && c < 3; ++c)
  {
    const double dc = static_cast<double>(b.Color[c]) - a.Color[c], c0 = at(a.Color[c], dc);
    r.Source[c] = product(s0, ds, c0, dc);
    r.Emission[c] = fields == IntegralFields::All ? product(g0, dg, c0, dc) : 0.0;
  }
  return r;
}

inline TableIntegral TableIntegral::Plus(const MediumSample& a, const MediumSample& b, double w) const
{
  TableIntegral r = OfInterval(a, b, 0.0, w);
  r.Depth += this->Depth;
  for (int c = 0; c < 3; ++c)
  {
    r.Source[c] += this->Source[c];
    r.Emission[c] += this->Emission[c];
  }
  return r;
}

inline TableIntegral TransferFunctionTable::IntegralBetween(double x0, double x1, IntegralFields fields) const
{
  const int n = this->Size();
  x0 = std::clamp(x0, 0.0, static_cast<double>(n - 1));
  x1 = std::clamp(x1, x0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(x0), n - 2), i1 = std::min(static_cast<int>(x1), n - 2);
  // From x0 to the end of its entry, or to x1 in the same entry.
  TableIntegral r = TableIntegral::OfInterval(
    this->Medium[i0], this->Medium[i0 + 1], x0 - i0, i1 == i0 ? x1 - i0 : 1.0, fields);
  if (i1 == i0)
  {
    return r;
  }
  // The whole entries between (a difference of running sums, 0 for none), then the
  // start of x1's entry.
  const TableIntegral& from = this->Integrals[i0 + 1];
  const TableIntegral& to = this->Integrals[i1];
  const TableIntegral tail =
    TableIntegral::OfInterval(this->Medium[i1], this->Medium[i1 + 1], 0.0, x1 - i1, fields);
  r.Depth += (to.Depth - from.Depth) + tail.Depth;
  for (int c = 0; c < 3; ++c)
  {
    r.Source[c] += (to.Source[c] - from.Source[c]) + tail.Source[c];
    r.Emission[c] += (to.Emission[c] - from.Emission[c]) + tail.Emission[c];
  }
  return r;
}

/// x times the Taylor series of (1 - e^-x) / x to degree 9, in Estrin's form (see
/// Attenuation). One definition for one optical depth (V = double) and for SIMD lanes of
/// them (GCC vector types such as __m256d, whose operators act per lane and broadcast a
/// double operand), so the scalar and the vector paths share the arithmetic bit for bit.
/// (By reference: a vector type by value would change the ABI of a function not compiled
/// for AVX, and GCC warns about that even where the call is always inlined.)
template <class V>
VO_INLINE void OpacitySeries(const V& x, V& opacity)
{
  // Coefficients (-1)^k / (k + 1)!, k = 0..9.
  const V x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
  const V q0 = 1.0 - x * (1.0 / 2.0), q1 = 1.0 / 6.0 - x * (1.0 / 24.0);
  const V q2 = 1.0 / 120.0 - x * (1.0 / 720.0), q3 = 1.0 / 5040.0 - x * (1.0 / 40320.0);
  const V q4 = 1.0 / 362880.0 - x * (1.0 / 3628800.0);
  opacity = x * ((q0 + x2 * q1) + x4 * (q2 + x2 * q3) + x8 * q4);
}

/// The optical depth below which Attenuation takes OpacitySeries instead of exp().
constexpr double OpacitySeriesLimit = 0.125;

/// Transmittance e^-x and opacity 1 - e^-x of optical depth x >= 0, each to double
/// precision relative to itself. For x < 1/8 the opacity is OpacitySeries(x) (truncation
/// below x^10 / 11! < 3e-17 relative), which is also exact as x -> 0 where 1 - e^-x would
/// cancel; beyond, e^-x with the opacity as its complement (>= 0.117, so no cancellation).
/// Estrin's form takes four dependent multiply-adds instead of Horner's ten, since this
/// sits on every sample.
VO_INLINE void Attenuation(double x, double& transmittance, double& opacity)
{
  if (x < OpacitySeriesLimit)
  {
    OpacitySeries(x, opacity);
    transmittance = 1.0 - opacity;
  }
  else
  {
    transmittance = std::exp(-x);
    opacity = 1.0 - transmittance;
  }
}

} // namespace vo
