#include "vo/Render.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>

namespace vo
{

void Image::Resize(int w, int h)
{
  this->Width = w;
  this->Height = h;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  this->Radiance.assign(4 * n, 0.f);
  this->Transmittance.assign(n, 1.f);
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
  if (!scene.Volume || scene.Volume->Empty())
  {
    why << "the volume is empty";
  }
  else if (!scene.TransferFunction || scene.TransferFunction->Size() < 1)
  {
    why << "the transfer function table is empty";
  }
  else if (scene.Rays.Width() <= 0 || scene.Rays.Height() <= 0)
  {
    why << "the image size " << scene.Rays.Width() << " x " << scene.Rays.Height()
        << " is not positive";
  }
  else if (!(settings.SampleDistance > 0) || !std::isfinite(settings.SampleDistance))
  {
    why << "the sample distance " << settings.SampleDistance << " is not finite and positive";
  }
  else
  {
    const int* dims = scene.Volume->Dimensions();
    for (int a = 0; a < 3; ++a)
    {
      if (dims[a] < 2)
      {
        why << "the volume is one point thick along axis " << a
            << ": point scalars enclose no cell, so there is nothing to integrate";
        break;
      }
    }
  }
  return why.str();
}

namespace
{

/// Equidistant traversal: the ray range [t0, t1] cut at the lattice of distances
/// k * step from the eye (k integer; `eyeDistance` is the eye's distance to t = 0), so
/// samples move neither with the volume nor with the clipping planes. Interior pieces
/// are full steps; the first and last are partial. Positions come from the integer k,
/// never from a running sum. Each piece goes to visit(a, b, isFullStep); visiting stops
/// when it returns false.
template <CompositingOrder O, class Visit>
void ForEachEquidistantSegment(double t0, double t1, double eyeDistance, double step, Visit&& visit)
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
  if constexpr (O == CompositingOrder::FrontToBack)
  {
    if (!visit(t0, at(k0), false))
    {
      return;
    }
    for (std::int64_t k = k0; k < k1; ++k)
    {
      if (!visit(at(k), at(k + 1), true))
      {
        return;
      }
    }
    visit(at(k1), t1, false);
  }
  else
  {
    visit(at(k1), t1, false);
    for (std::int64_t k = k1 - 1; k >= k0; --k)
    {
      visit(at(k), at(k + 1), true);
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

struct Context
{
  const Scene* Input;
  const RenderSettings* Settings;
  const StepTable* FullStep;
  double Cutoff;
  Image* Out;
};

template <OpticalModel M, CompositingOrder O, Interpolation I>
std::int64_t RenderRows(const Context& ctx, std::int64_t rowBegin, std::int64_t rowEnd,
  std::int64_t& raysHit)
{
  const Scene& scene = *ctx.Input;
  const ScalarVolume& volume = *scene.Volume;
  const TransferFunctionTable& tf = *scene.TransferFunction;
  const StepTable& fullStep = *ctx.FullStep;
  const double step = ctx.Settings->SampleDistance;
  const Mat4& w2i = volume.WorldToIndex();
  const Vec3 boxLo{ 0, 0, 0 };
  const Vec3 boxHi = volume.IndexBoxMax();
  constexpr OpticsFunction optics = ModelOptics<M>();
  const int width = scene.Rays.Width();
  std::int64_t segments = 0;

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
      if (!IsFinite(o) || !IsFinite(d) || !ClipToBox(o, d, boxLo, boxHi, t0, t1))
      {
        continue; // the image was cleared to transparent
      }
      ++raysHit;

      Compositor<M, O> acc;
      ForEachEquidistantSegment<O>(t0, t1, ray.EyeDistance, step, [&](double a, double b, bool full) {
        if (!(b > a))
        {
          return true; // a rounding sliver at the ends of the range
        }
        const double tm = 0.5 * (a + b);
        const float p[3] = { static_cast<float>(o.x + tm * d.x),
          static_cast<float>(o.y + tm * d.y), static_cast<float>(o.z + tm * d.z) };
        const float s = volume.Sample<I>(p);
        ++segments;
        const SegmentOptics seg = full ? fullStep.Lookup(s) : optics(tf.Lookup(s), b - a);
        return acc.Add(seg, ctx.Cutoff);
      });

      float* rgba = &ctx.Out->Radiance[4 * pixel];
      for (int c = 0; c < 3; ++c)
      {
        rgba[c] = static_cast<float>(acc.L[c]);
      }
      rgba[3] = static_cast<float>(1.0 - acc.T);
      ctx.Out->Transmittance[pixel] = static_cast<float>(acc.T);
    }
  }
  return segments;
}

using RowRenderer = std::int64_t (*)(const Context&, std::int64_t, std::int64_t, std::int64_t&);

template <OpticalModel M, CompositingOrder O>
RowRenderer SelectInterpolation(Interpolation i)
{
  return i == Interpolation::Nearest ? &RenderRows<M, O, Interpolation::Nearest>
                                     : &RenderRows<M, O, Interpolation::Trilinear>;
}

template <OpticalModel M>
RowRenderer SelectOrder(CompositingOrder o, Interpolation i)
{
  return o == CompositingOrder::FrontToBack
    ? SelectInterpolation<M, CompositingOrder::FrontToBack>(i)
    : SelectInterpolation<M, CompositingOrder::BackToFront>(i);
}

/// The one place where run-time settings become a compile-time specialised integrator.
RowRenderer SelectIntegrator(const RenderSettings& s)
{
  switch (s.Model)
  {
    case OpticalModel::EmissionOnly:
      return SelectOrder<OpticalModel::EmissionOnly>(s.Order, s.Interp);
    case OpticalModel::AbsorptionOnly:
      return SelectOrder<OpticalModel::AbsorptionOnly>(s.Order, s.Interp);
    case OpticalModel::EmissionAbsorption:
    default:
      return SelectOrder<OpticalModel::EmissionAbsorption>(s.Order, s.Interp);
  }
}

OpticsFunction OpticsOf(OpticalModel m)
{
  switch (m)
  {
    case OpticalModel::EmissionOnly:
      return ModelOptics<OpticalModel::EmissionOnly>();
    case OpticalModel::AbsorptionOnly:
      return ModelOptics<OpticalModel::AbsorptionOnly>();
    case OpticalModel::EmissionAbsorption:
    default:
      return ModelOptics<OpticalModel::EmissionAbsorption>();
  }
}

} // namespace

RenderStats Render(
  const Scene& scene, const RenderSettings& settings, Image& image, const ParallelFor& parallelFor)
{
  RenderStats stats;
  image.Resize(std::max(scene.Rays.Width(), 0), std::max(scene.Rays.Height(), 0));
  if (!Validate(scene, settings).empty())
  {
    return stats;
  }

  const StepTable fullStep(*scene.TransferFunction, settings.SampleDistance, OpticsOf(settings.Model));
  const double maxSource =
    settings.Model == OpticalModel::AbsorptionOnly ? 0.0 : scene.TransferFunction->MaxSourceRadiance();
  Context ctx{ &scene, &settings, &fullStep,
    TerminationTransmittance(settings.EarlyTerminationError, maxSource,
      settings.BackgroundRadianceBound),
    &image };
  const RowRenderer rows = SelectIntegrator(settings);

  std::atomic<std::int64_t> segments{ 0 }, rays{ 0 };
  parallelFor(image.Height, [&](std::int64_t begin, std::int64_t end) {
    std::int64_t hit = 0;
    segments += rows(ctx, begin, end, hit);
    rays += hit;
  });
  stats.Segments = segments;
  stats.Rays = rays;
  return stats;
}

} // namespace vo
