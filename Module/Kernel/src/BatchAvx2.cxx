// VolumeOptics kernel: the AVX2 batch path for a scalar volume seen through a transfer
// function, eight pieces per vector.
//
// Bit-identical to TransferFunctionMedium::Piece by construction: every operation is the
// scalar one in the same order and precision (float interpolation, double attenuation),
// written with separate multiplies and adds (the kernel is built without FP contraction,
// so the scalar path has no fused multiply-adds either); the rare optical depths >= 1/8
// take the scalar exp(). Compiled for AVX2 function by function (target attribute), so
// the rest of the library stays portable and the CPU is checked at run time.
#include "Batch.h"
#include "Packet.h"
#include "Preintegration.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#if VO_KERNEL_HAS_AVX2
#include <immintrin.h>
#endif

namespace vo
{
namespace detail
{

#if VO_KERNEL_HAS_AVX2

bool CpuHasAvx2()
{
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
}

#define VO_AVX2 __attribute__((target("avx2"), always_inline)) inline

namespace
{

VO_AVX2 __m256 Lerp8(__m256 a, __m256 b, __m256 t)
{
  return _mm256_add_ps(a, _mm256_mul_ps(t, _mm256_sub_ps(b, a)));
}

VO_AVX2 __m256 Gather(const float* base, __m256i index)
{
  return _mm256_i32gather_ps(base, index, 4);
}

/// Lanes [0 1 2 3 4 5 6 7] -> [0 1 4 5 2 3 6 7] (its own inverse).
VO_AVX2 __m256 SwapMiddle(__m256 x)
{
  return _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(x), _MM_SHUFFLE(3, 1, 2, 0)));
}

/// Lerp(v[o], v[o + 1], t) for eight offsets o, in SwapMiddle lane order (t too); with
/// Halve, of the halved values (GridVolume::InterpolatesHalved).
template <bool Halve>
VO_AVX2 __m256 PairLerp(const float* v, __m256i o, __m256 t)
{
  const auto* pairs = reinterpret_cast<const long long*>(v);
  const __m256 lo = _mm256_castsi256_ps(_mm256_i32gather_epi64(pairs, _mm256_castsi256_si128(o), 4));
  const __m256 hi = _mm256_castsi256_ps(_mm256_i32gather_epi64(pairs, _mm256_extracti128_si256(o, 1), 4));
  __m256 a = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0)), b = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
  if constexpr (Halve)
  {
    a = _mm256_mul_ps(a, _mm256_set1_ps(0.5f));
    b = _mm256_mul_ps(b, _mm256_set1_ps(0.5f));
  }
  return Lerp8(a, b, t);
}

/// GridVolume<1>::SampleNearest / SampleTrilinear for eight positions (Halve: the
/// volume's InterpolatesHalved()).
template <Interpolation I, bool Halve>
VO_AVX2 __m256 Scalar8(const TransferFunctionView& v, const __m256 p[3])
{
  const __m256i sy = _mm256_set1_epi32(v.StrideY), sz = _mm256_set1_epi32(v.StrideZ);
  if constexpr (I == Interpolation::Nearest)
  {
    __m256i idx[3];
    for (int a = 0; a < 3; ++a)
    {
      const __m256i i = _mm256_cvttps_epi32(_mm256_add_ps(p[a], _mm256_set1_ps(0.5f)));
      idx[a] = _mm256_max_epi32(_mm256_min_epi32(i, _mm256_set1_epi32(v.Dims[a] - 1)), _mm256_setzero_si256());
    }
    const __m256i offset = _mm256_add_epi32(
      _mm256_add_epi32(idx[0], _mm256_mullo_epi32(sy, idx[1])), _mm256_mullo_epi32(sz, idx[2]));
    return Gather(v.Values, offset);
  }
  else
  {
    // The two points along x of each corner pair are adjacent: one 64-bit gather
    // element brings both. Pairs come out in the lane order [0 1 4 5 2 3 6 7] (Swap
    // Middle), so the weights go into that order and the result back out of it.
    __m256i i0[3];
    __m256 f[3];
    for (int a = 0; a < 3; ++a)
    {
      i0[a] = _mm256_min_epi32(_mm256_cvttps_epi32(p[a]), _mm256_set1_epi32(v.Dims[a] - 2));
      f[a] = SwapMiddle(_mm256_sub_ps(p[a], _mm256_cvtepi32_ps(i0[a])));
    }
    const __m256i o = _mm256_add_epi32(
      _mm256_add_epi32(i0[0], _mm256_mullo_epi32(sy, i0[1])), _mm256_mullo_epi32(sz, i0[2]));
    const __m256i oy = _mm256_add_epi32(o, sy), oz = _mm256_add_epi32(o, sz);
    const __m256i ozy = _mm256_add_epi32(oz, sy);
    const __m256 c00 = PairLerp<Halve>(v.Values, o, f[0]), c10 = PairLerp<Halve>(v.Values, oy, f[0]);
    const __m256 c01 = PairLerp<Halve>(v.Values, oz, f[0]), c11 = PairLerp<Halve>(v.Values, ozy, f[0]);
    const __m256 r = SwapMiddle(Lerp8(Lerp8(c00, c10, f[1]), Lerp8(c01, c11, f[1]), f[2]));
    return Halve ? _mm256_mul_ps(r, _mm256_set1_ps(2.f)) : r;
  }
}

/// An 8 x 8 transpose: out[f] holds element f of every row r[l].
VO_AVX2 void Transpose8(const __m256 r[8], __m256 out[8])
{
  __m256 t[8], u[8];
  for (int l = 0; l < 8; l += 2)
  {
    t[l] = _mm256_unpacklo_ps(r[l], r[l + 1]);
    t[l + 1] = _mm256_unpackhi_ps(r[l], r[l + 1]);
  }
  for (int l = 0; l < 8; l += 4)
  {
    u[l] = _mm256_shuffle_ps(t[l], t[l + 2], _MM_SHUFFLE(1, 0, 1, 0));
    u[l + 1] = _mm256_shuffle_ps(t[l], t[l + 2], _MM_SHUFFLE(3, 2, 3, 2));
    u[l + 2] = _mm256_shuffle_ps(t[l + 1], t[l + 3], _MM_SHUFFLE(1, 0, 1, 0));
    u[l + 3] = _mm256_shuffle_ps(t[l + 1], t[l + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
  for (int f = 0; f < 4; ++f)
  {
    out[f] = _mm256_permute2f128_ps(u[f], u[f + 4], 0x20);
    out[f + 4] = _mm256_permute2f128_ps(u[f], u[f + 4], 0x31);
  }
}

/// The trilinear cell of eight positions p (index space) in a grid view (Dims, StrideY,
/// StrideZ in points), as GridVolume::Trilinear finds it: its first point's offset per
/// lane (in points) and the weights f = p - i0 per axis.
template <class View>
VO_AVX2 void TrilinearCells8(const View& v, const __m256 p[3], std::int32_t offset[8], __m256 f[3])
{
  __m256i i0[3];
  for (int a = 0; a < 3; ++a)
  {
    i0[a] = _mm256_min_epi32(_mm256_cvttps_epi32(p[a]), _mm256_set1_epi32(v.Dims[a] - 2));
    f[a] = _mm256_sub_ps(p[a], _mm256_cvtepi32_ps(i0[a]));
  }
  const __m256i o = _mm256_add_epi32(_mm256_add_epi32(i0[0], _mm256_mullo_epi32(_mm256_set1_epi32(v.StrideY), i0[1])),
    _mm256_mullo_epi32(_mm256_set1_epi32(v.StrideZ), i0[2]));
  _mm256_store_si256(reinterpret_cast<__m256i*>(offset), o);
}

/// GridVolume<1>::SampleTrilinear for eight positions from the corner layout
/// (GridVolume::CornerQuads): per lane one 128-bit load of the cell's eight int16 corners
/// (exact as floats), an 8 x 8 transpose, then the scalar lerps in the scalar order.
VO_AVX2 __m256 QuadScalar8(const TransferFunctionView& v, const __m256 p[3])
{
  alignas(32) std::int32_t offset[8];
  __m256 f[3];
  TrilinearCells8(v, p, offset, f);
  __m256 corners[8], c[8];
  for (int l = 0; l < 8; ++l)
  {
    // [v(i) v(i,j+1) v(i,k+1) v(i,j+1,k+1) | the same at i + 1]
    const __m128i q = _mm_loadu_si128(reinterpret_cast<const __m128i*>(v.Quads + 4 * static_cast<std::int64_t>(offset[l])));
    corners[l] = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(q));
  }
  Transpose8(corners, c);
  // c[0..3]: c000 c010 c001 c011 of every lane; c[4..7]: the same at i + 1.
  const __m256 c00 = Lerp8(c[0], c[4], f[0]), c10 = Lerp8(c[1], c[5], f[0]);
  const __m256 c01 = Lerp8(c[2], c[6], f[0]), c11 = Lerp8(c[3], c[7], f[0]);
  return Lerp8(Lerp8(c00, c10, f[1]), Lerp8(c01, c11, f[1]), f[2]);
}

/// Table entries i and their differences to entries i + 1 (TransferFunctionView) of eight
/// lanes, transposed: out[f] holds field f of every lane, out[4 + f] its difference. One
/// unaligned load of both entries per lane, an 8 x 8 transpose, then the float
/// subtraction the scalar lookup does.
VO_AVX2 void LoadEntries(const float* entries, __m256i i, __m256 out[8])
{
  alignas(32) std::int32_t index[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(index), i);
  __m256 r[8];
  for (int l = 0; l < 8; ++l)
  {
    r[l] = _mm256_loadu_ps(entries + TransferFunctionView::EntryFloats * index[l]);
  }
  Transpose8(r, out);
  for (int f = 0; f < 4; ++f)
  {
    out[4 + f] = _mm256_sub_ps(out[4 + f], out[f]);
  }
}

VO_AVX2 __m256d Low(__m256 x)
{
  return _mm256_cvtps_pd(_mm256_castps256_ps128(x));
}
VO_AVX2 __m256d High(__m256 x)
{
  return _mm256_cvtps_pd(_mm256_extractf128_ps(x, 1));
}

} // namespace

/// Four doubles and four floats as GCC vector types: their operators act per lane (and
/// broadcast a scalar operand), so PieceOptics' one definition compiles for them; inlined
/// into the AVX2 functions below, it becomes AVX2 code.
typedef double Double4 __attribute__((vector_size(32)));
typedef float Float4 __attribute__((vector_size(16)));

/// PieceOptics for four pieces: vo::Attenuation's series in every lane and its exp() branch
/// in the lanes at or beyond the series' limit; radiances rounded as SaturatedFloat rounds
/// them. Generic vector code without target builtins: a default-target function cannot
/// inline an AVX2 one.
template <>
struct PieceLanes<Double4>
{
  using Float = Float4;
  static VO_INLINE void Attenuation(const Double4& x, Double4& transmittance, Double4& opacity)
  {
    OpacitySeries(x, opacity);
    transmittance = 1.0 - opacity;
    const auto large = x >= OpacitySeriesLimit; // all ones where true
    if (large[0] | large[1] | large[2] | large[3])
    {
      for (int l = 0; l < 4; ++l)
      {
        if (large[l])
        {
          double t, a;
          vo::Attenuation(x[l], t, a); // its exp() branch
          transmittance[l] = t;
          opacity[l] = a;
        }
      }
    }
  }
  static VO_INLINE Float4 Saturated(const Double4& v)
  {
    constexpr double largest = 3.4028234663852886e38; // FLT_MAX, as in SaturatedFloat
    return __builtin_convertvector(v < largest ? v : largest, Float4);
  }
};

/// Eight floats and eight int32 as GCC vector types, for ExpNegative's one definition.
typedef float Float8 __attribute__((vector_size(32)));
typedef std::int32_t Int8 __attribute__((vector_size(32)));
template <>
struct ExpLanes<Float8>
{
  /// ExpLanes<float>::TwoToMinus in every lane.
  static VO_INLINE void TwoToMinus(const Float8& n, Float8& power)
  {
    power = reinterpret_cast<Float8>((127 - __builtin_convertvector(n, Int8)) << 23);
  }
};
/// BitLanes<float> in every lane, for LogOneMinus's one definition.
template <>
struct BitLanes<Float8>
{
  using Int = Int8;
  static VO_INLINE void Bits(const Float8& x, Int8& b) { b = reinterpret_cast<Int8>(x); }
  static VO_INLINE void FromBits(const Int8& b, Float8& x) { x = reinterpret_cast<Float8>(b); }
  static VO_INLINE void ToFloat(const Int8& i, Float8& x) { x = __builtin_convertvector(i, Float8); }
};

namespace
{

/// TableCoordinateMap, SplitTableCoordinate (NaN: empty space) and the table's linear
/// interpolation for eight scalars: field[0] the model's density (glow or extinction),
/// field[1..3] the colour, base + w * delta, all zero where the scalar is NaN. From the
/// view's regular-step table instead (`entries` = v.StepEntries): the step's optical depth
/// and the colour.
VO_AVX2 void Classify8(const TransferFunctionView& v, __m256 s, __m256 field[4], const float* entries)
{
  __m256 x = _mm256_mul_ps(
    _mm256_sub_ps(_mm256_mul_ps(s, _mm256_set1_ps(v.Map.Prescale)), _mm256_set1_ps(v.Map.Origin)),
    _mm256_set1_ps(v.Map.Scale));
  const __m256 zero = _mm256_setzero_ps(), last = _mm256_set1_ps(v.Map.Last);
  x = _mm256_blendv_ps(x, zero, _mm256_cmp_ps(x, zero, _CMP_LT_OQ));
  x = _mm256_blendv_ps(x, last, _mm256_cmp_ps(x, last, _CMP_GT_OQ));
  const __m256 valid = _mm256_cmp_ps(x, x, _CMP_EQ_OQ);
  x = _mm256_and_ps(x, valid);
  const __m256i i = _mm256_min_epi32(_mm256_cvttps_epi32(x), _mm256_set1_epi32(v.Size - 2));
  const __m256 w = _mm256_sub_ps(x, _mm256_cvtepi32_ps(i));
  __m256 entry[8];
  LoadEntries(entries, i, entry);
  for (int f = 0; f < 4; ++f)
  {
    field[f] = _mm256_and_ps(_mm256_add_ps(entry[f], _mm256_mul_ps(w, entry[f + 4])), valid);
  }
}

/// The interpolated scalar of eight positions, trilinear or nearest, from the corner
/// layout where the view has one.
template <Interpolation I>
VO_AVX2 __m256 Sample8(const TransferFunctionView& v, const __m256 p[3])
{
  return I == Interpolation::Trilinear && v.Quads ? QuadScalar8(v, p)
    : v.HalveValues                               ? Scalar8<I, true>(v, p)
                                                  : Scalar8<I, false>(v, p);
}

template <OpticalModel M, Interpolation I>
__attribute__((target("avx2"))) void Pieces(const TransferFunctionView& v, const PieceBatch& in, BatchOptics& out)
{
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (int g = 0; g < in.Count; g += 8)
  {
    // Lanes past the end read position 0 and length 0: in bounds, never composited.
    const __m256i live = _mm256_cmpgt_epi32(_mm256_set1_epi32(in.Count - g), lane);
    const __m256i liveHalf[2] = { _mm256_cvtepi32_epi64(_mm256_castsi256_si128(live)),
      _mm256_cvtepi32_epi64(_mm256_extracti128_si256(live, 1)) };
    const __m256d t[2] = { _mm256_maskload_pd(in.T + g, liveHalf[0]), _mm256_maskload_pd(in.T + g + 4, liveHalf[1]) };
    const __m256d length[2] = { _mm256_maskload_pd(in.Length + g, liveHalf[0]),
      _mm256_maskload_pd(in.Length + g + 4, liveHalf[1]) };
    // RayPoint: o + t d in double, rounded to float once. Dead lanes (t = 0) sit at the
    // ray's origin, which the clipped ray may leave the box by: give them position 0.
    const double origin[3] = { in.Origin.x, in.Origin.y, in.Origin.z };
    const double direction[3] = { in.Direction.x, in.Direction.y, in.Direction.z };
    __m256 p[3];
    for (int a = 0; a < 3; ++a)
    {
      __m128 half[2];
      for (int h = 0; h < 2; ++h)
      {
        half[h] = _mm256_cvtpd_ps(
          _mm256_add_pd(_mm256_set1_pd(origin[a]), _mm256_mul_pd(t[h], _mm256_set1_pd(direction[a]))));
      }
      p[a] = _mm256_and_ps(_mm256_set_m128(half[1], half[0]), _mm256_castsi256_ps(live));
    }

    __m256 field[4];
    Classify8(v, Sample8<I>(v, p), field, v.Entries);
    const __m256 density = field[0];
    const __m256* colour = field + 1;
    for (int h = 0; h < 2; ++h) // four doubles at a time
    {
      const int at = g + 4 * h;
      const __m256d depth = _mm256_mul_pd(h == 0 ? Low(density) : High(density), length[h]);
      Double4 colourLanes[3], transmittance, opacity;
      for (int c = 0; c < 3; ++c)
      {
        colourLanes[c] = h == 0 ? Low(colour[c]) : High(colour[c]);
      }
      Float4 radiance[3];
      PieceOptics<M>(Double4(depth), colourLanes, transmittance, opacity, radiance);
      _mm256_storeu_pd(out.Transmittance + at, transmittance);
      _mm256_storeu_pd(out.Opacity + at, opacity);
      for (int c = 0; c < 3; ++c)
      {
        _mm_storeu_ps(out.Radiance[c] + at, radiance[c]);
      }
    }
  }
}

/// Lanes whose bit is set in `bits`, as all-ones lanes: eight floats, or four doubles
/// (lanes 4 h .. 4 h + 3 of a packet).
VO_AVX2 __m256 LaneMask8(unsigned bits)
{
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  return _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(bits)), bit), bit));
}
VO_AVX2 __m256d LaneMask4(unsigned bits, int h)
{
  const __m256i bit = _mm256_setr_epi64x(1, 2, 4, 8);
  const __m256i set = _mm256_set1_epi64x(static_cast<long long>(bits >> (4 * h) & 15u));
  return _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(set, bit), bit));
}

/// A packet's compositing state and step runs (Compositor, lane by lane), in registers
/// and in memory.
struct PacketRegisters
{
  __m256d L[3][2], T[2], A[2], K[2], KEnd[2];
};
struct PacketLanes
{
  alignas(32) double L[3][8] = {}, T[8] = {}, A[8] = {}, K[8] = {}, KEnd[8] = {};
};
VO_AVX2 void Spill(const PacketRegisters& r, PacketLanes& m)
{
  for (int h = 0; h < 2; ++h)
  {
    for (int c = 0; c < 3; ++c)
    {
      _mm256_store_pd(m.L[c] + 4 * h, r.L[c][h]);
    }
    _mm256_store_pd(m.T + 4 * h, r.T[h]);
    _mm256_store_pd(m.A + 4 * h, r.A[h]);
    _mm256_store_pd(m.K + 4 * h, r.K[h]);
    _mm256_store_pd(m.KEnd + 4 * h, r.KEnd[h]);
  }
}
VO_AVX2 void Reload(const PacketLanes& m, PacketRegisters& r)
{
  for (int h = 0; h < 2; ++h)
  {
    for (int c = 0; c < 3; ++c)
    {
      r.L[c][h] = _mm256_load_pd(m.L[c] + 4 * h);
    }
    r.T[h] = _mm256_load_pd(m.T + 4 * h);
    r.A[h] = _mm256_load_pd(m.A + 4 * h);
    r.K[h] = _mm256_load_pd(m.K + 4 * h);
    r.KEnd[h] = _mm256_load_pd(m.KEnd + 4 * h);
  }
}

/// The rays of a packet stream as the lanes take them (all packet loops): the ray each
/// lane holds, its origin and direction (index space, lane-major for vector loads), its
/// own block walk (over the blocks of a Grid) and lattice walk, which lanes hold a ray,
/// and the next ray to take.
template <class Grid>
struct LaneRays
{
  using Intervals = OccupiedIntervals<Grid>;
  using Walk = EquidistantWalk<Intervals>;
  alignas(32) double Origin[3][8] = {}, Direction[3][8] = {};
  std::size_t Ray[8] = {};
  std::optional<Intervals> Occupied[8];
  std::optional<Walk> Walks[8];
  unsigned Active = 0;  // lanes holding a ray
  std::size_t Next = 0; // the next ray of the stream

  /// Lane l takes the stream's next ray, rays[Next].
  void Start(int l, const PacketRay* rays, const Occupancy<Grid>* occupancy, double step)
  {
    const PacketRay& in = rays[this->Next];
    this->Ray[l] = this->Next++;
    for (int a = 0; a < 3; ++a)
    {
      this->Origin[a][l] = in.Origin[a];
      this->Direction[a][l] = in.Direction[a];
    }
    this->Occupied[l].emplace(occupancy, Vec3{ in.Origin[0], in.Origin[1], in.Origin[2] },
      Vec3{ in.Direction[0], in.Direction[1], in.Direction[2] }, in.T0, in.T1);
    this->Walks[l].emplace(EquidistantLattice(in.T0, in.T1, in.EyeDistance, step), *this->Occupied[l]);
    this->Active |= 1u << l;
  }
  /// Lane l's ray is done: its compositing state goes to results.
  template <class Value>
  void Retire(int l, const Value (&radiance)[3][8], const Value (&transmittance)[8], const Value (&opacity)[8],
    PacketResult* results)
  {
    PacketResult& r = results[this->Ray[l]];
    for (int c = 0; c < 3; ++c)
    {
      r.Radiance[c] = radiance[c][l];
    }
    r.Transmittance = transmittance[l];
    r.Opacity = opacity[l];
    this->Active &= ~(1u << l);
  }
};

/// The refill of the lanes in `due` (both packet loops): a lane in `finished` (terminated)
/// retires its ray; then each lane asks take(l) for its next vector work, true if it has
/// some; false: its ray is done (take may have retired it already), and the lane takes the
/// stream's next ray while rays remain. Scalar code: take, start and retire hold no
/// target builtins.
template <class Stream, class Take, class Start, class Retire>
VO_INLINE void Refill(const Stream& stream, unsigned due, unsigned finished, std::size_t n, Take&& take,
  Start&& start, Retire&& retire)
{
  for (unsigned bits = due; bits; bits &= bits - 1)
  {
    const int l = __builtin_ctz(bits);
    if (finished >> l & 1u)
    {
      retire(l);
    }
    for (;;)
    {
      if (stream.Active >> l & 1u)
      {
        if (take(l))
        {
          break;
        }
        if (stream.Active >> l & 1u)
        {
          retire(l); // the ray left its range
        }
      }
      if (stream.Next >= n)
      {
        break;
      }
      start(l);
    }
  }
}

/// RayPoint for the eight lanes of a packet at parameters t (halves of four doubles):
/// o + t d in double, rounded to float once; lanes not in `lanes` read position 0.
VO_AVX2 void LanePositions(const double (&origin)[3][8], const double (&direction)[3][8], const __m256d t[2],
  unsigned lanes, __m256 p[3])
{
  const __m256 mask = LaneMask8(lanes);
  for (int a = 0; a < 3; ++a)
  {
    __m128 half[2];
    for (int h = 0; h < 2; ++h)
    {
      half[h] = _mm256_cvtpd_ps(_mm256_add_pd(_mm256_load_pd(origin[a] + 4 * h),
        _mm256_mul_pd(t[h], _mm256_load_pd(direction[a] + 4 * h))));
    }
    p[a] = _mm256_and_ps(_mm256_set_m128(half[1], half[0]), mask);
  }
}

/// Compositor::Add (front to back) of half h's pieces in the lanes of `mask`; lanes whose
/// transmittance falls to the cutoff join `finished`.
VO_AVX2 void CompositeHalf(PacketRegisters& r, int h, __m256d mask, __m256d pieceTransmittance,
  __m256d pieceOpacity, const __m256d* pieceRadiance, double cutoff, unsigned& finished)
{
  for (int c = 0; pieceRadiance && c < 3; ++c)
  {
    r.L[c][h] = _mm256_blendv_pd(r.L[c][h], _mm256_add_pd(r.L[c][h], _mm256_mul_pd(r.T[h], pieceRadiance[c])), mask);
  }
  r.A[h] = _mm256_blendv_pd(r.A[h], _mm256_add_pd(r.A[h], _mm256_mul_pd(r.T[h], pieceOpacity)), mask);
  r.T[h] = _mm256_blendv_pd(r.T[h], _mm256_mul_pd(r.T[h], pieceTransmittance), mask);
  finished |= static_cast<unsigned>(
    _mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(r.T[h], _mm256_set1_pd(cutoff), _CMP_NGT_UQ), mask))) << (4 * h);
}

/// Four rows of four doubles as four columns.
VO_AVX2 void Transpose4(const __m256d r[4], Double4 out[4])
{
  const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]), t1 = _mm256_unpackhi_pd(r[0], r[1]);
  const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]), t3 = _mm256_unpackhi_pd(r[2], r[3]);
  out[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  out[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  out[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  out[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/// The pre-integrated rule's piece ends at coordinates x of lanes 4 h .. 4 h + 3 (a lane
/// with a NaN coordinate reads entry 0: its piece is discarded): RunningEndAt's running
/// integrals (Depth, Source[3]) and the medium at x in double (OnePartOptics' limit).
template <OpticalModel M>
VO_AVX2 void EndLanes(const RunningTable& table, const float* x, Double4 running[4], Double4 medium[4])
{
  __m256d integrals[4], entry0[4], entry1[4];
  Double4 w;
  for (int k = 0; k < 4; ++k)
  {
    int i = 0;
    float wk = 0.f;
    SplitTableCoordinate(x[k], table.Size(), i, wk);
    w[k] = wk;
    const RunningTable::Record& r = table.At(i);
    integrals[k] = _mm256_load_pd(&r.Depth);
    const __m256 media = _mm256_load_ps(r.Medium[0]);
    entry0[k] = _mm256_cvtps_pd(_mm256_castps256_ps128(media));
    entry1[k] = _mm256_cvtps_pd(_mm256_extractf128_ps(media, 1));
  }
  Double4 to[4], e0[4], e1[4];
  Transpose4(integrals, to);
  Transpose4(entry0, e0);
  Transpose4(entry1, e1);
  RunningLanes<M>(w, e0, e1, to, running);
  for (int f = 0; f < 4; ++f)
  {
    medium[f] = e0[f] + w * (e1[f] - e0[f]);
  }
}

/// One step of the packet loop for Quadrature::Preintegrated: the pieces [a, b] of the
/// `live` lanes, as RenderRows' ray-by-ray loop integrates them (RunningLanes and
/// OnePartLanes, the definitions the scalar path runs, on four lanes at a time): the end
/// at b is looked up, the one at a only where it is not the lane's last end (a new run, a
/// partial piece, a new ray); then Compositor::Add. `last` holds each lane's last end:
/// its t, its coordinate, and its running integrals (lane-major).
struct LastEnds
{
  alignas(32) double T[8] = {};
  alignas(32) float X[8] = {};
  alignas(32) double Running[4][8] = {};
};
template <OpticalModel M>
VO_AVX2 void PreintegratedStep(const TransferFunctionView& v, const LaneRays<ScalarVolume>& stream, unsigned live,
  const __m256d a[2], const __m256d b[2], LastEnds& last, PacketRegisters& regs, double cutoff, unsigned& finished)
{
  const RunningTable& table = *v.Running;
  alignas(32) double ta[8], tb[8];
  unsigned startNeeded = 0; // live lanes whose start is not their last end
  for (int h = 0; h < 2; ++h)
  {
    _mm256_store_pd(ta + 4 * h, a[h]);
    _mm256_store_pd(tb + 4 * h, b[h]);
  }
  for (unsigned bits = live; bits; bits &= bits - 1)
  {
    const int l = __builtin_ctz(bits);
    startNeeded |= (ta[l] != last.T[l] ? 1u : 0u) << l;
  }
  // The scalars at the ends, as table coordinates (AnalyticEnd); the records' loads are
  // issued together, so that their cache misses overlap.
  alignas(32) float sa[8], sb[8], xa[8], xb[8];
  __m256 p[3];
  LanePositions(stream.Origin, stream.Direction, b, live, p);
  _mm256_store_ps(sb, Sample8<Interpolation::Trilinear>(v, p));
  if (startNeeded)
  {
    LanePositions(stream.Origin, stream.Direction, a, startNeeded, p);
    _mm256_store_ps(sa, Sample8<Interpolation::Trilinear>(v, p));
  }
  for (int l = 0; l < 8; ++l)
  {
    xb[l] = v.Map(sb[l]);
    xa[l] = startNeeded >> l & 1u ? v.Map(sa[l]) : last.X[l];
    table.Prefetch(xb[l]);
    if (startNeeded >> l & 1u)
    {
      table.Prefetch(xa[l]);
    }
  }
  constexpr bool Emits = M == OpticalModel::EmissionAbsorption;
  const double brightest = table.Table().MaxSourceRadiance();
  for (int h = 0; h < 2; ++h)
  {
    const unsigned half = live >> (4 * h) & 15u;
    if (!half)
    {
      continue;
    }
    Double4 endB[4], endA[4], medium[4], unused[4];
    EndLanes<M>(table, xb + 4 * h, endB, medium);
    for (int f = 0; f < 4; ++f)
    {
      endA[f] = _mm256_load_pd(last.Running[f] + 4 * h);
    }
    if (startNeeded >> (4 * h) & 15u)
    {
      Double4 started[4];
      EndLanes<M>(table, xa + 4 * h, started, unused);
      const __m256d take = LaneMask4(startNeeded, h);
      for (int f = 0; f < 4; ++f)
      {
        endA[f] = _mm256_blendv_pd(endA[f], started[f], take);
      }
    }
    const __m256d xa4 = _mm256_cvtps_pd(_mm_load_ps(xa + 4 * h)), xb4 = _mm256_cvtps_pd(_mm_load_ps(xb + 4 * h));
    Double4 difference[4];
    for (int f = 0; f < 4; ++f)
    {
      difference[f] = endB[f] - endA[f];
    }
    const Double4 length = Double4(b[h]) - Double4(a[h]);
    Double4 transmittance, opacity;
    Float4 radiance[3];
    OnePartLanes<M>(Double4(xb4) - Double4(xa4), difference, medium, length, brightest, transmittance, opacity,
      radiance);
    // OnePartOptics' empty pieces: a NaN end (or a non-positive length: not live here).
    const __m256d valid = _mm256_and_pd(_mm256_cmp_pd(xa4, xa4, _CMP_ORD_Q), _mm256_cmp_pd(xb4, xb4, _CMP_ORD_Q));
    const __m256d pieceT = _mm256_blendv_pd(_mm256_set1_pd(1.0), transmittance, valid);
    const __m256d pieceA = _mm256_and_pd(opacity, valid);
    __m256d pieceL[3];
    for (int c = 0; c < 3; ++c)
    {
      pieceL[c] = _mm256_and_pd(_mm256_cvtps_pd(radiance[c]), valid);
    }
    CompositeHalf(regs, h, LaneMask4(live, h), pieceT, pieceA, Emits ? pieceL : nullptr, cutoff, finished);
    // This step's ends at b are the lanes' last ends.
    const __m256d keep = LaneMask4(live, h);
    _mm256_store_pd(last.T + 4 * h, _mm256_blendv_pd(_mm256_load_pd(last.T + 4 * h), b[h], keep));
    for (int f = 0; f < 4; ++f)
    {
      _mm256_store_pd(last.Running[f] + 4 * h, _mm256_blendv_pd(_mm256_load_pd(last.Running[f] + 4 * h), endB[f], keep));
    }
  }
  for (unsigned bits = live; bits; bits &= bits - 1)
  {
    const int l = __builtin_ctz(bits);
    last.X[l] = xb[l];
  }
}

/// The packet loop (Packet.h). Lane l of every array and vector is one ray; vectors of
/// doubles hold lanes 4 h .. 4 h + 3 in half h. Per step every live lane takes its next
/// piece: a full lattice step k (from its current run [k, kEnd)) or a single partial
/// piece [pieceA, pieceB]; the scalar walk (EquidistantWalk over the lane's own block
/// walk) is asked only when a run ends.
template <OpticalModel M, Quadrature R>
__attribute__((target("avx2"))) std::int64_t Packets(const TransferFunctionView& v,
  const Occupancy<ScalarVolume>* occupancy, double step, double cutoff, const PacketRay* rays,
  std::size_t n, PacketResult* results)
{
  using Walk = LaneRays<ScalarVolume>::Walk;
  constexpr int Lanes = 8;
  constexpr bool Emits = M == OpticalModel::EmissionAbsorption;
  LaneRays<ScalarVolume> stream;
  double(&origin)[3][Lanes] = stream.Origin;
  double(&direction)[3][Lanes] = stream.Direction;
  unsigned& active = stream.Active;
  alignas(32) double eye[Lanes] = {};
  alignas(32) double pieceA[Lanes] = {}, pieceB[Lanes] = {};
  LastEnds last; // Preintegrated: each lane's last piece end, as RenderRows keeps it per ray
  PacketLanes lanes;
  double(&radiance)[3][Lanes] = lanes.L;
  double(&transmittance)[Lanes] = lanes.T;
  double(&opacity)[Lanes] = lanes.A;
  double(&k)[Lanes] = lanes.K;
  double(&kEnd)[Lanes] = lanes.KEnd;
  unsigned single = 0;   // lanes whose next piece is [pieceA, pieceB]
  unsigned finished = 0; // lanes whose ray terminated
  std::int64_t segments = 0;

  // Compositing state and runs in registers; spilled to the lanes when lanes change.
  PacketRegisters regs;
  auto& L = regs.L;
  auto& T = regs.T;
  auto& A = regs.A;
  auto& kv = regs.K;
  auto& kEndv = regs.KEnd;
  auto retire = [&](int l) { stream.Retire(l, radiance, transmittance, opacity, results); };
  auto start = [&](int l) {
    eye[l] = rays[stream.Next].EyeDistance;
    stream.Start(l, rays, occupancy, step);
    for (int c = 0; c < 3; ++c)
    {
      radiance[c][l] = 0.0;
    }
    transmittance[l] = 1.0;
    opacity[l] = 0.0;
    k[l] = kEnd[l] = 0.0;
    last.T[l] = std::numeric_limits<double>::quiet_NaN(); // a new ray: no end looked up yet
  };
  Reload(lanes, regs);

  const __m256d stepv = _mm256_set1_pd(step), one = _mm256_set1_pd(1.0);
  for (;;)
  {
    // Lanes that terminated, ended a run, or hold no ray while rays remain.
    const unsigned runEnded = static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(kv[0], kEndv[0], _CMP_GE_OQ)) |
                                _mm256_movemask_pd(_mm256_cmp_pd(kv[1], kEndv[1], _CMP_GE_OQ)) << 4) &
      active & ~single;
    const unsigned due = finished | runEnded | (stream.Next < n ? ~active & 0xFFu : 0u);
    if (due)
    {
      Spill(regs, lanes);
      auto take = [&](int l) { // the lane's next run or partial piece
        typename Walk::Piece piece;
        if (!stream.Walks[l]->Next(piece))
        {
          return false;
        }
        if (piece.Run)
        {
          k[l] = static_cast<double>(piece.KBegin);
          kEnd[l] = static_cast<double>(piece.KEnd);
        }
        else
        {
          single |= 1u << l;
          pieceA[l] = piece.A;
          pieceB[l] = piece.B;
        }
        return true;
      };
      Refill(stream, due, finished, n, take, start, retire);
      finished = 0;
      Reload(lanes, regs);
      if (!active)
      {
        break;
      }
    }

    // This step's piece [a, b] of every lane, and where its rule takes the medium.
    __m256d t[2], length[2], ends[2][2]; // ends: a and b (Preintegrated)
    unsigned live = 0; // active lanes with a piece of positive length
    for (int h = 0; h < 2; ++h)
    {
      const __m256d e = _mm256_load_pd(eye + 4 * h);
      __m256d a = _mm256_sub_pd(_mm256_mul_pd(kv[h], stepv), e);
      __m256d b = _mm256_sub_pd(_mm256_mul_pd(_mm256_add_pd(kv[h], one), stepv), e);
      const __m256d isSingle = LaneMask4(single, h);
      a = _mm256_blendv_pd(a, _mm256_load_pd(pieceA + 4 * h), isSingle);
      b = _mm256_blendv_pd(b, _mm256_load_pd(pieceB + 4 * h), isSingle);
      live |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(b, a, _CMP_GT_OQ))) << (4 * h);
      t[h] = R == Quadrature::Midpoint ? _mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_add_pd(a, b)) : a;
      ends[0][h] = a;
      ends[1][h] = b;
      length[h] = _mm256_sub_pd(b, a);
      kv[h] = _mm256_blendv_pd(_mm256_add_pd(kv[h], one), kv[h], isSingle);
    }
    live &= active;
    single = 0;
    if (!live)
    {
      continue; // slivers only
    }
    segments += __builtin_popcount(live);
    if constexpr (R == Quadrature::Preintegrated)
    {
      PreintegratedStep<M>(v, stream, live, ends[0], ends[1], last, regs, cutoff, finished);
      continue;
    }
    __m256 p[3];
    LanePositions(origin, direction, t, live, p);
    __m256 field[4];
    Classify8(v, Sample8<Interpolation::Trilinear>(v, p), field, v.Entries);

    // TransferFunctionMedium::Piece, then Compositor::Add (front to back), lane by lane.
    for (int h = 0; h < 2; ++h)
    {
      const __m256d depth = _mm256_mul_pd(h == 0 ? Low(field[0]) : High(field[0]), length[h]);
      Double4 colour[3], transmittance, opacity;
      for (int c = 0; c < 3 && Emits; ++c)
      {
        colour[c] = h == 0 ? Low(field[1 + c]) : High(field[1 + c]);
      }
      Float4 radiance[3];
      PieceOptics<M>(Double4(depth), colour, transmittance, opacity, radiance);
      __m256d pieceL[3];
      for (int c = 0; c < 3; ++c)
      {
        pieceL[c] = _mm256_cvtps_pd(radiance[c]);
      }
      CompositeHalf(regs, h, LaneMask4(live, h), transmittance, opacity, Emits ? pieceL : nullptr, cutoff, finished);
    }
  }
  return segments;
}

/// A full regular step of eight lanes at p through a transfer function: the step table
/// (Classify8), then StepOptics.
VO_AVX2 void FullSteps8(const TransferFunctionView& v, const __m256 p[3], Float8& transmittance, Float8 weighted[3])
{
  __m256 field[4];
  Classify8(v, Sample8<Interpolation::Trilinear>(v, p), field, v.StepEntries);
  Float8 colour[3], opacity;
  for (int c = 0; c < 3; ++c)
  {
    colour[c] = Float8(field[1 + c]);
  }
  StepOptics(Float8(field[0]), colour, transmittance, opacity, weighted);
}

/// The four channels of the points at a + d and b + d, in the low and the high half.
VO_AVX2 __m256 Points2(const float* a, const float* b, std::int64_t d)
{
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(a + d)), _mm_loadu_ps(b + d), 1);
}

/// GridVolume<4>::SampleTrilinear (not halved) for eight positions: out[c] holds channel c
/// of every lane. Lanes l and l + 4 share a vector (one 128-bit load per corner and lane:
/// a point's four channels; one 256-bit load per pair along x and two permutes measured no
/// faster), the scalar lerps in the scalar order on four channels at once, then a 4 x 4
/// transpose in each 128-bit half brings the channels into lane order.
VO_AVX2 void Rgba8(const ClassifiedView& v, const __m256 p[3], __m256 out[4])
{
  alignas(32) std::int32_t offset[8];
  __m256 f[3];
  TrilinearCells8(v, p, offset, f);
  const std::int64_t sx = 4, sy = 4 * static_cast<std::int64_t>(v.StrideY), sz = 4 * static_cast<std::int64_t>(v.StrideZ);
  __m256 rows[4]; // [rgba of lane l | rgba of lane l + 4]
  for (int l = 0; l < 4; ++l)
  {
    const float* a = v.Values + 4 * static_cast<std::int64_t>(offset[l]);
    const float* b = v.Values + 4 * static_cast<std::int64_t>(offset[l + 4]);
    const __m256i pair = _mm256_setr_epi32(l, l, l, l, l + 4, l + 4, l + 4, l + 4);
    const __m256 fx = _mm256_permutevar8x32_ps(f[0], pair), fy = _mm256_permutevar8x32_ps(f[1], pair);
    const __m256 fz = _mm256_permutevar8x32_ps(f[2], pair);
    const __m256 c00 = Lerp8(Points2(a, b, 0), Points2(a, b, sx), fx);
    const __m256 c10 = Lerp8(Points2(a, b, sy), Points2(a, b, sy + sx), fx);
    const __m256 c01 = Lerp8(Points2(a, b, sz), Points2(a, b, sz + sx), fx);
    const __m256 c11 = Lerp8(Points2(a, b, sz + sy), Points2(a, b, sz + sy + sx), fx);
    rows[l] = Lerp8(Lerp8(c00, c10, fy), Lerp8(c01, c11, fy), fz);
  }
  const __m256 t0 = _mm256_unpacklo_ps(rows[0], rows[1]), t1 = _mm256_unpackhi_ps(rows[0], rows[1]);
  const __m256 t2 = _mm256_unpacklo_ps(rows[2], rows[3]), t3 = _mm256_unpackhi_ps(rows[2], rows[3]);
  out[0] = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  out[1] = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  out[2] = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  out[3] = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
}

/// A full regular step of eight lanes at p through pre-classified voxels: Rgba8, then
/// ClassifiedStepOptics.
VO_AVX2 void FullSteps8(const ClassifiedView& v, const __m256 p[3], Float8& transmittance, Float8 weighted[3])
{
  __m256 s[4];
  Rgba8(v, p, s);
  const Float8 colour[3] = { Float8(s[0]), Float8(s[1]), Float8(s[2]) };
  ClassifiedStepOptics(Float8(s[3]), colour, v.StepUnits, transmittance, weighted);
}

/// The regular-step loop's lane state (StepCompositor's fields, the chunk's step j and
/// its end), in registers and in memory.
struct StepRegisters
{
  __m256 L[3], T, J, JEnd;
};
struct StepLanes
{
  alignas(32) float L[3][8] = {}, T[8] = {}, A[8] = {}, J[8] = {}, JEnd[8] = {}; // A: set at retirement
};
VO_AVX2 void Spill(const StepRegisters& r, StepLanes& m)
{
  for (int c = 0; c < 3; ++c)
  {
    _mm256_store_ps(m.L[c], r.L[c]);
  }
  _mm256_store_ps(m.T, r.T);
  _mm256_store_ps(m.J, r.J); // JEnd changes only in memory
}
VO_AVX2 void Reload(const StepLanes& m, StepRegisters& r)
{
  for (int c = 0; c < 3; ++c)
  {
    r.L[c] = _mm256_load_ps(m.L[c]);
  }
  r.T = _mm256_load_ps(m.T);
  r.J = _mm256_load_ps(m.J);
  r.JEnd = _mm256_load_ps(m.JEnd);
}

/// The packet loop of the regular-step fast path (RenderSettings::RegularStepTable; the
/// view has a step table): RegularStepRay of Render.cxx, lane by lane, in the same
/// operations. A lane's partial pieces are integrated when its walk hands them out
/// (the medium's own Piece, v.PieceOf; StepCompositor::AddPiece on the lane's state);
/// every vector step is a full
/// lattice step of each live lane's current chunk: position p0 + j dp, the step table,
/// StepCompositor::AddStep's float compositing in eight lanes. One loop for both media:
/// a full step's optics come from FullSteps8 of the view.
template <OpticalModel M, Quadrature R, class View, class Grid>
__attribute__((target("avx2"))) std::int64_t RegularPackets(const View& v, const Occupancy<Grid>* occupancy,
  double step, double cutoff, const PacketRay* rays, std::size_t n, PacketResult* results)
{
  using Walk = typename LaneRays<Grid>::Walk;
  constexpr int Lanes = 8;
  constexpr bool Emits = M == OpticalModel::EmissionAbsorption;
  const float cutoffF = static_cast<float>(cutoff);
  // Lane state in memory (StepCompositor's fields, the chunk's j and its end, its first
  // point and the step along the ray), and the same in registers between refills.
  StepLanes m;
  float(&L)[3][Lanes] = m.L;
  float(&T)[Lanes] = m.T;
  float(&A)[Lanes] = m.A;
  float(&J)[Lanes] = m.J;
  float(&JEnd)[Lanes] = m.JEnd;
  alignas(32) float p0[3][Lanes] = {}, dp[3][Lanes] = {};
  std::int64_t chunkK[Lanes] = {}, runEnd[Lanes] = {}; // the chunk's anchor (j = 0), the run's end
  LaneRays<Grid> stream;
  unsigned& active = stream.Active;
  unsigned finished = 0;
  std::int64_t segments = 0;
  StepRegisters r;
  __m256(&rL)[3] = r.L;
  __m256 &rT = r.T, &rJ = r.J, &rJEnd = r.JEnd;
  auto lane = [&](int l) {
    StepCompositor s;
    for (int c = 0; c < 3; ++c)
    {
      s.L[c] = L[c][l];
    }
    s.T = T[l];
    return s;
  };
  auto setLane = [&](int l, const StepCompositor& s) {
    for (int c = 0; c < 3; ++c)
    {
      L[c][l] = s.L[c];
    }
    T[l] = s.T;
  };
  auto retire = [&](int l) {
    A[l] = static_cast<float>(StepCompositor::Opacity(T[l])); // as WriteSteps rounds it
    stream.Retire(l, L, T, A, results);
  };
  auto start = [&](int l) {
    stream.Start(l, rays, occupancy, step);
    for (int a = 0; a < 3; ++a)
    {
      dp[a][l] = static_cast<float>(step * stream.Direction[a][l]);
    }
    setLane(l, StepCompositor{});
    J[l] = JEnd[l] = 0.f;
    chunkK[l] = runEnd[l] = 0;
  };
  auto point = [&](int l, double t, float p[3]) {
    const double(&o)[3][Lanes] = stream.Origin;
    const double(&d)[3][Lanes] = stream.Direction;
    RayPoint({ o[0][l], o[1][l], o[2][l] }, { d[0][l], d[1][l], d[2][l] }, t, p);
  };
  // Steps [k, min(kEnd, the chunk's end)) of the run [k, kEnd) (RegularStepChunk).
  auto startChunk = [&](int l, std::int64_t k, std::int64_t kEnd) {
    const EquidistantLattice& lattice = stream.Walks[l]->Steps();
    const std::int64_t anchor = ChunkAnchor(k);
    const double a = lattice.At(anchor);
    float p[3];
    point(l, R == Quadrature::Riemann ? a : 0.5 * (a + lattice.At(anchor + 1)), p);
    for (int c = 0; c < 3; ++c)
    {
      p0[c][l] = p[c];
    }
    chunkK[l] = anchor;
    runEnd[l] = kEnd;
    J[l] = static_cast<float>(k - anchor);
    JEnd[l] = static_cast<float>(std::min(kEnd, anchor + RegularStepChunk) - anchor);
  };
  Reload(m, r);

  for (;;)
  {
    const unsigned chunkEnded = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(rJ, rJEnd, _CMP_GE_OQ))) & active;
    const unsigned due = finished | chunkEnded | (stream.Next < n ? ~active & 0xFFu : 0u);
    if (due)
    {
      Spill(r, m);
      // The lane's next chunk: of its run, or of the next run after the partial pieces
      // before it (integrated here); false when its ray is done (retired if terminated).
      auto take = [&](int l) {
        for (;;)
        {
          const std::int64_t k = chunkK[l] + static_cast<std::int64_t>(JEnd[l]);
          if (k < runEnd[l])
          {
            startChunk(l, k, runEnd[l]); // the run's next chunk
            return true;
          }
          typename Walk::Piece piece;
          if (!stream.Walks[l]->Next(piece))
          {
            return false;
          }
          if (piece.Run)
          {
            startChunk(l, piece.KBegin, piece.KEnd);
            return true;
          }
          float p[3];
          point(l, R == Quadrature::Riemann ? piece.A : 0.5 * (piece.A + piece.B), p);
          if (piece.B > piece.A && !InEmptyBlock(occupancy, p)) // else a sliver, or nothing to add
          {
            StepCompositor s = lane(l);
            s.AddPiece(v.PieceOf(v.Medium, p, piece.B - piece.A));
            setLane(l, s);
            ++segments;
            if (!s.Live(cutoffF))
            {
              retire(l);
              return false;
            }
          }
        }
      };
      Refill(stream, due, finished, n, take, start, retire);
      finished = 0;
      Reload(m, r);
      if (!active)
      {
        break;
      }
    }

    // One full step of every active lane's chunk; other lanes read position 0.
    const __m256 live = LaneMask8(active);
    __m256 p[3]; // StepPoint
    for (int a = 0; a < 3; ++a)
    {
      p[a] = _mm256_and_ps(_mm256_add_ps(_mm256_load_ps(p0[a]), _mm256_mul_ps(rJ, _mm256_load_ps(dp[a]))), live);
    }
    Float8 weighted[3], stepTransmittance;
    FullSteps8(v, p, stepTransmittance, weighted);
    // StepCompositor::AddStep
    if constexpr (Emits)
    {
      for (int c = 0; c < 3; ++c)
      {
        rL[c] = _mm256_blendv_ps(rL[c], _mm256_add_ps(rL[c], _mm256_mul_ps(rT, __m256(weighted[c]))), live);
      }
    }
    rT = _mm256_blendv_ps(rT, _mm256_mul_ps(rT, __m256(stepTransmittance)), live);
    finished |= static_cast<unsigned>(_mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(rT, _mm256_set1_ps(cutoffF), _CMP_NGT_UQ), live)));
    rJ = _mm256_add_ps(rJ, _mm256_set1_ps(1.f));
    segments += __builtin_popcount(active);
  }
  return segments;
}

} // namespace

// A function of the default target that calls the AVX2 one: GCC would otherwise read a
// target attribute on the definition as a second version of the declared function.
template <OpticalModel M, Interpolation I>
void TransferFunctionPiecesAvx2(const TransferFunctionView& v, const PieceBatch& in, BatchOptics& out)
{
  Pieces<M, I>(v, in, out);
}

template <OpticalModel M, Quadrature R>
std::int64_t TransferFunctionPacketsAvx2(const TransferFunctionView& v,
  const Occupancy<ScalarVolume>* occupancy, double step, double cutoff, const PacketRay* rays,
  std::size_t n, PacketResult* results)
{
  return v.StepEntries ? RegularPackets<M, R>(v, occupancy, step, cutoff, rays, n, results)
                       : Packets<M, R>(v, occupancy, step, cutoff, rays, n, results);
}

template <OpticalModel M, Quadrature R>
std::int64_t ClassifiedPacketsAvx2(const ClassifiedView& v, const Occupancy<ClassifiedVolume>* occupancy,
  double step, double cutoff, const PacketRay* rays, std::size_t n, PacketResult* results)
{
  return RegularPackets<M, R>(v, occupancy, step, cutoff, rays, n, results);
}

#define VO_INSTANTIATE_PACKETS(M, R)                                                               \
  template std::int64_t TransferFunctionPacketsAvx2<OpticalModel::M, Quadrature::R>(               \
    const TransferFunctionView&, const Occupancy<ScalarVolume>*, double, double, const PacketRay*, \
    std::size_t, PacketResult*);
VO_INSTANTIATE_PACKETS(AbsorptionOnly, Midpoint)
VO_INSTANTIATE_PACKETS(AbsorptionOnly, Riemann)
VO_INSTANTIATE_PACKETS(EmissionAbsorption, Midpoint)
VO_INSTANTIATE_PACKETS(EmissionAbsorption, Riemann)
VO_INSTANTIATE_PACKETS(AbsorptionOnly, Preintegrated)
VO_INSTANTIATE_PACKETS(EmissionAbsorption, Preintegrated)
#undef VO_INSTANTIATE_PACKETS

#define VO_INSTANTIATE_CLASSIFIED_PACKETS(M, R)                                                       \
  template std::int64_t ClassifiedPacketsAvx2<OpticalModel::M, Quadrature::R>(const ClassifiedView&, \
    const Occupancy<ClassifiedVolume>*, double, double, const PacketRay*, std::size_t, PacketResult*);
VO_INSTANTIATE_CLASSIFIED_PACKETS(AbsorptionOnly, Midpoint)
VO_INSTANTIATE_CLASSIFIED_PACKETS(AbsorptionOnly, Riemann)
VO_INSTANTIATE_CLASSIFIED_PACKETS(EmissionAbsorption, Midpoint)
VO_INSTANTIATE_CLASSIFIED_PACKETS(EmissionAbsorption, Riemann)
#undef VO_INSTANTIATE_CLASSIFIED_PACKETS

#define VO_INSTANTIATE(M, I)                                                                       \
  template void TransferFunctionPiecesAvx2<OpticalModel::M, Interpolation::I>(                     \
    const TransferFunctionView&, const PieceBatch&, BatchOptics&);
VO_INSTANTIATE(EmissionOnly, Nearest)
VO_INSTANTIATE(EmissionOnly, Trilinear)
VO_INSTANTIATE(AbsorptionOnly, Nearest)
VO_INSTANTIATE(AbsorptionOnly, Trilinear)
VO_INSTANTIATE(EmissionAbsorption, Nearest)
VO_INSTANTIATE(EmissionAbsorption, Trilinear)
#undef VO_INSTANTIATE

#else // no AVX2 path in this build

bool CpuHasAvx2()
{
  return false;
}

#endif

} // namespace detail
} // namespace vo
