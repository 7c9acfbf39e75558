// VolumeOptics kernel: light sources of the scattering models (VTK-free).
//
// Radiometry: pixel values are radiance; a light delivers irradiance (radiance times
// solid angle) at a point, per RGB channel, in the same linear units.
#pragma once

#include "vo/Math.h"

#include <cmath>
#include <limits>

namespace vo
{

struct Light
{
  enum class Kind
  {
    Directional, ///< at infinity: the same irradiance and direction everywhere
    Positional   ///< a point at Position: irradiance falls off as 1 / d^2
  };
  Kind Type = Kind::Directional;
  /// Directional: the irradiance on a surface perpendicular to the light (a vtkLight's
  /// intensity times its colour). Positional: the irradiance at a distance of one world
  /// unit (so E(d) = Irradiance / d^2).
  double Irradiance[3] = { 1.0, 1.0, 1.0 };
  /// Directional: the direction the light travels (from the light towards its focal
  /// point); positional: the axis of the cone. Need not be unit (normalised when used).
  Vec3 Direction{ 0, 0, -1 };
  Vec3 Position; ///< world; positional only
  /// Positional only: the half-angle of the spot cone in degrees (the angle between the
  /// axis and the cone's edge, as vtkLight::ConeAngle); 90 or more is no cone (light in all
  /// directions). Inside the cone the irradiance is scaled by cos(angle to axis)^SpotExponent.
  double ConeAngleDegrees = 180.0;
  double SpotExponent = 0.0;
};

/// What a light delivers at a point.
struct LightArrival
{
  Vec3 ToLight;           ///< unit direction from the point towards the light
  double Distance = 0;    ///< to the light, world units; +inf for a directional light
  double Irradiance[3] = { 0, 0, 0 };
};

/// The light's arrival at world point x; false (and zero irradiance) where it delivers
/// nothing: outside its cone, at its own position, or for a zero direction.
inline bool Arrive(const Light& light, Vec3 x, LightArrival& out)
{
  out = {};
  const double axisLength = Length(light.Direction);
  if (light.Type == Light::Kind::Directional)
  {
    if (!(axisLength > 0))
    {
      return false;
    }
    out.ToLight = (-1.0 / axisLength) * light.Direction;
    out.Distance = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 3; ++c)
    {
      out.Irradiance[c] = light.Irradiance[c];
    }
    return true;
  }
  const Vec3 toLight = light.Position - x;
  const double d = Length(toLight);
  if (!(d > 0) || !std::isfinite(d))
  {
    return false;
  }
  out.ToLight = (1.0 / d) * toLight;
  out.Distance = d;
  double spot = 1.0;
  if (light.ConeAngleDegrees < 90.0)
  {
    if (!(axisLength > 0))
    {
      return false;
    }
    // cos of the angle between the cone axis and the direction from the light to x.
    const double cosAxis = -Dot(out.ToLight, light.Direction) / axisLength;
    if (!(cosAxis >= std::cos(light.ConeAngleDegrees * (3.14159265358979323846 / 180.0))))
    {
      return false;
    }
    spot = light.SpotExponent > 0 ? std::pow(cosAxis, light.SpotExponent) : 1.0;
  }
  const double falloff = spot / (d * d);
  for (int c = 0; c < 3; ++c)
  {
    out.Irradiance[c] = light.Irradiance[c] * falloff;
  }
  return true;
}

} // namespace vo
