// VolumeOptics kernel: central-difference gradients of point scalars on a regular grid,
// in world units (VTK-free).
#pragma once

#include "vo/Math.h"

#include <cmath>
#include <cstdint>

namespace vo
{

/// A non-owning view of point scalars on an Nx x Ny x Nz grid (x fastest, as in
/// vtkImageData), placed in the world by the affine map IndexToWorld (the image's
/// origin, direction matrix and spacing folded together: x = A i + o). Non-finite values
/// are allowed; they are "bad", and every output whose stencil touches one gets the
/// defined value stated where that output is computed.
struct GridField
{
  const float* Values = nullptr;
  int Dims[3] = { 0, 0, 0 };
  Mat4 IndexToWorld;

  std::int64_t NumberOfPoints() const
  {
    return static_cast<std::int64_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2];
  }
};

/// Central differences in index space, mapped to a world-space gradient.
///
/// With x = A i + o, a field f has index-space derivatives d = A^T grad f, so
/// grad f = A^-T d: the inverse transpose of the linear part maps index differences to
/// the world gradient. This is exact for any field linear in world coordinates, whatever
/// the spacing and the rotation. Interior points use (f[i+1] - f[i-1]) / 2, border points
/// the one-sided difference, and an axis with a single point gives d = 0 along it (the
/// derivative along that axis' world direction, A e_a . grad f = d_a, is then 0: nothing
/// is known about it).
///
/// The stencil of a point is the point itself and the neighbours its differences use;
/// if any value in it is not finite, the gradient there is undefined and At() returns
/// false with g = 0. Differences are taken in double, so no float overflow can occur.
class GradientOperator
{
public:
  GradientOperator() = default;
  /// An operator for `field`; Valid() is false if the linear part of IndexToWorld is
  /// singular, not affine or not finite, or if its inverse is not finite. Any finite
  /// spacing whose inverse is finite is valid (the determinant may lie outside the
  /// double range: each axis is scaled by a power of 2 first).
  explicit GradientOperator(const GridField& field);

  bool Valid() const { return this->IsValid; }
  const GridField& Field() const { return this->F; }
  /// Row-major A^-T: world gradient = InverseTranspose() * index-space differences.
  const double* InverseTranspose() const { return this->InvT; }

  std::int64_t Offset(int i, int j, int k) const
  {
    return i + this->Stride[1] * j + this->Stride[2] * k;
  }

  /// The world gradient (scalar units per world length) at point (i, j, k). Returns
  /// false, with g = 0, if a value of the stencil is not finite; requires Valid(). A
  /// gradient beyond the double range (finite values, a spacing near 1e-300) is returned
  /// scaled, the gradient being g 2^exponent, if `exponent` is given (else false and
  /// g = 0); exponent is left alone otherwise.
  bool At(int i, int j, int k, double g[3], int* exponent = nullptr) const
  {
    const float* p = this->F.Values + this->Offset(i, j, k);
    const double c = *p;
    const int idx[3] = { i, j, k };
    if (i > 0 && j > 0 && k > 0 && i < this->F.Dims[0] - 1 && j < this->F.Dims[1] - 1 &&
      k < this->F.Dims[2] - 1)
    {
      return this->AtInterior(this->Offset(i, j, k), g, exponent);
    }
    double d[3];
    for (int a = 0; a < 3; ++a)
    {
      const int n = this->F.Dims[a];
      const std::int64_t s = this->Stride[a];
      if (n < 2)
      {
        d[a] = 0.0;
      }
      else if (idx[a] == 0)
      {
        d[a] = static_cast<double>(p[s]) - c;
      }
      else if (idx[a] == n - 1)
      {
        d[a] = c - static_cast<double>(p[-s]);
      }
      else
      {
        d[a] = 0.5 * (static_cast<double>(p[s]) - static_cast<double>(p[-s]));
      }
    }
    return this->Finish(c, d, g, exponent);
  }

  /// At() for a point with neighbours on both sides along every axis, given by its
  /// offset: the same arithmetic (so the same bits) without the border branches.
  bool AtInterior(std::int64_t offset, double g[3], int* exponent = nullptr) const
  {
    const float* p = this->F.Values + offset;
    const std::int64_t sy = this->Stride[1], sz = this->Stride[2];
    const double d[3] = { 0.5 * (static_cast<double>(p[1]) - static_cast<double>(p[-1])),
      0.5 * (static_cast<double>(p[sy]) - static_cast<double>(p[-sy])),
      0.5 * (static_cast<double>(p[sz]) - static_cast<double>(p[-sz])) };
    return this->Finish(*p, d, g, exponent);
  }

private:
  bool Finish(double c, const double d[3], double g[3], int* exponent) const
  {
    const double* m = this->InvT;
    g[0] = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
    g[1] = m[3] * d[0] + m[4] * d[1] + m[5] * d[2];
    g[2] = m[6] * d[0] + m[7] * d[1] + m[8] * d[2];
    // A non-finite difference makes every component non-finite (0 * inf is NaN), so
    // this one test covers bad neighbours, a bad centre and overflow.
    if (std::isfinite(c) && std::isfinite(g[0]) && std::isfinite(g[1]) && std::isfinite(g[2]))
    {
      return true;
    }
    if (exponent && std::isfinite(c) && std::isfinite(d[0]) && std::isfinite(d[1]) &&
      std::isfinite(d[2]))
    {
      return this->FinishScaled(d, g, *exponent);
    }
    g[0] = g[1] = g[2] = 0.0;
    return false;
  }

  /// The gradient from finite differences whose product with A^-T overflowed: the
  /// differences scaled by a power of 2 to at most 1/4 (exact), so that each row's sum
  /// of three products of at most DBL_MAX / 4 stays finite.
  bool FinishScaled(const double d[3], double g[3], int& exponent) const
  {
    int e = 0;
    std::frexp(std::fmax(std::fabs(d[0]), std::fmax(std::fabs(d[1]), std::fabs(d[2]))), &e);
    exponent = e + 2;
    const double s[3] = { std::ldexp(d[0], -exponent), std::ldexp(d[1], -exponent),
      std::ldexp(d[2], -exponent) };
    const double* m = this->InvT;
    g[0] = m[0] * s[0] + m[1] * s[1] + m[2] * s[2];
    g[1] = m[3] * s[0] + m[4] * s[1] + m[5] * s[2];
    g[2] = m[6] * s[0] + m[7] * s[1] + m[8] * s[2];
    return true;
  }


  GridField F;
  double InvT[9] = { 0, 0, 0, 0, 0, 0, 0, 0, 0 };
  std::int64_t Stride[3] = { 1, 0, 0 };
  bool IsValid = false;
};

/// |g| without overflow or underflow of the squares (|g|^2 leaves the double range for
/// |g| beyond 1e154 or below 1e-154); 0 only for g = 0.
inline double Magnitude(const double g[3])
{
  const double s = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
  // The squares are exact enough unless they overflow or fall into the subnormals.
  if (s > 1e-290 && s < 1e290)
  {
    return std::sqrt(s);
  }
  const double m = std::fmax(std::fabs(g[0]), std::fmax(std::fabs(g[1]), std::fabs(g[2])));
  if (m == 0.0 || !std::isfinite(m))
  {
    return m;
  }
  const double x = g[0] / m, y = g[1] / m, z = g[2] / m;
  return m * std::sqrt(x * x + y * y + z * z);
}

} // namespace vo
