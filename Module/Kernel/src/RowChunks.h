// VolumeOptics kernel (internal): the one loop that renders an image's rows in chunks (see
// RenderControl), shared by the compositing renderer and the scattering passes.
#pragma once

#include "vo/Render.h"

#include <atomic>
#include <cstdint>

namespace vo
{
namespace detail
{

/// Work done by the rows of a render, summed over threads.
struct RowWork
{
  std::atomic<std::int64_t> Segments{ 0 }; ///< what each row renderer counts as its work
  std::atomic<std::int64_t> Rays{ 0 };     ///< rays that hit the volume
};

/// Runs rows(begin, end, hit) -> work over the rows [0, height) in RenderChunkCount(height)
/// chunks, each one parallelFor. After each chunk, on the calling thread, afterChunk(rows
/// done, whether it was the last chunk) reports progress and returns whether to stop (an
/// abort); returns whether it stopped.
template <class Rows, class AfterChunk>
bool RenderRowChunks(std::int64_t height, const ParallelFor& parallelFor, RowWork& work,
  const Rows& rows, const AfterChunk& afterChunk)
{
  if (height <= 0)
  {
    return false;
  }
  const std::int64_t chunks = RenderChunkCount(static_cast<int>(height));
  for (std::int64_t c = 0; c < chunks; ++c)
  {
    const std::int64_t first = height * c / chunks, last = height * (c + 1) / chunks;
    parallelFor(last - first, [&](std::int64_t begin, std::int64_t end) {
      std::int64_t hit = 0;
      work.Segments += rows(first + begin, first + end, hit);
      work.Rays += hit;
    });
    if (afterChunk(last, c + 1 == chunks))
    {
      return true;
    }
  }
  return false;
}

} // namespace detail
} // namespace vo
