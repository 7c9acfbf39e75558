// VolumeOptics kernel: a counter-based random sampler (VTK-free).
//
// Every random number is a pure function of (seed, pixel, sample index, dimension): no
// state is carried between pixels, samples or threads, so an image is the same for any
// thread count and any order of work, and one sample of one pixel can be replayed alone.
#pragma once

#include <cstdint>

namespace vo
{

/// A bijective 64-bit mixer (the finaliser of SplitMix64, Stafford's variant 13): each
/// output bit depends on every input bit, so nearby counters give unrelated values.
constexpr std::uint64_t MixBits(std::uint64_t x)
{
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBull;
  x ^= x >> 31;
  return x;
}

/// The uniform number in [0, 1) of (seed, pixel, sample, dimension): two rounds of
/// MixBits, the first keyed on the pixel and seed (a stream per pixel), the second on
/// the sample index and dimension within that stream. 53 bits, so 1 is never returned.
constexpr double CounterUniform(
  std::uint32_t seed, std::uint64_t pixel, std::uint32_t sample, std::uint32_t dimension)
{
  const std::uint64_t stream = MixBits(pixel * 0x9E3779B97F4A7C15ull + seed + 1);
  const std::uint64_t counter = (static_cast<std::uint64_t>(sample) << 32) | dimension;
  const std::uint64_t bits = MixBits(stream ^ MixBits(counter + 0xD1B54A32D192ED03ull));
  return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0); // 2^-53
}

/// The random numbers of one sample of one pixel, drawn dimension after dimension.
/// Dimension ranges can be reserved with SetDimension so that one part of an estimator
/// (e.g. the view ray's transmittance) stays independent of how many numbers another part
/// (the scattered path) used.
class PixelSampler
{
public:
  PixelSampler(std::uint32_t seed, std::uint64_t pixel, std::uint32_t sample,
    std::uint32_t firstDimension = 0)
    : Seed(seed)
    , Pixel(pixel)
    , Sample(sample)
    , Dimension(firstDimension)
  {
  }
  /// The next uniform number in [0, 1).
  double Next() { return CounterUniform(this->Seed, this->Pixel, this->Sample, this->Dimension++); }
  std::uint32_t NextDimension() const { return this->Dimension; }
  void SetDimension(std::uint32_t d) { this->Dimension = d; }

private:
  std::uint32_t Seed;
  std::uint64_t Pixel;
  std::uint32_t Sample;
  std::uint32_t Dimension;
};

} // namespace vo
