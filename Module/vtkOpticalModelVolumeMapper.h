/**
 * @class   vtkOpticalModelVolumeMapper
 * @brief   CPU ray-casting volume mapper for N. Max's optical models.
 *
 * A drop-in for vtkFixedPointVolumeRayCastMapper on vtkImageData with single-component
 * point scalars. It reads the vtkVolume's matrix and vtkVolumeProperty (colour and
 * scalar-opacity transfer functions of component 0, ScalarOpacityUnitDistance,
 * nearest or linear interpolation) and the renderer's camera, casts one ray through the
 * centre of every pixel of the viewport, and composites the result over what the
 * renderer has drawn so far, stopping each ray at the depth of opaque geometry.
 *
 * Differences from VTK's mappers, on purpose:
 * - The optical model is selectable (SetOpticalModel): emission only, absorption only
 *   (an X-ray of the background), or emission + absorption (VTK's composite blend).
 * - Arithmetic is exact per segment for piecewise-constant media, in float per sample
 *   and double along the ray; opacity is corrected for every step, including the
 *   first and last partial ones; images are identical for any number of threads.
 * - Early ray termination stops at a transmittance derived from
 *   EarlyTerminationError, the largest error it may add to any pixel channel.
 * - Both compositing orders are available (SetCompositingOrder); they agree to rounding.
 *
 * Limitations: shading, gradient opacity, 2-D transfer functions and label maps are not
 * implemented; each is warned about once per change and rendered without it (Shade on
 * renders unshaded). Cell scalars are rendered as point scalars averaged from the cells
 * around each point (as vtkCellDataToPointData). docs/settings.md lists what is done
 * with every VTK volume setting. The sampling lattice is anchored at the eye, so images
 * do not change when clipping planes move.
 *
 * @sa vtkOpticalModelRayCaster vtkFixedPointVolumeRayCastMapper
 */
#ifndef vtkOpticalModelVolumeMapper_h
#define vtkOpticalModelVolumeMapper_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <vector> // for std::vector

class vtkOpticalModelEffectPlan;
class vtkOpticalModelRenderCore;
class vtkOpticalModelSceneOptions;
namespace vo
{
struct Image;
}
class vtkOpticalModelImageDisplay;

class VOLUMEOPTICS_EXPORT vtkOpticalModelVolumeMapper : public vtkVolumeMapper
{
public:
  static vtkOpticalModelVolumeMapper* New();
  vtkTypeMacro(vtkOpticalModelVolumeMapper, vtkVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The optical models of N. Max, "Optical Models for Direct Volume Rendering" (1995).
  enum OpticalModels
  {
    EMISSION_ONLY = 0,
    ABSORPTION_ONLY = 1,
    EMISSION_ABSORPTION = 2,
    /// Planned per render from the scene and TargetError: the cheapest model and
    /// discretisation that meet it (see vtkOpticalModelEffectPlan, docs/effect-plan.md)
    AUTO = 6
  };
  enum CompositingOrders
  {
    FRONT_TO_BACK = 0,
    BACK_TO_FRONT = 1
  };
  /// The lecture's ray traversals.
  enum Traversals
  {
    EQUIDISTANT = 0, ///< samples SampleDistance apart, anchored at the eye
    VOXEL_WALK = 1,  ///< every voxel once, weighted by the length of the ray in its own cell
    CELL_WALK = 2    ///< every cell once, between exact entry and exit points on its faces
  };
  enum Quadratures
  {
    RIEMANN = 0,  ///< medium at each piece's start (standard compositing): first order
    MIDPOINT = 1, ///< medium at each piece's middle: second order
    TRAPEZOID = 2, ///< medium at both ends (bilinear on faces with CELL_WALK): second order
    ANALYTIC = 3   ///< field linear between the ends, split at TF entries, integrated exactly
  };

  ///@{
  /**
   * The optical model. EMISSION_ABSORPTION (default) reads the colour TF as the radiance
   * of the medium and the opacity TF as its extinction; EMISSION_ONLY reads
   * colour * opacity / ScalarOpacityUnitDistance as the light emitted per unit length;
   * ABSORPTION_ONLY ignores colour and attenuates the background.
   */
  vtkSetClampMacro(OpticalModel, int, EMISSION_ONLY, AUTO);
  vtkGetMacro(OpticalModel, int);
  void SetOpticalModelToEmissionOnly() { this->SetOpticalModel(EMISSION_ONLY); }
  void SetOpticalModelToAbsorptionOnly() { this->SetOpticalModel(ABSORPTION_ONLY); }
  void SetOpticalModelToEmissionAbsorption() { this->SetOpticalModel(EMISSION_ABSORPTION); }
  void SetOpticalModelToAuto() { this->SetOpticalModel(AUTO); }
  ///@}

  ///@{
  /**
   * AUTO's target: the largest absolute error per channel of the displayed pixel
   * (radiance units; default 1e-3). AUTO chooses the sample distance and the
   * early-termination error itself: SampleDistance, Traversal, Quadrature and
   * EarlyTerminationError are not used then.
   */
  vtkSetClampMacro(TargetError, double, 1.0e-9, 1.0e3);
  vtkGetMacro(TargetError, double);
  ///@}

  /// What AUTO decided for the last render (Valid false if it was not planned).
  vtkOpticalModelEffectPlan* GetLastPlan();

  ///@{
  /** Compositing order along each ray; only front-to-back can terminate rays early. */
  vtkSetClampMacro(CompositingOrder, int, FRONT_TO_BACK, BACK_TO_FRONT);
  vtkGetMacro(CompositingOrder, int);
  void SetCompositingOrderToFrontToBack() { this->SetCompositingOrder(FRONT_TO_BACK); }
  void SetCompositingOrderToBackToFront() { this->SetCompositingOrder(BACK_TO_FRONT); }
  ///@}

  ///@{
  /**
   * Distance between samples along a ray, in world units. A value <= 0 (the default, -1)
   * means automatic: half the smallest voxel spacing in the world (after the volume's
   * matrix), so data in any unit gets about two samples per voxel. A positive value is
   * used as given; NaN or infinity is reported once and replaced by the automatic value.
   */
  vtkSetMacro(SampleDistance, double);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /**
   * Coarser sampling while the render window asks for speed (default on, as in VTK's
   * ray-cast mappers): when the time the renderer allocates to the volume is below one
   * second (an interactor sets the window's DesiredUpdateRate to its interactive rate,
   * 15 frames/s by default, during interaction), the sample distance is multiplied by
   * InteractiveSampleDistanceFactor (default 2). Still renders (DesiredUpdateRate at its
   * still value) are not affected, so images do not depend on this setting.
   */
  vtkSetMacro(AutoAdjustSampleDistances, bool);
  vtkGetMacro(AutoAdjustSampleDistances, bool);
  vtkBooleanMacro(AutoAdjustSampleDistances, bool);
  vtkSetClampMacro(InteractiveSampleDistanceFactor, double, 1.0, 64.0);
  vtkGetMacro(InteractiveSampleDistanceFactor, double);
  ///@}

  /** The sample distance the last render used, in world units (0 if none). */
  vtkGetMacro(LastSampleDistance, double);

  /// How multi-component scalars (IndependentComponents on, or not 4 components) are
  /// reduced to the one scalar the transfer functions classify (as vtkSmartVolumeMapper).
  enum VectorModes
  {
    DISABLED = -1, ///< such scalars are an error (default)
    MAGNITUDE = 0, ///< the Euclidean norm of each tuple
    COMPONENT = 1  ///< component VectorComponent of each tuple
  };
  ///@{
  /** The vector mode (default DISABLED) and the component COMPONENT selects (default 0). */
  vtkSetClampMacro(VectorMode, int, DISABLED, COMPONENT);
  vtkGetMacro(VectorMode, int);
  void SetVectorModeToMagnitude() { this->SetVectorMode(MAGNITUDE); }
  void SetVectorModeToComponent() { this->SetVectorMode(COMPONENT); }
  void SetVectorModeToDisabled() { this->SetVectorMode(DISABLED); }
  vtkSetMacro(VectorComponent, int);
  vtkGetMacro(VectorComponent, int);
  ///@}

  ///@{
  /**
   * Largest error early ray termination may add to any channel of any pixel, in the
   * units of the colour TF (default 1e-3; 0 disables termination). The termination
   * transmittance follows from it and from the brightest colour in the TF.
   */
  vtkSetClampMacro(EarlyTerminationError, double, 0.0, 1.0);
  vtkGetMacro(EarlyTerminationError, double);
  ///@}

  ///@{
  /** How rays are cut into pieces (default EQUIDISTANT). */
  vtkSetClampMacro(Traversal, int, EQUIDISTANT, CELL_WALK);
  vtkGetMacro(Traversal, int);
  ///@}

  ///@{
  /** Where each piece's medium is taken (default MIDPOINT). */
  vtkSetClampMacro(Quadrature, int, RIEMANN, ANALYTIC);
  vtkGetMacro(Quadrature, int);
  ///@}

  ///@{
  /**
   * Shift every ray's sample lattice by a reproducible pseudo-random fraction of a step
   * (EQUIDISTANT only): trades wood-grain artefacts for noise. Off by default.
   */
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
  /** Whether UseSimd takes effect here: this build has the AVX2 path and this CPU runs it. */
  static bool IsSimdAvailable();
  ///@}

  ///@{
  /** Number of threads (0: all cores). The image does not depend on it. */
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  /** Ray segments integrated in the last render (for ns/sample measurements). */
  vtkGetMacro(LastNumberOfSamples, vtkIdType);

  /**
   * For tests and profiling: how many times the kernel volume has been built from the
   * input (a camera or volume move builds nothing), and whether the current one reads
   * the input's float array in place (no copy).
   */
  vtkIdType GetNumberOfVolumeBuilds() const;
  bool GetReadsInputInPlace() const;

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow*) override;

protected:
  vtkOpticalModelVolumeMapper();
  ~vtkOpticalModelVolumeMapper() override;

  int OpticalModel = EMISSION_ABSORPTION;
  double TargetError = 1.0e-3;
  vtkOpticalModelEffectPlan* LastPlan;
  int CompositingOrder = FRONT_TO_BACK;
  double SampleDistance = -1.0;
  double EarlyTerminationError = 1.0e-3;
  int NumberOfThreads = 0;
  int VectorMode = DISABLED;
  int VectorComponent = 0;
  bool AutoAdjustSampleDistances = true;
  double InteractiveSampleDistanceFactor = 2.0;
  double LastSampleDistance = 0.0;
  int Traversal = EQUIDISTANT;
  int Quadrature = MIDPOINT;
  bool Jitter = false;
  int JitterSeed = 0;
  bool UseSimd = true;
  vtkIdType LastNumberOfSamples = 0;

private:
  vtkOpticalModelVolumeMapper(const vtkOpticalModelVolumeMapper&) = delete;
  void operator=(const vtkOpticalModelVolumeMapper&) = delete;

  std::unique_ptr<vtkOpticalModelRenderCore> Core;
  std::unique_ptr<vtkOpticalModelSceneOptions> SceneOptions; ///< blend mode, clipping, cropping
  std::unique_ptr<vtkOpticalModelImageDisplay> Display;
  std::unique_ptr<vo::Image> Frame;        // reused between renders
  std::vector<float> Depth;                // the window's depth under the viewport
};

#endif
