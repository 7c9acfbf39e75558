// Clipping planes and cropping regions: rays see only the visible parts of the volume,
// cut exactly at the planes, with the partial pieces there opacity-corrected.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vo_test;

namespace
{
const vo::Vec3 Size{ 1.0, 0.8, 1.2 };
constexpr int Dims[3] = { 5, 4, 7 };
constexpr double Alpha = 0.6, Unit = 0.4, Colour = 0.7, Step = 0.043;

/// A constant medium filling the box [0, Size], seen obliquely in perspective so that rays
/// cross planes of every axis at varied angles.
std::unique_ptr<OwnedScene> ConstantScene(int w, int h)
{
  auto rays = vo::PixelRays::LookAt({ -0.6, -0.9, 2.4 }, { 0.5, 0.4, 0.6 }, { 0, 0, 1 }, 40.0,
    false, 1.0, 0.5, 6.0, w, h);
  return std::make_unique<OwnedScene>(
    MakeVolume(Dims[0], Dims[1], Dims[2], Size, [](double, double, double) { return 0.5f; }),
    ConstantTable(Alpha, { Colour, Colour, Colour }, Unit), rays);
}

double Sigma() { return -std::log1p(-Alpha) / Unit; }

/// Index coordinate -> world along axis a (the test volume is only scaled).
double ToWorld(int a, double index) { return index * Size[a] / (Dims[a] - 1); }

/// Length of the part of ray r inside the world box [lo, hi], within [t0, t1].
double LengthInBox(const vo::Ray& r, vo::Vec3 lo, vo::Vec3 hi, double t0, double t1)
{
  return vo::ClipToBox(r.Origin, r.Direction, lo, hi, t0, t1) ? t1 - t0 : 0.0;
}

/// The visible length of pixel ray r, computed region by region: the range kept by every
/// plane (closed form per plane), intersected with each visible cropping region's box.
double VisibleLength(const vo::Ray& r, const vo::Clipping& clip)
{
  double t0 = r.TMin, t1 = r.TMax;
  for (const vo::ClipPlane& p : clip.Planes)
  {
    const double nd = vo::Dot(p.Normal, r.Direction);
    const double t = vo::Dot(p.Normal, p.Origin - r.Origin) / nd; // where the ray meets it
    (nd > 0 ? t0 : t1) = nd > 0 ? std::max(t0, t) : std::min(t1, t);
  }
  if (!(t1 > t0))
  {
    return 0;
  }
  if (!clip.Cropping.Enabled)
  {
    return LengthInBox(r, { 0, 0, 0 }, Size, t0, t1);
  }
  double total = 0;
  for (int region = 0; region < 27; ++region)
  {
    if (!(clip.Cropping.Flags >> region & 1))
    {
      continue;
    }
    vo::Vec3 lo, hi;
    for (int a = 0, code = region; a < 3; ++a, code /= 3)
    {
      const double bounds[4] = { 0, clip.Cropping.Planes[2 * a], clip.Cropping.Planes[2 * a + 1],
        Dims[a] - 1.0 };
      lo[a] = ToWorld(a, bounds[code % 3]);
      hi[a] = ToWorld(a, bounds[code % 3 + 1]);
    }
    total += LengthInBox(r, lo, hi, t0, t1);
  }
  return total;
}

/// Every model setting that changes how pieces are cut or integrated.
template <class F>
void ForEachSetting(F&& check)
{
  for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
  {
    for (auto walk : { vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk })
    {
      for (auto rule : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid,
             vo::Quadrature::Analytic })
      {
        vo::RenderSettings s;
        s.Order = order;
        s.Walk = walk;
        s.Rule = rule;
        s.SampleDistance = Step;
        s.EarlyTerminationError = 0;
        check(s);
      }
    }
  }
}

/// The image of the clipped constant medium against T = exp(-sigma L_visible) and
/// L = c (1 - T) per pixel. Tolerance as in ClosedForms.BeerLambert: sigma is stored in
/// float (relative FloatEps, i.e. sigma L FloatEps in T), each output is rounded to float,
/// and at most n pieces are composited in double; radiance is rounded once more per piece.
void ExpectClosedForm(const vo::Clipping& clip, const char* what)
{
  constexpr int W = 24, H = 20;
  auto scene = ConstantScene(W, H);
  scene->View.Clip = clip;
  const double diagonal = vo::Length(Size);
  const double pieces = diagonal / Step + 3 * (Dims[0] + Dims[1] + Dims[2]) + 16;
  const double tol = (Sigma() * diagonal + 2) * FloatEps + pieces * DoubleEps;
  int visible = 0, hidden = 0;
  ForEachSetting([&](const vo::RenderSettings& s) {
    const vo::Image img = RenderImage(scene->View, s);
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        const std::size_t p = static_cast<std::size_t>(py) * W + px;
        const double length = VisibleLength(scene->View.Rays.Generate(px, py), clip);
        const double t = std::exp(-Sigma() * length);
        (length > 0 ? visible : hidden)++;
        ASSERT_NEAR(img.Transmittance[p], t, tol)
          << what << ": pixel " << px << ", " << py << ", order " << int(s.Order) << ", walk "
          << int(s.Walk) << ", rule " << int(s.Rule) << ", visible length " << length;
        ASSERT_NEAR(img.Radiance[4 * p], Colour * (1 - t), 2 * tol) << what;
        ASSERT_NEAR(img.Radiance[4 * p + 3], 1 - t, 2 * tol) << what;
      }
    }
  });
  EXPECT_GT(visible, 0) << what;
  EXPECT_GT(hidden, 0) << what;
}

vo::CroppingRegions Crop(int flags)
{
  vo::CroppingRegions c;
  c.Enabled = true;
  // Off the grid points and off every pixel's symmetry: rays cross them at odd places.
  const double planes[6] = { 1.3, 2.9, 0.7, 2.2, 1.9, 4.4 };
  std::copy(planes, planes + 6, c.Planes);
  c.Flags = flags;
  return c;
}
}

TEST(Clipping, OnePlaneGivesTheClosedFormOverTheRemainingLength)
{
  vo::Clipping clip;
  clip.Planes.push_back({ { 0.5, 0.4, 0.55 }, { 0.3, -0.5, 1.0 } }); // keeps the upper part
  ExpectClosedForm(clip, "one plane");
  clip.Planes[0].Normal = -1.0 * clip.Planes[0].Normal; // the other side
  ExpectClosedForm(clip, "the other side");
}

TEST(Clipping, TwoPlanesKeepTheirIntersection)
{
  vo::Clipping clip;
  clip.Planes.push_back({ { 0.45, 0.4, 0.6 }, { 1.0, 0.2, 0.1 } });
  clip.Planes.push_back({ { 0.5, 0.5, 0.5 }, { 0.0, 1.0, -0.4 } });
  ExpectClosedForm(clip, "two planes");
}

// VTK's presets (vtkVolumeMapper.h) and their inverses, and irregular flag sets.
TEST(Clipping, CroppingRegionsAgainstARegionByRegionComputation)
{
  const int subVolume = 0x0002000, fence = 0x2ebfeba, cross = 0x0417410; // VTK_CROP_*
  const int all = (1 << 27) - 1;
  for (int flags : { subVolume, fence, cross, all & ~subVolume, all & ~fence, all & ~cross,
         0x1234567, 0x5a5a5a5 & all })
  {
    vo::Clipping clip;
    clip.Cropping = Crop(flags);
    ExpectClosedForm(clip, ("cropping flags " + std::to_string(flags)).c_str());
  }
}

TEST(Clipping, PlanesAndCroppingTogether)
{
  vo::Clipping clip;
  clip.Cropping = Crop(0x2ebfeba); // VTK_CROP_FENCE
  clip.Planes.push_back({ { 0.5, 0.4, 0.55 }, { 0.3, -0.5, 1.0 } });
  ExpectClosedForm(clip, "planes and cropping");
}

// A plane that keeps the whole box and cropping with every region visible change no bit.
TEST(Clipping, NothingClippedChangesNoBit)
{
  auto scene = RandomScene(11, 23, 19);
  vo::Clipping keepAll;
  keepAll.Planes.push_back({ { 0, 0, -100 }, { 0.1, 0.2, 1.0 } });
  keepAll.Cropping = Crop((1 << 27) - 1);
  for (auto walk : { vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk })
  {
    for (auto order : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
    {
      vo::RenderSettings s;
      s.Walk = walk;
      s.Order = order;
      s.SampleDistance = 0.017;
      s.Jitter = true;
      scene->View.Clip = {};
      const vo::Image plain = RenderImage(scene->View, s);
      scene->View.Clip = keepAll;
      EXPECT_TRUE(SameBits(plain, RenderImage(scene->View, s)));
    }
  }
}

TEST(Clipping, BadPlanesAndCroppingAreRejected)
{
  auto scene = ConstantScene(4, 3);
  vo::RenderSettings s;
  scene->View.Clip.Planes.push_back({ { 0, 0, 0 }, { 0, 0, 0 } });
  EXPECT_NE(vo::Validate(scene->View, s).find("clipping plane"), std::string::npos);
  scene->View.Clip.Planes.clear();
  scene->View.Clip.Cropping = Crop(1);
  scene->View.Clip.Cropping.Planes[3] = 0.1; // y1 < y0
  EXPECT_NE(vo::Validate(scene->View, s).find("cropping planes of axis 1"), std::string::npos);
  const vo::Image img = RenderImage(scene->View, s);
  for (float t : img.Transmittance)
  {
    EXPECT_EQ(t, 1.f);
  }
}
