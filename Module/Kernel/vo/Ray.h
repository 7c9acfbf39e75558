// VolumeOptics kernel: viewing rays over a pixel grid, and ray/box clipping.
#pragma once

#include "vo/Math.h"

#include <array>
#include <cfloat>
#include <cmath>
#include <vector>

namespace vo
{

/// A ray o + t d with |d| = 1, so t is a distance in world units; valid for t in
/// [TMin, TMax] (the near and far planes of the camera, or a depth-buffer surface).
/// t + EyeDistance is the distance from the eye (perspective) or from the eye's plane
/// (parallel): sampling lattices are anchored there, so that moving the clipping planes
/// does not move the samples.
struct Ray
{
  Vec3 Origin;
  Vec3 Direction;
  double TMin = 0;
  double TMax = 0;
  double EyeDistance = 0;
};

/// The viewing rays of a camera, one through the centre of each pixel of a
/// Width x Height grid whose pixel (0, 0) is the lower-left one (VTK's image order).
///
/// The camera is given by its clip-to-world matrix (the inverse of VTK's composite
/// projection-view matrix), so perspective and parallel projections, off-axis
/// frusta and tiled viewports all go through one path. Rays start on the near plane
/// and end on the far plane, as VTK's own mappers clip them; `eye` is the camera position.
/// With `fromEye`, rays whose near point lies in front of the eye start at the eye
/// (perspective) or at the eye's plane (parallel) instead: a renderer without a depth
/// buffer has no reason to lose the medium between the eye and the near plane. Ray
/// origins stay on the near plane (TMin becomes -EyeDistance), so the samples and the
/// depth-buffer distances do not move.
class PixelRays
{
public:
  PixelRays() = default;
  PixelRays(const Mat4& clipToWorld, Vec3 eye, int width, int height, bool fromEye = false);

  /// A camera from look-at parameters; viewAngleDeg is the full vertical angle
  /// (vtkCamera::ViewAngle), parallelScale the half height (vtkCamera::ParallelScale).
  static PixelRays LookAt(Vec3 eye, Vec3 focalPoint, Vec3 viewUp, double viewAngleDeg,
    bool parallel, double parallelScale, double nearDist, double farDist, int width, int height,
    bool fromEye = false);

  int Width() const { return this->W; }
  int Height() const { return this->H; }

  /// The ray through the centre of pixel (px, py), 0 <= px < Width(), 0 <= py < Height().
  Ray Generate(int px, int py) const;

  /// The world point at normalised device coordinates (x, y, z), each in [-1, 1] inside
  /// the view volume.
  Vec3 UnprojectNdc(double x, double y, double z) const
  {
    return TransformPoint(this->ClipToWorld, { x, y, z });
  }

  /// The same camera over a width x height grid of pixels (e.g. a sparse grid of check
  /// rays spread over the frame).
  PixelRays Resampled(int width, int height) const
  {
    return PixelRays(this->ClipToWorld, this->Eye, width, height, this->FromEye);
  }

  /// Distance along the ray of pixel (px, py) (in the grid, as for Generate) to the point at window depth
  /// `depth` in [0, 1] (OpenGL depth-buffer convention: 0 near, 1 far).
  double DepthToDistance(int px, int py, double depth) const;

private:
  /// The world point of pixel (px, py) at normalised device depth ndcZ: bit for bit
  /// TransformPoint(ClipToWorld, (x, y, ndcZ)) at the pixel's centre, from the terms below.
  Vec3 Unproject(int px, int py, double ndcZ) const;

  Mat4 ClipToWorld;
  Vec3 Eye;
  int W = 0;
  int H = 0;
  bool FromEye = false;
  /// Per column the products ClipToWorld(i, 0) * x and per row ClipToWorld(i, 1) * y at
  /// the pixel centres' device coordinates: a ray then costs only the sums and divisions
  /// (ray set-up was 12-22 % of a frame when each ray formed them).
  std::vector<std::array<double, 4>> ColumnTerms, RowTerms;
};

/// The part [t0, t1] of a ray's parameter range that lies in the closed box
/// [lo, hi] of an affine space; the ray is given in that space (point o, direction d,
/// not necessarily unit). Robust to zero direction components (no 0 * inf), origins
/// inside or on a face, and grazing rays: a ray that only touches an edge or a corner
/// gives an empty range, a ray lying in a face plane runs along the face (the box is
/// closed). Returns false if the clipped range is empty (t0 >= t1).
inline bool ClipToBox(Vec3 o, Vec3 d, Vec3 lo, Vec3 hi, double& t0, double& t1)
{
  for (int k = 0; k < 3; ++k)
  {
    // A direction component this small cannot cross the slab within any finite t
    // we could represent; treating it as zero avoids 0 * inf = NaN for origins on a face.
    if (std::fabs(d[k]) <= DBL_MIN)
    {
      if (!(o[k] >= lo[k] && o[k] <= hi[k]))
      {
        return false;
      }
      continue;
    }
    const double inv = 1.0 / d[k];
    double a = (lo[k] - o[k]) * inv;
    double b = (hi[k] - o[k]) * inv;
    if (a > b)
    {
      const double tmp = a;
      a = b;
      b = tmp;
    }
    // Written so that a NaN bound (from inf - inf on absurd inputs) never widens the range.
    if (a > t0)
    {
      t0 = a;
    }
    if (b < t1)
    {
      t1 = b;
    }
    if (!(t0 < t1))
    {
      return false;
    }
  }
  return t0 < t1;
}


} // namespace vo
