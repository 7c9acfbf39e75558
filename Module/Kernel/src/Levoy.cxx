#include "vo/Levoy.h"

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <sstream>
#include <utility>

namespace vo
{

namespace
{
// Progress is reported this many times over a volume; each chunk is one ParallelFor.
constexpr std::int64_t ProgressChunks = 20;

std::string Num(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}

void Report(Diagnostics* messages, Diagnostic::Level level, std::string text)
{
  if (messages)
  {
    messages->push_back({ level, std::move(text) });
  }
}

/// v at the voxels' precision (float), unless it lies beyond the float range, where no
/// voxel can equal it anyway and rounding would make it infinite.
double AtFloatPrecision(double v)
{
  const float r = static_cast<float>(v);
  return std::isfinite(r) ? static_cast<double>(r) : v;
}

/// Stored outputs are finite floats: a value beyond the float range saturates.
float Saturate(double v)
{
  constexpr double big = FLT_MAX;
  return static_cast<float>(v > big ? big : (v < -big ? -big : v));
}

/// A non-negative number M 2^E, M in [0.5, 1) or 0, with an exponent far wider than
/// double's: products, quotients and sums of finite doubles neither overflow nor
/// underflow, and round like double arithmetic (one rounding per operation).
struct Wide
{
  double M = 0.0;
  std::int64_t E = 0;
};

Wide Normalise(double m, std::int64_t e)
{
  int x = 0;
  const double mantissa = std::frexp(m, &x); // 0 stays 0
  return { mantissa, e + x };
}

/// v >= 0, finite.
Wide ToWide(double v)
{
  return Normalise(v, 0);
}

Wide operator*(const Wide& a, const Wide& b)
{
  return Normalise(a.M * b.M, a.E + b.E); // a.M b.M in [0.25, 1): exact exponent
}

/// b must not be 0.
Wide operator/(const Wide& a, const Wide& b)
{
  return Normalise(a.M / b.M, a.E - b.E);
}

Wide operator+(const Wide& a, const Wide& b)
{
  if (a.M == 0.0 || b.M == 0.0)
  {
    return a.M == 0.0 ? b : a;
  }
  const Wide& big = a.E >= b.E ? a : b;
  const Wide& small = a.E >= b.E ? b : a;
  const std::int64_t shift = big.E - small.E;
  if (shift > 60)
  {
    return big; // small is below half an ulp of big
  }
  return Normalise(big.M + std::ldexp(small.M, -static_cast<int>(shift)), big.E);
}

/// The double value, clamped to 2^200: anything beyond FLT_MAX saturates the stored
/// float anyway, and a sum of such terms stays finite.
double ToSaturatedDouble(const Wide& w)
{
  if (w.M == 0.0 || w.E < -1100)
  {
    return 0.0;
  }
  return w.E > 200 ? 0x1p200 : std::ldexp(w.M, static_cast<int>(w.E));
}

/// x^p for x in (0, 1] and p >= 0 as a wide number: where std::pow underflows (below
/// 2^-1022) the power is taken as 2^(p log2 x), whose relative error |p log2 x| u_d is
/// below 1e-11 for every result that can still be visible (exponents above -1e5).
Wide WidePow(double x, double p)
{
  const double r = std::pow(x, p);
  if (r >= DBL_MIN)
  {
    return ToWide(r);
  }
  const double t = p * std::log2(x); // <= 0
  if (!(t > -1e5))
  {
    return {}; // 2^-1e5: zero next to any product of a few doubles
  }
  const double e = std::floor(t);
  return Normalise(std::exp2(t - e), static_cast<std::int64_t>(e));
}

/// Unit vector along v, computed without overflow; false for a zero or non-finite v.
bool Normalized(const Vec3& v, Vec3& unit)
{
  const double g[3] = { v.x, v.y, v.z };
  if (!IsFinite(v))
  {
    return false;
  }
  const double m = Magnitude(g);
  if (!(m > 0.0))
  {
    return false;
  }
  unit = { v.x / m, v.y / m, v.z / m };
  return true;
}

/// Points along each axis of the output box of `piece` (0 for an empty axis).
std::int64_t BoxSize(const LevoyPiece& piece, int axis)
{
  return std::max<std::int64_t>(
    0, static_cast<std::int64_t>(piece.OutputMax[axis]) - piece.OutputMin[axis] + 1);
}

/// Calls rowFn(j, k, q), which returns its number of bad stencils, for every row of x of
/// the output box of `piece` (j, k: field indices; q: the output index of the row's first
/// point), rows dealt out through `parallelFor` in chunks between which `progress` is
/// called. If progress says stop, zeroRows(firstRow, endRow) clears the rows not done
/// (rows of the box).
template <class RowFn, class ZeroFn>
LevoyStats ForEachRow(const LevoyPiece& piece, const ParallelFor& parallelFor,
  const ProgressCallback& progress, const RowFn& rowFn, const ZeroFn& zeroRows)
{
  LevoyStats stats;
  const std::int64_t nx = BoxSize(piece, 0), ny = BoxSize(piece, 1);
  const std::int64_t rows = ny * BoxSize(piece, 2);
  if (rows <= 0 || nx <= 0)
  {
    return stats;
  }
  const std::int64_t chunks = progress ? std::min(ProgressChunks, rows) : 1;
  std::atomic<std::int64_t> bad{ 0 };
  std::int64_t done = 0;
  for (std::int64_t c = 0; c < chunks; ++c)
  {
    const std::int64_t begin = rows * c / chunks, end = rows * (c + 1) / chunks;
    parallelFor(end - begin, [&](std::int64_t b, std::int64_t e) {
      std::int64_t local = 0;
      for (std::int64_t r = begin + b; r < begin + e; ++r)
      {
        local += rowFn(piece.OutputMin[1] + static_cast<int>(r % ny),
          piece.OutputMin[2] + static_cast<int>(r / ny), r * nx);
      }
      bad += local;
    });
    done = end;
    if (progress && !progress(static_cast<double>(end) / static_cast<double>(rows)))
    {
      zeroRows(end, rows);
      stats.Completed = false;
      break;
    }
  }
  stats.Voxels = done * nx;
  stats.BadStencils = bad.load();
  return stats;
}

/// A row of x whose points, except its two ends, have neighbours on both sides along
/// every axis (GradientOperator::AtInterior applies to them).
bool IsInteriorRow(const GridField& field, int j, int k)
{
  return j > 0 && k > 0 && j < field.Dims[1] - 1 && k < field.Dims[2] - 1 && field.Dims[0] > 2;
}

/// Sets n values per point of the box rows [firstRow, endRow) to 0.
void ZeroRows(
  float* data, int n, const LevoyPiece& piece, std::int64_t firstRow, std::int64_t endRow)
{
  if (data)
  {
    const std::int64_t perRow = static_cast<std::int64_t>(n) * BoxSize(piece, 0);
    std::fill(data + firstRow * perRow, data + endRow * perRow, 0.0f);
  }
}

/// Rows of the output box of `piece`.
std::int64_t BoxRows(const LevoyPiece& piece)
{
  return BoxSize(piece, 1) * BoxSize(piece, 2);
}

/// The stats of a pass that wrote nothing because the piece does not fit its field.
LevoyStats NothingWritten()
{
  LevoyStats stats;
  stats.Completed = false;
  return stats;
}
}

std::int64_t LevoyPiece::NumberOfOutputPoints() const
{
  return BoxSize(*this, 0) * BoxSize(*this, 1) * BoxSize(*this, 2);
}

bool LevoyPiece::FitsIn(const GridField& field) const
{
  if (this->NumberOfOutputPoints() == 0)
  {
    return true;
  }
  for (int a = 0; a < 3; ++a)
  {
    if (this->OutputMin[a] < 0 || this->OutputMax[a] >= field.Dims[a] ||
      this->OutputMin[a] < this->WholeMin[a] || this->OutputMax[a] > this->WholeMax[a])
    {
      return false;
    }
  }
  return true;
}

LevoyPiece WholeField(const GridField& field)
{
  LevoyPiece piece;
  for (int a = 0; a < 3; ++a)
  {
    piece.OutputMin[a] = piece.WholeMin[a] = 0;
    piece.OutputMax[a] = piece.WholeMax[a] = field.Dims[a] - 1;
  }
  return piece;
}

// ---------------------------------------------------------------------------------------
// Classification

double IsoValueOpacity(const IsoValueContour& contour, double f, double gradientMagnitude)
{
  const double distance = std::fabs(contour.Value - f);
  if (distance == 0.0)
  {
    // Both of Levoy's cases at f = f_v (g = 0, and g > 0 at zero distance); also keeps
    // 0 / 0 out when r g underflows.
    return contour.Opacity;
  }
  const double halfWidth = contour.Thickness * gradientMagnitude;
  if (gradientMagnitude > 0.0 && distance <= halfWidth)
  {
    // halfWidth >= distance > 0, so the ratio is in (0, 1]. Where r g overflows, the
    // ratio is taken with a wide exponent (distance can be up to DBL_MAX for f_v
    // beyond the float range).
    const double ratio = std::isfinite(halfWidth)
      ? distance / halfWidth
      : ToSaturatedDouble(ToWide(distance) / (ToWide(contour.Thickness) * ToWide(gradientMagnitude)));
    return contour.Opacity * (1.0 - ratio);
  }
  return 0.0;
}

double IsoValuesOpacity(
  const IsoValueContour* contours, std::size_t count, double f, double gradientMagnitude)
{
  double a = 0.0;
  for (std::size_t n = 0; n < count; ++n)
  {
    a += IsoValueOpacity(contours[n], f, gradientMagnitude) * (1.0 - a);
  }
  return a;
}

namespace
{
/// The tissue opacities interpolated linearly at f (Levoy's eq. 5 without the gradient
/// factor); 0 outside [f_v1, f_vN] and where the interpolation is not positive.
double RegionBlend(const RegionBoundaries& regions, double f)
{
  const std::vector<TissueValue>& t = regions.Tissues;
  const std::size_t n = t.size();
  if (n < 2 || !(f >= t.front().Value && f <= t.back().Value))
  {
    return 0.0;
  }
  // The first tissue above f, so that f lies in [t[hi - 1], t[hi]].
  std::size_t hi = 1;
  while (hi < n - 1 && t[hi].Value < f)
  {
    ++hi;
  }
  const TissueValue& a = t[hi - 1];
  const TissueValue& b = t[hi];
  double blend = (b.Opacity * (f - a.Value) + a.Opacity * (b.Value - f)) / (b.Value - a.Value);
  if (!std::isfinite(b.Value - a.Value))
  {
    // Tissue values spanning more than DBL_MAX: the same quotient with every difference
    // halved (exact scaling), which cannot overflow.
    blend = (b.Opacity * (0.5 * f - 0.5 * a.Value) + a.Opacity * (0.5 * b.Value - 0.5 * f)) /
      (0.5 * b.Value - 0.5 * a.Value);
  }
  return blend > 0.0 ? blend : 0.0;
}

/// IsoValuesOpacity for a gradient magnitude beyond the double range (wide).
double IsoValuesOpacityBeyondDouble(
  const IsoValueContour* contours, std::size_t count, double f, const Wide& gradientMagnitude)
{
  double a = 0.0;
  for (std::size_t n = 0; n < count; ++n)
  {
    const IsoValueContour& c = contours[n];
    const double distance = std::fabs(c.Value - f);
    double alpha = c.Opacity;
    if (distance != 0.0)
    {
      const double ratio =
        ToSaturatedDouble(ToWide(distance) / (ToWide(c.Thickness) * gradientMagnitude));
      alpha = ratio <= 1.0 ? c.Opacity * (1.0 - ratio) : 0.0;
    }
    a += alpha * (1.0 - a);
  }
  return a;
}

/// RegionBoundaryOpacity for a gradient magnitude beyond the double range (wide).
double RegionBoundaryOpacityBeyondDouble(
  const RegionBoundaries& regions, double f, const Wide& gradientMagnitude)
{
  const double alpha = ToSaturatedDouble(
    ToWide(regions.GradientScale) * gradientMagnitude * ToWide(RegionBlend(regions, f)));
  return alpha < 1.0 ? alpha : 1.0;
}
}

double RegionBoundaryOpacity(const RegionBoundaries& regions, double f, double gradientMagnitude)
{
  const double blend = RegionBlend(regions, f);
  if (!(blend > 0.0))
  {
    return 0.0; // also keeps inf * 0 out below
  }
  double alpha = regions.GradientScale * gradientMagnitude * blend;
  if (!std::isfinite(alpha))
  {
    // s |grad f| overflowed; the product with blend (<= 1) may still be below 1.
    alpha = ToSaturatedDouble(
      ToWide(regions.GradientScale) * ToWide(gradientMagnitude) * ToWide(blend));
  }
  return alpha < 1.0 ? alpha : 1.0;
}

ClassifierSettings Sanitize(const ClassifierSettings& in, Diagnostics* messages)
{
  using L = Diagnostic::Level;
  ClassifierSettings out = in;
  if (in.Mode == ClassificationMode::IsoValueContours)
  {
    out.IsoValues.clear();
    for (std::size_t n = 0; n < in.IsoValues.size(); ++n)
    {
      IsoValueContour c = in.IsoValues[n];
      const std::string which = "Isovalue " + std::to_string(n) + " (f_v = " + Num(c.Value) +
        ", alpha_v = " + Num(c.Opacity) + ", r = " + Num(c.Thickness) + ")";
      if (!std::isfinite(c.Value))
      {
        Report(messages, L::Error, which + ": f_v is not finite; the contour is ignored.");
        continue;
      }
      if (!(c.Thickness > 0.0) || !std::isfinite(c.Thickness))
      {
        Report(messages, L::Error,
          which + ": the thickness r must be finite and > 0 (world units); the contour is ignored.");
        continue;
      }
      if (std::isnan(c.Opacity))
      {
        Report(messages, L::Error, which + ": alpha_v is NaN; the contour is ignored.");
        continue;
      }
      if (c.Opacity < 0.0 || c.Opacity > 1.0)
      {
        c.Opacity = std::clamp(c.Opacity, 0.0, 1.0);
        Report(messages, L::Warning,
          which + ": alpha_v is outside [0, 1]; using " + Num(c.Opacity) + ".");
      }
      c.Value = AtFloatPrecision(c.Value);
      out.IsoValues.push_back(c);
    }
    if (out.IsoValues.empty())
    {
      Report(messages, L::Warning, "No valid isovalue contour: the opacity is 0 everywhere.");
    }
    return out;
  }

  RegionBoundaries& r = out.Regions;
  if (!(r.GradientScale >= 0.0) || !std::isfinite(r.GradientScale))
  {
    Report(messages, L::Error,
      "GradientScale " + Num(r.GradientScale) + " is not finite and >= 0; using 1.");
    r.GradientScale = 1.0;
  }
  bool ok = true;
  for (std::size_t n = 0; n < r.Tissues.size() && ok; ++n)
  {
    TissueValue& t = r.Tissues[n];
    const std::string which = "Tissue " + std::to_string(n) + " (f_v = " + Num(t.Value) +
      ", alpha_v = " + Num(t.Opacity) + ")";
    if (!std::isfinite(t.Value) || std::isnan(t.Opacity))
    {
      Report(messages, L::Error,
        which + ": value not finite or opacity NaN; region boundaries give opacity 0 everywhere.");
      ok = false;
      break;
    }
    if (t.Opacity < 0.0 || t.Opacity > 1.0)
    {
      t.Opacity = std::clamp(t.Opacity, 0.0, 1.0);
      Report(messages, L::Warning,
        which + ": opacity outside [0, 1]; using " + Num(t.Opacity) + ".");
    }
    t.Value = AtFloatPrecision(t.Value);
    if (n > 0 && !(t.Value > r.Tissues[n - 1].Value))
    {
      Report(messages, L::Error,
        which + ": tissue values must be strictly increasing (at float precision); region "
                "boundaries give opacity 0 everywhere.");
      ok = false;
    }
  }
  if (ok && r.Tissues.size() < 2)
  {
    Report(messages, L::Warning,
      "Region boundaries need at least two tissues (there is no boundary otherwise): the "
      "opacity is 0 everywhere.");
  }
  if (!ok)
  {
    r.Tissues.clear();
  }
  return out;
}

LevoyStats Classify(const GridField& field, const ClassifierSettings& settings,
  const ClassifierOutputs& out, const ParallelFor& parallelFor, const ProgressCallback& progress)
{
  return Classify(field, WholeField(field), settings, out, parallelFor, progress);
}

LevoyStats Classify(const GridField& field, const LevoyPiece& piece,
  const ClassifierSettings& settings, const ClassifierOutputs& out, const ParallelFor& parallelFor,
  const ProgressCallback& progress)
{
  if (!piece.FitsIn(field))
  {
    return NothingWritten();
  }
  const ClassifierSettings s = Sanitize(settings, nullptr);
  const GradientOperator op(field);
  auto zeroRows = [&](std::int64_t first, std::int64_t end) {
    ZeroRows(out.Opacity, 1, piece, first, end);
    ZeroRows(out.GradientMagnitude, 1, piece, first, end);
    ZeroRows(out.Normals, 3, piece, first, end);
  };
  if (!op.Valid())
  {
    zeroRows(0, BoxRows(piece));
    LevoyStats stats;
    stats.Voxels = piece.NumberOfOutputPoints();
    stats.BadStencils = stats.Voxels;
    return stats;
  }

  const bool iso = s.Mode == ClassificationMode::IsoValueContours;
  const IsoValueContour* contours = s.IsoValues.data();
  const std::size_t numContours = s.IsoValues.size();
  const int nx = field.Dims[0];
  const int iBegin = piece.OutputMin[0], iEnd = piece.OutputMax[0] + 1;
  auto row = [&](int j, int k, std::int64_t rowStart) -> std::int64_t {
    std::int64_t bad = 0;
    const std::int64_t base = op.Offset(0, j, k);
    const std::int64_t outBase = rowStart - iBegin; // output index of point i: outBase + i
    const bool interiorRow = IsInteriorRow(field, j, k);
    for (int i = iBegin; i < iEnd; ++i)
    {
      const std::int64_t p = base + i, q = outBase + i;
      double g[3];
      double m = 0.0, alpha = 0.0;
      int exponent = 0; // the gradient is g 2^exponent (non-zero beyond the double range)
      if (interiorRow && i > 0 && i < nx - 1 ? op.AtInterior(p, g, &exponent)
                                             : op.At(i, j, k, g, &exponent))
      {
        m = Magnitude(g);
        const double f = field.Values[p];
        if (exponent == 0)
        {
          alpha = iso ? IsoValuesOpacity(contours, numContours, f, m)
                      : RegionBoundaryOpacity(s.Regions, f, m);
        }
        else
        {
          Wide wide = ToWide(m);
          wide.E += exponent;
          alpha = iso ? IsoValuesOpacityBeyondDouble(contours, numContours, f, wide)
                      : RegionBoundaryOpacityBeyondDouble(s.Regions, f, wide);
        }
      }
      else
      {
        ++bad; // g = 0, m = 0, alpha = 0: the defined output
      }
      if (out.Opacity)
      {
        out.Opacity[q] = static_cast<float>(alpha);
      }
      if (out.GradientMagnitude)
      {
        out.GradientMagnitude[q] = exponent == 0 ? Saturate(m) : FLT_MAX; // beyond double
      }
      if (out.Normals)
      {
        float* nrm = out.Normals + 3 * q;
        const double inv = m > 0.0 ? 1.0 / m : 0.0;
        for (int c = 0; c < 3; ++c)
        {
          // |g_c| <= m, so g_c / m is in [-1, 1]; m = 0 gives the zero normal.
          nrm[c] = m > 0.0 ? static_cast<float>(g[c] * inv) : 0.0f;
        }
      }
    }
    return bad;
  };
  return ForEachRow(piece, parallelFor, progress, row, zeroRows);
}

// ---------------------------------------------------------------------------------------
// Shading

ColourTable::ColourTable(double min, double max, std::vector<float> rgb)
  : Lo(min)
  , Hi(max)
  , Rgb(std::move(rgb))
{
  this->Rgb.resize(this->Rgb.size() / 3 * 3);
  for (float& v : this->Rgb)
  {
    if (!(v >= 0.0f)) // NaN or negative
    {
      v = 0.0f;
    }
    else if (!std::isfinite(v))
    {
      v = FLT_MAX;
    }
  }
  const std::size_t n = this->Size();
  const double width = max - min;
  if (!std::isfinite(min))
  {
    this->Lo = 0.0;
  }
  this->Scale = (n > 1 && width > 0.0 && std::isfinite(width))
    ? static_cast<double>(n - 1) / width
    : 0.0;
}

PhongSettings Sanitize(const PhongSettings& in, Diagnostics* messages)
{
  using L = Diagnostic::Level;
  const PhongSettings defaults;
  PhongSettings out = in;
  auto coefficient = [&](double& v, double fallback, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
    {
      Report(messages, L::Error,
        std::string(name) + " " + Num(v) + " is not finite and >= 0; using " + Num(fallback) + ".");
      v = fallback;
    }
  };
  coefficient(out.Ambient, defaults.Ambient, "Ambient");
  coefficient(out.Diffuse, defaults.Diffuse, "Diffuse");
  coefficient(out.Specular, defaults.Specular, "Specular");
  coefficient(out.SpecularPower, defaults.SpecularPower, "SpecularPower");
  Vec3 unit;
  if (!Normalized(out.ViewDirection, unit))
  {
    Report(messages, L::Error, "The view direction is zero or not finite; using (0, 0, -1).");
    out.ViewDirection = defaults.ViewDirection;
  }
  out.Lights.clear();
  for (std::size_t n = 0; n < in.Lights.size(); ++n)
  {
    const DirectionalLight& l = in.Lights[n];
    bool intensityOk = true;
    for (double c : l.Intensity)
    {
      intensityOk = intensityOk && c >= 0.0 && std::isfinite(c);
    }
    if (!Normalized(l.Direction, unit))
    {
      Report(messages, L::Error,
        "Light " + std::to_string(n) + ": the direction is zero or not finite; the light is ignored.");
    }
    else if (!intensityOk)
    {
      Report(messages, L::Error,
        "Light " + std::to_string(n) + ": an intensity is not finite and >= 0; the light is ignored.");
    }
    else
    {
      out.Lights.push_back(l);
    }
  }
  if (out.DepthCueing &&
    (!(out.DepthCueConstant > 0.0) || !std::isfinite(out.DepthCueConstant) ||
      !(out.DepthCueSlope >= 0.0) || !std::isfinite(out.DepthCueSlope)))
  {
    Report(messages, L::Error,
      "Depth cueing needs k1 > 0 and k2 >= 0, both finite (k1 = " + Num(out.DepthCueConstant) +
        ", k2 = " + Num(out.DepthCueSlope) + "); using k1 = 1, k2 = 0.");
    out.DepthCueConstant = 1.0;
    out.DepthCueSlope = 0.0;
  }
  return out;
}

LevoyStats Shade(const GridField& field, const ColourTable& colours, const PhongSettings& settings,
  const float* opacity, float* rgba, const ParallelFor& parallelFor, const ProgressCallback& progress)
{
  return Shade(field, WholeField(field), colours, settings, opacity, rgba, parallelFor, progress);
}

LevoyStats Shade(const GridField& field, const LevoyPiece& piece, const ColourTable& colours,
  const PhongSettings& settings, const float* opacity, float* rgba, const ParallelFor& parallelFor,
  const ProgressCallback& progress)
{
  if (!piece.FitsIn(field))
  {
    return NothingWritten();
  }
  const PhongSettings s = Sanitize(settings, nullptr);
  const GradientOperator op(field);
  auto zeroRows = [&](std::int64_t first, std::int64_t end) { ZeroRows(rgba, 4, piece, first, end); };
  if (!op.Valid() || !rgba)
  {
    zeroRows(0, BoxRows(piece));
    LevoyStats stats;
    stats.Voxels = piece.NumberOfOutputPoints();
    stats.BadStencils = stats.Voxels;
    return stats;
  }

  // Unit vectors: towards the eye, towards each light, and the half vectors.
  Vec3 forward;
  Normalized(s.ViewDirection, forward); // sanitised: cannot fail
  const Vec3 toEye = -1.0 * forward;
  struct Light
  {
    Vec3 ToLight, Half;
    bool HasHalf;
    double I[3];
  };
  std::vector<Light> lights;
  for (const DirectionalLight& l : s.Lights)
  {
    Light x;
    Vec3 d;
    Normalized(l.Direction, d);
    x.ToLight = -1.0 * d;
    // A light straight behind the volume (L = -V) has no half vector; its specular term
    // could only appear where N.L > 0, i.e. on the side turned away from the eye.
    x.HasHalf = Length(x.ToLight + toEye) > 1e-8 && Normalized(x.ToLight + toEye, x.Half);
    for (int c = 0; c < 3; ++c)
    {
      x.I[c] = l.Intensity[c];
    }
    lights.push_back(x);
  }

  // Depth along the view direction, affine in the whole volume's index (i, j, k are
  // counted from its first point, so every piece computes the same d):
  // d = d0 + di i + dj j + dk k, shifted so that the whole volume's corner nearest the
  // eye is at 0.
  const Mat4& m = field.IndexToWorld;
  const double di = Dot(forward, { m(0, 0), m(1, 0), m(2, 0) });
  const double dj = Dot(forward, { m(0, 1), m(1, 1), m(2, 1) });
  const double dk = Dot(forward, { m(0, 2), m(1, 2), m(2, 2) });
  const double ni = piece.WholeMax[0] - static_cast<double>(piece.WholeMin[0]);
  const double nj = piece.WholeMax[1] - static_cast<double>(piece.WholeMin[1]);
  const double nk = piece.WholeMax[2] - static_cast<double>(piece.WholeMin[2]);
  const double d0 = -(std::fmin(0.0, di * ni) + std::fmin(0.0, dj * nj) + std::fmin(0.0, dk * nk));

  const double ka = s.Ambient, kd = s.Diffuse, ks = s.Specular, power = s.SpecularPower;
  const bool cueing = s.DepthCueing;
  const double k1 = s.DepthCueConstant, k2 = s.DepthCueSlope;

  // Double arithmetic in the plain order is exact to rounding when every factor is
  // within [1e-60, 1e60] of 1 (coefficients, summed intensities, 1 / (k1 + k2 d)): a
  // colour of at most 1e60 x 1e60 x 1e60 x FLT_MAX cannot overflow, and an intermediate
  // that underflowed (absolute error below 2^-1074) stays below 1e218 x 2^-1074, far
  // under the least float, after the later factors. Every setting through VTK
  // (coefficients in [0, 1]) with ordinary intensities and depth cue constants is so;
  // the others are computed with wide exponents (the else branch below), saturating
  // where the true value exceeds float.
  const double depthSpan = std::fabs(di) * ni + std::fabs(dj) * nj + std::fabs(dk) * nk;
  constexpr double plainBound = 1e60;
  bool plainIsExact = ka <= plainBound && kd <= plainBound && ks <= plainBound;
  for (int ch = 0; ch < 3; ++ch)
  {
    double sum = 0.0;
    for (const Light& l : lights)
    {
      sum += l.I[ch];
    }
    plainIsExact = plainIsExact && sum <= plainBound;
  }
  if (cueing)
  {
    plainIsExact = plainIsExact && k1 >= 1.0 / plainBound && k1 + k2 * depthSpan <= plainBound;
  }
  // The wide path's depth: d = sum_a |d_a| (d_a >= 0 ? i_a : n_a - i_a), a sum of
  // non-negative terms (the same as d0 + di i + dj j + dk k, without its cancellation).
  const Wide wideK1 = ToWide(k1), wideK2 = ToWide(k2), wideKa = ToWide(ka), wideKd = ToWide(kd),
             wideKs = ToWide(ks);
  auto wideDepthTerm = [](double da, double n, int index) {
    return ToWide(std::fabs(da)) * ToWide(da >= 0.0 ? index : n - index);
  };
  const int nx = field.Dims[0];
  const int iBegin = piece.OutputMin[0], iEnd = piece.OutputMax[0] + 1;
  auto row = [&](int j, int k, std::int64_t rowStart) -> std::int64_t {
    std::int64_t bad = 0;
    const std::int64_t base = op.Offset(0, j, k);
    const std::int64_t outBase = rowStart - iBegin; // output index of point i: outBase + i
    const int jw = j - piece.WholeMin[1], kw = k - piece.WholeMin[2];
    const bool interiorRow = IsInteriorRow(field, j, k);
    for (int i = iBegin; i < iEnd; ++i)
    {
      const std::int64_t p = base + i;
      float* out = rgba + 4 * (outBase + i);
      double g[3];
      int exponent = 0; // a gradient beyond double comes scaled: only its direction is used
      if (!(interiorRow && i > 0 && i < nx - 1 ? op.AtInterior(p, g, &exponent)
                                               : op.At(i, j, k, g, &exponent)))
      {
        out[0] = out[1] = out[2] = out[3] = 0.0f;
        ++bad;
        continue;
      }
      double c[3];
      colours.Lookup(field.Values[p], c);
      const double mag = Magnitude(g);
      Vec3 n{ 0, 0, 0 };
      if (mag > 0.0)
      {
        double sign = s.TwoSided ? 1.0 : -1.0;
        n = { g[0] / mag, g[1] / mag, g[2] / mag };
        if (s.TwoSided && Dot(n, toEye) < 0.0)
        {
          sign = -1.0;
        }
        n = sign * n;
      }
      const int iw = i - piece.WholeMin[0];
      if (plainIsExact)
      {
        double rgb[3] = { ka * c[0], ka * c[1], ka * c[2] };
        if (mag > 0.0)
        {
          double diffuse[3] = { 0, 0, 0 }, specular[3] = { 0, 0, 0 };
          for (const Light& l : lights)
          {
            const double nl = Dot(n, l.ToLight);
            if (nl <= 0.0)
            {
              continue;
            }
            const double nh = l.HasHalf ? Dot(n, l.Half) : 0.0;
            const double spec = nh > 0.0 && ks > 0.0 ? ks * std::pow(nh, power) : 0.0;
            for (int ch = 0; ch < 3; ++ch)
            {
              diffuse[ch] += l.I[ch] * kd * nl;
              specular[ch] += l.I[ch] * spec;
            }
          }
          // d >= 0 exactly; its rounding can fall below 0, and k1 + k2 d must stay >= k1.
          const double d = std::fmax(0.0, d0 + di * iw + dj * jw + dk * kw);
          const double cue = cueing ? 1.0 / (k1 + k2 * d) : 1.0;
          for (int ch = 0; ch < 3; ++ch)
          {
            rgb[ch] += cue * (diffuse[ch] * c[ch] + specular[ch]);
          }
        }
        for (int ch = 0; ch < 3; ++ch)
        {
          out[ch] = Saturate(rgb[ch]);
        }
      }
      else
      {
        // C = ka c + sum_l (I_l / D) (kd c N.L_l + ks (N.H_l)^n), D = k1 + k2 d, each
        // term a product of wide numbers, then summed saturated.
        Wide denominator = ToWide(1.0);
        if (cueing)
        {
          const Wide d = wideDepthTerm(di, ni, iw) + wideDepthTerm(dj, nj, jw) +
            wideDepthTerm(dk, nk, kw);
          denominator = wideK1 + wideK2 * d;
        }
        double rgb[3];
        Wide colour[3];
        for (int ch = 0; ch < 3; ++ch)
        {
          colour[ch] = ToWide(c[ch]);
          rgb[ch] = ToSaturatedDouble(wideKa * colour[ch]);
        }
        for (const Light& l : lights)
        {
          const double nl = mag > 0.0 ? Dot(n, l.ToLight) : 0.0;
          if (nl <= 0.0)
          {
            continue;
          }
          const double nh = l.HasHalf ? Dot(n, l.Half) : 0.0;
          const Wide spec = nh > 0.0 && ks > 0.0 ? wideKs * WidePow(nh, power) : Wide{};
          const Wide diffuse = wideKd * ToWide(nl);
          for (int ch = 0; ch < 3; ++ch)
          {
            const Wide w = ToWide(l.I[ch]) / denominator;
            rgb[ch] += ToSaturatedDouble(w * diffuse * colour[ch]) + ToSaturatedDouble(w * spec);
          }
        }
        for (int ch = 0; ch < 3; ++ch)
        {
          out[ch] = Saturate(rgb[ch]);
        }
      }
      float a = opacity ? opacity[p] : 1.0f;
      out[3] = a > 0.0f ? (a < 1.0f ? a : 1.0f) : 0.0f; // NaN -> 0
    }
    return bad;
  };
  return ForEachRow(piece, parallelFor, progress, row, zeroRows);
}

} // namespace vo
