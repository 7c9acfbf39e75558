// Randomised property test: thousands of small random scenes with fixed seeds, drawn to
// hit the corners of the input space (dims 1 and 2, spacings 1e-6..1e6, rotations and
// reflections, NaN/Inf/denormal/1e38 voxels, constant volumes, TFs opaque or transparent
// everywhere, bright transparent TF entries, cameras inside, behind, axis-aligned or
// degenerate, 1x1 and odd image sizes, every model/order/traversal/quadrature/interpolant,
// jitter, SIMD, early termination on and off). Every scene must give:
//   - outputs that are finite, 0 <= T <= 1, radiance >= 0, A = 1 - T;
//   - front-to-back = back-to-front within roundoff (termination off) or within the
//     promised EarlyTerminationError (on);
//   - the same bits on 1 or 3 threads, with SIMD on or off, with empty-space skipping on
//     or off;
//   - for an invalid scene, a Validate message naming the offending parameter and a
//     transparent image.
// Environment: VOLUMEOPTICS_RANDOM_SCENES = number of scenes (default 3000; the sanitizer
// run uses fewer), VOLUMEOPTICS_RANDOM_SEED = run only this scene (prints it).
// A failure prints the scene's seed and parameters; a crash (a signal, or a sanitizer
// report) prints the scene being rendered.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#if defined(__SANITIZE_ADDRESS__)
#define VO_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define VO_TEST_SANITIZED 1
#endif
#endif
#include <csignal>
#include <cstring>
#include <unistd.h>
#if VO_TEST_SANITIZED
#include <sanitizer/common_interface_defs.h>
#endif

using namespace vo_test;

namespace
{

constexpr double Inf = std::numeric_limits<double>::infinity();
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------
// The scene being rendered, for a crash report: a fixed buffer written before each render.
char CurrentScene[4096] = "";

void PrintCurrentScene()
{
  const char head[] = "\nRandomScenes: crashed while rendering this scene:\n";
  (void)!write(2, head, sizeof(head) - 1);
  (void)!write(2, CurrentScene, strnlen(CurrentScene, sizeof(CurrentScene)));
  (void)!write(2, "\n", 1);
}

extern "C" void OnFatalSignal(int sig)
{
  PrintCurrentScene();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

/// Prints the current scene on a crash. Under ASan its death callback does it (ASan
/// handles SIGSEGV itself). UBSan lives in its own runtime with GCC, which ignores that
/// callback: scripts/test-sanitizers.sh sets UBSAN_OPTIONS=abort_on_error=1, and SIGABRT
/// is caught here.
void InstallCrashReport()
{
#if VO_TEST_SANITIZED
  __sanitizer_set_death_callback(PrintCurrentScene);
  for (int sig : { SIGABRT })
#else
  for (int sig : { SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT })
#endif
  {
    std::signal(sig, OnFatalSignal);
  }
}

long EnvLong(const char* name, long fallback)
{
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : fallback;
}

// ---------------------------------------------------------------------------------------
// Random draws.
struct Draw
{
  std::mt19937_64 Rng;
  explicit Draw(std::uint64_t seed)
    : Rng(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull)
  {
  }
  double U(double a = 0, double b = 1) { return std::uniform_real_distribution<double>(a, b)(this->Rng); }
  int I(int a, int b) { return std::uniform_int_distribution<int>(a, b)(this->Rng); } // [a, b]
  bool P(double p) { return this->U() < p; }
  double LogU(double lo, double hi) { return std::exp(this->U(std::log(lo), std::log(hi))); }
  template <class T>
  T Pick(std::initializer_list<T> l) { return l.begin()[this->I(0, static_cast<int>(l.size()) - 1)]; }
  vo::Vec3 UnitVector()
  {
    std::normal_distribution<double> n;
    for (;;)
    {
      const vo::Vec3 v{ n(this->Rng), n(this->Rng), n(this->Rng) };
      const double l = vo::Length(v);
      if (l > 1e-3)
      {
        return (1.0 / l) * v;
      }
    }
  }
};

const char* Name(vo::OpticalModel m)
{
  return m == vo::OpticalModel::EmissionOnly ? "EmissionOnly"
    : m == vo::OpticalModel::AbsorptionOnly  ? "AbsorptionOnly"
                                             : "EmissionAbsorption";
}
const char* Name(vo::CompositingOrder o)
{
  return o == vo::CompositingOrder::FrontToBack ? "FrontToBack" : "BackToFront";
}
const char* Name(vo::Traversal t)
{
  return t == vo::Traversal::Equidistant ? "Equidistant" : t == vo::Traversal::VoxelWalk ? "VoxelWalk" : "CellWalk";
}
const char* Name(vo::Quadrature q)
{
  return q == vo::Quadrature::Riemann ? "Riemann"
    : q == vo::Quadrature::Midpoint   ? "Midpoint"
    : q == vo::Quadrature::Trapezoid  ? "Trapezoid"
                                      : "Analytic";
}

// ---------------------------------------------------------------------------------------
// A random scene and its description.
struct RandomCase
{
  std::uint64_t Seed = 0;
  std::ostringstream Text; // the parameters, for a failure message
  vo::ScalarVolume Volume;
  vo::ClassifiedVolume Classified;
  vo::TransferFunctionTable Table;
  vo::Scene View;
  vo::RenderSettings Settings;
  bool DegenerateCamera = false; // a camera the kernel may refuse (naming the camera)
  std::string ExpectedInvalid;   // if set: Validate must fail, naming this
};

/// World-to-index: index = D^-1 Q^T (x - origin), Q a rotation, a reflection, an axis
/// permutation or the identity, D the spacings.
vo::Mat4 RandomWorldToIndex(Draw& r, std::ostream& text, vo::Vec3& spacing)
{
  const double scale = r.LogU(1e-6, 1e6);
  for (int a = 0; a < 3; ++a)
  {
    spacing[a] = r.P(0.7) ? scale : scale * r.LogU(0.1, 10.0);
  }
  double q[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  const int kind = r.I(0, 3);
  if (kind == 1) // axis permutation with signs
  {
    int perm[3] = { 0, 1, 2 };
    std::shuffle(perm, perm + 3, r.Rng);
    for (int a = 0; a < 3; ++a)
    {
      for (int b = 0; b < 3; ++b)
      {
        q[a][b] = perm[a] == b ? (r.P(0.5) ? 1.0 : -1.0) : 0.0;
      }
    }
  }
  else if (kind >= 2) // a random rotation (unit quaternion), reflected for kind 3
  {
    std::normal_distribution<double> n;
    double w = n(r.Rng), x = n(r.Rng), y = n(r.Rng), z = n(r.Rng);
    const double l = std::sqrt(w * w + x * x + y * y + z * z);
    w /= l, x /= l, y /= l, z /= l;
    const double m[3][3] = { { 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y) },
      { 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x) },
      { 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y) } };
    const int flip = kind == 3 ? r.I(0, 2) : -1;
    for (int a = 0; a < 3; ++a)
    {
      for (int b = 0; b < 3; ++b)
      {
        q[a][b] = m[a][b] * (b == flip ? -1.0 : 1.0);
      }
    }
  }
  vo::Vec3 origin;
  const double offset = r.P(0.2) ? r.LogU(1.0, 1e4) : r.U(0, 2);
  for (int a = 0; a < 3; ++a)
  {
    origin[a] = scale * offset * r.U(-1, 1);
  }
  // W2I = D^-1 Q^T, translation -D^-1 Q^T origin.
  vo::Mat4 w2i;
  for (int a = 0; a < 3; ++a)
  {
    double t = 0;
    for (int b = 0; b < 3; ++b)
    {
      w2i(a, b) = q[b][a] / spacing[a];
      t += w2i(a, b) * origin[b];
    }
    w2i(a, 3) = -t;
  }
  text << " spacing " << spacing.x << " " << spacing.y << " " << spacing.z << " axes "
       << (kind == 0 ? "identity" : kind == 1 ? "permuted" : kind == 2 ? "rotated" : "reflected")
       << " origin " << origin.x << " " << origin.y << " " << origin.z << "\n";
  return w2i;
}

/// Voxel values: smooth, noisy, constant, or with special values sprinkled in.
std::vector<float> RandomScalars(Draw& r, std::size_t n, std::ostream& text)
{
  std::vector<float> v(n);
  // Mostly ordinary data in [0, 1]; a third of the scenes at the extremes of float.
  const int kind = r.I(0, 6);
  const bool extreme = r.P(0.35);
  const double lo = extreme ? r.Pick({ -1.0, -1e38, 1e-39, -1e6 }) : 0.0;
  const double span = extreme ? r.Pick({ 1e-36, 1e-39, 0.0, 1e38, 1e6, 1e-6 }) : 1.0;
  for (std::size_t i = 0; i < n; ++i)
  {
    v[i] = kind == 0 ? static_cast<float>(lo) // constant
                     : static_cast<float>(lo + span * r.U());
  }
  text << " scalars " << (kind == 0 ? "constant " : "uniform ") << lo << " + " << span << " U";
  if (r.P(0.35))
  {
    const int count = r.I(1, 3);
    text << ", special voxels";
    for (int k = 0; k < count; ++k)
    {
      const std::size_t at = static_cast<std::size_t>(r.I(0, static_cast<int>(n) - 1));
      const float special = static_cast<float>(r.Pick(
        { NaN, Inf, -Inf, 1e-39, -1e-39, 1e-36, 1e38, -1e38, 3.4e38, 0.0 }));
      v[at] = special;
      text << " [" << at << "]=" << special;
    }
  }
  text << "\n";
  return v;
}

/// Opacity-weighted RGBA voxels for a classified scene.
std::vector<float> RandomClassified(Draw& r, std::size_t n, std::ostream& text, bool& hasInf)
{
  std::vector<float> v(4 * n);
  const double alphaKind = r.I(0, 3); // 0: transparent, 1: opaque, else random
  const double colourScale = r.Pick({ 1.0, 50.0, 1e30, 3.0e38 });
  for (std::size_t i = 0; i < n; ++i)
  {
    const double a = alphaKind == 0 ? 0.0 : alphaKind == 1 ? 1.0 : (r.P(0.2) ? r.Pick({ 0.0, 1.0 }) : r.U());
    for (int c = 0; c < 3; ++c)
    {
      v[4 * i + c] = static_cast<float>(a * colourScale * r.U());
    }
    v[4 * i + 3] = static_cast<float>(a);
  }
  text << " classified alpha " << (alphaKind == 0 ? "0" : alphaKind == 1 ? "1" : "random")
       << " colour scale " << colourScale;
  hasInf = false;
  if (r.P(0.3))
  {
    const std::size_t at = static_cast<std::size_t>(r.I(0, static_cast<int>(n) - 1));
    const int c = r.I(0, 3);
    const float special = static_cast<float>(r.Pick({ NaN, Inf, -Inf, 1e-39 }));
    v[4 * at + c] = special;
    hasInf = std::isinf(special);
    text << ", voxel " << at << " component " << c << " = " << special;
  }
  text << "\n";
  return v;
}

/// A TF table with random nodes, transparent or opaque everywhere, or with bright
/// transparent entries next to absorbing ones.
vo::TransferFunctionTable RandomTable(Draw& r, double dataLo, double dataHi, double spacing, std::ostream& text)
{
  const int n = r.Pick({ 1, 2, 3, 5, 16, 64 });
  const int kind = r.Pick({ 0, 1, 2, 2, 3, 3, 3, 4, 4 });
  const double colourScale = r.Pick({ 1.0, 50.0, 50.0, 1e30 });
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = kind == 0 ? 0.0
      : kind == 1        ? 1.0
      : kind == 2        ? (r.P(0.15) ? r.Pick({ 0.999, 1.0 }) : 0.3 * r.U())
      : kind == 3        ? (i % 2 ? 0.0 : r.P(0.5) ? 1.0 - r.LogU(1e-6, 1e-2) : r.U()) // transparent between absorbing
                         : r.U();
    for (int c = 0; c < 3; ++c)
    {
      // The bright colours sit on transparent entries (the issue-8 termination case).
      rgb[3 * i + c] = (kind == 3 && i % 2 ? colourScale : 1.0) * r.U();
    }
  }
  double lo = dataLo, hi = dataHi;
  const int rangeKind = r.Pick({ 0, 0, 0, 0, 1, 1, 1, 2 });
  if (rangeKind == 1)
  {
    lo = r.U(-2, 0.5), hi = lo + r.LogU(1e-3, 4);
  }
  else if (rangeKind == 2)
  {
    hi = lo; // a zero-width table
  }
  const double unit = r.P(0.1) ? 1e-9 : spacing * r.LogU(0.1, 10.0);
  text << " TF " << n << " entries, "
       << (kind == 0 ? "alpha 0" : kind == 1 ? "alpha 1" : kind == 2 ? "spiky" : kind == 3 ? "bright transparent" : "random")
       << " colour scale " << (kind == 3 ? colourScale : 1.0) << " over [" << lo << ", " << hi
       << "] unit " << unit << "\n";
  return vo::TransferFunctionTable(lo, hi, alpha, rgb, unit);
}

/// A camera looking at (or away from, or from inside) the volume's world box.
vo::PixelRays RandomCamera(Draw& r, const vo::Mat4& w2i, const int dims[3], int w, int h,
  std::ostream& text, bool& degenerate)
{
  vo::Mat4 i2w;
  vo::Invert(w2i, i2w);
  const vo::Vec3 centre = vo::TransformPoint(i2w, { 0.5 * (dims[0] - 1), 0.5 * (dims[1] - 1), 0.5 * (dims[2] - 1) });
  const vo::Vec3 corner = vo::TransformPoint(i2w, { 0, 0, 0 });
  const vo::Vec3 far = vo::TransformPoint(i2w, { dims[0] - 1.0, dims[1] - 1.0, dims[2] - 1.0 });
  double size = vo::Length(far - corner);
  if (!(size > 0))
  {
    size = vo::Length(vo::TransformVector(i2w, { 1, 1, 1 }));
  }
  degenerate = false;
  // 0 outside (most), 1 inside, 2 behind, 3 axis-aligned, 4 and 5 degenerate, 6 raw.
  const int kind = r.Pick({ 0, 0, 0, 0, 0, 1, 1, 2, 3, 3, 4, 5, 6 });
  if (kind == 6) // a raw clip-to-world matrix: random, or singular
  {
    vo::Mat4 c2w;
    const bool singular = r.P(0.3);
    for (int a = 0; a < 4; ++a)
    {
      for (int b = 0; b < 4; ++b)
      {
        c2w(a, b) = a < 3 ? size * r.U(-1, 1) : (b == 3 ? 1.0 : 0.0);
      }
      if (a < 3)
      {
        c2w(a, 3) = centre[a] + size * r.U(-1, 1);
      }
    }
    if (r.P(0.3)) // perspective: w depends on z
    {
      c2w(3, 2) = r.U(-1, 1);
      c2w(3, 3) = r.U(0.5, 2);
    }
    if (singular)
    {
      for (int b = 0; b < 4; ++b)
      {
        c2w(2, b) = c2w(0, b); // rank deficient
      }
      degenerate = true;
    }
    const vo::Vec3 eye = centre + (2 * size) * r.UnitVector();
    text << " camera raw clip-to-world" << (singular ? " (singular)" : "") << "\n";
    return vo::PixelRays(c2w, eye, w, h);
  }
  vo::Vec3 dir = r.UnitVector(); // from the focal point towards the eye
  double distance = size * r.U(0.8, 5.0);
  vo::Vec3 eye, focal = centre;
  const char* what = "outside";
  if (kind == 1)
  {
    what = "inside";
    eye = centre + (0.3 * size * r.U()) * r.UnitVector();
    focal = eye + size * r.UnitVector();
  }
  else if (kind == 2)
  {
    what = "behind (looking away)";
    eye = centre + distance * dir;
    focal = eye + size * dir;
  }
  else if (kind == 3)
  {
    what = "axis-aligned";
    const int axis = r.I(0, 2);
    vo::Vec3 e;
    e[axis] = r.P(0.5) ? 1.0 : -1.0;
    const vo::Vec3 along = vo::TransformVector(i2w, e); // an index axis in the world
    dir = (1.0 / vo::Length(along)) * along;
    eye = centre + distance * dir;
  }
  else if (kind == 4)
  {
    what = "degenerate (view-up along the view direction)";
    eye = centre + distance * dir;
    degenerate = true;
  }
  else if (kind == 5)
  {
    what = "degenerate (eye at the focal point)";
    eye = centre;
    focal = centre;
    degenerate = true;
  }
  else
  {
    eye = centre + distance * dir;
    focal = centre + (0.3 * size * r.U()) * r.UnitVector();
  }
  const vo::Vec3 up = kind == 4 ? dir : r.UnitVector();
  const bool parallel = r.P(0.3);
  const double toFocal = vo::Length(focal - eye);
  // Mostly a view that the volume fills (half height about the box's half diagonal).
  const double fill = r.U(0.3, 1.2) * std::min(1.0, static_cast<double>(h) / w);
  const double angle = kind == 1 || kind == 5 ? r.U(20, 120)
                                              : std::min(2 * std::atan(fill * 0.5 * size / std::max(toFocal, 1e-300)) * 57.29577951308232, 170.0);
  const double parallelScale = fill * 0.5 * size;
  const double nearDist = kind == 1 ? size * 1e-4 : std::max(toFocal - size, size * 1e-3);
  const double farDist = toFocal + 2 * size;
  text << " camera " << what << (parallel ? " parallel scale " : " perspective angle ")
       << (parallel ? parallelScale : angle) << " eye " << eye.x << " " << eye.y << " " << eye.z
       << " focal " << focal.x << " " << focal.y << " " << focal.z << " up " << up.x << " "
       << up.y << " " << up.z << " near " << nearDist << " far " << farDist << "\n";
  return vo::PixelRays::LookAt(eye, focal, up, angle, parallel, parallelScale, nearDist, farDist, w, h);
}

void MakeCase(std::uint64_t seed, RandomCase& c)
{
  Draw r(seed);
  c.Seed = seed;
  c.Text.precision(17);
  c.Text << "seed " << seed << " (reproduce: VOLUMEOPTICS_RANDOM_SEED=" << seed << ")\n";
  int dims[3];
  for (int a = 0; a < 3; ++a)
  {
    dims[a] = r.P(0.03) ? 1 : r.Pick({ 2, 2, 3, 4, 5, 7 });
  }
  c.Text << " dims " << dims[0] << " x " << dims[1] << " x " << dims[2];
  vo::Vec3 spacing;
  const vo::Mat4 w2i = RandomWorldToIndex(r, c.Text, spacing);
  const std::size_t points = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  const double minSpacing = std::min({ spacing.x, spacing.y, spacing.z });
  const bool classified = r.P(0.2);
  if (classified)
  {
    bool hasInf = false;
    c.Classified = vo::ClassifiedVolume(dims[0], dims[1], dims[2], RandomClassified(r, points, c.Text, hasInf), w2i);
    c.View.Classified = &c.Classified;
    c.View.ClassifiedUnitDistance = r.P(0.1) ? 1e-9 : minSpacing * r.LogU(0.1, 10.0);
    c.View.ClassifiedMaxColour = vo::MaxUnweightedColour(c.Classified);
    c.Text << " classified unit " << c.View.ClassifiedUnitDistance << " max colour "
           << c.View.ClassifiedMaxColour << "\n";
  }
  else
  {
    c.Volume = vo::ScalarVolume(dims[0], dims[1], dims[2], RandomScalars(r, points, c.Text), w2i);
    c.Table = RandomTable(r, c.Volume.RangeMin(), c.Volume.RangeMax(), minSpacing, c.Text);
    c.View.Volume = &c.Volume;
    c.View.TransferFunction = &c.Table;
  }
  const auto size = r.Pick<std::pair<int, int>>({ { 1, 1 }, { 1, 7 }, { 13, 3 }, { 7, 1 }, { 4, 5 } });
  c.Text << " image " << size.first << " x " << size.second << "\n";
  c.View.Rays = RandomCamera(r, w2i, dims, size.first, size.second, c.Text, c.DegenerateCamera);

  vo::RenderSettings& s = c.Settings;
  s.Model = r.Pick({ vo::OpticalModel::EmissionOnly, vo::OpticalModel::AbsorptionOnly, vo::OpticalModel::EmissionAbsorption });
  s.Order = r.Pick({ vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront });
  s.Interp = r.Pick({ vo::Interpolation::Nearest, vo::Interpolation::Trilinear });
  s.Walk = r.Pick({ vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk });
  s.Rule = r.Pick({ vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid, vo::Quadrature::Analytic });
  // Up to a few hundred samples across the volume's diagonal.
  s.SampleDistance = vo::Length({ spacing.x * dims[0], spacing.y * dims[1], spacing.z * dims[2] }) / r.U(1, 300);
  s.Jitter = r.P(0.3);
  s.JitterSeed = static_cast<std::uint32_t>(r.I(0, 1000));
  s.EarlyTerminationError = r.Pick({ 0.0, 1e-3 });
  s.BackgroundRadianceBound = r.Pick({ 1.0, 0.0, 10.0 });
  s.Simd = r.P(0.5);
  c.Text << " settings " << Name(s.Model) << " " << Name(s.Order) << " "
         << (s.Interp == vo::Interpolation::Nearest ? "Nearest" : "Trilinear") << " " << Name(s.Walk)
         << " " << Name(s.Rule) << " SampleDistance " << s.SampleDistance << " Jitter " << s.Jitter
         << " seed " << s.JitterSeed << " EarlyTerminationError " << s.EarlyTerminationError
         << " BackgroundRadianceBound " << s.BackgroundRadianceBound << " Simd " << s.Simd << "\n";
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 2 && c.ExpectedInvalid.empty())
    {
      c.ExpectedInvalid = "axis " + std::to_string(a);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Property bookkeeping: failures are collected per property, each with the first few
// scenes that break it, so that one run shows which properties hold.
class Failures
{
public:
  void Add(const std::string& property, const RandomCase& c, const std::string& detail)
  {
    auto& f = this->ByProperty[property];
    if (f.Count++ < 3)
    {
      f.Examples += "  " + detail + "\n" + c.Text.str() + "\n";
    }
  }
  void Report() const
  {
    for (const auto& p : this->ByProperty)
    {
      ADD_FAILURE() << "property \"" << p.first << "\" failed in " << p.second.Count
                    << " scenes; the first ones:\n" << p.second.Examples;
    }
  }

private:
  struct Entry
  {
    long Count = 0;
    std::string Examples;
  };
  std::map<std::string, Entry> ByProperty;
};

vo::Image Render(RandomCase& c, const vo::RenderSettings& s, vo::RenderStats* stats = nullptr,
  const vo::ParallelFor& pf = vo::SerialFor)
{
  std::snprintf(CurrentScene, sizeof(CurrentScene), "%s  (rendering: order %s, Simd %d)\n",
    c.Text.str().c_str(), Name(s.Order), static_cast<int>(s.Simd));
  return RenderImage(c.View, s, pf, stats);
}

std::string PixelText(const vo::Image& img, int p)
{
  std::ostringstream o;
  o.precision(9);
  o << "pixel (" << p % std::max(img.Width, 1) << ", " << p / std::max(img.Width, 1) << ") RGBA "
    << img.Radiance[4 * p] << " " << img.Radiance[4 * p + 1] << " " << img.Radiance[4 * p + 2]
    << " " << img.Radiance[4 * p + 3] << " T " << img.Transmittance[p];
  return o.str();
}

/// Whether the image is the transparent one Render promises for an invalid scene.
bool Transparent(const vo::Image& img)
{
  return std::all_of(img.Radiance.begin(), img.Radiance.end(), [](float v) { return v == 0.f; }) &&
    std::all_of(img.Transmittance.begin(), img.Transmittance.end(), [](float v) { return v == 1.f; });
}

/// How much of the scenes' images the volumes cover: shows that the properties are not
/// checked on empty images only.
struct Coverage
{
  long Pixels = 0, Touched = 0, NearlyOpaque = 0;
  std::int64_t Segments = 0;
};

/// Checks one valid scene against every property.
void CheckScene(RandomCase& c, Failures& fail, Coverage& cover)
{
  const vo::RenderSettings& s = c.Settings;
  vo::RenderStats stats;
  const vo::Image img = Render(c, s, &stats);
  const int pixels = c.View.Rays.Width() * c.View.Rays.Height();
  if (img.Width != c.View.Rays.Width() || img.Height != c.View.Rays.Height())
  {
    fail.Add("image has the ray grid's size", c, "got " + std::to_string(img.Width) + " x " + std::to_string(img.Height));
    return;
  }

  // Outputs finite and in range; A = 1 - T. A and T are roundings to float of double
  // quantities that sum to 1 up to the accumulation's roundoff (at most 2 roundings per
  // segment, N segments): |A - (1 - T)| <= eps_f (A + T) + 4 N eps_d (+ the float
  // subnormal spacing 2^-149 per rounding).
  const double n = static_cast<double>(std::max<std::int64_t>(stats.Segments, 1));
  cover.Segments += stats.Segments;
  cover.Pixels += pixels;
  bool finite = true;
  for (int p = 0; p < pixels; ++p)
  {
    const float* rgba = &img.Radiance[4 * p];
    const float t = img.Transmittance[p];
    bool ok = std::isfinite(t);
    for (int k = 0; k < 4; ++k)
    {
      ok = ok && std::isfinite(rgba[k]);
    }
    if (!ok)
    {
      fail.Add("every output finite", c, PixelText(img, p));
      finite = false;
      continue;
    }
    cover.Touched += t < 1.f || rgba[0] > 0.f || rgba[1] > 0.f || rgba[2] > 0.f;
    cover.NearlyOpaque += t < 1e-3f;
    if (!(t >= 0.f && t <= 1.f))
    {
      fail.Add("0 <= T <= 1", c, PixelText(img, p));
    }
    if (!(rgba[0] >= 0.f && rgba[1] >= 0.f && rgba[2] >= 0.f && rgba[3] >= 0.f))
    {
      fail.Add("radiance >= 0", c, PixelText(img, p));
    }
    const double tolA = FloatEps * (rgba[3] + t) + 4 * n * DoubleEps + 3e-45;
    if (!(std::abs(rgba[3] - (1.0 - t)) <= tolA))
    {
      fail.Add("A == 1 - T", c, PixelText(img, p) + " tolerance " + std::to_string(tolA));
    }
  }

  // Front-to-back against back-to-front. Both composite the same float segment optics in
  // double: each output is a sum of N non-negative products of at most N + 1 factors, so
  // the two orders differ by at most 2 (N + 1) eps_d relative (taken as 4 N eps_d), plus
  // one float rounding of each (eps_f relative) and the subnormal spacing. Early
  // termination (front-to-back only) may add EarlyTerminationError to every channel and
  // to the pixel over a background up to BackgroundRadianceBound.
  vo::RenderSettings other = s;
  other.Order = s.Order == vo::CompositingOrder::FrontToBack ? vo::CompositingOrder::BackToFront
                                                             : vo::CompositingOrder::FrontToBack;
  vo::RenderStats otherStats;
  const vo::Image swapped = Render(c, other, &otherStats);
  if (finite)
  {
    const double n2 = static_cast<double>(std::max<std::int64_t>(std::max(stats.Segments, otherStats.Segments), 1));
    for (int p = 0; p < pixels; ++p)
    {
      const double bg = s.BackgroundRadianceBound;
      // Channels R, G, B, A, T, then R, G, B composited over the brightest background.
      auto channel = [&](const vo::Image& im, int k) {
        const float* rgba = &im.Radiance[4 * p];
        return k < 4 ? static_cast<double>(rgba[k])
          : k == 4   ? static_cast<double>(im.Transmittance[p])
                     : rgba[k - 5] + static_cast<double>(im.Transmittance[p]) * bg;
      };
      for (int k = 0; k < 8; ++k)
      {
        const double x = channel(img, k), y = channel(swapped, k);
        if (!std::isfinite(x) || !std::isfinite(y))
        {
          continue; // reported above (or below for the swapped image)
        }
        // Over the background, R + T B carries the roundings of R and T, each at most
        // eps_f relative: at most eps_f (R + T B) together.
        const double roundoff = FloatEps * (std::abs(x) + std::abs(y)) +
          4 * n2 * DoubleEps * std::max(std::abs(x), std::abs(y)) + 3e-45;
        const double tol = roundoff + s.EarlyTerminationError;
        if (!(std::abs(x - y) <= tol))
        {
          static const char* names[8] = { "R", "G", "B", "A", "T", "R over background",
            "G over background", "B over background" };
          std::ostringstream d;
          d.precision(9);
          d << names[k] << ": " << Name(s.Order) << " " << x << " vs " << Name(other.Order) << " " << y
            << ", difference " << std::abs(x - y) << " > tolerance " << tol << "; "
            << PixelText(img, p);
          fail.Add(s.EarlyTerminationError > 0 ? "F2B == B2F within EarlyTerminationError"
                                               : "F2B == B2F to roundoff (termination off)",
            c, d.str());
          break;
        }
      }
    }
  }

  // Bit identity: threads (rows dealt out one at a time to 3 threads), SIMD, skipping.
  if (!SameBits(img, Render(c, s, nullptr, ThreadedFor(3, 1))))
  {
    fail.Add("1 thread == 3 threads, bit for bit", c, "");
  }
  if (vo::SimdAvailable())
  {
    vo::RenderSettings t = s;
    t.Simd = !s.Simd;
    if (!SameBits(img, Render(c, t)))
    {
      fail.Add("SIMD on == off, bit for bit", c, "");
    }
  }
  vo::RenderSettings noSkip = s;
  noSkip.SkipEmptySpace = false;
  if (!SameBits(img, Render(c, noSkip)))
  {
    fail.Add("empty-space skipping on == off, bit for bit", c, "");
  }
}

/// Checks that Validate names `expected` and that Render gives a transparent image.
void CheckInvalid(RandomCase& c, const std::string& expected, Failures& fail)
{
  const std::string why = vo::Validate(c.View, c.Settings);
  if (why.find(expected) == std::string::npos)
  {
    fail.Add("Validate names the offending parameter", c,
      "expected a message naming \"" + expected + "\", got \"" + why + "\"");
  }
  const vo::Image img = Render(c, c.Settings);
  const int pixels = std::max(c.View.Rays.Width(), 0) * std::max(c.View.Rays.Height(), 0);
  if (static_cast<int>(img.Transmittance.size()) != pixels || !Transparent(img))
  {
    fail.Add("an invalid scene renders transparent", c, "Validate said \"" + why + "\"");
  }
}

template <class F>
void ForEachSeed(std::uint64_t base, F&& f)
{
  InstallCrashReport();
  const long only = EnvLong("VOLUMEOPTICS_RANDOM_SEED", -1);
  if (only >= 0)
  {
    f(static_cast<std::uint64_t>(only), true);
    return;
  }
  const long count = EnvLong("VOLUMEOPTICS_RANDOM_SCENES", 3000);
  for (long i = 0; i < count; ++i)
  {
    f(base + static_cast<std::uint64_t>(i), false);
  }
}

} // namespace

TEST(RandomScenes, PropertiesHold)
{
  Failures fail;
  Coverage cover;
  long valid = 0;
  ForEachSeed(0, [&](std::uint64_t seed, bool verbose) {
    RandomCase c;
    MakeCase(seed, c);
    if (verbose)
    {
      std::printf("%s", c.Text.str().c_str());
    }
    if (!c.ExpectedInvalid.empty())
    {
      CheckInvalid(c, c.ExpectedInvalid, fail);
      return;
    }
    const std::string why = vo::Validate(c.View, c.Settings);
    if (!why.empty())
    {
      // Only a degenerate camera may be refused, and then with a message naming it.
      const bool namesCamera = why.find("camera") != std::string::npos ||
        why.find("view") != std::string::npos || why.find("matrix") != std::string::npos;
      if (!c.DegenerateCamera || !namesCamera)
      {
        fail.Add("a valid scene passes Validate", c, "Validate said \"" + why + "\"");
      }
      return;
    }
    ++valid;
    const Coverage before = cover;
    CheckScene(c, fail, cover);
    if (verbose)
    {
      std::printf("RandomScenes: %ld of %ld pixels met the medium, %lld segments\n",
        cover.Touched - before.Touched, cover.Pixels - before.Pixels,
        static_cast<long long>(cover.Segments - before.Segments));
    }
  });
  fail.Report();
  std::printf("RandomScenes: %ld valid scenes checked, %ld pixels, %ld met the medium, %ld nearly "
              "opaque (T < 1e-3), %lld segments\n",
    valid, cover.Pixels, cover.Touched, cover.NearlyOpaque, static_cast<long long>(cover.Segments));
}

// Each invalid parameter, put into an otherwise valid random scene: Validate must say
// which one, and the image is the transparent one.
TEST(RandomScenes, InvalidScenesNameTheirParameter)
{
  Failures fail;
  ForEachSeed(1000000, [&](std::uint64_t seed, bool verbose) {
    RandomCase c;
    MakeCase(seed, c);
    if (!c.ExpectedInvalid.empty())
    {
      return; // already invalid
    }
    Draw r(seed ^ 0x5bd1e995u);
    const int kind = r.I(0, 3);
    std::string expected;
    if (kind == 0)
    {
      c.Settings.Walk = vo::Traversal::Equidistant;
      c.Settings.SampleDistance = r.Pick({ 0.0, -1.0, NaN, Inf, -Inf });
      c.Text << " invalid: SampleDistance " << c.Settings.SampleDistance << "\n";
      expected = "sample distance";
    }
    else if (kind == 1)
    {
      c.Volume = vo::ScalarVolume();
      c.Classified = vo::ClassifiedVolume();
      c.Text << " invalid: empty volume\n";
      expected = "volume is empty";
    }
    else if (kind == 2)
    {
      const auto wh = r.Pick<std::pair<int, int>>({ { 0, 0 }, { 5, 0 }, { 0, 3 }, { -1, 4 } });
      c.View.Rays = vo::PixelRays::LookAt({ 0, 0, 5 }, { 0, 0, 0 }, { 0, 1, 0 }, 30, false, 1, 1, 10, wh.first, wh.second);
      c.Text << " invalid: image " << wh.first << " x " << wh.second << "\n";
      expected = "image size";
    }
    else if (kind == 3 && c.View.Classified)
    {
      c.View.ClassifiedUnitDistance = r.Pick({ 0.0, -1.0, NaN, Inf });
      c.Text << " invalid: classified unit distance " << c.View.ClassifiedUnitDistance << "\n";
      expected = "unit distance";
    }
    else
    {
      c.Table = vo::TransferFunctionTable();
      c.Text << " invalid: empty TF table\n";
      expected = "transfer function";
    }
    if (verbose)
    {
      std::printf("%s", c.Text.str().c_str());
    }
    CheckInvalid(c, expected, fail);
  });
  fail.Report();
}
