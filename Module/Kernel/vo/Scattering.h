// VolumeOptics kernel: settings and results of the scattering models (VTK-free).
//
// The scattering optical models (Max 1995, sections 4-6) read the transfer functions as
// a participating medium: the scalar-opacity TF gives the extinction sigma_t (per world
// unit, with VTK's unit-distance meaning), the colour TF the single-scattering albedo
// (linear RGB in [0, 1]), sigma_s = albedo sigma_t. The light is the scene's lights (and,
// for multiple scattering, the background as environment radiance from every direction).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vo
{

struct Image;

/// How single scattering with shadows finds the transmittance from a sample to a light.
enum class ShadowMethod
{
  /// a shadow ray per sample and light, with the view rays' traversal and quadrature
  /// (equidistant pieces of SampleDistance, midpoint rule, exact exponential per piece)
  ShadowRays,
  /// a light-transmittance volume per light: the shadow-ray transmittance at the points of
  /// a lattice over the volume's box (about every second point of the volume per axis, at
  /// least 9), interpolated trilinearly at each sample; computed once per light, TF,
  /// volume, sample distance and clipping (kept in a LightVolumeCache between renders)
  LightVolume
};

/// vtkVolumeProperty's Shade on in the single-scattering models: the surface-like variant
/// of single scattering, Phong with gradient normals instead of the phase function (see
/// docs/design.md, "Radiometric contract").
struct PhongShading
{
  bool Enabled = false;
  double Ambient = 0.1, Diffuse = 0.7, Specular = 0.2, SpecularPower = 10.0;
};

struct ScatteringSettings
{
  ShadowMethod Shadows = ShadowMethod::ShadowRays;
  /// Samples (light paths) per pixel and render of multiple scattering; for single
  /// scattering, the number of jittered sample lattices averaged if RenderSettings::Jitter
  /// is on (without jitter single scattering is deterministic: one lattice, counted as one
  /// sample). At least 1.
  int SamplesPerPixel = 1;
  /// Key of the counter-based random numbers: a given seed gives the same image for any
  /// thread count.
  std::uint32_t Seed = 0;
  /// The radiance of the light a medium emits where it absorbs (a grey body in thermal
  /// equilibrium: emission sigma_a * EmissionRadiance, Kirchhoff's law). 0 (the default)
  /// is the contract's "the source is scattered light only"; the grey furnace test sets
  /// it to the environment's radiance, for which the exact answer is that radiance.
  double EmissionRadiance[3] = { 0, 0, 0 };
  /// Single scattering only (multiple scattering ignores it).
  PhongShading Shading;
};

/// Multiple scattering's path termination (the estimator in Scattering.cxx; the effect
/// plan's noise bound reads the same numbers): Russian roulette from this many scattering
/// events on, with survival probability the path throughput's largest channel, at most
/// MultipleScatteringMaxSurvival; a path ends after MultipleScatteringMaxEvents regardless.
constexpr int MultipleScatteringRouletteFrom = 3;
constexpr int MultipleScatteringMaxEvents = 16384;
constexpr double MultipleScatteringMaxSurvival = 0.95;

/// One light's transmittance lattice (ShadowMethod::LightVolume).
struct LightTransmittanceGrid
{
  std::vector<std::uint64_t> Key; ///< what it was computed from (see Scattering.cxx)
  int Dims[3] = { 0, 0, 0 };      ///< lattice points per axis, spanning the index box
  std::vector<float> Transmittance;
};

/// Light-transmittance volumes kept between renders: give the same cache to every render of
/// a scene (Scene::LightVolumes) and each light's volume is computed only when the light,
/// the TF, the volume (its buffer, placement and block ranges), the sample distance or the
/// clipping changed. A caller that rewrites voxel values in place without changing any
/// block's value range must Clear() it.
class LightVolumeCache
{
public:
  void Clear() { this->Grids.clear(); }
  /// Light volumes computed so far (for tests and profiling).
  std::int64_t Builds() const { return this->BuildCount; }
  std::vector<LightTransmittanceGrid> Grids; ///< one per light, in the scene's order
  std::int64_t BuildCount = 0;
};

/// Per-pixel sums of independent estimates of radiance (RGB) and view transmittance: the
/// mean is the image, the spread of the estimates its standard error. Progressive
/// rendering adds samples to the same accumulator while the scene is unchanged.
class RadianceAccumulator
{
public:
  /// Clears and sizes for a w x h image.
  void Reset(int w, int h);
  int Width() const { return this->W; }
  int Height() const { return this->H; }
  /// Samples taken by every pixel so far (an aborted pass adds none).
  std::uint32_t Samples() const { return this->SampleCount; }

  /// Adds one estimate of pixel p: radiance rgb and transmittance t.
  void Add(std::size_t p, const double rgb[3], double t)
  {
    double* s = &this->Sum[4 * p];
    double* q = &this->SumSquares[4 * p];
    for (int c = 0; c < 3; ++c)
    {
      s[c] += rgb[c];
      q[c] += rgb[c] * rgb[c];
    }
    s[3] += t;
    q[3] += t * t;
  }
  /// Adds the sums and samples of `pass` (same size): a pass is merged only once
  /// complete, so an aborted pass leaves the accumulator as it was.
  void Merge(const RadianceAccumulator& pass, std::uint32_t samplesPerPixel);

  /// The standard error of the mean of pixel p's channel c (0-2 radiance, 3 transmittance):
  /// the sample standard deviation over sqrt(samples); 0 with fewer than two samples.
  double StdError(std::size_t p, int c) const;

  /// The mean into `image` (premultiplied RGBA, A = 1 - T, as Render() writes it) and, if
  /// given, the standard error of the mean radiance per pixel and channel (3 per pixel; 0
  /// with fewer than two samples).
  void Write(Image& image, std::vector<float>* radianceStdError = nullptr) const;

private:
  int W = 0, H = 0;
  std::uint32_t SampleCount = 0;
  std::vector<double> Sum, SumSquares; // 4 per pixel: RGB, transmittance
};

} // namespace vo
