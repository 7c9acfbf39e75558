#include "vo/TransferFunction.h"

#include <algorithm>

namespace vo
{

namespace
{
double Finite(double v)
{
  return std::isfinite(v) ? v : 0.0;
}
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
    m.Extinction = static_cast<float>(depthPerUnit / unitDistance);
    m.Glow = static_cast<float>(alpha / unitDistance);
    for (int c = 0; c < 3; ++c)
    {
      m.Color[c] = static_cast<float>(std::max(Finite(rgb[3 * j + c]), 0.0));
      if (m.Extinction > 0.f)
      {
        this->MaxRadiance = std::max(this->MaxRadiance, m.Color[c]);
      }
    }
  }
  this->LoF = static_cast<float>(lo);
  this->InvDelta = (n > 1 && hi > lo) ? static_cast<float>((n - 1) / (hi - lo)) : 0.f;
  this->LastIndex = static_cast<float>(n > 0 ? n - 1 : 0);
}

} // namespace vo
