#include "vo/Volume.h"

#include <limits>
#include <utility>

namespace vo
{

ScalarVolume::ScalarVolume(
  int nx, int ny, int nz, std::vector<float> values, const Mat4& worldToIndex)
  : Values(std::move(values))
  , W2I(worldToIndex)
{
  this->Dims[0] = nx;
  this->Dims[1] = ny;
  this->Dims[2] = nz;
  this->Stride[1] = nx;
  this->Stride[2] = static_cast<std::int64_t>(nx) * ny;

  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (float& v : this->Values)
  {
    if (!std::isfinite(v))
    {
      // One representation for every bad voxel, so a single NaN test covers Inf too.
      v = std::numeric_limits<float>::quiet_NaN();
      ++this->NumNonFinite;
      continue;
    }
    lo = v < lo ? v : lo;
    hi = v > hi ? v : hi;
  }
  if (lo <= hi)
  {
    this->Min = lo;
    this->Max = hi;
  }
}

} // namespace vo
