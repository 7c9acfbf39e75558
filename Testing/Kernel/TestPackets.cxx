// The packet path (src/Packet.h: eight rays per AVX2 loop for emission + absorption and
// absorption only, trilinear, equidistant, front to back) gives every pixel the bits and
// the piece count of the ray-by-ray scalar loop, on every setting it covers: three rules
// (midpoint, Riemann, pre-integrated),
// jitter, empty-space skipping on and off, termination on and off, the regular-step fast
// path (RenderSettings::RegularStepTable) on and off, an opaque-geometry
// depth buffer, int16-exact volumes (corner layout) and float ones, images whose columns
// are not a multiple of the packet width and rays that miss the volume.
#include "KernelScenes.h"
#include "src/Batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace vo_test;

namespace
{
/// Colour channel c of PacketScene's smooth table at entry i.
double SmoothColour(int i, int c) { return 0.1 + 0.01 * i + 0.05 * c; } // <= 0.83

/// The random scene with its field scaled to integers (corner layout) or left as floats;
/// smooth: a table of 64 entries, opacity rising linearly 0 .. 0.5, colours linear
/// (SmoothColour), instead of one with empty entries and nearly opaque spikes.
std::unique_ptr<OwnedScene> PacketScene(bool integer, int w, int h, bool smooth = false, int n = 12)
{
  const auto random = RandomScene(31, w, h, 0.05, n);
  std::vector<float> values(random->Volume.Data(), random->Volume.Data() + n * n * n);
  std::vector<double> alpha(40), rgb(3 * 40);
  for (int i = 0; i < 40; ++i)
  {
    alpha[i] = i % 9 == 5 ? 0.995 : (i < 6 ? 0.0 : 0.02 * (i % 7)); // empty low end: skipping
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = 0.1 + 0.03 * ((i + 5 * c) % 29);
    }
  }
  if (smooth)
  {
    alpha.assign(64, 0.0);
    rgb.assign(3 * 64, 0.0);
    for (int i = 0; i < 64; ++i)
    {
      alpha[i] = 0.5 * i / 63.0;
      for (int c = 0; c < 3; ++c)
      {
        rgb[3 * i + c] = SmoothColour(i, c);
      }
    }
  }
  double lo = 0.0, hi = 2.5;
  if (integer)
  {
    for (float& x : values)
    {
      x = std::round(x * 10000.f - 3000.f);
    }
    lo = -3000.0;
    hi = 22000.0;
  }
  auto scene = std::make_unique<OwnedScene>(vo::ScalarVolume(n, n, n, values, random->Volume.WorldToIndex()),
    vo::TransferFunctionTable(lo, hi, alpha, rgb, 0.05), random->View.Rays);
  return scene;
}

/// Settings for comparing the regular-step path with the exact one: no termination (its
/// float test may stop a step apart), the exact path selected.
vo::RenderSettings UnterminatedExact(double step, bool simd)
{
  vo::RenderSettings s;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0.0;
  s.Simd = simd;
  s.RegularStepTable = false;
  return s;
}

/// The largest difference of two images in any radiance channel.
double MaxRadianceDifference(const vo::Image& a, const vo::Image& b)
{
  double worst = 0;
  for (std::size_t i = 0; i < a.Radiance.size(); ++i)
  {
    worst = std::max(worst, std::fabs(static_cast<double>(a.Radiance[i]) - b.Radiance[i]));
  }
  return worst;
}
}

TEST(Packets, SameBitsAndPiecesAsTheScalarLoop)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  int settingsCompared = 0;
  for (bool integer : { true, false })
  {
    // 29 x 17: columns of 17 rays, not a multiple of 8; the perspective view's corners miss.
    const auto scene = PacketScene(integer, 29, 17);
    ASSERT_EQ(scene->Volume.CornerQuads() != nullptr, integer);
    for (auto model : { vo::OpticalModel::AbsorptionOnly, vo::OpticalModel::EmissionAbsorption })
    {
      for (auto rule : { vo::Quadrature::Midpoint, vo::Quadrature::Riemann, vo::Quadrature::Preintegrated })
      {
        for (int variant = 0; variant < 16; ++variant)
        {
          vo::RenderSettings s;
          s.Model = model;
          s.Rule = rule;
          s.SampleDistance = 0.013;
          s.Jitter = variant & 1;
          s.JitterSeed = 5;
          s.SkipEmptySpace = variant & 2;
          s.EarlyTerminationError = variant & 4 ? 1e-3 : 0.0;
          s.RegularStepTable = variant & 8; // the regular-step fast path's own packet loop
          const Toggled t = RenderToggled(scene->View, s, &vo::RenderSettings::Simd);
          EXPECT_TRUE(t.SameBits) << "integer " << integer << " model " << static_cast<int>(model)
                                  << " rule " << static_cast<int>(rule) << " variant " << variant;
          EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
          EXPECT_GT(t.SegmentsOn, 5000); // the rays do cross the volume
          ++settingsCompared;
        }
      }
    }
  }
  EXPECT_EQ(settingsCompared, 192);
}

// Opaque geometry in front of part of the volume cuts each ray at its own depth.
TEST(Packets, DepthBufferCutsEachRayAsTheScalarLoop)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  const int w = 23, h = 19;
  auto scene = PacketScene(true, w, h);
  std::vector<float> depth(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      depth[static_cast<std::size_t>(y) * w + x] = x < w / 2 ? 1.f : 0.2f + 0.7f * y / h;
    }
  }
  scene->View.Depth = depth.data();
  vo::RenderSettings s;
  s.SampleDistance = 0.011;
  s.EarlyTerminationError = 1e-3;
  const Toggled t = RenderToggled(scene->View, s, &vo::RenderSettings::Simd);
  EXPECT_TRUE(t.SameBits);
  EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
  scene->View.Depth = nullptr;
  vo::RenderStats uncut;
  RenderImage(scene->View, s, vo::SerialFor, &uncut);
  EXPECT_LT(t.SegmentsOn, uncut.Segments); // the depth buffer did cut rays
}

// Lanes take rays from a per-block stream: how rows are dealt to threads changes no bit.
TEST(Packets, IndependentOfThreadsAndBlocks)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  const auto scene = PacketScene(true, 37, 41);
  vo::RenderSettings s;
  s.SampleDistance = 0.009;
  s.EarlyTerminationError = 1e-3;
  vo::RenderStats serial, threaded;
  const vo::Image a = RenderImage(scene->View, s, vo::SerialFor, &serial);
  const vo::Image b = RenderImage(scene->View, s, ThreadedFor(3, 1), &threaded);
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_EQ(serial.Segments, threaded.Segments);
  s.Simd = false;
  EXPECT_TRUE(SameBits(a, RenderImage(scene->View, s, ThreadedFor(2, 5))));
}

// The regular-step fast path integrates the pieces the exact path integrates (without
// termination, whose float test may stop a step apart) but the partial ones in empty
// blocks, which add nothing, and its image is a different one (the setting does act)
// within its error bound, float rounding only (Media.h, BuildStepTable): per step the
// opacity (and transmittance) off by (9 tau_max + 6.2) 2^-24, a colour term by C_max
// times that + 7 2^-24, plus 6 2^-24 for the float compositing and the positions (on
// this smooth TF a position off by 2^-23 of the box moves tau by less than 2^-24: the
// table rises by 0.004 in tau per entry, about 64 entries per voxel). Over a ray the
// errors add (|prod a - prod b| <= sum |a - b| for factors in [0, 1], and likewise for
// the radiance terms T_k alpha_k C_k, C <= 1), so a channel is off by at most n (term),
// n the ray's pieces.
TEST(Packets, RegularStepTableSamePiecesAndBoundedError)
{
  const auto scene = PacketScene(true, 29, 17, true);
  const double unit = 0.05;
  const double sigmaMax = -std::log(1 - 0.5) / unit; // the table's densest entry
  for (bool simd : { false, true })
  {
    vo::RenderSettings s = UnterminatedExact(0.013, simd);
    vo::RenderStats exactStats, fastStats;
    const vo::Image exact = RenderImage(scene->View, s, vo::SerialFor, &exactStats);
    s.RegularStepTable = true;
    const vo::Image fast = RenderImage(scene->View, s, vo::SerialFor, &fastStats);
    // The same pieces, less the partial ones in empty blocks (at most two per ray).
    EXPECT_LE(fastStats.Segments, exactStats.Segments);
    EXPECT_GE(fastStats.Segments, exactStats.Segments - 2 * 29 * 17);
    EXPECT_FALSE(SameBits(exact, fast));
    const double opacityTerm = (9 * sigmaMax * s.SampleDistance + 6.2) * FloatEps;
    const double term = opacityTerm + 7 * FloatEps + 6 * FloatEps; // C <= 1 (SmoothColour)
    const double n = std::sqrt(3.0) / s.SampleDistance + 2; // the unit box's diagonal / step, + 2 ends
    const double worst = MaxRadianceDifference(exact, fast);
    EXPECT_LE(worst, n * term);
    EXPECT_GT(worst, 0.0);
  }
}

// ExpNegative (Batch.h) against exp in double on 2 million points of [0, 87] and at the
// ends: within its derived bound, 5.2 2^-24 relative; exp(-0) is exactly 1 (an empty
// sample adds exactly nothing), and beyond the clamp (87) the result is within the bound of exp(-87) = 1.65e-38.
TEST(Packets, ExpNegativeWithinItsBound)
{
  double worst = 0;
  const int steps = 2000000;
  for (int i = 0; i <= steps; ++i)
  {
    const float x = static_cast<float>(87.0 * i / steps);
    float r;
    vo::detail::ExpNegative(x, r);
    const double e = std::exp(-static_cast<double>(x));
    worst = std::max(worst, std::fabs(r - e) / e);
  }
  EXPECT_LE(worst, 5.2 * FloatEps);
  EXPECT_GT(worst, 0.0);
  float one, tiny;
  vo::detail::ExpNegative(0.f, one);
  EXPECT_EQ(one, 1.f);
  vo::detail::ExpNegative(1e30f, tiny);
  EXPECT_GE(tiny, 0.f);
  EXPECT_LE(tiny, std::exp(-87.0) * (1 + 5.2 * FloatEps));
}

// A TF that jumps from empty to opacity 0.995 per 0.05 between two entries, on a field
// linear in x and constant in y and z, seen straight down z: every ray samples one
// scalar (its x is the same in both paths' float positions, d.x = 0; y and z do not
// matter), and across the image that scalar sweeps the jump, so the entry weights cover
// (0, 1). There the old table (the corrected opacity lerped between entries) was off by
// the table-spacing term, here 0.16 of the colour; the table of optical depths with
// 1 - exp(-tau) per sample is the exact path to float rounding (Media.h, BuildStepTable):
// per step (9 tau_max + 6.2) 2^-24 C_max + 7 2^-24 + 6 2^-24 (compositing), n steps.
TEST(Packets, RegularStepTableOnAJumpingTableIsTheExactPathToFloat)
{
  const double depth = 0.1, unit = 0.05;
  const vo::Vec3 size{ 1.0, 1.0, depth };
  const std::vector<double> alpha{ 0.0, 0.0, 0.995, 0.995 };
  const std::vector<double> rgb{ 0.9, 0.5, 0.2, 0.9, 0.5, 0.2, 0.3, 0.8, 0.6, 0.2, 0.9, 1.0 };
  OwnedScene scene(MakeVolume(17, 2, 2, size, [](double x, double, double) { return static_cast<float>(x); }),
    vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit), TopDownCamera(size, 64, 32));
  const double tauMax = -std::log(1 - 0.995) / unit * 0.01;
  for (bool simd : { false, true })
  {
    vo::RenderSettings s = UnterminatedExact(0.01, simd);
    const vo::Image exact = RenderImage(scene.View, s, vo::SerialFor);
    s.RegularStepTable = true;
    vo::RenderStats stats;
    const vo::Image fast = RenderImage(scene.View, s, vo::SerialFor, &stats);
    const double n = depth / s.SampleDistance + 2; // full steps and the two ends
    const double bound = n * ((9 * tauMax + 6.2) * FloatEps + 13 * FloatEps);
    EXPECT_LE(MaxRadianceDifference(exact, fast), bound) << "simd " << simd;
    EXPECT_GT(stats.Segments, 64 * 32 * (n - 3)); // every ray crossed the slab
  }
}

// Closed form: a homogeneous slab seen straight through has T = exp(-sigma depth) and
// radiance C (1 - T). A flat TF makes every full step the same: tau = sigma step rounded
// once (tau 2^-24 relative, tau < 0.1 here), exp(-tau) by ExpNegative (5.2 2^-24) and
// T's product (2^-24), so T is off by at most (6.3 n + 1) 2^-24 relative after n steps
// (one more rounding for the float pixel). The radiance telescopes: sum T_k (1 - e_k) =
// 1 - T_n for the computed factors e_k, so beyond C |dT_n| only its roundings count,
// 1 - e_k (exact: e_k >= 1/2), (1 - e_k) C, T_k times that and the float sum (3 per step)
// and the pieces': |dL| <= (5 n + 3) 2^-24 C, one more for the pixel.
TEST(Packets, RegularStepTableOnAHomogeneousSlabIsTheClosedFormToFloatRounding)
{
  const double depth = 2.0, alpha = 0.3, unit = 0.05;
  const std::vector<double> rgb{ 0.9, 0.5, 0.2 };
  const auto scene = HomogeneousSlab(depth, alpha, rgb, unit);
  const double sigma = -std::log(1 - alpha) / unit;
  const double t = std::exp(-sigma * depth);
  for (bool simd : { false, true })
  {
    vo::RenderSettings s;
    s.SampleDistance = 0.013;
    s.EarlyTerminationError = 0.0;
    s.Simd = simd;
    s.RegularStepTable = true;
    vo::RenderStats stats;
    const vo::Image img = RenderImage(scene->View, s, vo::SerialFor, &stats);
    const double n = static_cast<double>(stats.Segments);
    EXPECT_GT(n, depth / s.SampleDistance - 1); // every step was integrated
    EXPECT_NEAR(img.Transmittance[0], t, (6.3 * n + 1) * FloatEps * t);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(img.Radiance[c], rgb[c] * (1 - t), (5 * n + 4) * FloatEps * rgb[c]) << "channel " << c;
    }
  }
}

// Empty-space skipping stays exact on the regular-step fast path, also where it skips
// the partial pieces in empty blocks (InEmptyBlock): the same bits with it on and off,
// with and without SIMD, and fewer pieces.
TEST(Packets, RegularStepTableSkippingChangesNoBit)
{
  for (bool integer : { true, false })
  {
    const auto scene = PacketScene(integer, 29, 17, false, 41); // 5^3 blocks, some empty
    for (bool simd : { false, true })
    {
      vo::RenderSettings s;
      s.SampleDistance = 0.013;
      s.EarlyTerminationError = 1e-3;
      s.Simd = simd;
      s.RegularStepTable = true;
      const Toggled t = RenderToggled(scene->View, s, &vo::RenderSettings::SkipEmptySpace);
      EXPECT_TRUE(t.SameBits) << "integer " << integer << " simd " << simd;
      EXPECT_LT(t.SegmentsOn, t.SegmentsOff);
    }
  }
}
