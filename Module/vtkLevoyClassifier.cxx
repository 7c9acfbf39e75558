#include "vtkLevoyClassifier.h"

#include "vtkLevoyInternals.h"

#include "vtkCellData.h"
#include "vtkDemandDrivenPipeline.h"
#include "vtkDataObject.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

vtkStandardNewMacro(vtkLevoyClassifier);

/// The output arrays of the last execution, for reuse (vtkLevoyInternals::OutputArray).
struct vtkLevoyClassifier::Cache
{
  vtkSmartPointer<vtkFloatArray> Opacity, Magnitude, Normals;
};

vtkLevoyClassifier::vtkLevoyClassifier()
  : ArrayCache(new Cache)
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

vtkLevoyClassifier::~vtkLevoyClassifier() = default;

void vtkLevoyClassifier::AddIsoValue(double value, double opacity, double thickness)
{
  // Checked at execution (vo::Sanitize), where the message can say what is done instead.
  this->IsoValues.push_back({ value, opacity, thickness });
  this->Modified();
}

void vtkLevoyClassifier::RemoveAllIsoValues()
{
  if (!this->IsoValues.empty())
  {
    this->IsoValues.clear();
    this->Modified();
  }
}

bool vtkLevoyClassifier::GetIsoValue(int index, double contour[3]) const
{
  if (index < 0 || index >= this->GetNumberOfIsoValues())
  {
    return false;
  }
  const Contour& c = this->IsoValues[index];
  contour[0] = c.Value;
  contour[1] = c.Opacity;
  contour[2] = c.Thickness;
  return true;
}

void vtkLevoyClassifier::AddTissue(double value, double opacity)
{
  this->Tissues.push_back({ value, opacity });
  this->Modified();
}

void vtkLevoyClassifier::RemoveAllTissues()
{
  if (!this->Tissues.empty())
  {
    this->Tissues.clear();
    this->Modified();
  }
}

bool vtkLevoyClassifier::GetTissue(int index, double tissue[2]) const
{
  if (index < 0 || index >= this->GetNumberOfTissues())
  {
    return false;
  }
  tissue[0] = this->Tissues[index].Value;
  tissue[1] = this->Tissues[index].Opacity;
  return true;
}

int vtkLevoyClassifier::RequestInformation(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->Superclass::RequestInformation(request, inputVector, outputVector))
  {
    return 0;
  }
  vtkLevoyInternals::DeclareSubExtents(outputVector);
  return 1;
}

int vtkLevoyClassifier::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // Every point needs its neighbours: one ghost layer around the requested extent.
  vtkLevoyInternals::RequestGhostLayer(inputVector, outputVector);
  return 1;
}

int vtkLevoyClassifier::RequestData(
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
  Cache& cache = *this->ArrayCache;
  auto opacity = vi::OutputArray(cache.Opacity, keep, vi::OpacityName, 1, n);
  output->GetPointData()->AddArray(opacity);
  vtkSmartPointer<vtkFloatArray> magnitude, normals;
  if (this->ComputeGradientMagnitude)
  {
    magnitude = vi::OutputArray(cache.Magnitude, keep, vi::GradientMagnitudeName, 1, n);
    output->GetPointData()->AddArray(magnitude);
  }
  if (this->ComputeNormals)
  {
    normals = vi::OutputArray(cache.Normals, keep, vi::NormalsName, 3, n);
    output->GetPointData()->SetNormals(normals);
  }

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
      // The defined output of every failure: all zero.
      vi::Zero(opacity);
      vi::Zero(magnitude);
      vi::Zero(normals);
      this->LastNumberOfBadStencils = n;
      return;
    }
    vo::ClassifierSettings settings;
    settings.Mode = this->ClassificationMode == REGION_BOUNDARIES
      ? vo::ClassificationMode::RegionBoundaries
      : vo::ClassificationMode::IsoValueContours;
    for (const Contour& c : this->IsoValues)
    {
      settings.IsoValues.push_back({ c.Value, c.Opacity, c.Thickness });
    }
    for (const Tissue& t : this->Tissues)
    {
      settings.Regions.Tissues.push_back({ t.Value, t.Opacity });
    }
    settings.Regions.GradientScale = this->GradientScale;
    vo::Diagnostics messages;
    settings = vo::Sanitize(settings, &messages);
    vi::Report(this, messages);

    vo::ClassifierOutputs out;
    out.Opacity = opacity->GetPointer(0);
    out.GradientMagnitude = magnitude ? magnitude->GetPointer(0) : nullptr;
    out.Normals = normals ? normals->GetPointer(0) : nullptr;
    const vo::LevoyStats stats = vo::Classify(field.View, piece.Kernel, settings, out,
      vi::SMPFor(field.View.Dims[0]), vi::Progress(this));
    this->LastNumberOfBadStencils = stats.BadStencils;
  });
  this->UpdateProgress(1.0);
  return 1;
}

void vtkLevoyClassifier::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ClassificationMode: "
     << (this->ClassificationMode == REGION_BOUNDARIES ? "RegionBoundaries" : "IsoValueContours")
     << "\n";
  os << indent << "IsoValues (f_v, alpha_v, r): " << this->IsoValues.size() << "\n";
  for (const Contour& c : this->IsoValues)
  {
    os << indent.GetNextIndent() << "(" << c.Value << ", " << c.Opacity << ", " << c.Thickness
       << ")\n";
  }
  os << indent << "Tissues (f_v, alpha_v): " << this->Tissues.size() << "\n";
  for (const Tissue& t : this->Tissues)
  {
    os << indent.GetNextIndent() << "(" << t.Value << ", " << t.Opacity << ")\n";
  }
  os << indent << "GradientScale: " << this->GradientScale << "\n";
  os << indent << "ComputeGradientMagnitude: " << this->ComputeGradientMagnitude << "\n";
  os << indent << "ComputeNormals: " << this->ComputeNormals << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "LastNumberOfBadStencils: " << this->LastNumberOfBadStencils << "\n";
}
