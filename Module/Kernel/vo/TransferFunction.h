// VolumeOptics kernel: transfer functions as tables of physical quantities.
#pragma once

#include "vo/Volume.h" // VO_INLINE

#include <cmath>
#include <vector>

namespace vo
{

/// What one ray segment of length l does to the light passing through it:
/// L_out = Radiance + Transmittance * L_in. Radiance is in the units of the colour
/// transfer function (linear RGB), transmittance is dimensionless.
struct SegmentOptics
{
  double Transmittance = 1.0;
  float Radiance[3] = { 0.f, 0.f, 0.f };
};

/// Splits a continuous table coordinate x in [0, n-1] (n >= 2) into the entry i below
/// it and the weight w of entry i + 1; returns false for a NaN coordinate (empty space).
VO_INLINE bool SplitTableCoordinate(float x, int n, int& i, float& w)
{
  if (!(x == x))
  {
    return false;
  }
  i = static_cast<int>(x);
  i = i > n - 2 ? n - 2 : i;
  w = x - static_cast<float>(i);
  return true;
}

/// Medium properties at one scalar value, in physical units.
struct MediumSample
{
  float Extinction = 0.f;            ///< sigma, per world unit
  float Glow = 0.f;                  ///< alpha / u: emission-only density factor, per world unit
  float Color[3] = { 0.f, 0.f, 0.f }; ///< colour TF value: source radiance of the medium
};

/// A colour and a scalar-opacity transfer function sampled at N equidistant scalar
/// values over [lo, hi], converted to physical units.
///
/// VTK's opacity alpha is "the opacity accumulated over ScalarOpacityUnitDistance u",
/// so the extinction is sigma = -ln(1 - alpha) / u (computed as -log1p(-alpha), exact for
/// tiny alpha). alpha = 1 has no finite sigma; it is stored as an optical depth of
/// OpaqueOpticalDepth per unit distance, which makes any step longer than u / 100 opaque
/// to within e^-100, and keeps every product finite (no inf * 0 anywhere downstream).
/// Lookups interpolate linearly between entries and clamp outside [lo, hi], as VTK's
/// transfer functions clamp; a NaN scalar is empty space.
class TransferFunctionTable
{
public:
  static constexpr double OpaqueOpticalDepth = 1.0e4;

  TransferFunctionTable() = default;
  /// opacity[i] and rgb[3 i .. 3 i + 2] are the TF values at lo + i (hi - lo) / (N - 1).
  /// Opacities are clamped to [0, 1] and colours to [0, inf); non-finite entries become 0.
  /// A single entry is a constant TF (stored twice, so that lookups always interpolate).
  TransferFunctionTable(double lo, double hi, const std::vector<double>& opacity,
    const std::vector<double>& rgb, double unitDistance);

  int Size() const { return static_cast<int>(this->Medium.size()); }
  double Lo() const { return this->RangeLo; }
  double Hi() const { return this->RangeHi; }
  double UnitDistance() const { return this->Unit; }
  const MediumSample& Entry(int i) const { return this->Medium[i]; }

  /// Largest colour channel over entries with nonzero extinction: a bound on the
  /// radiance any part of the medium can send along a ray.
  float MaxSourceRadiance() const { return this->MaxRadiance; }

  /// The table coordinate is (s - CoordinateOrigin()) * CoordinateScale(), clamped.
  float CoordinateOrigin() const { return this->LoF; }
  float CoordinateScale() const { return this->InvDelta; }
  /// Continuous table coordinate of a scalar, clamped to [0, N-1]; NaN stays NaN.
  float Coordinate(float s) const
  {
    float x = (s - this->LoF) * this->InvDelta;
    x = x < 0.f ? 0.f : x;
    return x > this->LastIndex ? this->LastIndex : x;
  }

  VO_INLINE MediumSample Lookup(float s) const { return this->AtCoordinate(this->Coordinate(s)); }
  /// The medium at continuous table coordinate x (linear between entries); NaN: vacuum.
  VO_INLINE MediumSample AtCoordinate(float x) const
  {
    const int n = this->Size();
    int i;
    float w;
    if (!SplitTableCoordinate(x, n, i, w))
    {
      return {};
    }
    const MediumSample& a = this->Medium[i];
    const MediumSample& b = this->Medium[i + 1];
    MediumSample r;
    r.Extinction = a.Extinction + w * (b.Extinction - a.Extinction);
    r.Glow = a.Glow + w * (b.Glow - a.Glow);
    for (int c = 0; c < 3; ++c)
    {
      r.Color[c] = a.Color[c] + w * (b.Color[c] - a.Color[c]);
    }
    return r;
  }

private:
  std::vector<MediumSample> Medium;
  double RangeLo = 0, RangeHi = 1, Unit = 1;
  float LoF = 0.f, InvDelta = 0.f, LastIndex = 0.f;
  float MaxRadiance = 0.f;
};

/// Transmittance e^-x and opacity 1 - e^-x of optical depth x >= 0, each to double
/// precision relative to itself. For x < 1/8 the opacity is x times the Taylor series of
/// (1 - e^-x) / x to degree 9 (truncation below x^10 / 11! < 3e-17 relative), which is
/// also exact as x -> 0 where 1 - e^-x would cancel; beyond, e^-x with the opacity as its
/// complement (>= 0.117, so no cancellation). The series is evaluated in Estrin's form:
/// four dependent multiply-adds instead of Horner's ten, since this sits on every sample.
VO_INLINE void Attenuation(double x, double& transmittance, double& opacity)
{
  if (x < 0.125)
  {
    // Coefficients (-1)^k / (k + 1)!, k = 0..9.
    const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
    const double q0 = 1.0 - x * (1.0 / 2.0), q1 = 1.0 / 6.0 - x * (1.0 / 24.0);
    const double q2 = 1.0 / 120.0 - x * (1.0 / 720.0), q3 = 1.0 / 5040.0 - x * (1.0 / 40320.0);
    const double q4 = 1.0 / 362880.0 - x * (1.0 / 3628800.0);
    const double p = (q0 + x2 * q1) + x4 * (q2 + x2 * q3) + x8 * q4;
    opacity = x * p;
    transmittance = 1.0 - opacity;
  }
  else
  {
    transmittance = std::exp(-x);
    opacity = 1.0 - transmittance;
  }
}

} // namespace vo
