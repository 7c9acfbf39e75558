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
}

} // namespace vo
