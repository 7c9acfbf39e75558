// Progressive refinement (RenderSettings::ProgressiveLevels): the finished image is the
// one-pass image bit for bit, each pixel is cast once, every intermediate image holds
// only copies of cast pixels, and an abort leaves the last level's image.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_test;

namespace
{
/// Whether pixel `to` of `a` holds the bits of pixel `from` of `b`.
bool SamePixel(const vo::Image& a, std::size_t to, const vo::Image& b, std::size_t from)
{
  return std::memcmp(&a.Radiance[4 * to], &b.Radiance[4 * from], 4 * sizeof(float)) == 0 &&
    std::memcmp(&a.Transmittance[to], &b.Transmittance[from], sizeof(float)) == 0;
}

/// The pixel of the lower-left corner of (x, y)'s s x s square: where a level of stride s
/// takes the value of a pixel not cast yet.
std::size_t Anchor(int x, int y, int s, int width)
{
  return static_cast<std::size_t>(y / s * s) * width + x / s * s;
}

struct Case
{
  const char* Name;
  vo::RenderSettings Settings;
};

std::vector<Case> Cases()
{
  std::vector<Case> cases;
  vo::RenderSettings s;
  s.SampleDistance = 0.02;
  cases.push_back({ "equidistant midpoint", s });
  vo::RenderSettings jitter = s;
  jitter.Jitter = true; // the jitter hashes the pixel's own coordinates
  jitter.JitterSeed = 7;
  cases.push_back({ "jittered", jitter });
  vo::RenderSettings cell = s;
  cell.Walk = vo::Traversal::CellWalk;
  cell.Rule = vo::Quadrature::Trapezoid;
  cases.push_back({ "cell walk trapezoid", cell });
  vo::RenderSettings voxel = s;
  voxel.Walk = vo::Traversal::VoxelWalk;
  voxel.Model = vo::OpticalModel::EmissionOnly;
  cases.push_back({ "voxel walk emission only", voxel });
  vo::RenderSettings absorb = s;
  absorb.Model = vo::OpticalModel::AbsorptionOnly;
  absorb.Order = vo::CompositingOrder::BackToFront;
  absorb.Rule = vo::Quadrature::Riemann;
  cases.push_back({ "absorption back to front", absorb });
  vo::RenderSettings mip = s;
  mip.Blend = vo::BlendMode::MaximumIntensity;
  cases.push_back({ "maximum intensity", mip });
  return cases;
}
}

TEST(Progressive, FinishedImageIsTheOnePassImageBitForBit)
{
  // Sizes that are no multiple of the first stride, a one-row and a one-column image.
  const int sizes[][2] = { { 37, 29 }, { 64, 48 }, { 1, 13 }, { 11, 1 } };
  for (const Case& c : Cases())
  {
    for (const auto& size : sizes)
    {
      auto scene = RandomScene(11, size[0], size[1]);
      vo::RenderStats onePass;
      const vo::Image reference = RenderImage(scene->View, c.Settings, vo::SerialFor, &onePass);
      for (int levels : { 1, 3, 5 })
      {
        vo::RenderSettings s = c.Settings;
        s.ProgressiveLevels = levels;
        vo::RenderStats stats;
        const vo::Image img = RenderImage(scene->View, s, ThreadedFor(3, 2), &stats);
        EXPECT_TRUE(SameBits(img, reference)) << c.Name << ", " << size[0] << " x " << size[1]
                                              << ", " << levels << " levels";
        // Each pixel is cast once: the same rays and pieces as the one-pass render.
        EXPECT_EQ(stats.Rays, onePass.Rays) << c.Name;
        EXPECT_EQ(stats.Segments, onePass.Segments) << c.Name;
        EXPECT_EQ(stats.LevelsDone, levels + 1);
        EXPECT_FALSE(stats.Aborted);
      }
    }
  }
}

TEST(Progressive, EachLevelHoldsOnlyCastPixels)
{
  constexpr int W = 45, H = 38, N = 4;
  for (const Case& c : Cases())
  {
    auto scene = RandomScene(3, W, H);
    const vo::Image reference = RenderImage(scene->View, c.Settings);
    vo::RenderSettings s = c.Settings;
    s.ProgressiveLevels = N;
    std::vector<int> levelsSeen;
    std::vector<double> progress;
    vo::RenderControl control;
    control.Progress = [&](double f) { progress.push_back(f); };
    control.Level = [&](const vo::Image& img, int level, int levels) {
      levelsSeen.push_back(level);
      EXPECT_EQ(levels, N + 1);
      ASSERT_EQ(img.Width, W);
      ASSERT_EQ(img.Height, H);
      // After level k the 2^(N-k) lattice is cast; every pixel is the cast pixel at the
      // corner of its square (exactly the one-pass pixel there: the same ray, the same code).
      const int stride = 1 << (N - level);
      // Progress counts the pixels cast: the whole lattice, ceil(W / s) ceil(H / s).
      const int lattice = ((W + stride - 1) / stride) * ((H + stride - 1) / stride);
      ASSERT_FALSE(progress.empty());
      EXPECT_EQ(progress.back(), static_cast<double>(lattice) / (W * H)) << c.Name;
      for (int y = 0; y < H; ++y)
      {
        for (int x = 0; x < W; ++x)
        {
          const std::size_t pixel = static_cast<std::size_t>(y) * W + x;
          ASSERT_TRUE(SamePixel(img, pixel, reference, Anchor(x, y, stride, W)))
            << c.Name << ", level " << level << ", pixel " << x << ", " << y;
        }
      }
    };
    vo::Image img;
    vo::Render(scene->View, s, img, ThreadedFor(2), control);
    EXPECT_EQ(levelsSeen, (std::vector<int>{ 0, 1, 2, 3, 4 })) << c.Name;
    ASSERT_FALSE(progress.empty());
    for (std::size_t i = 1; i < progress.size(); ++i)
    {
      EXPECT_GE(progress[i], progress[i - 1]) << c.Name;
    }
    EXPECT_EQ(progress.back(), 1.0) << c.Name;
  }
}

TEST(Progressive, AbortAfterALevelLeavesItsFiniteImage)
{
  constexpr int W = 40, H = 33, N = 3;
  auto scene = RandomScene(8, W, H);
  vo::RenderSettings s;
  s.SampleDistance = 0.02;
  const vo::Image reference = RenderImage(scene->View, s);
  s.ProgressiveLevels = N;
  for (int stopAfter = 0; stopAfter < N; ++stopAfter)
  {
    bool stop = false;
    vo::RenderControl control;
    control.Level = [&](const vo::Image&, int level, int) { stop = level == stopAfter; };
    control.Abort = [&]() { return stop; };
    vo::Image img;
    const vo::RenderStats stats = vo::Render(scene->View, s, img, vo::SerialFor, control);
    EXPECT_TRUE(stats.Aborted);
    EXPECT_EQ(stats.LevelsDone, stopAfter + 1);
    // The poll comes after the next level's first chunk: each pixel is either cast (the
    // one-pass pixel) or the copy of its square's corner at the level completed.
    const int stride = 1 << (N - stopAfter);
    int cast = 0, copied = 0;
    for (int y = 0; y < H; ++y)
    {
      for (int x = 0; x < W; ++x)
      {
        const std::size_t pixel = static_cast<std::size_t>(y) * W + x;
        for (int k = 0; k < 4; ++k)
        {
          ASSERT_TRUE(std::isfinite(img.Radiance[4 * pixel + k]));
        }
        ASSERT_TRUE(img.Transmittance[pixel] >= 0.f && img.Transmittance[pixel] <= 1.f);
        const bool isCast = SamePixel(img, pixel, reference, pixel);
        const bool isCopy = SamePixel(img, pixel, reference, Anchor(x, y, stride, W));
        ASSERT_TRUE(isCast || isCopy) << "pixel " << x << ", " << y << " after level " << stopAfter;
        cast += isCast && Anchor(x, y, stride, W) != pixel;
        copied += !isCast;
      }
    }
    EXPECT_GT(copied, 0) << "the render stopped before the end";
    EXPECT_GT(cast, 0) << "the next level's first chunk was cast";
  }
}

TEST(Progressive, AbortBeforeTheFirstLevelIsTransparent)
{
  auto scene = RandomScene(8, 40, 200); // enough rows for several chunks at level 0
  vo::RenderSettings s;
  s.SampleDistance = 0.02;
  s.ProgressiveLevels = 2;
  int levelCalls = 0;
  vo::RenderControl control;
  control.Level = [&](const vo::Image&, int, int) { ++levelCalls; };
  control.Abort = []() { return true; };
  vo::Image img;
  const vo::RenderStats stats = vo::Render(scene->View, s, img, vo::SerialFor, control);
  EXPECT_TRUE(stats.Aborted);
  EXPECT_EQ(stats.LevelsDone, 0);
  EXPECT_EQ(levelCalls, 0);
  EXPECT_TRUE(Transparent(img)) << "an abort before level 0 leaves a transparent image";
}

TEST(Progressive, LevelCountOutOfRangeIsRejected)
{
  auto scene = RandomScene(1, 4, 4);
  vo::RenderSettings s;
  s.ProgressiveLevels = -1;
  EXPECT_NE(vo::Validate(scene->View, s).find("progressive"), std::string::npos);
  s.ProgressiveLevels = vo::MaxProgressiveLevels + 1;
  EXPECT_NE(vo::Validate(scene->View, s).find("progressive"), std::string::npos);
  s.ProgressiveLevels = vo::MaxProgressiveLevels; // a first level of one pixel
  EXPECT_EQ(vo::Validate(scene->View, s), "");
  s.SampleDistance = 0.05;
  vo::RenderSettings onePass = s;
  onePass.ProgressiveLevels = 0;
  EXPECT_TRUE(SameBits(RenderImage(scene->View, s), RenderImage(scene->View, onePass)));
}
