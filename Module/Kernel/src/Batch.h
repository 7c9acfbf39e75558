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
/// the same order on eight lanes, so both give the same bits.
struct StepCompositor
{
  float L[3] = { 0.f, 0.f, 0.f };
  float T = 1.f;
  float A = 0.f;

  /// A full lattice step: its opacity and opacity-weighted colour (the corrected table).
  VO_INLINE void AddStep(float opacity, const float weighted[3])
  {
    for (int c = 0; c < 3; ++c)
    {
      this->L[c] = this->L[c] + this->T * weighted[c];
    }
    this->A = this->A + this->T * opacity;
    this->T = this->T * (1.f - opacity);
  }
  /// A partial piece, from the exact path's optics.
  VO_INLINE void AddPiece(const SegmentOptics& s)
  {
    for (int c = 0; c < 3; ++c)
    {
      this->L[c] = this->L[c] + this->T * s.Radiance[c];
    }
    this->A = this->A + this->T * static_cast<float>(s.Opacity);
    this->T = this->T * static_cast<float>(s.Transmittance);
  }
  /// Whether the rest of the ray can still matter (Compositor::Add's test, in float).
  VO_INLINE bool Live(float cutoff) const { return this->T > cutoff; }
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
  /// opacity of one full step and the opacity-weighted colour; null when off.
  const float* StepEntries = nullptr;
  /// The medium's own TransferFunctionMedium::Piece (`PieceOf(Medium, p, length)`), for the
  /// regular-step packet loop's partial pieces: two per ray, cheaper one by one than as a
  /// vector. Set by the caller of the packet loop (PacketRows).
  SegmentOptics (*PieceOf)(const void* medium, const float p[3], double length) = nullptr;
  const void* Medium = nullptr;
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
