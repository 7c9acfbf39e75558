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
 * Limitations: shading, gradient opacity, blend modes other than composite, cropping
 * and clipping planes are not implemented yet (a property with Shade on renders
 * unshaded). The sampling lattice is anchored at the eye, so images do not change
 * when clipping planes move.
 *
 * @sa vtkOpticalModelRayCaster vtkFixedPointVolumeRayCastMapper
 */
#ifndef vtkOpticalModelVolumeMapper_h
#define vtkOpticalModelVolumeMapper_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <vector> // for std::vector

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
    EMISSION_ABSORPTION = 2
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
  vtkSetClampMacro(OpticalModel, int, EMISSION_ONLY, EMISSION_ABSORPTION);
  vtkGetMacro(OpticalModel, int);
  void SetOpticalModelToEmissionOnly() { this->SetOpticalModel(EMISSION_ONLY); }
  void SetOpticalModelToAbsorptionOnly() { this->SetOpticalModel(ABSORPTION_ONLY); }
  void SetOpticalModelToEmissionAbsorption() { this->SetOpticalModel(EMISSION_ABSORPTION); }
  ///@}

  ///@{
  /** Compositing order along each ray; only front-to-back can terminate rays early. */
  vtkSetClampMacro(CompositingOrder, int, FRONT_TO_BACK, BACK_TO_FRONT);
  vtkGetMacro(CompositingOrder, int);
  void SetCompositingOrderToFrontToBack() { this->SetCompositingOrder(FRONT_TO_BACK); }
  void SetCompositingOrderToBackToFront() { this->SetCompositingOrder(BACK_TO_FRONT); }
  ///@}

  ///@{
  /**
   * Distance between samples along a ray, in world units (default 1, as in
   * vtkFixedPointVolumeRayCastMapper). A value that is not finite and positive is
   * reported and replaced by half the smallest voxel spacing.
   */
  vtkSetMacro(SampleDistance, double);
  vtkGetMacro(SampleDistance, double);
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

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow*) override;

protected:
  vtkOpticalModelVolumeMapper();
  ~vtkOpticalModelVolumeMapper() override;

  int OpticalModel = EMISSION_ABSORPTION;
  int CompositingOrder = FRONT_TO_BACK;
  double SampleDistance = 1.0;
  double EarlyTerminationError = 1.0e-3;
  int NumberOfThreads = 0;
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
