// Helpers for the VTK-level tests: synthetic volumes, properties, error capture.
#pragma once

#include "vtkCallbackCommand.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace vo_vtk_test
{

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

} // namespace vo_vtk_test
