// Rays, ray/box clipping and interpolation.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace vo_test;

namespace
{
bool Clip(vo::Vec3 o, vo::Vec3 d, double& t0, double& t1)
{
  t0 = 0;
  t1 = 1e9;
  return vo::ClipToBox(o, d, { 0, 0, 0 }, { 1, 1, 1 }, t0, t1);
}
}

TEST(ClipToBox, AxisAlignedRaysWithZeroComponents)
{
  double t0, t1;
  ASSERT_TRUE(Clip({ 0.5, 0.5, -2 }, { 0, 0, 1 }, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 2.0);
  EXPECT_DOUBLE_EQ(t1, 3.0);
  EXPECT_FALSE(Clip({ 1.5, 0.5, -2 }, { 0, 0, 1 }, t0, t1)) << "parallel to x slab, outside";
  EXPECT_FALSE(Clip({ 0.5, 0.5, 2 }, { 0, 0, 1 }, t0, t1)) << "pointing away";
}

TEST(ClipToBox, OriginOnAFaceOrInside)
{
  double t0, t1;
  // On the face z = 0 with a zero z component: the naive slab test computes 0 * inf.
  ASSERT_TRUE(Clip({ 0.25, 0.5, 0.0 }, { 1, 0, 0 }, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 0.0);
  EXPECT_DOUBLE_EQ(t1, 0.75);
  EXPECT_TRUE(std::isfinite(t0) && std::isfinite(t1));
  // On the face x = 0 pointing in, and pointing out.
  ASSERT_TRUE(Clip({ 0.0, 0.5, 0.5 }, { 1, 0, 0 }, t0, t1));
  EXPECT_DOUBLE_EQ(t1, 1.0);
  EXPECT_FALSE(Clip({ 0.0, 0.5, 0.5 }, { -1, 0, 0 }, t0, t1));
  // Inside: starts at 0.
  ASSERT_TRUE(Clip({ 0.5, 0.5, 0.5 }, { 0, 0.6, 0.8 }, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 0.0);
  EXPECT_NEAR(t1, 0.5 / 0.8, 1e-15);
}

TEST(ClipToBox, GrazingRays)
{
  double t0, t1;
  // Through an edge only (x = 1, z = 0 line) and through a corner only: empty ranges.
  EXPECT_FALSE(Clip({ 2.0, 0.5, 1.0 }, { -1, 0, -1 }, t0, t1));
  EXPECT_FALSE(Clip({ 2.0, 2.0, 1.0 }, { -1, -1, -1 }, t0, t1));
  // The same rays moved inwards by a hair do cross the box.
  EXPECT_TRUE(Clip({ 2.0 - 1e-9, 0.5, 1.0 }, { -1, 0, -1 }, t0, t1));
  // Tiny direction components are treated as zero instead of producing inf * 0.
  ASSERT_TRUE(Clip({ 0.5, 0.0, -1.0 }, { 1e-320, 0, 1 }, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 1.0);
  EXPECT_DOUBLE_EQ(t1, 2.0);
}

TEST(ClipToBox, HugeCoordinatesStayFinite)
{
  double t0 = 0, t1 = 1e300;
  ASSERT_TRUE(vo::ClipToBox({ 1e20, 5e19, -1e21 }, { 0, 0, 1 }, { 0, 0, 0 }, { 2e20, 1e20, 1e20 }, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 1e21);
  EXPECT_DOUBLE_EQ(t1, 1.1e21);
}

TEST(PixelRays, PerspectiveAndParallelMatchTheCamera)
{
  const vo::Vec3 eye{ 1, 2, 10 }, focal{ 1, 2, 0 };
  const auto persp = vo::PixelRays::LookAt(eye, focal, { 0, 1, 0 }, 30.0, false, 1.0, 0.5, 50, 64, 48);
  // With an even pixel grid no ray is the optical axis; the mean of the four central
  // rays is, by symmetry.
  vo::Vec3 mean{ 0, 0, 0 };
  for (int px : { 31, 32 })
  {
    for (int py : { 23, 24 })
    {
      const vo::Ray r = persp.Generate(px, py);
      mean = mean + 0.25 * r.Direction;
      // The ray starts on the near plane and its eye distance is the distance to the eye.
      EXPECT_NEAR(r.EyeDistance, vo::Length(r.Origin - eye), 1e-12);
      EXPECT_NEAR(vo::Length(r.Direction), 1.0, 1e-15);
    }
  }
  EXPECT_NEAR(mean.x, 0, 1e-12);
  EXPECT_NEAR(mean.y, 0, 1e-12);
  // The top row's centre is at NDC y = 2 * 47.5 / 48 - 1: it looks up by
  // atan(y tan(ViewAngle / 2)).
  const vo::Ray top = persp.Generate(32, 47);
  const double yNdc = 2 * 47.5 / 48 - 1;
  EXPECT_NEAR(std::atan2(top.Direction.y, -top.Direction.z), std::atan(yNdc * std::tan(15 * M_PI / 180)), 1e-12);

  const auto par = vo::PixelRays::LookAt(eye, focal, { 0, 1, 0 }, 30.0, true, 2.0, 0.5, 50, 64, 48);
  const vo::Ray a = par.Generate(0, 0), b = par.Generate(63, 47);
  EXPECT_NEAR(vo::Dot(a.Direction, { 0, 0, -1 }), 1.0, 1e-15);
  EXPECT_NEAR(vo::Dot(b.Direction, { 0, 0, -1 }), 1.0, 1e-15);
  // Pixel centres span the view: half height 2 (ParallelScale), aspect 64/48.
  EXPECT_NEAR(a.Origin.y, 2 - 2.0 * (1 - 0.5 / 24), 1e-12);
  EXPECT_NEAR(b.Origin.x, 1 + 2.0 * 64 / 48 * (1 - 0.5 / 32), 1e-12);
  EXPECT_NEAR(a.EyeDistance, 0.5, 1e-12);
  // Depth 0 is the near plane, 1 the far plane.
  EXPECT_NEAR(par.DepthToDistance(5, 5, 0.0), 0.0, 1e-12);
  EXPECT_NEAR(par.DepthToDistance(5, 5, 1.0), 49.5, 1e-9);
  EXPECT_NEAR(persp.DepthToDistance(32, 24, 1.0), persp.Generate(32, 24).TMax, 1e-9);
}

// Generate forms a ray from per-column and per-row products of the clip-to-world matrix;
// the rays must be the ones of the plain formula (unproject the pixel centre at the near
// and far planes with TransformPoint), bit for bit, since images are compared bit for bit
// across paths and runs. Off-axis, tilted and parallel cameras, odd and even grids.
TEST(PixelRays, PerPixelTermsGiveTheBitsOfThePlainUnprojection)
{
  const vo::Vec3 eye{ 0.3, -2, 7 };
  for (bool parallel : { false, true })
  {
    for (int size : { 1, 2, 37 })
    {
      const auto rays = vo::PixelRays::LookAt(eye, { 1.1, 0.4, -0.2 }, { 0.2, 1, 0.1 }, 47.0,
        parallel, 1.7, 0.25, 90, size + 3, size);
      for (int py = 0; py < rays.Height(); ++py)
      {
        for (int px = 0; px < rays.Width(); ++px)
        {
          const double x = 2.0 * (px + 0.5) / rays.Width() - 1.0;
          const double y = 2.0 * (py + 0.5) / rays.Height() - 1.0;
          const vo::Vec3 nearPt = rays.UnprojectNdc(x, y, -1.0);
          const vo::Vec3 farPt = rays.UnprojectNdc(x, y, 1.0);
          const vo::Vec3 span = farPt - nearPt;
          const double len = vo::Length(span);
          const vo::Ray r = rays.Generate(px, py);
          EXPECT_EQ(r.TMax, len);
          for (int k = 0; k < 3; ++k)
          {
            EXPECT_EQ(r.Origin[k], nearPt[k]);
            EXPECT_EQ(r.Direction[k], ((1.0 / len) * span)[k]);
          }
          const double depth = 0.37;
          EXPECT_EQ(rays.DepthToDistance(px, py, depth),
            vo::Length(rays.UnprojectNdc(x, y, 2.0 * depth - 1.0) - nearPt));
        }
      }
    }
  }
}

// fromEye: a ray starts at the eye (perspective) or the eye's plane (parallel), with its
// origin, direction, far end and eye distance unchanged (the samples do not move).
TEST(PixelRays, FromEyeStartsAtTheEyeWithoutMovingTheRay)
{
  const vo::Vec3 eye{ 1, 2, 10 }, focal{ 3, 1, 0 };
  for (bool parallel : { false, true })
  {
    const auto near = vo::PixelRays::LookAt(eye, focal, { 0, 1, 0 }, 40.0, parallel, 2.0, 0.5, 50, 9, 7);
    const auto full = vo::PixelRays::LookAt(eye, focal, { 0, 1, 0 }, 40.0, parallel, 2.0, 0.5, 50, 9, 7, true);
    const vo::Vec3 back = (1.0 / vo::Length(focal - eye)) * (focal - eye);
    for (int px : { 0, 4, 8 })
    {
      for (int py : { 0, 6 })
      {
        const vo::Ray a = near.Generate(px, py), b = full.Generate(px, py);
        EXPECT_EQ(a.TMin, 0.0);
        EXPECT_EQ(b.TMin, -a.EyeDistance);
        EXPECT_EQ(a.TMax, b.TMax);
        EXPECT_EQ(a.EyeDistance, b.EyeDistance);
        for (int k = 0; k < 3; ++k)
        {
          EXPECT_EQ(a.Origin[k], b.Origin[k]);
          EXPECT_EQ(a.Direction[k], b.Direction[k]);
        }
        const vo::Vec3 start = b.Origin + b.TMin * b.Direction;
        if (parallel)
        {
          EXPECT_NEAR(vo::Dot(start - eye, back), 0.0, 1e-12) << "on the eye's plane";
        }
        else
        {
          EXPECT_NEAR(vo::Length(start - eye), 0.0, 1e-12) << "at the eye";
        }
      }
    }
  }
}

TEST(Interpolation, TrilinearIsExactOnLinearFields)
{
  // f = 2x - 3y + 0.5z + 1 on an anisotropic grid.
  const vo::Vec3 size{ 2.0, 1.0, 3.0 };
  auto f = [](double x, double y, double z) { return 2 * x - 3 * y + 0.5 * z + 1; };
  const auto vol = MakeVolume(5, 3, 7, size, [&](double x, double y, double z) { return static_cast<float>(f(x, y, z)); });
  for (double x : { 0.0, 0.3, 1.77, 2.0 })
  {
    for (double y : { 0.0, 0.45, 1.0 })
    {
      for (double z : { 0.0, 1.2, 2.99 })
      {
        const vo::Vec3 p = vo::TransformPoint(vol.WorldToIndex(), { x, y, z });
        const float pf[3] = { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z) };
        // Float positions and values: a few ulps of the largest term (|f| <= 6).
        EXPECT_NEAR(vol.Scalar<vo::Interpolation::Trilinear>(pf), f(x, y, z), 16 * FloatEps * 8);
      }
    }
  }
}

TEST(Interpolation, NearestPicksTheClosestPointAndClampsOutside)
{
  const auto vol = MakeVolume(3, 3, 3, { 2, 2, 2 }, [](double x, double y, double z) {
    return static_cast<float>(x + 10 * y + 100 * z);
  });
  const float p[3] = { 0.4f, 1.6f, 1.2f };
  EXPECT_EQ(vol.Scalar<vo::Interpolation::Nearest>(p), 0 + 20 + 100);
  const float outside[3] = { -3.f, 7.f, 0.f };
  EXPECT_EQ(vol.Scalar<vo::Interpolation::Nearest>(outside), 0 + 20 + 0);
  // Rays are clipped to the box, so trilinear sampling only sees rounding-size excursions
  // outside, where it continues the border cell linearly.
  const float justOutside[3] = { -1e-6f, 2.f + 1e-6f, 0.5f };
  EXPECT_NEAR(vol.Scalar<vo::Interpolation::Trilinear>(justOutside), 0 + 20 + 50, 1e-3);
}

TEST(TransferFunctionTable, OpacityBecomesExtinction)
{
  const double unit = 0.25;
  const std::vector<double> alpha{ 0.0, 1e-9, 0.5, 1.0 }, rgb(12, 1.0);
  const vo::TransferFunctionTable tf(0.0, 3.0, alpha, rgb, unit);
  EXPECT_EQ(tf.Entry(0).Extinction, 0.f);
  EXPECT_NEAR(tf.Entry(1).Extinction, 1e-9 / unit, 1e-9 / unit * 1e-6);
  EXPECT_FLOAT_EQ(tf.Entry(2).Extinction, static_cast<float>(std::log(2.0) / unit));
  EXPECT_FLOAT_EQ(tf.Entry(3).Extinction,
    static_cast<float>(vo::TransferFunctionTable::OpaqueOpticalDepth / unit));
  EXPECT_TRUE(std::isfinite(tf.Entry(3).Extinction));
  // Linear interpolation between entries; clamping outside; NaN is empty space.
  EXPECT_FLOAT_EQ(tf.Lookup(1.5f).Glow, static_cast<float>((1e-9 + 0.5) / 2 / unit));
  EXPECT_FLOAT_EQ(tf.Lookup(-7.f).Extinction, 0.f);
  EXPECT_FLOAT_EQ(tf.Lookup(70.f).Extinction, tf.Entry(3).Extinction);
  EXPECT_EQ(tf.Lookup(std::nanf("")).Extinction, 0.f);
  EXPECT_EQ(tf.Lookup(std::nanf("")).Color[0], 0.f);
  // Bad TF values are sanitised, never propagated.
  const vo::TransferFunctionTable bad(0.0, 1.0, { std::nan(""), 2.0 }, { -1, INFINITY, 0.5, 1, 1, 1 }, 1.0);
  EXPECT_EQ(bad.Entry(0).Extinction, 0.f);
  EXPECT_EQ(bad.Entry(0).Color[0], 0.f);
  EXPECT_EQ(bad.Entry(0).Color[1], 0.f);
  EXPECT_TRUE(std::isfinite(bad.Entry(1).Extinction));
}

// Attenuation against long-double expm1/exp over 40 decades of optical depth, across the
// switch at x = 1/8: each of T and alpha within a few double ulps of itself.
TEST(TransferFunctionTable, AttenuationIsAccurateEverywhere)
{
  for (double x = 1e-30; x < 800; x *= 1.37)
  {
    double t, a;
    vo::Attenuation(x, t, a);
    const long double wantA = -std::expm1(-static_cast<long double>(x));
    const long double wantT = std::exp(-static_cast<long double>(x));
    EXPECT_NEAR(a, static_cast<double>(wantA), 4 * DoubleEps * static_cast<double>(wantA)) << x;
    EXPECT_NEAR(t, static_cast<double>(wantT), 4 * DoubleEps * static_cast<double>(wantT) + 1e-300) << x;
  }
}

TEST(GridVolume, ReadsFiniteValuesInPlaceAndCopiesOnlyToSanitise)
{
  const vo::Mat4 w2i; // identity
  std::vector<float> finite = { 0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f };
  const vo::ScalarVolume view(2, 2, 2, finite.data(), w2i);
  EXPECT_TRUE(view.ReadsInPlace());
  EXPECT_EQ(view.Data(), finite.data());
  EXPECT_EQ(view.RangeMin(), 0.0);
  EXPECT_EQ(view.RangeMax(), 7.0);
  EXPECT_EQ(view.NonFiniteCount(), 0);

  std::vector<float> bad = finite;
  bad[3] = std::numeric_limits<float>::infinity();
  const vo::ScalarVolume copy(2, 2, 2, bad.data(), w2i);
  EXPECT_FALSE(copy.ReadsInPlace());
  EXPECT_NE(copy.Data(), bad.data());
  EXPECT_TRUE(std::isinf(bad[3])) << "the caller's buffer is never written";
  EXPECT_TRUE(std::isnan(copy.Value(1, 1, 0)));
  EXPECT_EQ(copy.NonFiniteCount(), 1);
  EXPECT_EQ(copy.RangeMax(), 7.0);
}

TEST(GridVolume, SetWorldToIndexMovesTheVolumeWithoutTouchingItsValues)
{
  std::vector<float> values(27);
  for (int i = 0; i < 27; ++i)
  {
    values[i] = static_cast<float>(i);
  }
  vo::ScalarVolume volume(3, 3, 3, values.data(), vo::Mat4());
  vo::Mat4 shifted;
  shifted(0, 3) = -5.0; // world x = 5 is index 0
  volume.SetWorldToIndex(shifted);
  EXPECT_EQ(volume.WorldToIndex()(0, 3), -5.0);
  EXPECT_EQ(volume.Data(), values.data());
  EXPECT_EQ(volume.BlockMax(0), 26.f);
}
