// Renders a 4^3 homogeneous cube window-free through the installed library and checks
// the closed form T = (1 - alpha)^(D / u) at the centre pixel.
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <iostream>

int main()
{
  vtkNew<vtkImageData> cube;
  cube->SetDimensions(4, 4, 4);
  cube->AllocateScalars(VTK_FLOAT, 1);
  static_cast<vtkFloatArray*>(cube->GetPointData()->GetScalars())->Fill(1.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0.5);
  opacity->AddPoint(2, 0.5);
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(0, 1, 1, 1);
  vtkNew<vtkVolumeProperty> property;
  property->SetScalarOpacity(opacity);
  property->SetColor(colour);
  vtkNew<vtkCamera> camera;
  camera->ParallelProjectionOn();
  camera->SetParallelScale(1);
  camera->SetFocalPoint(1.5, 1.5, 0);
  camera->SetPosition(1.5, 1.5, 10);
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(cube);
  caster->SetVolumeProperty(property);
  caster->SetCamera(camera);
  caster->SetOutputSize(3, 3);
  caster->Update();
  const float t = static_cast<vtkFloatArray*>(
    caster->GetOutput()->GetPointData()->GetArray("Transmittance"))->GetValue(4);
  const double want = std::pow(0.5, 3.0); // D = 3 unit distances
  std::cout << "transmittance " << t << " expected " << want << "\n";
  return std::fabs(t - want) < 1e-6 ? 0 : 1;
}
