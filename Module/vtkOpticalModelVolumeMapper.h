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
 * Limitations: shading (except in the single-scattering models, where Shade on is Phong
 * with gradient normals), gradient opacity, 2-D transfer functions and label maps are not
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
class PixelRays;
struct RenderControl;
class RadianceAccumulator;
}
class vtkOpticalModelImageDisplay;
class vtkOpenGLRenderPass;
struct vtkOpticalModelPeelingDepths;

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
    SINGLE_SCATTERING = 3,         ///< the lights scattered once towards the eye (sec. 4)
    SINGLE_SCATTERING_SHADOWS = 4, ///< the same, each light attenuated on its way (sec. 5)
    MULTIPLE_SCATTERING = 5,       ///< any number of scattering events, Monte Carlo (sec. 6)
    /// Planned per render from the scene and TargetError: the cheapest model and
    /// discretisation that meet it (see vtkOpticalModelEffectPlan, docs/effect-plan.md)
    AUTO = 6
  };
  /// How single scattering with shadows attenuates the lights.
  enum ShadowMethods
  {
    SHADOW_RAYS = 0, ///< a shadow ray per sample and light (exact to the quadrature)
    LIGHT_VOLUME = 1 ///< a light-transmittance volume per light, computed once per light/TF/volume change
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
    ANALYTIC = 3,  ///< field linear between the ends, split at TF entries, integrated exactly
    /// field linear between the ends, pre-integrated as one part from the TF's running
    /// integrals: exact optical depth, the mean colour's source (bounded error; exact for a
    /// constant colour); one lookup per piece. Pre-classified input: the trapezoid rule.
    /// Ignores RegularStepTable (docs/analytic.md)
    PREINTEGRATED = 4
  };

  ///@{
  /**
   * The optical model. EMISSION_ABSORPTION (default) reads the colour TF as the radiance
   * of the medium and the opacity TF as its extinction; EMISSION_ONLY reads
   * colour * opacity / ScalarOpacityUnitDistance as the light emitted per unit length;
   * ABSORPTION_ONLY ignores colour and attenuates the background. The scattering models
   * read the colour TF as the single-scattering albedo (values above 1 are an error), the
   * opacity TF as extinction, the property's ScatteringAnisotropy as the Henyey-Greenstein
   * g, and are lit by the renderer's lights (and, for MULTIPLE_SCATTERING, by its
   * background as environment radiance); see docs/design.md, "Radiometric contract".
   */
  vtkSetClampMacro(OpticalModel, int, EMISSION_ONLY, AUTO);
  vtkGetMacro(OpticalModel, int);
  void SetOpticalModelToEmissionOnly() { this->SetOpticalModel(EMISSION_ONLY); }
  void SetOpticalModelToAbsorptionOnly() { this->SetOpticalModel(ABSORPTION_ONLY); }
  void SetOpticalModelToEmissionAbsorption() { this->SetOpticalModel(EMISSION_ABSORPTION); }
  void SetOpticalModelToAuto() { this->SetOpticalModel(AUTO); }
  void SetOpticalModelToSingleScattering() { this->SetOpticalModel(SINGLE_SCATTERING); }
  void SetOpticalModelToSingleScatteringWithShadows() { this->SetOpticalModel(SINGLE_SCATTERING_SHADOWS); }
  void SetOpticalModelToMultipleScattering() { this->SetOpticalModel(MULTIPLE_SCATTERING); }
  ///@}
  ///@{
  /**
   * Multiple scattering: light paths per pixel and render (default 1). Still renders of an
   * unchanged scene add their samples to the previous ones (progressive refinement); a
   * change of the camera, the property, the input, the lights or any setting restarts.
   * Seed keys the random numbers (the image does not depend on the thread count).
   */
  vtkSetClampMacro(SamplesPerPixel, int, 1, 1 << 20);
  vtkGetMacro(SamplesPerPixel, int);
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  vtkSetClampMacro(ShadowMethod, int, SHADOW_RAYS, LIGHT_VOLUME);
  vtkGetMacro(ShadowMethod, int);
  /** Samples per pixel accumulated in the image last drawn (scattering models). */
  vtkGetMacro(AccumulatedSamples, int);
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
  /// AUTO's reference: the model whose image it reproduces within TargetError, dropping
  /// what the scene does not need (default EMISSION_ABSORPTION, VTK's composite meaning of
  /// the TFs; MULTIPLE_SCATTERING for the physically based one).
  vtkSetClampMacro(FullModel, int, 0, 5);
  vtkGetMacro(FullModel, int);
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
   * Level of detail while the render window asks for speed (default on, as in VTK's
   * ray-cast mappers): when the time the renderer allocates to the volume (its share of
   * 1 / vtkRenderWindow::GetDesiredUpdateRate()) is below one second, as an interactor
   * sets it during interaction (15 frames/s by default), the frame is interactive: the
   * sample distance is multiplied by InteractiveSampleDistanceFactor (default 2) and one
   * ray is cast per f x f pixels (an image sample distance f in [1,
   * MaximumImageSampleDistance], drawn as blocks), f chosen from the measured time of the
   * last frame so that the frame takes the allocated time. Still renders (DesiredUpdateRate
   * at its still value) are full quality: their images do not depend on these settings.
   */
  vtkSetMacro(AutoAdjustSampleDistances, bool);
  vtkGetMacro(AutoAdjustSampleDistances, bool);
  vtkBooleanMacro(AutoAdjustSampleDistances, bool);
  vtkSetClampMacro(InteractiveSampleDistanceFactor, double, 1.0, 64.0);
  vtkGetMacro(InteractiveSampleDistanceFactor, double);
  /** Largest image sample distance of an interactive frame, pixels (default 10, as VTK's). */
  vtkSetClampMacro(MaximumImageSampleDistance, double, 1.0, 64.0);
  vtkGetMacro(MaximumImageSampleDistance, double);
  ///@}

  /** The sample distance the last render used, in world units (0 if none). */
  vtkGetMacro(LastSampleDistance, double);
  /** The image sample distance the last render used, pixels per ray each way (0 if none). */
  vtkGetMacro(LastImageSampleDistance, double);

  ///@{
  /**
   * Progressive refinement of still frames (the lecture's scheme; 0, the default, is off):
   * n > 0 casts first every 2^n-th pixel each way, then the pixels in between, level by
   * level; after each level but the last the window shows the image so far (each pixel not
   * cast yet a copy of a cast one, vtkRenderWindow::Frame()), and the render window's abort
   * check is polled between chunks of rows. The finished frame is bit for bit that of a
   * one-pass render. Interactive (level-of-detail) frames and windows with multisampling
   * are rendered in one pass.
   */
  vtkSetClampMacro(ProgressiveLevels, int, 0, 16); // 16: vo::MaxProgressiveLevels
  vtkGetMacro(ProgressiveLevels, int);
  ///@}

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
  vtkSetClampMacro(Quadrature, int, RIEMANN, PREINTEGRATED);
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
  /** Number of threads (0: all cores). The image does not depend on it. */
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /**
   * Whether the image drawn is composited afterwards with other processes' images by
   * sort-last compositing (IceT in ParaView's parallel and client-server rendering;
   * default off). Such compositing treats pixels of alpha 0 as empty, and an 8-bit
   * framebuffer stores alphas below 1/510 as 0, which would drop emission-only light
   * (alpha 0 by definition) and faint emission-absorption light. When on, every pixel
   * with light and an alpha below 1/255 is drawn with alpha 1/255: what lies behind it,
   * in this image or composited later, is dimmed by at most 1/255 of its value.
   */
  vtkSetMacro(SortLastCompositing, bool);
  vtkGetMacro(SortLastCompositing, bool);
  vtkBooleanMacro(SortLastCompositing, bool);
  ///@}

  ///@{
  /**
   * The background the image is finally blended over, when the host draws the volume
   * over another one and adds the background after compositing (ParaView's remote and
   * parallel rendering clear the renderer to black while it renders). The scattering
   * models take the background as their environment light, so they need the view's
   * one, not the renderer's black. Off (the default): the renderer's background.
   */
  vtkSetMacro(UseCompositedBackground, bool);
  vtkGetMacro(UseCompositedBackground, bool);
  vtkSetVector3Macro(CompositedBackground, double);
  vtkGetVector3Macro(CompositedBackground, double);
  ///@}

  ///@{
  /**
   * Whether the mapper takes part in vtkDualDepthPeelingPass's peeling of volumes (a
   * renderer with UseDepthPeeling and UseDepthPeelingForVolumes, ParaView's defaults,
   * and translucent geometry in the view). The pass calls the mapper once per stage with
   * the depth segments each pixel's ray must integrate there; the mapper reads the pass's
   * depth textures back, casts every ray over its segment(s) on the CPU (the segments of
   * all stages partition the ray), and hands the pass its results through the pass's own
   * shader code, as vtkOpenGLGPUVolumeRayCastMapper does. Translucent geometry in front
   * of, behind and intersecting the volume is then composited in depth order. Off: the
   * mapper draws its whole image in every stage (wrong under that pass). Default on.
   */
  vtkSetMacro(TakePartInDepthPeeling, bool);
  vtkGetMacro(TakePartInDepthPeeling, bool);
  vtkBooleanMacro(TakePartInDepthPeeling, bool);
  ///@}

  /** Depth-peeling stages the mapper took part in since the last frame without peeling
   * (for tests: 0 when the renderer did not peel the volume). */
  vtkGetMacro(LastNumberOfPeelingStages, int);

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
  int FullModel = 2;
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
  double MaximumImageSampleDistance = 10.0;
  double LastImageSampleDistance = 0.0;
  int ProgressiveLevels = 0;
  int Traversal = EQUIDISTANT;
  int Quadrature = MIDPOINT;
  bool Jitter = false;
  int JitterSeed = 0;
  bool UseSimd = true;
  bool RegularStepTable = true;
  bool SortLastCompositing = false;
  bool TakePartInDepthPeeling = true;
  int LastNumberOfPeelingStages = 0;
  bool UseCompositedBackground = false;
  double CompositedBackground[3] = { 0.0, 0.0, 0.0 };
  vtkIdType LastNumberOfSamples = 0;
  int SamplesPerPixel = 1;
  int Seed = 0;
  int ShadowMethod = SHADOW_RAYS;
  int AccumulatedSamples = 0;

private:
  /// The scattering models' environment: CompositedBackground if used, else the renderer's.
  const double* EnvironmentBackground(vtkRenderer* ren) const;
  /// The accumulator a scattering render adds its samples to (reset when the scene changed).
  vo::RadianceAccumulator* AccumulatorFor(
    vtkRenderer* ren, vtkVolume* vol, vtkImageData* input, int width, int height, bool interactive);
  /// Renders this call's stage of the depth-peeling pass `pass` (its depths read back):
  /// each ray cast over the stage's segment(s), drawn through the pass's shader code.
  void RenderPeelingStage(vtkRenderer* ren, vtkVolume* vol, vtkOpenGLRenderPass* pass,
    const vtkOpticalModelPeelingDepths& depths, const vo::PixelRays& rays,
    const vo::RenderControl& control);
  vtkOpticalModelVolumeMapper(const vtkOpticalModelVolumeMapper&) = delete;
  void operator=(const vtkOpticalModelVolumeMapper&) = delete;

  /// The image sample distance of an interactive frame with `budgetSeconds` and the sample
  /// distance scaled by `sampleScale`, predicted from the last frame, which took
  /// `lastSeconds`.
  double NextImageSampleDistance(double budgetSeconds, double lastSeconds, double sampleScale) const;

  // The last completed frame: its time, image sample distance, sample-distance scale and
  // whether it was an interactive (level-of-detail) frame.
  double LastFrameSeconds = 0.0;
  double LastFrameImageSampleDistance = 1.0;
  double LastFrameSampleScale = 1.0;
  bool LastFrameInteractive = false;

  std::unique_ptr<vtkOpticalModelRenderCore> Core;
  std::unique_ptr<vtkOpticalModelSceneOptions> SceneOptions; ///< blend mode, clipping, cropping
  std::unique_ptr<vtkOpticalModelImageDisplay> Display;
  std::unique_ptr<vo::Image> Frame;        // reused between renders
  std::vector<float> Depth;                // the window's depth under the viewport
  std::unique_ptr<vo::Image> SecondCast;   // a peeling stage's second segment per pixel
  double PeelingImageStep = 1.0;           // the image sample distance of a peeled frame
  // Progressive multiple scattering: the samples so far, and what they were rendered from.
  std::unique_ptr<vo::RadianceAccumulator> Accumulated;
  std::vector<unsigned long long> AccumulatedKey;
};

#endif
