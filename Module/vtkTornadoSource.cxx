#include "vtkTornadoSource.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkSMPTools.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <algorithm>
#include <cmath>

vtkStandardNewMacro(vtkTornadoSource);

vtkTornadoSource::vtkTornadoSource()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(1);
}

void vtkTornadoSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Dimensions: " << this->Dimensions[0] << " " << this->Dimensions[1] << " "
     << this->Dimensions[2] << "\n";
  os << indent << "Time: " << this->Time << "\n";
}

void vtkTornadoSource::EvaluateVelocity(double x, double y, double z, double t, double v[3])
{
  const double xc = 0.5 + 0.1 * std::sin(0.04 * t + 10.0 * z);
  const double yc = 0.5 + 0.1 * std::cos(0.03 * t + 3.0 * z);
  const double r = 0.1 + 0.4 * z * z + 0.1 * z * std::sin(8.0 * z);
  const double r2 = 0.2 + 0.1 * z;
  const double dx = x - xc, dy = y - yc;
  const double d = std::sqrt(dx * dx + dy * dy);
  double s = std::abs(r - d);
  s = s > r2 ? 0.8 - s : 1.0;
  const double z0 = std::max(0.0, 0.1 * (0.1 - d * z));
  const double q = std::sqrt(d * d + z0 * z0);
  s = (r + r2 - q) * s / (q + 1e-11) / (1.0 + z);
  v[0] = s * dy + 0.1 * dx;
  v[1] = -s * dx + 0.1 * dy;
  v[2] = s * z0;
}

int vtkTornadoSource::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  int extent[6] = { 0, -1, 0, -1, 0, -1 };
  double spacing[3] = { 1, 1, 1 };
  if (this->Dimensions[0] < 2 || this->Dimensions[1] < 2 || this->Dimensions[2] < 2)
  {
    vtkErrorMacro("Dimensions " << this->Dimensions[0] << " x " << this->Dimensions[1] << " x "
                                << this->Dimensions[2]
                                << " must be at least 2 along each axis; the output is empty.");
  }
  else
  {
    for (int a = 0; a < 3; ++a)
    {
      extent[2 * a + 1] = this->Dimensions[a] - 1;
      spacing[a] = 1.0 / (this->Dimensions[a] - 1);
    }
  }
  const double origin[3] = { 0, 0, 0 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  outInfo->Set(vtkDataObject::SPACING(), spacing, 3);
  outInfo->Set(vtkDataObject::ORIGIN(), origin, 3);
  outInfo->Set(CAN_PRODUCE_SUB_EXTENT(), 1);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_FLOAT, 1);
  return 1;
}

int vtkTornadoSource::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkImageData* output = vtkImageData::GetData(outInfo);
  int whole[6], extent[6];
  outInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), extent);
  output->Initialize();
  if (whole[1] < whole[0])
  {
    return 1; // reported by RequestInformation
  }
  double spacing[3];
  outInfo->Get(vtkDataObject::SPACING(), spacing);
  output->SetExtent(extent);
  output->SetSpacing(spacing);
  output->SetOrigin(0, 0, 0);
  const int nx = extent[1] - extent[0] + 1, ny = extent[3] - extent[2] + 1;
  const int nz = extent[5] - extent[4] + 1;
  if (nx <= 0 || ny <= 0 || nz <= 0)
  {
    return 1;
  }
  const vtkIdType points = static_cast<vtkIdType>(nx) * ny * nz;
  vtkNew<vtkFloatArray> velocity;
  velocity->SetName("Velocity");
  velocity->SetNumberOfComponents(3);
  velocity->SetNumberOfTuples(points);
  vtkNew<vtkFloatArray> magnitude;
  magnitude->SetName("VelocityMagnitude");
  magnitude->SetNumberOfTuples(points);
  const double t = this->Time;
  float* vel = velocity->GetPointer(0);
  float* mag = magnitude->GetPointer(0);
  vtkSMPTools::For(0, nz,
    [&](int kBegin, int kEnd)
    {
      for (int kk = kBegin; kk < kEnd; ++kk)
      {
        // Index to [0, 1] as the original: i / (n - 1) of the whole extent.
        const double z = (extent[4] + kk) * spacing[2];
        for (int jj = 0; jj < ny; ++jj)
        {
          const double y = (extent[2] + jj) * spacing[1];
          vtkIdType id = (static_cast<vtkIdType>(kk) * ny + jj) * nx;
          for (int ii = 0; ii < nx; ++ii, ++id)
          {
            const double x = (extent[0] + ii) * spacing[0];
            double v[3];
            EvaluateVelocity(x, y, z, t, v);
            for (int c = 0; c < 3; ++c)
            {
              vel[3 * id + c] = static_cast<float>(v[c]);
            }
            mag[id] = static_cast<float>(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
          }
        }
      }
    });
  output->GetPointData()->SetVectors(velocity);
  output->GetPointData()->SetScalars(magnitude);
  return 1;
}
