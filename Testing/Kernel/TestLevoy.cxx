// Levoy's classification and shading (vo/Levoy.h, vo/Gradient.h) against closed forms.
//
// Tolerances are derived from the arithmetic, in units of the float and double unit
// roundoffs u_f = 2^-24 and u_d = 2^-53:
// - test volumes hold values exact in float (dyadic rationals), so index-space
//   differences are exact, and axis-aligned dyadic spacings make A^-T exact too;
// - the kernel works in double per voxel and rounds each output to float once: a
//   relative error of u_f (round to nearest) on top of a few u_d of double arithmetic;
// - where the test's reference is computed in a different order, both orders' roundings
//   are counted.
#include "KernelScenes.h" // ThreadedFor, FloatEps, DoubleEps
#include "vo/Levoy.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <tuple>

using namespace vo_test;

namespace
{
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
constexpr double Inf = std::numeric_limits<double>::infinity();

/// Owns the values a GridField views.
struct Grid
{
  std::vector<float> Values;
  vo::GridField Field;

  Grid(int nx, int ny, int nz, const vo::Mat4& indexToWorld,
    const std::function<double(int, int, int)>& f)
  {
    this->Values.resize(static_cast<std::size_t>(nx) * ny * nz);
    std::size_t p = 0;
    for (int k = 0; k < nz; ++k)
    {
      for (int j = 0; j < ny; ++j)
      {
        for (int i = 0; i < nx; ++i, ++p)
        {
          this->Values[p] = static_cast<float>(f(i, j, k));
        }
      }
    }
    this->Field.Values = this->Values.data();
    this->Field.Dims[0] = nx;
    this->Field.Dims[1] = ny;
    this->Field.Dims[2] = nz;
    this->Field.IndexToWorld = indexToWorld;
  }
  Grid(const Grid&) = delete;
  std::size_t Index(int i, int j, int k) const
  {
    return i + static_cast<std::size_t>(this->Field.Dims[0]) * (j + static_cast<std::size_t>(this->Field.Dims[1]) * k);
  }
};

vo::Mat4 Diagonal(double sx, double sy, double sz, vo::Vec3 origin = {})
{
  vo::Mat4 m;
  m(0, 0) = sx;
  m(1, 1) = sy;
  m(2, 2) = sz;
  m(0, 3) = origin.x;
  m(1, 3) = origin.y;
  m(2, 3) = origin.z;
  return m;
}

/// A rotation (about x, then y, then z; none of the angles special) as a row-major 3x3.
std::array<double, 9> Rotation()
{
  const double a = 1.1, b = -0.7, c = 0.3;
  const double rx[9] = { 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a) };
  const double ry[9] = { std::cos(b), 0, std::sin(b), 0, 1, 0, -std::sin(b), 0, std::cos(b) };
  const double rz[9] = { std::cos(c), -std::sin(c), 0, std::sin(c), std::cos(c), 0, 0, 0, 1 };
  auto mul = [](const double* p, const double* q) {
    std::array<double, 9> r{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          r[3 * i + j] += p[3 * i + k] * q[3 * k + j];
    return r;
  };
  const auto ryx = mul(ry, rx);
  return mul(rz, ryx.data());
}

/// Index -> world: x = R diag(s) i + origin.
vo::Mat4 RotatedAnisotropic(const double s[3], vo::Vec3 origin)
{
  const auto r = Rotation();
  vo::Mat4 m;
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      m(i, j) = r[3 * i + j] * s[j];
    }
  }
  m(0, 3) = origin.x;
  m(1, 3) = origin.y;
  m(2, 3) = origin.z;
  return m;
}

struct Outputs
{
  std::vector<float> Opacity, Magnitude, Normals;
  explicit Outputs(std::size_t n)
    : Opacity(n, -1.f)
    , Magnitude(n, -1.f)
    , Normals(3 * n, -1.f)
  {
  }
  vo::ClassifierOutputs View()
  {
    return { this->Opacity.data(), this->Magnitude.data(), this->Normals.data() };
  }
};

vo::ClassifierSettings Iso(std::vector<vo::IsoValueContour> c)
{
  vo::ClassifierSettings s;
  s.IsoValues = std::move(c);
  return s;
}

vo::ClassifierSettings Regions(std::vector<vo::TissueValue> t, double scale)
{
  vo::ClassifierSettings s;
  s.Mode = vo::ClassificationMode::RegionBoundaries;
  s.Regions.Tissues = std::move(t);
  s.Regions.GradientScale = scale;
  return s;
}

bool HasMessage(const vo::Diagnostics& d, vo::Diagnostic::Level level, const std::string& fragment)
{
  for (const auto& m : d)
  {
    if (m.Severity == level && m.Text.find(fragment) != std::string::npos)
    {
      return true;
    }
  }
  return false;
}

bool AllFinite(const std::vector<float>& v)
{
  for (float x : v)
  {
    if (!std::isfinite(x))
    {
      return false;
    }
  }
  return true;
}

/// A grey ramp colour table over [lo, hi] with n entries, colour (t, t/2, 1 - t).
vo::ColourTable RampColours(double lo, double hi, int n)
{
  std::vector<float> rgb;
  for (int e = 0; e < n; ++e)
  {
    const float t = static_cast<float>(e) / static_cast<float>(n - 1);
    rgb.insert(rgb.end(), { t, 0.5f * t, 1.0f - t });
  }
  return vo::ColourTable(lo, hi, rgb);
}
}

// ---------------------------------------------------------------------------------------
// Gradients

// A field linear in world coordinates has exact central and one-sided differences in
// index space; A^-T maps them to the world gradient whatever the spacing and rotation.
// Values f = b + a . i with dyadic a, b are exact in float, so the index differences d = a
// are exact. A = R diag(s) with R orthogonal, so column a of A and row a of A^-T scale
// with s_a and 1 / s_a: a cofactor (two products, one difference) is within 3 u_d of the
// scale of its two columns, the determinant within 6 u_d of s0 s1 s2 and the division
// adds 1, so each entry of A^-T is within 10 u_d / s_a of its exact value. With
// T = sum_a |a_a| / s_a bounding every |A^-T_ca d_a| sum, the product adds 3 u_d T and
// the test's own reference c = R diag(1/s) a another 3 u_d T. Finally A itself is R s
// rounded (u_d per entry), which moves A^-T by up to kappa u_d relative, kappa =
// s_max / s_min = 6, counted three times over the rows: 3 kappa u_d T. In all
// (16 + 3 kappa) u_d T = 34 u_d T per component. Float outputs add one rounding,
// u_f |value|.
TEST(LevoyGradient, ExactOnLinearFieldsWithAnisotropicSpacingAndRotation)
{
  const double s[3] = { 0.5, 1.25, 3.0 };
  const double a[3] = { 0.75, -1.5, 2.25 }; // index-space slope
  const vo::Mat4 i2w = RotatedAnisotropic(s, { 3, -2, 5 });
  Grid grid(5, 4, 3, i2w, [&](int i, int j, int k) { return 10.0 + a[0] * i + a[1] * j + a[2] * k; });
  // The world gradient c = A^-T a = R diag(1/s) a, computed independently of the kernel.
  const auto r = Rotation();
  double c[3];
  for (int row = 0; row < 3; ++row)
  {
    c[row] = 0;
    for (int col = 0; col < 3; ++col)
    {
      c[row] += r[3 * row + col] * a[col] / s[col];
    }
  }
  const double cNorm = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  const double T = std::fabs(a[0]) / s[0] + std::fabs(a[1]) / s[1] + std::fabs(a[2]) / s[2];
  const double tolDouble = 34 * DoubleEps * T;

  const vo::GradientOperator op(grid.Field);
  ASSERT_TRUE(op.Valid());
  Outputs out(grid.Values.size());
  const vo::LevoyStats st = vo::Classify(grid.Field, Iso({ { 10.0, 1.0, 1.0 } }), out.View());
  EXPECT_EQ(st.BadStencils, 0);
  EXPECT_EQ(st.Voxels, 60);
  for (int k = 0; k < 3; ++k)
  {
    for (int j = 0; j < 4; ++j)
    {
      for (int i = 0; i < 5; ++i) // borders included: one-sided differences are exact too
      {
        double g[3];
        ASSERT_TRUE(op.At(i, j, k, g));
        const std::size_t p = grid.Index(i, j, k);
        for (int e = 0; e < 3; ++e)
        {
          EXPECT_NEAR(g[e], c[e], tolDouble) << i << " " << j << " " << k << " component " << e;
          EXPECT_NEAR(out.Normals[3 * p + e], c[e] / cNorm, FloatEps + 2 * tolDouble / cNorm);
        }
        EXPECT_NEAR(out.Magnitude[p], cNorm, FloatEps * cNorm + 2 * tolDouble);
      }
    }
  }
}

// A single point along an axis gives a zero derivative along that axis' world direction
// (A e_a . grad f = 0) and the exact gradient in the other two.
TEST(LevoyGradient, SinglePointAxisHasZeroDerivativeAlongIt)
{
  const double s[3] = { 0.5, 1.25, 3.0 };
  const double a[3] = { 0.75, -1.5, 2.25 };
  const vo::Mat4 i2w = RotatedAnisotropic(s, { 0, 0, 0 });
  Grid grid(5, 1, 4, i2w, [&](int i, int j, int k) { return a[0] * i + a[1] * j + a[2] * k; });
  const vo::GradientOperator op(grid.Field);
  ASSERT_TRUE(op.Valid());
  const double want[3] = { a[0], 0.0, a[2] }; // index-space derivatives the kernel knows
  for (int k = 0; k < 4; ++k)
  {
    for (int i = 0; i < 5; ++i)
    {
      double g[3];
      ASSERT_TRUE(op.At(i, 0, k, g));
      for (int axis = 0; axis < 3; ++axis)
      {
        // g . (A e_axis) undoes A^-T. g is within 34 u_d T per component (see the test
        // above, T = sum |d_a| / s_a), the column has |A e_axis|_1 <= sqrt(3) s_max, and
        // the dot product rounds 3 times on terms of that size: 37 u_d T sqrt(3) s_max.
        const double along =
          g[0] * i2w(0, axis) + g[1] * i2w(1, axis) + g[2] * i2w(2, axis);
        const double T = std::fabs(a[0]) / s[0] + std::fabs(a[2]) / s[2];
        EXPECT_NEAR(along, want[axis], 37 * DoubleEps * T * std::sqrt(3.0) * s[2])
          << "axis " << axis;
      }
    }
  }
  // One point in all three axes: zero gradient, valid stencil.
  Grid point(1, 1, 1, i2w, [](int, int, int) { return 4.0; });
  const vo::GradientOperator op1(point.Field);
  double g[3];
  ASSERT_TRUE(op1.At(0, 0, 0, g));
  EXPECT_EQ(g[0], 0.0);
  EXPECT_EQ(g[1], 0.0);
  EXPECT_EQ(g[2], 0.0);
}

// Interior points use central differences, border points one-sided ones: on f = i^2 the
// central difference is exact (2i), the one-sided ones give 1 and 2n - 3 (not half of
// that, as a scheme replicating the border point would).
TEST(LevoyGradient, OneSidedAtTheBorders)
{
  const int n = 6;
  Grid grid(n, 2, 2, Diagonal(1, 1, 1), [](int i, int, int) { return double(i) * i; });
  const vo::GradientOperator op(grid.Field);
  for (int i = 0; i < n; ++i)
  {
    double g[3];
    ASSERT_TRUE(op.At(i, 1, 0, g));
    const double want = i == 0 ? 1.0 : (i == n - 1 ? 2.0 * n - 3.0 : 2.0 * i);
    EXPECT_EQ(g[0], want) << i;
    EXPECT_EQ(g[1], 0.0);
    EXPECT_EQ(g[2], 0.0);
  }
}

TEST(LevoyGradient, MagnitudeNeitherOverflowsNorUnderflows)
{
  const double big[3] = { 3e200, -4e200, 0 }, tiny[3] = { 3e-200, 0, 4e-200 }, zero[3] = { 0, 0, 0 };
  EXPECT_NEAR(vo::Magnitude(big), 5e200, 4 * DoubleEps * 5e200);
  EXPECT_NEAR(vo::Magnitude(tiny), 5e-200, 4 * DoubleEps * 5e-200);
  EXPECT_EQ(vo::Magnitude(zero), 0.0);
}

// Singular or non-finite placements have no gradient: every output is the defined zero.
TEST(LevoyGradient, InvalidGeometryGivesZeros)
{
  // 1e-310: 1 / spacing is beyond the double range.
  for (const vo::Mat4& m : { Diagonal(1, 0, 1), Diagonal(1, NaN, 1), Diagonal(1e-310, 1, 1) })
  {
    Grid grid(3, 3, 3, m, [](int i, int, int) { return i; });
    EXPECT_FALSE(vo::GradientOperator(grid.Field).Valid());
    Outputs out(grid.Values.size());
    const auto st = vo::Classify(grid.Field, Iso({ { 1.0, 1.0, 1.0 } }), out.View());
    EXPECT_EQ(st.BadStencils, 27);
    for (std::size_t p = 0; p < grid.Values.size(); ++p)
    {
      EXPECT_EQ(out.Opacity[p], 0.f);
      EXPECT_EQ(out.Magnitude[p], 0.f);
    }
    std::vector<float> rgba(4 * 27, -1.f);
    vo::Shade(grid.Field, RampColours(0, 2, 3), {}, nullptr, rgba.data());
    for (float v : rgba)
    {
      EXPECT_EQ(v, 0.f);
    }
  }
}

// Spacings of 1e-200 and 1e200 are valid placements (A^-T is 1e200 or 1e-200 per axis):
// the determinant, 1e-600 or 1e600, is outside the double range, which made them
// "singular". In world units the contour (f_v = 1, r = 1 / |grad f|) has the profile
// alpha_v (1 - |i - 1|) along x, whatever the scale.
TEST(LevoyGradient, TinyAndHugeSpacingsAreValid)
{
  for (double h : { 1e-200, 1e200 })
  {
    Grid grid(3, 3, 3, Diagonal(h, h, h), [](int i, int, int) { return i; });
    const vo::GradientOperator op(grid.Field);
    ASSERT_TRUE(op.Valid()) << h;
    double g[3];
    ASSERT_TRUE(op.At(1, 1, 1, g));
    // A^-T = cof / det of the scaled matrix: three roundings (u_d each); the difference is 1.
    EXPECT_NEAR(g[0], 1.0 / h, 4 * DoubleEps / h);
    EXPECT_EQ(g[1], 0.0);
    EXPECT_EQ(g[2], 0.0);
    Outputs out(grid.Values.size());
    const auto st = vo::Classify(grid.Field, Iso({ { 1.0, 0.6, h } }), out.View());
    EXPECT_EQ(st.BadStencils, 0);
    for (int i = 0; i < 3; ++i)
    {
      const std::size_t p = grid.Index(i, 1, 1);
      // At f = f_v exactly alpha_v; one r away 0, or alpha_v (1 - 1 / (r g)) with
      // r g = 1 to 4 u_d, at most 0.6 x 4 u_d.
      EXPECT_NEAR(out.Opacity[p], i == 1 ? 0.6f : 0.0f, i == 1 ? 0.0 : 2.4 * DoubleEps) << h << " " << i;
      EXPECT_EQ(out.Magnitude[p], h < 1 ? FLT_MAX : static_cast<float>(1.0 / h)) << h;
      EXPECT_EQ(out.Normals[3 * p], 1.f) << h;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Isovalue contours

// Levoy's two |grad f| = 0 cases, and no 0/0 when r |grad f| underflows.
TEST(LevoyIsoValue, ZeroGradientCases)
{
  const vo::IsoValueContour c{ 0.25, 0.6, 2.0 };
  EXPECT_EQ(vo::IsoValueOpacity(c, 0.25, 0.0), 0.6);
  EXPECT_EQ(vo::IsoValueOpacity(c, 0.2500001, 0.0), 0.0);
  const vo::IsoValueContour thin{ 0.25, 0.6, 1e-300 };
  EXPECT_EQ(vo::IsoValueOpacity(thin, 0.25, 1e-300), 0.6); // r g = 0 in double
  EXPECT_EQ(vo::IsoValueOpacity(thin, 0.26, 1e-300), 0.0);
  const vo::IsoValueContour thick{ 0.25, 0.6, 1e300 };
  EXPECT_EQ(vo::IsoValueOpacity(thick, 1e30, 1e300), 0.6); // r g = inf: ratio 0
}

// f = f_v everywhere: alpha_v with zero gradient and normal, and finite ambient colours;
// f_v is given in double and the voxels in float: they compare at float precision.
TEST(LevoyIsoValue, ConstantAtTheIsoValueGivesItsOpacity)
{
  Grid grid(4, 3, 5, Diagonal(0.3, 0.7, 1.1), [](int, int, int) { return 0.1; });
  Outputs out(grid.Values.size());
  vo::Classify(grid.Field, Iso({ { 0.1, 0.35, 0.5 } }), out.View());
  std::vector<float> rgba(4 * grid.Values.size());
  vo::PhongSettings phong;
  phong.Lights.push_back({ { 1, -1, -1 }, { 1, 1, 1 } });
  vo::Shade(grid.Field, RampColours(0, 1, 11), phong, out.Opacity.data(), rgba.data());
  for (std::size_t p = 0; p < grid.Values.size(); ++p)
  {
    EXPECT_EQ(out.Opacity[p], 0.35f);
    EXPECT_EQ(out.Magnitude[p], 0.f);
    EXPECT_EQ(out.Normals[3 * p], 0.f);
    EXPECT_EQ(rgba[4 * p + 3], 0.35f);
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_TRUE(std::isfinite(rgba[4 * p + c]));
    }
  }
}

TEST(LevoyIsoValue, ConstantOffTheIsoValueGivesZero)
{
  const float f = std::nextafter(0.1f, 1.0f); // the closest voxel value that is not f_v
  Grid grid(4, 3, 5, Diagonal(0.3, 0.7, 1.1), [&](int, int, int) { return f; });
  Outputs out(grid.Values.size());
  vo::Classify(grid.Field, Iso({ { 0.1, 0.35, 1e6 } }), out.View());
  for (float a : out.Opacity)
  {
    EXPECT_EQ(a, 0.f);
  }
}

// A linear ramp f = a x gives the triangle alpha_v (1 - |f - f_v| / (r a)) of half-width
// r a around f_v, at every voxel including the borders. Grid values, the gradient (a,
// from exact differences and a dyadic spacing) and the distances are exact; the kernel
// rounds the ratio, 1 - ratio and the product (3 u_d, all quantities <= 1), the test's
// reference likewise (3 u_d), and the output is rounded to float (u_f alpha).
TEST(LevoyIsoValue, RampGivesTheExactTriangularProfile)
{
  const double h = 0.5, a = 0.25, fv = 2.0, r = 3.0, alphaV = 0.8;
  const int n = 33;
  Grid grid(n, 2, 3, Diagonal(h, 1, 1, { -1, 0, 0 }), [&](int i, int, int) { return a * h * i; });
  Outputs out(grid.Values.size());
  vo::Classify(grid.Field, Iso({ { fv, alphaV, r } }), out.View());
  int inside = 0;
  for (int i = 0; i < n; ++i)
  {
    const double f = a * h * i;
    const double want = alphaV * std::max(0.0, 1.0 - std::fabs(f - fv) / (r * a));
    for (int k = 0; k < 3; ++k)
    {
      const std::size_t p = grid.Index(i, 1, k);
      EXPECT_NEAR(out.Opacity[p], want, FloatEps * want + 6 * DoubleEps) << "i = " << i;
      EXPECT_EQ(out.Magnitude[p], static_cast<float>(a));
      if (std::fabs(f - fv) >= r * a)
      {
        EXPECT_EQ(out.Opacity[p], 0.f) << "outside the half-width, i = " << i;
      }
    }
    inside += want > 0;
  }
  EXPECT_EQ(out.Opacity[grid.Index(16, 0, 0)], static_cast<float>(alphaV)); // the peak, f = f_v
  EXPECT_EQ(inside, 11); // |f - f_v| < r a = 0.75 with f in steps of 0.125
}

// Several contours give 1 - prod(1 - alpha_n). The kernel accumulates A + alpha (1 - A):
// <= 3 roundings per contour of quantities <= 1; the test's product form: N roundings
// in the product and one in 1 - prod. Tolerance (4 N + 1) u_d, then u_f for float.
TEST(LevoyIsoValue, SeveralContoursCombineAsOneMinusProduct)
{
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial)
  {
    const int count = 1 + trial % 5;
    std::vector<vo::IsoValueContour> c;
    for (int n = 0; n < count; ++n)
    {
      c.push_back({ u(rng), u(rng), 0.05 + u(rng) });
    }
    const double f = u(rng), g = 2 * u(rng);
    double prod = 1.0;
    for (const auto& contour : c)
    {
      prod *= 1.0 - vo::IsoValueOpacity(contour, f, g);
    }
    const double got = vo::IsoValuesOpacity(c.data(), c.size(), f, g);
    EXPECT_NEAR(got, 1.0 - prod, (4 * count + 1) * DoubleEps);
    if (count == 1)
    {
      EXPECT_EQ(got, vo::IsoValueOpacity(c[0], f, g));
    }
  }

  // Through Classify, on a ramp crossing three contours (two of them overlapping).
  const double h = 0.5, a = 0.25;
  Grid grid(41, 2, 2, Diagonal(h, 1, 1), [&](int i, int, int) { return a * h * i; });
  const std::vector<vo::IsoValueContour> c = { { 1.0, 0.5, 2.0 }, { 1.25, 0.7, 1.0 }, { 4.0, 1.0, 0.5 } };
  Outputs out(grid.Values.size());
  vo::Classify(grid.Field, Iso(c), out.View());
  for (int i = 0; i < 41; ++i)
  {
    const double f = a * h * i;
    double prod = 1.0;
    for (const auto& contour : c)
    {
      prod *= 1.0 - contour.Opacity * std::max(0.0, 1.0 - std::fabs(f - contour.Value) / (contour.Thickness * a));
    }
    const double want = 1.0 - prod;
    EXPECT_NEAR(out.Opacity[grid.Index(i, 0, 1)], want, FloatEps * want + 25 * DoubleEps) << i;
  }
}

TEST(LevoyIsoValue, BadContoursAreReportedAndDropped)
{
  vo::Diagnostics d;
  using L = vo::Diagnostic::Level;
  const auto s = vo::Sanitize(Iso({ { 1.0, 0.5, 0.0 }, { 1.0, 0.5, -2.0 }, { 1.0, 0.5, NaN },
                                { NaN, 0.5, 1.0 }, { Inf, 0.5, 1.0 }, { 1.0, NaN, 1.0 },
                                { 1.0, 1.5, 1.0 }, { 2.0, -0.5, 1.0 }, { 1.0, 0.5, Inf } }),
    &d);
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 0"));
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 1"));
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 2"));
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 3"));
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 4"));
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 5"));
  EXPECT_TRUE(HasMessage(d, L::Warning, "Isovalue 6"));
  EXPECT_TRUE(HasMessage(d, L::Warning, "Isovalue 7"));
  EXPECT_TRUE(HasMessage(d, L::Error, "Isovalue 8"));
  ASSERT_EQ(s.IsoValues.size(), 2u);
  EXPECT_EQ(s.IsoValues[0].Opacity, 1.0);
  EXPECT_EQ(s.IsoValues[1].Opacity, 0.0);

  vo::Diagnostics none;
  vo::Sanitize(Iso({}), &none);
  EXPECT_TRUE(HasMessage(none, L::Warning, "opacity is 0 everywhere"));

  // Classify applies the same rules: only the valid contour shows.
  Grid grid(9, 2, 2, Diagonal(1, 1, 1), [](int i, int, int) { return i; });
  Outputs bad(grid.Values.size()), good(grid.Values.size());
  vo::Classify(grid.Field, Iso({ { 4.0, 0.5, -1.0 }, { 4.0, 0.5, 2.0 }, { 4.0, NaN, 2.0 } }), bad.View());
  vo::Classify(grid.Field, Iso({ { 4.0, 0.5, 2.0 } }), good.View());
  EXPECT_EQ(bad.Opacity, good.Opacity);
}

// ---------------------------------------------------------------------------------------
// Region boundaries

// A ramp f = a x through tissues (1, 0.2), (2, 0.8), (3, 0.4) with scale s: the opacity
// is s a times the piecewise-linear blend of the tissue opacities, 0 outside [1, 3],
// clamped at 1. Kernel and reference each round about 6 times (blend, product, scale):
// 12 u_d, then u_f.
TEST(LevoyRegions, PiecewiseProfileScaledByTheGradient)
{
  const double h = 0.25, a = 0.5;
  const int n = 33; // f from 0 to 4 in steps of 0.125
  Grid grid(n, 2, 2, Diagonal(h, 1, 1), [&](int i, int, int) { return a * h * i; });
  const std::vector<vo::TissueValue> t = { { 1.0, 0.2 }, { 2.0, 0.8 }, { 3.0, 0.4 } };
  for (double scale : { 1.0, 0.5, 3.0 })
  {
    Outputs out(grid.Values.size());
    vo::Classify(grid.Field, Regions(t, scale), out.View());
    for (int i = 0; i < n; ++i)
    {
      const double f = a * h * i;
      double blend = 0.0;
      if (f >= 1.0 && f <= 2.0)
      {
        blend = 0.8 * (f - 1.0) + 0.2 * (2.0 - f);
      }
      else if (f > 2.0 && f <= 3.0)
      {
        blend = 0.4 * (f - 2.0) + 0.8 * (3.0 - f);
      }
      const double want = std::min(1.0, scale * a * blend);
      EXPECT_NEAR(out.Opacity[grid.Index(i, 1, 1)], want, FloatEps * want + 12 * DoubleEps)
        << "scale " << scale << " f " << f;
    }
    // At the tissue values exactly: s a alpha_vn (clamped).
    EXPECT_EQ(out.Opacity[grid.Index(16, 0, 0)], static_cast<float>(std::min(1.0, scale * a * 0.8)));
    EXPECT_EQ(out.Opacity[grid.Index(7, 0, 0)], 0.f); // f = 0.875 < f_v1
    EXPECT_EQ(out.Opacity[grid.Index(25, 0, 0)], 0.f); // f = 3.125 > f_vN
  }
  // No gradient, no boundary: a constant field inside a tissue interval gives 0.
  Grid flat(3, 3, 3, Diagonal(1, 1, 1), [](int, int, int) { return 1.5; });
  Outputs out(27);
  vo::Classify(flat.Field, Regions(t, 1.0), out.View());
  for (float v : out.Opacity)
  {
    EXPECT_EQ(v, 0.f);
  }
}

TEST(LevoyRegions, BadTissuesAreReported)
{
  using L = vo::Diagnostic::Level;
  struct Case
  {
    std::vector<vo::TissueValue> Tissues;
    double Scale;
    L Level;
    const char* Fragment;
    bool Usable;
  };
  const std::vector<Case> cases = {
    { { { 2, 0.5 }, { 1, 0.5 } }, 1, L::Error, "strictly increasing", false },
    { { { 1, 0.5 }, { 1, 0.5 } }, 1, L::Error, "strictly increasing", false },
    { { { 1, 0.5 }, { 1.00000001, 0.5 } }, 1, L::Error, "float precision", false },
    { { { 1, 0.5 }, { NaN, 0.5 } }, 1, L::Error, "not finite", false },
    { { { 1, NaN }, { 2, 0.5 } }, 1, L::Error, "opacity NaN", false },
    { { { 1, 0.5 } }, 1, L::Warning, "at least two tissues", false },
    { {}, 1, L::Warning, "at least two tissues", false },
    { { { 1, 1.5 }, { 2, -1 } }, 1, L::Warning, "outside [0, 1]", true },
    { { { 1, 0.5 }, { 2, 0.5 } }, NaN, L::Error, "GradientScale", true },
    { { { 1, 0.5 }, { 2, 0.5 } }, -1, L::Error, "GradientScale", true },
  };
  for (const Case& c : cases)
  {
    vo::Diagnostics d;
    const auto s = vo::Sanitize(Regions(c.Tissues, c.Scale), &d);
    EXPECT_TRUE(HasMessage(d, c.Level, c.Fragment)) << c.Fragment;
    EXPECT_EQ(s.Regions.Tissues.size() >= 2, c.Usable) << c.Fragment;
    EXPECT_TRUE(std::isfinite(s.Regions.GradientScale) && s.Regions.GradientScale >= 0);
    for (const auto& t : s.Regions.Tissues)
    {
      EXPECT_TRUE(t.Opacity >= 0 && t.Opacity <= 1);
    }
    Grid grid(5, 2, 2, Diagonal(1, 1, 1), [](int i, int, int) { return 0.5 * i; });
    Outputs out(grid.Values.size());
    vo::Classify(grid.Field, Regions(c.Tissues, c.Scale), out.View());
    EXPECT_TRUE(AllFinite(out.Opacity));
    if (!c.Usable)
    {
      for (float v : out.Opacity)
      {
        EXPECT_EQ(v, 0.f) << c.Fragment;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Bad voxels

// A non-finite voxel p enters the stencils of p and of its axis neighbours only. Those
// get exactly the defined zero output (opacity, gradient magnitude, normal, RGBA); every
// other voxel is bit-for-bit what it is without the bad value. Interior, face, edge and
// corner positions, NaN and both infinities, on a rotated anisotropic grid.
TEST(LevoyBadVoxels, AffectOnlyTheirStencil)
{
  const int nx = 7, ny = 6, nz = 5;
  const double s[3] = { 0.5, 0.8, 1.3 };
  const vo::Mat4 i2w = RotatedAnisotropic(s, { 1, 2, 3 });
  auto smooth = [](int i, int j, int k) { return std::sin(0.7 * i) + 0.3 * j * j - 0.2 * k * i + 1.5; };
  Grid clean(nx, ny, nz, i2w, smooth);
  const auto settings = Iso({ { 1.5, 0.7, 1.2 }, { 2.5, 0.4, 0.8 } });
  const std::size_t n = clean.Values.size();
  vo::PhongSettings phong;
  phong.Lights.push_back({ { 0.2, -1, -0.5 }, { 1, 0.9, 0.8 } });
  phong.DepthCueing = true;
  phong.DepthCueSlope = 0.1;
  const vo::ColourTable colours = RampColours(0, 5, 64);
  Outputs ref(n);
  vo::Classify(clean.Field, settings, ref.View());
  std::vector<float> refRgba(4 * n);
  vo::Shade(clean.Field, colours, phong, ref.Opacity.data(), refRgba.data());

  const std::vector<std::array<int, 3>> positions = { { 3, 2, 2 }, { 0, 3, 2 }, { 6, 5, 1 }, { 0, 0, 0 }, { 6, 5, 4 } };
  for (const auto& bad : positions)
  {
    for (double value : { NaN, Inf, -Inf })
    {
      Grid grid(nx, ny, nz, i2w, smooth);
      grid.Values[grid.Index(bad[0], bad[1], bad[2])] = static_cast<float>(value);
      Outputs out(n);
      const auto st = vo::Classify(grid.Field, settings, out.View());
      std::vector<float> rgba(4 * n);
      const auto shadeStats = vo::Shade(grid.Field, colours, phong, out.Opacity.data(), rgba.data());
      std::int64_t affected = 0;
      for (int k = 0; k < nz; ++k)
      {
        for (int j = 0; j < ny; ++j)
        {
          for (int i = 0; i < nx; ++i)
          {
            const int dist = std::abs(i - bad[0]) + std::abs(j - bad[1]) + std::abs(k - bad[2]);
            const bool onAxis = (i != bad[0]) + (j != bad[1]) + (k != bad[2]) <= 1;
            const bool inStencil = dist == 0 || (dist == 1 && onAxis);
            const std::size_t p = grid.Index(i, j, k);
            if (inStencil)
            {
              ++affected;
              EXPECT_EQ(out.Opacity[p], 0.f);
              EXPECT_EQ(out.Magnitude[p], 0.f);
              for (int c = 0; c < 3; ++c)
              {
                EXPECT_EQ(out.Normals[3 * p + c], 0.f);
              }
              for (int c = 0; c < 4; ++c)
              {
                EXPECT_EQ(rgba[4 * p + c], 0.f);
              }
            }
            else
            {
              EXPECT_EQ(0, std::memcmp(&out.Opacity[p], &ref.Opacity[p], sizeof(float)));
              EXPECT_EQ(0, std::memcmp(&out.Magnitude[p], &ref.Magnitude[p], sizeof(float)));
              EXPECT_EQ(0, std::memcmp(&out.Normals[3 * p], &ref.Normals[3 * p], 3 * sizeof(float)));
              EXPECT_EQ(0, std::memcmp(&rgba[4 * p], &refRgba[4 * p], 4 * sizeof(float)));
            }
          }
        }
      }
      EXPECT_EQ(st.BadStencils, affected);
      EXPECT_EQ(shadeStats.BadStencils, affected);
      EXPECT_TRUE(AllFinite(out.Opacity) && AllFinite(out.Magnitude) && AllFinite(out.Normals) &&
        AllFinite(rgba));
    }
  }
}

// ---------------------------------------------------------------------------------------
// Shading

// Where grad f = 0 there is no normal: ambient only, C = ka c, whatever the lights.
TEST(LevoyShading, ZeroGradientIsAmbientOnly)
{
  Grid grid(3, 4, 2, Diagonal(1, 2, 3), [](int, int, int) { return 0.5; });
  vo::PhongSettings phong;
  phong.Ambient = 0.3;
  phong.Diffuse = 0.9;
  phong.Specular = 1.0;
  phong.Lights = { { { 0, 0, -1 }, { 1, 1, 1 } }, { { 1, 1, 1 }, { 2, 2, 2 } } };
  phong.DepthCueing = true;
  phong.DepthCueSlope = 0.5;
  const vo::ColourTable colours = RampColours(0, 1, 3); // f = 0.5 hits entry 1 exactly
  std::vector<float> rgba(4 * grid.Values.size());
  vo::Shade(grid.Field, colours, phong, nullptr, rgba.data());
  for (std::size_t p = 0; p < grid.Values.size(); ++p)
  {
    EXPECT_EQ(rgba[4 * p + 0], static_cast<float>(0.3 * 0.5));
    EXPECT_EQ(rgba[4 * p + 1], static_cast<float>(0.3 * 0.25));
    EXPECT_EQ(rgba[4 * p + 2], static_cast<float>(0.3 * 0.5));
    EXPECT_EQ(rgba[4 * p + 3], 1.f); // no opacity given: opaque
  }
}

// The Phong formula on a ramp whose normal is known exactly, for lights on the lit side,
// grazing, behind, and straight behind the volume (L = -V, no half vector). The kernel
// and the reference round differently in double (a few tens of u_d on values <= 4, pow
// amplifying the error of N.H by the exponent n = 20: 20 * 8 u_d) and the output is
// rounded to float: u_f |C| + 512 u_d.
TEST(LevoyShading, PhongClosedForm)
{
  // f = 0.5 x + 0.25 y: grad f = (0.5, 0.25, 0), exact.
  Grid grid(4, 4, 4, Diagonal(1, 1, 1), [](int i, int j, int) { return 0.5 * i + 0.25 * j; });
  const double gl = std::sqrt(0.5 * 0.5 + 0.25 * 0.25);
  const vo::Vec3 gradN{ 0.5 / gl, 0.25 / gl, 0 };
  const vo::ColourTable colours = RampColours(0, 2.25, 10); // f in [0, 2.25]
  const std::vector<vo::Vec3> lightDirs = { { -1, 0, -1 }, { -1, -0.5, 0 }, { 1, 0, -1 }, { 0, 0, 1 }, { 0, 1, 0 }, { 0.3, 0, 1 } };
  for (bool twoSided : { true, false })
  {
    for (const vo::Vec3& ld : lightDirs)
    {
      vo::PhongSettings phong;
      phong.Ambient = 0.15;
      phong.Diffuse = 0.6;
      phong.Specular = 0.5;
      phong.SpecularPower = 20;
      phong.ViewDirection = { -0.3, 0, -1 }; // eye towards +z and +x: N.V > 0 for two-sided
      phong.TwoSided = twoSided;
      phong.Lights = { { ld, { 1.0, 0.5, 0.25 } } };
      std::vector<float> rgba(4 * grid.Values.size());
      vo::Shade(grid.Field, colours, phong, nullptr, rgba.data());

      const vo::Vec3 v = (-1.0 / vo::Length(phong.ViewDirection)) * phong.ViewDirection;
      const vo::Vec3 l = (-1.0 / vo::Length(ld)) * ld;
      vo::Vec3 nrm = gradN;
      if (!twoSided || vo::Dot(nrm, v) < 0)
      {
        nrm = -1.0 * nrm;
      }
      const vo::Vec3 hsum = l + v;
      const double hl = vo::Length(hsum);
      const double nl = vo::Dot(nrm, l);
      const double nh = hl > 1e-8 ? vo::Dot(nrm, (1.0 / hl) * hsum) : 0.0;
      for (std::size_t p = 0; p < grid.Values.size(); ++p)
      {
        double c[3];
        colours.Lookup(grid.Values[p], c);
        for (int ch = 0; ch < 3; ++ch)
        {
          double want = 0.15 * c[ch];
          if (nl > 0)
          {
            want += phong.Lights[0].Intensity[ch] *
              (0.6 * nl * c[ch] + (nh > 0 ? 0.5 * std::pow(nh, 20.0) : 0.0));
          }
          EXPECT_NEAR(rgba[4 * p + ch], want, FloatEps * want + 512 * DoubleEps)
            << "light (" << ld.x << ", " << ld.y << ", " << ld.z << ") two-sided " << twoSided;
          EXPECT_TRUE(std::isfinite(rgba[4 * p + ch]));
        }
      }
    }
  }
}

// Two-sided lighting faces the normal towards the eye: f and -f shade alike.
TEST(LevoyShading, TwoSidedLightingIgnoresTheGradientSign)
{
  auto f = [](int i, int j, int k) { return 0.25 * i - 0.5 * j + 0.125 * k * k; };
  Grid up(5, 5, 5, Diagonal(1, 1, 1), f);
  Grid down(5, 5, 5, Diagonal(1, 1, 1), [&](int i, int j, int k) { return 4.0 - f(i, j, k); });
  std::vector<float> rgbaUp(4 * 125), rgbaDown(4 * 125);
  vo::PhongSettings phong;
  phong.Lights = { { { 0.3, 0.2, -1 }, { 1, 1, 1 } } };
  // Constant colour so that only the normals can differ.
  const vo::ColourTable grey(0, 1, { 0.5f, 0.5f, 0.5f });
  vo::Shade(up.Field, grey, phong, nullptr, rgbaUp.data());
  vo::Shade(down.Field, grey, phong, nullptr, rgbaDown.data());
  // All values are dyadic, so 4 - f is exact, the gradients are exact negatives and the
  // normals, once faced towards the eye, are identical (no voxel has N.V = 0 here).
  EXPECT_EQ(rgbaUp, rgbaDown);
}

// Depth cueing divides diffuse and specular by k1 + k2 d, d the distance along the view
// direction from the volume's front; ambient is not cued. Viewing along -x on a grid
// with spacing 0.5 puts voxel i at depth 0.5 (nx - 1 - i).
TEST(LevoyShading, DepthCueing)
{
  const int nx = 6;
  Grid grid(nx, 2, 2, Diagonal(0.5, 1, 1), [](int, int j, int) { return 0.5 * j; }); // grad along +y
  vo::PhongSettings phong;
  phong.Ambient = 0.1;
  phong.Diffuse = 0.8;
  phong.Specular = 0.0;
  phong.ViewDirection = { -1, 0, 0 };
  phong.Lights = { { { 0, -1, 0 }, { 1, 1, 1 } } }; // light travelling along -y: N.L = 1
  phong.DepthCueing = true;
  phong.DepthCueConstant = 0.5;
  phong.DepthCueSlope = 0.25;
  const vo::ColourTable white(0, 1, { 1.f, 1.f, 1.f });
  std::vector<float> rgba(4 * grid.Values.size());
  vo::Shade(grid.Field, white, phong, nullptr, rgba.data());
  for (int i = 0; i < nx; ++i)
  {
    const double d = 0.5 * (nx - 1 - i);
    const double want = 0.1 + 0.8 / (0.5 + 0.25 * d);
    EXPECT_NEAR(rgba[4 * grid.Index(i, 1, 0)], want, FloatEps * want + 16 * DoubleEps) << i;
  }
}

TEST(LevoyShading, ColourTableInterpolatesAndClamps)
{
  const vo::ColourTable t(10.0, 20.0, { 0.f, 0.f, 0.f, 1.f, 0.5f, 0.25f, NAN, -1.f, 4.f });
  double c[3];
  t.Lookup(15.0, c); // entry 1 exactly
  EXPECT_EQ(c[0], 1.0);
  EXPECT_EQ(c[1], 0.5);
  EXPECT_EQ(c[2], 0.25);
  t.Lookup(12.5, c);
  EXPECT_DOUBLE_EQ(c[0], 0.5);
  t.Lookup(-1e30, c); // clamped below
  EXPECT_EQ(c[0], 0.0);
  t.Lookup(1e30, c); // clamped above: the last entry, NaN and negative stored as 0
  EXPECT_EQ(c[0], 0.0);
  EXPECT_EQ(c[1], 0.0);
  EXPECT_EQ(c[2], 4.0);
  t.Lookup(20.0, c);
  EXPECT_EQ(c[2], 4.0);
  // Integer data with one entry per integer value is looked up exactly.
  std::vector<float> rgb;
  for (int v = -5; v <= 5; ++v)
  {
    rgb.insert(rgb.end(), { 0.1f * v + 0.5f, 0.f, 0.f });
  }
  const vo::ColourTable exact(-5, 5, rgb);
  for (int v = -5; v <= 5; ++v)
  {
    exact.Lookup(v, c);
    EXPECT_EQ(c[0], static_cast<double>(0.1f * v + 0.5f));
  }
  const vo::ColourTable single(3, 3, { 0.2f, 0.4f, 0.6f });
  single.Lookup(100, c);
  EXPECT_EQ(c[1], static_cast<double>(0.4f));
}

TEST(LevoyShading, OpacityIsClampedAndNaNIsTransparent)
{
  Grid grid(4, 1, 1, Diagonal(1, 1, 1), [](int, int, int) { return 0.0; });
  const std::vector<float> opacity = { NAN, 2.f, -1.f, 0.25f };
  std::vector<float> rgba(16);
  vo::Shade(grid.Field, vo::ColourTable(0, 1, { 1.f, 1.f, 1.f }), {}, opacity.data(), rgba.data());
  EXPECT_EQ(rgba[3], 0.f);
  EXPECT_EQ(rgba[7], 1.f);
  EXPECT_EQ(rgba[11], 0.f);
  EXPECT_EQ(rgba[15], 0.25f);
}

TEST(LevoyShading, BadParametersAreReported)
{
  using L = vo::Diagnostic::Level;
  vo::PhongSettings p;
  p.Ambient = NaN;
  p.Diffuse = -1;
  p.Specular = Inf;
  p.SpecularPower = NaN;
  p.ViewDirection = { 0, 0, 0 };
  p.Lights = { { { 0, 0, 0 }, { 1, 1, 1 } }, { { 1, 0, 0 }, { NaN, 1, 1 } }, { { 1, 0, 0 }, { 1, 1, 1 } } };
  p.DepthCueing = true;
  p.DepthCueConstant = 0;
  vo::Diagnostics d;
  const auto s = vo::Sanitize(p, &d);
  for (const char* what : { "Ambient", "Diffuse", "Specular ", "SpecularPower", "view direction",
         "Light 0", "Light 1", "Depth cueing" })
  {
    EXPECT_TRUE(HasMessage(d, L::Error, what)) << what;
  }
  EXPECT_EQ(s.Ambient, 0.1);
  EXPECT_EQ(s.Diffuse, 0.7);
  EXPECT_EQ(s.Specular, 0.2);
  EXPECT_EQ(s.SpecularPower, 10.0);
  EXPECT_EQ(s.Lights.size(), 1u);
  EXPECT_EQ(s.DepthCueConstant, 1.0);
  // Shading with the raw parameters uses the same substitutes and stays finite.
  Grid grid(4, 4, 4, Diagonal(1, 1, 1), [](int i, int j, int k) { return 0.1 * i + 0.2 * j - 0.3 * k; });
  std::vector<float> rgba(4 * 64);
  vo::Shade(grid.Field, RampColours(-1, 1, 8), p, nullptr, rgba.data());
  EXPECT_TRUE(AllFinite(rgba));
}

// ---------------------------------------------------------------------------------------
// Finite inputs at the ends of the double range: outputs finite, >= 0, and the limit

namespace
{
bool AllFiniteNonNegative(const std::vector<float>& v)
{
  for (float x : v)
  {
    if (!(std::isfinite(x) && x >= 0.0f))
    {
      return false;
    }
  }
  return true;
}
}

// A gradient beyond the double range from finite values (f = 1e10 i on a spacing of
// 1e-300: |grad f| = 1e310) was called a bad stencil and zeroed. Its stored magnitude
// saturates at FLT_MAX, the normal is +x, the opacity follows Levoy's profile with
// r |grad f| = 2e-300 x 1e310 = 2e10, and the colour is that of the same normal at an
// ordinary scale.
TEST(LevoyGradient, BeyondTheDoubleRangeKeepsItsDirectionAndProfile)
{
  Grid grid(3, 3, 3, Diagonal(1e-300, 1, 1), [](int i, int, int) { return 1e10 * i; });
  Outputs out(grid.Values.size());
  const auto st = vo::Classify(grid.Field, Iso({ { 1e10, 0.8, 2e-300 } }), out.View());
  EXPECT_EQ(st.BadStencils, 0);
  for (int i = 0; i < 3; ++i)
  {
    const std::size_t p = grid.Index(i, 1, 1);
    EXPECT_EQ(out.Magnitude[p], FLT_MAX) << i;
    EXPECT_EQ(out.Normals[3 * p], 1.f) << i;
    EXPECT_EQ(out.Normals[3 * p + 1], 0.f) << i;
    // 0.8 (1 - 1e10 / 2e10) = 0.4 off the contour (wide products: a few u_d), 0.8 on it.
    EXPECT_NEAR(out.Opacity[p], i == 1 ? 0.8f : 0.4f, i == 1 ? 0.0 : FloatEps) << i;
  }
  // Region boundaries: s |grad f| blend with s = 1e-310 (subnormal, relative precision
  // 5e-15) and |grad f| = 1e310: the blend itself, 0.2 + 0.4 f / 4e10.
  Outputs regions(grid.Values.size());
  vo::Classify(grid.Field, Regions({ { 0, 0.2 }, { 4e10, 0.6 } }, 1e-310), regions.View());
  for (int i = 0; i < 3; ++i)
  {
    const double want = 0.2 + 0.4 * (1e10 * i) / 4e10;
    EXPECT_NEAR(regions.Opacity[grid.Index(i, 1, 1)], want, (FloatEps + 1e-13) * want) << i;
  }
  // Shading uses the normal only: the same colours as f = i at spacing 1.
  Grid ordinary(3, 3, 3, Diagonal(1, 1, 1), [](int i, int, int) { return i; });
  vo::PhongSettings phong;
  phong.Lights = { { { -1, -0.5, -1 }, { 1, 1, 1 } } };
  const vo::ColourTable grey(0, 1, { 0.5f, 0.5f, 0.5f });
  std::vector<float> a(4 * grid.Values.size()), b(a.size());
  EXPECT_EQ(vo::Shade(grid.Field, grey, phong, nullptr, a.data()).BadStencils, 0);
  vo::Shade(ordinary.Field, grey, phong, nullptr, b.data());
  EXPECT_EQ(a, b);
  EXPECT_GT(a[0], 0.5f * 0.1f); // lit: more than the ambient term
}

// |grad f| beyond 1.8e19 (its square overflows float) and beyond FLT_MAX: gradients are
// taken in double, the stored magnitude saturates at FLT_MAX where the true value
// exceeds it, normals stay unit vectors, opacity and colour finite and >= 0.
TEST(LevoyGradient, HugeGradientsSaturateTheStoredMagnitude)
{
  // f = 1e38 (i + j + k) / 8 rounded to float: every axis difference about 1.25e37 in
  // the interior, 1e38 x 3 / 8 = 3.75e37 at most; |grad f| = sqrt(3) x 1.25e37 < FLT_MAX.
  // With spacing 1e-3 the gradient is 1e3 times larger, beyond FLT_MAX.
  for (double h : { 1.0, 1e-3 })
  {
    Grid grid(4, 4, 4, Diagonal(h, h, h), [](int i, int j, int k) { return 1.25e37 * (i + j + k); });
    Outputs out(grid.Values.size());
    vo::Classify(grid.Field, Iso({ { 1e38, 0.5, 1.0 } }), out.View());
    for (std::size_t p = 0; p < grid.Values.size(); ++p)
    {
      // Each float difference is 1.25e37 to u_f; the magnitude sqrt(3) 1.25e37 / h.
      const double want = std::sqrt(3.0) * 1.25e37 / h;
      if (want > FLT_MAX)
      {
        EXPECT_EQ(out.Magnitude[p], FLT_MAX) << p;
      }
      else
      {
        EXPECT_NEAR(out.Magnitude[p], want, 4 * FloatEps * want) << p;
      }
      const double len = std::sqrt(std::pow(out.Normals[3 * p], 2) +
        std::pow(out.Normals[3 * p + 1], 2) + std::pow(out.Normals[3 * p + 2], 2));
      EXPECT_NEAR(len, 1.0, 4 * FloatEps) << p;
      EXPECT_TRUE(std::isfinite(out.Opacity[p]) && out.Opacity[p] >= 0.f) << p;
    }
    vo::PhongSettings phong;
    std::vector<float> rgba(4 * grid.Values.size());
    vo::Shade(grid.Field, RampColours(0, 1.25e38, 8), phong, nullptr, rgba.data());
    EXPECT_TRUE(AllFiniteNonNegative(rgba));
  }
}

// Depth cueing C = ka c + (kd c N.L) / (k1 + k2 d). As k1 -> 0 with k2 > 0 the limit is
// ka c + kd c N.L / (k2 d) where d > 0, and +inf (saturated: FLT_MAX) at d = 0 where the
// voxel is lit and c > 0; a colour channel c = 0 stays 0 (no inf * 0). The volume and
// view are chosen so that the rounding of the old d = d0 + di i + dj j + dk k is
// negative at the front corner (asserted below), which with a tiny k1 gave a negative
// denominator and huge negative colours; k1 = 4.9e-324 gave 1/k1 = inf and NaN.
TEST(LevoyShading, TinyDepthCueConstantGivesTheLimit)
{
  const int n[3] = { 5, 5, 3 };
  const double h[3] = { 0.1, 1.1, 0.3 };
  Grid grid(n[0], n[1], n[2], Diagonal(h[0], h[1], h[2]),
    [&](int i, int j, int k) { return h[0] * i + 2 * h[1] * j + 3 * h[2] * k; });
  vo::PhongSettings phong;
  phong.Ambient = 0.0; // C is then the cued diffuse term alone
  phong.Diffuse = 0.7;
  phong.Specular = 0.0;
  phong.ViewDirection = { -7, -5, -7 };
  phong.Lights = { { { -7, -5, -7 }, { 1, 1, 1 } } }; // a headlight: N.L > 0 (two-sided)
  const vo::ColourTable colour(0, 1, { 1.f, 0.5f, 0.f });

  // The old depth at the front corner (every d_a < 0, so the corner is (n - 1)): negative.
  const double norm = std::sqrt(49.0 + 25.0 + 49.0);
  const double da[3] = { -7 / norm * h[0], -5 / norm * h[1], -7 / norm * h[2] };
  const double ni = n[0] - 1.0, nj = n[1] - 1.0, nk = n[2] - 1.0;
  const double d0 = -(std::fmin(0.0, da[0] * ni) + std::fmin(0.0, da[1] * nj) + std::fmin(0.0, da[2] * nk));
  ASSERT_LT(d0 + da[0] * ni + da[1] * nj + da[2] * nk, 0.0) << "not the adversarial case";

  std::vector<float> uncued(4 * grid.Values.size());
  vo::Shade(grid.Field, colour, phong, nullptr, uncued.data());
  const double k2 = 0.25;
  // 1e-50: the plain double path; 1e-300 and 4.9e-324: wide exponents.
  for (double k1 : { 1e-50, 1e-300, 4.9e-324 })
  {
    phong.DepthCueing = true;
    phong.DepthCueConstant = k1;
    phong.DepthCueSlope = k2;
    vo::Diagnostics messages;
    vo::Sanitize(phong, &messages);
    EXPECT_TRUE(messages.empty()) << "k1 " << k1 << " is valid";
    std::vector<float> rgba(4 * grid.Values.size());
    vo::Shade(grid.Field, colour, phong, nullptr, rgba.data());
    EXPECT_TRUE(AllFiniteNonNegative(rgba)) << k1;
    for (int k = 0; k < n[2]; ++k)
    {
      for (int j = 0; j < n[1]; ++j)
      {
        for (int i = 0; i < n[0]; ++i)
        {
          const std::size_t p = grid.Index(i, j, k);
          // Exact depth from the front corner (n - 1): a sum of non-negative terms.
          const double d = -da[0] * (n[0] - 1 - i) - da[1] * (n[1] - 1 - j) - da[2] * (n[2] - 1 - k);
          EXPECT_EQ(rgba[4 * p + 2], 0.f) << "c = 0 stays 0, k1 " << k1;
          for (int ch = 0; ch < 2; ++ch)
          {
            if (d == 0.0)
            {
              EXPECT_EQ(rgba[4 * p + ch], FLT_MAX) << "the front corner saturates, k1 " << k1;
              continue;
            }
            // The limit from the uncued colour U = kd c N.L (rounded to float once,
            // u_f): U / (k2 d), with k1 <= 1e-50 below k2 d u_d (d >= 0.03 here); the
            // kernel rounds once more to float (u_f), plus a few u_d of double work.
            const double want = uncued[4 * p + ch] / (k2 * d);
            EXPECT_NEAR(rgba[4 * p + ch], want, (2 * FloatEps + 16 * DoubleEps) * want)
              << "k1 " << k1 << " at " << i << " " << j << " " << k;
          }
        }
      }
    }
  }
}

// Two lights whose finite intensities add past DBL_MAX (kd = 1): the sum of I_l kd c N.L is
// beyond float, so the lit channels saturate at FLT_MAX; a channel with c = 0 is 0 (it
// was inf * 0 = NaN). Divided by a depth cue constant of 1e300 the true value is finite
// again, ka c + 2e8 kd c N.L, and must come out (not inf / inf, not 0).
TEST(LevoyShading, IntensitiesAddingPastTheDoubleRange)
{
  Grid grid(6, 2, 2, Diagonal(0.5, 1, 1), [](int, int j, int) { return 0.5 * j; }); // grad +y
  vo::PhongSettings phong;
  phong.Ambient = 0.1;
  phong.Diffuse = 1.0;
  phong.Specular = 0.0;
  phong.ViewDirection = { -1, 0, 0 };
  phong.Lights = { { { 0, -1, 0 }, { 1e308, 1e308, 1e308 } },
    { { 0, -1, 0 }, { 1e308, 1e308, 1e308 } } }; // travelling along -y: N.L = 1
  const vo::ColourTable colour(0, 1, { 1.f, 0.5f, 0.f });
  std::vector<float> rgba(4 * grid.Values.size());
  vo::Shade(grid.Field, colour, phong, nullptr, rgba.data());
  EXPECT_TRUE(AllFiniteNonNegative(rgba));
  for (std::size_t p = 0; p < grid.Values.size(); ++p)
  {
    EXPECT_EQ(rgba[4 * p + 0], FLT_MAX) << p;
    EXPECT_EQ(rgba[4 * p + 1], FLT_MAX) << p;
    EXPECT_EQ(rgba[4 * p + 2], 0.f) << p;
  }
  phong.DepthCueing = true;
  phong.DepthCueConstant = 1e300;
  phong.DepthCueSlope = 0.0;
  vo::Shade(grid.Field, colour, phong, nullptr, rgba.data());
  for (std::size_t p = 0; p < grid.Values.size(); ++p)
  {
    for (int ch = 0; ch < 3; ++ch)
    {
      const double c = ch == 0 ? 1.0 : (ch == 1 ? 0.5 : 0.0);
      // 2 (1e308 / 1e300) is exact to u_d; the kernel's few wide operations add a few
      // u_d, the final rounding to float u_f.
      const double want = 0.1 * c + 2 * (1e308 / 1e300) * c;
      EXPECT_NEAR(rgba[4 * p + ch], want, (FloatEps + 16 * DoubleEps) * want) << p << " " << ch;
    }
  }
}

// A spacing of 1e308 along the view: d = 1e308 (n - 1 - i) overflowed in the old
// d0 + di i, which made the cue 1 / inf = 0 where the true denominator
// k1 + 1e-300 d = 1 + 1e8 (n - 1 - i) is finite. (The placement is valid: the
// determinant 1e308 x 1e-308 x 1 is finite and non-zero.)
TEST(LevoyShading, HugeSpacingAlongTheViewKeepsTheDepthCue)
{
  const int nx = 5;
  Grid grid(nx, 2, 2, Diagonal(1e308, 1e-308, 1), [](int, int j, int) { return 0.5 * j; });
  vo::PhongSettings phong;
  phong.Ambient = 0.0;
  phong.Diffuse = 0.7;
  phong.Specular = 0.0;
  phong.ViewDirection = { -1, 0, 0 };
  phong.Lights = { { { 0, -1, 0 }, { 1, 1, 1 } } }; // N.L = 1 (grad along +y)
  phong.DepthCueing = true;
  phong.DepthCueConstant = 1.0;
  phong.DepthCueSlope = 1e-300;
  const vo::ColourTable white(0, 1, { 1.f, 1.f, 1.f });
  std::vector<float> rgba(4 * grid.Values.size());
  const vo::LevoyStats stats = vo::Shade(grid.Field, white, phong, nullptr, rgba.data());
  EXPECT_EQ(stats.BadStencils, 0);
  EXPECT_TRUE(AllFiniteNonNegative(rgba));
  for (int i = 0; i < nx; ++i)
  {
    // 1e-300 x 1e308 = 1e8 to u_d; a few u_d of wide work, the float rounding u_f.
    const double want = 0.7 / (1.0 + 1e-300 * 1e308 * (nx - 1 - i));
    EXPECT_NEAR(rgba[4 * grid.Index(i, 1, 0)], want, (FloatEps + 16 * DoubleEps) * want) << i;
  }
}

// The wide path computes what the plain path does: intensities and both depth cue
// constants scaled by 1e100 (past the plain path's bounds) leave every colour the same
// up to the rounding of each to float (u_f each) and a few u_d of double work.
TEST(LevoyShading, WidePathAgreesWithThePlainPath)
{
  const double s[3] = { 0.7, 1.3, 0.9 };
  Grid grid(7, 6, 5, RotatedAnisotropic(s, { 0.3, -1, 2 }), [](int i, int j, int k) {
    return std::sin(0.5 * i) * std::cos(0.3 * j) + 0.1 * k * k;
  });
  vo::PhongSettings phong;
  phong.Specular = 0.4;
  phong.SpecularPower = 12;
  phong.ViewDirection = { 0.2, -0.5, -1 };
  phong.Lights = { { { 1, -1, -1 }, { 0.8, 0.7, 0.6 } }, { { -0.3, 0.2, -1 }, { 0.5, 0.5, 0.9 } } };
  phong.DepthCueing = true;
  phong.DepthCueConstant = 0.75;
  phong.DepthCueSlope = 0.2;
  const vo::ColourTable colours = RampColours(-1.5, 3.0, 64);
  std::vector<float> plain(4 * grid.Values.size()), wide(plain.size());
  vo::Shade(grid.Field, colours, phong, nullptr, plain.data());
  for (auto& l : phong.Lights)
  {
    for (double& c : l.Intensity)
    {
      c *= 1e100;
    }
  }
  phong.DepthCueConstant *= 1e100;
  phong.DepthCueSlope *= 1e100;
  vo::Shade(grid.Field, colours, phong, nullptr, wide.data());
  std::size_t lit = 0;
  for (std::size_t v = 0; v < plain.size(); ++v)
  {
    lit += v % 4 != 3 && plain[v] > 0.2f;
    EXPECT_NEAR(wide[v], plain[v], (2 * FloatEps + 32 * DoubleEps) * plain[v]) << v;
  }
  EXPECT_GT(lit, plain.size() / 8); // the comparison covers lit voxels
}

// Region boundaries with tissue values +-1e308: f_vN - f_v1 overflowed, and the blend
// became inf / inf (opacity 0) where it is alpha_v1 + (f - f_v1) / (f_vN - f_v1)
// (alpha_vN - alpha_v1); and s |grad f| overflowing next to a tiny blend gave inf,
// clamped to 1, where s |grad f| blend is tiny.
TEST(LevoyRegions, HugeValuesAndScalesKeepTheProfile)
{
  const double a = 0.5;
  Grid grid(5, 2, 2, Diagonal(1, 1, 1), [&](int i, int, int) { return a * i; }); // |grad f| = a
  const std::vector<vo::TissueValue> t = { { -1e308, 0.4 }, { 1e308, 0.8 } };
  Outputs out(grid.Values.size());
  vo::Classify(grid.Field, Regions(t, 1.0), out.View());
  for (int i = 0; i < 5; ++i)
  {
    // blend = 0.6 + 0.2 f / 1e308 = 0.6 to u_d for f <= 2; times |grad f| = 0.5.
    EXPECT_NEAR(out.Opacity[grid.Index(i, 0, 0)], 0.3, FloatEps * 0.3 + 8 * DoubleEps) << i;
  }
  // s |grad f| = 1e308 x 100 overflows; blend = 1e-315 (subnormal).
  Grid steep(5, 2, 2, Diagonal(1, 1, 1), [](int i, int, int) { return 100.0 * i; });
  const std::vector<vo::TissueValue> faint = { { -1, 1e-315 }, { 1000, 1e-315 } };
  Outputs out2(steep.Values.size());
  vo::Classify(steep.Field, Regions(faint, 1e308), out2.View());
  for (int i = 0; i < 5; ++i)
  {
    // 1e308 x 100 x 1e-315 = 1e-5: the blend's few operations on subnormals each round
    // to a multiple of 2^-1074 (relative 5e-9 at 1e-315), then u_f for the output.
    const double want = 1e308 * 1e-315 * 100;
    EXPECT_NEAR(out2.Opacity[steep.Index(i, 0, 0)], want, (FloatEps + 2e-8) * want) << i;
  }
}

// An isovalue beyond the float range with r |grad f| beyond double: the opacity is
// alpha_v (1 - |f - f_v| / (r |grad f|)), not alpha_v (the ratio was 0 for r g = inf).
TEST(LevoyIsoValue, HugeThicknessTimesGradientKeepsTheRatio)
{
  Grid grid(5, 2, 2, Diagonal(1, 1, 1), [](int i, int, int) { return 100.0 * i; }); // g = 100
  Outputs out(grid.Values.size());
  vo::Classify(grid.Field, Iso({ { 1e308, 0.8, 1e307 } }), out.View());
  for (int i = 0; i < 5; ++i)
  {
    // r g = 1e309 > DBL_MAX; the ratio (1e308 - 100 i) / 1e309 = 0.1 to u_d.
    const double want = 0.8 * (1.0 - 0.1);
    EXPECT_NEAR(out.Opacity[grid.Index(i, 0, 0)], want, FloatEps * want + 8 * DoubleEps) << i;
  }
}

// ---------------------------------------------------------------------------------------
// Threads and progress

// Every voxel depends on its own stencil only: identical bits for any thread count,
// block size and progress chunking.
TEST(LevoyThreads, IdenticalForAnyThreadCount)
{
  const double s[3] = { 0.7, 0.9, 1.1 };
  Grid grid(37, 23, 19, RotatedAnisotropic(s, { 0, 0, 0 }),
    [](int i, int j, int k) { return std::cos(0.3 * i) * std::sin(0.2 * j) + 0.05 * k; });
  const std::size_t n = grid.Values.size();
  grid.Values[n / 2] = NAN;
  const auto iso = Iso({ { 0.2, 0.6, 1.5 }, { -0.3, 0.3, 0.7 } });
  const auto regions = Regions({ { -1, 0.1 }, { 0, 0.9 }, { 1.5, 0.4 } }, 0.7);
  vo::PhongSettings phong;
  phong.Lights = { { { 1, -2, -1 }, { 1, 1, 1 } }, { { -1, 0, -1 }, { 0.3, 0.3, 0.5 } } };
  phong.DepthCueing = true;
  phong.DepthCueSlope = 0.05;
  const vo::ColourTable colours = RampColours(-1.5, 2.5, 100);

  for (const auto& settings : { iso, regions })
  {
    Outputs ref(n);
    vo::Classify(grid.Field, settings, ref.View());
    std::vector<float> refRgba(4 * n);
    vo::Shade(grid.Field, colours, phong, ref.Opacity.data(), refRgba.data());
    for (auto [threads, block] : { std::pair<int, int>{ 1, 1 }, { 2, 1 }, { 3, 7 }, { 8, 2 } })
    {
      for (bool withProgress : { false, true })
      {
        const vo::ProgressCallback progress =
          withProgress ? vo::ProgressCallback([](double) { return true; }) : vo::ProgressCallback();
        Outputs out(n);
        vo::Classify(grid.Field, settings, out.View(), ThreadedFor(threads, block), progress);
        std::vector<float> rgba(4 * n);
        vo::Shade(grid.Field, colours, phong, out.Opacity.data(), rgba.data(),
          ThreadedFor(threads, block), progress);
        EXPECT_EQ(0, std::memcmp(out.Opacity.data(), ref.Opacity.data(), n * sizeof(float)));
        EXPECT_EQ(0, std::memcmp(out.Magnitude.data(), ref.Magnitude.data(), n * sizeof(float)));
        EXPECT_EQ(0, std::memcmp(out.Normals.data(), ref.Normals.data(), 3 * n * sizeof(float)));
        EXPECT_EQ(0, std::memcmp(rgba.data(), refRgba.data(), 4 * n * sizeof(float)));
      }
    }
  }
}

TEST(LevoyThreads, ProgressAndStop)
{
  Grid grid(8, 30, 2, Diagonal(1, 1, 1), [](int i, int j, int) { return 0.1 * i + 0.01 * j; });
  std::vector<double> fractions;
  Outputs out(grid.Values.size());
  const auto st = vo::Classify(grid.Field, Iso({ { 0.5, 1.0, 1.0 } }), out.View(), vo::SerialFor,
    [&](double f) {
      fractions.push_back(f);
      return true;
    });
  EXPECT_TRUE(st.Completed);
  ASSERT_FALSE(fractions.empty());
  EXPECT_EQ(fractions.back(), 1.0);
  for (std::size_t e = 1; e < fractions.size(); ++e)
  {
    EXPECT_GT(fractions[e], fractions[e - 1]);
  }
  // Stopping after the first chunk: the rest is the defined zero.
  Outputs stopped(grid.Values.size());
  const auto st2 = vo::Classify(grid.Field, Iso({ { 0.5, 1.0, 100.0 } }), stopped.View(),
    vo::SerialFor, [](double) { return false; });
  EXPECT_FALSE(st2.Completed);
  EXPECT_LT(st2.Voxels, static_cast<std::int64_t>(grid.Values.size()));
  for (std::size_t p = static_cast<std::size_t>(st2.Voxels); p < grid.Values.size(); ++p)
  {
    EXPECT_EQ(stopped.Opacity[p], 0.f);
    EXPECT_EQ(stopped.Magnitude[p], 0.f);
  }
  EXPECT_GT(stopped.Opacity[0], 0.f); // the first chunk was done
}
