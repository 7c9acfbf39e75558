#include "vo/Volume.h"

#include <algorithm>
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
  this->ComputeBlockRanges();
}

void ScalarVolume::ComputeBlockRanges()
{
  for (int a = 0; a < 3; ++a)
  {
    const int cells = this->Dims[a] > 1 ? this->Dims[a] - 1 : 1;
    this->Blocks[a] = (cells + BlockCells - 1) / BlockCells;
  }
  const std::int64_t nb = static_cast<std::int64_t>(this->Blocks[0]) * this->Blocks[1] * this->Blocks[2];
  this->BlockRange.assign(2 * nb, 0.f);
  if (this->Values.empty())
  {
    return;
  }
  const float inf = std::numeric_limits<float>::infinity();
  for (int bk = 0; bk < this->Blocks[2]; ++bk)
  {
    for (int bj = 0; bj < this->Blocks[1]; ++bj)
    {
      for (int bi = 0; bi < this->Blocks[0]; ++bi)
      {
        float lo = inf, hi = -inf;
        const int b[3] = { bi, bj, bk };
        int first[3], last[3];
        // One point of margin beyond the block's own (BlockCells + 1)^3 points, so that a
        // sample whose float position rounds across the block face is still bounded.
        for (int a = 0; a < 3; ++a)
        {
          first[a] = std::max(b[a] * BlockCells - 1, 0);
          last[a] = std::min(b[a] * BlockCells + BlockCells + 1, this->Dims[a] - 1);
        }
        for (int k = first[2]; k <= last[2]; ++k)
        {
          for (int j = first[1]; j <= last[1]; ++j)
          {
            const float* row = this->Values.data() + this->Offset(0, j, k);
            for (int i = first[0]; i <= last[0]; ++i)
            {
              const float v = row[i];
              lo = v < lo ? v : lo; // NaN compares false: ignored
              hi = v > hi ? v : hi;
            }
          }
        }
        const std::int64_t id = bi + static_cast<std::int64_t>(this->Blocks[0]) * (bj + static_cast<std::int64_t>(this->Blocks[1]) * bk);
        this->BlockRange[2 * id] = lo;
        this->BlockRange[2 * id + 1] = hi;
      }
    }
  }
}

} // namespace vo
