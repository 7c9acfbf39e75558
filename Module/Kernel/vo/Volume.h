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

  /// The closed box [0, N-1]^3 of index space in which the point scalars are defined.
  Vec3 IndexBoxMax() const { return { this->Dims[0] - 1.0, this->Dims[1] - 1.0, this->Dims[2] - 1.0 }; }

  float Value(int i, int j, int k) const { return this->Values[this->Offset(i, j, k)]; }

  /// Nearest point value at continuous index p; p is clamped into the box.
  float SampleNearest(const float p[3]) const
  {
    int idx[3];
    for (int a = 0; a < 3; ++a)
    {
      const float c = std::floor(p[a] + 0.5f);
      idx[a] = Clamp(static_cast<int>(c), 0, this->Dims[a] - 1);
    }
    return this->Value(idx[0], idx[1], idx[2]);
  }

  /// Trilinear interpolation of the 8 points around p; p is clamped into the box, and an
  /// axis with a single point is constant along that axis.
  float SampleTrilinear(const float p[3]) const
  {
    int i0[3];
    float f[3];
    for (int a = 0; a < 3; ++a)
    {
      const int cellMax = this->Dims[a] > 1 ? this->Dims[a] - 2 : 0;
      const float c = std::floor(p[a]);
      i0[a] = Clamp(static_cast<int>(c), 0, cellMax);
      const float t = p[a] - static_cast<float>(i0[a]);
      f[a] = this->Dims[a] > 1 ? (t < 0.f ? 0.f : (t > 1.f ? 1.f : t)) : 0.f;
    }
    const std::int64_t sx = this->Dims[0] > 1 ? 1 : 0;
    const std::int64_t sy = this->Dims[1] > 1 ? this->Stride[1] : 0;
    const std::int64_t sz = this->Dims[2] > 1 ? this->Stride[2] : 0;
    const float* c = this->Values.data() + this->Offset(i0[0], i0[1], i0[2]);
    const float c00 = Lerp(c[0], c[sx], f[0]);
    const float c10 = Lerp(c[sy], c[sy + sx], f[0]);
    const float c01 = Lerp(c[sz], c[sz + sx], f[0]);
    const float c11 = Lerp(c[sz + sy], c[sz + sy + sx], f[0]);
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

  int Dims[3] = { 0, 0, 0 };
  std::int64_t Stride[3] = { 1, 0, 0 };
  std::vector<float> Values;
  Mat4 W2I;
  double Min = 0, Max = 0;
  std::int64_t NumNonFinite = 0;
};

} // namespace vo
