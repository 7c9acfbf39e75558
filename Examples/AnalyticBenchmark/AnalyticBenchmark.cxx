// The analytic (pre-integrated) quadrature against the midpoint rule: time per frame and
// error against an independent fine-step reference, on the CT head with several transfer
// functions and on the adversarial case of issue 11 (a random 8-bit 32^3 volume, a random
// 4096-entry table, unit distance 1e-6). Kernel only (no VTK): it compiles against any
// version of the kernel, so that the rule before a change can be measured by the same
// program (docs/analytic.md).
//
//   volumeoptics-analytic-benchmark --data DIR [--size N] [--repeat R] [--reference-step H]
//                                   [--skip-reference] [--adversarial-size N] [--tf NAME-PART]
//
// Times are the CPU time of the rendering thread (medians), so that other jobs on the
// machine change them less than wall time.
#include "vo/Render.h"
#include "vo/TransferFunction.h"
#include "vo/Volume.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <time.h>

namespace
{
/// CPU time of the calling thread (every timed render runs on it): on a machine shared
/// with other jobs, wall time also counts the time slices the others get.
/// (Wall time where the platform has no thread clock.)
double NowMs()
{
#if defined(CLOCK_THREAD_CPUTIME_ID)
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
#else
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double, std::milli>(clock::now().time_since_epoch()).count();
#endif
}

double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// A ParallelFor on `threads` threads, rows dealt out in blocks of 2.
vo::ParallelFor Threaded(int threads)
{
  return [threads](std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body) {
    std::atomic<std::int64_t> next{ 0 };
    auto work = [&] {
      for (std::int64_t b; (b = next.fetch_add(2)) < n;)
      {
        body(b, std::min(b + 2, n));
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
    {
      pool.emplace_back(work);
    }
    work();
    for (auto& t : pool)
    {
      t.join();
    }
  };
}

/// A piecewise-linear function given by (x, value) nodes, clamped beyond its ends.
struct Nodes
{
  std::vector<double> X;
  std::vector<std::vector<double>> Values; // per node: 1 (opacity) or 3 (colour) values

  std::vector<double> At(double x) const
  {
    if (x <= this->X.front())
    {
      return this->Values.front();
    }
    if (x >= this->X.back())
    {
      return this->Values.back();
    }
    const std::size_t i = std::upper_bound(this->X.begin(), this->X.end(), x) - this->X.begin() - 1;
    const double w = (x - this->X[i]) / (this->X[i + 1] - this->X[i]);
    std::vector<double> r(this->Values[i].size());
    for (std::size_t k = 0; k < r.size(); ++k)
    {
      r[k] = this->Values[i][k] + w * (this->Values[i + 1][k] - this->Values[i][k]);
    }
    return r;
  }
};

struct NamedTf
{
  std::string Name;
  Nodes Opacity, Colour;
  double Unit = 1.0; // ScalarOpacityUnitDistance, mm
};

/// The table the mapper builds for these nodes (vtkOpticalModelRenderCore's rule): over
/// the nodes' span, at least 256 entries per smallest node interval and at least 4096, at
/// most 65536.
vo::TransferFunctionTable TableOf(const NamedTf& tf)
{
  const double lo = std::min(tf.Opacity.X.front(), tf.Colour.X.front());
  const double hi = std::max(tf.Opacity.X.back(), tf.Colour.X.back());
  double smallest = hi - lo; // within one function, as the mapper counts it
  for (const Nodes* f : { &tf.Opacity, &tf.Colour })
  {
    for (std::size_t i = 1; i < f->X.size(); ++i)
    {
      if (f->X[i] > f->X[i - 1])
      {
        smallest = std::min(smallest, f->X[i] - f->X[i - 1]);
      }
    }
  }
  const int n = static_cast<int>(std::clamp(std::ceil(256 * (hi - lo) / smallest + 1), 4096.0, 65536.0));
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    const double x = lo + (hi - lo) * i / (n - 1);
    alpha[i] = tf.Opacity.At(x)[0];
    const std::vector<double> c = tf.Colour.At(x);
    std::copy(c.begin(), c.end(), rgb.begin() + 3 * i);
  }
  return vo::TransferFunctionTable(lo, hi, alpha, rgb, tf.Unit);
}

std::vector<NamedTf> CTHeadTransferFunctions()
{
  std::vector<NamedTf> tfs;
  const Nodes skinColour{ { -1024, -500, -200, 200, 400, 1200, 3000 },
    { { 0, 0, 0 }, { 0.55, 0.25, 0.15 }, { 0.88, 0.58, 0.45 }, { 0.90, 0.66, 0.52 }, { 0.95, 0.90, 0.80 },
      { 1.00, 1.00, 0.92 }, { 1, 1, 1 } } };
  // The examples' standard skin-and-bone TF (Examples/Common/CTHeadScene.cxx).
  tfs.push_back({ "skin+bone (faint)",
    { { -1024, -500, -350, -150, 200, 400, 1200, 3000 },
      { { 0 }, { 0 }, { 0.08 }, { 0.004 }, { 0.002 }, { 0.01 }, { 0.04 }, { 0.08 } } },
    skinColour, 1.0 });
  // Opaque bone: early termination dominates.
  tfs.push_back({ "opaque bone",
    { { -1024, 250, 700, 3000 }, { { 0 }, { 0 }, { 0.9 }, { 0.9 } } },
    { { -1024, 250, 700, 3000 }, { { 0, 0, 0 }, { 0.8, 0.5, 0.3 }, { 1, 1, 0.9 }, { 1, 1, 1 } } }, 1.0 });
  // Sparse, iso-like: a narrow tent at 500 HU.
  tfs.push_back({ "iso-like tent",
    { { -1024, 470, 500, 530, 3000 }, { { 0 }, { 0 }, { 0.8 }, { 0 }, { 0 } } },
    { { -1024, 3000 }, { { 1, 0.95, 0.85 }, { 1, 0.95, 0.85 } } }, 1.0 });
  // Many nodes: 97 nodes 42 HU apart, random opacities (up to 0.3) and colours.
  NamedTf many{ "97 random nodes", {}, {}, 1.0 };
  std::mt19937_64 rng(97);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 97; ++i)
  {
    const double x = -1024 + 4024.0 * i / 96;
    many.Opacity.X.push_back(x);
    many.Opacity.Values.push_back({ x < -500 ? 0.0 : 0.3 * u(rng) * u(rng) });
    many.Colour.X.push_back(x);
    many.Colour.Values.push_back({ u(rng), u(rng), u(rng) });
  }
  tfs.push_back(many);
  return tfs;
}

/// The CT head: raw int16 LE 256x256x108, spacing 0.957 x 0.957 x 1.5 mm, world = index
/// times spacing.
bool ReadCTHead(const std::string& dataDir, vo::ScalarVolume& volume)
{
  const int dims[3] = { 256, 256, 108 };
  const double spacing[3] = { 0.95703119999999997, 0.95703119999999997, 1.5 };
  std::ifstream in(dataDir + "/ct-head/matrix.dat", std::ios::binary);
  const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<std::int16_t> raw(n);
  if (!in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(2 * n)))
  {
    std::cerr << "error: cannot read " << dataDir << "/ct-head/matrix.dat (scripts/fetch-data.sh fetches it)\n";
    return false;
  }
  std::vector<float> values(raw.begin(), raw.end());
  vo::Mat4 w2i;
  for (int a = 0; a < 3; ++a)
  {
    w2i(a, a) = 1.0 / spacing[a];
  }
  volume = vo::ScalarVolume(dims[0], dims[1], dims[2], std::move(values), w2i);
  return true;
}

/// Looking at the face along +y, as the examples' standard camera does.
vo::PixelRays CTHeadCamera(int size)
{
  const double half[3] = { 0.5 * 255 * 0.95703119999999997, 0.5 * 255 * 0.95703119999999997, 0.5 * 107 * 1.5 };
  const double t = std::tan(0.5 * 30.0 * 3.14159265358979323846 / 180.0);
  const double distance = half[1] + 1.05 * std::max(half[0], half[2]) / t;
  const double radius = std::sqrt(half[0] * half[0] + half[1] * half[1] + half[2] * half[2]);
  return vo::PixelRays::LookAt({ half[0], half[1] - distance, half[2] }, { half[0], half[1], half[2] },
    { 0, 0, 1 }, 30.0, false, 1.0, std::max(distance - radius, 1.0), distance + radius, size, size);
}

vo::RenderSettings Settings(vo::Quadrature rule, double step)
{
  vo::RenderSettings s;
  s.Model = vo::OpticalModel::EmissionAbsorption;
  s.Rule = rule;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0; // both rules integrate every ray to its end
  return s;
}

struct Timed
{
  vo::Image Image;
  double Ms = 0;
  long long Segments = 0;
};

/// Median time of `repeat` renders on one thread.
Timed TimeRender(const vo::Scene& scene, const vo::RenderSettings& s, int repeat)
{
  Timed r;
  std::vector<double> ms;
  for (int k = 0; k < repeat; ++k)
  {
    const double t0 = NowMs();
    const vo::RenderStats stats = vo::Render(scene, s, r.Image);
    ms.push_back(NowMs() - t0);
    r.Segments = stats.Segments;
  }
  r.Ms = Median(ms);
  return r;
}

/// RMSE over the pixels' RGB radiance (premultiplied, over black).
double Rmse(const vo::Image& a, const vo::Image& b)
{
  double sum = 0;
  const std::size_t pixels = a.Transmittance.size();
  for (std::size_t p = 0; p < pixels; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double d = static_cast<double>(a.Radiance[4 * p + c]) - b.Radiance[4 * p + c];
      sum += d * d;
    }
  }
  return std::sqrt(sum / (3.0 * pixels));
}

std::string Format(double v)
{
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

bool AllFinite(const vo::Image& img)
{
  for (float v : img.Radiance)
  {
    if (!std::isfinite(v))
    {
      return false;
    }
  }
  for (float t : img.Transmittance)
  {
    if (!std::isfinite(t))
    {
      return false;
    }
  }
  return true;
}
} // namespace

int main(int argc, char** argv)
{
  std::string dataDir = "data";
  int size = 128, repeat = 3, adversarialSize = 64;
  double referenceStep = 1.0 / 32;
  bool reference = true;
  std::string only; // render only the TFs whose name contains this
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--data")
      dataDir = next();
    else if (a == "--size")
      size = std::stoi(next());
    else if (a == "--repeat")
      repeat = std::stoi(next());
    else if (a == "--reference-step")
      referenceStep = std::stod(next());
    else if (a == "--skip-reference")
      reference = false;
    else if (a == "--adversarial-size")
      adversarialSize = std::stoi(next());
    else if (a == "--tf")
      only = next();
    else
    {
      std::cerr << "usage: " << argv[0]
                << " --data DIR [--size N] [--repeat R] [--reference-step H] [--skip-reference]"
                   " [--adversarial-size N] [--tf NAME-PART]\n";
      return 2;
    }
  }
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());

  // The adversarial case first: it is the one that must finish.
  {
    std::mt19937_64 rng(15);
    std::uniform_int_distribution<int> byte(0, 255);
    std::vector<float> values(32 * 32 * 32);
    for (float& v : values)
    {
      v = static_cast<float>(byte(rng));
    }
    vo::Mat4 w2i;
    for (int a = 0; a < 3; ++a)
    {
      w2i(a, a) = 31.0; // the unit cube
    }
    const vo::ScalarVolume volume(32, 32, 32, std::move(values), w2i);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> alpha(4096), rgb(3 * 4096);
    for (int i = 0; i < 4096; ++i)
    {
      alpha[i] = u(rng);
      for (int c = 0; c < 3; ++c)
      {
        rgb[3 * i + c] = u(rng);
      }
    }
    const vo::TransferFunctionTable table(0.0, 255.0, alpha, rgb, 1e-6);
    vo::Scene scene;
    scene.Volume = &volume;
    scene.TransferFunction = &table;
    scene.Rays = vo::PixelRays::LookAt(
      { 0.5, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, adversarialSize, adversarialSize);
    const double step = 1.0 / 62; // half a voxel
    const Timed mid = TimeRender(scene, Settings(vo::Quadrature::Midpoint, step), 1);
    const Timed ana = TimeRender(scene, Settings(vo::Quadrature::Analytic, step), 1);
    std::printf("## Adversarial: random 8-bit 32^3, random 4096-entry table, unit 1e-6, %dx%d, step 1/62\n\n",
      adversarialSize, adversarialSize);
    std::printf("| rule | ms | segments | ms per 1000 segments | finite |\n|---|---|---|---|---|\n");
    for (const auto& [name, t] : { std::pair<const char*, const Timed&>{ "midpoint", mid }, { "analytic", ana } })
    {
      std::printf("| %s | %.1f | %lld | %.4f | %s |\n", name, t.Ms, t.Segments, 1000 * t.Ms / std::max(t.Segments, 1LL),
        AllFinite(t.Image) ? "yes" : "NO");
    }
    std::printf("\nanalytic / midpoint: %.2fx\n\n", ana.Ms / mid.Ms);
    std::fflush(stdout);
  }

  vo::ScalarVolume head;
  if (!ReadCTHead(dataDir, head))
  {
    return 1;
  }
  std::printf("## CT head, %dx%d, one thread, median of %d, no early termination\n\n", size, size, repeat);
  std::printf("Reference: midpoint at step %g mm on %u threads (and at twice that step, to show its own error).\n\n",
    referenceStep, threads);
  std::printf("Midpoint: the default (AVX2 batches where available) and the scalar path (Simd off); the "
              "analytic rule has no batch path.\n\n");
  std::printf("| TF | table entries | step mm | midpoint ms | scalar midpoint ms | analytic ms | "
              "analytic / midpoint | analytic / scalar midpoint | RMSE midpoint | RMSE analytic | "
              "reference self-difference |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const NamedTf& tf : CTHeadTransferFunctions())
  {
    if (tf.Name.find(only) == std::string::npos)
    {
      continue;
    }
    const vo::TransferFunctionTable table = TableOf(tf);
    vo::Scene scene;
    scene.Volume = &head;
    scene.TransferFunction = &table;
    scene.Rays = CTHeadCamera(size);
    vo::Image ref, refCoarse;
    if (reference)
    {
      vo::Render(scene, Settings(vo::Quadrature::Midpoint, referenceStep), ref, Threaded(static_cast<int>(threads)));
      vo::Render(scene, Settings(vo::Quadrature::Midpoint, 2 * referenceStep), refCoarse, Threaded(static_cast<int>(threads)));
    }
    for (double step : { 1.0, 0.5 })
    {
      const Timed mid = TimeRender(scene, Settings(vo::Quadrature::Midpoint, step), repeat);
      vo::RenderSettings scalar = Settings(vo::Quadrature::Midpoint, step);
      scalar.Simd = false;
      const Timed midScalar = TimeRender(scene, scalar, repeat);
      const Timed ana = TimeRender(scene, Settings(vo::Quadrature::Analytic, step), repeat);
      std::printf("| %s | %d | %g | %.1f | %.1f | %.1f | %.2fx | %.2fx | %s | %s | %s |\n", tf.Name.c_str(),
        table.Size(), step, mid.Ms, midScalar.Ms, ana.Ms, ana.Ms / mid.Ms, ana.Ms / midScalar.Ms, reference ? Format(Rmse(mid.Image, ref)).c_str() : "-",
        reference ? Format(Rmse(ana.Image, ref)).c_str() : "-",
        reference ? Format(Rmse(refCoarse, ref)).c_str() : "-");
      std::fflush(stdout);
    }
  }
  return 0;
}
