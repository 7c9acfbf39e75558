// VolumeOptics kernel: the ray-casting renderer (VTK-free).
//
// Data flow: a Scene (volume, transfer function in physical units, viewing rays,
// optional depth of opaque geometry) and RenderSettings go to Render(), which picks an
// integrator specialised at compile time on the optical model, the compositing order
// and the interpolant, and fills a float Image. Pixels are independent, so the image is
// bit-for-bit the same for any thread count and any ParallelFor.
#pragma once

#include "vo/Clipping.h"
#include "vo/Lights.h"
#include "vo/Ray.h"
#include "vo/Scattering.h"
#include "vo/TransferFunction.h"
#include "vo/Volume.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vo
{

enum class OpticalModel
{
  EmissionOnly,      ///< dL/dt = g: glowing particles, no absorption (Max 1995, sec. 3)
  AbsorptionOnly,    ///< dL/dt = -sigma L: dark fog, an X-ray of the background
  EmissionAbsorption, ///< dL/dt = sigma (c - L): VTK's composite blend, done exactly
  // The scattering models (vo/Scattering.h: colour TF = albedo, opacity TF = extinction):
  SingleScattering,        ///< the lights scattered once towards the eye, no shadows (sec. 4)
  SingleScatteringShadows, ///< the same, each light attenuated on its way to the sample (sec. 5)
  MultipleScattering       ///< light scattered any number of times, by Monte Carlo (sec. 6)
};

/// Whether a model is one of the scattering models (rendered by src/Scattering.cxx).
constexpr bool IsScattering(OpticalModel m)
{
  return m == OpticalModel::SingleScattering || m == OpticalModel::SingleScatteringShadows ||
    m == OpticalModel::MultipleScattering;
}

enum class CompositingOrder
{
  FrontToBack,
  BackToFront
};

/// How a ray is cut into pieces (the lecture's three ray traversals).
enum class Traversal
{
  Equidistant, ///< a lattice of SampleDistance steps from the eye (optionally jittered)
  VoxelWalk,   ///< every voxel once: pieces between the faces of each point's own cell
               ///< (planes at i + 1/2), i.e. the nearest-neighbour field integrated exactly
  CellWalk     ///< every cell once: pieces between cell faces (integer planes), with exact
               ///< entry and exit points
};

/// Where a piece's medium is taken.
enum class Quadrature
{
  Riemann,  ///< at the piece's start (standard compositing): first order
  Midpoint, ///< at its middle: second order, one sample per piece
  Trapezoid, ///< at both ends: optical depth by the trapezoid rule, source radiance the
             ///< extinction-weighted mean; second order, exact for constant media. With the
             ///< cell walk the ends lie on cell faces: bilinear interpolation on faces
  Analytic,  ///< the field taken linear between the ends, split at TF table entries, each
             ///< sub-piece integrated exactly: exact for fields linear along the piece. For
             ///< pre-classified voxels (no exact form) it is the trapezoid rule
  /// the field taken linear between the ends, the piece pre-integrated as one part from the
  /// table's running integrals at its two ends (Engel et al. 2001): optical depth exact (as
  /// Analytic), source radiance the extinction-weighted mean colour over the piece times
  /// its opacity, exact where the colour is constant over it, per channel within
  /// R (1 - e^-tau) min(1, tau / 2) of the exact integral (R the colour's range over the piece);
  /// emission only exact. One lookup per piece (its end; the start is the last end).
  /// Pre-classified voxels: the trapezoid rule, as Analytic. RegularStepTable is ignored
  /// (it serves the one-sample rules). docs/analytic.md
  Preintegrated
};

/// What a ray makes of the medium (vtkVolumeMapper's blend modes). Composite integrates the
/// optical model; the others project the interpolated scalar s along the visible ray as
/// VTK's GPU mapper defines them, with alpha(s) the opacity TF value (alpha = Glow * u of
/// the table) and colour(s) the colour TF value. They read s at every piece end of the
/// traversal (so at every entry and exit of the visible ray), need a scalar volume (not
/// pre-classified voxels), and ignore Model, Order, Rule, SkipEmptySpace, Simd and early
/// termination (a transparent scalar can still be the extreme):
enum class BlendMode
{
  Composite,        ///< the optical model, integrated (OpticalModel, Quadrature apply)
  MaximumIntensity, ///< s_max = the largest s on the ray; RGB = colour(s_max) alpha(s_max), A = alpha(s_max)
  MinimumIntensity, ///< the same with the smallest s
  /// the mean of alpha(s) n(s) over the parts of the ray where s is within
  /// AverageIntensityRange, n(s) = (s - min) / (max - min) the scalar normalised to the
  /// volume's range; grey, opaque (RGB = mean clamped to [0, 1], A = 1); transparent where
  /// no part of the ray is in range
  AverageIntensity,
  /// (1 / u) times the integral of alpha(s) n(s) along the ray (u the unit distance): the
  /// sum VTK's GPU mapper takes over samples u apart, independent of the step; grey,
  /// opaque, clamped to [0, 1]
  Additive,
  /// surfaces where s crosses one of IsoValues: every crossing of the visible ray, in ray
  /// order, composited front to back with RGB = colour(v) alpha(v), A = alpha(v) for the
  /// value v crossed (a surface has no thickness: alpha is not corrected for a length).
  /// A crossing is where s changes sides of v (s >= v or not) between two piece ends.
  IsoSurface,
  /// the scalar s where the ray meets SlicePlane, if that point is visible: RGB =
  /// colour(s) alpha(s), A = alpha(s); transparent elsewhere
  Slice
};

struct RenderSettings
{
  OpticalModel Model = OpticalModel::EmissionAbsorption;
  CompositingOrder Order = CompositingOrder::FrontToBack;
  Interpolation Interp = Interpolation::Trilinear;
  Traversal Walk = Traversal::Equidistant;
  Quadrature Rule = Quadrature::Midpoint;
  /// Distance between samples along a ray, world units; must be finite and > 0. Used by
  /// the equidistant traversal only.
  double SampleDistance = 1.0;
  /// Shift each ray's lattice by a pseudo-random fraction of a step (equidistant only):
  /// trades wood-grain artefacts for noise; reproducible for a given seed.
  bool Jitter = false;
  std::uint32_t JitterSeed = 0;
  /// Largest error that early ray termination may add to any output channel (radiance,
  /// alpha, transmittance, and the pixel composited over a background of radiance at most
  /// BackgroundRadianceBound). 0 disables termination.
  double EarlyTerminationError = 1.0e-3;
  /// Brightest background the image will be composited over (1 for an LDR framebuffer).
  double BackgroundRadianceBound = 1.0;
  /// Skip blocks of the volume that the transfer function makes fully transparent.
  /// Exact: the image is bit-for-bit the same either way, only faster.
  bool SkipEmptySpace = true;
  /// Evaluate one-sample pieces (Riemann, midpoint) eight at a time with AVX2 when the
  /// CPU has it. Exact: the image is bit-for-bit the same either way, only faster.
  bool Simd = true;
  /// The regular-step fast path (float; off here, on by default in the VTK classes): with
  /// the equidistant traversal, front to back, a one-sample rule (midpoint, Riemann),
  /// emission + absorption or absorption only, every full lattice step reads a table of
  /// per-step optical depth sigma SampleDistance and colour (linear between entries, as
  /// the exact path interpolates sigma and colour), takes 1 - exp(-tau) by a float
  /// exponential, steps its position in float from fixed lattice chunks, and composites in
  /// float (the opacity written is 1 - T); the partial pieces at the range ends keep the
  /// exact path (skipped in empty blocks, where they add nothing). Bit-identical with and
  /// without Simd, and with and without SkipEmptySpace. It differs from the exact path by
  /// float rounding only (bounded in Media.h, BuildStepTable; measured in
  /// docs/benchmark.md). Ignored by the other settings. Pre-classified voxels
  /// (Scene::Classified) under the same conditions take a float opacity correction per
  /// full step instead of log1p, exp and expm1 (src/ClassifiedOptics.h, bounded there).
  bool RegularStepTable = false;
  BlendMode Blend = BlendMode::Composite;
  /// Scalars counted by the average-intensity blend (scalar units, closed; low <= high).
  double AverageIntensityRange[2] = { -1.0e300, 1.0e300 };
  /// The iso-surface blend's values (scalar units, finite; any order, duplicates count once).
  std::vector<double> IsoValues;
  /// The slice blend's plane (world; finite origin, nonzero finite normal).
  ClipPlane SlicePlane{ { 0, 0, 0 }, { 0, 0, 1 } };
  /// The scattering models' settings (unused by the others).
  ScatteringSettings Scattering;
  /// Progressive refinement (the lecture's scheme): 0 renders every pixel in one pass;
  /// n in [1, MaxProgressiveLevels] renders n + 1 levels, first every 2^n-th pixel in x and
  /// y, then at each level the pixels halfway between those done, down to every pixel.
  /// Each pixel is cast once, with the ray and the code of a one-pass render, so the
  /// finished image is bit for bit the same; after each level the pixels not yet cast hold
  /// a copy of a cast one (RenderControl::Level).
  int ProgressiveLevels = 0;
};

/// Largest RenderSettings::ProgressiveLevels: a first level of every 2^16-th pixel is one
/// pixel for any image this renderer can hold.
constexpr int MaxProgressiveLevels = 16;

/// The remaining transmittance below which a front-to-back ray may stop: the unseen rest
/// of the ray can change radiance by at most T * (maxSource + background) and
/// transmittance by at most T, so T_cut = error / max(maxSource + background, 1).
/// Never below 1e-300, where double products turn subnormal.
double TerminationTransmittance(double error, double maxSourceRadiance, double backgroundBound);

/// What to render: a scalar volume with a transfer function (post-classified), or, if
/// Classified is set, Levoy's pre-classified voxels (then Volume and TransferFunction are
/// not used).
struct Scene
{
  const ScalarVolume* Volume = nullptr;
  const TransferFunctionTable* TransferFunction = nullptr;
  const ClassifiedVolume* Classified = nullptr;
  double ClassifiedUnitDistance = 1.0; ///< the u of the voxels' opacities, world units
  double ClassifiedMaxColour = 1.0;    ///< bound on any voxel's colour (early termination)
  PixelRays Rays;
  /// Optional window depth ([0, 1], OpenGL convention) of opaque geometry per pixel,
  /// Width x Height, row by row from the bottom; rays stop there.
  const float* Depth = nullptr;
  /// Optional window depth per pixel (same layout) where rays start: the ray of a pixel
  /// integrates [StartDepth, Depth] only (a depth segment, as a depth-peeling stage asks
  /// for). Segments are cut on the same sample lattice as the whole ray, so a ray cast
  /// over [a, b] then [b, c] composites to the ray over [a, c] (to float rounding).
  const float* StartDepth = nullptr;
  /// Clipping planes and cropping regions: rays integrate only their visible parts, cut
  /// exactly at the planes.
  Clipping Clip;
  // The scattering models only (the others ignore these):
  std::vector<Light> Lights;
  /// The radiance of the background: seen through the medium (as RGB + T B), and, for
  /// multiple scattering, the environment radiance arriving from every direction.
  double BackgroundRadiance[3] = { 0, 0, 0 };
  /// Henyey-Greenstein anisotropy g in [-1, 1] (vtkVolumeProperty::ScatteringAnisotropy).
  double PhaseAnisotropy = 0.0;
  /// Optional (ShadowMethod::LightVolume): light volumes kept between renders; null: they
  /// are computed for this render only.
  LightVolumeCache* LightVolumes = nullptr;
};

/// Clips the parameter range [t0, t1] of pixel (px, py)'s ray (distance from the near
/// plane, world units) to the scene's per-pixel depths: it ends at Depth and starts at
/// StartDepth where they are given. The one place every renderer applies them.
void ClipToSceneDepths(const Scene& scene, int px, int py, double& t0, double& t1);

/// A float image: Radiance holds premultiplied linear RGBA (RGB = light the volume sends
/// to the eye, excluding the background; A = 1 - Transmittance, grey). Over a background
/// of radiance B the displayed pixel is RGB + Transmittance * B.
struct Image
{
  int Width = 0;
  int Height = 0;
  std::vector<float> Radiance;      ///< 4 per pixel
  std::vector<float> Transmittance; ///< 1 per pixel

  void Resize(int w, int h); ///< keeps the allocation; contents undefined until written
  void Clear();              ///< transparent: radiance 0, transmittance 1
};

struct RenderStats
{
  std::int64_t Rays = 0;     ///< rays that met the volume
  std::int64_t Segments = 0; ///< ray segments integrated (samples taken)
  /// The render was stopped: the image is transparent, or, if a progressive level was
  /// completed first, that level's filled image (see RenderControl).
  bool Aborted = false;
  int LevelsDone = 0; ///< progressive levels completed (1 for a finished one-pass render)
};

/// The number of chunks the rows of an image `height` rows high are rendered in: 8 to 16,
/// at least 32 rows each where the image is high enough (each chunk ends in a wait for its
/// slowest rows, so fewer, larger chunks keep the threads busy), one per row if fewer rows.
inline int RenderChunkCount(int height)
{
  const int chunks = height / 32 < 8 ? 8 : (height / 32 > 16 ? 16 : height / 32);
  return height < chunks ? (height > 0 ? height : 1) : chunks;
}

/// Optional hooks, called only on the thread that called Render() (VTK's progress and
/// abort machinery is not thread-safe, and a thread pool may never run work on the
/// caller): the rows are rendered in RenderChunkCount chunks, each one ParallelFor over its
/// rows; after each chunk Progress(fraction of pixels done) is called, then Abort() polled
/// (except after the last: the image is complete). Once Abort() returns true the
/// remaining chunks are skipped and the image is transparent.
///
/// With RenderSettings::ProgressiveLevels n > 0 each level's pixels are rendered so
/// (level 0 in one pass, each later one in two: its new rows, then its new columns in the
/// old rows). When level k (of n + 1) is complete, every pixel not cast yet is set to a
/// copy of the cast pixel at the lower-left corner of its 2^(n-k) square, and
/// Level(image, k, n + 1) is called; the last call holds the finished image. An abort
/// after level k leaves that filled image (with any pixels of level k + 1 already cast);
/// an abort before level 0 is complete leaves a transparent image.
struct RenderControl
{
  std::function<void(double)> Progress;
  std::function<bool()> Abort;
  std::function<void(const Image& image, int level, int levels)> Level;
};

/// Runs body(begin, end) over disjoint sub-ranges covering [0, n), possibly in parallel.
using ParallelFor =
  std::function<void(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body)>;

/// Runs the body once over the whole range, on the calling thread.
void SerialFor(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body);

/// Whether RenderSettings::Simd takes effect here: this build has the AVX2 path and this
/// CPU runs it.
bool SimdAvailable();

/// Checks a scene and settings; returns an empty string if they can be rendered,
/// otherwise what is wrong.
std::string Validate(const Scene& scene, const RenderSettings& settings);

/// Renders the scene into `image` (resized to the ray grid). An invalid scene (see
/// Validate) gives a fully transparent image. Returns work counters.
RenderStats Render(const Scene& scene, const RenderSettings& settings, Image& image,
  const ParallelFor& parallelFor = SerialFor, const RenderControl& control = {});

/// Progressive rendering of a scattering model: adds settings.Scattering.SamplesPerPixel
/// samples per pixel to `accumulator` (reset to the ray grid's size if it differs), with
/// sample indices continuing from accumulator.Samples(), so N passes of n samples give
/// the same estimate as one of N n (up to the rounding of the sums). Render() of a scattering model is one such pass into a
/// fresh accumulator, written out. An aborted pass adds nothing; a non-scattering model, a
/// non-composite blend mode or an invalid scene adds nothing either.
RenderStats RenderScatteringSamples(const Scene& scene, const RenderSettings& settings,
  RadianceAccumulator& accumulator, const ParallelFor& parallelFor = SerialFor,
  const RenderControl& control = {});

} // namespace vo
