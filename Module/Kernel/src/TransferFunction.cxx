#include "vo/TransferFunction.h"

#include <algorithm>
#include <cfloat>

namespace vo
{

namespace
{
double Finite(double v)
{
  return std::isfinite(v) ? v : 0.0;
}
}

TableCoordinateMap TableCoordinateMap::Of(double lo, double hi, int n)
{
  TableCoordinateMap map;
  map.Last = static_cast<float>(std::max(n - 1, 0));
  // Scalars are floats: table ends beyond the float range are moved to its ends.
  lo = std::clamp(lo, -static_cast<double>(FLT_MAX), static_cast<double>(FLT_MAX));
  hi = std::clamp(hi, -static_cast<double>(FLT_MAX), static_cast<double>(FLT_MAX));
  if (!(hi > lo) || n < 2)
  {
    return map; // constant: Prescale = Scale = 0, every scalar at entry 0, NaN stays NaN
  }
  const double last = n - 1;
  const double width = hi - lo; // <= 2 FLT_MAX: finite in double
  const double scale = last / width;
  if (width <= 0.5 * FLT_MAX && scale >= FLT_MIN && scale <= FLT_MAX)
  {
    // The plain float formula (s - lo) * scale: s - lo cannot overflow for s in [lo, hi].
    map.Prescale = 1.f;
    map.Origin = static_cast<float>(lo);
    map.Scale = static_cast<float>(scale);
    return map;
  }
  // A power of two 2^p that brings the width into [1, 2), within the normal float range
  // [2^-126, 2^127]; for a width below 2^-127 (denormal: no float lies strictly inside
  // most such ranges) the scale may then exceed FLT_MAX and is saturated, making the map
  // a step at lo.
  int e = 0;
  std::frexp(width, &e); // width = m 2^e, m in [0.5, 1)
  const int p = std::clamp(1 - e, -126, 127);
  const double prescale = std::ldexp(1.0, p);
  map.Prescale = static_cast<float>(prescale);
  // |lo| 2^p <= 2^53 (hi > lo in double) or <= FLT_MAX 2^-126: finite in float.
  map.Origin = static_cast<float>(lo * prescale);
  map.Scale = static_cast<float>(std::min(last / (width * prescale), static_cast<double>(FLT_MAX)));
  return map;
}

TransferFunctionTable::TransferFunctionTable(double lo, double hi,
  const std::vector<double>& opacity, const std::vector<double>& rgb, double unitDistance)
  : RangeLo(lo)
  , RangeHi(hi)
  , Unit(unitDistance)
{
  const int given = static_cast<int>(opacity.size());
  const int n = given == 1 ? 2 : given;
  this->Medium.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const int j = std::min(i, given - 1);
    const double alpha = std::clamp(Finite(opacity[j]), 0.0, 1.0);
    const double depthPerUnit =
      alpha >= 1.0 ? OpaqueOpticalDepth : std::min(-std::log1p(-alpha), OpaqueOpticalDepth);
    MediumSample& m = this->Medium[i];
    m.Extinction = SaturatedFloat(depthPerUnit / unitDistance);
    m.Glow = SaturatedFloat(alpha / unitDistance);
    for (int c = 0; c < 3; ++c)
    {
      m.Color[c] = SaturatedFloat(std::max(Finite(rgb[3 * j + c]), 0.0));
    }
  }
  // Interpolation reads entry i + 1 with entry i: a colour counts if it or a neighbour
  // absorbs.
  for (int i = 0; i < n; ++i)
  {
    const bool read = this->Medium[i].Extinction > 0.f ||
      (i > 0 && this->Medium[i - 1].Extinction > 0.f) ||
      (i + 1 < n && this->Medium[i + 1].Extinction > 0.f);
    for (int c = 0; read && c < 3; ++c)
    {
      this->MaxRadiance = std::max(this->MaxRadiance, this->Medium[i].Color[c]);
    }
  }
  this->Map = TableCoordinateMap::Of(lo, hi, n);
  this->Integrals.resize(n);
  for (int i = 0; i + 1 < n; ++i)
  {
    this->Integrals[i + 1] = this->Integrals[i].Plus(this->Medium[i], this->Medium[i + 1], 1.0);
  }
  this->Depths.resize(n);
  for (int i = 0; i < n; ++i)
  {
    this->Depths[i] = this->Integrals[i].Depth;
  }
}

namespace
{
/// The distance v >= 0 over which a linear extinction starting at s0 >= 0 with slope ds
/// (per unit of v, s0 + ds v >= 0 where used) accumulates depth r >= 0: the
/// cancellation-free root of s0 v + ds v^2 / 2 = r.
double DistanceForDepth(double s0, double ds, double r)
{
  const double denominator = s0 + std::sqrt(std::max(s0 * s0 + 2.0 * ds * r, 0.0));
  return denominator > 0 ? 2.0 * r / denominator : 0.0;
}
}

double TransferFunctionTable::CoordinateAfterDepth(double start, double depth, bool forward, double limit) const
{
  const int n = this->Size();
  const double last = n - 1;
  start = std::clamp(start, 0.0, last);
  if (!(depth > 0))
  {
    return start;
  }
  if (forward)
  {
    const int i0 = std::min(static_cast<int>(start), n - 2);
    const double inEntry = this->IntegralBetween(start, i0 + 1, IntegralFields::Depth).Depth;
    const MediumSample &a = this->Medium[i0], &b = this->Medium[i0 + 1];
    const double ds = static_cast<double>(b.Extinction) - a.Extinction;
    if (depth <= inEntry)
    {
      const double s0 = a.Extinction + (start - i0) * ds;
      return std::min(start + DistanceForDepth(s0, ds, depth), static_cast<double>(i0 + 1));
    }
    const double target = this->Depths[i0 + 1] + (depth - inEntry);
    if (!(target < this->Depths[n - 1]))
    {
      return last;
    }
    // The entry j > i0 with Depths[j] <= target < Depths[j + 1].
    // Entries past ceil(limit) hold no answer the caller keeps: not searched.
    const auto end = this->Depths.begin() +
      static_cast<std::ptrdiff_t>(std::clamp(std::ceil(limit) + 1, static_cast<double>(i0 + 2), static_cast<double>(n)));
    auto above = std::upper_bound(this->Depths.begin() + i0 + 1, end, target);
    const int j = static_cast<int>(above - this->Depths.begin()) - 1;
    const MediumSample &ja = this->Medium[j], &jb = this->Medium[j + 1];
    const double v = DistanceForDepth(
      ja.Extinction, static_cast<double>(jb.Extinction) - ja.Extinction, target - this->Depths[j]);
    return std::min(j + v, static_cast<double>(j + 1));
  }
  const int i0 = std::clamp(static_cast<int>(std::ceil(start)) - 1, 0, n - 2);
  const double inEntry = this->IntegralBetween(i0, start, IntegralFields::Depth).Depth;
  const MediumSample &a = this->Medium[i0], &b = this->Medium[i0 + 1];
  const double ds = static_cast<double>(b.Extinction) - a.Extinction;
  if (depth <= inEntry)
  {
    const double s0 = a.Extinction + (start - i0) * ds;
    return std::max(start - DistanceForDepth(s0, -ds, depth), static_cast<double>(i0));
  }
  const double target = this->Depths[i0] - (depth - inEntry);
  if (!(target > 0))
  {
    return 0.0;
  }
  // The entry j < i0 with Depths[j] < target <= Depths[j + 1].
  const auto begin = this->Depths.begin() +
    static_cast<std::ptrdiff_t>(std::clamp(std::floor(limit), 0.0, static_cast<double>(i0)));
  auto atOrAbove = std::lower_bound(begin, this->Depths.begin() + i0 + 1, target);
  const int j = std::max(static_cast<int>(atOrAbove - this->Depths.begin()) - 1, 0);
  const MediumSample &ja = this->Medium[j], &jb = this->Medium[j + 1];
  const double v = DistanceForDepth(
    jb.Extinction, static_cast<double>(ja.Extinction) - jb.Extinction, this->Depths[j + 1] - target);
  return std::max(j + 1 - v, static_cast<double>(j));
}

} // namespace vo
