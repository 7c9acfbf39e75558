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

#include <cmath>
#include <cstdint>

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

/// GridVolume<1>::SampleTrilinear for eight positions from the corner layout
/// (GridVolume::CornerQuads): per lane one 128-bit load of the cell's eight int16 corners
/// (exact as floats), an 8 x 8 transpose, then the scalar lerps in the scalar order.
VO_AVX2 __m256 QuadScalar8(const TransferFunctionView& v, const __m256 p[3])
{
  __m256i i0[3];
  __m256 f[3];
  for (int a = 0; a < 3; ++a)
  {
    i0[a] = _mm256_min_epi32(_mm256_cvttps_epi32(p[a]), _mm256_set1_epi32(v.Dims[a] - 2));
    f[a] = _mm256_sub_ps(p[a], _mm256_cvtepi32_ps(i0[a]));
  }
  const __m256i o = _mm256_add_epi32(_mm256_add_epi32(i0[0], _mm256_mullo_epi32(_mm256_set1_epi32(v.StrideY), i0[1])),
    _mm256_mullo_epi32(_mm256_set1_epi32(v.StrideZ), i0[2]));
  alignas(32) std::int32_t offset[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(offset), o);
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

/// The table entries (TransferFunctionView) of eight lanes, transposed: out[f] holds
/// field f of every lane. One aligned load per lane and an 8 x 8 transpose.
VO_AVX2 void LoadEntries(const TransferFunctionView& v, __m256i i, __m256 out[8])
{
  alignas(32) std::int32_t index[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(index), i);
  __m256 r[8];
  for (int l = 0; l < 8; ++l)
  {
    r[l] = _mm256_load_ps(v.Entries + TransferFunctionView::EntryFloats * index[l]);
  }
  Transpose8(r, out);
}

VO_AVX2 __m256d Low(__m256 x)
{
  return _mm256_cvtps_pd(_mm256_castps256_ps128(x));
}
VO_AVX2 __m256d High(__m256 x)
{
  return _mm256_cvtps_pd(_mm256_extractf128_ps(x, 1));
}

/// c0 - x c1.
VO_AVX2 __m256d Term(__m256d x, double c0, double c1)
{
  return _mm256_sub_pd(_mm256_set1_pd(c0), _mm256_mul_pd(x, _mm256_set1_pd(c1)));
}

/// vo::Attenuation for four optical depths: the Estrin series below 1/8, exp() beyond.
VO_AVX2 void Attenuation4(__m256d x, double* transmittance, double* opacity)
{
  const __m256d x2 = _mm256_mul_pd(x, x), x4 = _mm256_mul_pd(x2, x2), x8 = _mm256_mul_pd(x4, x4);
  const __m256d q0 = Term(x, 1.0, 1.0 / 2.0), q1 = Term(x, 1.0 / 6.0, 1.0 / 24.0);
  const __m256d q2 = Term(x, 1.0 / 120.0, 1.0 / 720.0), q3 = Term(x, 1.0 / 5040.0, 1.0 / 40320.0);
  const __m256d q4 = Term(x, 1.0 / 362880.0, 1.0 / 3628800.0);
  const __m256d p = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(q0, _mm256_mul_pd(x2, q1)),
                                    _mm256_mul_pd(x4, _mm256_add_pd(q2, _mm256_mul_pd(x2, q3)))),
    _mm256_mul_pd(x8, q4));
  const __m256d a = _mm256_mul_pd(x, p);
  _mm256_storeu_pd(opacity, a);
  _mm256_storeu_pd(transmittance, _mm256_sub_pd(_mm256_set1_pd(1.0), a));
  int large = _mm256_movemask_pd(_mm256_cmp_pd(x, _mm256_set1_pd(0.125), _CMP_GE_OQ));
  if (large)
  {
    alignas(32) double xs[4];
    _mm256_store_pd(xs, x);
    for (int l = 0; l < 4; ++l, large >>= 1)
    {
      if (large & 1)
      {
        transmittance[l] = std::exp(-xs[l]);
        opacity[l] = 1.0 - transmittance[l];
      }
    }
  }
}

/// SaturatedFloat(double(colour) * weight) for four lanes, stored.
VO_AVX2 void Scale4(__m256d colour, __m256d weight, float* out)
{
  const __m256d v = _mm256_mul_pd(colour, weight);
  // min(v, FLT_MAX) is v < FLT_MAX ? v : FLT_MAX, as in SaturatedFloat.
  _mm_storeu_ps(out, _mm256_cvtpd_ps(_mm256_min_pd(v, _mm256_set1_pd(3.4028234663852886e38))));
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

    // TableCoordinateMap, then SplitTableCoordinate (NaN: empty space).
    const __m256 s = I == Interpolation::Trilinear && v.Quads ? QuadScalar8(v, p)
      : v.HalveValues                                      ? Scalar8<I, true>(v, p)
                                                           : Scalar8<I, false>(v, p);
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

    // The model's density (glow or extinction) and colour: base + w * delta, zero in
    // invalid lanes.
    __m256 entry[8], field[4];
    LoadEntries(v, i, entry);
    for (int f = 0; f < 4; ++f)
    {
      field[f] = _mm256_and_ps(_mm256_add_ps(entry[f], _mm256_mul_ps(w, entry[f + 4])), valid);
    }
    const __m256 density = field[0];
    const __m256* colour = field + 1;
    for (int h = 0; h < 2; ++h) // four doubles at a time
    {
      const int at = g + 4 * h;
      const __m256d depth = _mm256_mul_pd(h == 0 ? Low(density) : High(density), length[h]);
      __m256d weight; // of the colour: glow * length, or the opacity
      if constexpr (M == OpticalModel::EmissionOnly)
      {
        weight = depth;
        _mm256_storeu_pd(out.Transmittance + at, _mm256_set1_pd(1.0));
        _mm256_storeu_pd(out.Opacity + at, _mm256_setzero_pd());
      }
      else
      {
        Attenuation4(depth, out.Transmittance + at, out.Opacity + at);
        weight = _mm256_loadu_pd(out.Opacity + at);
      }
      for (int c = 0; c < 3; ++c)
      {
        if constexpr (M == OpticalModel::AbsorptionOnly)
        {
          _mm_storeu_ps(out.Radiance[c] + at, _mm_setzero_ps());
        }
        else
        {
          Scale4(h == 0 ? Low(colour[c]) : High(colour[c]), weight, out.Radiance[c] + at);
        }
      }
    }
  }
}

} // namespace

// A function of the default target that calls the AVX2 one: GCC would otherwise read a
// target attribute on the definition as a second version of the declared function.
template <OpticalModel M, Interpolation I>
void TransferFunctionPiecesAvx2(const TransferFunctionView& v, const PieceBatch& in, BatchOptics& out)
{
  Pieces<M, I>(v, in, out);
}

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
