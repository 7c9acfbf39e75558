// The tiles a render is dealt out in (RowChunks.h): every pixel once, chunk by chunk in
// row order; and images wider than a tile identical for any thread count, on the scalar,
// the packet and the projection paths, progressive or not.
#include "KernelScenes.h"
#include "src/RowChunks.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

using namespace vo_test;

TEST(Tiles, CoverEveryPixelOnceChunkByChunk)
{
  using vo::detail::TileColumns;
  using vo::detail::TileRows;
  using vo::detail::TilesPerChunk;
  // Sizes below, at and above a tile's (8 x 64), none a multiple of the chunk count; 1000
  // x 1000 has more bands x 64-column tiles in a chunk than TilesPerChunk.
  for (std::int64_t height : { 1, 7, 8, 37, 300, 1000 })
  {
    for (std::int64_t width : { 1, 63, 64, 65, 150, 1000 })
    {
      std::vector<std::atomic<int>> visits(static_cast<std::size_t>(height * width));
      std::vector<std::int64_t> rowsDone;
      std::mutex m;
      std::int64_t tilesInChunk = 0, widestInChunk = 0;
      bool outsideChunk = false, badTile = false, tooMany = false, tooFew = false, tooWide = false;
      vo::detail::RowWork work;
      const bool stopped = vo::detail::RenderTileChunks(
        height, width, ThreadedFor(3, 2), work,
        [&](const vo::detail::Tile& t, std::int64_t& hit) -> std::int64_t {
          {
            std::lock_guard<std::mutex> lock(m);
            outsideChunk = outsideChunk || t.RowBegin < (rowsDone.empty() ? 0 : rowsDone.back());
            badTile = badTile || t.RowEnd - t.RowBegin > TileRows || t.RowEnd <= t.RowBegin ||
              t.ColEnd <= t.ColBegin;
            ++tilesInChunk;
            widestInChunk = std::max(widestInChunk, t.ColEnd - t.ColBegin);
          }
          for (std::int64_t y = t.RowBegin; y < t.RowEnd; ++y)
          {
            for (std::int64_t x = t.ColBegin; x < t.ColEnd; ++x)
            {
              ++visits[static_cast<std::size_t>(y * width + x)];
            }
          }
          hit = (t.RowEnd - t.RowBegin) * (t.ColEnd - t.ColBegin);
          return 2 * hit;
        },
        [&](std::int64_t done, bool) {
          const std::int64_t bands = (done - (rowsDone.empty() ? 0 : rowsDone.back()) + TileRows - 1) / TileRows;
          // Few enough tasks to hand out cheaply; enough to share the chunk out, tiles no
          // wider than TileColumns unless that would make too many.
          tooMany = tooMany || tilesInChunk > std::max(TilesPerChunk, bands);
          const std::int64_t wanted = bands * ((width + TileColumns - 1) / TileColumns);
          tooFew = tooFew || tilesInChunk < std::min(wanted, TilesPerChunk / 2);
          tooWide = tooWide || (widestInChunk > TileColumns && tilesInChunk < TilesPerChunk / 2);
          tilesInChunk = widestInChunk = 0;
          rowsDone.push_back(done);
          return false;
        });
      const std::string size = std::to_string(height) + " x " + std::to_string(width);
      EXPECT_FALSE(stopped);
      EXPECT_FALSE(badTile) << size;
      EXPECT_FALSE(outsideChunk) << "a tile of a chunk not yet reported done, " << size;
      EXPECT_FALSE(tooMany) << size;
      EXPECT_FALSE(tooFew) << size;
      EXPECT_FALSE(tooWide) << size;
      ASSERT_EQ(rowsDone.size(), static_cast<std::size_t>(vo::RenderChunkCount(static_cast<int>(height))));
      EXPECT_EQ(rowsDone.back(), height);
      for (std::size_t i = 1; i < rowsDone.size(); ++i)
      {
        EXPECT_GT(rowsDone[i], rowsDone[i - 1]);
      }
      int wrong = 0;
      for (const auto& v : visits)
      {
        wrong += v != 1;
      }
      EXPECT_EQ(wrong, 0) << size;
      EXPECT_EQ(work.Rays, height * width);
      EXPECT_EQ(work.Segments, 2 * height * width);
    }
  }
}

TEST(Tiles, AbortSkipsTheRemainingChunks)
{
  constexpr std::int64_t height = 100, width = 130;
  std::atomic<std::int64_t> cast{ 0 };
  std::vector<std::int64_t> rowsDone;
  vo::detail::RowWork work;
  const bool stopped = vo::detail::RenderTileChunks(
    height, width, ThreadedFor(2, 1), work,
    [&](const vo::detail::Tile& t, std::int64_t&) -> std::int64_t {
      cast += (t.RowEnd - t.RowBegin) * (t.ColEnd - t.ColBegin);
      return 0;
    },
    [&](std::int64_t done, bool) {
      rowsDone.push_back(done);
      return rowsDone.size() == 2;
    });
  EXPECT_TRUE(stopped);
  ASSERT_EQ(rowsDone.size(), 2u);
  EXPECT_EQ(cast, rowsDone[1] * width) << "exactly the rows of the two chunks done";
}

namespace
{
/// RandomScene with its field scaled to integers: the corner layout, so the packet path.
std::unique_ptr<OwnedScene> IntegerScene(int w, int h)
{
  constexpr int n = 12;
  const auto random = RandomScene(31, w, h, 0.05, n);
  std::vector<float> values(random->Volume.Data(), random->Volume.Data() + n * n * n);
  for (float& x : values)
  {
    x = std::round(x * 10000.f - 3000.f);
  }
  std::vector<double> alpha(40), rgb(3 * 40);
  for (int i = 0; i < 40; ++i)
  {
    alpha[i] = i % 9 == 5 ? 0.995 : (i < 6 ? 0.0 : 0.02 * (i % 7));
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = 0.1 + 0.03 * ((i + 5 * c) % 29);
    }
  }
  return std::make_unique<OwnedScene>(vo::ScalarVolume(n, n, n, values, random->Volume.WorldToIndex()),
    vo::TransferFunctionTable(-3000.0, 22000.0, alpha, rgb, 0.05), random->View.Rays);
}
}

// 150 columns: three tiles a band, of unequal widths (50 each: 150 / 3), and at the
// coarse progressive levels fewer lattice columns than a tile.
TEST(Tiles, WideImagesIdenticalForAnyThreadCount)
{
  constexpr int W = 150, H = 41;
  const auto random = RandomScene(3, W, H);
  const auto integer = IntegerScene(W, H);
  ASSERT_NE(integer->Volume.CornerQuads(), nullptr);
  struct Case
  {
    const char* Name;
    const vo::Scene* Scene;
    vo::RenderSettings Settings;
  };
  std::vector<Case> cases;
  vo::RenderSettings s;
  s.SampleDistance = 0.01;
  s.EarlyTerminationError = 1e-3;
  cases.push_back({ "scalar path, front to back", &random->View, s });
  s.Order = vo::CompositingOrder::BackToFront;
  cases.push_back({ "scalar path, back to front", &random->View, s });
  s.Order = vo::CompositingOrder::FrontToBack;
  cases.push_back({ "corner layout (packets where AVX2 runs)", &integer->View, s });
  s.Blend = vo::BlendMode::MaximumIntensity;
  cases.push_back({ "maximum intensity", &random->View, s });
  for (const Case& c : cases)
  {
    vo::RenderStats serialStats;
    const vo::Image serial = RenderImage(*c.Scene, c.Settings, vo::SerialFor, &serialStats);
    for (int levels : { 0, 3 })
    {
      vo::RenderSettings p = c.Settings;
      p.ProgressiveLevels = levels;
      for (int threads : { 2, 3 })
      {
        vo::RenderStats stats;
        const vo::Image img = RenderImage(*c.Scene, p, ThreadedFor(threads, threads - 1), &stats);
        EXPECT_TRUE(SameBits(serial, img)) << c.Name << ", " << levels << " levels, " << threads << " threads";
        EXPECT_EQ(stats.Segments, serialStats.Segments) << c.Name;
        EXPECT_EQ(stats.Rays, serialStats.Rays) << c.Name;
      }
    }
  }
}
