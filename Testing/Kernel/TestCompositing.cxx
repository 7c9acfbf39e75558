// Compositing order, early ray termination and threading on a random scene.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_test;

namespace
{
constexpr int W = 48, H = 40;

vo::RenderSettings Settings(vo::OpticalModel m, vo::CompositingOrder o, double error)
{
  vo::RenderSettings s;
  s.Model = m;
  s.Order = o;
  s.SampleDistance = 0.01;
  s.EarlyTerminationError = error;
  return s;
}

/// Upper bound on the number of segments along any ray of the random scene: the box
/// diagonal over the step, plus the two partial ends.
double MaxSegments(double step) { return std::sqrt(3.0) / step + 2; }

void SimdChangesNoBitOn(double scale, double shift);
}

// "Over" front-to-back and back-to-front are algebraically equal. Both sum the same
// float segment optics in double: each of the N partial sums and products has relative
// rounding <= 2^-53, so the two results differ by <= 2 N 2^-53 (|L| + maxSource), plus
// one float rounding of each output (2^-24 relative).
TEST(Compositing, FrontToBackEqualsBackToFront)
{
  for (auto model : { vo::OpticalModel::EmissionOnly, vo::OpticalModel::AbsorptionOnly,
         vo::OpticalModel::EmissionAbsorption })
  {
    auto scene = RandomScene(7, W, H);
    const auto ftb = RenderImage(scene->View, Settings(model, vo::CompositingOrder::FrontToBack, 0));
    const auto btf = RenderImage(scene->View, Settings(model, vo::CompositingOrder::BackToFront, 0));
    const double n = MaxSegments(0.01);
    const double maxSource = scene->Table.MaxSourceRadiance();
    for (std::size_t i = 0; i < ftb.Radiance.size(); ++i)
    {
      const double a = ftb.Radiance[i], b = btf.Radiance[i];
      // Emission only adds up to N glow terms (each <= maxSource * glow * step).
      const double scale = std::fabs(a) + (i % 4 == 3 ? 1.0 : maxSource) +
        (model == vo::OpticalModel::EmissionOnly ? std::fabs(a) : 0.0);
      const double tol = 2 * n * DoubleEps * scale + 2 * FloatEps * std::fabs(a);
      EXPECT_NEAR(a, b, tol) << "channel " << i;
    }
    for (std::size_t i = 0; i < ftb.Transmittance.size(); ++i)
    {
      EXPECT_NEAR(ftb.Transmittance[i], btf.Transmittance[i],
        2 * n * DoubleEps + FloatEps * ftb.Transmittance[i]);
    }
  }
}

// Early termination adds at most the requested error to every channel, also to the
// pixel composited over the brightest allowed background; and it does terminate.
TEST(Compositing, EarlyTerminationWithinItsBound)
{
  auto scene = RandomScene(11, W, H);
  const double background = 1.0;
  const auto full =
    RenderImage(scene->View, Settings(vo::OpticalModel::EmissionAbsorption, vo::CompositingOrder::FrontToBack, 0));
  vo::RenderStats fullStats;
  RenderImage(scene->View, Settings(vo::OpticalModel::EmissionAbsorption, vo::CompositingOrder::FrontToBack, 0),
    vo::SerialFor, &fullStats);
  for (double error : { 1e-2, 1e-3, 1e-5 })
  {
    vo::RenderStats stats;
    auto s = Settings(vo::OpticalModel::EmissionAbsorption, vo::CompositingOrder::FrontToBack, error);
    s.BackgroundRadianceBound = background;
    const auto cut = RenderImage(scene->View, s, vo::SerialFor, &stats);
    EXPECT_LT(stats.Segments, fullStats.Segments) << "termination must actually skip work";
    // Beyond the termination error itself, only float output rounding (2^-24 relative).
    double worst = 0;
    for (std::size_t p = 0; p < full.Transmittance.size(); ++p)
    {
      for (int c = 0; c < 4; ++c)
      {
        const double d = std::fabs(full.Radiance[4 * p + c] - cut.Radiance[4 * p + c]);
        EXPECT_LE(d, error + 4 * FloatEps);
        worst = std::max(worst, d);
      }
      const double dT = std::fabs(full.Transmittance[p] - cut.Transmittance[p]);
      EXPECT_LE(dT, error + FloatEps);
      for (int c = 0; c < 3; ++c)
      {
        const double over = full.Radiance[4 * p + c] + full.Transmittance[p] * background;
        const double overCut = cut.Radiance[4 * p + c] + cut.Transmittance[p] * background;
        EXPECT_LE(std::fabs(over - overCut), error + 4 * FloatEps);
      }
    }
    EXPECT_GT(worst, 0.0) << "the scene must exercise termination";
  }
}

TEST(Compositing, TerminationTransmittanceFollowsTheBound)
{
  EXPECT_DOUBLE_EQ(vo::TerminationTransmittance(1e-3, 4.0, 1.0), 1e-3 / 5.0);
  // Dim scenes never let T_cut exceed the error: transmittance itself is an output.
  EXPECT_DOUBLE_EQ(vo::TerminationTransmittance(1e-3, 0.1, 0.0), 1e-3);
  EXPECT_DOUBLE_EQ(vo::TerminationTransmittance(0.0, 1.0, 1.0), 1e-300);
  EXPECT_DOUBLE_EQ(vo::TerminationTransmittance(std::nan(""), 1.0, 1.0), 1e-300);
}

// Pixels are independent, so any partition over any number of threads gives the same bits.
TEST(Compositing, ImagesIdenticalForAnyThreadCount)
{
  auto scene = RandomScene(3, 61, 37);
  for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
  {
    const auto s = Settings(vo::OpticalModel::EmissionAbsorption, order, 1e-3);
    const auto serial = RenderImage(scene->View, s);
    for (int threads : { 2, 3, 8 })
    {
      const auto parallel = RenderImage(scene->View, s, ThreadedFor(threads, threads));
      EXPECT_TRUE(SameBits(serial, parallel)) << threads << " threads";
    }
  }
}

// Skipping blocks that the TF makes transparent is exact: same bits, less work. The TF
// is zero below 0.9 so that most of the random scene is empty space. Also with the
// scalars scaled to denormals (a block range of 1e-39 reads table coordinates through
// the prescaled map) and spread over +-2.5e38 (s - lo beyond float).
TEST(Compositing, EmptySpaceSkippingChangesNoBit)
{
  auto scene = RandomScene(13, W, H, 0.05, 41); // 5^3 blocks of 8^3 cells
  const int n = 64;
  std::vector<double> alpha(n), rgb(3 * n, 0.8);
  for (int i = 0; i < n; ++i)
  {
    const double s = 2.5 * i / (n - 1);
    alpha[i] = s < 0.9 ? 0.0 : 0.6 * (s - 0.9);
  }
  for (const auto& [scale, shift] : { std::pair<double, double>{ 1.0, 0.0 }, { 1e-39, 0.0 }, { 2e38, -1.25 } })
  {
    std::vector<float> values(scene->Volume.Data(), scene->Volume.Data() + 41 * 41 * 41);
    for (float& v : values)
    {
      v = static_cast<float>((v + shift) * scale);
    }
    OwnedScene sparse(vo::ScalarVolume(41, 41, 41, values, scene->Volume.WorldToIndex()),
      vo::TransferFunctionTable(shift * scale, (2.5 + shift) * scale, alpha, rgb, 0.05), scene->View.Rays);
    for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
    {
      for (auto interp : { vo::Interpolation::Nearest, vo::Interpolation::Trilinear })
      {
        auto s = Settings(vo::OpticalModel::EmissionAbsorption, order, 1e-3);
        s.Interp = interp;
        s.SampleDistance = 0.003;
        const Toggled t = RenderToggled(sparse.View, s, &vo::RenderSettings::SkipEmptySpace);
        EXPECT_TRUE(t.SameBits) << "scalars scaled by " << scale;
        EXPECT_LT(t.SegmentsOn, t.SegmentsOff) << "the scene must have empty space to skip";
      }
    }
  }
}

// The AVX2 batch path computes what the scalar path computes, operation for operation:
// same bits for every model, interpolant, order, one-sample rule and traversal, on a
// scene with NaN voxels (empty space), scalars beyond both ends of the TF range (clamped)
// and fully opaque entries (optical depth far beyond the series' 1/8). The scalars are
// taken as they are, scaled to denormals (range 1.3e-39: a prescaled coordinate map) and
// spread over +-3e38 (range 2.6e38: s - lo would overflow float).
TEST(Compositing, SimdChangesNoBit)
{
  if (!vo::SimdAvailable())
  {
    GTEST_SKIP() << "no AVX2 on this CPU or in this build";
  }
  struct Axis
  {
    double Scale, Shift; // scalar s becomes (s + Shift) * Scale, table ends likewise
  };
  for (const Axis axis : { Axis{ 1.0, 0.0 }, Axis{ 1e-39, 0.0 }, Axis{ 2e38, -1.0 } })
  {
    SimdChangesNoBitOn(axis.Scale, axis.Shift);
  }
}

namespace
{
void SimdChangesNoBitOn(double scale, double shift)
{
  auto scene = RandomScene(17, W, H, 0.05, 13);
  std::vector<float> values(scene->Volume.Data(), scene->Volume.Data() + 13 * 13 * 13);
  for (float& v : values)
  {
    v = static_cast<float>((v + shift) * scale);
  }
  for (std::size_t i = 5; i < values.size(); i += 97)
  {
    values[i] = std::nanf("");
  }
  const int n = 32;
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = i % 7 == 3 ? 1.0 : (i % 5 == 0 ? 0.0 : 0.02 * i);
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = 0.1 + 0.03 * ((i + 5 * c) % 29);
    }
  }
  OwnedScene mixed(vo::ScalarVolume(13, 13, 13, values, scene->Volume.WorldToIndex()),
    vo::TransferFunctionTable((0.3 + shift) * scale, (1.6 + shift) * scale, alpha, rgb, 0.05),
    scene->View.Rays);
  int compared = 0;
  for (auto model : { vo::OpticalModel::EmissionOnly, vo::OpticalModel::AbsorptionOnly,
         vo::OpticalModel::EmissionAbsorption })
  {
    for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
    {
      for (auto interp : { vo::Interpolation::Nearest, vo::Interpolation::Trilinear })
      {
        for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint })
        {
          for (auto walk : { vo::Traversal::Equidistant, vo::Traversal::CellWalk })
          {
            for (bool regular : { false, true }) // RenderSettings::RegularStepTable
            {
              auto s = Settings(model, order, 1e-3);
              s.Interp = interp;
              s.Rule = rule;
              s.Walk = walk;
              s.SampleDistance = 0.007;
              s.RegularStepTable = regular;
              const Toggled t = RenderToggled(mixed.View, s, &vo::RenderSettings::Simd);
              EXPECT_TRUE(t.SameBits) << "scalars scaled by " << scale << " regular " << regular;
              EXPECT_EQ(t.SegmentsOff, t.SegmentsOn);
              ++compared;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 96);
}
}

// Invalid scenes are reported and give a transparent, finite image.
TEST(Compositing, InvalidInputsGiveTransparentImages)
{
  auto scene = RandomScene(5, 8, 8);
  vo::RenderSettings s;
  for (double step : { 0.0, -1.0, std::nan(""), HUGE_VAL })
  {
    s.SampleDistance = step;
    EXPECT_FALSE(vo::Validate(scene->View, s).empty());
    const auto img = RenderImage(scene->View, s);
    for (float v : img.Transmittance)
    {
      EXPECT_EQ(v, 1.f);
    }
    for (float v : img.Radiance)
    {
      EXPECT_EQ(v, 0.f);
    }
  }
  s.SampleDistance = 0.1;
  vo::Scene empty = scene->View;
  vo::ScalarVolume none;
  empty.Volume = &none;
  EXPECT_NE(vo::Validate(empty, s).find("empty"), std::string::npos);
  vo::ScalarVolume thin = MakeVolume(4, 4, 2, { 1, 1, 1 }, [](double, double, double) { return 1.f; });
  thin = vo::ScalarVolume(4, 4, 1, std::vector<float>(16, 1.f), thin.WorldToIndex());
  vo::Scene flat = scene->View;
  flat.Volume = &thin;
  EXPECT_NE(vo::Validate(flat, s).find("one point thick"), std::string::npos);
}

// NaN voxels: cells touching them are empty, other pixels are untouched, nothing is NaN.
TEST(Compositing, NonFiniteVoxelsStayLocal)
{
  auto clean = RandomScene(9, W, H);
  std::vector<float> values(clean->Volume.Data(), clean->Volume.Data() + 9 * 9 * 9);
  values[4 + 9 * (4 + 9 * 4)] = std::nanf("");
  values[0] = INFINITY;
  OwnedScene dirty(vo::ScalarVolume(9, 9, 9, values, clean->Volume.WorldToIndex()),
    clean->Table, clean->View.Rays);
  EXPECT_EQ(dirty.Volume.NonFiniteCount(), 2);
  const auto s = Settings(vo::OpticalModel::EmissionAbsorption, vo::CompositingOrder::FrontToBack, 0);
  const auto a = RenderImage(clean->View, s);
  const auto b = RenderImage(dirty.View, s);
  // A pixel may change only if its ray meets a cell that has a bad voxel as a corner:
  // index boxes [3, 5]^3 around voxel (4, 4, 4) and [0, 1]^3 at voxel (0, 0, 0).
  const vo::Mat4& w2i = clean->Volume.WorldToIndex();
  int changed = 0, mayChange = 0;
  for (int py = 0; py < H; ++py)
  {
    for (int px = 0; px < W; ++px)
    {
      const vo::Ray r = clean->View.Rays.Generate(px, py);
      const vo::Vec3 o = vo::TransformPoint(w2i, r.Origin), d = vo::TransformVector(w2i, r.Direction);
      double t0 = r.TMin, t1 = r.TMax, u0 = r.TMin, u1 = r.TMax;
      const bool near = vo::ClipToBox(o, d, { 3, 3, 3 }, { 5, 5, 5 }, t0, t1) ||
        vo::ClipToBox(o, d, { 0, 0, 0 }, { 1, 1, 1 }, u0, u1);
      mayChange += near;
      const std::size_t p = static_cast<std::size_t>(py) * W + px;
      bool differs = a.Transmittance[p] != b.Transmittance[p];
      for (int k = 0; k < 4; ++k)
      {
        ASSERT_TRUE(std::isfinite(b.Radiance[4 * p + k]));
        differs = differs || a.Radiance[4 * p + k] != b.Radiance[4 * p + k];
      }
      changed += differs;
      if (!near)
      {
        EXPECT_FALSE(differs) << "pixel " << px << ", " << py << " is far from every bad voxel";
      }
    }
  }
  EXPECT_GT(changed, 0);
  EXPECT_GT(mayChange, 0);
}

// Progress rises to 1 on the calling thread; an abort stops the render and leaves a
// transparent image.
TEST(Compositing, ProgressAndAbort)
{
  auto scene = RandomScene(17, W, H);
  const auto s = Settings(vo::OpticalModel::EmissionAbsorption, vo::CompositingOrder::FrontToBack, 0);
  std::vector<double> progress;
  vo::RenderControl control;
  control.Progress = [&](double f) { progress.push_back(f); };
  vo::Image img;
  const vo::RenderStats full = vo::Render(scene->View, s, img, ThreadedFor(2, 4), control);
  ASSERT_FALSE(progress.empty());
  EXPECT_FALSE(full.Aborted);
  EXPECT_DOUBLE_EQ(progress.back(), 1.0);
  for (std::size_t i = 1; i < progress.size(); ++i)
  {
    EXPECT_GE(progress[i], progress[i - 1]);
  }
  int polls = 0;
  control.Abort = [&]() { return ++polls >= 2; };
  const vo::RenderStats stopped = vo::Render(scene->View, s, img, vo::SerialFor, control);
  EXPECT_TRUE(stopped.Aborted) << "polled between chunks of rows, also with SerialFor";
  polls = 0;
  const vo::RenderStats aborted = vo::Render(scene->View, s, img, ThreadedFor(1, 4), control);
  EXPECT_TRUE(aborted.Aborted);
  EXPECT_LT(aborted.Segments, full.Segments);
  for (float t : img.Transmittance)
  {
    EXPECT_EQ(t, 1.f);
  }
}
