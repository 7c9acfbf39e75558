// VolumeOptics kernel (internal): the regular-step path of pre-classified (RGBA) voxels
// -- a float opacity correction T = (1 - alpha)^r for a fixed step of r unit distances,
// one definition for one float and for vector lanes (like ExpNegative), and the view the
// AVX2 packet loop reads.
#pragma once

#include "Batch.h"

#include <cstdint>
#include <cstring>

namespace vo
{
namespace detail
{

/// Per-lane bit operations for LogOneMinus: one float here, eight lanes of a float vector
/// in the AVX2 packet loop (a specialisation beside it).
template <class F>
struct BitLanes;
template <>
struct BitLanes<float>
{
  using Int = std::int32_t;
  // (Results through references: a vector does not pass through a default-target ABI.)
  static VO_INLINE void Bits(const float& x, Int& b) { std::memcpy(&b, &x, sizeof b); }
  static VO_INLINE void FromBits(const Int& b, float& x) { std::memcpy(&x, &b, sizeof x); }
  static VO_INLINE void ToFloat(const Int& i, float& x) { x = static_cast<float>(i); }
};

/// ln(1 - a) in float for a in [0, 1), without a library call: one definition for one
/// float and for vector lanes (F a GCC float vector), the same operations in the same
/// order, so the scalar and the AVX2 paths give the same bits (no contraction).
/// - 1 - a = u + c exactly: u = fl(1 - a), c = (1 - u) - a (1 - u is exact: Sterbenz for
///   u >= 1/2, and 1 - u = a for u < 1/2, where 1 - a itself is exact; the rounding error
///   of u is a float: Fast2Sum), so ln(1 - a) = ln u + ln(1 + c/u) = ln u + c/u to
///   (c/u)^2 / 2 (c != 0 only for u > 1/2, |c| <= 2^-25: at most 2^-49, and 2^-51 where
///   u > 1 - 2^-20, i.e. below 2^-26 of |ln(1 - a)| >= a): the small-a digits that a plain
///   log(1 - a) loses survive.
/// - u = 2^e m with m in [sqrt(1/2), sqrt 2) from its bits (1.0's bits minus sqrt(1/2)'s
///   added first, so that a mantissa at or above sqrt 2 carries into the exponent); then
///   ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 0.1716 (m - 1 exact), by its
///   series 2 s (1 + s^2/3 + s^4/5 + s^6/7 + s^8/9): truncation below s^10/11 / (1 - s^2)
///   < 2.1e-9 = 0.04 2^-24 relative.
/// - Roundings, relative to |ln m|: s 2 (m + 1, the division), the tail 2 s R (|R| <=
///   0.0101: its few roundings count 0.04), the sum 1: ln m within 3.1 2^-24. Then
///   ln u = e Ln2Hi + ((ln m + c/u) + e Ln2Lo) (Ln2Hi = 355/512: e Ln2Hi exact): for e = 0
///   |ln u| = |ln m|, and the c/u sum adds 1; for e != 0 |ln u| >= ln 2 - 0.347 >= |ln m|
///   and >= |ln 2| / 2 |e|, so ln m's 3.1, the two inner sums (1 each, on terms <= 1.0 |ln
///   u|), Ln2Lo's representation and product (< 0.01) and the last sum (1): 6.2 2^-24.
/// Bound: |LogOneMinus(a) - ln(1 - a)| <= 6.5 2^-24 |ln(1 - a)| (the (c/u)^2 term's 0.25
/// included); LogOneMinusError below, 8 2^-24, is used downstream (margin); measured over
/// every float in [0, 1): 3.45 2^-24. Test: ClassifiedSteps.LogOneMinusWithinItsBound.
template <class F>
VO_INLINE void LogOneMinus(const F& a, F& result)
{
  using Lanes = BitLanes<F>;
  using Int = typename Lanes::Int;
  constexpr float ln2Hi = 0.693359375f, ln2Lo = -2.12194440e-4f;
  constexpr std::int32_t sqrtHalfBits = 0x3f3504f3; // sqrt(1/2) rounded
  constexpr std::int32_t oneBits = 0x3f800000;
  const F u = 1.f - a;
  const F c = (1.f - u) - a; // 1 - a = u + c
  Int bits;
  Lanes::Bits(u, bits);
  const Int shifted = bits + (oneBits - sqrtHalfBits);
  F e, m; // u = 2^e m
  Lanes::ToFloat((shifted >> 23) - 127, e);
  Lanes::FromBits((shifted & 0x007fffff) + sqrtHalfBits, m);
  const F f = m - 1.f;
  const F s = f / (m + 1.f);
  const F s2 = s * s;
  const F tail = s2 * ((1.f / 3.f) + s2 * ((1.f / 5.f) + s2 * ((1.f / 7.f) + s2 * (1.f / 9.f))));
  const F t = s + s;
  const F lnM = t + t * tail;
  result = e * ln2Hi + ((lnM + c / u) + e * ln2Lo);
}

/// LogOneMinus's relative error bound, with margin (see there).
constexpr double LogOneMinusError = 8.0 / 16777216.0;

/// A full step of r unit distances through pre-classified voxels from the interpolated
/// sample (opacity-weighted colour `weightedIn`, opacity `alpha`): transmittance T =
/// (1 - alpha)^r = exp(r ln(1 - alpha)) (LogOneMinus, ExpNegative) and the step's
/// radiance C (1 - T) = (alpha C) (1 - T) / alpha (-> (alpha C) r as alpha -> 0), as
/// ClassifiedMedium's exact (double) optics, in float: alpha clamped to [0, 1] (NaN: empty
/// space, T = 1 and no radiance; alpha = 1: T = 0), colours below 0 taken as 0. One
/// definition for one float and for vector lanes (the AVX2 packet loop): the same bits.
/// Error against the exact optics, absolute: the depth x = r (-ln(1 - alpha)) is off by
/// LogOneMinusError + 2 2^-24 relative (the rounding of r to float and of the product), so
/// T by at most exp(-x) x that <= (8 + 2) 2^-24 / e, plus ExpNegative's 5.2 2^-24 T and
/// 1.65e-38 beyond its clamp: |dT| <= 8.9 2^-24 (ClassifiedStepTransmittanceError). The
/// opacity 1 - T: for x >= 1/8 off by |dT| and one rounding; below, by the series of
/// 1 - exp(-x) to degree 6 (truncation x^7/7! <= 0.013 2^-24 relative; six products and
/// six sums on terms <= 1.07 times the result: 13 2^-24), relative to itself: within
/// (10 + 13.1) 2^-24 of 1 - exp(-x), so that a faint sample keeps its digits (1 - T
/// would keep 2^-24 absolute). The radiance: C (|dO| + 2 2^-24 (1 - T)) (the division and
/// the product each round once), C the step's colour: C (|dT| + 3 2^-24 (1 - T)) for
/// x >= 1/8, C (1 - T) 26 2^-24 below (ClassifiedStepFaintRadianceError); at alpha = 0 it
/// is (alpha C) r to 2^-24. Test: ClassifiedSteps.OpticsWithinTheirBound.
template <class F>
VO_INLINE void ClassifiedStepOptics(const F& alpha, const F weightedIn[3], float r, F& transmittance, F weighted[3])
{
  F a = alpha > 0.f ? alpha : 0.f; // NaN: 0 (empty space; its colours are NaN too, taken as 0)
  a = a < 1.f ? a : 1.f;
  F lnT; // ln(1 - a), for a < 1
  LogOneMinus(a < 1.f ? a : 0.f, lnT);
  const F depth = a < 1.f ? r * -lnT : F{} + 88.f; // opaque: beyond ExpNegative's clamp
  F t;
  ExpNegative(depth, t);
  transmittance = a < 1.f ? t : 0.f;
  // 1 - T keeps only T's last digits for a small depth: there the series of 1 - exp(-x).
  const F series = depth * (1.f - depth * (0.5f - depth * ((1.f / 6.f) - depth * ((1.f / 24.f) -
                     depth * ((1.f / 120.f) - depth * (1.f / 720.f))))));
  const F opacity = depth < 0.125f ? series : 1.f - transmittance;
  const F weight = a > 0.f ? opacity / (a > 0.f ? a : 1.f) : F{} + r; // of alpha C
  for (int c = 0; c < 3; ++c)
  {
    weighted[c] = (weightedIn[c] > 0.f ? weightedIn[c] : 0.f) * weight;
  }
}

/// ClassifiedStepOptics' transmittance error bound (absolute, see there).
constexpr double ClassifiedStepTransmittanceError = 8.9 / 16777216.0;
/// ClassifiedStepOptics' radiance error bound for a step of optical depth below 1/8,
/// relative to the radiance (see there).
constexpr double ClassifiedStepFaintRadianceError = 26.0 / 16777216.0;

/// A pre-classified volume (ClassifiedVolume: alpha C and alpha per point, x fastest) as
/// the AVX2 regular-step packet loop reads it: four floats per point, so a lane's eight
/// trilinear corners are four pairs of adjacent 16-byte points (no extra layout).
struct ClassifiedView
{
  const float* Values = nullptr; // 4 per point
  std::int32_t Dims[3] = { 0, 0, 0 };
  std::int32_t StrideY = 0, StrideZ = 0; // in points
  float StepUnits = 0.f; // r: a full step in unit distances
  /// The medium's own ClassifiedMedium::Piece, for the partial pieces (as in
  /// TransferFunctionView).
  SegmentOptics (*PieceOf)(const void* medium, const float p[3], double length) = nullptr;
  const void* Medium = nullptr;
};

} // namespace detail
} // namespace vo
