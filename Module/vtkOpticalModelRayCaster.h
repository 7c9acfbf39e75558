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
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr

class vtkCamera;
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
  void SetOpticalModelToAuto() { this->SetOpticalModel(6); }
  vtkSetClampMacro(TargetError, double, 1.0e-9, 1.0e3);
  vtkGetMacro(TargetError, double);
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
  vtkSetClampMacro(Quadrature, int, 0, 3);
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
  double BackgroundRadianceBound = 1.0;
  vtkIdType LastNumberOfSamples = 0;

private:
  vtkOpticalModelRayCaster(const vtkOpticalModelRayCaster&) = delete;
  void operator=(const vtkOpticalModelRayCaster&) = delete;

  std::unique_ptr<vtkOpticalModelRenderCore> Core;
};

#endif
