// VolumeOptics kernel: the scattering optical models (Max 1995, sections 4-6).
//
// The medium: extinction sigma_t (per world unit) from the scalar-opacity TF, albedo from
// the colour TF, sigma_s = albedo sigma_t. Two integrators share the medium, the majorant
// grid, the lights and the phase function:
//  - single scattering (with or without shadows) is deterministic: the view ray is cut
//    into equidistant pieces, and each piece's source (the lights scattered towards the
//    eye, per unit extinction) is composited as emission + absorption is;
//  - multiple scattering is Monte Carlo: delta tracking for free flights, ratio tracking
//    for transmittance, next-event estimation towards the lights, Henyey-Greenstein
//    sampling, Russian roulette, and the background as environment radiance.
// Both are specialised at compile time on the interpolant (the innermost lookup) and, for
// single scattering, on whether shadows are traced; everything else is chosen at run time.
#include "Majorant.h"
#include "RowChunks.h"
#include "ScatteringIntegrator.h"
#include "Traversal.h" // VisibleRanges (clipping and cropping), Interval

#include "vo/Phase.h"
#include "vo/Sampler.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <cmath>
#include <limits>
#include <sstream>

namespace vo
{

void RadianceAccumulator::Reset(int w, int h)
{
  this->W = w;
  this->H = h;
  this->SampleCount = 0;
  const std::size_t n = 4 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  this->Sum.assign(n, 0.0);
  this->SumSquares.assign(n, 0.0);
}

void RadianceAccumulator::Merge(const RadianceAccumulator& pass, std::uint32_t samplesPerPixel)
{
  for (std::size_t i = 0; i < this->Sum.size(); ++i)
  {
    this->Sum[i] += pass.Sum[i];
    this->SumSquares[i] += pass.SumSquares[i];
  }
  this->SampleCount += samplesPerPixel;
}

double RadianceAccumulator::StdError(std::size_t p, int c) const
{
  if (this->SampleCount < 2)
  {
    return 0.0;
  }
  // The sample variance (n - 1 in the denominator), over n: the variance of the mean.
  const double n = this->SampleCount;
  const double mean = this->Sum[4 * p + c] / n;
  const double variance = std::max(this->SumSquares[4 * p + c] / n - mean * mean, 0.0) * n / (n - 1);
  return std::sqrt(variance / n);
}

void RadianceAccumulator::Write(Image& image, std::vector<float>* radianceStdError) const
{
  image.Resize(this->W, this->H);
  const std::size_t pixels = static_cast<std::size_t>(this->W) * static_cast<std::size_t>(this->H);
  if (radianceStdError)
  {
    radianceStdError->assign(3 * pixels, 0.f);
  }
  if (this->SampleCount == 0)
  {
    image.Clear();
    return;
  }
  const double n = this->SampleCount;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    const double* s = &this->Sum[4 * p];
    const double t = std::clamp(s[3] / n, 0.0, 1.0);
    for (int c = 0; c < 3; ++c)
    {
      image.Radiance[4 * p + c] = SaturatedFloat(std::max(s[c] / n, 0.0));
      if (radianceStdError)
      {
        (*radianceStdError)[3 * p + c] = SaturatedFloat(this->StdError(p, c));
      }
    }
    image.Radiance[4 * p + 3] = static_cast<float>(1.0 - t);
    image.Transmittance[p] = static_cast<float>(t);
  }
}

namespace detail
{

std::string ValidateScattering(const Scene& scene, const RenderSettings& settings)
{
  std::ostringstream why;
  if (scene.Classified)
  {
    return "the scattering models read the TFs as albedo and extinction: pre-classified voxels have neither";
  }
  if (settings.Walk != Traversal::Equidistant ||
    !(settings.Rule == Quadrature::Midpoint || settings.Rule == Quadrature::Riemann))
  {
    return "the scattering models integrate with the equidistant traversal and the midpoint or "
           "Riemann rule";
  }
  const TransferFunctionTable& tf = *scene.TransferFunction;
  for (int i = 0; i < tf.Size(); ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      if (tf.Entry(i).Color[c] > 1.f)
      {
        why << "the colour TF is the single-scattering albedo, at most 1: entry " << i
            << " has " << tf.Entry(i).Color[c];
        return why.str();
      }
    }
  }
  if (!(scene.PhaseAnisotropy >= -1.0 && scene.PhaseAnisotropy <= 1.0))
  {
    why << "the phase anisotropy " << scene.PhaseAnisotropy << " is not in [-1, 1]";
    return why.str();
  }
  auto finiteNonNegative = [](const double v[3]) {
    return std::all_of(v, v + 3, [](double x) { return x >= 0 && std::isfinite(x); });
  };
  if (!finiteNonNegative(scene.BackgroundRadiance))
  {
    return "the background radiance is not finite and non-negative";
  }
  if (!finiteNonNegative(settings.Scattering.EmissionRadiance))
  {
    return "the emission radiance is not finite and non-negative";
  }
  for (const Light& light : scene.Lights)
  {
    if (!finiteNonNegative(light.Irradiance) || !IsFinite(light.Direction) ||
      !IsFinite(light.Position) || !std::isfinite(light.SpotExponent) ||
      !(light.ConeAngleDegrees == light.ConeAngleDegrees))
    {
      return "a light has a non-finite or negative irradiance, position, direction or spot setting";
    }
  }
  const PhongShading& phong = settings.Scattering.Shading;
  if (phong.Enabled &&
    !(phong.Ambient >= 0 && phong.Diffuse >= 0 && phong.Specular >= 0 && phong.SpecularPower >= 0 &&
      std::isfinite(phong.Ambient + phong.Diffuse + phong.Specular + phong.SpecularPower)))
  {
    return "the Phong coefficients (ambient, diffuse, specular, specular power) are not finite and non-negative";
  }
  if (settings.Scattering.SamplesPerPixel < 1)
  {
    why << "the samples per pixel, " << settings.Scattering.SamplesPerPixel << ", are not positive";
    return why.str();
  }
  return {};
}

namespace
{

constexpr std::uint32_t TransmittanceDimensions = 0x80000000u; // the view ray's own stream

/// The scene as the scattering integrators see it: the medium at a point, the majorant
/// grid, and the parts of any ray that run through the visible medium.
template <Interpolation I>
struct ScatteringMedium
{
  const Scene& S;
  const ScalarVolume& Volume;
  const TransferFunctionTable& Tf;
  const MajorantGrid Majorants;
  const HenyeyGreenstein Phase;
  const Mat4& W2I;
  const Vec3 BoxHi;

  ScatteringMedium(const Scene& scene)
    : S(scene)
    , Volume(*scene.Volume)
    , Tf(*scene.TransferFunction)
    , Majorants(*scene.Volume, *scene.TransferFunction)
    , Phase(scene.PhaseAnisotropy)
    , W2I(scene.Volume->WorldToIndex())
    , BoxHi(scene.Volume->IndexBoxMax())
  {
  }

  /// Extinction (per world unit) and albedo (Color) at index point o + t d.
  VO_INLINE MediumSample At(Vec3 o, Vec3 d, double t) const
  {
    const float p[3] = { static_cast<float>(o.x + t * d.x), static_cast<float>(o.y + t * d.y),
      static_cast<float>(o.z + t * d.z) };
    return this->Tf.Lookup(this->Volume.template Scalar<I>(p));
  }
  VO_INLINE double SigmaT(Vec3 o, Vec3 d, double t) const { return this->At(o, d, t).Extinction; }

  /// The ray x + t w (world, w unit) in index space (o, d) and its parts in the visible
  /// medium within [t0, t1]: in the volume's box, not clipped or cropped away.
  bool Ranges(Vec3 x, Vec3 w, double t0, double t1, Vec3& o, Vec3& d, std::vector<RayRange>& out) const
  {
    out.clear();
    o = TransformPoint(this->W2I, x);
    d = TransformVector(this->W2I, w);
    if (!IsFinite(o) || !IsFinite(d) || !ClipToBox(o, d, { 0, 0, 0 }, this->BoxHi, t0, t1))
    {
      return false;
    }
    if (!this->S.Clip.Active())
    {
      out.push_back({ t0, t1 });
      return true;
    }
    thread_local std::vector<Interval> visible;
    VisibleRanges(this->S.Clip, x, w, o, d, t0, t1, visible);
    for (const Interval& i : visible)
    {
      out.push_back({ i.T0, i.T1 });
    }
    return !out.empty();
  }

  /// The unit normal -grad f / |grad f| (world) at index point p, from central differences
  /// of the interpolated field one index unit either side (one-sided at the box); false
  /// where the gradient is zero or not finite (no normal: the caller does not shade).
  bool NormalAt(Vec3 p, Vec3& n) const
  {
    double indexGradient[3];
    for (int a = 0; a < 3; ++a)
    {
      Vec3 lo = p, hi = p;
      lo[a] = std::max(p[a] - 1.0, 0.0);
      hi[a] = std::min(p[a] + 1.0, this->BoxHi[a]);
      const float fl[3] = { float(lo.x), float(lo.y), float(lo.z) };
      const float fh[3] = { float(hi.x), float(hi.y), float(hi.z) };
      indexGradient[a] = (static_cast<double>(this->Volume.template Scalar<I>(fh)) -
                           this->Volume.template Scalar<I>(fl)) / (hi[a] - lo[a]);
    }
    // index = W2I x: the world gradient is W2I^T times the index-space one.
    Vec3 g;
    for (int c = 0; c < 3; ++c)
    {
      g[c] = this->W2I(0, c) * indexGradient[0] + this->W2I(1, c) * indexGradient[1] +
        this->W2I(2, c) * indexGradient[2];
    }
    const double length = Length(g);
    if (!(length > 0) || !std::isfinite(length))
    {
      return false;
    }
    n = (-1.0 / length) * g;
    return true;
  }

  /// The view ray of pixel (px, py), clipped to the scene's depths (ClipToSceneDepths), and its parts
  /// in the visible medium; false if it meets none.
  bool ViewRay(int px, int py, Ray& ray, Vec3& o, Vec3& d, std::vector<RayRange>& out) const
  {
    ray = this->S.Rays.Generate(px, py);
    double t0 = ray.TMin, t1 = ray.TMax;
    ClipToSceneDepths(this->S, px, py, t0, t1);
    return this->Ranges(ray.Origin, ray.Direction, t0, t1, o, d, out);
  }
};

/// Records `samples` estimates of a pixel whose ray meets no medium: no light, T = 1.
void AddEmptyPixel(RadianceAccumulator& pass, std::size_t pixel, int samples)
{
  const double none[3] = { 0, 0, 0 };
  for (int s = 0; s < samples; ++s)
  {
    pass.Add(pixel, none, 1.0);
  }
}

/// Equidistant pieces of `step` on the lattice t = anchor + k step, over `ranges`, in
/// ray order; visit(a, b) until it returns false. Lattice steps that lie wholly in blocks
/// of majorant 0 (no medium, proven in Majorant.h) are skipped: they would add nothing.
/// Shared by view and shadow rays (the same traversal and quadrature for both).
template <class Medium, class Visit>
void ForEachLatticePiece(const Medium& medium, Vec3 o, Vec3 d, const std::vector<RayRange>& ranges,
  double anchor, double step, Visit&& visit)
{
  for (const RayRange& r : ranges)
  {
    // Pieces k cover [anchor + k step, anchor + (k + 1) step] intersected with the range.
    const auto kFirst = static_cast<std::int64_t>(std::floor((r.T0 - anchor) / step));
    const auto kLast = static_cast<std::int64_t>(std::ceil((r.T1 - anchor) / step)) - 1;
    std::int64_t next = kFirst; // pieces before `next` are done
    MajorantSegments segments(medium.Majorants, o, d, r.T0, r.T1);
    for (MajorantSegment s; segments.Next(s);)
    {
      if (!(s.Mu > 0))
      {
        continue;
      }
      const auto kb = std::max(next, static_cast<std::int64_t>(std::floor((s.T0 - anchor) / step)));
      const auto ke = std::min(kLast, static_cast<std::int64_t>(std::ceil((s.T1 - anchor) / step)) - 1);
      for (std::int64_t k = kb; k <= ke; ++k)
      {
        const double a = std::max(r.T0, anchor + static_cast<double>(k) * step);
        const double b = std::min(r.T1, anchor + static_cast<double>(k + 1) * step);
        if (b > a && !visit(a, b))
        {
          return;
        }
      }
      next = std::max(next, ke + 1);
    }
  }
}

/// Sums of the light arriving at a point, scattered towards -w (w the direction the view
/// ray or path travels): sum over lights of phase(cos) E_l T_l, per unit sigma_s.
/// transmittance(l, x, toLight, distance) gives T_l of light l (1 without shadows).
template <class Medium, class Transmittance>
void InScattered(const Medium& medium, Vec3 x, Vec3 w, Transmittance&& transmittance, double out[3])
{
  out[0] = out[1] = out[2] = 0;
  const std::vector<Light>& lights = medium.S.Lights;
  for (std::size_t l = 0; l < lights.size(); ++l)
  {
    const Light& light = lights[l];
    LightArrival arrival;
    if (!Arrive(light, x, arrival))
    {
      continue;
    }
    // The light travels along -ToLight and leaves towards the eye along -w.
    const double phase = medium.Phase.Density(Dot(arrival.ToLight, w));
    const double t = transmittance(l, x, arrival.ToLight, arrival.Distance);
    for (int c = 0; c < 3; ++c)
    {
      out[c] += phase * arrival.Irradiance[c] * t;
    }
  }
}

/// Phong with gradient normals (Shade on): the source per unit extinction at x for a view
/// ray travelling along w, normal n, albedo a: a (Ka B + sum Kd max(n.l, 0) E_l T_l) +
/// sum Ks max(n.h, 0)^p E_l T_l, with n turned towards the eye (two-sided lighting, as
/// VTK's volume mappers light), l the direction to the light, h the half vector of l and
/// the direction to the eye, B the background radiance (the ambient light).
template <class Medium, class Transmittance>
void PhongSource(const Medium& medium, const PhongShading& phong, Vec3 x, Vec3 w, Vec3 n,
  const float albedo[3], Transmittance&& transmittance, double out[3])
{
  const Vec3 toEye = -1.0 * w;
  if (Dot(n, toEye) < 0)
  {
    n = -1.0 * n;
  }
  double diffuse[3] = { 0, 0, 0 }, specular[3] = { 0, 0, 0 };
  const std::vector<Light>& lights = medium.S.Lights;
  for (std::size_t l = 0; l < lights.size(); ++l)
  {
    LightArrival arrival;
    if (!Arrive(lights[l], x, arrival))
    {
      continue;
    }
    const double cosine = Dot(n, arrival.ToLight);
    if (!(cosine > 0))
    {
      continue;
    }
    const double t = transmittance(l, x, arrival.ToLight, arrival.Distance);
    Vec3 h = arrival.ToLight + toEye;
    const double hl = Length(h);
    const double highlight = hl > 0 ? std::pow(std::max(Dot(n, (1.0 / hl) * h), 0.0), phong.SpecularPower) : 0.0;
    for (int c = 0; c < 3; ++c)
    {
      diffuse[c] += phong.Diffuse * cosine * arrival.Irradiance[c] * t;
      specular[c] += phong.Specular * highlight * arrival.Irradiance[c] * t;
    }
  }
  for (int c = 0; c < 3; ++c)
  {
    out[c] = albedo[c] * (phong.Ambient * medium.S.BackgroundRadiance[c] + diffuse[c]) + specular[c];
  }
}

/// A bound on the source radiance of single scattering (per unit extinction), for early
/// termination: max albedo times the phase maximum times the summed irradiance, plus the
/// emission; +inf with a positional light (unbounded near it).
double MaxSingleScatteringSource(const Scene& scene, const RenderSettings& settings)
{
  const TransferFunctionTable& tf = *scene.TransferFunction;
  double albedo = 0;
  for (int i = 0; i < tf.Size(); ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      albedo = std::max(albedo, static_cast<double>(tf.Entry(i).Color[c]));
    }
  }
  double irradiance = 0;
  for (const Light& light : scene.Lights)
  {
    if (light.Type == Light::Kind::Positional)
    {
      return std::numeric_limits<double>::infinity();
    }
    irradiance += *std::max_element(light.Irradiance, light.Irradiance + 3);
  }
  const double* e = settings.Scattering.EmissionRadiance;
  double scattered = albedo * HenyeyGreenstein(scene.PhaseAnisotropy).MaxDensity() * irradiance;
  const PhongShading& phong = settings.Scattering.Shading;
  if (phong.Enabled) // where a normal is defined the Phong source applies instead
  {
    const double* b = scene.BackgroundRadiance;
    const double ambient = phong.Ambient * std::max(b[0], std::max(b[1], b[2]));
    scattered = std::max(scattered,
      albedo * (ambient + phong.Diffuse * irradiance) + phong.Specular * irradiance);
  }
  return scattered + std::max(e[0], std::max(e[1], e[2]));
}

/// Runs body(pixel, ray, o, d) for the pixels of rows [rowBegin, rowEnd) whose view ray
/// meets the medium (o + t d in index space, its parts in `view`), counting them in
/// raysHit; the others get `samples` empty estimates.
template <class Medium, class Body>
void ForEachViewRay(const Medium& medium, std::int64_t rowBegin, std::int64_t rowEnd, int samples,
  RadianceAccumulator& pass, std::int64_t& raysHit, std::vector<RayRange>& view, Body&& body)
{
  const int width = medium.S.Rays.Width();
  for (std::int64_t row = rowBegin; row < rowEnd; ++row)
  {
    for (int px = 0; px < width; ++px)
    {
      const int py = static_cast<int>(row);
      const std::size_t pixel = static_cast<std::size_t>(py) * width + px;
      Ray ray;
      Vec3 o, d;
      if (!medium.ViewRay(px, py, ray, o, d, view))
      {
        AddEmptyPixel(pass, pixel, samples);
        continue;
      }
      ++raysHit;
      body(pixel, ray, o, d);
    }
  }
}

/// The transmittance from world point x to a light (direction toLight, at `distance`) by a
/// shadow ray: the view rays' lattice pieces (anchored at x) and quadrature, its optical
/// depth summed and exponentiated once (exact per piece); it stops at `depthLimit`.
template <class Medium>
double ShadowRayTransmittance(const Medium& medium, const RenderSettings& settings, Vec3 x,
  Vec3 toLight, double distance, double depthLimit, std::vector<RayRange>& scratch, std::int64_t& pieces)
{
  Vec3 o, d;
  if (!medium.Ranges(x, toLight, 0.0, distance, o, d, scratch))
  {
    return 1.0;
  }
  const bool midpoint = settings.Rule == Quadrature::Midpoint;
  double depth = 0; // optical depth
  ForEachLatticePiece(medium, o, d, scratch, 0.0, settings.SampleDistance, [&](double a, double b) {
    ++pieces;
    depth += medium.SigmaT(o, d, midpoint ? 0.5 * (a + b) : a) * (b - a);
    return depth < depthLimit;
  });
  return std::exp(-depth);
}

/// How single scattering attenuates the lights (a compile-time choice: it is the inner loop).
enum class Shadowing
{
  None,
  Rays,
  Volume
};

std::uint64_t Bits(double v)
{
  std::uint64_t w;
  std::memcpy(&w, &v, sizeof w);
  return w;
}

/// FNV-1a over 64-bit words: the light volumes' cache keys.
struct KeyHash
{
  std::uint64_t H = 1469598103934665603ull;
  void Add(std::uint64_t w)
  {
    for (int b = 0; b < 8; ++b)
    {
      this->H = (this->H ^ ((w >> (8 * b)) & 0xFF)) * 1099511628211ull;
    }
  }
  void Add(double v) { this->Add(Bits(v)); }
};

/// What light l's transmittance volume depends on: the light's geometry (not its
/// irradiance or cone: those scale what arrives, not what is attenuated), the volume's
/// buffer, size, placement and block ranges, the TF's extinction, the traversal, the
/// interpolant and the clipping.
std::vector<std::uint64_t> LightVolumeKey(const Scene& scene, const RenderSettings& settings,
  const Light& light, double depthLimit)
{
  const ScalarVolume& v = *scene.Volume;
  KeyHash content;
  const int* nb = v.BlockCounts();
  for (std::int64_t b = 0; b < static_cast<std::int64_t>(nb[0]) * nb[1] * nb[2]; ++b)
  {
    content.Add(static_cast<double>(v.BlockMin(b)));
    content.Add(static_cast<double>(v.BlockMax(b)));
  }
  const TransferFunctionTable& tf = *scene.TransferFunction;
  for (int i = 0; i < tf.Size(); ++i)
  {
    content.Add(static_cast<double>(tf.Entry(i).Extinction));
  }
  content.Add(tf.Lo());
  content.Add(tf.Hi());
  for (double m : v.WorldToIndex().m)
  {
    content.Add(m);
  }
  for (const ClipPlane& p : scene.Clip.Planes)
  {
    for (int a = 0; a < 3; ++a)
    {
      content.Add(p.Origin[a]);
      content.Add(p.Normal[a]);
    }
  }
  content.Add(static_cast<std::uint64_t>(scene.Clip.Cropping.Enabled ? scene.Clip.Cropping.Flags : -1));
  for (double c : scene.Clip.Cropping.Planes)
  {
    content.Add(c);
  }
  KeyHash geometry;
  geometry.Add(static_cast<std::uint64_t>(light.Type));
  for (int a = 0; a < 3; ++a)
  {
    geometry.Add(light.Type == Light::Kind::Positional ? light.Position[a] : light.Direction[a] / Length(light.Direction));
  }
  return { reinterpret_cast<std::uintptr_t>(v.Data()), static_cast<std::uint64_t>(v.Dimensions()[0]),
    static_cast<std::uint64_t>(v.Dimensions()[1]), static_cast<std::uint64_t>(v.Dimensions()[2]),
    content.H, geometry.H, static_cast<std::uint64_t>(settings.Interp),
    static_cast<std::uint64_t>(settings.Rule), Bits(settings.SampleDistance),
    Bits(depthLimit) };
}

/// Lattice points per axis of a light volume over a volume of n points: about every second
/// point, at least 9 (so that even a 2-point volume resolves an exponential falloff).
int LightVolumePoints(int n)
{
  return std::max(9, (n - 1) / 2 + 1);
}

/// Light l's transmittance at the lattice points (shadow rays from each), in parallel over
/// the lattice's z planes.
template <Interpolation I>
void BuildLightVolume(const ScatteringMedium<I>& medium, const RenderSettings& settings,
  const Light& light, double depthLimit, LightTransmittanceGrid& grid, const ParallelFor& parallelFor)
{
  const int* n = medium.Volume.Dimensions();
  for (int a = 0; a < 3; ++a)
  {
    grid.Dims[a] = LightVolumePoints(n[a]);
  }
  grid.Transmittance.assign(static_cast<std::size_t>(grid.Dims[0]) * grid.Dims[1] * grid.Dims[2], 1.f);
  Mat4 i2w;
  Invert(medium.W2I, i2w);
  parallelFor(grid.Dims[2], [&](std::int64_t k0, std::int64_t k1) {
    std::vector<RayRange> scratch;
    std::int64_t pieces = 0;
    for (std::int64_t k = k0; k < k1; ++k)
    {
      for (int j = 0; j < grid.Dims[1]; ++j)
      {
        for (int i = 0; i < grid.Dims[0]; ++i)
        {
          const int g[3] = { i, j, static_cast<int>(k) };
          Vec3 p;
          for (int a = 0; a < 3; ++a)
          {
            p[a] = g[a] * (n[a] - 1.0) / (grid.Dims[a] - 1.0);
          }
          const Vec3 x = TransformPoint(i2w, p);
          LightArrival arrival;
          const std::size_t id = i + static_cast<std::size_t>(grid.Dims[0]) * (j + static_cast<std::size_t>(grid.Dims[1]) * k);
          // Outside a cone the light delivers nothing: its transmittance is not needed.
          Light unconed = light;
          unconed.ConeAngleDegrees = 180;
          if (Arrive(unconed, x, arrival))
          {
            grid.Transmittance[id] = static_cast<float>(ShadowRayTransmittance(
              medium, settings, x, arrival.ToLight, arrival.Distance, depthLimit, scratch, pieces));
          }
        }
      }
    }
  });
}

/// The light volumes of all lights, from the cache where their keys match.
template <Interpolation I>
std::vector<const LightTransmittanceGrid*> LightVolumes(const ScatteringMedium<I>& medium,
  const RenderSettings& settings, double depthLimit, LightVolumeCache& cache, const ParallelFor& parallelFor)
{
  const std::vector<Light>& lights = medium.S.Lights;
  cache.Grids.resize(lights.size());
  std::vector<const LightTransmittanceGrid*> out;
  for (std::size_t l = 0; l < lights.size(); ++l)
  {
    std::vector<std::uint64_t> key = LightVolumeKey(medium.S, settings, lights[l], depthLimit);
    LightTransmittanceGrid& grid = cache.Grids[l];
    if (grid.Key != key)
    {
      BuildLightVolume(medium, settings, lights[l], depthLimit, grid, parallelFor);
      grid.Key = std::move(key);
      ++cache.BuildCount;
    }
    out.push_back(&grid);
  }
  return out;
}

/// Trilinear interpolation of a light volume at index point p of the volume.
double LightVolumeAt(const LightTransmittanceGrid& grid, const int* volumeDims, Vec3 p)
{
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a)
  {
    const double q = std::clamp(p[a] * (grid.Dims[a] - 1.0) / (volumeDims[a] - 1.0), 0.0, grid.Dims[a] - 1.0);
    i0[a] = std::min(static_cast<int>(q), grid.Dims[a] - 2);
    f[a] = q - i0[a];
  }
  auto at = [&](int di, int dj, int dk) {
    return static_cast<double>(grid.Transmittance[(i0[0] + di) +
      static_cast<std::size_t>(grid.Dims[0]) * ((i0[1] + dj) + static_cast<std::size_t>(grid.Dims[1]) * (i0[2] + dk))]);
  };
  double r = 0;
  for (int c = 0; c < 8; ++c)
  {
    const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    r += (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) * (dk ? f[2] : 1 - f[2]) * at(di, dj, dk);
  }
  return r;
}

/// Renders rows [rowBegin, rowEnd) of one pass (samples [firstSample, firstSample + count)
/// of every pixel) into `pass`; returns the pieces or collisions taken.
using PassRows = std::function<std::int64_t(std::int64_t, std::int64_t, std::int64_t&)>;

/// Single scattering: the view ray's equidistant pieces; each piece's source per unit
/// extinction is albedo * InScattered (+ (1 - albedo) emission), composited as emission +
/// absorption: L += T (1 - e^(-sigma l)) source, T *= e^(-sigma l).
template <Interpolation I, Shadowing Shadows, bool Shade>
std::int64_t SingleScatteringRows(const ScatteringMedium<I>& medium, const RenderSettings& settings,
  double cutoff, const std::vector<const LightTransmittanceGrid*>& lightVolumes,
  std::uint32_t firstSample, int samples, RadianceAccumulator& pass, std::int64_t rowBegin,
  std::int64_t rowEnd, std::int64_t& raysHit)
{
  const double step = settings.SampleDistance;
  const bool midpoint = settings.Rule == Quadrature::Midpoint;
  const double* emission = settings.Scattering.EmissionRadiance;
  std::int64_t pieces = 0;
  std::vector<RayRange> view, shadow;
  // Shadow rays stop once their transmittance is below the view ray's cutoff: a sample's
  // source then loses at most cutoff * (max source), and as the view ray's weights
  // T (1 - e^(-sigma l)) sum to at most 1, the pixel at most the same (RenderPass halves
  // the error allowed for each of the two terminations).
  const double shadowDepthLimit = std::min(-std::log(cutoff), 746.0); // e^-746 is 0 in double
  auto shadowTransmittance = [&](std::size_t l, Vec3 x, Vec3 toLight, double distance) {
    if constexpr (Shadows == Shadowing::Rays)
    {
      return ShadowRayTransmittance(medium, settings, x, toLight, distance, shadowDepthLimit, shadow, pieces);
    }
    else if constexpr (Shadows == Shadowing::Volume)
    {
      return LightVolumeAt(*lightVolumes[l], medium.Volume.Dimensions(), TransformPoint(medium.W2I, x));
    }
    else
    {
      return 1.0;
    }
  };
  ForEachViewRay(medium, rowBegin, rowEnd, samples, pass, raysHit, view,
    [&](std::size_t pixel, const Ray& ray, Vec3 o, Vec3 d) {
      for (int s = 0; s < samples; ++s)
      {
        const double jitter = settings.Jitter
          ? CounterUniform(settings.Scattering.Seed, pixel, firstSample + s, 0)
          : 0.0;
        double radiance[3] = { 0, 0, 0 };
        double transmittance = 1;
        ForEachLatticePiece(medium, o, d, view, (jitter * step) - ray.EyeDistance, step,
          [&](double a, double b) {
            ++pieces;
            const double t = midpoint ? 0.5 * (a + b) : a;
            const MediumSample m = medium.At(o, d, t);
            if (!(m.Extinction > 0))
            {
              return true;
            }
            double opacity, pieceT;
            Attenuation(m.Extinction * (b - a), pieceT, opacity);
            const Vec3 x = ray.Origin + t * ray.Direction;
            double scattered[3]; // per unit extinction
            Vec3 n;
            if (Shade && medium.NormalAt(o + t * d, n))
            {
              PhongSource(medium, settings.Scattering.Shading, x, ray.Direction, n, m.Color,
                shadowTransmittance, scattered);
            }
            else
            {
              double light[3];
              InScattered(medium, x, ray.Direction, shadowTransmittance, light);
              for (int c = 0; c < 3; ++c)
              {
                scattered[c] = m.Color[c] * light[c];
              }
            }
            for (int c = 0; c < 3; ++c)
            {
              const double source = scattered[c] + (1.0 - m.Color[c]) * emission[c];
              radiance[c] += transmittance * opacity * source;
            }
            transmittance *= pieceT;
            return transmittance >= cutoff;
          });
        pass.Add(pixel, radiance, transmittance);
      }
    });
  return pieces;
}

/// Multiple scattering: one light path per sample, traced from the eye; returns the
/// tentative collisions of all its tracking (delta and ratio), i.e. the medium lookups. The view ray's
/// transmittance is estimated separately by ratio tracking (its own random numbers), so
/// that the pixel keeps Render()'s meaning: RGB is the light the medium sends (scattered
/// or emitted), and the background seen straight through is T B, added by the caller.
template <Interpolation I>
std::int64_t MultipleScatteringRows(const ScatteringMedium<I>& medium, const RenderSettings& settings,
  std::uint32_t firstSample, int samples, RadianceAccumulator& pass, std::int64_t rowBegin,
  std::int64_t rowEnd, std::int64_t& raysHit)
{
  // Russian roulette from RouletteFrom scattering events on, with survival probability the
  // path throughput's largest channel, at most MaxSurvival; paths end after MaxEvents
  // regardless (the light they could still carry is below 0.95^(MaxEvents - RouletteFrom):
  // no bias that a double can show).
  constexpr int RouletteFrom = MultipleScatteringRouletteFrom, MaxEvents = MultipleScatteringMaxEvents;
  constexpr double MaxSurvival = MultipleScatteringMaxSurvival;
  const Scene& scene = medium.S;
  const double* background = scene.BackgroundRadiance;
  const double* emission = settings.Scattering.EmissionRadiance;
  const bool emits = emission[0] > 0 || emission[1] > 0 || emission[2] > 0;
  std::int64_t collisions = 0;
  std::vector<RayRange> view, ranges;
  ForEachViewRay(medium, rowBegin, rowEnd, samples, pass, raysHit, view,
    [&](std::size_t pixel, const Ray& ray, Vec3 viewO, Vec3 viewD) {
      for (int s = 0; s < samples; ++s)
      {
        const std::uint32_t sample = firstSample + s;
        PixelSampler viewT(settings.Scattering.Seed, pixel, sample, TransmittanceDimensions);
        const double transmittance = RatioTrack(medium.Majorants, viewO, viewD, view, viewT,
          [&](double t) { ++collisions; return medium.SigmaT(viewO, viewD, t); });

        PixelSampler random(settings.Scattering.Seed, pixel, sample);
        double radiance[3] = { 0, 0, 0 };
        double throughput[3] = { 1, 1, 1 };
        Vec3 x = ray.Origin, w = ray.Direction, o = viewO, d = viewD;
        const std::vector<RayRange>* current = &view;
        for (int events = 0; events < MaxEvents; ++events)
        {
          const double t = DeltaTrack(medium.Majorants, o, d, *current, random,
            [&](double u) { ++collisions; return medium.SigmaT(o, d, u); });
          if (!(t < std::numeric_limits<double>::infinity()))
          {
            if (events > 0) // the view ray's own escape is the caller's T B
            {
              for (int c = 0; c < 3; ++c)
              {
                radiance[c] += throughput[c] * background[c];
              }
            }
            break;
          }
          const MediumSample m = medium.At(o, d, t);
          x = x + t * w;
          for (int c = 0; c < 3; ++c)
          {
            if (emits)
            {
              radiance[c] += throughput[c] * (1.0 - m.Color[c]) * emission[c];
            }
            throughput[c] *= m.Color[c]; // the scattered fraction: absorption is not sampled
          }
          // Next-event estimation: each light, attenuated by a ratio-tracked transmittance.
          double light[3];
          InScattered(medium, x, w,
            [&](std::size_t, Vec3 at, Vec3 toLight, double distance) {
              Vec3 lo, ld;
              if (!medium.Ranges(at, toLight, 0.0, distance, lo, ld, ranges))
              {
                return 1.0;
              }
              return RatioTrack(medium.Majorants, lo, ld, ranges, random,
                [&](double u) { ++collisions; return medium.SigmaT(lo, ld, u); });
            },
            light);
          for (int c = 0; c < 3; ++c)
          {
            radiance[c] += throughput[c] * light[c];
          }
          const double carried = std::max(throughput[0], std::max(throughput[1], throughput[2]));
          if (events + 1 >= RouletteFrom)
          {
            const double survival = std::min(carried, MaxSurvival);
            if (!(random.Next() < survival))
            {
              break;
            }
            for (double& b : throughput)
            {
              b /= survival;
            }
          }
          else if (!(carried > 0))
          {
            break;
          }
          const double u1 = random.Next(), u2 = random.Next();
          w = medium.Phase.Sample(w, u1, u2);
          if (!medium.Ranges(x, w, 0.0, std::numeric_limits<double>::infinity(), o, d, ranges))
          {
            ranges.clear(); // leaving from the box's surface: escapes
          }
          current = &ranges;
        }
        pass.Add(pixel, radiance, transmittance);
      }
    });
  return collisions;
}

/// One pass over the image in RenderChunkCount chunks of rows (see RenderControl): progress
/// after each chunk, abort polled between chunks.
RenderStats RunPass(int height, const ParallelFor& parallelFor, const RenderControl& control,
  const PassRows& rows)
{
  RowWork work;
  RenderStats stats;
  stats.Aborted = RenderRowChunks(height, parallelFor, work, rows,
    [&](std::int64_t rowsDone, bool lastChunk) {
      if (control.Progress)
      {
        control.Progress(static_cast<double>(rowsDone) / height);
      }
      return !lastChunk && control.Abort && control.Abort();
    });
  stats.Segments = work.Segments;
  stats.Rays = work.Rays;
  return stats;
}

template <Interpolation I>
RenderStats RenderPass(const Scene& scene, const RenderSettings& settings, std::uint32_t firstSample,
  RadianceAccumulator& pass, const ParallelFor& parallelFor, const RenderControl& control)
{
  const ScatteringMedium<I> medium(scene);
  const int samples = settings.Scattering.SamplesPerPixel;
  PassRows rows;
  std::vector<const LightTransmittanceGrid*> lightVolumes;
  LightVolumeCache kept; // the light volumes of a render without a cache
  if (settings.Model == OpticalModel::MultipleScattering)
  {
    rows = [&](std::int64_t begin, std::int64_t end, std::int64_t& hit) {
      return MultipleScatteringRows<I>(medium, settings, firstSample, samples, pass, begin, end, hit);
    };
  }
  else
  {
    // Jitter off: every lattice is the same, so one is rendered and counted `samples` times.
    const int lattices = settings.Jitter ? samples : 1;
    // With shadows the view and the shadow rays each stop at the cutoff (see
    // SingleScatteringRows): each gets half of the error allowed.
    const bool shadows = settings.Model == OpticalModel::SingleScatteringShadows;
    const double cutoff = TerminationTransmittance(
      settings.EarlyTerminationError * (shadows ? 0.5 : 1.0),
      MaxSingleScatteringSource(scene, settings), settings.BackgroundRadianceBound);
    const bool volume = shadows && settings.Scattering.Shadows == ShadowMethod::LightVolume;
    if (volume)
    {
      LightVolumeCache local;
      LightVolumeCache& cache = scene.LightVolumes ? *scene.LightVolumes : local;
      lightVolumes = LightVolumes(medium, settings, std::min(-std::log(cutoff), 746.0), cache, parallelFor);
      if (!scene.LightVolumes)
      {
        kept = std::move(local); // the grids must outlive the pass
        lightVolumes.clear();
        for (const LightTransmittanceGrid& g : kept.Grids)
        {
          lightVolumes.push_back(&g);
        }
      }
    }
    // Gradients cost six lookups per sample: only a shaded render computes them.
    const bool shade = settings.Scattering.Shading.Enabled;
    const auto single = !shadows ? (shade ? &SingleScatteringRows<I, Shadowing::None, true>
                                          : &SingleScatteringRows<I, Shadowing::None, false>)
      : volume ? (shade ? &SingleScatteringRows<I, Shadowing::Volume, true>
                        : &SingleScatteringRows<I, Shadowing::Volume, false>)
               : (shade ? &SingleScatteringRows<I, Shadowing::Rays, true>
                        : &SingleScatteringRows<I, Shadowing::Rays, false>);
    rows = [&, single, lattices, cutoff](std::int64_t begin, std::int64_t end, std::int64_t& hit) {
      return single(medium, settings, cutoff, lightVolumes, firstSample, lattices, pass, begin, end, hit);
    };
  }
  return RunPass(scene.Rays.Height(), parallelFor, control, rows);
}

} // namespace
} // namespace detail

RenderStats RenderScatteringSamples(const Scene& scene, const RenderSettings& settings,
  RadianceAccumulator& accumulator, const ParallelFor& parallelFor, const RenderControl& control)
{
  const int w = std::max(scene.Rays.Width(), 0), h = std::max(scene.Rays.Height(), 0);
  if (accumulator.Width() != w || accumulator.Height() != h)
  {
    accumulator.Reset(w, h);
  }
  if (!IsScattering(settings.Model) || settings.Blend != BlendMode::Composite ||
    !Validate(scene, settings).empty())
  {
    return {};
  }
  RadianceAccumulator pass;
  pass.Reset(w, h);
  const std::uint32_t first = accumulator.Samples();
  const RenderStats stats = settings.Interp == Interpolation::Nearest
    ? detail::RenderPass<Interpolation::Nearest>(scene, settings, first, pass, parallelFor, control)
    : detail::RenderPass<Interpolation::Trilinear>(scene, settings, first, pass, parallelFor, control);
  if (!stats.Aborted)
  {
    // Single scattering without jitter is deterministic: one lattice, one sample per pass.
    const bool deterministic = settings.Model != OpticalModel::MultipleScattering && !settings.Jitter;
    accumulator.Merge(pass, deterministic ? 1u : static_cast<std::uint32_t>(settings.Scattering.SamplesPerPixel));
  }
  return stats;
}

} // namespace vo
