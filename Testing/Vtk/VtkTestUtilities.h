// Helpers for the VTK-level tests: synthetic volumes, properties, error capture.
#pragma once

#include "vtkOpticalModelRayCaster.h"

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace vo_vtk_test
{

/// Renders the window and returns its w x h RGB in [0, 1], row by row from the bottom.
inline std::vector<float> RenderedRgb(vtkRenderWindow* window, int w, int h)
{
  window->Render();
  vtkNew<vtkFloatArray> rgba;
  window->GetRGBAPixelData(0, 0, w - 1, h - 1, 0, rgba);
  std::vector<float> rgb(3 * static_cast<std::size_t>(w) * h);
  for (int i = 0; i < w * h; ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * i + c] = rgba->GetValue(4 * i + c);
    }
  }
  return rgb;
}

/// Records the error and warning messages an object raises (and keeps them off stderr).
class MessageLog
{
public:
  explicit MessageLog(vtkObject* watched)
  {
    this->Callback->SetClientData(this);
    this->Callback->SetCallback(&MessageLog::Record);
    watched->AddObserver(vtkCommand::ErrorEvent, this->Callback);
    watched->AddObserver(vtkCommand::WarningEvent, this->Callback);
  }
  bool Has(const std::string& fragment) const
  {
    for (const auto& m : this->Messages)
    {
      if (m.find(fragment) != std::string::npos)
      {
        return true;
      }
    }
    return false;
  }
  std::size_t Count() const { return this->Messages.size(); }
  /// Number of messages that contain `fragment`.
  std::size_t Count(const std::string& fragment) const
  {
    std::size_t n = 0;
    for (const auto& m : this->Messages)
    {
      n += m.find(fragment) != std::string::npos ? 1 : 0;
    }
    return n;
  }
  std::string All() const
  {
    std::string s;
    for (const auto& m : this->Messages)
    {
      s += m + "\n";
    }
    return s;
  }

private:
  static void Record(vtkObject*, unsigned long, void* self, void* callData)
  {
    static_cast<MessageLog*>(self)->Messages.emplace_back(
      callData ? static_cast<const char*>(callData) : "");
  }
  vtkNew<vtkCallbackCommand> Callback;
  std::vector<std::string> Messages;
};

/// A float image with dims n, spacing, origin, and point scalars f(x, y, z) at world
/// positions (identity direction).
inline vtkSmartPointer<vtkImageData> MakeImage(const int n[3], const double spacing[3],
  const double origin[3], const std::function<double(double, double, double)>& f)
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(n[0], n[1], n[2]);
  img->SetSpacing(spacing[0], spacing[1], spacing[2]);
  img->SetOrigin(origin[0], origin[1], origin[2]);
  vtkNew<vtkFloatArray> s;
  s->SetName("f");
  s->SetNumberOfTuples(img->GetNumberOfPoints());
  vtkIdType id = 0;
  for (int k = 0; k < n[2]; ++k)
  {
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i, ++id)
      {
        s->SetValue(id,
          static_cast<float>(f(origin[0] + i * spacing[0], origin[1] + j * spacing[1],
            origin[2] + k * spacing[2])));
      }
    }
  }
  img->GetPointData()->SetScalars(s);
  return img;
}

/// A property with piecewise-linear colour and opacity given as (scalar, value) nodes.
inline vtkSmartPointer<vtkVolumeProperty> MakeProperty(
  const std::vector<std::pair<double, double>>& opacity,
  const std::vector<std::pair<double, std::array<double, 3>>>& colour, double unitDistance,
  bool linear = true)
{
  auto p = vtkSmartPointer<vtkVolumeProperty>::New();
  vtkNew<vtkPiecewiseFunction> o;
  for (const auto& n : opacity)
  {
    o->AddPoint(n.first, n.second);
  }
  vtkNew<vtkColorTransferFunction> c;
  for (const auto& n : colour)
  {
    c->AddRGBPoint(n.first, n.second[0], n.second[1], n.second[2]);
  }
  p->SetScalarOpacity(o);
  p->SetColor(c);
  p->SetScalarOpacityUnitDistance(unitDistance);
  p->SetInterpolationType(linear ? VTK_LINEAR_INTERPOLATION : VTK_NEAREST_INTERPOLATION);
  p->ShadeOff();
  return p;
}

/// A parallel camera looking down -z at (cx, cy), 10 above `top`, half height 0.5.
inline vtkSmartPointer<vtkCamera> TopDown(double cx, double cy, double top)
{
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->ParallelProjectionOn();
  cam->SetParallelScale(0.5);
  cam->SetFocalPoint(cx, cy, 0);
  cam->SetPosition(cx, cy, top + 10);
  cam->SetViewUp(0, 1, 0);
  return cam;
}

/// A ray caster of `img` with property `p` seen by `camera` onto a w x h image.
inline vtkSmartPointer<vtkOpticalModelRayCaster> MakeCaster(
  vtkImageData* img, vtkVolumeProperty* p, vtkCamera* camera, int w, int h)
{
  auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  rc->SetInputData(img);
  rc->SetVolumeProperty(p);
  rc->SetCamera(camera);
  rc->SetOutputSize(w, h);
  return rc;
}

/// The ray caster's output: premultiplied RGBA and transmittance per pixel.
struct Output
{
  std::vector<float> Rgba, T;
  int W = 0, H = 0;
};

/// Updates the caster and copies its two output arrays.
inline Output Execute(vtkOpticalModelRayCaster* rc)
{
  rc->Update();
  vtkImageData* out = rc->GetOutput();
  Output o;
  int dims[3];
  out->GetDimensions(dims);
  o.W = dims[0];
  o.H = dims[1];
  auto* rad = vtkFloatArray::SafeDownCast(out->GetPointData()->GetArray("Radiance"));
  auto* tr = vtkFloatArray::SafeDownCast(out->GetPointData()->GetArray("Transmittance"));
  EXPECT_NE(rad, nullptr);
  EXPECT_NE(tr, nullptr);
  if (rad && tr)
  {
    EXPECT_EQ(rad->GetNumberOfComponents(), 4);
    o.Rgba.assign(rad->GetPointer(0), rad->GetPointer(0) + 4 * rad->GetNumberOfTuples());
    o.T.assign(tr->GetPointer(0), tr->GetPointer(0) + tr->GetNumberOfTuples());
  }
  return o;
}

inline bool AllFinite(const Output& o)
{
  for (float v : o.Rgba)
  {
    if (!std::isfinite(v))
    {
      return false;
    }
  }
  for (float v : o.T)
  {
    if (!std::isfinite(v))
    {
      return false;
    }
  }
  return true;
}

/// Radiance 0 and transmittance 1 everywhere (and not empty).
inline bool Transparent(const Output& o)
{
  for (float v : o.Rgba)
  {
    if (v != 0.f)
    {
      return false;
    }
  }
  for (float v : o.T)
  {
    if (v != 1.f)
    {
      return false;
    }
  }
  return !o.T.empty();
}

/// The mapper tests' scene: a Gaussian blob on an anisotropic 24 x 20 x 18 grid, its
/// transfer functions (opaque core, faint rim) and a perspective camera looking at it.
inline vtkSmartPointer<vtkImageData> MapperBlob()
{
  const int n[3] = { 24, 20, 18 };
  const double sp[3] = { 0.5, 0.6, 0.7 };
  const double origin[3] = { 0, 0, 0 };
  return MakeImage(n, sp, origin, [](double x, double y, double z) {
    const double dx = x - 5.5, dy = y - 5.5, dz = z - 6.0;
    return 100.0 * std::exp(-(dx * dx + dy * dy + dz * dz) / 12.0);
  });
}

inline vtkSmartPointer<vtkVolumeProperty> MapperBlobProperty()
{
  return MakeProperty({ { 0, 0.0 }, { 20, 0.05 }, { 60, 0.4 }, { 100, 0.9 } },
    { { 0, { 0.1, 0.2, 1.0 } }, { 50, { 1.0, 0.6, 0.2 } }, { 100, { 1.0, 1.0, 0.9 } } }, 1.0);
}

inline void LookAtMapperBlob(vtkCamera* cam)
{
  cam->SetFocalPoint(5.8, 5.7, 6.0);
  cam->SetPosition(18, 14, 30);
  cam->SetViewUp(0, 1, 0);
  cam->SetViewAngle(30);
}

} // namespace vo_vtk_test
