// VolumeOptics kernel: step 1 of Levoy's 1988 pipeline, per-voxel classification
// (opacity) and shading (colour) from the scalars and their gradient (VTK-free).
//
// M. Levoy, "Display of Surfaces from Volume Data", IEEE CG&A 8(3), 1988. Every voxel is
// computed from its own stencil only (the voxel and the neighbours its central
// differences use), so the results are bit-for-bit the same for any thread count and
// any ParallelFor, and a bad (non-finite) voxel changes only the outputs of the stencils
// that contain it; those get the defined output: opacity 0, colour 0, gradient 0.
#pragma once

#include "vo/Gradient.h"
#include "vo/Math.h"
#include "vo/Render.h" // ParallelFor, SerialFor

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vo
{

/// A problem found in parameters, with the defined substitute already applied.
struct Diagnostic
{
  enum class Level
  {
    Warning,
    Error
  };
  Level Severity = Level::Warning;
  std::string Text;
};
using Diagnostics = std::vector<Diagnostic>;

/// Called on the calling thread between chunks of work with the fraction done; return
/// false to stop (the rest of the output is then set to the defined zero value).
using ProgressCallback = std::function<bool(double fraction)>;

/// Which points of a field a pass computes, for a field that is a piece of a larger
/// volume (streaming, MPI). Index bounds are inclusive and in the field's index space
/// (the field's first point is 0). The field must hold one layer of neighbours around
/// the output box wherever the box is not at the whole volume's border (a ghost layer):
/// the gradient is then the same as if the whole volume were given, bit for bit.
struct LevoyPiece
{
  int OutputMin[3] = { 0, 0, 0 };    ///< first point computed along each axis
  int OutputMax[3] = { -1, -1, -1 }; ///< last point computed (less than OutputMin: none)
  /// The whole volume's bounds in the same index space (may reach beyond the field);
  /// depth cueing measures from its front, so that every piece agrees.
  int WholeMin[3] = { 0, 0, 0 };
  int WholeMax[3] = { -1, -1, -1 };

  /// Points in the output box (0 if it is empty).
  std::int64_t NumberOfOutputPoints() const;
  /// The output box lies within `field` (or is empty) and within the whole volume.
  bool FitsIn(const GridField& field) const;
};

/// The piece that is the whole field: every point is computed.
LevoyPiece WholeField(const GridField& field);

// ---------------------------------------------------------------------------------------
// Classification

/// One of Levoy's isovalue contours (his eq. 3): opacity alpha_v at f = f_v, falling
/// linearly to 0 at a world distance r from the isosurface, the distance being estimated
/// as |f - f_v| / |grad f|.
struct IsoValueContour
{
  double Value = 0.0;     ///< f_v, scalar units
  double Opacity = 1.0;   ///< alpha_v, in [0, 1]
  double Thickness = 1.0; ///< r, world units, > 0 (the transition's half-width)
};

/// Opacity of one contour at a point of value f and gradient magnitude g (>= 0):
///   alpha_v                            if g = 0 and f = f_v,
///   alpha_v (1 - |f_v - f| / (r g))    if g > 0 and |f_v - f| <= r g,
///   0                                  otherwise.
/// In value space this is a triangle of half-width r g around f_v. f = f_v gives alpha_v
/// for any g (also when r g underflows to 0); no NaN for finite f, f_v, g and r > 0.
double IsoValueOpacity(const IsoValueContour& contour, double f, double gradientMagnitude);

/// Several contours combined as 1 - prod_n (1 - alpha_n), accumulated as
/// A <- A + alpha_n (1 - A): the same value without the cancellation of 1 - prod for
/// small opacities (one contour gives exactly its alpha_1).
double IsoValuesOpacity(
  const IsoValueContour* contours, std::size_t count, double f, double gradientMagnitude);

/// A tissue of Levoy's region-boundary classifier (his eq. 5).
struct TissueValue
{
  double Value = 0.0;   ///< f_vn, scalar units
  double Opacity = 1.0; ///< alpha_vn, in [0, 1]
};

/// Levoy's region boundaries: tissues of values f_v1 < f_v2 < ... < f_vN. Between two
/// neighbouring tissues the opacity is interpolated linearly in f and scaled by the
/// gradient magnitude, so that only the boundaries between tissues show:
///   alpha = min(1, s |grad f| [alpha_vn+1 (f - f_vn) + alpha_vn (f_vn+1 - f)] / (f_vn+1 - f_vn))
/// for f_vn <= f <= f_vn+1, and 0 outside [f_v1, f_vN]. Levoy's formula is s = 1; the
/// product is not bounded by 1 (|grad f| has units), hence s and the clamp.
struct RegionBoundaries
{
  std::vector<TissueValue> Tissues;
  /// s, world length per scalar unit (>= 0): scales |grad f| into an opacity factor.
  double GradientScale = 1.0;
};

/// Opacity of the region-boundary classifier at a point of value f and gradient
/// magnitude g; requires strictly increasing tissue values (see Sanitize).
double RegionBoundaryOpacity(const RegionBoundaries& regions, double f, double gradientMagnitude);

enum class ClassificationMode
{
  IsoValueContours,
  RegionBoundaries
};

struct ClassifierSettings
{
  ClassificationMode Mode = ClassificationMode::IsoValueContours;
  std::vector<IsoValueContour> IsoValues;
  RegionBoundaries Regions;
};

/// Checks classifier parameters and returns a copy with defined substitutes, appending
/// what was wrong to `messages` (may be null):
/// - a contour with a non-finite f_v, a NaN alpha_v, or r not finite and > 0 is dropped
///   (error); alpha_v outside [0, 1] is clamped (warning); no contour at all gives
///   opacity 0 everywhere (warning);
/// - region boundaries with a non-finite or NaN entry, or values not strictly increasing,
///   give opacity 0 everywhere (error); fewer than two tissues too (warning: there is no
///   boundary); opacities outside [0, 1] are clamped (warning); a GradientScale not
///   finite and >= 0 becomes 1 (error).
/// Scalar values (f_v, f_vn) are rounded to float, the precision at which the voxels are
/// compared with them: a voxel equal to f_v before the conversion to float stays equal.
ClassifierSettings Sanitize(const ClassifierSettings& settings, Diagnostics* messages);

/// Where Classify writes; null pointers are not written. One value per point (three for
/// Normals), in the point order of the output box (the field's, for the whole field).
struct ClassifierOutputs
{
  float* Opacity = nullptr;
  float* GradientMagnitude = nullptr; ///< |grad f|, scalar units per world length
  float* Normals = nullptr;           ///< grad f / |grad f| (Levoy's N); 0 where grad f = 0
};

struct LevoyStats
{
  std::int64_t Voxels = 0;      ///< points computed
  std::int64_t BadStencils = 0; ///< points given the defined zero output
  bool Completed = true;        ///< false if the progress callback stopped the work
};

/// Classifies every point of `field` (settings are sanitised first; use Sanitize to get
/// the messages). A point whose stencil holds a non-finite value gets opacity 0,
/// gradient magnitude 0 and normal 0. An invalid field geometry (see GradientOperator)
/// gives zeros everywhere.
LevoyStats Classify(const GridField& field, const ClassifierSettings& settings,
  const ClassifierOutputs& outputs, const ParallelFor& parallelFor = SerialFor,
  const ProgressCallback& progress = {});

/// Classify for the output box of `piece` only (outputs hold its points, x fastest);
/// the field is the piece with its ghost layer. A piece that does not fit the field
/// (LevoyPiece::FitsIn) writes nothing and returns Completed = false.
LevoyStats Classify(const GridField& field, const LevoyPiece& piece,
  const ClassifierSettings& settings, const ClassifierOutputs& outputs,
  const ParallelFor& parallelFor = SerialFor, const ProgressCallback& progress = {});

// ---------------------------------------------------------------------------------------
// Shading

/// A colour transfer function sampled at N >= 1 equally spaced values over [Min, Max],
/// interpolated linearly between entries and clamped outside (VTK's default). Entries
/// that are NaN or negative are stored as 0.
class ColourTable
{
public:
  ColourTable() = default;
  ColourTable(double min, double max, std::vector<float> rgb);

  std::size_t Size() const { return this->Rgb.size() / 3; }
  double Min() const { return this->Lo; }
  double Max() const { return this->Hi; }

  void Lookup(double f, double rgb[3]) const
  {
    const std::size_t n = this->Size();
    if (n == 0)
    {
      rgb[0] = rgb[1] = rgb[2] = 0.0;
      return;
    }
    double t = (f - this->Lo) * this->Scale;
    t = t > 0.0 ? (t < static_cast<double>(n - 1) ? t : static_cast<double>(n - 1)) : 0.0;
    std::size_t i0 = static_cast<std::size_t>(t);
    if (i0 + 1 >= n)
    {
      i0 = n > 1 ? n - 2 : 0;
    }
    const double w = n > 1 ? t - static_cast<double>(i0) : 0.0;
    const float* a = &this->Rgb[3 * i0];
    const float* b = n > 1 ? a + 3 : a;
    for (int c = 0; c < 3; ++c)
    {
      // a + w (b - a): exactly a at w = 0 and exactly b at w = 1 (float entries).
      rgb[c] = a[c] + w * (static_cast<double>(b[c]) - a[c]);
    }
  }

private:
  double Lo = 0.0, Hi = 0.0;
  double Scale = 0.0; // (N - 1) / (Max - Min), 0 for an empty range
  std::vector<float> Rgb;
};

/// A directional light (Levoy's light sources are at infinity).
struct DirectionalLight
{
  Vec3 Direction{ 0, 0, -1 };         ///< the direction the light travels (any length)
  double Intensity[3] = { 1, 1, 1 }; ///< RGB, >= 0
};

/// Phong shading with gradient normals. With c the colour TF at f, N the unit normal,
/// L_l the unit direction towards light l, V towards the eye and H_l = (L_l + V) / |L_l + V|:
///   C = ka c + cue(x) sum_l I_l [kd c max(N.L_l, 0) + ks max(N.H_l, 0)^n]
/// where the specular term is taken only where N.L_l > 0 (and not at all for a light
/// straight behind the volume, L_l = -V, where H_l does not exist). Where grad f = 0 there
/// is no normal: C = ka c, ambient only, and no zero vector is ever normalised.
/// cue(x) = 1 / (k1 + k2 d(x)) with depth cueing on, d(x) >= 0 the distance along the
/// view direction from the front of the grid's bounding box (its corner nearest the eye;
/// the whole volume's, for a LevoyPiece); 1 with depth cueing off. The view is parallel
/// (one view direction for all voxels). Colours are finite and >= 0 for every finite
/// setting: where the true value exceeds float it is stored as FLT_MAX. Settings within
/// 1e+-60 of the ordinary range (coefficients, summed intensities, k1, k1 + k2 d) take
/// plain double arithmetic; beyond it every term is computed with a wide exponent.
struct PhongSettings
{
  // vtkVolumeProperty's defaults.
  double Ambient = 0.1;
  double Diffuse = 0.7;
  double Specular = 0.2;
  double SpecularPower = 10.0;
  /// The direction of projection: from the eye into the scene (any length).
  Vec3 ViewDirection{ 0, 0, -1 };
  std::vector<DirectionalLight> Lights;
  /// On: N = +-grad f / |grad f|, the sign that faces the eye (both sides of a surface
  /// are lit, as OpenGL's two-sided lighting). Off: N = -grad f / |grad f|, pointing
  /// towards lower values (out of dense objects, VTK's volume shading convention).
  bool TwoSided = true;
  bool DepthCueing = false;
  double DepthCueConstant = 1.0; ///< k1, > 0
  double DepthCueSlope = 0.0;    ///< k2, per world length, >= 0
};

/// Checks shading parameters and returns a copy with defined substitutes (all errors):
/// a coefficient or exponent not finite and >= 0 takes vtkVolumeProperty's default; a
/// zero or non-finite view direction becomes (0, 0, -1); a light with a zero or
/// non-finite direction, or an intensity not finite and >= 0, is dropped; depth-cue
/// constants outside k1 > 0, k2 >= 0 (or not finite) become k1 = 1, k2 = 0.
PhongSettings Sanitize(const PhongSettings& settings, Diagnostics* messages);

/// Shades every point of `field` into `rgba` (4 floats per point: non-premultiplied
/// colour C and opacity alpha). alpha is opacity[p] clamped to [0, 1] (NaN -> 0), or 1
/// if `opacity` is null. A point whose stencil holds a non-finite value gets (0, 0, 0, 0);
/// an invalid field geometry gives zeros everywhere. Settings are sanitised first.
LevoyStats Shade(const GridField& field, const ColourTable& colours, const PhongSettings& settings,
  const float* opacity, float* rgba, const ParallelFor& parallelFor = SerialFor,
  const ProgressCallback& progress = {});

/// Shade for the output box of `piece` only: `rgba` holds its points (x fastest),
/// `opacity` (may be null) one value per point of the field, ghost layer included; d(x)
/// is measured from the front of the piece's whole volume. A piece that does not fit
/// the field writes nothing and returns Completed = false.
LevoyStats Shade(const GridField& field, const LevoyPiece& piece, const ColourTable& colours,
  const PhongSettings& settings, const float* opacity, float* rgba,
  const ParallelFor& parallelFor = SerialFor, const ProgressCallback& progress = {});

} // namespace vo
