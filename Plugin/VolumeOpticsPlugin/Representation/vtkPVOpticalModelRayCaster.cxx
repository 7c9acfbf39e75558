#include "vtkPVOpticalModelRayCaster.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolumeProperty.h"

#include <algorithm> // for std::max

vtkStandardNewMacro(vtkPVOpticalModelRayCaster);

//------------------------------------------------------------------------------
vtkPVOpticalModelRayCaster::vtkPVOpticalModelRayCaster()
{
  this->SetCamera(this->OwnCamera);
  this->SetVolumeProperty(this->OwnProperty);
}

//------------------------------------------------------------------------------
vtkPVOpticalModelRayCaster::~vtkPVOpticalModelRayCaster() = default;

//------------------------------------------------------------------------------
// Each camera or property setter changes the owned object, then marks this filter
// modified so that the pipeline re-executes.
void vtkPVOpticalModelRayCaster::SetCameraPosition(double x, double y, double z)
{
  this->OwnCamera->SetPosition(x, y, z);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetCameraFocalPoint(double x, double y, double z)
{
  this->OwnCamera->SetFocalPoint(x, y, z);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetCameraViewUp(double x, double y, double z)
{
  this->OwnCamera->SetViewUp(x, y, z);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetCameraViewAngle(double degrees)
{
  this->OwnCamera->SetViewAngle(degrees);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetCameraParallelProjection(bool parallel)
{
  this->OwnCamera->SetParallelProjection(parallel);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetCameraParallelScale(double scale)
{
  this->OwnCamera->SetParallelScale(scale);
  this->Modified();
}

//------------------------------------------------------------------------------
void vtkPVOpticalModelRayCaster::SetColorTransferFunction(vtkColorTransferFunction* colors)
{
  this->OwnProperty->SetColor(colors);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetScalarOpacityFunction(vtkPiecewiseFunction* opacity)
{
  this->OwnProperty->SetScalarOpacity(opacity);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetScalarOpacityUnitDistance(double distance)
{
  this->OwnProperty->SetScalarOpacityUnitDistance(distance);
  this->Modified();
}

void vtkPVOpticalModelRayCaster::SetInterpolationType(int type)
{
  this->OwnProperty->SetInterpolationType(type);
  this->Modified();
}

//------------------------------------------------------------------------------
vtkMTimeType vtkPVOpticalModelRayCaster::GetMTime()
{
  vtkMTimeType time = std::max(this->Superclass::GetMTime(), this->OwnCamera->GetMTime());
  time = std::max(time, this->OwnProperty->GetMTime());
  if (vtkColorTransferFunction* colors = this->OwnProperty->GetRGBTransferFunction(0))
  {
    time = std::max(time, colors->GetMTime());
  }
  if (vtkPiecewiseFunction* opacity = this->OwnProperty->GetScalarOpacity(0))
  {
    time = std::max(time, opacity->GetMTime());
  }
  return time;
}

//------------------------------------------------------------------------------
void vtkPVOpticalModelRayCaster::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
