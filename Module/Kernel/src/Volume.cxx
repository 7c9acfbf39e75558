#include "vo/Volume.h"

#include <algorithm>
#include <limits>
#include <utility>

namespace vo
{

namespace
{
/// Whether a point is stored as the renderer reads it: finite and, for pre-classified
/// voxels (opacity-weighted colour, opacity), without colour where there is no opacity.
/// Such a colour would be read by one rule and not by another (emission for one-sample
/// pieces, vacuum for the trapezoid rule and for empty-space skipping), and no bound on
/// colour / opacity would hold near it; it is vacuum, as its zero opacity says.
template <int C>
bool Canonical(const float* v)
{
  for (int c = 0; c < C; ++c)
  {
    if (!std::isfinite(v[c]))
    {
      return false;
    }
  }
  if constexpr (C == 4)
  {
    return v[3] > 0.f || (v[0] == 0.f && v[1] == 0.f && v[2] == 0.f && v[3] == 0.f);
  }
  return true;
}
}

template <int C>
void GridVolume<C>::SetDimensions(int nx, int ny, int nz)
{
  this->Dims[0] = nx;
  this->Dims[1] = ny;
  this->Dims[2] = nz;
  this->Stride[1] = nx;
  this->Stride[2] = static_cast<std::int64_t>(nx) * ny;
}

template <int C>
GridVolume<C>::GridVolume(
  int nx, int ny, int nz, std::vector<float> values, const Mat4& worldToIndex)
  : Values(std::move(values))
  , W2I(worldToIndex)
{
  this->SetDimensions(nx, ny, nz);
  this->Ptr = this->Values.empty() ? nullptr : this->Values.data();
  this->SanitiseOwnedValues();
  this->ComputeBlockRanges();
  this->ComputeInterpolationMode();
}

template <int C>
GridVolume<C>::GridVolume(int nx, int ny, int nz, const float* values, const Mat4& worldToIndex)
  : W2I(worldToIndex)
{
  this->SetDimensions(nx, ny, nz);
  const std::size_t n = static_cast<std::size_t>(C) * nx * ny * nz;
  if (!values || n == 0)
  {
    this->ComputeBlockRanges();
    return;
  }
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  bool canonical = true;
  for (std::size_t p = 0; p < n && canonical; p += C)
  {
    canonical = Canonical<C>(values + p);
  }
  if (canonical)
  {
    this->Ptr = values;
    for (std::size_t p = C - 1; p < n; p += C)
    {
      lo = values[p] < lo ? values[p] : lo;
      hi = values[p] > hi ? values[p] : hi;
    }
    this->Min = lo;
    this->Max = hi;
  }
  else
  {
    this->Values.assign(values, values + n);
    this->Ptr = this->Values.data();
    this->SanitiseOwnedValues();
  }
  this->ComputeBlockRanges();
  this->ComputeInterpolationMode();
}

template <int C>
void GridVolume<C>::SanitiseOwnedValues()
{
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  const std::size_t points = this->Values.size() / C;
  for (std::size_t p = 0; p < points; ++p)
  {
    float* v = &this->Values[C * p];
    const bool finite = std::all_of(v, v + C, [](float x) { return std::isfinite(x); });
    if (!finite)
    {
      // One representation for every bad point, so a single NaN test covers Inf too.
      std::fill(v, v + C, std::numeric_limits<float>::quiet_NaN());
      ++this->NumNonFinite;
      continue;
    }
    if (!Canonical<C>(v))
    {
      std::fill(v, v + C, 0.f); // colour without opacity: vacuum (see Canonical)
    }
    const float key = v[C - 1];
    lo = key < lo ? key : lo;
    hi = key > hi ? key : hi;
  }
  if (lo <= hi)
  {
    this->Min = lo;
    this->Max = hi;
  }
}

template <int C>
void GridVolume<C>::ComputeInterpolationMode()
{
  double lo = this->Min, hi = this->Max; // the last component, over finite points
  if (C > 1 && this->Ptr)
  {
    const std::size_t n = static_cast<std::size_t>(C) * this->Dims[0] * this->Dims[1] * this->Dims[2];
    for (std::size_t i = 0; i < n; ++i)
    {
      const float v = this->Ptr[i];
      lo = v < lo ? v : lo; // NaN (a non-finite point) compares false: ignored
      hi = v > hi ? v : hi;
    }
  }
  this->Halved = hi - lo > static_cast<double>(std::numeric_limits<float>::max());
}

template <int C>
void GridVolume<C>::ComputeBlockRanges()
{
  for (int a = 0; a < 3; ++a)
  {
    const int cells = this->Dims[a] > 1 ? this->Dims[a] - 1 : 1;
    this->Blocks[a] = (cells + BlockCells - 1) / BlockCells;
  }
  const std::int64_t nb = static_cast<std::int64_t>(this->Blocks[0]) * this->Blocks[1] * this->Blocks[2];
  this->BlockRange.assign(2 * nb, 0.f);
  if (!this->Ptr)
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
            const float* row = this->Point(0, j, k) + (C - 1);
            for (int i = first[0]; i <= last[0]; ++i)
            {
              const float v = row[C * i];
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

template <int C>
const std::int16_t* GridVolume<C>::CornerQuads() const
{
  if constexpr (C != 1)
  {
    return nullptr;
  }
  else if (!this->Corners)
  {
    return nullptr; // a moved-from volume
  }
  else
  {
    std::call_once(this->Corners->Once, [this] {
      const std::int64_t nx = this->Dims[0], ny = this->Dims[1], nz = this->Dims[2];
      const std::int64_t points = nx * ny * nz;
      if (!this->Ptr || points == 0 || this->NumNonFinite > 0)
      {
        return;
      }
      for (std::int64_t p = 0; p < points; ++p)
      {
        const float v = this->Ptr[p];
        // In range first: the cast of an out-of-range float is undefined.
        if (!(v >= -32768.f && v <= 32767.f) || static_cast<float>(static_cast<std::int16_t>(v)) != v)
        {
          return;
        }
      }
      std::vector<std::int16_t>& q = this->Corners->Quads;
      q.assign(4 * (points + 1), 0); // + 1: the load at the last point reads one quad beyond
      const std::int64_t sy = this->Stride[1], sz = this->Stride[2];
      for (std::int64_t k = 0; k < nz; ++k)
      {
        for (std::int64_t j = 0; j < ny; ++j)
        {
          for (std::int64_t i = 0; i < nx; ++i)
          {
            const std::int64_t o = i + sy * j + sz * k;
            auto at = [&](std::int64_t offset, bool inside) {
              return inside ? static_cast<std::int16_t>(this->Ptr[o + offset]) : std::int16_t(0);
            };
            std::int16_t* out = &q[4 * o];
            out[0] = at(0, true);
            out[1] = at(sy, j + 1 < ny);
            out[2] = at(sz, k + 1 < nz);
            out[3] = at(sy + sz, j + 1 < ny && k + 1 < nz);
          }
        }
      }
    });
    return this->Corners->Quads.empty() ? nullptr : this->Corners->Quads.data();
  }
}

double MaxUnweightedColour(const ClassifiedVolume& volume)
{
  // ClassifiedMedium reads the colour (alpha C)_i / min(alpha_i, 1) of interpolated
  // components. Interpolation weights are >= 0, so if every point has max(alpha C, 0) <= K
  // min(alpha, 1), so has every interpolant (min(., 1) is concave): K bounds every colour
  // read. Points without positive opacity are stored as vacuum (all zero, see Canonical),
  // so every point either adds nothing or has alpha > 0.
  const int* n = volume.Dimensions();
  const std::size_t points = static_cast<std::size_t>(n[0]) * n[1] * n[2];
  const float* v = volume.Data();
  double best = 0;
  for (std::size_t p = 0; p < points; ++p, v += 4)
  {
    if (v[3] > 0.f) // false for vacuum and for non-finite points (stored as NaN)
    {
      for (int c = 0; c < 3; ++c)
      {
        best = std::max(best, std::max(v[c], 0.f) / std::min(static_cast<double>(v[3]), 1.0));
      }
    }
  }
  return best;
}

template class GridVolume<1>;
template class GridVolume<4>;

} // namespace vo
