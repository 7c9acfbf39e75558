#include "vo/Render.h"

#include "Media.h"
#include "Packet.h"
#include "Projection.h"
#include "RowChunks.h"
#include "ScatteringIntegrator.h"
#include "Traversal.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <type_traits>
#include <utility>

namespace vo
{

void Image::Resize(int w, int h)
{
  this->Width = w;
  this->Height = h;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  this->Radiance.resize(4 * n);
  this->Transmittance.resize(n);
}

void Image::Clear()
{
  std::fill(this->Radiance.begin(), this->Radiance.end(), 0.f);
  std::fill(this->Transmittance.begin(), this->Transmittance.end(), 1.f);
}

void SerialFor(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body)
{
  if (n > 0)
  {
    body(0, n);
  }
}

double TerminationTransmittance(double error, double maxSourceRadiance, double backgroundBound)
{
  constexpr double floorT = 1e-300;
  const double bound = maxSourceRadiance + std::max(backgroundBound, 0.0);
  if (!(error > 0) || !(bound < std::numeric_limits<double>::infinity()))
  {
    return floorT; // no termination asked for, or no finite bound on what it would lose
  }
  const double scale = std::max(bound, 1.0);
  return std::max(error / scale, floorT);
}

bool SimdAvailable()
{
  return detail::CpuHasAvx2();
}

std::string Validate(const Scene& scene, const RenderSettings& settings)
{
  std::ostringstream why;
  const int* dims = nullptr;
  if (scene.Classified)
  {
    if (scene.Classified->Empty())
    {
      return "the volume is empty";
    }
    if (!(scene.ClassifiedUnitDistance > 0) || !std::isfinite(scene.ClassifiedUnitDistance))
    {
      why << "the unit distance " << scene.ClassifiedUnitDistance << " is not finite and positive";
      return why.str();
    }
    dims = scene.Classified->Dimensions();
  }
  else
  {
    if (!scene.Volume || scene.Volume->Empty())
    {
      return "the volume is empty";
    }
    if (!scene.TransferFunction || scene.TransferFunction->Size() < 1)
    {
      return "the transfer function table is empty";
    }
    dims = scene.Volume->Dimensions();
  }
  if (scene.Rays.Width() <= 0 || scene.Rays.Height() <= 0)
  {
    why << "the image size " << scene.Rays.Width() << " x " << scene.Rays.Height()
        << " is not positive";
    return why.str();
  }
  if (!(settings.SampleDistance > 0) || !std::isfinite(settings.SampleDistance))
  {
    why << "the sample distance " << settings.SampleDistance << " is not finite and positive";
    return why.str();
  }
  if (settings.Blend != BlendMode::Composite && scene.Classified)
  {
    return "the non-composite blend modes project a scalar: pre-classified voxels have none";
  }
  if (settings.Blend == BlendMode::AverageIntensity &&
    !(settings.AverageIntensityRange[0] <= settings.AverageIntensityRange[1]))
  {
    why << "the average-intensity range [" << settings.AverageIntensityRange[0] << ", "
        << settings.AverageIntensityRange[1] << "] is empty";
    return why.str();
  }
  for (double v : settings.IsoValues)
  {
    if (settings.Blend == BlendMode::IsoSurface && !std::isfinite(v))
    {
      why << "the iso-surface value " << v << " is not finite";
      return why.str();
    }
  }
  const ClipPlane& slice = settings.SlicePlane;
  if (settings.Blend == BlendMode::Slice &&
    (!IsFinite(slice.Origin) || !IsFinite(slice.Normal) || !(Length(slice.Normal) > 0)))
  {
    return "the slice plane has a non-finite origin or a zero or non-finite normal";
  }
  for (const ClipPlane& plane : scene.Clip.Planes)
  {
    if (!IsFinite(plane.Origin) || !IsFinite(plane.Normal) || !(Length(plane.Normal) > 0))
    {
      return "a clipping plane has a non-finite origin or a zero or non-finite normal";
    }
  }
  if (scene.Clip.Cropping.Enabled)
  {
    const double* p = scene.Clip.Cropping.Planes;
    for (int a = 0; a < 3; ++a)
    {
      if (!std::isfinite(p[2 * a]) || !std::isfinite(p[2 * a + 1]) || !(p[2 * a] <= p[2 * a + 1]))
      {
        why << "the cropping planes of axis " << a << ", " << p[2 * a] << " and " << p[2 * a + 1]
            << ", are not finite and ordered";
        return why.str();
      }
    }
  }
  if (settings.ProgressiveLevels < 0 || settings.ProgressiveLevels > MaxProgressiveLevels)
  {
    why << "the progressive level count " << settings.ProgressiveLevels << " is not in [0, "
        << MaxProgressiveLevels << "]";
    return why.str();
  }
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 2)
    {
      why << "the volume is one point thick along axis " << a
          << ": point scalars enclose no cell, so there is nothing to integrate";
      return why.str();
    }
  }
  if (settings.Blend == BlendMode::Composite && IsScattering(settings.Model))
  {
    return detail::ValidateScattering(scene, settings);
  }
  return {};
}

namespace
{

using namespace detail;

/// A reproducible pseudo-random fraction in [0, 1) per pixel and seed (an integer hash).
double JitterFraction(int px, int py, std::uint32_t seed)
{
  std::uint32_t h = static_cast<std::uint32_t>(px) * 0x9E3779B1u ^
    static_cast<std::uint32_t>(py) * 0x85EBCA77u ^ (seed + 1u) * 0xC2B2AE3Du;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h * (1.0 / 4294967296.0);
}

/// Per-row scratch space of the traversals (reused across rays: no allocation per ray).
struct TraversalScratch
{
  std::vector<Interval> Visible, Intervals;
  std::vector<double> Cuts;
};

} // namespace

void ClipToSceneDepths(const Scene& scene, int px, int py, double& t0, double& t1)
{
  const std::size_t pixel = static_cast<std::size_t>(py) * scene.Rays.Width() + px;
  if (scene.StartDepth && scene.Depth && !(scene.StartDepth[pixel] < scene.Depth[pixel]))
  {
    t1 = t0; // an empty segment (depth is increasing along the ray): nothing to convert
    return;
  }
  if (scene.Depth && scene.Depth[pixel] < 1.0f)
  {
    t1 = std::min(t1, scene.Rays.DepthToDistance(px, py, scene.Depth[pixel]));
  }
  if (scene.StartDepth && scene.StartDepth[pixel] > 0.0f)
  {
    // Depth 0 is the near plane, where the rays start anyway (not converted: same bits).
    t0 = std::max(t0, scene.Rays.DepthToDistance(px, py, scene.StartDepth[pixel]));
  }
}

namespace
{
/// The ray of pixel (px, py) in world and index space and its visible parts (in the
/// volume's box, before the opaque geometry's depth, not clipped or cropped away) into
/// scratch.Visible; false if nothing of it is visible.
bool PixelRay(const Scene& scene, const Mat4& w2i, Vec3 boxHi, int px, int py, Ray& ray, Vec3& o,
  Vec3& d, TraversalScratch& scratch)
{
  ray = scene.Rays.Generate(px, py);
  double t0 = ray.TMin;
  double t1 = ray.TMax;
  ClipToSceneDepths(scene, px, py, t0, t1);
  o = TransformPoint(w2i, ray.Origin);
  d = TransformVector(w2i, ray.Direction);
  if (!IsFinite(o) || !IsFinite(d) || !ClipToBox(o, d, { 0, 0, 0 }, boxHi, t0, t1))
  {
    return false;
  }
  if (!scene.Clip.Active())
  {
    scratch.Visible.assign(1, { t0, t1 }); // the same bits as without clipping support
    return true;
  }
  VisibleRanges(scene.Clip, ray.Origin, ray.Direction, o, d, t0, t1, scratch.Visible);
  return !scratch.Visible.empty();
}

/// The pixels (Col0 + ColStep i, Row0 + RowStep j) of an image left of column ColEnd: one
/// pass of progressive refinement (the whole image is { 0, 1, 0, 1 }), or a tile of its
/// columns (ColumnsOf). Renderers take a range of its rows j.
struct PixelLattice
{
  int Col0 = 0;
  int ColStep = 1;
  int Row0 = 0;
  int RowStep = 1;
  int ColEnd = std::numeric_limits<int>::max(); ///< image columns from here on are not in it

  /// The image row of lattice row j.
  int Row(std::int64_t j) const { return static_cast<int>(this->Row0 + this->RowStep * j); }
  /// How many lattice rows (and columns) an image `height` rows high (`width` wide) holds.
  std::int64_t Rows(int height) const { return Count(this->Row0, this->RowStep, height); }
  std::int64_t Columns(int width) const { return Count(this->Col0, this->ColStep, this->ColumnEnd(width)); }
  /// The image column the renderers' loops stop before, in an image `width` wide.
  int ColumnEnd(int width) const { return std::min(width, this->ColEnd); }
  /// The lattice's columns [i0, i1) only.
  PixelLattice ColumnsOf(std::int64_t i0, std::int64_t i1) const
  {
    PixelLattice tile = *this;
    tile.Col0 = static_cast<int>(this->Col0 + this->ColStep * i0);
    tile.ColEnd = static_cast<int>(std::min<std::int64_t>(this->ColEnd, this->Col0 + this->ColStep * i1));
    return tile;
  }

private:
  static std::int64_t Count(int first, int step, int size)
  {
    return first < size ? (size - 1 - first) / step + 1 : 0;
  }
};

/// The equidistant lattice's anchor of pixel (px, py)'s ray: the eye's distance to t = 0,
/// plus the pixel's jitter.
double LatticeAnchor(const RenderSettings& settings, const Ray& ray, int px, int py)
{
  return ray.EyeDistance +
    (settings.Jitter ? settings.SampleDistance * JitterFraction(px, py, settings.JitterSeed) : 0.0);
}

/// Cuts each visible range of a ray (o + t d, index space) into pieces with the chosen
/// traversal, in compositing order O, and hands them to visit(a, b) until it returns
/// false. Every range is cut on the same eye-anchored lattice (equidistant) or the same
/// grid planes (walks), so clipping moves no sample: the pieces at a plane are partial.
template <CompositingOrder O, class Grid, class Visit>
void ForEachVisiblePiece(const RenderSettings& settings, const Occupancy<Grid>* occupancy,
  const Ray& ray, int px, int py, Vec3 o, Vec3 d, TraversalScratch& scratch, Visit&& visit)
{
  bool live = true;
  auto visitLive = [&](double a, double b) VO_INLINE_LAMBDA { return live = visit(a, b); };
  const std::size_t n = scratch.Visible.size();
  for (std::size_t r = 0; r < n && live; ++r)
  {
    const Interval range = scratch.Visible[O == CompositingOrder::FrontToBack ? r : n - 1 - r];
    OccupiedIntervals<Grid> occupied(occupancy, o, d, range.T0, range.T1);
    if (settings.Walk == Traversal::Equidistant)
    {
      ForEachEquidistantSegment<O>(range.T0, range.T1, LatticeAnchor(settings, ray, px, py),
        settings.SampleDistance, occupied, scratch.Intervals, visitLive);
    }
    else
    {
      scratch.Intervals.clear();
      for (Interval i; occupied.Next(i);)
      {
        scratch.Intervals.push_back(i);
      }
      GridPlaneCrossings(o, d, range.T0, range.T1,
        settings.Walk == Traversal::VoxelWalk ? 0.5 : 0.0, scratch.Cuts);
      ForEachGridPiece<O>(range.T0, range.T1, scratch.Cuts, scratch.Intervals, visitLive);
    }
  }
}

/// The regular-step fast path (RenderSettings::RegularStepTable) of one ray o + t d, ray by
/// ray: the equidistant walk of every visible range, front to back; partial pieces by the
/// exact one-sample path (medium.Piece; skipped in empty blocks, InEmptyBlock), full steps from the regular-step table at float
/// positions p0 + j dp per lattice chunk (StepPoint, ChunkAnchor), all composited in float
/// (StepCompositor). The packet loop (Packets with a step table) computes the same bits.
template <class Medium, Quadrature R>
StepCompositor RegularStepRay(const RenderSettings& settings, const Medium& medium,
  const Occupancy<typename Medium::Grid>* occupancy, float cutoff, const Ray& ray, int px, int py, Vec3 o,
  Vec3 d, const TraversalScratch& scratch, std::int64_t& segments)
{
  using Intervals = OccupiedIntervals<typename Medium::Grid>;
  const double step = settings.SampleDistance;
  const float dp[3] = { static_cast<float>(step * d.x), static_cast<float>(step * d.y),
    static_cast<float>(step * d.z) };
  StepCompositor acc;
  for (const Interval& range : scratch.Visible)
  {
    Intervals occupied(occupancy, o, d, range.T0, range.T1);
    const EquidistantLattice lattice(range.T0, range.T1, LatticeAnchor(settings, ray, px, py), step);
    EquidistantWalk<Intervals> walk(lattice, occupied);
    for (typename EquidistantWalk<Intervals>::Piece piece; walk.Next(piece);)
    {
      if (!piece.Run)
      {
        float p[3];
        RayPoint(o, d, R == Quadrature::Riemann ? piece.A : 0.5 * (piece.A + piece.B), p);
        if (piece.B > piece.A && !InEmptyBlock(occupancy, p)) // else a sliver, or nothing to add
        {
          acc.AddPiece(medium.Piece(p, piece.B - piece.A));
          ++segments;
          if (!acc.Live(cutoff))
          {
            return acc;
          }
        }
        continue;
      }
      for (std::int64_t k = piece.KBegin; k < piece.KEnd;)
      {
        const std::int64_t anchor = ChunkAnchor(k), end = std::min(piece.KEnd, anchor + RegularStepChunk);
        const double a = lattice.At(anchor);
        float p0[3];
        RayPoint(o, d, R == Quadrature::Riemann ? a : 0.5 * (a + lattice.At(anchor + 1)), p0);
        for (std::int64_t j = k - anchor; j < end - anchor; ++j)
        {
          const float fj = static_cast<float>(j);
          const float p[3] = { StepPoint(p0[0], fj, dp[0]), StepPoint(p0[1], fj, dp[1]),
            StepPoint(p0[2], fj, dp[2]) };
          float transmittance, weighted[3];
          medium.Step(p, transmittance, weighted);
          acc.AddStep(transmittance, weighted);
          ++segments;
          if (!acc.Live(cutoff))
          {
            return acc;
          }
        }
        k = end;
      }
    }
  }
  return acc;
}

/// The pixel of a float compositing state (through Compositor::Write, as every path).
template <OpticalModel M>
void WriteSteps(const StepCompositor& s, float rgba[4], float& transmittance)
{
  Compositor<M, CompositingOrder::FrontToBack> acc;
  for (int c = 0; c < 3; ++c)
  {
    acc.L[c] = s.L[c];
  }
  acc.T = s.T;
  acc.A = StepCompositor::Opacity(s.T);
  acc.Write(rgba, transmittance);
}

/// RenderRows on the packet path (Packet.h): the rays of the rows, column by column as
/// there, streamed through the packet loop a block at a time; each pixel gets the bits
/// the ray-by-ray loop gives it.
template <class Medium, Quadrature R, class View>
std::int64_t PacketRows(const Scene& scene, const RenderSettings& settings, const Medium& medium,
  const View& view, const Occupancy<typename Medium::Grid>* occupancy, double cutoff,
  Image& out, const PixelLattice& lattice, std::int64_t rowBegin, std::int64_t rowEnd,
  std::int64_t& raysHit)
{
  constexpr std::size_t Block = 256; // rays per packet stream: about 20 kB of ray state
  const auto& volume = medium.Volume;
  const Mat4& w2i = volume.WorldToIndex();
  const Vec3 boxHi = volume.IndexBoxMax();
  const int width = scene.Rays.Width();
  TraversalScratch scratch;
  std::vector<PacketRay> rays;
  std::vector<PacketResult> results(Block);
  std::vector<std::size_t> pixels;
  rays.reserve(Block);
  pixels.reserve(Block);
  std::int64_t segments = 0;
  View v = view;
  v.Medium = &medium;
  v.PieceOf = [](const void* m, const float p[3], double length) {
    return static_cast<const Medium*>(m)->Piece(p, length);
  };
  auto integrate = [&]() {
    segments += PacketsAvx2<Medium::Model, R>(
      v, occupancy, settings.SampleDistance, cutoff, rays.data(), rays.size(), results.data());
    for (std::size_t r = 0; r < rays.size(); ++r)
    {
      Compositor<Medium::Model, CompositingOrder::FrontToBack> acc;
      for (int c = 0; c < 3; ++c)
      {
        acc.L[c] = results[r].Radiance[c];
      }
      acc.T = results[r].Transmittance;
      acc.A = results[r].Opacity;
      acc.Write(&out.Radiance[4 * pixels[r]], out.Transmittance[pixels[r]]);
    }
    rays.clear();
    pixels.clear();
  };
  for (int px = lattice.Col0; px < lattice.ColumnEnd(width); px += lattice.ColStep)
  {
    for (std::int64_t row = rowBegin; row < rowEnd; ++row)
    {
      const int py = lattice.Row(row);
      const std::size_t pixel = static_cast<std::size_t>(py) * width + px;
      Ray ray;
      Vec3 o, d;
      if (!PixelRay(scene, w2i, boxHi, px, py, ray, o, d, scratch))
      {
        std::fill_n(&out.Radiance[4 * pixel], 4, 0.f);
        out.Transmittance[pixel] = 1.f;
        continue;
      }
      ++raysHit;
      const Interval range = scratch.Visible[0]; // one range: no clipping on this path
      rays.push_back({ { o.x, o.y, o.z }, { d.x, d.y, d.z }, LatticeAnchor(settings, ray, px, py),
        range.T0, range.T1 });
      pixels.push_back(pixel);
      if (rays.size() == Block)
      {
        integrate();
      }
    }
  }
  if (!rays.empty())
  {
    integrate();
  }
  return segments;
}

/// The rules that integrate a piece from what is looked up at its two ends (the analytic
/// and the pre-integrated one): consecutive pieces share an end, looked up once.
constexpr bool EndRule(Quadrature r)
{
  return r == Quadrature::Analytic || r == Quadrature::Preintegrated;
}

/// What rule R keeps of a piece end at p (Analytic: the medium's AnalyticEnd; Preintegrated:
/// the coordinate and the running integrals there).
template <Quadrature R, class Medium>
VO_INLINE auto PieceEnd(const Medium& medium, const float p[3])
{
  if constexpr (R == Quadrature::Preintegrated)
  {
    return medium.PreintegratedEnd(p);
  }
  else
  {
    return medium.AnalyticEnd(p);
  }
}

/// A piece's optics from its two ends by rule R.
template <Quadrature R, class Medium, class End>
VO_INLINE SegmentOptics PieceFromEnds(const Medium& medium, const End& a, const End& b, double length)
{
  if constexpr (R == Quadrature::Preintegrated)
  {
    return medium.Preintegrated(a, b, length);
  }
  else
  {
    return medium.Analytic(a, b, length);
  }
}

template <class Medium, CompositingOrder O, Quadrature R>
std::int64_t RenderRows(const Scene& scene, const RenderSettings& settings, const Medium& medium,
  const Occupancy<typename Medium::Grid>* occupancy, double cutoff, Image& out,
  const PixelLattice& lattice, std::int64_t rowBegin, std::int64_t rowEnd, std::int64_t& raysHit)
{
#if VO_KERNEL_HAS_AVX2
  if constexpr (Medium::Packets && O == CompositingOrder::FrontToBack && Packetable<Medium::Model, R>())
  {
    const auto* view = medium.PacketView();
    if (view && settings.Walk == Traversal::Equidistant && !scene.Clip.Active())
    {
      return PacketRows<Medium, R>(
        scene, settings, medium, *view, occupancy, cutoff, out, lattice, rowBegin, rowEnd, raysHit);
    }
  }
#endif
  constexpr bool regularRule = O == CompositingOrder::FrontToBack && (R == Quadrature::Midpoint || R == Quadrature::Riemann);
  bool regular = false; // the regular-step fast path, ray by ray
  if constexpr (regularRule)
  {
    regular = medium.RegularSteps() && settings.Walk == Traversal::Equidistant;
  }
  const auto& volume = medium.Volume;
  const Mat4& w2i = volume.WorldToIndex();
  const Vec3 boxHi = volume.IndexBoxMax();
  const int width = scene.Rays.Width();
  std::int64_t segments = 0;
  TraversalScratch scratch;
  PieceBatch batch;
  BatchOptics optics;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();

  // Column by column within the block of rows: neighbouring rays in both directions
  // follow each other, so the voxels one ray loads are still in cache for the next.
  for (int px = lattice.Col0; px < lattice.ColumnEnd(width); px += lattice.ColStep)
  {
    for (std::int64_t row = rowBegin; row < rowEnd; ++row)
    {
      const int py = lattice.Row(row);
      const std::size_t pixel = static_cast<std::size_t>(py) * width + px;
      float* rgba = &out.Radiance[4 * pixel];
      Ray ray;
      Vec3 o, d;
      if (!PixelRay(scene, w2i, boxHi, px, py, ray, o, d, scratch))
      {
        std::fill(rgba, rgba + 4, 0.f);
        out.Transmittance[pixel] = 1.f;
        continue;
      }
      ++raysHit;
      if constexpr (regularRule)
      {
        if (regular)
        {
          WriteSteps<Medium::Model>(RegularStepRay<Medium, R>(settings, medium, occupancy,
                                      static_cast<float>(cutoff), ray, px, py, o, d, scratch, segments),
            rgba, out.Transmittance[pixel]);
          continue;
        }
      }

      Compositor<Medium::Model, O> acc;
      batch.Origin = o;
      batch.Direction = d;
      auto position = [&](double t, float p[3]) { RayPoint(o, d, t, p); };
      // Trapezoid: consecutive pieces share an end, so keep the last two ends' media.
      double endT[2] = { nan, nan };
      MediumSample endMedium[2];
      auto mediumAt = [&](double t) {
        if (t == endT[0] || t == endT[1])
        {
          return endMedium[t == endT[0] ? 0 : 1];
        }
        float p[3];
        position(t, p);
        endT[1] = endT[0];
        endMedium[1] = endMedium[0];
        endT[0] = t;
        endMedium[0] = medium.At(p);
        return endMedium[0];
      };
      // Analytic, Preintegrated: consecutive pieces share an end, so keep the last end's lookup.
      double lastEndT = nan;
      decltype(PieceEnd<R>(medium, std::declval<const float*>())) lastEnd{};
      auto analyticEnd = [&](double t) VO_INLINE_LAMBDA {
        if (t != lastEndT)
        {
          float p[3];
          position(t, p);
          lastEndT = t;
          lastEnd = PieceEnd<R>(medium, p);
        }
        return lastEnd;
      };
      bool terminated = false;
      auto flush = [&]() VO_INLINE_LAMBDA { // evaluates and composites the batch
        if constexpr (Medium::Batched)
        {
          medium.Pieces(batch, optics);
          for (int k = 0; k < batch.Count && !terminated; ++k)
          {
            ++segments;
            terminated = !acc.Add(optics[k], cutoff);
          }
          batch.Count = 0;
        }
        return !terminated;
      };
      // Inlined into every traversal: this is the per-sample path.
      auto visit = [&](double a, double b) VO_INLINE_LAMBDA {
        if (!(b > a))
        {
          return true; // a rounding sliver, or a plane crossed twice at an edge
        }
        if constexpr (R == Quadrature::Trapezoid)
        {
          ++segments;
          return acc.Add(TrapezoidOptics<Medium::Model>(mediumAt(a), mediumAt(b), b - a), cutoff);
        }
        else if constexpr (EndRule(R))
        {
          ++segments;
          const auto ea = analyticEnd(a);
          return acc.Add(PieceFromEnds<R>(medium, ea, analyticEnd(b), b - a), cutoff);
        }
        else if constexpr (!Medium::Batched)
        {
          ++segments;
          float p[3];
          position(R == Quadrature::Riemann ? a : 0.5 * (a + b), p);
          return acc.Add(medium.Piece(p, b - a), cutoff);
        }
        else
        {
          // One-sample rules: pieces are evaluated a batch at a time, then composited in
          // ray order (flush counts those before a termination).
          const int k = batch.Count++;
          batch.T[k] = R == Quadrature::Riemann ? a : 0.5 * (a + b);
          batch.Length[k] = b - a;
          return !batch.Full() || flush();
        }
      };
      ForEachVisiblePiece<O>(settings, occupancy, ray, px, py, o, d, scratch, visit);
      if (batch.Count > 0)
      {
        flush();
      }

      acc.Write(rgba, out.Transmittance[pixel]);
    }
  }
  return segments;
}

/// The non-compositing blend modes: the scalar at every piece end of the visible ray
/// (no empty-space skipping and no termination: a transparent scalar can be the extreme).
template <BlendMode B, Interpolation I>
std::int64_t ProjectRows(const Scene& scene, const RenderSettings& settings, Image& out,
  const PixelLattice& lattice, std::int64_t rowBegin, std::int64_t rowEnd, std::int64_t& raysHit)
{
  const ScalarVolume& volume = *scene.Volume;
  const Mat4& w2i = volume.WorldToIndex();
  const Vec3 boxHi = volume.IndexBoxMax();
  const int width = scene.Rays.Width();
  std::int64_t segments = 0;
  TraversalScratch scratch;
  for (int px = lattice.Col0; px < lattice.ColumnEnd(width); px += lattice.ColStep)
  {
    for (std::int64_t row = rowBegin; row < rowEnd; ++row)
    {
      const int py = lattice.Row(row);
      const std::size_t pixel = static_cast<std::size_t>(py) * width + px;
      ProjectionAccumulator<B> acc(
        *scene.TransferFunction, settings, volume.RangeMin(), volume.RangeMax());
      Ray ray;
      Vec3 o, d;
      if (PixelRay(scene, w2i, boxHi, px, py, ray, o, d, scratch))
      {
        ++raysHit;
        // Consecutive pieces share an end: read each end once.
        double lastT = std::numeric_limits<double>::quiet_NaN();
        float lastS = 0;
        auto scalarAt = [&](double t) {
          if (t != lastT)
          {
            float p[3];
            RayPoint(o, d, t, p);
            lastT = t;
            lastS = volume.template Scalar<I>(p);
          }
          return lastS;
        };
        auto visit = [&](double a, double b) {
          if (b > a)
          {
            ++segments;
            const float sa = scalarAt(a);
            acc.Add(sa, scalarAt(b), b - a);
          }
          return true;
        };
        if constexpr (B == BlendMode::Slice)
        {
          // Where the ray meets the plane, if that point is in a visible range.
          const ClipPlane& plane = settings.SlicePlane;
          const double nd = Dot(plane.Normal, ray.Direction);
          const double t = Dot(plane.Normal, plane.Origin - ray.Origin) / nd;
          for (const Interval& r : scratch.Visible)
          {
            if (t >= r.T0 && t <= r.T1) // false for nd = 0 (t infinite or NaN)
            {
              ++segments;
              const float s = scalarAt(t);
              acc.Add(s, s, 0.0);
              break;
            }
          }
        }
        else
        {
          ForEachVisiblePiece<CompositingOrder::FrontToBack, ScalarVolume>(
            settings, nullptr, ray, px, py, o, d, scratch, visit);
        }
      }
      acc.Write(&out.Radiance[4 * pixel], out.Transmittance[pixel]);
    }
  }
  return segments;
}

/// Renders rows [begin, end) of a lattice into the image, counting the rays that met the
/// volume; returns the pieces integrated.
using RowRenderer =
  std::function<std::int64_t(const PixelLattice&, std::int64_t, std::int64_t, std::int64_t&)>;

/// The passes of progressive level `level` of `levels`: level 0 casts the lattice of stride
/// 2^(levels - 1); a later one, of stride s, the pixels of the s lattice not on the 2s one
/// already cast: its new rows (all s columns), then the new columns of the old rows.
std::vector<PixelLattice> LevelPasses(int level, int levels)
{
  const int s = 1 << (levels - 1 - level);
  if (level == 0)
  {
    return { { 0, s, 0, s } };
  }
  return { { 0, s, s, 2 * s }, { s, 2 * s, 0, 2 * s } };
}

/// Sets every pixel off the lattice of stride s to a copy of the lattice pixel at the
/// lower-left corner of its s x s square (the intermediate image of a progressive render).
/// Rows are written in parallel; they read only lattice pixels, which none writes.
void FillFromLattice(Image& image, int s, const ParallelFor& parallelFor)
{
  const std::size_t w = static_cast<std::size_t>(image.Width);
  // One task a band of TileRows rows (a row alone is too short a task).
  const std::int64_t bands = (image.Height + TileRows - 1) / TileRows;
  parallelFor(bands, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t y = begin * TileRows; y < std::min<std::int64_t>(end * TileRows, image.Height); ++y)
    {
      const std::size_t row = static_cast<std::size_t>(y), anchorRow = row / s * s;
      for (std::size_t x = 0; x < w; ++x)
      {
        const std::size_t from = anchorRow * w + x / s * s, to = row * w + x;
        if (from != to)
        {
          std::copy_n(&image.Radiance[4 * from], 4, &image.Radiance[4 * to]);
          image.Transmittance[to] = image.Transmittance[from];
        }
      }
    }
  });
}

/// Runs `rows` over the image level by level (one level unless progressive), each pass of
/// a level in RenderChunkCount chunks of its rows, each chunk one parallelFor over its
/// tiles (RenderTileChunks); between chunks, on the calling thread, reports progress and
/// polls abort, and after each level fills the pixels not cast yet and calls Level (see
/// RenderControl). Pixels are independent and each is cast once, so neither chunks, tiles
/// nor levels change a bit.
RenderStats RenderInChunks(Image& image, int progressiveLevels, const ParallelFor& parallelFor,
  const RenderControl& control, const RowRenderer& rows)
{
  RowWork work;
  RenderStats stats;
  const int levels = progressiveLevels + 1;
  const double pixels = static_cast<double>(image.Width) * image.Height;
  std::int64_t pixelsBefore = 0; // in the passes before this one
  for (int level = 0; level < levels && !stats.Aborted; ++level)
  {
    const std::vector<PixelLattice> passes = LevelPasses(level, levels);
    for (std::size_t p = 0; p < passes.size() && !stats.Aborted; ++p)
    {
      const PixelLattice& lattice = passes[p];
      const std::int64_t columns = lattice.Columns(image.Width);
      const bool lastPass = level + 1 == levels && p + 1 == passes.size();
      stats.Aborted = RenderTileChunks(
        lattice.Rows(image.Height), columns, parallelFor, work,
        [&](const Tile& t, std::int64_t& hit) {
          return rows(lattice.ColumnsOf(t.ColBegin, t.ColEnd), t.RowBegin, t.RowEnd, hit);
        },
        [&](std::int64_t rowsDone, bool lastChunk) {
          if (control.Progress)
          {
            control.Progress((pixelsBefore + rowsDone * columns) / pixels);
          }
          // After the last chunk the image is complete: an abort then changes nothing.
          return !(lastPass && lastChunk) && control.Abort && control.Abort();
        });
      pixelsBefore += lattice.Rows(image.Height) * columns;
    }
    if (!stats.Aborted)
    {
      if (level + 1 < levels)
      {
        FillFromLattice(image, 1 << (levels - 1 - level), parallelFor);
      }
      stats.LevelsDone = level + 1;
      if (control.Level)
      {
        control.Level(image, level, levels);
      }
    }
  }
  stats.Segments = work.Segments;
  stats.Rays = work.Rays;
  if (stats.Aborted && stats.LevelsDone == 0)
  {
    image.Clear(); // pixels that were skipped hold nothing defined
  }
  return stats;
}

/// Renders with one medium and one compositing order over all rows.
template <CompositingOrder O, class Medium>
RenderStats RenderWith(const Scene& scene, const RenderSettings& settings, const Medium& medium,
  Image& image, const ParallelFor& parallelFor, const RenderControl& control)
{
  std::unique_ptr<Occupancy<typename Medium::Grid>> occupancy;
  if (settings.SkipEmptySpace)
  {
    occupancy = std::make_unique<Occupancy<typename Medium::Grid>>(medium.Volume, medium);
  }
  const double cutoff = TerminationTransmittance(
    settings.EarlyTerminationError, medium.MaxSourceRadiance(), settings.BackgroundRadianceBound);
  // Pre-classified voxels have no running integrals: Preintegrated takes the analytic
  // rule's fallback there (the trapezoid rule).
  constexpr Quadrature preintegrated = std::is_same_v<typename Medium::Grid, ClassifiedVolume>
    ? Quadrature::Analytic
    : Quadrature::Preintegrated;
  const auto rows = settings.Rule == Quadrature::Riemann ? &RenderRows<Medium, O, Quadrature::Riemann>
    : settings.Rule == Quadrature::Trapezoid           ? &RenderRows<Medium, O, Quadrature::Trapezoid>
    : settings.Rule == Quadrature::Analytic            ? &RenderRows<Medium, O, Quadrature::Analytic>
    : settings.Rule == Quadrature::Preintegrated       ? &RenderRows<Medium, O, preintegrated>
                                                       : &RenderRows<Medium, O, Quadrature::Midpoint>;
  return RenderInChunks(image, settings.ProgressiveLevels, parallelFor, control,
    [&](const PixelLattice& lattice, std::int64_t begin, std::int64_t end, std::int64_t& hit) {
      return rows(scene, settings, medium, occupancy.get(), cutoff, image, lattice, begin, end, hit);
    });
}

template <Interpolation I>
RenderStats RenderProjection(const Scene& scene, const RenderSettings& s, Image& image,
  const ParallelFor& pf, const RenderControl& control)
{
  const auto rows = s.Blend == BlendMode::MaximumIntensity ? &ProjectRows<BlendMode::MaximumIntensity, I>
    : s.Blend == BlendMode::MinimumIntensity               ? &ProjectRows<BlendMode::MinimumIntensity, I>
    : s.Blend == BlendMode::AverageIntensity               ? &ProjectRows<BlendMode::AverageIntensity, I>
    : s.Blend == BlendMode::IsoSurface                     ? &ProjectRows<BlendMode::IsoSurface, I>
    : s.Blend == BlendMode::Slice                          ? &ProjectRows<BlendMode::Slice, I>
                                                           : &ProjectRows<BlendMode::Additive, I>;
  RenderSettings sorted = s; // iso values sorted and unique, for the crossing search
  std::sort(sorted.IsoValues.begin(), sorted.IsoValues.end());
  sorted.IsoValues.erase(std::unique(sorted.IsoValues.begin(), sorted.IsoValues.end()), sorted.IsoValues.end());
  return RenderInChunks(image, s.ProgressiveLevels, pf, control,
    [&](const PixelLattice& lattice, std::int64_t begin, std::int64_t end, std::int64_t& hit) {
      return rows(scene, sorted, image, lattice, begin, end, hit);
    });
}

/// The one place where run-time settings become a compile-time specialised integrator.
template <OpticalModel M, Interpolation I>
RenderStats RenderModel(const Scene& scene, const RenderSettings& s, Image& image,
  const ParallelFor& pf, const RenderControl& control)
{
  auto run = [&](const auto& medium) {
    return s.Order == CompositingOrder::FrontToBack
      ? RenderWith<CompositingOrder::FrontToBack>(scene, s, medium, image, pf, control)
      : RenderWith<CompositingOrder::BackToFront>(scene, s, medium, image, pf, control);
  };
  const bool regular = s.RegularStepTable && s.Walk == Traversal::Equidistant &&
    s.Order == CompositingOrder::FrontToBack && (s.Rule == Quadrature::Midpoint || s.Rule == Quadrature::Riemann);
  if (scene.Classified)
  {
    return run(ClassifiedMedium<M, I>(*scene.Classified, scene.ClassifiedUnitDistance,
      scene.ClassifiedMaxColour, s.Simd, regular ? s.SampleDistance : 0.0));
  }
  return run(TransferFunctionMedium<M, I>(*scene.Volume, *scene.TransferFunction, s.Simd,
    regular ? s.SampleDistance : 0.0, s.Rule == Quadrature::Preintegrated));
}

template <OpticalModel M>
RenderStats RenderInterpolated(const Scene& scene, const RenderSettings& s, Image& image,
  const ParallelFor& pf, const RenderControl& control)
{
  return s.Interp == Interpolation::Nearest
    ? RenderModel<M, Interpolation::Nearest>(scene, s, image, pf, control)
    : RenderModel<M, Interpolation::Trilinear>(scene, s, image, pf, control);
}

} // namespace

RenderStats Render(const Scene& scene, const RenderSettings& settings, Image& image,
  const ParallelFor& parallelFor, const RenderControl& control)
{
  // Every pixel is written, so a reused image needs no clearing.
  image.Resize(std::max(scene.Rays.Width(), 0), std::max(scene.Rays.Height(), 0));
  if (!Validate(scene, settings).empty())
  {
    image.Clear();
    return {};
  }
  if (settings.Blend != BlendMode::Composite)
  {
    return settings.Interp == Interpolation::Nearest
      ? RenderProjection<Interpolation::Nearest>(scene, settings, image, parallelFor, control)
      : RenderProjection<Interpolation::Trilinear>(scene, settings, image, parallelFor, control);
  }
  if (IsScattering(settings.Model))
  {
    RadianceAccumulator accumulator;
    const RenderStats stats = RenderScatteringSamples(scene, settings, accumulator, parallelFor, control);
    accumulator.Write(image);
    return stats;
  }
  switch (settings.Model)
  {
    case OpticalModel::EmissionOnly:
      return RenderInterpolated<OpticalModel::EmissionOnly>(scene, settings, image, parallelFor, control);
    case OpticalModel::AbsorptionOnly:
      return RenderInterpolated<OpticalModel::AbsorptionOnly>(scene, settings, image, parallelFor, control);
    case OpticalModel::EmissionAbsorption:
    default:
      return RenderInterpolated<OpticalModel::EmissionAbsorption>(scene, settings, image, parallelFor, control);
  }
}

} // namespace vo
