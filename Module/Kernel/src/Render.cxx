#include "vo/Render.h"

#include "Media.h"
#include "Traversal.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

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
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 2)
    {
      why << "the volume is one point thick along axis " << a
          << ": point scalars enclose no cell, so there is nothing to integrate";
      return why.str();
    }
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

template <class Medium, CompositingOrder O, Quadrature R>
std::int64_t RenderRows(const Scene& scene, const RenderSettings& settings, const Medium& medium,
  const Occupancy<typename Medium::Grid>* occupancy, double cutoff, Image& out,
  std::int64_t rowBegin, std::int64_t rowEnd, std::int64_t& raysHit)
{
  const auto& volume = medium.Volume;
  const double step = settings.SampleDistance;
  const Mat4& w2i = volume.WorldToIndex();
  const Vec3 boxLo{ 0, 0, 0 };
  const Vec3 boxHi = volume.IndexBoxMax();
  const int width = scene.Rays.Width();
  std::int64_t segments = 0;
  std::vector<Interval> intervals;
  std::vector<double> cuts;
  PieceBatch batch;
  BatchOptics optics;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();

  // Column by column within the block of rows: neighbouring rays in both directions
  // follow each other, so the voxels one ray loads are still in cache for the next.
  for (int px = 0; px < width; ++px)
  {
    for (std::int64_t py = rowBegin; py < rowEnd; ++py)
    {
      const std::size_t pixel = static_cast<std::size_t>(py) * width + px;
      const Ray ray = scene.Rays.Generate(px, static_cast<int>(py));
      double t0 = ray.TMin;
      double t1 = ray.TMax;
      if (scene.Depth && scene.Depth[pixel] < 1.0f)
      {
        t1 = std::min(t1, scene.Rays.DepthToDistance(px, static_cast<int>(py), scene.Depth[pixel]));
      }
      const Vec3 o = TransformPoint(w2i, ray.Origin);
      const Vec3 d = TransformVector(w2i, ray.Direction);
      float* rgba = &out.Radiance[4 * pixel];
      if (!IsFinite(o) || !IsFinite(d) || !ClipToBox(o, d, boxLo, boxHi, t0, t1))
      {
        std::fill(rgba, rgba + 4, 0.f);
        out.Transmittance[pixel] = 1.f;
        continue;
      }
      ++raysHit;
      OccupiedIntervals<typename Medium::Grid> occupied(occupancy, o, d, t0, t1);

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
        else if constexpr (R == Quadrature::Analytic)
        {
          ++segments;
          float pa[3], pb[3];
          position(a, pa);
          position(b, pb);
          return acc.Add(medium.Analytic(pa, pb, b - a), cutoff);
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
      if (settings.Walk == Traversal::Equidistant)
      {
        const double eye = ray.EyeDistance +
          (settings.Jitter ? step * JitterFraction(px, static_cast<int>(py), settings.JitterSeed) : 0.0);
        ForEachEquidistantSegment<O>(t0, t1, eye, step, occupied, intervals, visit);
      }
      else
      {
        intervals.clear();
        for (Interval i; occupied.Next(i);)
        {
          intervals.push_back(i);
        }
        GridPlaneCrossings(o, d, t0, t1, settings.Walk == Traversal::VoxelWalk ? 0.5 : 0.0, cuts);
        ForEachGridPiece<O>(t0, t1, cuts, intervals, visit);
      }
      if (batch.Count > 0)
      {
        flush();
      }

      acc.Write(rgba, out.Transmittance[pixel]);
    }
  }
  return segments;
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
  const auto rows = settings.Rule == Quadrature::Riemann ? &RenderRows<Medium, O, Quadrature::Riemann>
    : settings.Rule == Quadrature::Trapezoid           ? &RenderRows<Medium, O, Quadrature::Trapezoid>
    : settings.Rule == Quadrature::Analytic            ? &RenderRows<Medium, O, Quadrature::Analytic>
                                                       : &RenderRows<Medium, O, Quadrature::Midpoint>;
  std::atomic<std::int64_t> segments{ 0 }, rays{ 0 }, rowsDone{ 0 };
  std::atomic<bool> aborted{ false };
  const std::thread::id caller = std::this_thread::get_id();
  parallelFor(image.Height, [&](std::int64_t begin, std::int64_t end) {
    if (aborted)
    {
      return;
    }
    std::int64_t hit = 0;
    segments += rows(scene, settings, medium, occupancy.get(), cutoff, image, begin, end, hit);
    rays += hit;
    const std::int64_t done = rowsDone += end - begin;
    if (std::this_thread::get_id() == caller)
    {
      if (control.Abort && control.Abort())
      {
        aborted = true;
      }
      if (control.Progress)
      {
        control.Progress(static_cast<double>(done) / image.Height);
      }
    }
  });
  RenderStats stats;
  stats.Segments = segments;
  stats.Rays = rays;
  stats.Aborted = aborted;
  if (stats.Aborted)
  {
    image.Clear(); // rows that were skipped hold nothing defined
  }
  else if (control.Progress)
  {
    control.Progress(1.0); // the last block may have finished on another thread
  }
  return stats;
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
  if (scene.Classified)
  {
    return run(ClassifiedMedium<M, I>(
      *scene.Classified, scene.ClassifiedUnitDistance, scene.ClassifiedMaxColour));
  }
  return run(TransferFunctionMedium<M, I>(*scene.Volume, *scene.TransferFunction, s.Simd));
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
