#include "vtkOpticalModelRayCaster.h"

#include "vtkVolumeOpticsInternals.h"

#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRenderCore.h"

#include "vtkDataSetAttributes.h"
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cstring>

vtkStandardNewMacro(vtkOpticalModelRayCaster);
vtkCxxSetObjectMacro(vtkOpticalModelRayCaster, VolumeProperty, vtkVolumeProperty);
vtkCxxSetObjectMacro(vtkOpticalModelRayCaster, Camera, vtkCamera);
vtkCxxSetObjectMacro(vtkOpticalModelRayCaster, VolumeMatrix, vtkMatrix4x4);

namespace
{
/// Near and far distances that enclose the box `bounds` as seen by `camera`; false if the
/// box lies entirely behind the eye (nothing of it can be seen).
bool EnclosingClippingRange(vtkCamera* camera, const double bounds[6], double range[2])
{
  const double* eye = camera->GetPosition();
  const double* dop = camera->GetDirectionOfProjection();
  double lo = 1e300, hi = -1e300;
  for (int corner = 0; corner < 8; ++corner)
  {
    const double p[3] = { bounds[(corner & 1) ? 1 : 0], bounds[(corner & 2) ? 3 : 2],
      bounds[(corner & 4) ? 5 : 4] };
    const double d = (p[0] - eye[0]) * dop[0] + (p[1] - eye[1]) * dop[1] + (p[2] - eye[2]) * dop[2];
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  // A margin so that faces lying on the box are inside; the near plane stays in front of
  // the eye (a 1e-3 ratio, vtkRenderer's default for 24-bit depth).
  if (!(hi > 0))
  {
    return false;
  }
  const double margin = 1e-3 * std::max(hi - lo, 1e-300);
  range[1] = std::max(hi + margin, 1e-300);
  range[0] = std::max(lo - margin, 1e-3 * range[1]);
  return true;
}
}

vtkOpticalModelRayCaster::vtkOpticalModelRayCaster()
  : LastPlan(vtkOpticalModelEffectPlan::New())
  , Core(new vtkOpticalModelRenderCore(this))
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
  // Input array 0 is the scalars rendered: by default the active point scalars, else the
  // active cell scalars (vtkAbstractMapper's default scalar mode).
  this->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS_THEN_CELLS,
    vtkDataSetAttributes::SCALARS);
}

vtkIdType vtkOpticalModelRayCaster::GetNumberOfVolumeBuilds() const
{
  return static_cast<vtkIdType>(this->Core->GetVolumeBuildCount());
}

bool vtkOpticalModelRayCaster::GetReadsInputInPlace() const
{
  return this->Core->ReadsInputInPlace();
}

vtkOpticalModelRayCaster::~vtkOpticalModelRayCaster()
{
  this->LastPlan->Delete();
  this->SetVolumeProperty(nullptr);
  this->SetCamera(nullptr);
  this->SetVolumeMatrix(nullptr);
}

vtkMTimeType vtkOpticalModelRayCaster::GetMTime()
{
  vtkMTimeType t = this->Superclass::GetMTime();
  // The property's MTime covers its transfer functions (vtkVolumeProperty::GetMTime).
  for (vtkObject* o : { static_cast<vtkObject*>(this->VolumeProperty),
         static_cast<vtkObject*>(this->Camera), static_cast<vtkObject*>(this->VolumeMatrix) })
  {
    if (o)
    {
      t = std::max(t, o->GetMTime());
    }
  }
  return t;
}

int vtkOpticalModelRayCaster::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  return 1;
}

int vtkOpticalModelRayCaster::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const bool sized = this->OutputSize[0] >= 1 && this->OutputSize[1] >= 1;
  const int w = sized ? this->OutputSize[0] : 1, h = sized ? this->OutputSize[1] : 1;
  int extent[6] = { 0, w - 1, 0, h - 1, 0, 0 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  const double spacing[3] = { 1, 1, 1 }, origin[3] = { 0, 0, 0 };
  outInfo->Set(vtkDataObject::SPACING(), spacing, 3);
  outInfo->Set(vtkDataObject::ORIGIN(), origin, 3);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_FLOAT, 4);
  return 1;
}

int vtkOpticalModelRayCaster::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector*)
{
  // Any pixel may see any voxel: the output's extent (the image plane) says nothing
  // about which part of the volume is needed, so ask for all of it.
  vtkVolumeOpticsInternals::RequestWholeInputExtent(inputVector);
  return 1;
}

vtkOpticalModelEffectPlan* vtkOpticalModelRayCaster::GetLastPlan()
{
  return this->LastPlan;
}

int vtkOpticalModelRayCaster::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkImageData* output = vtkImageData::GetData(outputVector);
  this->LastNumberOfSamples = 0;

  const bool sized = this->OutputSize[0] >= 1 && this->OutputSize[1] >= 1;
  if (!sized)
  {
    vtkErrorMacro(<< "OutputSize " << this->OutputSize[0] << " x " << this->OutputSize[1]
                  << " is not positive; producing a 1 x 1 transparent image.");
  }
  const int w = sized ? this->OutputSize[0] : 1, h = sized ? this->OutputSize[1] : 1;
  output->SetExtent(0, w - 1, 0, h - 1, 0, 0);
  output->SetSpacing(1, 1, 1);
  output->SetOrigin(0, 0, 0);
  vtkNew<vtkFloatArray> radiance;
  radiance->SetName("Radiance");
  radiance->SetNumberOfComponents(4);
  radiance->SetNumberOfTuples(static_cast<vtkIdType>(w) * h);
  vtkNew<vtkFloatArray> transmittance;
  transmittance->SetName("Transmittance");
  transmittance->SetNumberOfTuples(static_cast<vtkIdType>(w) * h);
  output->GetPointData()->SetScalars(radiance);
  output->GetPointData()->AddArray(transmittance);

  vo::Image image;
  image.Resize(w, h);
  image.Clear(); // transparent: the defined result of every failure below
  int association = vtkDataObject::FIELD_ASSOCIATION_POINTS;
  vtkDataArray* scalars =
    input ? this->GetInputArrayToProcess(0, inputVector, association) : nullptr;
  vtkOpticalModelParameters params = vtkOpticalModelParameters::Of(this);
  params.BackgroundRadianceBound = this->BackgroundRadianceBound;
  vtkNew<vtkCamera> camera;
  vo::PixelRays rays;
  bool visible = false; // an unsized output stays the transparent 1 x 1 image announced
  if (sized && !this->Camera)
  {
    vtkErrorMacro(<< "No camera is set; producing a transparent image.");
  }
  else if (sized && this->Core->Prepare(input, scalars,
             association == vtkDataObject::FIELD_ASSOCIATION_CELLS, this->VolumeMatrix,
             this->VolumeProperty, params))
  {
    camera->DeepCopy(this->Camera);
    vtkVolumeOpticsInternals::CopyExplicitProjection(this->Camera, camera.Get());
    visible = true;
    if (this->ResetClippingRange)
    {
      double bounds[6], range[2];
      this->Core->GetWorldBounds(bounds);
      visible = EnclosingClippingRange(camera, bounds, range);
      if (visible)
      {
        camera->SetClippingRange(range);
      }
    }
    // A volume behind the eye is simply not in view: a transparent image, no message.
    visible = visible && !this->Core->VolumeBehindEye(camera) &&
      this->Core->RaysFromCamera(
        camera, static_cast<double>(w) / h, w, h, this->ResetClippingRange, rays);
  }
  if (visible)
  {
    vo::RenderControl control;
    control.Abort = [this]() { return this->GetAbortExecute() != 0; };
    control.Progress = [this](double fraction) { this->UpdateProgress(fraction); };
    this->LastNumberOfSamples = this->Core->Render(rays, nullptr, image, control).Segments;
  }
  this->Core->GetLastPlan(this->LastPlan);
  if (!visible)
  {
    this->LastPlan->Reset(); // a plan of an earlier execution
  }
  std::vector<float> estimate;
  if (visible && this->ComputeErrorEstimate &&
    this->Core->PixelErrorEstimate(rays, nullptr, image, estimate))
  {
    vtkNew<vtkFloatArray> error;
    error->SetName("ErrorEstimate");
    error->SetNumberOfTuples(static_cast<vtkIdType>(w) * h);
    std::copy(estimate.begin(), estimate.end(), error->GetPointer(0));
    output->GetPointData()->AddArray(error);
  }
  std::memcpy(radiance->GetPointer(0), image.Radiance.data(), image.Radiance.size() * sizeof(float));
  std::memcpy(transmittance->GetPointer(0), image.Transmittance.data(),
    image.Transmittance.size() * sizeof(float));
  this->UpdateProgress(1.0);
  return 1;
}

void vtkOpticalModelRayCaster::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "VolumeProperty: " << this->VolumeProperty << "\n";
  os << indent << "Camera: " << this->Camera << "\n";
  os << indent << "VolumeMatrix: " << this->VolumeMatrix << "\n";
  os << indent << "OutputSize: " << this->OutputSize[0] << " x " << this->OutputSize[1] << "\n";
  os << indent << "ResetClippingRange: " << this->ResetClippingRange << "\n";
  vtkOpticalModelRenderCore::PrintParameters(vtkOpticalModelParameters::Of(this), os, indent);
  os << indent << "BackgroundRadianceBound: " << this->BackgroundRadianceBound << "\n";
  os << indent << "LastNumberOfSamples: " << this->LastNumberOfSamples << "\n";
  os << indent << "ComputeErrorEstimate: " << (this->ComputeErrorEstimate ? "On" : "Off") << "\n";
  os << indent << "LastPlan:\n";
  this->LastPlan->PrintSelf(os, indent.GetNextIndent());
}
