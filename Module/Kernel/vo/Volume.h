// VolumeOptics kernel: volumes on a regular grid, and their interpolants.
#pragma once

#include "vo/Math.h"

#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#if defined(__GNUC__) || defined(__clang__)
#define VO_INLINE inline __attribute__((always_inline))
#define VO_INLINE_LAMBDA __attribute__((always_inline))
#else
#define VO_INLINE inline
#define VO_INLINE_LAMBDA
#endif

namespace vo
{

enum class Interpolation
{
  Nearest,
  Trilinear
};

/// C float components per point on an Nx x Ny x Nz grid (x fastest, as in vtkImageData),
/// with the affine map from world coordinates to continuous index coordinates (it folds
/// in the volume's placement matrix, the image's direction matrix, spacing and origin).
///
/// Two kinds are used: ScalarVolume (C = 1, the field f that transfer functions
/// classify) and ClassifiedVolume (C = 4, Levoy's pre-classified voxels stored as
/// opacity-weighted colour and opacity, (alpha r, alpha g, alpha b, alpha), so that
/// interpolation weights colours by opacity). A point with any non-finite component is
/// stored as NaN in all of them: every interpolant that touches it returns NaN, which
/// the renderer reads as empty space. A classified point with colour but no positive
/// opacity is stored as vacuum (all zero): every rule and empty-space skipping then agree
/// on it.
template <int C>
class GridVolume
{
public:
  static constexpr int Components = C;

  GridVolume() = default;
  /// Owns `values` (C per point, x fastest).
  GridVolume(int nx, int ny, int nz, std::vector<float> values, const Mat4& worldToIndex);
  /// Reads `values` in place: the caller keeps them alive and unchanged while this volume
  /// (or a copy of it) is used. If any point is non-finite, the volume keeps a sanitised
  /// copy instead (see the class comment), so bad voxels never reach an interpolant.
  GridVolume(int nx, int ny, int nz, const float* values, const Mat4& worldToIndex);
  GridVolume(const GridVolume&) = delete; // a copy would point into the original's storage
  GridVolume& operator=(const GridVolume&) = delete;
  GridVolume(GridVolume&&) = default; // a moved vector keeps its buffer: the view stays valid
  GridVolume& operator=(GridVolume&&) = default;

  /// Places the same values elsewhere in the world (a moved vtkVolume): nothing is copied
  /// and the block ranges stay, since they do not depend on the placement.
  void SetWorldToIndex(const Mat4& worldToIndex) { this->W2I = worldToIndex; }
  /// Whether the values are read from the caller's buffer (no copy was made).
  bool ReadsInPlace() const { return this->Values.empty() && this->Ptr; }

  const int* Dimensions() const { return this->Dims; }
  const Mat4& WorldToIndex() const { return this->W2I; }
  const float* Data() const { return this->Ptr; }
  bool Empty() const { return !this->Ptr; }

  /// Range of the last component (the scalar, or the opacity) over finite points;
  /// {0, 0} if there are none.
  double RangeMin() const { return this->Min; }
  double RangeMax() const { return this->Max; }
  std::int64_t NonFiniteCount() const { return this->NumNonFinite; }

  /// Empty-space skipping works on blocks of BlockCells^3 cells; each block records the
  /// range of the last component at its (BlockCells + 1)^3 points and one point beyond,
  /// which bounds every sample (nearest or trilinear) taken inside it, even one whose
  /// position rounds across a face. A block of only NaN has min > max.
  static constexpr int BlockCells = 8;
  const int* BlockCounts() const { return this->Blocks; }
  float BlockMin(std::int64_t b) const { return this->BlockRange[2 * b]; }
  float BlockMax(std::int64_t b) const { return this->BlockRange[2 * b + 1]; }

  /// The closed box [0, N-1]^3 of index space in which the point values are defined.
  Vec3 IndexBoxMax() const { return { this->Dims[0] - 1.0, this->Dims[1] - 1.0, this->Dims[2] - 1.0 }; }

  const float* Point(int i, int j, int k) const { return this->Ptr + C * this->Offset(i, j, k); }
  float Value(int i, int j, int k) const { return this->Point(i, j, k)[C - 1]; }

  /// Nearest point at continuous index p; p is clamped into the box.
  VO_INLINE void SampleNearest(const float p[3], float out[C]) const
  {
    int idx[3];
    for (int a = 0; a < 3; ++a)
    {
      // Truncation of p + 1/2 rounds to nearest for p >= -1/2, and clamps below.
      idx[a] = Clamp(static_cast<int>(p[a] + 0.5f), 0, this->Dims[a] - 1);
    }
    const float* v = this->Point(idx[0], idx[1], idx[2]);
    for (int c = 0; c < C; ++c)
    {
      out[c] = v[c];
    }
  }

  /// The corner layout of the AVX2 path: for every point (i, j, k) its own value and those
  /// of (i, j+1, k), (i, j, k+1) and (i, j+1, k+1) as int16 (zero beyond the grid), so
  /// that the eight corners of cell (i, j, k) are the 16 bytes at
  /// CornerQuads() + 4 * (i + Nx j + Nx Ny k): one 128-bit load, one cache line, where the
  /// float grid needs four. Exact (the same floats after conversion) only for volumes whose
  /// values are all integers in the int16 range, such as CT and 8- or 16-bit data: null for
  /// any other volume, and for C > 1. Built on first use, once (thread-safe); it takes 8
  /// bytes per point, twice the float volume's memory.
  const std::int16_t* CornerQuads() const;

  /// SampleTrilinear of a one-component volume read from its CornerQuads() `quads`: the
  /// same operations on the same floats, so the same bits, from one cache line.
  VO_INLINE float TrilinearFromCorners(const std::int16_t* quads, const float p[3]) const
  {
    int i0[3];
    float f[3];
    for (int a = 0; a < 3; ++a)
    {
      const int c = static_cast<int>(p[a]); // as in Trilinear()
      i0[a] = c > this->Dims[a] - 2 ? this->Dims[a] - 2 : c;
      f[a] = p[a] - static_cast<float>(i0[a]);
    }
    const std::int16_t* q = quads + 4 * this->Offset(i0[0], i0[1], i0[2]);
    const float c00 = Lerp(q[0], q[4], f[0]), c10 = Lerp(q[1], q[5], f[0]);
    const float c01 = Lerp(q[2], q[6], f[0]), c11 = Lerp(q[3], q[7], f[0]);
    return Lerp(Lerp(c00, c10, f[1]), Lerp(c01, c11, f[1]), f[2]);
  }

  /// Whether values span more than FLT_MAX (e.g. -3e38 next to 3e38), so that the
  /// difference b - a in a linear interpolation would overflow float (and 0 * inf give
  /// NaN): such volumes interpolate halved values and double the result, which is exact
  /// scaling and stays finite (up to a last-ulp overflow to +-inf, which every caller
  /// clamps).
  bool InterpolatesHalved() const { return this->Halved; }

  /// Trilinear interpolation of the 8 points around p, for p inside the box of a volume
  /// with at least two points per axis (what Validate guarantees before rendering);
  /// positions a rounding error outside (p > -1 on every axis) extrapolate from the
  /// border cell.
  VO_INLINE void SampleTrilinear(const float p[3], float out[C]) const
  {
    if (this->Halved)
    {
      this->Trilinear<true>(p, out);
    }
    else
    {
      this->Trilinear<false>(p, out);
    }
  }

  template <Interpolation I>
  VO_INLINE void Sample(const float p[3], float out[C]) const
  {
    if constexpr (I == Interpolation::Nearest)
    {
      this->SampleNearest(p, out);
    }
    else
    {
      this->SampleTrilinear(p, out);
    }
  }

  /// The interpolated value of a one-component volume.
  template <Interpolation I>
  VO_INLINE float Scalar(const float p[3]) const
  {
    static_assert(C == 1, "Scalar() is for one-component volumes");
    float v;
    this->Sample<I>(p, &v);
    return v;
  }

private:
  template <bool Halve>
  VO_INLINE void Trilinear(const float p[3], float out[C]) const
  {
    int i0[3];
    float f[3];
    for (int a = 0; a < 3; ++a)
    {
      // Truncation is floor for p >= 0, and p > -1 (a clipped ray's rounding) lands in
      // cell 0 too, so only the upper end needs clamping.
      const int c = static_cast<int>(p[a]);
      i0[a] = c > this->Dims[a] - 2 ? this->Dims[a] - 2 : c;
      f[a] = p[a] - static_cast<float>(i0[a]);
    }
    const std::int64_t sx = C, sy = C * this->Stride[1], sz = C * this->Stride[2];
    const float* v = this->Point(i0[0], i0[1], i0[2]);
    for (int c = 0; c < C; ++c)
    {
      const float* q = v + c;
      auto at = [q](std::int64_t o) { return Halve ? q[o] * 0.5f : q[o]; };
      const float c00 = Lerp(at(0), at(sx), f[0]);
      const float c10 = Lerp(at(sy), at(sy + sx), f[0]);
      const float c01 = Lerp(at(sz), at(sz + sx), f[0]);
      const float c11 = Lerp(at(sz + sy), at(sz + sy + sx), f[0]);
      const float r = Lerp(Lerp(c00, c10, f[1]), Lerp(c01, c11, f[1]), f[2]);
      out[c] = Halve ? r * 2.f : r;
    }
  }

  static int Clamp(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
  static float Lerp(float a, float b, float t) { return a + t * (b - a); }
  std::int64_t Offset(int i, int j, int k) const
  {
    return i + this->Stride[1] * j + this->Stride[2] * k;
  }
  void SetDimensions(int nx, int ny, int nz);
  /// Replaces non-finite points of the owned values by NaN, counts them, finds the range.
  void SanitiseOwnedValues();
  void ComputeBlockRanges();
  /// Sets Halved from the spread of all finite components.
  void ComputeInterpolationMode();

  int Dims[3] = { 0, 0, 0 };
  std::int64_t Stride[3] = { 1, 0, 0 };
  int Blocks[3] = { 0, 0, 0 };
  std::vector<float> Values; // owned storage; empty when reading the caller's buffer
  const float* Ptr = nullptr; // the values read: Values.data() or the caller's buffer
  std::vector<float> BlockRange; // min, max per block, x fastest
  Mat4 W2I;
  double Min = 0, Max = 0;
  std::int64_t NumNonFinite = 0;
  bool Halved = false;
  struct CornerCache
  {
    std::once_flag Once;
    std::vector<std::int16_t> Quads; // empty: the volume is not int16-exact
  };
  // Behind a pointer: once_flag cannot move, the volume can. Rebuilt by no setter (the
  // values never change after construction).
  std::unique_ptr<CornerCache> Corners = std::make_unique<CornerCache>();
};

using ScalarVolume = GridVolume<1>;
using ClassifiedVolume = GridVolume<4>;

/// A bound on every colour the renderer reads from a classified volume, i.e. on the
/// radiance any part of it can send along a ray (early termination): the largest
/// max(alpha C, 0) / min(alpha, 1) over finite points, which also bounds every
/// interpolated colour (finite: points without positive opacity are stored as vacuum).
/// Non-finite points are empty space and count for nothing.
double MaxUnweightedColour(const ClassifiedVolume& volume);

extern template class GridVolume<1>;
extern template class GridVolume<4>;

} // namespace vo
