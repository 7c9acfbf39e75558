/**
 * @class   vtkOpticalModelRenderCore
 * @brief   translates VTK objects into VolumeOptics kernel inputs (private).
 *
 * The one adapter between VTK and the VTK-free kernel, shared by
 * vtkOpticalModelVolumeMapper and vtkOpticalModelRayCaster so that both run the same
 * path and give the same pixels for the same scene. It converts the input scalars to
 * the kernel's float volume (cached by modification time), samples the volume
 * property's transfer functions into a table in physical units, builds the viewing rays
 * from a vtkCamera, checks every parameter, and runs the kernel on vtkSMPTools.
 * Problems are raised as vtkErrorMacro / vtkWarningMacro of the owning VTK object.
 */
#ifndef vtkOpticalModelRenderCore_h
#define vtkOpticalModelRenderCore_h

#include "vo/Render.h"
#include "vtkIndent.h"
#include "vtkType.h"

#include <cstdint>
#include <string>
#include <vector>

class vtkCamera;
class vtkDataArray;
class vtkImageData;
class vtkMatrix4x4;
class vtkObject;
class vtkOpticalModelSceneOptions;
class vtkVolumeProperty;

/// The user-facing rendering parameters, as the VTK classes store them.
struct vtkOpticalModelParameters
{
  int OpticalModel = 2; ///< vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION
  int CompositingOrder = 0;
  double SampleDistance = 1.0;
  double EarlyTerminationError = 1.0e-3;
  double BackgroundRadianceBound = 1.0;
  int NumberOfThreads = 0; ///< 0: all cores
  int TransferFunctionTableSize = 4096;
  int Traversal = 0;  ///< vtkOpticalModelVolumeMapper::EQUIDISTANT
  int Quadrature = 1; ///< vtkOpticalModelVolumeMapper::MIDPOINT
  bool Jitter = false;
  int JitterSeed = 0;
  bool UseSimd = true;

  /// The parameters of a mapper or ray caster: both have the same settings.
  template <class Renderer>
  static vtkOpticalModelParameters Of(Renderer* r)
  {
    vtkOpticalModelParameters p;
    p.OpticalModel = r->GetOpticalModel();
    p.CompositingOrder = r->GetCompositingOrder();
    p.SampleDistance = r->GetSampleDistance();
    p.EarlyTerminationError = r->GetEarlyTerminationError();
    p.NumberOfThreads = r->GetNumberOfThreads();
    p.Traversal = r->GetTraversal();
    p.Quadrature = r->GetQuadrature();
    p.Jitter = r->GetJitter();
    p.JitterSeed = r->GetJitterSeed();
    p.UseSimd = r->GetUseSimd();
    return p;
  }
};

class vtkOpticalModelRenderCore
{
public:
  explicit vtkOpticalModelRenderCore(vtkObject* owner);

  /**
   * Prepares the kernel scene: volume (from `scalars` of `image`, placed in the world by
   * `placement`, which may be null), transfer function table and settings. Returns
   * false (after reporting an error) if there is nothing to render; the caller then
   * outputs a transparent image.
   */
  bool Prepare(vtkImageData* image, vtkDataArray* scalars, bool cellScalars,
    vtkMatrix4x4* placement, vtkVolumeProperty* property, const vtkOpticalModelParameters& params);

  /// Prints the settings shared by the mapper and the ray caster.
  static void PrintParameters(const vtkOpticalModelParameters& p, ostream& os, vtkIndent indent);

  /// Rays of `camera` over a width x height grid with the given aspect ratio.
  static vo::PixelRays RaysFromCamera(vtkCamera* camera, double aspect, int width, int height);

  /// World-space bounds of the prepared volume (after Prepare succeeded).
  void GetWorldBounds(double bounds[6]) const;

  /// Renders the prepared scene; `depth` (optional) is the window depth per pixel;
  /// `control` carries the caller's progress and abort hooks.
  vo::RenderStats Render(const vo::PixelRays& rays, const float* depth, vo::Image& image,
    const vo::RenderControl& control = {});

  /// Blend mode, clipping and cropping applied by Render (null: none); not owned.
  void SetSceneOptions(vtkOpticalModelSceneOptions* options) { this->SceneOptions = options; }

private:
  bool PrepareGeometry(vtkImageData* image, vtkDataArray* scalars, vtkMatrix4x4* placement);
  void PrepareUnitDistance(vtkVolumeProperty* property);
  bool ConvertScalars(vtkDataArray* scalars, std::vector<float>& values, double scale);
  void ReportNonFinite(std::int64_t count);
  bool PrepareScalarVolume(vtkDataArray* scalars);
  bool PrepareClassifiedVolume(vtkDataArray* scalars, vtkVolumeProperty* property, int tableSize);
  bool PrepareTransferFunction(vtkVolumeProperty* property, int tableSize);
  bool PrepareSettings(vtkVolumeProperty* property, const vtkOpticalModelParameters& params);

  enum class Severity
  {
    Warning,
    Error
  };
  void Report(Severity severity, const std::string& message) const;

  vtkObject* Owner;
  vtkOpticalModelSceneOptions* SceneOptions = nullptr;
  // The input's grid.
  int Dims[3] = { 0, 0, 0 };
  vo::Mat4 WorldToIndex;
  vtkMTimeType GeometryTime = 0;
  double UnitDistance = 1.0;

  // One-component input: scalars and a transfer-function table.
  vo::ScalarVolume Volume;
  vo::TransferFunctionTable Table;
  // Four dependent components: pre-classified voxels.
  bool UseClassified = false;
  vo::ClassifiedVolume Classified;
  double ClassifiedMaxColour = 1.0;
  const void* ClassifiedSource = nullptr;
  vtkMTimeType ClassifiedTime = 0;
  vo::RenderSettings Settings;
  int NumberOfThreads = 0;
  double WorldBounds[6] = { 0, 0, 0, 0, 0, 0 };
  double SmallestWorldSpacing = 1.0;
  double WorldDiagonal = 0.0;

  // What the cached volume and table were built from.
  vtkMTimeType VolumeTime = 0;
  const void* VolumeSource = nullptr;
  vtkMTimeType TableTime = 0;
  int TableSizeBuilt = 0;
  double TableRange[2] = { 0, 0 };
};

#endif
