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
  , ColumnTerms(width > 0 ? width : 0)
  , RowTerms(height > 0 ? height : 0)
{
  auto terms = [this](std::vector<std::array<double, 4>>& out, int column, int size) {
    for (std::size_t k = 0; k < out.size(); ++k)
    {
      const double ndc = 2.0 * (static_cast<double>(k) + 0.5) / size - 1.0;
      for (int i = 0; i < 4; ++i)
      {
        out[k][i] = this->ClipToWorld(i, column) * ndc;
      }
    }
  };
  terms(this->ColumnTerms, 0, width);
  terms(this->RowTerms, 1, height);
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

Vec3 PixelRays::Unproject(int px, int py, double ndcZ) const
{
  // The same operations in the same order as TransformPoint: the same bits.
  const std::array<double, 4>& c = this->ColumnTerms[static_cast<std::size_t>(px)];
  const std::array<double, 4>& r = this->RowTerms[static_cast<std::size_t>(py)];
  double h[4];
  for (int i = 0; i < 4; ++i)
  {
    h[i] = c[i] + r[i] + this->ClipToWorld(i, 2) * ndcZ + this->ClipToWorld(i, 3);
  }
  const double invW = 1.0 / h[3];
  return { h[0] * invW, h[1] * invW, h[2] * invW };
}

Ray PixelRays::Generate(int px, int py) const
{
  const Vec3 nearPt = this->Unproject(px, py, -1.0);
  const Vec3 farPt = this->Unproject(px, py, 1.0);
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
  const Vec3 nearPt = this->Unproject(px, py, -1.0);
  const Vec3 p = this->Unproject(px, py, 2.0 * depth - 1.0);
  return Length(p - nearPt);
}

} // namespace vo
