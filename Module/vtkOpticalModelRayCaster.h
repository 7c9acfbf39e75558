/**
 * @class   vtkOpticalModelRayCaster
 * @brief   window-free volume rendering: a vtkImageData volume in, a float image out.
 *
 * Renders the input volume as vtkOpticalModelVolumeMapper does, through the same
 * kernel path, but with no render window: the camera, the volume property, the output
 * size and the volume's placement matrix are parameters. The output is a 2-D
 * vtkImageData of OutputSize pixels, pixel (0, 0) at the lower left, with two float
 * point-data arrays:
 * - "Radiance" (4 components, the active scalars): premultiplied linear RGBA, RGB the
 *   light the volume sends to the eye, A = 1 - transmittance;
 * - "Transmittance" (1 component): the fraction of the background seen through the
 *   volume. Over a background of radiance B the displayed pixel is RGB + T * B.
 * - "RadianceStdError" (3 components, scattering models only): the standard error of
 *   each pixel's RGB radiance estimate (0 for the deterministic single scattering).
 *
 * The scattering models are lit by the lights given with AddLight (in world coordinates;
 * a light's transform, if any, is applied) and, for multiple scattering, by the
 * background radiance SetBackgroundRadiance (default black) from every direction.
 *
 * With ResetClippingRange on (default) the camera's clipping range is replaced, on a
 * copy, by one that encloses the volume, as vtkRenderer::ResetCameraClippingRange does,
 * and rays start at the eye (perspective) or the eye's plane (parallel), not at the near
 * plane: with no depth buffer to protect, an eye inside the volume sees the medium up to
 * itself. With ResetClippingRange off the camera's near and far planes clip the rays. The
 * samples are anchored at the eye, so neither moves them. A volume entirely behind the
 * eye renders as nothing (a transparent image, no message); a camera whose projection
 * cannot be inverted (view-up parallel to the view direction) is an error, with a
 * transparent image.
 *
 * The scalars are input array 0 (SetInputArrayToProcess; default: the active point
 * scalars), point or cell data.
 *
 * @sa vtkOpticalModelVolumeMapper
 */
#ifndef vtkOpticalModelRayCaster_h
#define vtkOpticalModelRayCaster_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkCommand.h" // for vtkCommand::UserEvent
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr

class vtkCamera;
class vtkLight;
class vtkLightCollection;
class vtkMatrix4x4;
class vtkOpticalModelEffectPlan;
class vtkOpticalModelRenderCore;
class vtkVolumeProperty;

class VOLUMEOPTICS_EXPORT vtkOpticalModelRayCaster : public vtkImageAlgorithm
{
public:
  static vtkOpticalModelRayCaster* New();
  vtkTypeMacro(vtkOpticalModelRayCaster, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** The transfer functions, unit distance and interpolation (required). */
  virtual void SetVolumeProperty(vtkVolumeProperty*);
  vtkGetObjectMacro(VolumeProperty, vtkVolumeProperty);
  ///@}

  ///@{
  /** The camera (required). */
  virtual void SetCamera(vtkCamera*);
  vtkGetObjectMacro(Camera, vtkCamera);
  ///@}

  ///@{
  /** Placement of the volume in the world, as vtkVolume's matrix (null: identity). */
  virtual void SetVolumeMatrix(vtkMatrix4x4*);
  vtkGetObjectMacro(VolumeMatrix, vtkMatrix4x4);
  ///@}

  ///@{
  /** Output size in pixels. */
  vtkSetVector2Macro(OutputSize, int);
  vtkGetVector2Macro(OutputSize, int);
  ///@}

  ///@{
  /** Replace the camera's clipping range by one enclosing the volume (default on). */
  vtkSetMacro(ResetClippingRange, bool);
  vtkGetMacro(ResetClippingRange, bool);
  vtkBooleanMacro(ResetClippingRange, bool);
  ///@}

  ///@{
  /**
   * Rendering settings, with the meaning and values of vtkOpticalModelVolumeMapper's
   * (vtkOpticalModelVolumeMapper::EMISSION_ONLY, ..., FRONT_TO_BACK, ...).
   */
  vtkSetClampMacro(OpticalModel, int, 0, 6);
  vtkGetMacro(OpticalModel, int);
  void SetOpticalModelToEmissionOnly() { this->SetOpticalModel(0); }
  void SetOpticalModelToAbsorptionOnly() { this->SetOpticalModel(1); }
  void SetOpticalModelToEmissionAbsorption() { this->SetOpticalModel(2); }
  void SetOpticalModelToSingleScattering() { this->SetOpticalModel(3); }
  void SetOpticalModelToSingleScatteringWithShadows() { this->SetOpticalModel(4); }
  void SetOpticalModelToMultipleScattering() { this->SetOpticalModel(5); }
  vtkSetClampMacro(SamplesPerPixel, int, 1, 1 << 20);
  vtkGetMacro(SamplesPerPixel, int);
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  vtkSetClampMacro(ShadowMethod, int, 0, 1);
  vtkGetMacro(ShadowMethod, int);
  void SetOpticalModelToAuto() { this->SetOpticalModel(6); }
  vtkSetClampMacro(TargetError, double, 1.0e-9, 1.0e3);
  vtkGetMacro(TargetError, double);
  /// AUTO's reference: the model whose image it reproduces within TargetError, dropping
  /// what the scene does not need (default EMISSION_ABSORPTION, VTK's composite meaning of
  /// the TFs; MULTIPLE_SCATTERING for the physically based one).
  vtkSetClampMacro(FullModel, int, 0, 5);
  vtkGetMacro(FullModel, int);
  vtkSetClampMacro(CompositingOrder, int, 0, 1);
  vtkGetMacro(CompositingOrder, int);
  vtkSetMacro(SampleDistance, double); ///< <= 0 (default -1): automatic, as the mapper's
  vtkGetMacro(SampleDistance, double);
  vtkSetClampMacro(VectorMode, int, -1, 1);
  vtkGetMacro(VectorMode, int);
  vtkSetMacro(VectorComponent, int);
  vtkGetMacro(VectorComponent, int);
  vtkSetClampMacro(EarlyTerminationError, double, 0.0, 1.0);
  vtkGetMacro(EarlyTerminationError, double);
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  vtkSetClampMacro(Traversal, int, 0, 2);
  vtkGetMacro(Traversal, int);
  vtkSetClampMacro(Quadrature, int, 0, 4); // vtkOpticalModelVolumeMapper::Quadratures
  vtkGetMacro(Quadrature, int);
  vtkSetMacro(Jitter, bool);
  vtkGetMacro(Jitter, bool);
  vtkBooleanMacro(Jitter, bool);
  vtkSetMacro(JitterSeed, int);
  vtkGetMacro(JitterSeed, int);
  ///@}

  ///@{
  /**
   * Evaluate samples eight at a time with AVX2 where the CPU has it (default on). The
   * image is bit-for-bit the same either way; off gives the portable scalar path, for
   * comparison. PrintSelf reports whether this CPU and build have the vector path.
   */
  vtkSetMacro(UseSimd, bool);
  vtkGetMacro(UseSimd, bool);
  vtkBooleanMacro(UseSimd, bool);
  ///@}

  ///@{
  /**
   * The regular-step fast path (default on; off gives the exact path): with the
   * equidistant traversal, front to back, the midpoint or Riemann rule, emission +
   * absorption or absorption only, every full lattice step reads a transfer-function table
   * of per-step optical depth and colour, takes 1 - exp(-tau) by a float exponential,
   * steps its position in float and composites in float; the partial pieces at the range
   * ends keep the exact path. Bit-identical with UseSimd on and off. It differs from the
   * exact path by float rounding only (bounded in the kernel, Media.h; on the CT head far
   * below one 8-bit level, docs/benchmark.md). Pre-classified (RGBA) input takes it too:
   * the opacity correction (1 - alpha)^r per step in float (a float logarithm and the
   * same exponential), with AVX2 eight rays at a time (docs/settings.md). Ignored by the
   * other settings (PREINTEGRATED has its own table of running integrals).
   */
  vtkSetMacro(RegularStepTable, bool);
  vtkGetMacro(RegularStepTable, bool);
  vtkBooleanMacro(RegularStepTable, bool);
  ///@}

  ///@{
  /**
   * Brightest background the output will be composited over; early termination keeps
   * the composited pixel within EarlyTerminationError for backgrounds up to it (default 1).
   */
  vtkSetClampMacro(BackgroundRadianceBound, double, 0.0, 1.0e30);
  vtkGetMacro(BackgroundRadianceBound, double);
  ///@}

  /**
   * What OpticalModel AUTO (6, see vtkOpticalModelVolumeMapper::AUTO) decided for the last
   * execution (Valid false if it was not planned). A planned execution also outputs the
   * point array "ErrorEstimate" unless ComputeErrorEstimate is off (default on): per pixel,
   * an estimate of the largest error of a displayed channel (see vtkOpticalModelEffectPlan;
   * it costs one more render at half the samples).
   */
  vtkOpticalModelEffectPlan* GetLastPlan();
  vtkSetMacro(ComputeErrorEstimate, bool);
  vtkGetMacro(ComputeErrorEstimate, bool);
  vtkBooleanMacro(ComputeErrorEstimate, bool);

  ///@{
  /** The lights of the scattering models (the others ignore them). */
  void AddLight(vtkLight* light);
  void RemoveAllLights();
  vtkLightCollection* GetLights();
  ///@}
  ///@{
  /**
   * The background radiance (linear RGB, >= 0; default 0): what the scattering models'
   * rays see when they leave the volume (multiple scattering: the environment radiance
   * arriving from every direction). The output stays "over no background": RGB + T B is
   * the displayed pixel, as for the other models.
   */
  vtkSetVector3Macro(BackgroundRadiance, double);
  vtkGetVector3Macro(BackgroundRadiance, double);
  ///@}
  ///@{
  /**
   * Progressive refinement (0, the default, is off): n > 0 casts first every 2^n-th pixel
   * each way, then the pixels in between, level by level (n + 1 levels). After each level
   * but the last the output arrays hold the image so far (each pixel not cast yet a copy
   * of a cast one) and LevelEvent is invoked with an int[2] { level, n + 1 } as call data.
   * The finished output is bit for bit that of a one-pass render. An abort
   * (SetAbortExecute) after a level leaves that level's image in the output; before the
   * first, a transparent one.
   */
  vtkSetClampMacro(ProgressiveLevels, int, 0, 16); // 16: vo::MaxProgressiveLevels
  vtkGetMacro(ProgressiveLevels, int);
  ///@}
  /** Invoked after each progressive level but the last (see ProgressiveLevels). */
  enum
  {
    LevelEvent = vtkCommand::UserEvent + 1100
  };

  /** Ray segments integrated in the last execution. */
  vtkGetMacro(LastNumberOfSamples, vtkIdType);

  /** For tests and profiling, as vtkOpticalModelVolumeMapper's. */
  vtkIdType GetNumberOfVolumeBuilds() const;
  bool GetReadsInputInPlace() const;

  vtkMTimeType GetMTime() override;

protected:
  vtkOpticalModelRayCaster();
  ~vtkOpticalModelRayCaster() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  vtkVolumeProperty* VolumeProperty = nullptr;
  vtkCamera* Camera = nullptr;
  vtkMatrix4x4* VolumeMatrix = nullptr;
  int OutputSize[2] = { 256, 256 };
  bool ResetClippingRange = true;
  int OpticalModel = 2;
  double TargetError = 1.0e-3;
  int FullModel = 2;
  vtkOpticalModelEffectPlan* LastPlan;
  bool ComputeErrorEstimate = true;
  int CompositingOrder = 0;
  double SampleDistance = -1.0;
  double EarlyTerminationError = 1.0e-3;
  int NumberOfThreads = 0;
  int VectorMode = -1;
  int VectorComponent = 0;
  int Traversal = 0;
  int Quadrature = 1;
  bool Jitter = false;
  int JitterSeed = 0;
  bool UseSimd = true;
  bool RegularStepTable = true;
  double BackgroundRadianceBound = 1.0;
  int ProgressiveLevels = 0;
  vtkIdType LastNumberOfSamples = 0;
  int SamplesPerPixel = 1;
  int Seed = 0;
  int ShadowMethod = 0;
  double BackgroundRadiance[3] = { 0, 0, 0 };
  vtkLightCollection* Lights = nullptr;

private:
  vtkOpticalModelRayCaster(const vtkOpticalModelRayCaster&) = delete;
  void operator=(const vtkOpticalModelRayCaster&) = delete;

  std::unique_ptr<vtkOpticalModelRenderCore> Core;
};

#endif
