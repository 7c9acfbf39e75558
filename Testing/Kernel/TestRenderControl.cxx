// Progress and abort under a thread pool that never runs work on the calling thread (as
// VTK's STDThread backend): both must still reach the caller, between chunks of rows.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <thread>

using namespace vo_test;

namespace
{
/// Runs every body on one other thread, never on the caller.
void OtherThreadFor(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body)
{
  std::thread worker([&]() {
    for (std::int64_t b = 0; b < n; b += 2)
    {
      body(b, std::min(n, b + 2));
    }
  });
  worker.join();
}

vo::RenderSettings Settings()
{
  vo::RenderSettings s;
  s.SampleDistance = 0.01;
  return s;
}
}

TEST(RenderControl, ProgressRisesToOneOnTheCallingThread)
{
  constexpr int W = 21, H = 37; // more rows than chunks, not a multiple of their number
  auto scene = RandomScene(5, W, H);
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<double> progress;
  bool onCaller = true;
  vo::RenderControl control;
  control.Progress = [&](double f) {
    progress.push_back(f);
    onCaller = onCaller && std::this_thread::get_id() == caller;
  };
  int polls = 0;
  control.Abort = [&]() {
    onCaller = onCaller && std::this_thread::get_id() == caller;
    ++polls;
    return false;
  };
  vo::Image img;
  const vo::RenderStats stats = vo::Render(scene->View, Settings(), img, OtherThreadFor, control);
  EXPECT_FALSE(stats.Aborted);
  EXPECT_TRUE(onCaller);
  ASSERT_EQ(progress.size(), static_cast<std::size_t>(vo::RenderChunkCount(H)));
  EXPECT_EQ(polls, vo::RenderChunkCount(H) - 1) << "no poll after the last chunk: the image is complete";
  for (std::size_t i = 1; i < progress.size(); ++i)
  {
    EXPECT_GT(progress[i], progress[i - 1]);
  }
  EXPECT_GT(progress.front(), 0.0);
  EXPECT_EQ(progress.back(), 1.0);
  // Chunking changes no bit: the same image as one serial pass without hooks.
  EXPECT_TRUE(SameBits(img, RenderImage(scene->View, Settings())));
}

TEST(RenderControl, AbortAfterTheFirstChunkStopsTheRender)
{
  constexpr int W = 21, H = 37;
  // Every ray meets this medium, so the first chunk has pieces to count.
  const vo::Vec3 size{ 1, 1, 1 };
  auto scene = std::make_unique<OwnedScene>(
    MakeVolume(3, 3, 3, size, [](double x, double, double z) { return static_cast<float>(x * z); }),
    ConstantTable(0.3, { 1, 0.5, 0.2 }, 0.1), TopDownCamera(size, W, H));
  vo::RenderStats full;
  RenderImage(scene->View, Settings(), vo::SerialFor, &full);
  int progressCalls = 0;
  vo::RenderControl control;
  control.Progress = [&](double) { ++progressCalls; };
  control.Abort = []() { return true; };
  vo::Image img;
  const vo::RenderStats stats = vo::Render(scene->View, Settings(), img, OtherThreadFor, control);
  EXPECT_TRUE(stats.Aborted);
  EXPECT_EQ(progressCalls, 1);
  // One chunk of H / RenderChunkCount(H) rows was rendered: fewer pieces than the whole image.
  EXPECT_GT(stats.Segments, 0);
  EXPECT_LT(stats.Segments, full.Segments / 4);
  EXPECT_TRUE(Transparent(img)) << "an aborted render is transparent";
}

TEST(RenderControl, FewerRowsThanChunks)
{
  auto scene = RandomScene(5, 9, 3);
  std::vector<double> progress;
  vo::RenderControl control;
  control.Progress = [&](double f) { progress.push_back(f); };
  vo::Image img;
  vo::Render(scene->View, Settings(), img, OtherThreadFor, control);
  EXPECT_EQ(progress, (std::vector<double>{ 1.0 / 3, 2.0 / 3, 1.0 }));
}
