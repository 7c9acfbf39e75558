// VolumeOptics kernel (internal): the non-compositing blend modes -- what a ray makes of
// the scalars it meets (maximum, minimum, average, sum), see vo::BlendMode.
#pragma once

#include "vo/Render.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace vo
{
namespace detail
{

/// Accumulates the scalar along a ray from the values at the ends of each piece (every
/// piece end, so also every entry and exit point of the visible ray, is read), and writes
/// the pixel. The integrals (average, additive) use the trapezoid rule on the pieces.
template <BlendMode B>
class ProjectionAccumulator
{
public:
  static_assert(B != BlendMode::Composite, "composite goes through the Compositor");

  ProjectionAccumulator(const TransferFunctionTable& tf, const RenderSettings& s, double lo, double hi)
    : Tf(tf)
    , Lo(lo)
    , InvRange(hi > lo ? 1.0 / (hi - lo) : 0.0)
    , InLo(s.AverageIntensityRange[0])
    , InHi(s.AverageIntensityRange[1])
    , IsoValues(&s.IsoValues)
  {
  }

  /// The piece from scalar sa to scalar sb, `length` world units long. NaN is empty space.
  void Add(float sa, float sb, double length)
  {
    if constexpr (B == BlendMode::IsoSurface)
    {
      (void)length;
      if (!(sa == sa) || !(sb == sb) || sa == sb)
      {
        return;
      }
      // The values v with min < v <= max change sides between the ends; along the piece
      // they are met in the order s runs (exact for s linear along the piece).
      const std::vector<double>& v = *this->IsoValues;
      const double lo = std::min(sa, sb), hi = std::max(sa, sb);
      const auto first = std::upper_bound(v.begin(), v.end(), lo);
      const auto last = std::upper_bound(first, v.end(), hi);
      if (sa < sb)
      {
        for (auto i = first; i != last; ++i)
        {
          this->Surface(*i);
        }
      }
      else
      {
        for (auto i = last; i != first;)
        {
          this->Surface(*--i);
        }
      }
    }
    else if constexpr (B == BlendMode::Slice)
    {
      (void)sb;
      (void)length;
      this->Extreme = sa; // the scalar on the plane (sa = sb, length 0)
      this->Seen = sa == sa;
    }
    else if constexpr (B == BlendMode::MaximumIntensity || B == BlendMode::MinimumIntensity)
    {
      (void)length;
      for (const float s : { sa, sb })
      {
        if (s == s && (!this->Seen || (B == BlendMode::MaximumIntensity ? s > this->Extreme : s < this->Extreme)))
        {
          this->Extreme = s;
          this->Seen = true;
        }
      }
    }
    else
    {
      if (!(sa == sa) || !(sb == sb))
      {
        return; // a piece touching a NaN voxel is empty space
      }
      double a = sa, b = sb, part = length;
      if constexpr (B == BlendMode::AverageIntensity)
      {
        // The part of the piece where s, taken linear along it, is in range: the ends
        // are cut at the range's bounds, so a linear field is averaged exactly.
        if (!this->CutToRange(a, b, part))
        {
          return;
        }
        this->Length += part;
      }
      this->Sum += 0.5 * part * (this->Weight(a) + this->Weight(b));
    }
  }

  /// Premultiplied RGBA and transmittance of the pixel.
  void Write(float* rgba, float& transmittance) const
  {
    double rgb[3] = { 0, 0, 0 }, alpha = 0;
    if constexpr (B == BlendMode::IsoSurface)
    {
      for (int c = 0; c < 3; ++c)
      {
        rgb[c] = this->SurfaceL[c];
      }
      alpha = 1.0 - this->SurfaceT;
    }
    else if constexpr (B == BlendMode::MaximumIntensity || B == BlendMode::MinimumIntensity ||
      B == BlendMode::Slice)
    {
      if (this->Seen)
      {
        const MediumSample m = this->Tf.Lookup(this->Extreme);
        alpha = this->Opacity(m);
        for (int c = 0; c < 3; ++c)
        {
          rgb[c] = m.Color[c] * alpha;
        }
      }
    }
    else
    {
      double grey = -1; // none: transparent
      if constexpr (B == BlendMode::AverageIntensity)
      {
        if (this->Length > 0)
        {
          grey = this->Sum / this->Length;
        }
      }
      else
      {
        grey = this->Sum / this->Tf.UnitDistance();
      }
      if (grey >= 0)
      {
        grey = std::min(grey, 1.0);
        rgb[0] = rgb[1] = rgb[2] = grey;
        alpha = 1;
      }
    }
    for (int c = 0; c < 3; ++c)
    {
      rgba[c] = static_cast<float>(rgb[c]);
    }
    rgba[3] = static_cast<float>(alpha);
    transmittance = static_cast<float>(1.0 - alpha);
  }

private:
  /// Composites the surface of value v behind what the ray has met so far.
  void Surface(double v)
  {
    // v lies between two float scalars (it was crossed), so it converts to float safely.
    const MediumSample m = this->Tf.Lookup(static_cast<float>(v));
    const double alpha = this->Opacity(m);
    for (int c = 0; c < 3; ++c)
    {
      this->SurfaceL[c] += this->SurfaceT * m.Color[c] * alpha;
    }
    this->SurfaceT *= 1.0 - alpha;
  }
  /// The opacity TF value: the table stores the glow alpha / u.
  double Opacity(const MediumSample& m) const
  {
    return std::clamp(static_cast<double>(m.Glow) * this->Tf.UnitDistance(), 0.0, 1.0);
  }
  /// Cuts the piece from scalar a to b (linear along it, `length` long) to the part where
  /// the scalar is in [InLo, InHi]; false if no part of positive length is.
  bool CutToRange(double& a, double& b, double& length) const
  {
    if (a == b)
    {
      return a >= this->InLo && a <= this->InHi;
    }
    const double lo = std::min(a, b), hi = std::max(a, b);
    const double inLo = std::max(lo, this->InLo), inHi = std::min(hi, this->InHi);
    if (!(inHi > inLo))
    {
      return false;
    }
    length *= (inHi - inLo) / (hi - lo);
    const bool rising = a < b;
    a = rising ? inLo : inHi;
    b = rising ? inHi : inLo;
    return true;
  }
  /// alpha(s) n(s).
  double Weight(double s) const
  {
    const double n = std::clamp((s - this->Lo) * this->InvRange, 0.0, 1.0);
    return this->Opacity(this->Tf.Lookup(static_cast<float>(s))) * n;
  }

  const TransferFunctionTable& Tf;
  double Lo, InvRange, InLo, InHi;
  const std::vector<double>* IsoValues; ///< sorted, unique
  double SurfaceL[3] = { 0, 0, 0 }, SurfaceT = 1.0;
  bool Seen = false;
  float Extreme = 0;
  double Sum = 0, Length = 0;
};

} // namespace detail
} // namespace vo
