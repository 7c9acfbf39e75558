// The packet path (src/Packet.h: eight rays per AVX2 loop for emission + absorption and
// absorption only, trilinear, equidistant, front to back) gives every pixel the bits and
// the piece count of the ray-by-ray scalar loop, on every setting it covers: both rules,
// jitter, empty-space skipping on and off, termination on and off, the regular-step fast
// path (RenderSettings::RegularStepTable) on and off, an opaque-geometry
// depth buffer, int16-exact volumes (corner layout) and float ones, images whose columns
// are not a multiple of the packet width and rays that miss the volume.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace vo_test;

namespace
{
/// The random scene with its field scaled to integers (corner layout) or left as floats.
std::unique_ptr<OwnedScene> PacketScene(bool integer, int w, int h)
{
  const auto random = RandomScene(31, w, h, 0.05, 12);
  const int n = 12;
  std::vector<float> values(random->Volume.Data(), random->Volume.Data() + n * n * n);
  std::vector<double> alpha(40), rgb(3 * 40);
  for (int i = 0; i < 40; ++i)
  {
    alpha[i] = i % 9 == 5 ? 0.995 : (i < 6 ? 0.0 : 0.02 * (i % 7)); // empty low end: skipping
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = 0.1 + 0.03 * ((i + 5 * c) % 29);
    }
  }
  double lo = 0.0, hi = 2.5;
  if (integer)
  {
    for (float& x : values)
    {
      x = std::round(x * 10000.f - 3000.f);
    }
    lo = -3000.0;
    hi = 22000.0;
  }
  auto scene = std::make_unique<OwnedScene>(vo::ScalarVolume(n, n, n, values, random->Volume.WorldToIndex()),
    vo::TransferFunctionTable(lo, hi, alpha, rgb, 0.05), random->View.Rays);
  return scene;
}
}

TEST(Packets, SameBitsAndPiecesAsTheScalarLoop)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  int settingsCompared = 0;
  for (bool integer : { true, false })
  {
    // 29 x 17: columns of 17 rays, not a multiple of 8; the perspective view's corners miss.
    const auto scene = PacketScene(integer, 29, 17);
    ASSERT_EQ(scene->Volume.CornerQuads() != nullptr, integer);
    for (auto model : { vo::OpticalModel::AbsorptionOnly, vo::OpticalModel::EmissionAbsorption })
    {
      for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Riemann })
      {
        for (int variant = 0; variant < 16; ++variant)
        {
          vo::RenderSettings s;
          s.Model = model;
          s.Rule = rule;
          s.SampleDistance = 0.013;
          s.Jitter = variant & 1;
          s.JitterSeed = 5;
          s.SkipEmptySpace = variant & 2;
          s.EarlyTerminationError = variant & 4 ? 1e-3 : 0.0;
          s.RegularStepTable = variant & 8; // the regular-step fast path's own packet loop
          const Toggled t = RenderToggled(scene->View, s, &vo::RenderSettings::Simd);
          EXPECT_TRUE(t.SameBits) << "integer " << integer << " model " << static_cast<int>(model)
                                  << " rule " << static_cast<int>(rule) << " variant " << variant;
          EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
          EXPECT_GT(t.SegmentsOn, 5000); // the rays do cross the volume
          ++settingsCompared;
        }
      }
    }
  }
  EXPECT_EQ(settingsCompared, 128);
}

// Opaque geometry in front of part of the volume cuts each ray at its own depth.
TEST(Packets, DepthBufferCutsEachRayAsTheScalarLoop)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  const int w = 23, h = 19;
  auto scene = PacketScene(true, w, h);
  std::vector<float> depth(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      depth[static_cast<std::size_t>(y) * w + x] = x < w / 2 ? 1.f : 0.2f + 0.7f * y / h;
    }
  }
  scene->View.Depth = depth.data();
  vo::RenderSettings s;
  s.SampleDistance = 0.011;
  s.EarlyTerminationError = 1e-3;
  const Toggled t = RenderToggled(scene->View, s, &vo::RenderSettings::Simd);
  EXPECT_TRUE(t.SameBits);
  EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
  scene->View.Depth = nullptr;
  vo::RenderStats uncut;
  RenderImage(scene->View, s, vo::SerialFor, &uncut);
  EXPECT_LT(t.SegmentsOn, uncut.Segments); // the depth buffer did cut rays
}

// Lanes take rays from a per-block stream: how rows are dealt to threads changes no bit.
TEST(Packets, IndependentOfThreadsAndBlocks)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  const auto scene = PacketScene(true, 37, 41);
  vo::RenderSettings s;
  s.SampleDistance = 0.009;
  s.EarlyTerminationError = 1e-3;
  vo::RenderStats serial, threaded;
  const vo::Image a = RenderImage(scene->View, s, vo::SerialFor, &serial);
  const vo::Image b = RenderImage(scene->View, s, ThreadedFor(3, 1), &threaded);
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_EQ(serial.Segments, threaded.Segments);
  s.Simd = false;
  EXPECT_TRUE(SameBits(a, RenderImage(scene->View, s, ThreadedFor(2, 5))));
}

// The regular-step fast path integrates the pieces the exact path integrates (without
// termination, whose float test may stop a step apart), and its image is a different one
// (the setting does act) within its error bound: per sample the table-spacing term
// (dSigma step)^2 / 8 (Media.h, BuildStepTable) plus float rounding; over a ray the
// per-sample errors add (|d(prod)| <= sum of |d factor|), so a channel is off by at most
// n (tableTerm + 4 * 2^-24) with n the ray's pieces.
TEST(Packets, RegularStepTableSamePiecesAndBoundedError)
{
  const auto scene = PacketScene(true, 29, 17);
  for (bool simd : { false, true })
  {
    vo::RenderSettings s;
    s.SampleDistance = 0.013;
    s.EarlyTerminationError = 0.0;
    s.Simd = simd;
    vo::RenderStats exactStats, fastStats;
    const vo::Image exact = RenderImage(scene->View, s, vo::SerialFor, &exactStats);
    s.RegularStepTable = true;
    const vo::Image fast = RenderImage(scene->View, s, vo::SerialFor, &fastStats);
    EXPECT_EQ(exactStats.Segments, fastStats.Segments);
    EXPECT_FALSE(SameBits(exact, fast));
    // The largest extinction step between neighbouring entries of PacketScene's table:
    // opacity 0.995 next to 0 or 0.12 at unit 0.05, i.e. sigma = -ln(0.005) / 0.05.
    const double dSigma = -std::log(1 - 0.995) / 0.05;
    const double tableTerm = (dSigma * s.SampleDistance) * (dSigma * s.SampleDistance) / 8 +
      2 * 0.03 * 28 * dSigma * s.SampleDistance / 8; // 2 |dC| dSigma step / 8, |dC| <= 0.03 * 28
    const double n = std::sqrt(3.0) * 2.0 / s.SampleDistance + 2; // box diagonal (index space 12 / world 2) / step
    double worst = 0;
    for (std::size_t i = 0; i < exact.Radiance.size(); ++i)
    {
      worst = std::max(worst, std::fabs(static_cast<double>(exact.Radiance[i]) - fast.Radiance[i]));
    }
    EXPECT_LE(worst, n * (tableTerm + 4 * FloatEps));
    EXPECT_GT(worst, 0.0);
  }
}
