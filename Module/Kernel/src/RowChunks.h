// VolumeOptics kernel (internal): the one loop that renders an image's rows in chunks (see
// RenderControl), shared by the compositing renderer and the scattering passes.
#pragma once

#include "vo/Render.h"

#include <algorithm>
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

/// One task of a chunk: rows [RowBegin, RowEnd) x columns [ColBegin, ColEnd).
struct Tile
{
  std::int64_t RowBegin, RowEnd, ColBegin, ColEnd;
};

/// A tile's rows: a renderer walks them column by column, so 8 rows are one column of a
/// packet's rays and neighbouring rays share cached voxels (tasks of 2 rows made frames
/// 1.2-1.4x slower).
constexpr std::int64_t TileRows = 8;
/// A tile's columns, at most: a band of 8 rows of the CT head's middle costs up to 13 % of
/// a 512 x 512 frame, so a chunk of whole bands cannot be shared evenly by two threads
/// (each chunk ends in a wait for its slowest task); 64 columns keep the packet loop's
/// streams (256 rays) full.
constexpr std::int64_t TileColumns = 64;
/// Tiles in a chunk, at most (wider tiles beyond): enough to share a chunk out evenly, few
/// enough that handing them out costs little (VTK 9.2's STDThread queues each task as a
/// std::function under a lock, about 2 us a task measured here).
constexpr std::int64_t TilesPerChunk = 64;

/// Runs tile(Tile, hit) -> work over rows [0, height) x columns [0, width) in
/// RenderChunkCount(height) chunks of rows, each one parallelFor over its tiles (one index
/// a tile of TileRows rows, TileColumns columns or fewer unless the chunk would have more
/// than TilesPerChunk; whichever thread is free takes the next). After
/// each chunk, on the calling thread, afterChunk(rows done, whether it was the last chunk)
/// reports progress and returns whether to stop (an abort); returns whether it stopped.
template <class Tiles, class AfterChunk>
bool RenderTileChunks(std::int64_t height, std::int64_t width, const ParallelFor& parallelFor,
  RowWork& work, const Tiles& tile, const AfterChunk& afterChunk)
{
  if (height <= 0)
  {
    return false;
  }
  const std::int64_t chunks = RenderChunkCount(static_cast<int>(height));
  for (std::int64_t c = 0; c < chunks; ++c)
  {
    const std::int64_t first = height * c / chunks, last = height * (c + 1) / chunks;
    const std::int64_t bands = (last - first + TileRows - 1) / TileRows;
    // The tiles of a band share its columns evenly.
    const std::int64_t across = std::clamp<std::int64_t>(
      (width + TileColumns - 1) / TileColumns, 1, std::max<std::int64_t>(1, TilesPerChunk / bands));
    parallelFor(bands * across, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i)
      {
        const std::int64_t band = i / across, column = i % across;
        const std::int64_t row = first + band * TileRows;
        const Tile t{ row, std::min(row + TileRows, last), width * column / across,
          width * (column + 1) / across };
        std::int64_t hit = 0;
        work.Segments += tile(t, hit);
        work.Rays += hit;
      }
    });
    if (afterChunk(last, c + 1 == chunks))
    {
      return true;
    }
  }
  return false;
}

/// RenderTileChunks with tiles of whole rows: rows(begin, end, hit) -> work.
template <class Rows, class AfterChunk>
bool RenderRowChunks(std::int64_t height, const ParallelFor& parallelFor, RowWork& work,
  const Rows& rows, const AfterChunk& afterChunk)
{
  return RenderTileChunks(height, 1, parallelFor, work,
    [&](const Tile& t, std::int64_t& hit) { return rows(t.RowBegin, t.RowEnd, hit); }, afterChunk);
}

} // namespace detail
} // namespace vo
