// VolumeOptics kernel: small linear-algebra types (VTK-free).
//
// Geometry is carried in double precision: ray set-up happens once per pixel, and
// world coordinates of real data (or of absurd inputs such as 1e20) must not lose the
// sub-voxel accuracy that the per-sample code relies on.
#pragma once

#include <array>
#include <cmath>

namespace vo
{

struct Vec3
{
  double x = 0, y = 0, z = 0;

  constexpr Vec3() = default;
  constexpr Vec3(double x_, double y_, double z_)
    : x(x_)
    , y(y_)
    , z(z_)
  {
  }
  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return { a.x + b.x, a.y + b.y, a.z + b.z }; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return { a.x - b.x, a.y - b.y, a.z - b.z }; }
constexpr Vec3 operator*(double s, Vec3 a) { return { s * a.x, s * a.y, s * a.z }; }
constexpr double Dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 Cross(Vec3 a, Vec3 b)
{
  return { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x };
}
inline double Length(Vec3 a) { return std::sqrt(Dot(a, a)); }
inline bool IsFinite(Vec3 a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

/// Row-major 4x4 matrix acting on column vectors (VTK's vtkMatrix4x4 layout).
struct Mat4
{
  std::array<double, 16> m{ 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };

  double operator()(int r, int c) const { return m[4 * r + c]; }
  double& operator()(int r, int c) { return m[4 * r + c]; }

  static Mat4 Identity() { return {}; }
};

Mat4 operator*(const Mat4& a, const Mat4& b);

/// Inverse by cofactors; returns false (and leaves `out` untouched) if singular.
bool Invert(const Mat4& a, Mat4& out);

// Inline: they are in every ray's set-up. (The kernel is built without contraction
// into fused multiply-adds, so the bits do not depend on where they are inlined.)

/// Applies `a` to the homogeneous point (p, 1) and divides by w.
inline Vec3 TransformPoint(const Mat4& a, Vec3 p)
{
  double r[4];
  for (int i = 0; i < 4; ++i)
  {
    r[i] = a(i, 0) * p.x + a(i, 1) * p.y + a(i, 2) * p.z + a(i, 3);
  }
  const double invW = 1.0 / r[3];
  return { r[0] * invW, r[1] * invW, r[2] * invW };
}

/// Applies the linear 3x3 part of `a` to a direction.
inline Vec3 TransformVector(const Mat4& a, Vec3 v)
{
  return { a(0, 0) * v.x + a(0, 1) * v.y + a(0, 2) * v.z,
    a(1, 0) * v.x + a(1, 1) * v.y + a(1, 2) * v.z, a(2, 0) * v.x + a(2, 1) * v.y + a(2, 2) * v.z };
}

/// True if the last row is (0, 0, 0, 1) within rounding: an affine map.
bool IsAffine(const Mat4& a);

} // namespace vo
