// VolumeOptics kernel (internal): the majorant grid of the scattering models -- per block of
// the volume, an upper bound on the extinction sigma_t (per world unit) anywhere in it, and
// a walk over the blocks a ray crosses. Delta tracking is unbiased only with a majorant
// that is never below sigma_t; the proof is at MajorantGrid's constructor.
#pragma once

#include "vo/TransferFunction.h"
#include "vo/Volume.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vo
{
namespace detail
{

/// The smallest float >= v (v >= 0 finite; FLT_MAX beyond the float range).
inline float FloatAtLeast(double v)
{
  constexpr double largest = 3.4028234663852886e38;
  if (!(v < largest))
  {
    return static_cast<float>(largest);
  }
  float f = static_cast<float>(v);
  return f < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

/// Per block of ScalarVolume::BlockCells^3 cells (the volume's empty-space blocks), the
/// majorant mu >= sigma_t of every sample the renderer can take in the block.
class MajorantGrid
{
public:
  static constexpr double BlockSize = ScalarVolume::BlockCells; ///< index units

  /// Why mu >= sigma_t (for either interpolant):
  /// 1. The volume's block range [lo, hi] covers every point a sample in the block (or
  ///    rounded one point across its faces) interpolates (Volume.h). Trilinear
  ///    interpolation is three nested float lerps a + t (b - a), t in [0, 1]; each returns
  ///    a value within 3 u max(|a|, |b|) of [min(a, b), max(a, b)] (u = 2^-24: one rounding
  ///    each of b - a, the product and the sum), so the sample s is within 9 u M (1 + 9u) <
  ///    2^-20 M of [lo, hi], M = max(|lo|, |hi|); halved interpolation scales by exact powers
  ///    of two. So s lies in [lo', hi'] = [lo, hi] widened by 2^-20 M.
  /// 2. The TF coordinate x(s) = clamp((s P - O) S) uses P, S >= 0: each float operation
  ///    is monotone non-decreasing, so x(s) lies in [x(lo'), x(hi')], and the lookup
  ///    interpolates between entries i and i + 1 with i in [i(lo'), i(hi')].
  /// 3. The interpolated extinction a + w (b - a), w in [0, 1], of entries a, b >= 0 is at
  ///    most max(a, b) (1 + u)^3 (as in 1., with a, b >= 0 and no cancellation below a).
  /// So mu = max of the entries i(lo') .. i(hi') + 1, times 1 + 2^-20 > (1 + u)^3, rounded up
  /// to float, bounds sigma_t. NaN samples are vacuum (sigma_t = 0), and a block of only
  /// NaN points (lo > hi) gets mu = 0.
  MajorantGrid(const ScalarVolume& volume, const TransferFunctionTable& tf)
  {
    const int* nb = volume.BlockCounts();
    for (int a = 0; a < 3; ++a)
    {
      this->Counts[a] = nb[a];
    }
    const std::int64_t count = static_cast<std::int64_t>(nb[0]) * nb[1] * nb[2];
    this->Mu.assign(count, 0.f);
    const int n = tf.Size();
    for (std::int64_t b = 0; b < count; ++b)
    {
      const double lo = volume.BlockMin(b), hi = volume.BlockMax(b);
      if (!(lo <= hi))
      {
        continue;
      }
      const double margin = std::ldexp(std::max(std::fabs(lo), std::fabs(hi)), -20);
      int first, last;
      float w;
      SplitTableCoordinate(tf.Coordinate(static_cast<float>(std::max(lo - margin, -3.4028234663852886e38))), n, first, w);
      SplitTableCoordinate(tf.Coordinate(static_cast<float>(std::min(hi + margin, 3.4028234663852886e38))), n, last, w);
      float largest = 0.f;
      for (int i = first; i <= last + 1 && i < n; ++i)
      {
        largest = std::max(largest, tf.Entry(i).Extinction);
      }
      const float mu = largest > 0.f ? FloatAtLeast(largest * (1.0 + std::ldexp(1.0, -20))) : 0.f;
      this->Mu[b] = mu;
      this->Largest = std::max(this->Largest, mu);
    }
  }

  const int* BlockCounts() const { return this->Counts; }
  /// mu of block (i, j, k), per world unit.
  float At(int i, int j, int k) const
  {
    return this->Mu[i + static_cast<std::int64_t>(this->Counts[0]) * (j + static_cast<std::int64_t>(this->Counts[1]) * k)];
  }
  /// The block holding index point p (clamped into the grid).
  void BlockOf(const float p[3], int b[3]) const
  {
    for (int a = 0; a < 3; ++a)
    {
      b[a] = std::clamp(static_cast<int>(std::floor(p[a] / BlockSize)), 0, this->Counts[a] - 1);
    }
  }
  float Max() const { return this->Largest; }

private:
  int Counts[3] = { 0, 0, 0 };
  std::vector<float> Mu;
  float Largest = 0.f;
};

/// A majorant that is the same everywhere (a homogeneous bound, or a deliberately wrong
/// one in the tests): the whole ray range is one segment.
struct ConstantMajorant
{
  double Mu = 0; ///< per world unit
};

/// A part [T0, T1] of a ray with majorant Mu (per world unit) over all of it.
struct MajorantSegment
{
  double T0 = 0, T1 = 0, Mu = 0;
};

/// The segments of a ray range [t0, t1] (o + t d in index space, t in world units) over
/// the blocks of a majorant grid, in ray order, produced lazily by a 3-D DDA; adjacent
/// blocks with the same majorant are merged.
class MajorantSegments
{
public:
  MajorantSegments(const MajorantGrid& grid, Vec3 o, Vec3 d, double t0, double t1)
    : Grid(&grid)
    , O(o)
    , D(d)
    , T(t0)
    , TEnd(t1)
  {
    const int* nb = grid.BlockCounts();
    this->StepsLeft = nb[0] + nb[1] + nb[2] + 3;
    const double mid = t0 < t1 ? t0 + 1e-9 * (t1 - t0) : t0; // inside the range, off a face
    for (int a = 0; a < 3; ++a)
    {
      const double p = o[a] + mid * d[a];
      this->B[a] = std::clamp(static_cast<int>(std::floor(p / MajorantGrid::BlockSize)), 0, nb[a] - 1);
      this->Step[a] = d[a] > 0 ? 1 : (d[a] < 0 ? -1 : 0);
      this->Exit[a] = this->Step[a] == 0 ? std::numeric_limits<double>::infinity() : this->FaceT(a);
    }
  }
  MajorantSegments(const ConstantMajorant& mu, Vec3, Vec3, double t0, double t1)
    : T(t0)
    , TEnd(t1)
    , ConstantMu(mu.Mu)
  {
  }

  bool Next(MajorantSegment& out)
  {
    if (!(this->T < this->TEnd))
    {
      return false;
    }
    if (!this->Grid)
    {
      out = { this->T, this->TEnd, this->ConstantMu };
      this->T = this->TEnd;
      return true;
    }
    out.T0 = this->T;
    out.Mu = this->Grid->At(this->B[0], this->B[1], this->B[2]);
    while (true)
    {
      const int a = this->Exit[0] < this->Exit[1] ? (this->Exit[0] < this->Exit[2] ? 0 : 2)
                                                  : (this->Exit[1] < this->Exit[2] ? 1 : 2);
      const double leave = std::min(this->Exit[a], this->TEnd);
      this->T = std::max(leave, this->T);
      const int* nb = this->Grid->BlockCounts();
      this->B[a] += this->Step[a];
      if (this->T >= this->TEnd || --this->StepsLeft <= 0 || this->B[a] < 0 || this->B[a] >= nb[a])
      {
        this->T = this->TEnd; // the rest of the range is in this (border) block
        break;
      }
      this->Exit[a] = this->FaceT(a);
      if (this->Grid->At(this->B[0], this->B[1], this->B[2]) != out.Mu)
      {
        break;
      }
    }
    out.T1 = this->T;
    return true;
  }

private:
  /// Where the ray leaves block B along axis a, computed from the origin.
  double FaceT(int a) const
  {
    const double face = (this->Step[a] > 0 ? this->B[a] + 1 : this->B[a]) * MajorantGrid::BlockSize;
    return (face - this->O[a]) / this->D[a];
  }

  const MajorantGrid* Grid = nullptr;
  Vec3 O, D;
  double T, TEnd;
  double ConstantMu = 0;
  int B[3] = { 0, 0, 0 }, Step[3] = { 0, 0, 0 };
  double Exit[3] = { 0, 0, 0 };
  int StepsLeft = 0;
};

} // namespace detail
} // namespace vo

namespace vo
{
namespace detail
{

/// A part [T0, T1] of a ray's parameter range (world units along a unit direction).
struct RayRange
{
  double T0, T1;
};

/// The one tracking primitive of the Monte Carlo integrators (pbrt-v4's SampleT_maj shape):
/// tentative collisions along `ranges` of the ray o + t d (index space, t in world units),
/// exponentially distributed against the majorant of each segment, in ray order; at each,
/// collide(t, mu) is called and tracking stops if it returns false. Returns whether the
/// ray got through (no call returned false). The majorant may be a MajorantGrid or a
/// ConstantMajorant. Free paths restart at each segment's start: the exponential
/// distribution is memoryless, so this samples the same process as one long walk.
template <class Majorant, class Random, class Collide>
bool TrackMajorant(const Majorant& majorant, Vec3 o, Vec3 d, const std::vector<RayRange>& ranges,
  Random& random, Collide&& collide)
{
  for (const RayRange& r : ranges)
  {
    MajorantSegments segments(majorant, o, d, r.T0, r.T1);
    for (MajorantSegment s; segments.Next(s);)
    {
      if (!(s.Mu > 0))
      {
        continue; // no medium here (mu = 0 bounds sigma_t = 0)
      }
      for (double t = s.T0;;)
      {
        t -= std::log1p(-random.Next()) / s.Mu; // an exponential free path, mean 1 / mu
        if (!(t < s.T1))
        {
          break;
        }
        if (!collide(t, s.Mu))
        {
          return false;
        }
      }
    }
  }
  return true;
}

/// Delta (Woodcock) tracking: the distance to the first real collision, sampled with
/// density sigma_t(t) T(t) (unbiased for mu >= sigma_t everywhere); +inf if the ray gets
/// through, which happens with probability T = exp(-integral of sigma_t).
/// sigmaAt(t) is the extinction at parameter t, per world unit.
template <class Majorant, class Random, class SigmaAt>
double DeltaTrack(const Majorant& majorant, Vec3 o, Vec3 d, const std::vector<RayRange>& ranges,
  Random& random, SigmaAt&& sigmaAt)
{
  double hit = std::numeric_limits<double>::infinity();
  TrackMajorant(majorant, o, d, ranges, random, [&](double t, double mu) {
    if (random.Next() * mu < sigmaAt(t))
    {
      hit = t;
      return false; // a real collision
    }
    return true; // a null collision: on through
  });
  return hit;
}

/// Ratio tracking: an unbiased estimate of the transmittance T, the product of
/// (1 - sigma_t / mu) over tentative collisions. Unbiased for any mu > 0 (a mu below
/// sigma_t gives negative factors and a large variance, never a bias). Once the estimate
/// is below 1/16 in magnitude, Russian roulette ends it with probability 1/2 per
/// collision and doubles the survivors (unbiased, bounds the work in dense media).
template <class Majorant, class Random, class SigmaAt>
double RatioTrack(const Majorant& majorant, Vec3 o, Vec3 d, const std::vector<RayRange>& ranges,
  Random& random, SigmaAt&& sigmaAt)
{
  double transmittance = 1.0;
  TrackMajorant(majorant, o, d, ranges, random, [&](double t, double mu) {
    transmittance *= 1.0 - sigmaAt(t) / mu;
    if (std::fabs(transmittance) < 1.0 / 16.0)
    {
      if (random.Next() < 0.5)
      {
        transmittance = 0.0;
        return false;
      }
      transmittance *= 2.0;
    }
    return true;
  });
  return transmittance;
}

} // namespace detail
} // namespace vo
