#include "vtkOpticalModelRenderCore.h"
#include "vtkOpticalModelSceneOptions.h"
#include "vtkVolumeOpticsInternals.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPiecewiseFunction.h"
#include "vtkSMPTools.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

namespace
{
// Beyond this many steps per ray a render would take hours: the sample distance is
// raised to keep the count bounded (absurd inputs must not hang).
constexpr double MaxStepsPerRay = 1 << 20;

vo::Mat4 ToMat4(const vtkMatrix4x4* m)
{
  vo::Mat4 r;
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      r(i, j) = m->GetElement(i, j);
    }
  }
  return r;
}


std::string Describe(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}
}

vtkOpticalModelRenderCore::vtkOpticalModelRenderCore(vtkObject* owner)
  : Owner(owner)
{
}

void vtkOpticalModelRenderCore::Report(Severity severity, const std::string& message) const
{
  if (severity == Severity::Error)
  {
    vtkErrorWithObjectMacro(this->Owner, << message);
  }
  else
  {
    vtkWarningWithObjectMacro(this->Owner, << message);
  }
}

bool vtkOpticalModelRenderCore::Prepare(vtkImageData* image, vtkDataArray* scalars,
  bool cellScalars, vtkMatrix4x4* placement, vtkVolumeProperty* property,
  const vtkOpticalModelParameters& params)
{
  if (!image || image->GetNumberOfPoints() <= 0)
  {
    this->Report(Severity::Error, "The input is empty: there is no volume to render.");
    return false;
  }
  if (!scalars)
  {
    this->Report(Severity::Error, "The input has no point scalars to render.");
    return false;
  }
  if (cellScalars)
  {
    this->Report(Severity::Error,
      "Cell scalars are not supported: convert them to point scalars first "
      "(vtkCellDataToPointData), which defines the field between cell centres.");
    return false;
  }
  if (!property)
  {
    this->Report(Severity::Error, "No volume property is set.");
    return false;
  }
  const int components = scalars->GetNumberOfComponents();
  this->UseClassified = components == 4 && !property->GetIndependentComponents();
  if (components != 1 && !this->UseClassified)
  {
    this->Report(Severity::Error,
      "Scalars with " + std::to_string(components) +
        " components have no supported meaning: give one component (classified by the "
        "transfer functions), or four with IndependentComponents off (pre-classified RGB + "
        "opacity, VTK's dependent-components convention).");
    return false;
  }
  if (!this->PrepareGeometry(image, scalars, placement))
  {
    return false;
  }
  this->PrepareUnitDistance(property);
  const bool ready = this->UseClassified
    ? this->PrepareClassifiedVolume(scalars, property, params.TransferFunctionTableSize)
    : this->PrepareScalarVolume(scalars) &&
      this->PrepareTransferFunction(property, params.TransferFunctionTableSize);
  return ready && this->PrepareSettings(property, params);
}

bool vtkOpticalModelRenderCore::PrepareGeometry(
  vtkImageData* image, vtkDataArray* scalars, vtkMatrix4x4* placement)
{
  int dims[3];
  image->GetDimensions(dims);
  const vtkIdType numPoints = image->GetNumberOfPoints();
  if (scalars->GetNumberOfTuples() != numPoints)
  {
    this->Report(Severity::Error,
      "The scalar array has " + std::to_string(scalars->GetNumberOfTuples()) +
        " tuples but the image has " + std::to_string(numPoints) + " points.");
    return false;
  }
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 2)
    {
      this->Report(Severity::Warning,
        "The volume is one point thick along axis " + std::to_string(a) +
          ": point scalars enclose no cell, so nothing is rendered. Resample it to at least "
          "two points along every axis to see it as a slab.");
      return false;
    }
  }

  // World <- index: the volume's placement, the image's direction, spacing and origin,
  // and the offset of the extent's first point.
  const vo::Mat4 i2w = placement
    ? ToMat4(placement) * vtkVolumeOpticsInternals::IndexToWorld(image)
    : vtkVolumeOpticsInternals::IndexToWorld(image);
  vo::Mat4& w2i = this->WorldToIndex;
  if (!vo::IsAffine(i2w) || !vo::Invert(i2w, w2i))
  {
    this->Report(Severity::Error,
      "The volume's placement (spacing, direction and volume matrix) is singular, "
      "non-affine or not finite.");
    return false;
  }

  // Bounds and the smallest step between points, in world units.
  double lo[3] = { 1e300, 1e300, 1e300 }, hi[3] = { -1e300, -1e300, -1e300 };
  for (int corner = 0; corner < 8; ++corner)
  {
    const vo::Vec3 p = vo::TransformPoint(i2w,
      { (corner & 1) ? dims[0] - 1.0 : 0.0, (corner & 2) ? dims[1] - 1.0 : 0.0,
        (corner & 4) ? dims[2] - 1.0 : 0.0 });
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  double smallest = 1e300;
  for (int a = 0; a < 3; ++a)
  {
    this->WorldBounds[2 * a] = lo[a];
    this->WorldBounds[2 * a + 1] = hi[a];
    smallest = std::min(smallest, vo::Length({ i2w(0, a), i2w(1, a), i2w(2, a) }));
  }
  this->SmallestWorldSpacing = smallest;
  this->WorldDiagonal = vo::Length({ hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] });

  std::copy(dims, dims + 3, this->Dims);
  this->GeometryTime = std::max({ image->GetMTime(), scalars->GetMTime(),
    placement ? placement->GetMTime() : vtkMTimeType(0) });
  return true;
}

bool vtkOpticalModelRenderCore::ConvertScalars(
  vtkDataArray* scalars, std::vector<float>& values, double scale)
{
  const vtkIdType n = scalars->GetNumberOfTuples() * scalars->GetNumberOfComponents();
  values.resize(static_cast<std::size_t>(n));
  switch (scalars->GetDataType())
  {
    vtkTemplateMacro(vtkVolumeOpticsInternals::ConvertToFloat(
      static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)), n, scale, values.data()));
    default:
      this->Report(Severity::Error,
        std::string("Scalars of type ") + scalars->GetDataTypeAsString() + " are not supported.");
      return false;
  }
  return true;
}

void vtkOpticalModelRenderCore::ReportNonFinite(std::int64_t count)
{
  if (count > 0)
  {
    this->Report(Severity::Warning,
      std::to_string(count) +
        " voxels are NaN or infinite; the cells that touch them are rendered as empty space.");
  }
}

bool vtkOpticalModelRenderCore::PrepareScalarVolume(vtkDataArray* scalars)
{
  if (this->VolumeSource == scalars && this->VolumeTime == this->GeometryTime &&
    !this->Volume.Empty())
  {
    return true;
  }
  std::vector<float> values;
  if (!this->ConvertScalars(scalars, values, 1.0))
  {
    return false;
  }
  this->Volume = vo::ScalarVolume(this->Dims[0], this->Dims[1], this->Dims[2], std::move(values),
    this->WorldToIndex);
  this->VolumeSource = scalars;
  this->VolumeTime = this->GeometryTime;
  this->TableTime = 0; // the table spans the data range: rebuild it
  this->ReportNonFinite(this->Volume.NonFiniteCount());
  return true;
}

bool vtkOpticalModelRenderCore::PrepareClassifiedVolume(
  vtkDataArray* scalars, vtkVolumeProperty* property, int tableSize)
{
  const vtkMTimeType t = std::max(this->GeometryTime, property->GetMTime());
  if (this->ClassifiedSource == scalars && this->ClassifiedTime == t && !this->Classified.Empty())
  {
    return true;
  }
  // VTK's dependent-components convention: components 0-2 are the colour (unsigned char
  // scaled to [0, 1]), component 3 goes through the scalar opacity function.
  std::vector<float> values;
  const double scale = scalars->GetDataType() == VTK_UNSIGNED_CHAR ? 1.0 / 255.0 : 1.0;
  if (!this->ConvertScalars(scalars, values, 1.0))
  {
    return false;
  }
  double range[2];
  scalars->GetRange(range, 3);
  const int n = std::max(tableSize, 2);
  std::vector<double> opacity(n);
  property->GetScalarOpacity(0)->GetTable(range[0], range[1], n, opacity.data());
  const double toIndex = range[1] > range[0] ? (n - 1) / (range[1] - range[0]) : 0.0;
  for (std::size_t p = 0; p < values.size(); p += 4)
  {
    const double x = (values[p + 3] - range[0]) * toIndex;
    if (!std::isfinite(x))
    {
      values[p + 3] = std::numeric_limits<float>::quiet_NaN(); // the kernel reads NaN as empty
      continue;
    }
    const int i = std::clamp(static_cast<int>(x), 0, n - 2);
    const double w = std::clamp(x - i, 0.0, 1.0);
    const double alpha = std::clamp(opacity[i] + w * (opacity[i + 1] - opacity[i]), 0.0, 1.0);
    for (int c = 0; c < 3; ++c)
    {
      // Opacity-weighted, so that interpolation weights colours by opacity (Levoy).
      values[p + c] = static_cast<float>(alpha * std::max(values[p + c] * scale, 0.0));
    }
    values[p + 3] = static_cast<float>(alpha);
  }
  this->Classified = vo::ClassifiedVolume(this->Dims[0], this->Dims[1], this->Dims[2],
    std::move(values), this->WorldToIndex);
  this->ClassifiedMaxColour = vo::MaxUnweightedColour(this->Classified);
  this->ClassifiedSource = scalars;
  this->ClassifiedTime = t;
  this->ReportNonFinite(this->Classified.NonFiniteCount());
  return true;
}

bool vtkOpticalModelRenderCore::PrepareTransferFunction(vtkVolumeProperty* property, int tableSize)
{
  const double lo = this->Volume.RangeMin(), hi = this->Volume.RangeMax();
  if (this->TableTime == property->GetMTime() && this->TableSizeBuilt == tableSize &&
    this->TableRange[0] == lo && this->TableRange[1] == hi)
  {
    return true;
  }
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  const int n = std::max(tableSize, 2);
  std::vector<double> alpha(n), rgb(3 * n);
  opacity->GetTable(lo, hi, n, alpha.data());
  if (property->GetColorChannels(0) == 3)
  {
    property->GetRGBTransferFunction(0)->GetTable(lo, hi, n, rgb.data());
  }
  else
  {
    std::vector<double> grey(n);
    property->GetGrayTransferFunction(0)->GetTable(lo, hi, n, grey.data());
    for (int i = 0; i < n; ++i)
    {
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = grey[i];
    }
  }
  this->Table = vo::TransferFunctionTable(lo, hi, alpha, rgb, this->UnitDistance);
  this->TableTime = property->GetMTime();
  this->TableSizeBuilt = tableSize;
  this->TableRange[0] = lo;
  this->TableRange[1] = hi;
  return true;
}

void vtkOpticalModelRenderCore::PrepareUnitDistance(vtkVolumeProperty* property)
{
  const double unit = property->GetScalarOpacityUnitDistance(0);
  this->UnitDistance = unit;
  if (!(unit > 0) || !std::isfinite(unit))
  {
    this->Report(Severity::Error,
      "ScalarOpacityUnitDistance " + Describe(unit) + " is not finite and positive; using 1.");
    this->UnitDistance = 1.0;
  }
}

bool vtkOpticalModelRenderCore::PrepareSettings(
  vtkVolumeProperty* property, const vtkOpticalModelParameters& params)
{
  vo::RenderSettings& s = this->Settings;
  s.Model = static_cast<vo::OpticalModel>(std::clamp(params.OpticalModel, 0, 2));
  s.Order = params.CompositingOrder == 1 ? vo::CompositingOrder::BackToFront
                                         : vo::CompositingOrder::FrontToBack;
  s.Interp = property->GetInterpolationType() == VTK_NEAREST_INTERPOLATION
    ? vo::Interpolation::Nearest
    : vo::Interpolation::Trilinear;
  s.Walk = static_cast<vo::Traversal>(std::clamp(params.Traversal, 0, 2));
  s.Rule = static_cast<vo::Quadrature>(std::clamp(params.Quadrature, 0, 3));
  s.Jitter = params.Jitter;
  s.JitterSeed = static_cast<std::uint32_t>(params.JitterSeed);
  s.Simd = params.UseSimd;

  double step = params.SampleDistance;
  if (!(step > 0) || !std::isfinite(step))
  {
    step = 0.5 * this->SmallestWorldSpacing;
    this->Report(Severity::Error,
      "SampleDistance " + Describe(params.SampleDistance) +
        " is not finite and positive; using half the smallest voxel spacing, " + Describe(step) +
        ".");
  }
  if (this->WorldDiagonal / step > MaxStepsPerRay)
  {
    step = this->WorldDiagonal / MaxStepsPerRay;
    this->Report(Severity::Warning,
      "SampleDistance " + Describe(params.SampleDistance) +
        " would take more than 2^20 steps across the volume; using " + Describe(step) + ".");
  }
  s.SampleDistance = step;

  s.EarlyTerminationError = params.EarlyTerminationError;
  if (!(s.EarlyTerminationError >= 0))
  {
    this->Report(Severity::Error, "EarlyTerminationError must be >= 0; using 1e-3.");
    s.EarlyTerminationError = 1.0e-3;
  }
  s.BackgroundRadianceBound =
    std::isfinite(params.BackgroundRadianceBound) && params.BackgroundRadianceBound >= 0
    ? params.BackgroundRadianceBound
    : 1.0;
  this->NumberOfThreads = std::max(params.NumberOfThreads, 0);
  return true;
}

void vtkOpticalModelRenderCore::PrintParameters(
  const vtkOpticalModelParameters& p, ostream& os, vtkIndent indent)
{
  static const char* models[] = { "EmissionOnly", "AbsorptionOnly", "EmissionAbsorption" };
  static const char* walks[] = { "Equidistant", "VoxelWalk", "CellWalk" };
  static const char* rules[] = { "Riemann", "Midpoint", "Trapezoid", "Analytic" };
  os << indent << "OpticalModel: " << models[std::clamp(p.OpticalModel, 0, 2)] << "\n";
  os << indent << "CompositingOrder: " << (p.CompositingOrder == 1 ? "BackToFront" : "FrontToBack")
     << "\n";
  os << indent << "Traversal: " << walks[std::clamp(p.Traversal, 0, 2)] << "\n";
  os << indent << "Quadrature: " << rules[std::clamp(p.Quadrature, 0, 3)] << "\n";
  os << indent << "SampleDistance: " << p.SampleDistance << "\n";
  os << indent << "Jitter: " << (p.Jitter ? "On" : "Off") << " (seed " << p.JitterSeed << ")\n";
  os << indent << "UseSimd: " << (p.UseSimd ? "On" : "Off")
     << (vo::SimdAvailable() ? " (AVX2 available)" : " (no AVX2 on this CPU or build)") << "\n";
  os << indent << "EarlyTerminationError: " << p.EarlyTerminationError << "\n";
  os << indent << "NumberOfThreads: " << p.NumberOfThreads << "\n";
}

vo::PixelRays vtkOpticalModelRenderCore::RaysFromCamera(
  vtkCamera* camera, double aspect, int width, int height)
{
  vtkMatrix4x4* worldToClip = camera->GetCompositeProjectionTransformMatrix(aspect, -1, 1);
  vo::Mat4 clipToWorld;
  vo::Invert(ToMat4(worldToClip), clipToWorld);
  const double* eye = camera->GetPosition();
  return vo::PixelRays(clipToWorld, { eye[0], eye[1], eye[2] }, width, height);
}

void vtkOpticalModelRenderCore::GetWorldBounds(double bounds[6]) const
{
  std::copy(this->WorldBounds, this->WorldBounds + 6, bounds);
}

vo::RenderStats vtkOpticalModelRenderCore::Render(const vo::PixelRays& rays, const float* depth,
  vo::Image& image, const vo::RenderControl& control)
{
  vo::Scene scene;
  if (this->UseClassified)
  {
    scene.Classified = &this->Classified;
    scene.ClassifiedUnitDistance = this->UnitDistance;
    scene.ClassifiedMaxColour = this->ClassifiedMaxColour;
  }
  else
  {
    scene.Volume = &this->Volume;
    scene.TransferFunction = &this->Table;
  }
  scene.Rays = rays;
  scene.Depth = depth;
  vo::RenderSettings settings = this->Settings;
  if (this->SceneOptions)
  {
    this->SceneOptions->Apply(scene, settings);
  }

  const vo::ParallelFor smpFor = [](std::int64_t n,
                                   const std::function<void(std::int64_t, std::int64_t)>& body) {
    // Two rows per task: a call covers one chunk, 1/vo::RenderChunks of the rows, and still
    // needs enough tasks to balance rays of very different cost.
    vtkSMPTools::For(0, static_cast<vtkIdType>(n), 2,
      [&](vtkIdType begin, vtkIdType end) { body(begin, end); });
  };

  // Pixels are independent, so the image does not depend on the backend or thread count.
  vo::RenderStats stats;
  vtkVolumeOpticsInternals::RunThreaded(this->NumberOfThreads,
    [&]() { stats = vo::Render(scene, settings, image, smpFor, control); });
  return stats;
}
