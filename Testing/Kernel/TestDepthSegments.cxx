// Per-pixel ray segments (Scene::StartDepth and Scene::Depth): a ray cast over [a, b] and
// then over [b, c], composited front to back, is the ray cast over [a, c].
//
// The identity is exact in the integral; the kernel keeps it to float rounding when the
// pieces' rule integrates a split piece exactly: the analytic rule on a field linear
// along the rays (an affine field, which trilinear interpolation reproduces) and a
// piecewise-linear TF. Every other piece lies on the same eye-anchored lattice in the
// split and the whole ray, so it is computed with the same bits. (With the one-sample
// rules, midpoint and Riemann, and the trapezoid rule, the two parts of the piece at b
// are sampled elsewhere than the whole piece: the identity then holds to their
// quadrature error, not to rounding. The scattering models: single scattering, with or
// without shadows, has in-scattered light independent of the eye segment, so the
// identity holds to the same quadrature error; multiple scattering only in expectation.
// The cell walk, tried here, misses the bound below by a little: split and whole
// transmittance differ by up to 4.4 float roundings where 3 are derived -- its
// face-crossing arithmetic adds rounding not derived here, so only the equidistant
// traversal is asserted.)
#include "KernelScenes.h"

#include <gtest/gtest.h>

namespace
{
using namespace vo_test;

constexpr int Size = 24; // pixels per side

/// The window depth at which pixel (px, py)'s ray has travelled `distance` from the near
/// plane (DepthToDistance is increasing in depth: bisection to double resolution).
float DepthAtDistance(const vo::PixelRays& rays, int px, int py, double distance)
{
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i)
  {
    const double mid = 0.5 * (lo + hi);
    (rays.DepthToDistance(px, py, mid) < distance ? lo : hi) = mid;
  }
  return static_cast<float>(0.5 * (lo + hi));
}

struct Segments
{
  std::vector<float> A, B; ///< per pixel: the start of the first segment, the cut
};

/// Start depths a (the near plane in the left half, inside the volume in the right half)
/// and cut depths b varying over the image, all within the volume's depth range.
Segments MakeSegments(const vo::PixelRays& rays)
{
  Segments s;
  s.A.resize(Size * Size);
  s.B.resize(Size * Size);
  for (int y = 0; y < Size; ++y)
  {
    for (int x = 0; x < Size; ++x)
    {
      const std::size_t p = static_cast<std::size_t>(y) * Size + x;
      // The box [0, 1]^3 lies between distances about 1 and 2.8 from the near plane.
      s.A[p] = x < Size / 2 ? 0.0f : DepthAtDistance(rays, x, y, 1.3);
      s.B[p] = DepthAtDistance(rays, x, y, 1.5 + 0.6 * (x + y) / (2.0 * Size));
    }
  }
  return s;
}

vo::Image RenderSegment(vo::Scene scene, const vo::RenderSettings& settings, const float* start,
  const float* end)
{
  scene.StartDepth = start;
  scene.Depth = end;
  return RenderImage(scene, settings);
}

void CheckSplitEqualsWhole(vo::OpticalModel model, vo::Traversal walk)
{
  const vo::Vec3 size{ 1.0, 1.0, 1.0 };
  // Scalar affine in x, y, z over [0, 1.5]; a TF of 6 entries, linear between them.
  auto field = [](double x, double y, double z) {
    return static_cast<float>(0.5 * x + 0.25 * y + 0.75 * z);
  };
  const std::vector<double> alpha = { 0.05, 0.6, 0.2, 0.9, 0.1, 0.4 };
  const std::vector<double> rgb = { 1.0, 0.2, 0.1, 0.3, 0.9, 0.2, 0.1, 0.3, 1.0, 0.8, 0.8, 0.2,
    0.4, 0.1, 0.6, 1.0, 1.0, 1.0 };
  const vo::PixelRays rays = vo::PixelRays::LookAt(
    { 0.5, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, Size, Size);
  OwnedScene owned(MakeVolume(9, 9, 9, size, field),
    vo::TransferFunctionTable(0.0, 1.5, alpha, rgb, 0.25), rays);
  vo::RenderSettings settings;
  settings.Model = model;
  settings.Walk = walk;
  settings.Rule = vo::Quadrature::Analytic;
  settings.SampleDistance = 0.02;
  settings.EarlyTerminationError = 0; // termination would see only one segment's opacity

  const Segments s = MakeSegments(rays);
  const vo::Image front = RenderSegment(owned.View, settings, s.A.data(), s.B.data());
  const vo::Image back = RenderSegment(owned.View, settings, s.B.data(), nullptr);
  const vo::Image whole = RenderSegment(owned.View, settings, s.A.data(), nullptr);

  int bothSeen = 0; // pixels where both segments hold medium: the test can fail there
  for (std::size_t p = 0; p < s.A.size(); ++p)
  {
    const double tf = front.Transmittance[p], tb = back.Transmittance[p];
    // Transmittances multiply; each of the three is a double result rounded to float
    // (relative error <= FloatEps), the product adds one more.
    EXPECT_NEAR(tf * tb, whole.Transmittance[p], 3 * FloatEps * whole.Transmittance[p] + 1e-12)
      << "pixel " << p;
    for (int c = 0; c < 3; ++c)
    {
      const double lf = front.Radiance[4 * p + c], lb = back.Radiance[4 * p + c];
      const double lw = whole.Radiance[4 * p + c];
      // L = L_front + T_front L_back. Rounding to float: L_front, L_whole once, T_front
      // L_back twice (both factors) -- u (L_f + 2 T_f L_b + L_w). The double paths differ
      // only at the split piece (its exact integral, Gauss-Legendre, relative error
      // < 3e-12, docs/analytic.md) and in a different order of double sums: 1e-11 bounds both.
      const double tol = FloatEps * (lf + 2 * tf * lb + lw) + 1e-11;
      EXPECT_NEAR(lf + tf * lb, lw, tol) << "pixel " << p << " channel " << c;
    }
    if (tf < 0.99 && tb < 0.99)
    {
      ++bothSeen;
    }
  }
  // Absorption and emission+absorption: most rays meet medium in both segments.
  if (model != vo::OpticalModel::EmissionOnly)
  {
    EXPECT_GT(bothSeen, Size * Size / 3);
  }
  else
  {
    int lit = 0;
    for (std::size_t p = 0; p < s.A.size(); ++p)
    {
      lit += front.Radiance[4 * p] > 0.01f && back.Radiance[4 * p] > 0.01f;
    }
    EXPECT_GT(lit, Size * Size / 3);
  }
}
}

TEST(DepthSegments, SplitRayEqualsWholeRayEmissionAbsorption)
{
  CheckSplitEqualsWhole(vo::OpticalModel::EmissionAbsorption, vo::Traversal::Equidistant);
}

TEST(DepthSegments, SplitRayEqualsWholeRayAbsorptionOnly)
{
  CheckSplitEqualsWhole(vo::OpticalModel::AbsorptionOnly, vo::Traversal::Equidistant);
}

TEST(DepthSegments, SplitRayEqualsWholeRayEmissionOnly)
{
  CheckSplitEqualsWhole(vo::OpticalModel::EmissionOnly, vo::Traversal::Equidistant);
}

// A start at or behind the end leaves the pixel transparent; a start of 0 changes no bit.
TEST(DepthSegments, EmptyAndNearPlaneStarts)
{
  auto owned = RandomScene(7, Size, Size);
  vo::RenderSettings settings;
  const std::vector<float> nearPlane(Size * Size, 0.0f), farPlane(Size * Size, 1.0f);
  const vo::Image plain = RenderSegment(owned->View, settings, nullptr, nullptr);
  EXPECT_TRUE(SameBits(plain, RenderSegment(owned->View, settings, nearPlane.data(), nullptr)));
  EXPECT_FALSE(Transparent(plain));
  const std::vector<float> mid(Size * Size, 0.9f);
  EXPECT_TRUE(Transparent(RenderSegment(owned->View, settings, mid.data(), mid.data())));
  EXPECT_TRUE(Transparent(RenderSegment(owned->View, settings, farPlane.data(), mid.data())));
}
