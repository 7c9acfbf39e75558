// VolumeOptics kernel: viewing rays over a pixel grid, and ray/box clipping.
#pragma once

#include "vo/Math.h"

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

  Ray Generate(int px, int py) const;

  /// The same camera over a width x height grid of pixels (e.g. a sparse grid of check
  /// rays spread over the frame).
  PixelRays Resampled(int width, int height) const
  {
    return PixelRays(this->ClipToWorld, this->Eye, width, height, this->FromEye);
  }

  /// Distance along the ray of pixel (px, py) to the point at window depth
  /// `depth` in [0, 1] (OpenGL depth-buffer convention: 0 near, 1 far).
  double DepthToDistance(int px, int py, double depth) const;

private:
  Vec3 Unproject(double ndcX, double ndcY, double ndcZ) const;
  void PixelToNdc(int px, int py, double& x, double& y) const;

  Mat4 ClipToWorld;
  Vec3 Eye;
  int W = 0;
  int H = 0;
  bool FromEye = false;
};

/// The part [t0, t1] of a ray's parameter range that lies in the closed box
/// [lo, hi] of an affine space; the ray is given in that space (point o, direction d,
/// not necessarily unit). Robust to zero direction components (no 0 * inf), origins
/// inside or on a face, and grazing rays: a ray that only touches an edge or a corner
/// gives an empty range, a ray lying in a face plane runs along the face (the box is
/// closed). Returns false if the clipped range is empty (t0 >= t1).
bool ClipToBox(Vec3 o, Vec3 d, Vec3 lo, Vec3 hi, double& t0, double& t1);

} // namespace vo
