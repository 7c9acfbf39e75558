// Traversals (equidistant, voxel walk, cell walk) and quadratures (Riemann, midpoint,
// trapezoid) against exact line integrals.
#include "KernelScenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace vo_test;

namespace
{
vo::RenderSettings Make(vo::OpticalModel m, vo::Traversal w, vo::Quadrature q, double step)
{
  vo::RenderSettings s;
  s.Model = m;
  s.Walk = w;
  s.Rule = q;
  s.SampleDistance = step;
  s.EarlyTerminationError = 0;
  return s;
}

/// 16-point Gauss-Legendre nodes and weights on [-1, 1].
const double GLx[8] = { 0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
  0.6178762444026438, 0.7554044083550030, 0.8656312023878318, 0.9445750230732326,
  0.9894009349916499 };
const double GLw[8] = { 0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
  0.1495959888165767, 0.1246289712555339, 0.0951585116824928, 0.0622535239386479,
  0.0271524594117541 };

/// Exact emission + absorption along a ray on which the TF table's sigma and colour are
/// linear between table nodes: tau is then quadratic on each node interval (in closed
/// form) and the source integrand smooth, which 16-point Gauss-Legendre integrates to
/// double precision. `scalar(t)` must be linear in t; [0, length] is the ray in the box.
void ExactAlongRay(const vo::TransferFunctionTable& tf, double s0, double s1, double length,
  double radiance[3], double& transmittance)
{
  // Cut [0, length] where s(t) = s0 + (s1 - s0) t / length crosses table nodes.
  std::vector<double> cuts{ 0.0, length };
  const double lo = tf.Lo(), hi = tf.Hi();
  const int n = tf.Size();
  for (int i = 0; i < n; ++i)
  {
    const double node = lo + (hi - lo) * i / (n - 1);
    const double t = (node - s0) / (s1 - s0) * length;
    if (t > 0 && t < length)
    {
      cuts.push_back(t);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  auto mediumAt = [&](double t) { return tf.Lookup(static_cast<float>(s0 + (s1 - s0) * t / length)); };
  double tau = 0;
  for (int c = 0; c < 3; ++c)
  {
    radiance[c] = 0;
  }
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
  {
    const double a = cuts[k], b = cuts[k + 1], h = b - a;
    const vo::MediumSample ma = mediumAt(a), mb = mediumAt(b);
    const double sa = ma.Extinction, sb = mb.Extinction;
    auto tauAt = [&](double x) { return tau + sa * (x - a) + (sb - sa) * (x - a) * (x - a) / (2 * h); };
    for (int g = 0; g < 16; ++g)
    {
      const double xi = g < 8 ? -GLx[7 - g] : GLx[g - 8];
      const double w = g < 8 ? GLw[7 - g] : GLw[g - 8];
      const double x = a + 0.5 * h * (xi + 1);
      const double f = (x - a) / h;
      const double sigma = sa + (sb - sa) * f;
      for (int c = 0; c < 3; ++c)
      {
        const double colour = ma.Color[c] + (mb.Color[c] - ma.Color[c]) * f;
        radiance[c] += 0.5 * h * w * sigma * colour * std::exp(-tauAt(x));
      }
    }
    tau = tauAt(b);
  }
  transmittance = std::exp(-tau);
}

/// Least-squares slope of log(error) against log(step).
double ObservedOrder(const std::vector<double>& steps, const std::vector<double>& errors)
{
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i)
  {
    const double x = std::log(steps[i]), y = std::log(errors[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/// A smooth TF on [0, 1]: opacity 0.6 s, colour (s, 1 - s, 0.5), finely tabulated.
vo::TransferFunctionTable SmoothTable(double unit)
{
  const int n = 1025;
  std::vector<double> alpha(n), rgb;
  for (int i = 0; i < n; ++i)
  {
    const double s = static_cast<double>(i) / (n - 1);
    alpha[i] = 0.6 * s;
    rgb.insert(rgb.end(), { s, 1 - s, 0.5 });
  }
  return vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit);
}
}

// Observed order of convergence over 5 halvings of the step on a linear field through a
// smooth TF: 1 for Riemann, 2 for midpoint and trapezoid. Tolerance: with steps at most
// 1/5 of the slab, the next term of the error expansion shifts a least-squares slope by
// roughly step / slab (<= 0.2 at the coarsest step, 0.1 on average over the fit); 0.25
// allows for that with margin, and still separates first from second order.
TEST(Convergence, ObservedOrders)
{
  const double depth = 2.0, unit = 0.5;
  const vo::Vec3 size{ 1, 1, depth };
  // f = z / depth along the top-down ray: from 1 at the entry to 0 at the exit.
  OwnedScene scene(MakeVolume(2, 2, 3, size, [&](double, double, double z) { return static_cast<float>(z / depth); }),
    SmoothTable(unit), TopDownCamera(size, 1, 1));
  double exact[3], exactT;
  ExactAlongRay(scene.Table, 1.0, 0.0, depth, exact, exactT);
  ASSERT_GT(exactT, 0.05);
  ASSERT_LT(exactT, 0.8);

  const std::pair<vo::Quadrature, double> rules[] = { { vo::Quadrature::Riemann, 1.0 },
    { vo::Quadrature::Midpoint, 2.0 }, { vo::Quadrature::Trapezoid, 2.0 } };
  for (const auto& rule : rules)
  {
    std::vector<double> steps, errors;
    for (int j = 0; j < 6; ++j)
    {
      const double step = 0.4 * std::pow(0.5, j);
      const vo::Image img = RenderImage(scene.View,
        Make(vo::OpticalModel::EmissionAbsorption, vo::Traversal::Equidistant, rule.first, step));
      double err = 0;
      for (int c = 0; c < 3; ++c)
      {
        err = std::max(err, std::fabs(img.Radiance[c] - exact[c]));
      }
      err = std::max(err, std::fabs(img.Transmittance[0] - exactT));
      steps.push_back(step);
      errors.push_back(err);
    }
    const double order = ObservedOrder(steps, errors);
    EXPECT_NEAR(order, rule.second, 0.25) << "rule " << static_cast<int>(rule.first)
                                         << ", finest error " << errors.back();
    // The finest error must stay well above float rounding (a few 2^-24 from the float
    // table and output), or the fit measures noise: 20x.
    EXPECT_GT(errors.back(), 20 * FloatEps);
    std::cout << "observed order " << order << " (finest error " << errors.back() << ")\n";
  }
}

// Where the medium is constant along the ray every traversal and quadrature is exact.
TEST(Traversals, AgreeOnAConstantMedium)
{
  const double depth = 1.3, unit = 0.4, alpha = 0.35;
  auto scene = HomogeneousSlab(depth, alpha, { 0.7, 0.2, 0.9 }, unit);
  const double wantT = std::exp(depth / unit * std::log1p(-alpha));
  for (auto w : { vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk })
  {
    for (auto q : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid })
    {
      for (auto o : { vo::CompositingOrder::FrontToBack, vo::CompositingOrder::BackToFront })
      {
        auto s = Make(vo::OpticalModel::EmissionAbsorption, w, q, 0.17);
        s.Order = o;
        const vo::Image img = RenderImage(scene->View, s);
        const double tau = -depth / unit * std::log1p(-alpha), rel = (tau + 8) * FloatEps;
        EXPECT_NEAR(img.Transmittance[0], wantT, rel * wantT);
        EXPECT_NEAR(img.Radiance[0], 0.7 * (1 - wantT), rel);
      }
    }
  }
}

// The voxel walk integrates the nearest-neighbour field exactly: along an axis-aligned
// ray the field is voxel i's value on [i - 1/2, i + 1/2] (clipped to the box), so
// T = exp(-sum sigma_i l_i) and L composites those constant pieces in closed form.
TEST(Traversals, VoxelWalkIsExactForTheNearestField)
{
  const int nz = 9;
  const double dz = 0.25, unit = 0.3;
  std::vector<float> column{ 0.1f, 0.9f, 0.4f, 0.0f, 0.7f, 1.0f, 0.2f, 0.5f, 0.3f };
  const vo::Vec3 size{ 1, 1, dz * (nz - 1) };
  OwnedScene scene(MakeVolume(2, 2, nz, size, [&](double, double, double z) {
    return column[static_cast<int>(std::lround(z / dz))];
  }),
    SmoothTable(unit), TopDownCamera(size, 1, 1));
  // Front to back: from the top (i = nz - 1) down.
  double L[3] = { 0, 0, 0 }, T = 1;
  for (int i = nz - 1; i >= 0; --i)
  {
    const double l = (i == 0 || i == nz - 1) ? 0.5 * dz : dz;
    const vo::MediumSample m = scene.Table.Lookup(column[i]);
    const double t = std::exp(-static_cast<double>(m.Extinction) * l);
    for (int c = 0; c < 3; ++c)
    {
      L[c] += T * m.Color[c] * (1 - t);
    }
    T *= t;
  }
  // Midpoint only: the voxel walk's pieces start on the faces between two voxels, where
  // nearest interpolation (a Riemann sample there) could pick either.
  {
    auto s = Make(vo::OpticalModel::EmissionAbsorption, vo::Traversal::VoxelWalk, vo::Quadrature::Midpoint, 1.0);
    s.Interp = vo::Interpolation::Nearest;
    const vo::Image img = RenderImage(scene.View, s);
    EXPECT_NEAR(img.Transmittance[0], T, 16 * FloatEps);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(img.Radiance[c], L[c], 16 * FloatEps);
    }
  }
}

// Extinction linear in the scalar and a field linear along the ray: the trapezoid rule
// gives the exact optical depth, with every traversal (their transmittances agree).
TEST(Traversals, TransmittanceConsistentAcrossTraversals)
{
  const double depth = 2.0, unit = 1.0, kappa = 1.5;
  const int n = 257;
  std::vector<double> alpha(n), rgb(3 * n, 1.0);
  for (int i = 0; i < n; ++i)
  {
    alpha[i] = -std::expm1(-kappa * i / (n - 1.0)); // sigma = kappa s / u: linear in s
  }
  const vo::Vec3 size{ 1, 1, depth };
  OwnedScene scene(MakeVolume(2, 2, 6, size, [&](double, double, double z) { return static_cast<float>(z / depth); }),
    vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit), TopDownCamera(size, 1, 1));
  const double wantT = std::exp(-kappa / unit * 0.5 * depth); // integral of s over the ray is D / 2
  for (auto w : { vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk })
  {
    const vo::Image img = RenderImage(
      scene.View, Make(vo::OpticalModel::AbsorptionOnly, w, vo::Quadrature::Trapezoid, 0.3));
    // Table and field are float: tau carries a few 2^-24 relative.
    EXPECT_NEAR(img.Transmittance[0], wantT, 16 * FloatEps) << static_cast<int>(w);
  }
}

// A layer thinner than a step, inside the volume: over per-ray jitter the Riemann and
// midpoint estimates of its optical depth are unbiased (within 3 standard errors of the
// mean over 4096 rays); without jitter every ray makes the same error.
TEST(Traversals, JitteredThinLayerIsUnbiased)
{
  const int nz = 41;
  const double dz = 0.1, unit = 1.0, kappa = 2.0, step = 0.5;
  const vo::Vec3 size{ 1, 1, dz * (nz - 1) };
  // A hat of half-width dz at z = 2 (the trilinear field of one nonzero point): its
  // integral is dz, so the exact optical depth is (kappa / u) dz.
  OwnedScene scene(MakeVolume(2, 2, nz, size, [&](double, double, double z) {
    return std::lround(z / dz) == 20 ? 1.f : 0.f;
  }),
    vo::TransferFunctionTable(0.0, 1.0, { 0.0, -std::expm1(-kappa) }, { 1, 1, 1, 1, 1, 1 }, unit),
    TopDownCamera(size, 64, 64));
  const double exact = kappa / unit * dz;
  for (auto q : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint })
  {
    auto s = Make(vo::OpticalModel::AbsorptionOnly, vo::Traversal::Equidistant, q, step);
    s.SkipEmptySpace = false;
    s.Jitter = true;
    s.JitterSeed = 7;
    const vo::Image img = RenderImage(scene.View, s);
    double sum = 0, sum2 = 0;
    const double n = static_cast<double>(img.Transmittance.size());
    for (float t : img.Transmittance)
    {
      const double tau = -std::log(static_cast<double>(t));
      sum += tau;
      sum2 += tau * tau;
    }
    const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / (n - 1));
    EXPECT_GT(se, 0.0) << "jitter must vary the estimate";
    EXPECT_NEAR(mean, exact, 3 * se);

    s.Jitter = false;
    const vo::Image fixed = RenderImage(scene.View, s);
    const double tau0 = -std::log(static_cast<double>(fixed.Transmittance[0]));
    for (float t : fixed.Transmittance)
    {
      EXPECT_FLOAT_EQ(t, fixed.Transmittance[0]) << "same phase on every parallel ray";
    }
    EXPECT_GT(std::fabs(tau0 - exact), 3 * se) << "without jitter the phase biases the estimate";
  }
}

// VTK's opacity correction: a homogeneous slab gives (1 - alpha)^(D/u) for every
// traversal, quadrature and step, partial steps and box faces included.
TEST(Traversals, OpacityCorrectionInvarianceEverywhere)
{
  const double unit = 0.8, depth = 2.5 * unit;
  for (double alpha : { 1e-4, 0.5, 1 - 1e-6 })
  {
    auto scene = HomogeneousSlab(depth, alpha, { 1, 1, 1 }, unit);
    const double wantT = std::exp(depth / unit * std::log1p(-alpha));
    const double tau = -depth / unit * std::log1p(-alpha);
    for (auto w : { vo::Traversal::Equidistant, vo::Traversal::VoxelWalk, vo::Traversal::CellWalk })
    {
      for (auto q : { vo::Quadrature::Riemann, vo::Quadrature::Midpoint, vo::Quadrature::Trapezoid })
      {
        for (double stepInUnits : { 1.0 / 64, 1.0 / 3, 4.0 })
        {
          const vo::Image img = RenderImage(scene->View,
            Make(vo::OpticalModel::EmissionAbsorption, w, q, stepInUnits * unit));
          const double rel = (tau + 8) * FloatEps + (depth / (stepInUnits * unit) + 2) * DoubleEps;
          EXPECT_NEAR(img.Transmittance[0], wantT, rel * wantT + 1e-300);
        }
      }
    }
  }
}

// The analytic integrator is exact (to float rounding of the stored table and field) on
// a linear field, for every step and traversal: no order to fit, the error is flat.
TEST(Convergence, AnalyticIsExactOnLinearFields)
{
  const double depth = 2.0, unit = 0.5;
  const vo::Vec3 size{ 1, 1, depth };
  // Few nodes with steep changes, so that most pieces are split at table entries.
  const std::vector<double> alpha{ 0.0, 0.9, 0.2, 0.6, 0.05 };
  const std::vector<double> rgb{ 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0, 0.5, 0.5, 0.5 };
  OwnedScene scene(MakeVolume(2, 2, 3, size, [&](double, double, double z) { return static_cast<float>(z / depth); }),
    vo::TransferFunctionTable(0.0, 1.0, alpha, rgb, unit), TopDownCamera(size, 1, 1));
  double exact[3], exactT;
  ExactAlongRay(scene.Table, 1.0, 0.0, depth, exact, exactT);
  for (auto w : { vo::Traversal::Equidistant, vo::Traversal::CellWalk })
  {
    for (double step : { 0.7, 0.4, 0.1, 0.025, 0.00625 })
    {
      const vo::Image img = RenderImage(scene.View,
        Make(vo::OpticalModel::EmissionAbsorption, w, vo::Quadrature::Analytic, step));
      // Rounding only: float positions and scalars (2^-24 of the field's range) move the
      // table coordinate by ~2^-22, the medium by that times its steepest slope (~4),
      // and float radiances per piece add 2^-24 each over a few hundred pieces.
      const double tol = 64 * FloatEps;
      for (int c = 0; c < 3; ++c)
      {
        EXPECT_NEAR(img.Radiance[c], exact[c], tol) << "step " << step;
      }
      EXPECT_NEAR(img.Transmittance[0], exactT, tol) << "step " << step;
    }
  }
}

// A thin layer (the hat of one nonzero point) moved by fractions of a cell: the cell walk
// with the analytic integrator gives its exact optical depth wherever it lies, since
// along an axis-aligned ray the trilinear field is linear in every cell.
TEST(Traversals, AnalyticIsIndependentOfTheLayerOffset)
{
  const int nz = 21;
  const double dz = 0.1, unit = 1.0, kappa = 3.0;
  const double exact = kappa / unit * dz; // hat area dz, sigma linear in s
  for (double offset : { 0.0, 0.013, 0.05, 0.0731 })
  {
    const vo::Vec3 size{ 1, 1, dz * (nz - 1) };
    vo::ScalarVolume base = MakeVolume(2, 2, nz, size, [&](double, double, double z) {
      return std::lround(z / dz) == 10 ? 1.f : 0.f;
    });
    vo::Mat4 shifted = base.WorldToIndex();
    shifted(2, 3) = -offset / dz; // the volume moved up by `offset`
    OwnedScene scene(vo::ScalarVolume(2, 2, nz, std::vector<float>(base.Data(), base.Data() + 4 * nz), shifted),
      vo::TransferFunctionTable(0.0, 1.0, { 0.0, -std::expm1(-kappa) }, { 1, 1, 1, 1, 1, 1 }, unit),
      TopDownCamera({ 1, 1, size.z + 1 }, 1, 1));
    const vo::Image img = RenderImage(scene.View,
      Make(vo::OpticalModel::AbsorptionOnly, vo::Traversal::CellWalk, vo::Quadrature::Analytic, 1.0));
    EXPECT_NEAR(-std::log(static_cast<double>(img.Transmittance[0])), exact, 16 * FloatEps) << offset;
  }
}
