#include "vo/Render.h"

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
  if (!(error > 0))
  {
    return floorT;
  }
  const double scale = std::max(maxSourceRadiance + std::max(backgroundBound, 0.0), 1.0);
  return std::max(error / scale, floorT);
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

/// A part [T0, T1) of a ray where the medium may be non-empty.
struct Interval
{
  double T0, T1;
};

/// Which blocks of the volume can contribute: the medium decides from a block's value
/// range (for a TF, whether any entry that range can reach has nonzero extinction). Samples
/// in an empty block would add exactly nothing (transmittance 1, radiance 0), so skipping
/// them changes no bit of the image.
template <class Grid>
class Occupancy
{
public:
  template <class Medium>
  Occupancy(const Grid& volume, const Medium& medium)
    : Volume(&volume)
  {
    const int* nb = volume.BlockCounts();
    const std::int64_t count = static_cast<std::int64_t>(nb[0]) * nb[1] * nb[2];
    this->Occupied.resize(count);
    for (std::int64_t b = 0; b < count; ++b)
    {
      const float lo = volume.BlockMin(b), hi = volume.BlockMax(b);
      // A block of only NaN points (lo > hi) is empty space.
      this->Occupied[b] = lo <= hi && medium.MayContribute(lo, hi);
    }
  }

  /// The occupied parts of the ray range [t0, t1], in order, adjacent ones merged,
  /// found by a 3-D DDA over the blocks (ray o + t d in index space).
  void Intervals(Vec3 o, Vec3 d, double t0, double t1, std::vector<Interval>& out) const
  {
    out.clear();
    const int* nb = this->Volume->BlockCounts();
    constexpr double size = Grid::BlockCells;
    int b[3], stepDir[3];
    double tNext[3];
    for (int a = 0; a < 3; ++a)
    {
      const double p = o[a] + t0 * d[a];
      b[a] = std::clamp(static_cast<int>(std::floor(p / size)), 0, nb[a] - 1);
      if (d[a] > 0)
      {
        stepDir[a] = 1;
        tNext[a] = ((b[a] + 1) * size - o[a]) / d[a];
      }
      else if (d[a] < 0)
      {
        stepDir[a] = -1;
        tNext[a] = (b[a] * size - o[a]) / d[a];
      }
      else
      {
        stepDir[a] = 0;
        tNext[a] = std::numeric_limits<double>::infinity();
      }
    }
    double t = t0;
    const int maxSteps = nb[0] + nb[1] + nb[2] + 3;
    for (int s = 0; s < maxSteps && t < t1; ++s)
    {
      const int a = tNext[0] < tNext[1] ? (tNext[0] < tNext[2] ? 0 : 2) : (tNext[1] < tNext[2] ? 1 : 2);
      const double exit = std::min(tNext[a], t1);
      const std::int64_t id = b[0] + static_cast<std::int64_t>(nb[0]) * (b[1] + static_cast<std::int64_t>(nb[1]) * b[2]);
      if (this->Occupied[id] && exit > t)
      {
        if (!out.empty() && out.back().T1 == t)
        {
          out.back().T1 = exit;
        }
        else
        {
          out.push_back({ t, exit });
        }
      }
      t = exit;
      b[a] += stepDir[a];
      if (b[a] < 0 || b[a] >= nb[a])
      {
        break;
      }
      // From the origin, not by accumulation: boundaries stay where the grid has them.
      tNext[a] = ((stepDir[a] > 0 ? b[a] + 1 : b[a]) * size - o[a]) / d[a];
    }
  }

private:
  const Grid* Volume;
  std::vector<unsigned char> Occupied;
};

/// Equidistant traversal: the ray range [t0, t1] cut at the lattice of distances
/// k * step from the eye (k integer; `eyeDistance` is the eye's distance to t = 0), so
/// samples move neither with the volume nor with the clipping planes. Interior pieces
/// are full steps; the first and last are partial and always visited. A full step is
/// visited if its midpoint lies in one of the occupied `intervals`. Positions come from
/// the integer k, never from a running sum. Each piece goes to visit(a, b, isFullStep);
/// visiting stops when it returns false.
template <CompositingOrder O, class Visit>
void ForEachEquidistantSegment(double t0, double t1, double eyeDistance, double step,
  const std::vector<Interval>& intervals, Visit&& visit)
{
  const double first = std::floor((t0 + eyeDistance) / step) + 1.0; // strictly after t0
  const double last = std::ceil((t1 + eyeDistance) / step) - 1.0;   // strictly before t1
  if (first > last)
  {
    visit(t0, t1, false);
    return;
  }
  const auto k0 = static_cast<std::int64_t>(first);
  const auto k1 = static_cast<std::int64_t>(last);
  auto at = [&](std::int64_t k) { return static_cast<double>(k) * step - eyeDistance; };
  // Full steps [at(k), at(k + 1)] whose midpoint lies in [i.T0, i.T1), within [k0, k1).
  auto range = [&](const Interval& i, std::int64_t& kb, std::int64_t& ke) {
    kb = std::max(k0, static_cast<std::int64_t>(std::ceil((i.T0 + eyeDistance) / step - 0.5)));
    ke = std::min(k1, static_cast<std::int64_t>(std::ceil((i.T1 + eyeDistance) / step - 0.5)));
  };
  std::int64_t kb, ke;
  if constexpr (O == CompositingOrder::FrontToBack)
  {
    if (!visit(t0, at(k0), false))
    {
      return;
    }
    for (const Interval& i : intervals)
    {
      range(i, kb, ke);
      for (std::int64_t k = kb; k < ke; ++k)
      {
        if (!visit(at(k), at(k + 1), true))
        {
          return;
        }
      }
    }
    visit(at(k1), t1, false);
  }
  else
  {
    visit(at(k1), t1, false);
    for (auto i = intervals.rbegin(); i != intervals.rend(); ++i)
    {
      range(*i, kb, ke);
      for (std::int64_t k = ke - 1; k >= kb; --k)
      {
        visit(at(k), at(k + 1), true);
      }
    }
    visit(t0, at(k0), false);
  }
}

template <OpticalModel M>
constexpr OpticsFunction ModelOptics()
{
  if constexpr (M == OpticalModel::EmissionOnly)
  {
    return &TransferFunctionTable::EmissionOnly;
  }
  else if constexpr (M == OpticalModel::AbsorptionOnly)
  {
    return &TransferFunctionTable::AbsorptionOnly;
  }
  else
  {
    return &TransferFunctionTable::EmissionAbsorption;
  }
}

/// Radiance and transmittance along one ray, composited segment by segment in double
/// precision (a float product of 1e6 factors near 1 drifts by percent).
template <OpticalModel M, CompositingOrder O>
struct Compositor
{
  static constexpr bool Emits = M != OpticalModel::AbsorptionOnly;
  static constexpr bool Absorbs = M != OpticalModel::EmissionOnly;

  double L[3] = { 0, 0, 0 };
  double T = 1.0;

  /// Adds the next segment; returns false once the rest of the ray cannot matter.
  bool Add(const SegmentOptics& s, double cutoff)
  {
    if constexpr (O == CompositingOrder::FrontToBack)
    {
      if constexpr (Emits)
      {
        for (int c = 0; c < 3; ++c)
        {
          this->L[c] += this->T * s.Radiance[c];
        }
      }
      if constexpr (Absorbs)
      {
        this->T *= s.Transmittance;
        return this->T > cutoff;
      }
      return true;
    }
    else
    {
      for (int c = 0; c < 3; ++c)
      {
        if constexpr (Absorbs)
        {
          this->L[c] *= s.Transmittance;
        }
        if constexpr (Emits)
        {
          this->L[c] += s.Radiance[c];
        }
      }
      if constexpr (Absorbs)
      {
        this->T *= s.Transmittance;
      }
      return true;
    }
  }
};

/// A scalar volume seen through a transfer function (post-classification: interpolate
/// the field, then classify the sample).
template <OpticalModel M, Interpolation I>
class TransferFunctionMedium
{
public:
  using Grid = ScalarVolume;
  static constexpr OpticalModel Model = M;

  TransferFunctionMedium(const ScalarVolume& v, const TransferFunctionTable& tf, double step)
    : Volume(v)
    , Tf(tf)
    , Full(tf, step, ModelOptics<M>())
  {
    const int n = tf.Size();
    this->Nonzero.assign(n + 1, 0); // prefix counts of entries with extinction > 0
    for (int i = 0; i < n; ++i)
    {
      this->Nonzero[i + 1] = this->Nonzero[i] + (tf.Entry(i).Extinction > 0.f);
    }
  }

  const Grid& Volume;

  SegmentOptics FullStep(const float p[3]) const
  {
    return this->Full.Lookup(this->Volume.template Scalar<I>(p));
  }
  SegmentOptics Piece(const float p[3], double length) const
  {
    return ModelOptics<M>()(this->Tf.Lookup(this->Volume.template Scalar<I>(p)), length);
  }
  /// Whether scalars in [lo, hi] can meet a TF entry of nonzero extinction, counting the
  /// neighbours that linear table interpolation reads.
  bool MayContribute(float lo, float hi) const
  {
    const int n = this->Tf.Size();
    const int i0 = static_cast<int>(std::floor(this->Tf.Coordinate(lo)));
    const int i1 = std::min(static_cast<int>(std::ceil(this->Tf.Coordinate(hi))), n - 1);
    return this->Nonzero[i1 + 1] - this->Nonzero[i0] > 0;
  }
  double MaxSourceRadiance() const
  {
    return M == OpticalModel::AbsorptionOnly ? 0.0 : this->Tf.MaxSourceRadiance();
  }

private:
  const TransferFunctionTable& Tf;
  const StepTable Full;
  std::vector<int> Nonzero;
};

/// Levoy's pre-classified voxels: opacity-weighted colour and opacity interpolated, the
/// colour recovered as (alpha C) / alpha, the opacity (per unit distance u) corrected
/// for the segment length.
template <OpticalModel M, Interpolation I>
class ClassifiedMedium
{
public:
  using Grid = ClassifiedVolume;
  static constexpr OpticalModel Model = M;

  ClassifiedMedium(const ClassifiedVolume& v, double unit, double step, double maxColour)
    : Volume(v)
    , Unit(unit)
    , StepInUnits(step / unit)
    , MaxColour(maxColour)
  {
  }

  const Grid& Volume;

  SegmentOptics FullStep(const float p[3]) const { return this->Optics(p, this->StepInUnits); }
  SegmentOptics Piece(const float p[3], double length) const
  {
    return this->Optics(p, length / this->Unit);
  }
  bool MayContribute(float, float maxAlpha) const { return maxAlpha > 0.f; }
  double MaxSourceRadiance() const { return M == OpticalModel::AbsorptionOnly ? 0.0 : this->MaxColour; }

private:
  /// A segment r unit distances long: T = (1 - alpha)^r, and (for emission + absorption)
  /// radiance C (1 - T) = (alpha C) (1 - T) / alpha, which tends to (alpha C) r as alpha -> 0.
  SegmentOptics Optics(const float p[3], double r) const
  {
    float s[4];
    this->Volume.template Sample<I>(p, s);
    SegmentOptics o;
    if (!(s[3] == s[3]))
    {
      return o; // NaN: empty space
    }
    const double alpha = std::min(std::max(static_cast<double>(s[3]), 0.0), 1.0);
    if constexpr (M == OpticalModel::EmissionOnly)
    {
      for (int c = 0; c < 3; ++c)
      {
        o.Radiance[c] = static_cast<float>(std::max(s[c], 0.f) * r);
      }
    }
    else
    {
      const double x = r * std::log1p(-alpha); // -inf for alpha = 1, and r > 0
      o.Transmittance = std::exp(x);
      if constexpr (M == OpticalModel::EmissionAbsorption)
      {
        const double weight = alpha > 0 ? -std::expm1(x) / alpha : r;
        for (int c = 0; c < 3; ++c)
        {
          o.Radiance[c] = static_cast<float>(std::max(s[c], 0.f) * weight);
        }
      }
    }
    return o;
  }

  double Unit, StepInUnits, MaxColour;
};

template <class Medium, CompositingOrder O>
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

  for (std::int64_t py = rowBegin; py < rowEnd; ++py)
  {
    for (int px = 0; px < width; ++px)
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
      if (occupancy)
      {
        occupancy->Intervals(o, d, t0, t1, intervals);
      }
      else
      {
        intervals.assign(1, { t0, t1 });
      }

      Compositor<Medium::Model, O> acc;
      ForEachEquidistantSegment<O>(t0, t1, ray.EyeDistance, step, intervals,
        [&](double a, double b, bool full) {
          if (!(b > a))
          {
            return true; // a rounding sliver at the ends of the range
          }
          const double tm = 0.5 * (a + b);
          const float p[3] = { static_cast<float>(o.x + tm * d.x),
            static_cast<float>(o.y + tm * d.y), static_cast<float>(o.z + tm * d.z) };
          ++segments;
          return acc.Add(full ? medium.FullStep(p) : medium.Piece(p, b - a), cutoff);
        });

      for (int c = 0; c < 3; ++c)
      {
        rgba[c] = static_cast<float>(acc.L[c]);
      }
      rgba[3] = static_cast<float>(1.0 - acc.T);
      out.Transmittance[pixel] = static_cast<float>(acc.T);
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
  std::atomic<std::int64_t> segments{ 0 }, rays{ 0 }, rowsDone{ 0 };
  std::atomic<bool> aborted{ false };
  const std::thread::id caller = std::this_thread::get_id();
  parallelFor(image.Height, [&](std::int64_t begin, std::int64_t end) {
    if (aborted)
    {
      return;
    }
    std::int64_t hit = 0;
    segments += RenderRows<Medium, O>(
      scene, settings, medium, occupancy.get(), cutoff, image, begin, end, hit);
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
    return run(ClassifiedMedium<M, I>(*scene.Classified, scene.ClassifiedUnitDistance,
      s.SampleDistance, scene.ClassifiedMaxColour));
  }
  return run(TransferFunctionMedium<M, I>(*scene.Volume, *scene.TransferFunction, s.SampleDistance));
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
