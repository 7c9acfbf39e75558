#include "vtkOpticalModelVolumeRepresentation.h"

#include "vtkObjectFactory.h"
#include "vtkOpticalModelVolumeMapper.h"

vtkStandardNewMacro(vtkOpticalModelVolumeRepresentation);

//------------------------------------------------------------------------------
vtkOpticalModelVolumeRepresentation::vtkOpticalModelVolumeRepresentation()
{
  // The superclass made a vtkMultiBlockVolumeMapper; nothing references it yet.
  this->VolumeMapper = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
}

//------------------------------------------------------------------------------
vtkOpticalModelVolumeRepresentation::~vtkOpticalModelVolumeRepresentation() = default;

//------------------------------------------------------------------------------
vtkOpticalModelVolumeMapper* vtkOpticalModelVolumeRepresentation::GetOpticalModelMapper()
{
  // VolumeMapper is only ever assigned in the constructor above.
  return static_cast<vtkOpticalModelVolumeMapper*>(this->VolumeMapper.GetPointer());
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::SetOpticalModel(int model)
{
  this->GetOpticalModelMapper()->SetOpticalModel(model);
}

int vtkOpticalModelVolumeRepresentation::GetOpticalModel()
{
  return this->GetOpticalModelMapper()->GetOpticalModel();
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::SetCompositingOrder(int order)
{
  this->GetOpticalModelMapper()->SetCompositingOrder(order);
}

int vtkOpticalModelVolumeRepresentation::GetCompositingOrder()
{
  return this->GetOpticalModelMapper()->GetCompositingOrder();
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::SetSampleDistance(double distance)
{
  this->GetOpticalModelMapper()->SetSampleDistance(distance);
}

double vtkOpticalModelVolumeRepresentation::GetSampleDistance()
{
  return this->GetOpticalModelMapper()->GetSampleDistance();
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::SetEarlyTerminationError(double error)
{
  this->GetOpticalModelMapper()->SetEarlyTerminationError(error);
}

double vtkOpticalModelVolumeRepresentation::GetEarlyTerminationError()
{
  return this->GetOpticalModelMapper()->GetEarlyTerminationError();
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "OpticalModelMapper:\n";
  this->GetOpticalModelMapper()->PrintSelf(os, indent.GetNextIndent());
}
