#include "vtkLevoyShader.h"

#include "vtkLevoyInternals.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataObject.h"
#include "vtkDemandDrivenPipeline.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <algorithm>

vtkStandardNewMacro(vtkLevoyShader);
vtkCxxSetObjectMacro(vtkLevoyShader, ColorTransferFunction, vtkColorTransferFunction);
vtkCxxSetObjectMacro(vtkLevoyShader, Camera, vtkCamera);

namespace
{
// Integer scalars spanning at most this many values get one table entry per value.
constexpr double MaxExactTableSize = 1 << 20;

vo::Vec3 TransformedPoint(vtkMatrix4x4* m, const double p[3])
{
  const double in[4] = { p[0], p[1], p[2], 1.0 };
  double out[4];
  m->MultiplyPoint(in, out);
  return { out[0] / out[3], out[1] / out[3], out[2] / out[3] };
}
}

/// The output array of the last execution, for reuse (vtkLevoyInternals::OutputArray).
struct vtkLevoyShader::Cache
{
  vtkSmartPointer<vtkFloatArray> RGBA;
};

vtkLevoyShader::vtkLevoyShader()
  : Lights(vtkLightCollection::New())
  , ArrayCache(new Cache)
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
  this->SetOpacityArrayName(vtkLevoyInternals::OpacityName);
}

vtkLevoyShader::~vtkLevoyShader()
{
  this->SetColorTransferFunction(nullptr);
  this->SetCamera(nullptr);
  this->SetOpacityArrayName(nullptr);
  this->Lights->Delete();
}

void vtkLevoyShader::AddLightDirection(double dx, double dy, double dz, double intensity)
{
  // Checked at execution (vo::Sanitize), where the message can say what is done instead.
  this->LightDirections.push_back({ dx, dy, dz, intensity });
  this->Modified();
}

void vtkLevoyShader::RemoveAllLightDirections()
{
  if (!this->LightDirections.empty())
  {
    this->LightDirections.clear();
    this->Modified();
  }
}

void vtkLevoyShader::AddLight(vtkLight* light)
{
  if (light)
  {
    this->Lights->AddItem(light);
    this->Modified();
  }
}

void vtkLevoyShader::RemoveAllLights()
{
  if (this->Lights->GetNumberOfItems() > 0)
  {
    this->Lights->RemoveAllItems();
    this->Modified();
  }
}

vtkMTimeType vtkLevoyShader::GetMTime()
{
  vtkMTimeType t = std::max(this->Superclass::GetMTime(), this->Lights->GetMTime());
  if (this->ColorTransferFunction)
  {
    t = std::max(t, this->ColorTransferFunction->GetMTime());
  }
  if (this->Camera)
  {
    t = std::max(t, this->Camera->GetMTime());
  }
  vtkCollectionSimpleIterator it;
  this->Lights->InitTraversal(it);
  while (vtkLight* light = this->Lights->GetNextLight(it))
  {
    t = std::max(t, light->GetMTime());
  }
  return t;
}

int vtkLevoyShader::RequestInformation(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->Superclass::RequestInformation(request, inputVector, outputVector))
  {
    return 0;
  }
  vtkDataObject::SetPointDataActiveScalarInfo(
    outputVector->GetInformationObject(0), VTK_FLOAT, 4);
  vtkLevoyInternals::DeclareSubExtents(outputVector);
  return 1;
}

int vtkLevoyShader::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // Every point needs its neighbours: one ghost layer around the requested extent.
  vtkLevoyInternals::RequestGhostLayer(inputVector, outputVector);
  return 1;
}

int vtkLevoyShader::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  namespace vi = vtkLevoyInternals;
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkImageData* output = vtkImageData::GetData(outputVector);
  this->LastNumberOfBadStencils = 0;
  vi::Piece piece;
  if (!vi::PassInput(this, inputVector, outputVector, input, output, piece))
  {
    return 1;
  }
  const vtkIdType n = output->GetNumberOfPoints();
  const bool keep = !this->GetOutputInformation(0)->Get(vtkDemandDrivenPipeline::RELEASE_DATA());
  auto rgba = vi::OutputArray(this->ArrayCache->RGBA, keep, vi::RGBAName, 4, n);
  // Added, then made active: SetScalars would drop the input's scalars from the output.
  output->GetPointData()->AddArray(rgba);
  output->GetPointData()->SetActiveScalars(vi::RGBAName);

  if (n == 0 && !piece.WholeIsEmpty)
  {
    this->UpdateProgress(1.0);
    return 1; // an empty piece of a non-empty volume: nothing to compute
  }
  int association = vtkDataObject::FIELD_ASSOCIATION_POINTS;
  vtkDataArray* scalars = this->GetInputArrayToProcess(0, inputVector, association);
  vi::RunThreaded(this->NumberOfThreads, [&]() {
    vi::Field field;
    if (!vi::PrepareField(this, input, scalars,
          association == vtkDataObject::FIELD_ASSOCIATION_CELLS, field))
    {
      vi::Zero(rgba); // transparent black: the defined output of every failure
      this->LastNumberOfBadStencils = n;
      return;
    }
    if (!this->ColorTransferFunction)
    {
      vtkErrorMacro(<< "No colour transfer function is set; the output is RGBA = 0.");
      vi::Zero(rgba);
      this->LastNumberOfBadStencils = n;
      return;
    }

    // The colour TF sampled over the finite data range.
    const double lo = field.Range[0], hi = field.Range[1];
    int entries = this->ColorTableSize;
    if (lo == hi)
    {
      entries = 1;
    }
    else if (field.Integral && hi - lo + 1 <= MaxExactTableSize)
    {
      entries = static_cast<int>(hi - lo) + 1; // entry e at the integer lo + e: exact
    }
    std::vector<double> table(3 * static_cast<std::size_t>(entries));
    this->ColorTransferFunction->GetTable(lo, hi, entries, table.data());
    const vo::ColourTable colours(lo, hi, std::vector<float>(table.begin(), table.end()));

    // The opacity, one per input point (ghost layer included): copied, or 1 if there is none.
    const vtkIdType inputPoints = input->GetNumberOfPoints();
    std::vector<float> alphaStore;
    const float* alpha = nullptr;
    vtkDataArray* opacity = this->OpacityArrayName
      ? input->GetPointData()->GetArray(this->OpacityArrayName)
      : nullptr;
    if (!opacity)
    {
      vtkWarningMacro(<< "The input has no point array \""
                      << (this->OpacityArrayName ? this->OpacityArrayName : "")
                      << "\" (run vtkLevoyClassifier first); every voxel gets opacity 1.");
    }
    else if (opacity->GetNumberOfComponents() != 1 || opacity->GetNumberOfTuples() != inputPoints)
    {
      vtkErrorMacro(<< "The opacity array \"" << this->OpacityArrayName << "\" has "
                    << opacity->GetNumberOfComponents() << " components and "
                    << opacity->GetNumberOfTuples() << " tuples; one per point is needed. "
                    << "Every voxel gets opacity 0.");
      alphaStore.assign(static_cast<std::size_t>(inputPoints), 0.0f);
      alpha = alphaStore.data();
    }
    else
    {
      if (vtkFloatArray* f = vtkFloatArray::SafeDownCast(opacity))
      {
        alpha = f->GetPointer(0);
      }
      else
      {
        alphaStore.resize(static_cast<std::size_t>(inputPoints));
        for (vtkIdType i = 0; i < inputPoints; ++i)
        {
          alphaStore[i] = static_cast<float>(opacity->GetComponent(i, 0));
        }
        alpha = alphaStore.data();
      }
      vtkIdType outside = 0;
      for (vtkIdType i = 0; i < inputPoints; ++i)
      {
        outside += !(alpha[i] >= 0.0f && alpha[i] <= 1.0f);
      }
      if (outside > 0)
      {
        vtkWarningMacro(<< outside
                        << " opacities are outside [0, 1] or NaN; they are clamped (NaN -> 0).");
      }
    }

    // Phong parameters and lights.
    vo::PhongSettings s;
    s.Ambient = this->Ambient;
    s.Diffuse = this->Diffuse;
    s.Specular = this->Specular;
    s.SpecularPower = this->SpecularPower;
    const double* dop = this->Camera ? this->Camera->GetDirectionOfProjection() : this->ViewDirection;
    s.ViewDirection = { dop[0], dop[1], dop[2] };
    s.TwoSided = this->TwoSidedLighting;
    s.DepthCueing = this->DepthCueing;
    s.DepthCueConstant = this->DepthCueConstant;
    s.DepthCueSlope = this->DepthCueSlope;
    for (const auto& d : this->LightDirections)
    {
      s.Lights.push_back({ { d[0], d[1], d[2] }, { d[3], d[3], d[3] } });
    }
    vtkCollectionSimpleIterator it;
    this->Lights->InitTraversal(it);
    int index = 0;
    while (vtkLight* light = this->Lights->GetNextLight(it))
    {
      const int which = index++;
      if (!light->GetSwitch())
      {
        continue;
      }
      if (light->GetPositional())
      {
        vtkWarningMacro(<< "vtkLight " << which
                        << " is positional; it is used as a directional light (Levoy's "
                           "lights are at infinity).");
      }
      vo::Vec3 direction;
      const double* p = light->GetPosition();
      const double* f = light->GetFocalPoint();
      if (light->LightTypeIsHeadlight())
      {
        direction = s.ViewDirection;
      }
      else if (light->LightTypeIsCameraLight())
      {
        if (!this->Camera)
        {
          vtkErrorMacro(<< "vtkLight " << which
                        << " is a camera light but no Camera is set; the light is ignored.");
          continue;
        }
        vtkMatrix4x4* m = this->Camera->GetCameraLightTransformMatrix();
        direction = TransformedPoint(m, f) - TransformedPoint(m, p);
      }
      else
      {
        direction = { f[0] - p[0], f[1] - p[1], f[2] - p[2] };
      }
      const double intensity = light->GetIntensity();
      const double* colour = light->GetDiffuseColor();
      s.Lights.push_back(
        { direction, { intensity * colour[0], intensity * colour[1], intensity * colour[2] } });
    }
    if (this->LightDirections.empty() && this->Lights->GetNumberOfItems() == 0)
    {
      s.Lights.push_back({ s.ViewDirection, { 1, 1, 1 } }); // vtkRenderer's automatic headlight
    }
    vo::Diagnostics messages;
    s = vo::Sanitize(s, &messages);
    vi::Report(this, messages);

    const vo::LevoyStats stats = vo::Shade(field.View, piece.Kernel, colours, s, alpha,
      rgba->GetPointer(0), vi::SMPFor(field.View.Dims[0]), vi::Progress(this));
    this->LastNumberOfBadStencils = stats.BadStencils;
  });
  this->UpdateProgress(1.0);
  return 1;
}

void vtkLevoyShader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ColorTransferFunction: " << this->ColorTransferFunction << "\n";
  os << indent << "Ambient: " << this->Ambient << "\n";
  os << indent << "Diffuse: " << this->Diffuse << "\n";
  os << indent << "Specular: " << this->Specular << "\n";
  os << indent << "SpecularPower: " << this->SpecularPower << "\n";
  os << indent << "LightDirections (direction, intensity): " << this->LightDirections.size() << "\n";
  for (const auto& d : this->LightDirections)
  {
    os << indent.GetNextIndent() << "(" << d[0] << ", " << d[1] << ", " << d[2] << "), " << d[3]
       << "\n";
  }
  os << indent << "Lights: " << this->Lights->GetNumberOfItems() << "\n";
  os << indent << "ViewDirection: (" << this->ViewDirection[0] << ", " << this->ViewDirection[1]
     << ", " << this->ViewDirection[2] << ")\n";
  os << indent << "Camera: " << this->Camera << "\n";
  os << indent << "TwoSidedLighting: " << this->TwoSidedLighting << "\n";
  os << indent << "DepthCueing: " << this->DepthCueing << "\n";
  os << indent << "DepthCueConstant: " << this->DepthCueConstant << "\n";
  os << indent << "DepthCueSlope: " << this->DepthCueSlope << "\n";
  os << indent << "OpacityArrayName: "
     << (this->OpacityArrayName ? this->OpacityArrayName : "(none)") << "\n";
  os << indent << "ColorTableSize: " << this->ColorTableSize << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "LastNumberOfBadStencils: " << this->LastNumberOfBadStencils << "\n";
}
