/**
 * @class   vtkOpticalModelRenderCore
 * @brief   translates VTK objects into VolumeOptics kernel inputs (private).
 *
 * The one adapter between VTK and the VTK-free kernel, shared by
 * vtkOpticalModelVolumeMapper and vtkOpticalModelRayCaster so that both run the same
 * path and give the same pixels for the same scene. It converts the input scalars to
 * the kernel's float volume (a float input is read in place; cached on the array's
 * identity, storage and MTime, never on the placement, which is set per render), samples
 * the volume property's transfer functions over their own domain into a table in
 * physical units (cached on the functions' identities and MTimes, the unit distance and
 * the table size), builds the viewing rays from a vtkCamera, checks every parameter, and
 * runs the kernel on vtkSMPTools.
 * Problems are raised as vtkErrorMacro / vtkWarningMacro of the owning VTK object.
 */
#ifndef vtkOpticalModelRenderCore_h
#define vtkOpticalModelRenderCore_h

#include "vo/EffectPlan.h"
#include "vo/Render.h"
#include "vtkDataArray.h" // for vtkSmartPointer<vtkDataArray>
#include "vtkIndent.h"
#include "vtkSmartPointer.h"
#include "vtkType.h"
#include "vtkVolumeOpticsInternals.h" // for MessageMemory

#include <cstdint>
#include <string>
#include <vector>

class vtkCamera;
class vtkImageData;
class vtkLight;
class vtkLightCollection;
class vtkMatrix4x4;
class vtkObject;
class vtkOpticalModelEffectPlan;
class vtkOpticalModelSceneOptions;
class vtkVolumeProperty;

/// The user-facing rendering parameters, as the VTK classes store them.
struct vtkOpticalModelParameters
{
  int OpticalModel = 2; ///< vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION
  /// AUTO's target: largest absolute error per channel of the displayed pixel.
  double TargetError = 1.0e-3;
  /// AUTO's reference: the model whose image AUTO reproduces within TargetError.
  int FullModel = 2;
  int CompositingOrder = 0;
  double SampleDistance = -1.0; ///< world units; <= 0: automatic (AutomaticSampleDistance)
  double EarlyTerminationError = 1.0e-3;
  double BackgroundRadianceBound = 1.0;
  int NumberOfThreads = 0; ///< 0: all cores
  int TransferFunctionTableSize = 4096;
  int Traversal = 0;  ///< vtkOpticalModelVolumeMapper::EQUIDISTANT
  int Quadrature = 1; ///< vtkOpticalModelVolumeMapper::MIDPOINT
  bool Jitter = false;
  int JitterSeed = 0;
  bool UseSimd = true;
  bool RegularStepTable = true; ///< vo::RenderSettings::RegularStepTable (on in the VTK classes)
  /// Factor on the sample distance (resolved, automatic or given): > 1 for interactive
  /// renders of a mapper with AutoAdjustSampleDistances on.
  double SampleDistanceScale = 1.0;
  int VectorMode = -1; ///< vtkOpticalModelVolumeMapper::DISABLED, MAGNITUDE or COMPONENT
  int VectorComponent = 0;
  // The scattering models (vtkOpticalModelVolumeMapper::SINGLE_SCATTERING, ...):
  int SamplesPerPixel = 1;
  int Seed = 0;
  int ShadowMethod = 0; ///< vtkOpticalModelVolumeMapper::SHADOW_RAYS

  /// The parameters of a mapper or ray caster: both have the same settings.
  template <class Renderer>
  static vtkOpticalModelParameters Of(Renderer* r)
  {
    vtkOpticalModelParameters p;
    p.OpticalModel = r->GetOpticalModel();
    p.TargetError = r->GetTargetError();
    p.FullModel = r->GetFullModel();
    p.CompositingOrder = r->GetCompositingOrder();
    p.SampleDistance = r->GetSampleDistance();
    p.EarlyTerminationError = r->GetEarlyTerminationError();
    p.NumberOfThreads = r->GetNumberOfThreads();
    p.Traversal = r->GetTraversal();
    p.Quadrature = r->GetQuadrature();
    p.Jitter = r->GetJitter();
    p.JitterSeed = r->GetJitterSeed();
    p.UseSimd = r->GetUseSimd();
    p.RegularStepTable = r->GetRegularStepTable();
    p.VectorMode = r->GetVectorMode();
    p.VectorComponent = r->GetVectorComponent();
    p.SamplesPerPixel = r->GetSamplesPerPixel();
    p.Seed = r->GetSeed();
    p.ShadowMethod = r->GetShadowMethod();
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

  /**
   * Rays of `camera` over a width x height grid with the given aspect ratio. `fromEye`:
   * rays start at the eye (perspective) or the eye's plane (parallel) instead of the near
   * plane. Returns false, after an error naming the cause, for a camera whose projection
   * cannot be inverted (view-up parallel to the view direction, zero view angle or
   * parallel scale, equal clipping planes).
   */
  bool RaysFromCamera(
    vtkCamera* camera, double aspect, int width, int height, bool fromEye, vo::PixelRays& rays);

  /// Whether the prepared volume lies entirely behind the eye of a perspective `camera`
  /// (then nothing of it can be seen).
  bool VolumeBehindEye(vtkCamera* camera) const;

  /// The sample distance, in world units, that a SampleDistance <= 0 means: half the
  /// smallest voxel spacing in the world (after Prepare succeeded).
  double AutomaticSampleDistance() const { return 0.5 * this->SmallestWorldSpacing; }
  /// The sample distance the prepared render uses, in world units.
  double SampleDistanceInUse() const { return this->Settings.SampleDistance; }

  /// For tests and profiling: how many times the kernel volume was built from the input
  /// (converted, copied or viewed), and whether the current one reads the input in place.
  std::int64_t GetVolumeBuildCount() const { return this->VolumeBuilds; }
  bool ReadsInputInPlace() const;

  /// World-space bounds of the prepared volume (after Prepare succeeded).
  void GetWorldBounds(double bounds[6]) const;

  /// The per-pixel window depths ([0, 1]) a render's rays are cut to (each optional, one
  /// float per ray, row by row from the bottom): they end at End (opaque geometry) and
  /// start at Start (a depth-peeling stage's segment). A bare pointer is the end.
  struct PixelDepths
  {
    PixelDepths(const float* end = nullptr, const float* start = nullptr) // NOLINT: implicit
      : End(end)
      , Start(start)
    {
    }
    const float* End;
    const float* Start;
  };

  /// Renders the prepared scene; `depth` (optional) is the window depths per pixel;
  /// `control` carries the caller's progress, abort and level hooks. For the scattering
  /// models, `accumulator` (optional) receives the samples (progressive rendering: the
  /// caller keeps it while the scene is unchanged) and `radianceStdError` (optional) the
  /// standard error of each pixel's radiance, 3 per pixel. `progressiveLevels` as
  /// vo::RenderSettings::ProgressiveLevels.
  vo::RenderStats Render(const vo::PixelRays& rays, PixelDepths depth, vo::Image& image,
    const vo::RenderControl& control = {}, vo::RadianceAccumulator* accumulator = nullptr,
    std::vector<float>* radianceStdError = nullptr, int progressiveLevels = 0);

  /// The lights and background radiance of the scattering models (the others ignore
  /// them): the switched-on lights of `lights` (may be null) in world coordinates, as the
  /// radiometric contract of docs/design.md reads them.
  void SetLighting(vtkLightCollection* lights, const double backgroundRadiance[3]);
  /// A vtkLight as a kernel light; false if it is switched off.
  static bool ToKernelLight(vtkLight* light, vo::Light& out);
  /// Whether the prepared model is a scattering model.
  bool Scatters() const { return vo::IsScattering(this->Settings.Model); }

  /// With OpticalModel AUTO: the plan of the last Render into `plan` (reset if none).
  void GetLastPlan(vtkOpticalModelEffectPlan* plan) const;
  /// With OpticalModel AUTO, after Render of `image` with the same rays and depth: the
  /// per-pixel error estimate (vo::PixelErrorEstimate). False (and nothing written) if the
  /// last render was not planned.
  bool PixelErrorEstimate(const vo::PixelRays& rays, PixelDepths depth, const vo::Image& image,
    std::vector<float>& estimate);

  /// Blend mode, clipping and cropping applied by Render (null: none); not owned.
  void SetSceneOptions(vtkOpticalModelSceneOptions* options) { this->SceneOptions = options; }

private:
  bool PrepareGeometry(vtkImageData* image, vtkDataArray* scalars, vtkMatrix4x4* placement);
  void PrepareUnitDistance(vtkVolumeProperty* property);
  bool ConvertScalars(vtkDataArray* scalars, std::vector<float>& values, double scale);
  void ReportNonFinite(std::int64_t count);
  bool PrepareScalarVolume(vtkDataArray* scalars);
  bool PrepareClassifiedVolume(vtkDataArray* scalars, vtkVolumeProperty* property, int tableSize);
  bool PrepareScalars(vtkImageData* image, vtkDataArray* scalars, bool cellScalars,
    vtkVolumeProperty* property, const vtkOpticalModelParameters& params);
  bool PrepareTransferFunction(vtkVolumeProperty* property, int tableSize);
  bool PrepareSettings(vtkVolumeProperty* property, const vtkOpticalModelParameters& params);
  /// The kernel scene of the prepared volume for these rays, and the settings with the
  /// scene options applied.
  void MakeScene(const vo::PixelRays& rays, PixelDepths depth, vo::Scene& scene,
    vo::RenderSettings& settings);

  enum class Severity
  {
    Warning,
    Error
  };
  void Report(Severity severity, const std::string& message) const;
  /// Reports `message` under `topic` unless it is the message last reported there: a
  /// setting's warning appears once per change of the setting, not once per render.
  void ReportOnce(const std::string& topic, Severity severity, const std::string& message);
  /// The condition of `topic` is gone: its next message is reported again.
  void ClearReport(const std::string& topic) { this->Reported.IsNew(topic, std::string()); }
  void WarnIgnoredSettings(vtkVolumeProperty* property, int opticalModel);
  /// Whether the scalars can be read in place (one-component float in VTK's standard
  /// layout); anything else is converted to a kernel-owned copy.
  bool ScalarsReadInPlace(vtkDataArray* scalars) const;

  vtkObject* Owner;
  vtkVolumeOpticsInternals::MessageMemory Reported;
  // The scalars rendered: the input's array, or a point array converted from cell data or
  // from a vector array (magnitude or one component), owned here.
  vtkSmartPointer<vtkDataArray> Derived;
  std::vector<std::uint64_t> DerivedKey;
  vtkOpticalModelSceneOptions* SceneOptions = nullptr;
  // The input's grid.
  int Dims[3] = { 0, 0, 0 };
  vo::Mat4 WorldToIndex;
  double UnitDistance = 1.0;

  // One-component input: scalars and a transfer-function table.
  vo::ScalarVolume Volume;
  vo::TransferFunctionTable Table;
  // Four dependent components: pre-classified voxels.
  bool UseClassified = false;
  vo::ClassifiedVolume Classified;
  double ClassifiedMaxColour = 1.0;
  vo::RenderSettings Settings;
  // OpticalModel AUTO: plan each render for TargetError; the last plan (settled for its
  // image). The plan as made is kept with what it was made from (PlanKey) and reused
  // while that is unchanged; Plannings counts the plans made.
  bool PlanRequested = false;
  double TargetError = 1.0e-3;
  bool Planned = false;
  vo::EffectPlan LastPlan;
  vo::EffectPlan CachedPlan;
  std::vector<std::uint64_t> PlanKey;
  bool PlanReused = false;
  std::int64_t Plannings = 0;
  int NumberOfThreads = 0;
  std::vector<vo::Light> Lights;
  double BackgroundRadiance[3] = { 0, 0, 0 };
  vo::LightVolumeCache LightVolumes; // kept between renders (ShadowMethod LIGHT_VOLUME)
  double PhaseAnisotropy = 0;
  double WorldBounds[6] = { 0, 0, 0, 0, 0, 0 };
  double SmallestWorldSpacing = 1.0;
  double WorldDiagonal = 0.0;

  // What the cached volumes and the table were built from (see the Key structs in the
  // .cxx): the source objects' identities and modification times, sizes and settings.
  // The placement is not part of any key: it is set on the cached volume every render.
  std::vector<std::uint64_t> VolumeKey;
  std::vector<std::uint64_t> ClassifiedKey;
  std::vector<std::uint64_t> TableKey;
  std::int64_t VolumeBuilds = 0;
};

#endif
