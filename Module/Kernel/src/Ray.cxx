#include "vo/Ray.h"

#include <cfloat>
#include <cmath>

namespace vo
{

PixelRays::PixelRays(const Mat4& clipToWorld, Vec3 eye, int width, int height, bool fromEye)
  : ClipToWorld(clipToWorld)
  , Eye(eye)
  , W(width)
  , H(height)
  , FromEye(fromEye)
{
}

PixelRays PixelRays::LookAt(Vec3 eye, Vec3 focalPoint, Vec3 viewUp, double viewAngleDeg,
  bool parallel, double parallelScale, double nearDist, double farDist, int width, int height,
  bool fromEye)
{
  // World-to-view (camera looks down -z), then the OpenGL projection VTK uses.
  const Vec3 f = focalPoint - eye;
  const Vec3 back = (-1.0 / Length(f)) * f;
  Vec3 right = Cross(viewUp, back);
  right = (1.0 / Length(right)) * right;
  const Vec3 up = Cross(back, right);
  Mat4 view;
  for (int c = 0; c < 3; ++c)
  {
    view(0, c) = right[c];
    view(1, c) = up[c];
    view(2, c) = back[c];
  }
  view(0, 3) = -Dot(right, eye);
  view(1, 3) = -Dot(up, eye);
  view(2, 3) = -Dot(back, eye);

  const double aspect = static_cast<double>(width) / height;
  const double n = nearDist, fa = farDist;
  Mat4 proj;
  if (parallel)
  {
    const double h = parallelScale, w = parallelScale * aspect;
    proj(0, 0) = 1.0 / w;
    proj(1, 1) = 1.0 / h;
    proj(2, 2) = -2.0 / (fa - n);
    proj(2, 3) = -(fa + n) / (fa - n);
  }
  else
  {
    const double t = std::tan(0.5 * viewAngleDeg * M_PI / 180.0);
    proj(0, 0) = 1.0 / (t * aspect);
    proj(1, 1) = 1.0 / t;
    proj(2, 2) = -(fa + n) / (fa - n);
    proj(2, 3) = -2.0 * fa * n / (fa - n);
    proj(3, 2) = -1.0;
    proj(3, 3) = 0.0;
  }
  Mat4 clipToWorld;
  Invert(proj * view, clipToWorld);
  return PixelRays(clipToWorld, eye, width, height, fromEye);
}

void PixelRays::PixelToNdc(int px, int py, double& x, double& y) const
{
  x = 2.0 * (px + 0.5) / this->W - 1.0;
  y = 2.0 * (py + 0.5) / this->H - 1.0;
}

Vec3 PixelRays::Unproject(double ndcX, double ndcY, double ndcZ) const
{
  return TransformPoint(this->ClipToWorld, { ndcX, ndcY, ndcZ });
}

Ray PixelRays::Generate(int px, int py) const
{
  double x, y;
  this->PixelToNdc(px, py, x, y);
  const Vec3 nearPt = this->Unproject(x, y, -1.0);
  const Vec3 farPt = this->Unproject(x, y, 1.0);
  const Vec3 span = farPt - nearPt;
  const double len = Length(span);
  Ray r;
  r.Origin = nearPt;
  r.Direction = (1.0 / len) * span;
  r.TMin = 0.0;
  r.TMax = len;
  r.EyeDistance = Dot(nearPt - this->Eye, r.Direction);
  if (this->FromEye && r.EyeDistance > 0)
  {
    r.TMin = -r.EyeDistance;
  }
  return r;
}

double PixelRays::DepthToDistance(int px, int py, double depth) const
{
  double x, y;
  this->PixelToNdc(px, py, x, y);
  const Vec3 nearPt = this->Unproject(x, y, -1.0);
  const Vec3 p = this->Unproject(x, y, 2.0 * depth - 1.0);
  return Length(p - nearPt);
}

bool ClipToBox(Vec3 o, Vec3 d, Vec3 lo, Vec3 hi, double& t0, double& t1)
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
