#include "vo/Gradient.h"

#include <algorithm>
#include <cmath>

namespace vo
{

GradientOperator::GradientOperator(const GridField& field)
  : F(field)
{
  this->Stride[1] = field.Dims[0];
  this->Stride[2] = static_cast<std::int64_t>(field.Dims[0]) * field.Dims[1];
  if (!field.Values || field.Dims[0] < 1 || field.Dims[1] < 1 || field.Dims[2] < 1 ||
    !IsAffine(field.IndexToWorld))
  {
    return;
  }
  double a[9];
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      a[3 * r + c] = field.IndexToWorld(r, c);
      if (!std::isfinite(a[3 * r + c]))
      {
        return;
      }
    }
  }
  // Each column (an axis' spacing times its direction) is scaled by a power of 2 to a
  // largest entry in [0.5, 1), A' = A D^-1, so that the determinant neither overflows
  // nor underflows for any finite spacing (1e-200 cubed is below the double range);
  // then A^-T = A'^-T D^-1. Power-of-2 scalings are exact, so where nothing left the
  // double range unscaled, the result is bit for bit the unscaled formula's.
  int columnExponent[3];
  for (int c = 0; c < 3; ++c)
  {
    const double largest =
      std::fmax(std::fabs(a[c]), std::fmax(std::fabs(a[3 + c]), std::fabs(a[6 + c])));
    std::frexp(largest, &columnExponent[c]); // 0 for a zero column (singular anyway)
    for (int r = 0; r < 3; ++r)
    {
      a[3 * r + c] = std::ldexp(a[3 * r + c], -columnExponent[c]);
    }
  }
  // A'^-T is the cofactor matrix divided by the determinant (A^-1 = adj(A) / det and
  // adj(A) is the transposed cofactor matrix).
  const double cof[9] = {
    a[4] * a[8] - a[5] * a[7], a[5] * a[6] - a[3] * a[8], a[3] * a[7] - a[4] * a[6], //
    a[2] * a[7] - a[1] * a[8], a[0] * a[8] - a[2] * a[6], a[1] * a[6] - a[0] * a[7], //
    a[1] * a[5] - a[2] * a[4], a[2] * a[3] - a[0] * a[5], a[0] * a[4] - a[1] * a[3]  //
  };
  const double det = a[0] * cof[0] + a[1] * cof[1] + a[2] * cof[2];
  if (det == 0.0 || !std::isfinite(det))
  {
    return;
  }
  for (int e = 0; e < 9; ++e)
  {
    // Element (r, c) of A'^-T D^-1 is that of A'^-T times 2^-(exponent of column c).
    this->InvT[e] = std::ldexp(cof[e] / det, -columnExponent[e % 3]);
    if (!std::isfinite(this->InvT[e]))
    {
      std::fill(this->InvT, this->InvT + 9, 0.0);
      return;
    }
  }
  this->IsValid = true;
}

} // namespace vo
