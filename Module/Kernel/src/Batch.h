// VolumeOptics kernel (internal): pieces of one ray evaluated as a batch.
//
// A ray's one-sample pieces (Riemann and midpoint rules) are independent until they are
// composited, so the renderer gathers them in batches: the media evaluate a whole batch
// at once (with AVX2 where the CPU has it), then the compositor adds them in ray order
// and stops where the scalar loop would stop. Per piece the batch computes exactly what
// Piece() computes, in the same operations and precision, so images are bit-for-bit the
// same with and without SIMD; only the time changes.
#pragma once

#include "vo/Render.h"

#include <cstdint>
#include <cstring>

// The AVX2 path needs GCC or Clang (target attributes, __builtin_cpu_supports) on x86.
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
#define VO_KERNEL_HAS_AVX2 1
#else
#define VO_KERNEL_HAS_AVX2 0
#endif

namespace vo
{
namespace detail
{

/// Per-lane operations for PieceOptics: one piece as a double here, SIMD lanes of pieces
/// in the vector paths (a specialisation beside them, e.g. PieceLanes<__m256d>).
template <class V>
struct PieceLanes;
template <>
struct PieceLanes<double>
{
  using Float = float; ///< a radiance stored as float
  static VO_INLINE void Attenuation(double depth, double& transmittance, double& opacity)
  {
    vo::Attenuation(depth, transmittance, opacity);
  }
  static VO_INLINE float Saturated(double v) { return SaturatedFloat(v); }
};

/// The optics of one piece of a transfer-function medium, for model M: `depth` the piece's
/// optical depth (glow x length for emission only, extinction x length otherwise), `colour`
/// the medium's colour; gives the transmittance, the opacity and the radiance (the colour
/// weighted by the opacity, or by the depth for emission only). One definition for one
/// piece (V = double: TransferFunctionMedium::Piece) and for SIMD lanes of pieces (the
/// AVX2 batch and packet loops), so that they compute the same bits.
template <OpticalModel M, class V>
VO_INLINE void PieceOptics(const V& depth, const V colour[3], V& transmittance, V& opacity,
  typename PieceLanes<V>::Float radiance[3])
{
  using Lanes = PieceLanes<V>;
  V weight; // of the colour
  if constexpr (M == OpticalModel::EmissionOnly)
  {
    transmittance = V{} + 1.0;
    opacity = V{};
    weight = depth;
  }
  else
  {
    Lanes::Attenuation(depth, transmittance, opacity);
    weight = opacity;
  }
  for (int c = 0; c < 3; ++c)
  {
    radiance[c] = M == OpticalModel::AbsorptionOnly ? typename Lanes::Float{}
                                                    : Lanes::Saturated(colour[c] * weight);
  }
}

/// Per-lane operations for ExpNegative: one float here, eight lanes of a float vector in
/// the AVX2 packet loop (a specialisation beside it).
template <class F>
struct ExpLanes;
template <>
struct ExpLanes<float>
{
  /// 2^-n for an integral n in [0, 126] (exact: a normal float).
  static VO_INLINE void TwoToMinus(const float& n, float& power)
  {
    const std::uint32_t bits = static_cast<std::uint32_t>(127 - static_cast<std::int32_t>(n)) << 23;
    std::memcpy(&power, &bits, sizeof power);
  }
};

/// exp(-x) in float for x >= 0, without a library call: one definition for one float
/// and for vector lanes (F a GCC float vector), the same operations in the same order, so
/// the scalar and the AVX2 regular-step paths give the same bits (the kernel is built
/// without contraction). x is clamped to 87 (exp(-87) = 1.65e-38: that is the absolute
/// error beyond). Range reduction x = n ln2 + z, n = round(x log2 e) in [0, 126] (the
/// round-to-nearest of adding and subtracting 1.5 2^23), z = (x - n Ln2Hi) - n Ln2Lo
/// (Cody and Waite: n Ln2Hi is exact, 9 + 7 bits), |u| = |z| <= ln2 / 2 + 2^-17; then
/// exp(u) by its Taylor polynomial of degree 7 in Estrin's form (pairs, u^2, u^4: a
/// dependency chain of 5 operations instead of Horner's 14, so consecutive steps overlap
/// in the packet loop), and the scaling by 2^-n (exact but where the result is
/// subnormal, < 2^-126: absolute error < 2^-150).
/// Error bound, relative: the truncation |u|^8 / 8! <= 5.2e-9 (exp(u) >= 0.707, so 0.13
/// 2^-24); the roundings, each 2^-24 relative to its own result, over the result p:
/// 1 + u (<= 0.95 of p), u^2 (1/2 + u/6) (<= 0.3 with its inputs'), b0 = that sum (1), the
/// final sum (1), the u^4 term (< 0.01): 3.3 2^-24; the reduction's three roundings and
/// Ln2Lo's representation: |du| <= 0.8 2^-24, hence 0.8 2^-24 relative. Total
/// |ExpNegative(x) - exp(-x)| <= 4.3 2^-24 exp(-x) (+ 1.65e-38 beyond the clamp); 5.2
/// 2^-24 is used downstream (margin). Test: Packets.ExpNegativeWithinItsBound.
/// (Vectors by reference: a vector F does not pass through a default-target ABI.)
template <class F>
VO_INLINE void ExpNegative(const F& depth, F& result)
{
  constexpr float limit = 87.f, log2e = 1.44269504088896341f, round = 12582912.f; // 1.5 2^23
  constexpr float ln2Hi = 0.693359375f, ln2Lo = -2.12194440e-4f;
  const F x = depth < limit ? depth : limit;
  const F n = (x * log2e + round) - round;
  const F u = -((x - n * ln2Hi) - n * ln2Lo); // exp(-x) = 2^-n exp(u)
  const F u2 = u * u, u4 = u2 * u2;
  const F a0 = u + 1.f, a1 = u * (1.f / 6.f) + 0.5f;
  const F a2 = u * (1.f / 120.f) + (1.f / 24.f), a3 = u * (1.f / 5040.f) + (1.f / 720.f);
  const F p = (a0 + u2 * a1) + u4 * (a2 + u2 * a3);
  F power;
  ExpLanes<F>::TwoToMinus(n, power);
  result = p * power;
}

/// A full step of the regular-step fast path from the step table's fields linear in the
/// entry weight, the step's optical depth tau = sigma d and the colour: its transmittance
/// exp(-tau) (ExpNegative), opacity 1 - exp(-tau) and opacity-weighted colour. So the
/// only difference to the exact path's optics (TransferFunctionMedium::Piece: sigma and C
/// linear in the weight, then 1 - exp(-sigma d)) is float rounding, bounded at
/// TransferFunctionMedium::BuildStepTable. One definition for one float and for vector
/// lanes (the AVX2 packet loop): the same bits.
template <class F>
VO_INLINE void StepOptics(const F& tau, const F colour[3], F& transmittance, F& opacity, F weighted[3])
{
  ExpNegative(tau, transmittance);
  opacity = 1.f - transmittance;
  for (int c = 0; c < 3; ++c)
  {
    weighted[c] = colour[c] * opacity;
  }
}

/// The point o + t d of a ray (index space) where a rule takes its medium, rounded to
/// float once.
VO_INLINE void RayPoint(const Vec3& o, const Vec3& d, double t, float p[3])
{
  p[0] = static_cast<float>(o.x + t * d.x);
  p[1] = static_cast<float>(o.y + t * d.y);
  p[2] = static_cast<float>(o.z + t * d.z);
}

/// The regular-step fast path (RenderSettings::RegularStepTable): one ray's compositing
/// state in float, front to back. One definition for the ray-by-ray loop and for the
/// packet loop's partial pieces; the packet loop's full steps do AddStep's operations in
/// the same order on eight lanes, so both give the same bits. The pixel's opacity is
/// 1 - T (Opacity(), in double from the float T): in float an accumulated A would carry
/// its own rounding apart from T's (a few 2^-24), and the pixel's A = 1 - T is what the
/// exact path's double compositing gives to 2^-24; it also saves the work per step.
struct StepCompositor
{
  float L[3] = { 0.f, 0.f, 0.f };
  float T = 1.f;

  /// A full lattice step: its transmittance and opacity-weighted colour (StepOptics).
  VO_INLINE void AddStep(float transmittance, const float weighted[3])
  {
    for (int c = 0; c < 3; ++c)
    {
      this->L[c] = this->L[c] + this->T * weighted[c];
    }
    this->T = this->T * transmittance;
  }
  /// A partial piece, from the exact path's optics.
  VO_INLINE void AddPiece(const SegmentOptics& s)
  {
    for (int c = 0; c < 3; ++c)
    {
      this->L[c] = this->L[c] + this->T * s.Radiance[c];
    }
    this->T = this->T * static_cast<float>(s.Transmittance);
  }
  /// Whether the rest of the ray can still matter (Compositor::Add's test, in float).
  VO_INLINE bool Live(float cutoff) const { return this->T > cutoff; }
  /// The ray's opacity, 1 - T.
  static VO_INLINE double Opacity(float transmittance) { return 1.0 - static_cast<double>(transmittance); }
};

/// Full steps are positioned p0 + j dp in float: the lattice is cut into chunks of this
/// many steps, fixed on the lattice (ChunkAnchor), p0 the point of the chunk's first
/// step from RayPoint, j = k - anchor. So a step's position depends only on its k, not on
/// where the run holding it starts: empty-space skipping stays exact. The anchor is at
/// most 127 steps from a step in the volume, so |j dp| stays within the box's scale and
/// the positions within about 2^-23 of it (j dp rounds relative to itself).
constexpr std::int64_t RegularStepChunk = 128;

/// The first lattice step of the chunk holding step k (RegularStepChunk).
VO_INLINE std::int64_t ChunkAnchor(std::int64_t k)
{
  const std::int64_t r = k % RegularStepChunk;
  return k - (r < 0 ? r + RegularStepChunk : r);
}

/// One coordinate of a full step j of a chunk: p0 + j dp, in float (no contraction).
VO_INLINE float StepPoint(float p0, float j, float dp)
{
  return p0 + j * dp;
}

/// Up to Capacity pieces of one ray o + t d (index space): the ray parameter t where
/// each one's medium is taken, and its length (world units).
struct PieceBatch
{
  static constexpr int Capacity = 16; // two AVX2 float vectors; a terminated ray wastes < 16 samples
  int Count = 0;
  Vec3 Origin, Direction;
  alignas(32) double T[Capacity];
  alignas(32) double Length[Capacity];

  bool Full() const { return this->Count == Capacity; }
  void Position(int k, float p[3]) const { RayPoint(this->Origin, this->Direction, this->T[k], p); }
};

/// The optics of each piece of a batch (what SegmentOptics holds, as arrays).
struct BatchOptics
{
  alignas(32) double Transmittance[PieceBatch::Capacity];
  alignas(32) double Opacity[PieceBatch::Capacity];
  alignas(32) float Radiance[3][PieceBatch::Capacity];

  SegmentOptics operator[](int i) const
  {
    SegmentOptics s;
    s.Transmittance = this->Transmittance[i];
    s.Opacity = this->Opacity[i];
    for (int c = 0; c < 3; ++c)
    {
      s.Radiance[c] = this->Radiance[c][i];
    }
    return s;
  }
  void Set(int i, const SegmentOptics& s)
  {
    this->Transmittance[i] = s.Transmittance;
    this->Opacity[i] = s.Opacity;
    for (int c = 0; c < 3; ++c)
    {
      this->Radiance[c][i] = s.Radiance[c];
    }
  }
};

/// A scalar volume and a transfer-function table as plain arrays, for the SIMD path.
/// Each table entry i < n is EntryFloats floats, 16-byte aligned, one float vector of
/// padding after the last: the model's density (glow for emission only, else extinction)
/// and the colour at entry i. The reader takes the differences to entry i + 1 in float, as
/// the scalar lookup does; one 256-bit load brings both entries, and the table is half
/// the size of one that stored the differences (fewer cache misses).
struct TransferFunctionView
{
  static constexpr int EntryFloats = 4;
  const float* Values = nullptr; // the grid, x fastest
  std::int32_t Dims[3] = { 0, 0, 0 };
  std::int32_t StrideY = 0, StrideZ = 0;
  bool HalveValues = false; // GridVolume::InterpolatesHalved()
  const std::int16_t* Quads = nullptr; // GridVolume::CornerQuads() for trilinear, or null
  const float* Entries = nullptr;
  /// The regular-step table (RenderSettings::RegularStepTable), the same layout: the
  /// optical depth of one full step (sigma d) and the colour; null when off.
  const float* StepEntries = nullptr;
  /// The medium's own TransferFunctionMedium::Piece (`PieceOf(Medium, p, length)`), for the
  /// regular-step packet loop's partial pieces: two per ray, cheaper one by one than as a
  /// vector. Set by the caller of the packet loop (PacketRows).
  SegmentOptics (*PieceOf)(const void* medium, const float p[3], double length) = nullptr;
  const void* Medium = nullptr;
  /// The pre-integrated rule's table (Preintegration.h; the packet loop reads it lane by
  /// lane, as the ray-by-ray loop does).
  const class RunningTable* Running = nullptr;
  TableCoordinateMap Map; // the table's scalar -> coordinate map, clamped to [0, Size - 1]
  std::int32_t Size = 0;  // table entries (>= 2)
};

/// Whether this CPU runs the AVX2 batch path (checked once), and whether this build has it.
bool CpuHasAvx2();

/// TransferFunctionMedium<M, I>::Piece for every piece of `in`, with AVX2. Call only if
/// CpuHasAvx2() and the grid has fewer than 2^31 points (32-bit gather offsets).
template <OpticalModel M, Interpolation I>
void TransferFunctionPiecesAvx2(const TransferFunctionView& view, const PieceBatch& in, BatchOptics& out);

} // namespace detail
} // namespace vo
