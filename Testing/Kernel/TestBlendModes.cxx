// The non-compositing blend modes (maximum, minimum, average, additive) against values
// computed from the field and the transfer functions in closed form.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_test;

namespace
{
constexpr double Depth = 1.0;
const vo::Vec3 Size{ 1.0, 1.0, Depth };
constexpr int W = 9, H = 7;

/// s = z / Depth (range [0, 1]) seen from above by vertical rays; the TF is linear over
/// [0, 1]: opacity a0 -> a1, colour c0 -> c1 per channel, so every expected value is a
/// closed form in s.
constexpr double A0 = 0.1, A1 = 0.8, Unit = 2.0;
const double C0[3] = { 0.9, 0.2, 0.4 }, C1[3] = { 0.1, 0.7, 0.5 };

std::unique_ptr<OwnedScene> RampScene(double a0 = A0, double a1 = A1)
{
  std::vector<double> rgb(C0, C0 + 3);
  rgb.insert(rgb.end(), C1, C1 + 3);
  return std::make_unique<OwnedScene>(
    MakeVolume(3, 3, 5, Size, [](double, double, double z) { return static_cast<float>(z / Depth); }),
    vo::TransferFunctionTable(0.0, 1.0, { a0, a1 }, rgb, Unit), TopDownCamera(Size, W, H));
}

/// Positions are float index coordinates (<= 4, so rounded by <= 4 FloatEps), and the
/// trilinear weights, the table coordinate and its interpolation add a dozen float
/// roundings of values <= 1: 32 FloatEps bounds the error of any output here.
constexpr double Tol = 32 * FloatEps;

/// The plane through (0.5, *, 0.6) with slope `slope` in x: z = 0.6 + slope (x - 0.5).
double PlaneHeight(double x, double slope) { return 0.6 + slope * (x - 0.5); }
constexpr double Slope = 0.5;

template <class F>
void ForEachTraversal(F&& check)
{
  for (auto walk : { vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk })
  {
    for (double step : { 0.031, 0.2 })
    {
      vo::RenderSettings s;
      s.Walk = walk;
      s.SampleDistance = step;
      check(s);
    }
  }
}

/// The pixel's x (its vertical ray's).
double PixelX(const OwnedScene& scene, int px, int py)
{
  return scene.View.Rays.Generate(px, py).Origin.x;
}

void ExpectColourOf(const vo::Image& img, std::size_t p, double s, const std::string& what)
{
  const double alpha = A0 + (A1 - A0) * s;
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_NEAR(img.Radiance[4 * p + c], (C0[c] + (C1[c] - C0[c]) * s) * alpha, Tol) << what;
  }
  EXPECT_NEAR(img.Radiance[4 * p + 3], alpha, Tol) << what;
  EXPECT_NEAR(img.Transmittance[p], 1 - alpha, Tol) << what;
}

void ExpectGrey(const vo::Image& img, std::size_t p, double grey, const std::string& what)
{
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_NEAR(img.Radiance[4 * p + c], grey, Tol) << what;
  }
  EXPECT_EQ(img.Radiance[4 * p + 3], 1.f) << what;
  EXPECT_EQ(img.Transmittance[p], 0.f) << what;
}
}

// MIP of a linear field is its value at the highest visible point: the top of the box, or
// where the clipping plane cuts the ray; MinIP its value at the lowest.
TEST(BlendModes, ExtremaOfALinearFieldAreAtTheEndsOfTheVisibleRay)
{
  auto scene = RampScene();
  for (auto mode : { vo::BlendMode::MaximumIntensity, vo::BlendMode::MinimumIntensity })
  {
    const bool max = mode == vo::BlendMode::MaximumIntensity;
    for (bool clipped : { false, true })
    {
      scene->View.Clip = {};
      if (clipped)
      {
        // MIP keeps below the plane, MinIP above it.
        const double side = max ? 1.0 : -1.0;
        scene->View.Clip.Planes.push_back({ { 0.5, 0.5, 0.6 }, { side * Slope, 0, -side } });
      }
      ForEachTraversal([&](vo::RenderSettings s) {
        s.Blend = mode;
        const vo::Image img = RenderImage(scene->View, s);
        for (int py = 0; py < H; ++py)
        {
          for (int px = 0; px < W; ++px)
          {
            const double h = PlaneHeight(PixelX(*scene, px, py), Slope);
            const double expected = max ? (clipped ? std::min(h, Depth) : Depth) / Depth
                                        : (clipped ? std::max(h, 0.0) : 0.0) / Depth;
            ExpectColourOf(img, static_cast<std::size_t>(py) * W + px, expected,
              std::string(max ? "MIP" : "MinIP") + (clipped ? " clipped" : "") + ", walk " +
                std::to_string(int(s.Walk)));
          }
        }
      });
    }
  }
}

// A tent along the ray (0 -> 1 -> 0, peak on a grid plane): the cell walk reads the cell
// faces, so it finds the peak exactly; the equidistant lattice within one step of it.
TEST(BlendModes, MaximumOfATentIsFoundOnGridPlanesOrWithinAStep)
{
  OwnedScene scene(
    MakeVolume(2, 2, 3, Size, [](double, double, double z) { return static_cast<float>(1 - std::abs(2 * z - 1)); }),
    vo::TransferFunctionTable(0.0, 1.0, { A0, A1 }, { C0[0], C0[1], C0[2], C1[0], C1[1], C1[2] }, Unit),
    TopDownCamera(Size, 1, 1));
  vo::RenderSettings s;
  s.Blend = vo::BlendMode::MaximumIntensity;
  s.Walk = vo::Traversal::CellWalk;
  ExpectColourOf(RenderImage(scene.View, s), 0, 1.0, "cell walk");
  s.Walk = vo::Traversal::Equidistant;
  s.SampleDistance = 0.07;
  const float alpha = RenderImage(scene.View, s).Radiance[3];
  // The tent falls by 2 per unit length: a lattice point within step / 2 of the peak.
  EXPECT_LE(alpha, A1 + Tol);
  EXPECT_GE(alpha, A0 + (A1 - A0) * (1 - s.SampleDistance) - Tol);
}

// Average of alpha(s) n(s) with n(s) = s here: a constant opacity a gives a times the
// mean of s over the visible parts in range -- (lo + hi) / 2 of the range of s seen.
TEST(BlendModes, AverageIsTheMeanOverTheRangeOfTheVisibleRay)
{
  const double a = 0.6;
  auto scene = RampScene(a, a);
  struct Case
  {
    double Lo, Hi;
    bool Clipped;
  };
  for (const Case& k : { Case{ -1e300, 1e300, false }, Case{ 0.25, 0.9, false },
         Case{ -1e300, 1e300, true }, Case{ 0.25, 0.9, true } })
  {
    scene->View.Clip = {};
    if (k.Clipped)
    {
      scene->View.Clip.Planes.push_back({ { 0.5, 0.5, 0.6 }, { Slope, 0, -1 } }); // below
    }
    ForEachTraversal([&](vo::RenderSettings s) {
      s.Blend = vo::BlendMode::AverageIntensity;
      s.AverageIntensityRange[0] = k.Lo;
      s.AverageIntensityRange[1] = k.Hi;
      const vo::Image img = RenderImage(scene->View, s);
      for (int py = 0; py < H; ++py)
      {
        for (int px = 0; px < W; ++px)
        {
          const double top = k.Clipped ? std::min(PlaneHeight(PixelX(*scene, px, py), Slope), Depth) : Depth;
          const double lo = std::max(0.0, k.Lo), hi = std::min(top / Depth, k.Hi);
          ExpectGrey(img, static_cast<std::size_t>(py) * W + px, a * 0.5 * (lo + hi),
            "range [" + std::to_string(k.Lo) + ", " + std::to_string(k.Hi) + "]" +
              (k.Clipped ? " clipped" : "") + ", walk " + std::to_string(int(s.Walk)));
        }
      }
    });
  }
  // No part of any ray in range: transparent.
  vo::RenderSettings s;
  s.Blend = vo::BlendMode::AverageIntensity;
  s.AverageIntensityRange[0] = 2;
  s.AverageIntensityRange[1] = 3;
  scene->View.Clip = {};
  const vo::Image none = RenderImage(scene->View, s);
  for (float t : none.Transmittance)
  {
    EXPECT_EQ(t, 1.f);
  }
}

// Additive: (1 / u) integral of a s dt = a / u * (top^2 / 2) / Depth for the visible ray
// [0, top] of z, the same for every step; past 1 it saturates.
TEST(BlendModes, AdditiveIsTheIntegralPerUnitDistance)
{
  const double a = 0.3;
  auto scene = RampScene(a, a);
  for (bool clipped : { false, true })
  {
    scene->View.Clip = {};
    if (clipped)
    {
      scene->View.Clip.Planes.push_back({ { 0.5, 0.5, 0.6 }, { Slope, 0, -1 } });
    }
    ForEachTraversal([&](vo::RenderSettings s) {
      s.Blend = vo::BlendMode::Additive;
      const vo::Image img = RenderImage(scene->View, s);
      for (int py = 0; py < H; ++py)
      {
        for (int px = 0; px < W; ++px)
        {
          const double top = clipped ? std::min(PlaneHeight(PixelX(*scene, px, py), Slope), Depth) : Depth;
          ExpectGrey(img, static_cast<std::size_t>(py) * W + px, a / Unit * 0.5 * top * top / Depth,
            std::string(clipped ? "clipped" : "whole") + ", walk " + std::to_string(int(s.Walk)));
        }
      }
    });
  }
  OwnedScene dense(MakeVolume(2, 2, 2, Size, [](double, double, double z) { return static_cast<float>(z); }),
    ConstantTable(a, { 1, 1, 1 }, 1e-3), TopDownCamera(Size, 1, 1));
  vo::RenderSettings s;
  s.Blend = vo::BlendMode::Additive;
  ExpectGrey(RenderImage(dense.View, s), 0, 1.0, "saturated");
}

TEST(BlendModes, BadSettingsAreRejected)
{
  auto scene = RampScene();
  vo::RenderSettings s;
  s.Blend = vo::BlendMode::AverageIntensity;
  s.AverageIntensityRange[0] = 1;
  s.AverageIntensityRange[1] = 0;
  EXPECT_NE(vo::Validate(scene->View, s).find("average-intensity range"), std::string::npos);
  std::vector<float> rgba(2 * 2 * 2 * 4, 0.5f);
  vo::ClassifiedVolume classified(2, 2, 2, std::move(rgba), vo::Mat4());
  vo::Scene pre = scene->View;
  pre.Classified = &classified;
  s.Blend = vo::BlendMode::MaximumIntensity;
  EXPECT_NE(vo::Validate(pre, s).find("pre-classified"), std::string::npos);
}

// Iso-surfaces of s = z seen from above: the ray meets 0.7 first, then 0.3, each
// composited with the TF at its value; clipped below z = h it meets only those below h.
TEST(BlendModes, IsoSurfacesAreCompositedInRayOrder)
{
  auto scene = RampScene();
  auto over = [](const std::vector<double>& values, double rgb[3], double& t) {
    t = 1;
    for (int c = 0; c < 3; ++c)
    {
      rgb[c] = 0;
    }
    for (double v : values) // in ray order
    {
      const double alpha = A0 + (A1 - A0) * v;
      for (int c = 0; c < 3; ++c)
      {
        rgb[c] += t * (C0[c] + (C1[c] - C0[c]) * v) * alpha;
      }
      t *= 1 - alpha;
    }
  };
  for (bool clipped : { false, true })
  {
    scene->View.Clip = {};
    if (clipped)
    {
      scene->View.Clip.Planes.push_back({ { 0.5, 0.5, 0.6 }, { Slope, 0, -1 } }); // below
    }
    ForEachTraversal([&](vo::RenderSettings s) {
      s.Blend = vo::BlendMode::IsoSurface;
      s.IsoValues = { 0.7, 0.3, 0.7 }; // any order, duplicates once
      const vo::Image img = RenderImage(scene->View, s);
      for (int py = 0; py < H; ++py)
      {
        for (int px = 0; px < W; ++px)
        {
          const double top = clipped ? PlaneHeight(PixelX(*scene, px, py), Slope) : 2.0;
          std::vector<double> met;
          for (double v : { 0.7, 0.3 })
          {
            if (v < top)
            {
              met.push_back(v);
            }
          }
          double rgb[3], t;
          over(met, rgb, t);
          const std::size_t p = static_cast<std::size_t>(py) * W + px;
          const std::string what = std::string(clipped ? "clipped" : "whole") + ", walk " +
            std::to_string(int(s.Walk)) + ", pixel " + std::to_string(px);
          for (int c = 0; c < 3; ++c)
          {
            EXPECT_NEAR(img.Radiance[4 * p + c], rgb[c], Tol) << what;
          }
          EXPECT_NEAR(img.Transmittance[p], t, Tol) << what;
          EXPECT_NEAR(img.Radiance[4 * p + 3], 1 - t, Tol) << what;
        }
      }
    });
  }
}

// A tent (0 -> 1 -> 0 along the ray) crosses 0.5 twice: two surfaces, whatever the step.
TEST(BlendModes, IsoSurfaceOfATentIsMetTwice)
{
  OwnedScene scene(
    MakeVolume(2, 2, 3, Size, [](double, double, double z) { return static_cast<float>(1 - std::abs(2 * z - 1)); }),
    vo::TransferFunctionTable(0.0, 1.0, { 0.5, 0.5 }, { 1, 1, 1, 1, 1, 1 }, Unit), TopDownCamera(Size, 1, 1));
  ForEachTraversal([&](vo::RenderSettings s) {
    s.Blend = vo::BlendMode::IsoSurface;
    s.IsoValues = { 0.5 };
    const vo::Image img = RenderImage(scene.View, s);
    EXPECT_NEAR(img.Transmittance[0], 0.25, Tol) << "walk " << int(s.Walk);
    EXPECT_NEAR(img.Radiance[0], 0.75, Tol) << "walk " << int(s.Walk);
  });
}

// The slice of s = z by the plane z = 0.6 - 0.5 (x - 0.5) is the TF at the plane's
// height; where a clipping plane removes that point the pixel is transparent.
TEST(BlendModes, SliceIsTheTransferFunctionOnThePlane)
{
  auto scene = RampScene();
  for (bool clipped : { false, true })
  {
    scene->View.Clip = {};
    if (clipped)
    {
      scene->View.Clip.Planes.push_back({ { 0.52, 0.5, 0.5 }, { -1, 0, 0 } }); // keeps x <= 0.52
    }
    ForEachTraversal([&](vo::RenderSettings s) {
      s.Blend = vo::BlendMode::Slice;
      s.SlicePlane = { { 0.5, 0.5, 0.6 }, { 0.5, 0, 1 } };
      const vo::Image img = RenderImage(scene->View, s);
      for (int py = 0; py < H; ++py)
      {
        for (int px = 0; px < W; ++px)
        {
          const double x = PixelX(*scene, px, py);
          const std::size_t p = static_cast<std::size_t>(py) * W + px;
          if (clipped && x > 0.52)
          {
            EXPECT_EQ(img.Transmittance[p], 1.f);
            EXPECT_EQ(img.Radiance[4 * p + 3], 0.f);
            continue;
          }
          ExpectColourOf(img, p, (0.6 - 0.5 * (x - 0.5)) / Depth, clipped ? "slice clipped" : "slice");
        }
      }
    });
  }
  vo::RenderSettings s;
  s.Blend = vo::BlendMode::Slice;
  s.SlicePlane.Normal = { 0, 0, 0 };
  EXPECT_NE(vo::Validate(scene->View, s).find("slice plane"), std::string::npos);
}

// Iso values beyond float's range are never crossed by float scalars: nothing is drawn.
TEST(BlendModes, HugeIsoValuesAreNeverCrossed)
{
  auto scene = RampScene();
  vo::RenderSettings s;
  s.Blend = vo::BlendMode::IsoSurface;
  s.IsoValues = { -1e300, 1e300 };
  const vo::Image img = RenderImage(scene->View, s);
  for (float t : img.Transmittance)
  {
    EXPECT_EQ(t, 1.f);
  }
}
