// VolumeOptics kernel: a scalar volume on a regular grid, and its interpolants.
#pragma once

#include "vo/Math.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace vo
{

enum class Interpolation
{
  Nearest,
  Trilinear
};

/// Point scalars on an Nx x Ny x Nz grid (x fastest, as in vtkImageData), stored as
/// float, with the affine map from world coordinates to continuous index coordinates
/// (it folds in the volume's placement matrix, the image's direction matrix, spacing and
/// origin). Non-finite voxels are stored as NaN: every interpolant that touches one
/// returns NaN, which the transfer-function lookup reads as empty space.
class ScalarVolume
{
public:
  ScalarVolume() = default;
  ScalarVolume(int nx, int ny, int nz, std::vector<float> values, const Mat4& worldToIndex);

  const int* Dimensions() const { return this->Dims; }
  const Mat4& WorldToIndex() const { return this->W2I; }
  const float* Data() const { return this->Values.data(); }
  bool Empty() const { return this->Values.empty(); }

  /// Range of the finite voxel values; {0, 0} if there are none.
  double RangeMin() const { return this->Min; }
  double RangeMax() const { return this->Max; }
  std::int64_t NonFiniteCount() const { return this->NumNonFinite; }

  /// Empty-space skipping works on blocks of BlockCells^3 cells; each block records the
  /// range of the finite values at its (BlockCells + 1)^3 points and one point beyond,
  /// which bounds every sample (nearest or trilinear) taken inside it, even one whose
  /// position rounds across a face. A block of only NaN has min > max.
  static constexpr int BlockCells = 8;
  const int* BlockCounts() const { return this->Blocks; }
  float BlockMin(std::int64_t b) const { return this->BlockRange[2 * b]; }
  float BlockMax(std::int64_t b) const { return this->BlockRange[2 * b + 1]; }

  /// The closed box [0, N-1]^3 of index space in which the point scalars are defined.
  Vec3 IndexBoxMax() const { return { this->Dims[0] - 1.0, this->Dims[1] - 1.0, this->Dims[2] - 1.0 }; }

  float Value(int i, int j, int k) const { return this->Values[this->Offset(i, j, k)]; }

  /// Nearest point value at continuous index p; p is clamped into the box.
  float SampleNearest(const float p[3]) const
  {
    int idx[3];
    for (int a = 0; a < 3; ++a)
    {
      // Truncation of p + 1/2 rounds to nearest for p >= -1/2, and clamps below.
      idx[a] = Clamp(static_cast<int>(p[a] + 0.5f), 0, this->Dims[a] - 1);
    }
    return this->Value(idx[0], idx[1], idx[2]);
  }

  /// Trilinear interpolation of the 8 points around p, for p inside the box of a volume
  /// with at least two points per axis (what Validate guarantees before rendering);
  /// positions a rounding error outside extrapolate from the border cell.
  float SampleTrilinear(const float p[3]) const
  {
    int i0[3];
    float f[3];
    for (int a = 0; a < 3; ++a)
    {
      // Truncation is floor for p >= 0; a slightly negative p lands in cell 0 too.
      const int c = static_cast<int>(p[a]);
      i0[a] = c < 0 ? 0 : (c > this->Dims[a] - 2 ? this->Dims[a] - 2 : c);
      f[a] = p[a] - static_cast<float>(i0[a]);
    }
    const std::int64_t sy = this->Stride[1], sz = this->Stride[2];
    const float* c = this->Values.data() + this->Offset(i0[0], i0[1], i0[2]);
    const float c00 = Lerp(c[0], c[1], f[0]);
    const float c10 = Lerp(c[sy], c[sy + 1], f[0]);
    const float c01 = Lerp(c[sz], c[sz + 1], f[0]);
    const float c11 = Lerp(c[sz + sy], c[sz + sy + 1], f[0]);
    return Lerp(Lerp(c00, c10, f[1]), Lerp(c01, c11, f[1]), f[2]);
  }

  template <Interpolation I>
  float Sample(const float p[3]) const
  {
    if constexpr (I == Interpolation::Nearest)
    {
      return this->SampleNearest(p);
    }
    else
    {
      return this->SampleTrilinear(p);
    }
  }

private:
  static int Clamp(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
  static float Lerp(float a, float b, float t) { return a + t * (b - a); }
  std::int64_t Offset(int i, int j, int k) const
  {
    return i + this->Stride[1] * j + this->Stride[2] * k;
  }

  void ComputeBlockRanges();

  int Dims[3] = { 0, 0, 0 };
  int Blocks[3] = { 0, 0, 0 };
  std::vector<float> BlockRange; // min, max per block, x fastest
  std::int64_t Stride[3] = { 1, 0, 0 };
  std::vector<float> Values;
  Mat4 W2I;
  double Min = 0, Max = 0;
  std::int64_t NumNonFinite = 0;
};

} // namespace vo
