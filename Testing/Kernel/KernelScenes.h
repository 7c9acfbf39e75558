// Scenes with known answers for the kernel tests (VTK-free).
#pragma once

#include "vo/Render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <thread>
#include <vector>

namespace vo_test
{

/// Unit roundoff of float and double: the building blocks of every derived tolerance.
constexpr double FloatEps = 5.9604644775390625e-08;  // 2^-24
constexpr double DoubleEps = 1.1102230246251565e-16; // 2^-53

/// A volume of nx x ny x nz points filling the world box [0, size]^3 (scaled per axis).
inline vo::ScalarVolume MakeVolume(int nx, int ny, int nz, const vo::Vec3& size,
  const std::function<float(double, double, double)>& field)
{
  std::vector<float> v(static_cast<std::size_t>(nx) * ny * nz);
  const double sx = size.x / (nx - 1), sy = size.y / (ny - 1), sz = size.z / (nz - 1);
  for (int k = 0; k < nz; ++k)
  {
    for (int j = 0; j < ny; ++j)
    {
      for (int i = 0; i < nx; ++i)
      {
        v[i + static_cast<std::size_t>(nx) * (j + static_cast<std::size_t>(ny) * k)] =
          field(i * sx, j * sy, k * sz);
      }
    }
  }
  vo::Mat4 w2i;
  w2i(0, 0) = 1.0 / sx;
  w2i(1, 1) = 1.0 / sy;
  w2i(2, 2) = 1.0 / sz;
  return vo::ScalarVolume(nx, ny, nz, std::move(v), w2i);
}

/// A TF table over [lo, hi] with constant opacity and colour.
inline vo::TransferFunctionTable ConstantTable(
  double alpha, const std::vector<double>& rgb, double unit, double lo = 0, double hi = 1)
{
  const int n = 2;
  std::vector<double> a(n, alpha), c;
  for (int i = 0; i < n; ++i)
  {
    c.insert(c.end(), rgb.begin(), rgb.end());
  }
  return vo::TransferFunctionTable(lo, hi, a, c, unit);
}

/// A classified volume of nx x ny x nz points filling [0, size]^3, voxel (i, j, k) given
/// as unweighted colour and opacity; stored opacity-weighted.
inline vo::ClassifiedVolume MakeClassified(int nx, int ny, int nz, const vo::Vec3& size,
  const std::function<std::array<float, 4>(int, int, int)>& voxel)
{
  std::vector<float> v;
  for (int k = 0; k < nz; ++k)
  {
    for (int j = 0; j < ny; ++j)
    {
      for (int i = 0; i < nx; ++i)
      {
        const auto c = voxel(i, j, k);
        v.insert(v.end(), { c[3] * c[0], c[3] * c[1], c[3] * c[2], c[3] });
      }
    }
  }
  vo::Mat4 w2i;
  w2i(0, 0) = (nx - 1) / size.x;
  w2i(1, 1) = (ny - 1) / size.y;
  w2i(2, 2) = (nz - 1) / size.z;
  return vo::ClassifiedVolume(nx, ny, nz, std::move(v), w2i);
}

inline vo::Scene ClassifiedScene(const vo::ClassifiedVolume& v, double unit, const vo::PixelRays& rays)
{
  vo::Scene s;
  s.Classified = &v;
  s.ClassifiedUnitDistance = unit;
  s.ClassifiedMaxColour = vo::MaxUnweightedColour(v);
  s.Rays = rays;
  return s;
}

/// A parallel camera looking down -z at the box [0, size.x] x [0, size.y], its near
/// plane above the box top at z = size.z.
inline vo::PixelRays TopDownCamera(const vo::Vec3& size, int w, int h)
{
  const vo::Vec3 centre{ 0.5 * size.x, 0.5 * size.y, 0.0 };
  const vo::Vec3 eye{ centre.x, centre.y, size.z + 10.0 };
  return vo::PixelRays::LookAt(eye, centre, { 0, 1, 0 }, 30.0, true, 0.25 * size.y, 1.0,
    size.z + 20.0, w, h);
}

/// A scene holding its own volume and table.
struct OwnedScene
{
  vo::ScalarVolume Volume;
  vo::TransferFunctionTable Table;
  vo::Scene View;

  OwnedScene(vo::ScalarVolume v, vo::TransferFunctionTable t, vo::PixelRays rays)
    : Volume(std::move(v))
    , Table(std::move(t))
  {
    this->View.Volume = &this->Volume;
    this->View.TransferFunction = &this->Table;
    this->View.Rays = rays;
  }
  OwnedScene(const OwnedScene&) = delete;
};

/// A homogeneous slab of thickness `depth` seen straight through, one pixel.
inline std::unique_ptr<OwnedScene> HomogeneousSlab(
  double depth, double alpha, const std::vector<double>& rgb, double unit)
{
  const vo::Vec3 size{ 1.0, 1.0, depth };
  return std::make_unique<OwnedScene>(
    MakeVolume(2, 2, 2, size, [](double, double, double) { return 0.5f; }),
    ConstantTable(alpha, rgb, unit), TopDownCamera(size, 1, 1));
}

/// A reproducible random scene: a smooth random field on points^3 points and a random
/// piecewise-linear TF with some nearly opaque entries, seen in perspective.
inline std::unique_ptr<OwnedScene> RandomScene(
  unsigned seed, int w, int h, double unit = 0.05, int points = 9)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> cx(4), cy(4), cz(4);
  for (int i = 0; i < 4; ++i)
  {
    cx[i] = u(rng);
    cy[i] = u(rng);
    cz[i] = u(rng);
  }
  auto field = [=](double x, double y, double z) {
    double s = 0;
    for (int i = 0; i < 4; ++i)
    {
      const double r2 = (x - cx[i]) * (x - cx[i]) + (y - cy[i]) * (y - cy[i]) + (z - cz[i]) * (z - cz[i]);
      s += std::exp(-8.0 * r2);
    }
    return static_cast<float>(s);
  };
  const int n = 64;
  std::vector<double> alpha(n), rgb(3 * n);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = u(rng) < 0.1 ? 0.999 : 0.3 * u(rng);
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = u(rng);
    }
  }
  const vo::Vec3 size{ 1, 1, 1 };
  auto rays = vo::PixelRays::LookAt(
    { 0.5, 0.4, 3.0 }, { 0.5, 0.5, 0.5 }, { 0, 1, 0 }, 30.0, false, 1.0, 1.0, 5.0, w, h);
  return std::make_unique<OwnedScene>(
    MakeVolume(points, points, points, size, field),
    vo::TransferFunctionTable(0.0, 2.5, alpha, rgb, unit), rays);
}

/// A ParallelFor on `threads` threads (the caller and threads - 1 more), rows dealt out
/// in blocks of `block`.
inline vo::ParallelFor ThreadedFor(int threads, std::int64_t block = 3)
{
  return [=](std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body) {
    auto work = [&](int t) {
      for (std::int64_t b = t * block; b < n; b += threads * block)
      {
        body(b, std::min(n, b + block));
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
    {
      pool.emplace_back(work, t);
    }
    work(0);
    for (auto& th : pool)
    {
      th.join();
    }
  };
}

/// Whether two images hold the same bits, radiance and transmittance.
inline bool SameBits(const vo::Image& a, const vo::Image& b)
{
  return a.Width == b.Width && a.Height == b.Height && a.Radiance.size() == b.Radiance.size() &&
    a.Transmittance.size() == b.Transmittance.size() &&
    std::memcmp(a.Radiance.data(), b.Radiance.data(), a.Radiance.size() * sizeof(float)) == 0 &&
    std::memcmp(a.Transmittance.data(), b.Transmittance.data(), a.Transmittance.size() * sizeof(float)) == 0;
}

/// Radiance 0 and transmittance 1 in every pixel.
inline bool Transparent(const vo::Image& img)
{
  return std::all_of(img.Radiance.begin(), img.Radiance.end(), [](float r) { return r == 0.f; }) &&
    std::all_of(img.Transmittance.begin(), img.Transmittance.end(), [](float t) { return t == 1.f; });
}

inline vo::Image RenderImage(const vo::Scene& scene, const vo::RenderSettings& s,
  const vo::ParallelFor& pf = vo::SerialFor, vo::RenderStats* stats = nullptr)
{
  vo::Image img;
  const vo::RenderStats st = vo::Render(scene, s, img, pf);
  if (stats)
  {
    *stats = st;
  }
  return img;
}

/// Renders with a switch of the settings off, then on: for switches that must not change
/// a bit (empty-space skipping, SIMD).
struct Toggled
{
  bool SameBits = false;
  std::int64_t SegmentsOff = 0, SegmentsOn = 0;
};
inline Toggled RenderToggled(const vo::Scene& scene, vo::RenderSettings s, bool vo::RenderSettings::*flag)
{
  vo::RenderStats off, on;
  s.*flag = false;
  const vo::Image a = RenderImage(scene, s, vo::SerialFor, &off);
  s.*flag = true;
  const vo::Image b = RenderImage(scene, s, vo::SerialFor, &on);
  return { SameBits(a, b), off.Segments, on.Segments };
}

} // namespace vo_test
