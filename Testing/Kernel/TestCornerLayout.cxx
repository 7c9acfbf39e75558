// The corner layout of integer volumes (GridVolume::CornerQuads): built only where it is
// exact, and every trilinear sample read from it has the bits of the float grid's; the
// AVX2 path reading it matches the scalar path bit for bit.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace vo_test;

namespace
{
vo::RenderSettings CornerSettings(vo::OpticalModel m, vo::Interpolation interp)
{
  vo::RenderSettings s;
  s.Model = m;
  s.Interp = interp;
  s.SampleDistance = 0.011;
  s.EarlyTerminationError = 1e-3;
  return s;
}

/// An int16-valued volume of nx x ny x nz points over [0, 1]^3 spanning the whole int16
/// range, from a fixed seed.
vo::ScalarVolume IntegerVolume(int nx, int ny, int nz, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(-32768, 32767);
  return MakeVolume(nx, ny, nz, { 1, 1, 1 }, [&](double, double, double) { return static_cast<float>(value(rng)); });
}
}

TEST(CornerLayout, OnlyForInt16ExactVolumes)
{
  EXPECT_NE(IntegerVolume(4, 3, 5, 1).CornerQuads(), nullptr);
  auto withValue = [](float v) {
    return MakeVolume(3, 3, 3, { 1, 1, 1 }, [v](double x, double, double) { return x > 0.9 ? v : 7.f; });
  };
  EXPECT_NE(withValue(-32768.f).CornerQuads(), nullptr);
  EXPECT_NE(withValue(32767.f).CornerQuads(), nullptr);
  EXPECT_EQ(withValue(32768.f).CornerQuads(), nullptr);  // beyond int16
  EXPECT_EQ(withValue(-32769.f).CornerQuads(), nullptr); // beyond int16
  EXPECT_EQ(withValue(0.5f).CornerQuads(), nullptr);     // not an integer
  EXPECT_EQ(withValue(std::nanf("")).CornerQuads(), nullptr);
  EXPECT_EQ(withValue(1e30f).CornerQuads(), nullptr);
}

// Same bits as SampleTrilinear everywhere a renderer samples: inside, on the faces and
// corners, and a rounding error outside the box (p > -1, which lands in cell 0).
TEST(CornerLayout, TrilinearSamplesHaveTheFloatGridsBits)
{
  const int n[3] = { 7, 5, 9 };
  const vo::ScalarVolume v = IntegerVolume(n[0], n[1], n[2], 3);
  const std::int16_t* quads = v.CornerQuads();
  ASSERT_NE(quads, nullptr);
  std::mt19937 rng(11);
  int compared = 0;
  for (int trial = 0; trial < 20000; ++trial)
  {
    float p[3];
    for (int a = 0; a < 3; ++a)
    {
      const int kind = static_cast<int>(rng() % 4);
      std::uniform_real_distribution<float> inside(0.f, static_cast<float>(n[a] - 1));
      p[a] = kind == 0 ? inside(rng)
        : kind == 1    ? static_cast<float>(rng() % n[a]) // on a grid plane, faces included
        : kind == 2    ? std::nextafter(static_cast<float>(n[a] - 1), 0.f)
                       : -std::uniform_real_distribution<float>(0.f, 1e-3f)(rng);
    }
    float expected;
    v.SampleTrilinear(p, &expected);
    const float got = v.TrilinearFromCorners(quads, p);
    EXPECT_EQ(std::memcmp(&expected, &got, sizeof got), 0)
      << "at " << p[0] << " " << p[1] << " " << p[2] << ": " << expected << " vs " << got;
    ++compared;
  }
  EXPECT_EQ(compared, 20000);
}

// The AVX2 path's 128-bit corner loads give the scalar path's image and segment count,
// for every model and both interpolants, on an int16 volume with a table reaching opaque.
TEST(CornerLayout, SimdChangesNoBitOnIntegerVolumes)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  const auto random = RandomScene(23, 24, 20, 0.05, 11);
  std::vector<float> values(random->Volume.Data(), random->Volume.Data() + 11 * 11 * 11);
  for (float& x : values)
  {
    x = std::round(x * 12000.f - 9000.f); // integers in [-9000, 21000]: the table's range below
  }
  const int entries = 48;
  std::vector<double> alpha(entries), rgb(3 * entries);
  for (int i = 0; i < entries; ++i)
  {
    alpha[i] = i % 11 == 4 ? 1.0 : 0.015 * (i % 13);
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = 0.2 + 0.02 * ((i + 7 * c) % 31);
    }
  }
  OwnedScene scene(vo::ScalarVolume(11, 11, 11, values, random->Volume.WorldToIndex()),
    vo::TransferFunctionTable(-6000.0, 18000.0, alpha, rgb, 0.05), random->View.Rays);
  ASSERT_NE(scene.Volume.CornerQuads(), nullptr);
  for (auto model : { vo::OpticalModel::EmissionOnly, vo::OpticalModel::AbsorptionOnly,
         vo::OpticalModel::EmissionAbsorption })
  {
    for (auto interp : { vo::Interpolation::Nearest, vo::Interpolation::Trilinear })
    {
      const Toggled t = RenderToggled(scene.View, CornerSettings(model, interp), &vo::RenderSettings::Simd);
      EXPECT_TRUE(t.SameBits);
      EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
      EXPECT_GT(t.SegmentsOn, 1000); // the rays do cross the volume
    }
  }
}
