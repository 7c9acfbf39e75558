// VolumeOptics kernel: phase functions of the scattering models (VTK-free).
//
// Convention: directions are directions of travel of light, and cos theta is the cosine
// between the travel direction before and after scattering. A positive anisotropy g
// scatters forward (light goes on roughly the way it was going). Phase functions are
// densities over the sphere of directions, per steradian, integrating to 1.
#pragma once

#include "vo/Math.h"

#include <cmath>

namespace vo
{

constexpr double Pi = 3.14159265358979323846;
constexpr double InverseFourPi = 1.0 / (4.0 * Pi);

/// Two unit vectors completing unit n to a right-handed orthonormal frame, continuous
/// except at n.z = -1 exactly (the sign choice of Duff et al. 2017 avoids the division by
/// zero of the naive construction).
inline void OrthonormalFrame(Vec3 n, Vec3& t, Vec3& b)
{
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z);
  const double c = n.x * n.y * a;
  t = { 1.0 + sign * n.x * n.x * a, sign * c, -sign * n.x };
  b = { c, sign + n.y * n.y * a, -n.y };
}

/// The Henyey-Greenstein phase function (g = 0 is isotropic scattering):
///   p(cos theta) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos theta)^(3/2)),
/// whose mean cosine is g and mean squared cosine (1 + 2 g^2) / 3.
/// |g| is clamped to MaxAnisotropy: g = +-1 is a delta distribution (no density).
class HenyeyGreenstein
{
public:
  static constexpr double MaxAnisotropy = 0.999;
  /// Below this |g| sampling uses the isotropic branch: the inversion formula divides by g
  /// and loses about 1e-16 / |g| in cos theta, while the density differs from isotropic
  /// by at most 3 |g| (relative), i.e. less than the float rounding of anything downstream.
  static constexpr double IsotropicBelow = 1e-7;

  explicit HenyeyGreenstein(double g = 0.0)
    : G(std::fmax(-MaxAnisotropy, std::fmin(MaxAnisotropy, g)))
  {
  }
  double Anisotropy() const { return this->G; }

  /// The density per steradian at scattering-angle cosine `cosTheta`.
  double Density(double cosTheta) const
  {
    const double g = this->G;
    const double denom = 1.0 + g * g - 2.0 * g * cosTheta; // >= (1 - |g|)^2 > 0
    return InverseFourPi * (1.0 - g * g) / (denom * std::sqrt(denom));
  }
  /// The largest density (at theta = 0 for g > 0, pi for g < 0): (1 + |g|) / (4 pi (1 - |g|)^2).
  double MaxDensity() const
  {
    const double a = std::fabs(this->G);
    return InverseFourPi * (1.0 + a) / ((1.0 - a) * (1.0 - a));
  }

  /// cos theta distributed with this density, from a uniform u in [0, 1): the inverse of
  /// the cumulative distribution F(mu) = (1 - g^2) / (2 g) (1 / sqrt(1 + g^2 - 2 g mu) - 1 / (1 + g)).
  double SampleCosine(double u) const
  {
    const double g = this->G;
    if (std::fabs(g) < IsotropicBelow)
    {
      return 1.0 - 2.0 * u;
    }
    const double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    const double mu = (1.0 + g * g - s * s) / (2.0 * g);
    return std::fmax(-1.0, std::fmin(1.0, mu));
  }

  /// A travel direction after scattering light that travelled along unit w, from two
  /// uniform numbers: cos theta from SampleCosine(u1), azimuth 2 pi u2 about w.
  Vec3 Sample(Vec3 w, double u1, double u2) const
  {
    const double mu = this->SampleCosine(u1);
    const double sinTheta = std::sqrt(std::fmax(0.0, 1.0 - mu * mu));
    const double phi = 2.0 * Pi * u2;
    Vec3 t, b;
    OrthonormalFrame(w, t, b);
    return (sinTheta * std::cos(phi)) * t + (sinTheta * std::sin(phi)) * b + mu * w;
  }

private:
  double G;
};

} // namespace vo
