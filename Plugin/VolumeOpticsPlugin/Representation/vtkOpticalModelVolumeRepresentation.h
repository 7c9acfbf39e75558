/**
 * @class   vtkOpticalModelVolumeRepresentation
 * @brief   ParaView volume representation of image data that renders with
 *          vtkOpticalModelVolumeMapper.
 *
 * vtkImageVolumeRepresentation with its volume mapper replaced by a
 * vtkOpticalModelVolumeMapper. Everything else (data delivery, transfer functions,
 * the outline shown on ranks without data, ordered compositing) is the superclass's.
 * The mapper's settings are forwarded: the setters write the mapper, the getters read it.
 *
 * Before each render it also gives the mapper what the superclass gives its own mappers
 * only: the colour map's vector mode and component (magnitude or one component of a
 * vector array), and whether the view composites the image sort-last (IceT), which the
 * mapper needs to keep emission-only light from being dropped as empty pixels.
 *
 * Depth peeling for volumes (ParaView's default) is taken part in by the mapper
 * (vtkOpticalModelVolumeMapper::TakePartInDepthPeeling). Only if that is turned off does
 * the representation turn peeling for volumes off in its view (warning once) so that the
 * volume is drawn after the translucent geometry, and give it back when removed from the
 * view or when the mapper takes part again.
 *
 * With several ranks, emission only, single scattering with shadows and multiple
 * scattering (also as Auto's full model) are rendered by rank 0 from the whole volume,
 * gathered from the pieces when the data or the model changes; the other ranks draw
 * nothing. Light paths then cross the pieces' faces as in a 1-rank render, and emission
 * only's light is clamped once (IceT's 8-bit over operator adds the pieces' light
 * without saturating: sums past 255 wrapped around). The cost is the whole volume's
 * memory on rank 0, one gather per data change and a 1-rank render time.
 *
 * In remote and parallel rendering the view's FXAA is turned off while the representation
 * is shown (warning once), and turned back on when it is hidden or removed: ParaView
 * applies it there to the composited image, volumes included, where a local render keeps
 * volumes out of it.
 *
 * "Use Separate Opacity Array" is not supported: the opacity comes from the colour array,
 * with a warning naming both arrays. Partitioned data sets are not rendered (the
 * superclass warns); see
 * vtkOpticalModelVolumeMapper for what the mapper renders.
 *
 * @sa vtkOpticalModelVolumeMapper vtkImageVolumeRepresentation
 */
#ifndef vtkOpticalModelVolumeRepresentation_h
#define vtkOpticalModelVolumeRepresentation_h

#include "VolumeOpticsRepresentationModule.h" // for export macro
#include "vtkImageVolumeRepresentation.h"

#include "vtkWeakPointer.h" // for vtkWeakPointer

#include <string> // for std::string

class vtkOpticalModelVolumeMapper;
class vtkPVRenderView;
class vtkRenderer;

class VOLUMEOPTICSREPRESENTATION_EXPORT vtkOpticalModelVolumeRepresentation
  : public vtkImageVolumeRepresentation
{
public:
  static vtkOpticalModelVolumeRepresentation* New();
  vtkTypeMacro(vtkOpticalModelVolumeRepresentation, vtkImageVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** Forwarded to vtkOpticalModelVolumeMapper (same values and defaults). */
  void SetOpticalModel(int model);
  int GetOpticalModel();
  void SetCompositingOrder(int order);
  int GetCompositingOrder();
  void SetSampleDistance(double distance);
  double GetSampleDistance();
  void SetEarlyTerminationError(double error);
  double GetEarlyTerminationError();
  void SetTraversal(int traversal);
  int GetTraversal();
  void SetQuadrature(int quadrature);
  int GetQuadrature();
  void SetJitter(bool jitter);
  bool GetJitter();
  void SetJitterSeed(int seed);
  int GetJitterSeed();
  void SetAutoAdjustSampleDistances(bool adjust);
  bool GetAutoAdjustSampleDistances();
  void SetInteractiveSampleDistanceFactor(double factor);
  double GetInteractiveSampleDistanceFactor();
  void SetTargetError(double error);
  double GetTargetError();
  void SetFullModel(int model);
  int GetFullModel();
  void SetSamplesPerPixel(int samples);
  int GetSamplesPerPixel();
  void SetSeed(int seed);
  int GetSeed();
  void SetShadowMethod(int method);
  int GetShadowMethod();
  void SetProgressiveLevels(int levels);
  int GetProgressiveLevels();
  void SetMaximumImageSampleDistance(double distance);
  double GetMaximumImageSampleDistance();
  void SetRegularStepTable(bool table);
  bool GetRegularStepTable();
  void SetTakePartInDepthPeeling(bool takePart);
  bool GetTakePartInDepthPeeling();
  ///@}

  /**
   * Auto's plan for the last render as text (vtkOpticalModelEffectPlan's description);
   * "" when the optical model is not Auto or nothing was rendered. Each new plan is also
   * logged (vtkLog, INFO).
   */
  const char* GetOpticalModelPlan();

  /**
   * The command of the panel's "Show Last Plan" button. It changes nothing: ParaView's
   * command button updates the proxy's information properties after invoking its
   * command, which is what refreshes the panel's read-only Plan field (ParaView's panel
   * does not update a representation's information properties by itself).
   */
  void ShowOpticalModelPlan() {}

  /** The mapper this representation renders with (never null). */
  vtkOpticalModelVolumeMapper* GetOpticalModelMapper();

  /** Hiding the representation also gives the view back the FXAA it turned off. */
  void SetVisibility(bool visible) override;

protected:
  vtkOpticalModelVolumeRepresentation();
  ~vtkOpticalModelVolumeRepresentation() override;

  /**
   * The superclass's, then, for emission only, shadows and multiple scattering (also as
   * Auto's full model) with several ranks: the pieces gathered into the whole volume on
   * rank 0 and nothing on the others, so that light paths cross the pieces' faces and
   * emission only's light saturates once instead of wrapping in the composite.
   */
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  /** The superclass's update, then what it gives only its own mappers (see above). */
  void UpdateMapperParameters() override;

  /** Gives the view back the depth peeling for volumes and FXAA this representation
   * turned off. */
  bool RemoveFromView(vtkView* view) override;

private:
  /** Logs the mapper's plan when it is new (an observer of the plan's ModifiedEvent). */
  void LogPlan();
  std::string LoggedPlan; ///< the plan logged last

  /** Whether the optical model needs light paths beyond a rank's piece. */
  bool NeedsWholeVolume();
  bool HoldsWholeVolume = false; ///< RequestData gathered the pieces (several ranks)
  /** Re-executes RequestData when the model changes between pieces and whole volume. */
  void RegatherIfNeeded();

  /** Turns the view's depth peeling for volumes off (with a warning, once) unless the
   * mapper takes part in it. */
  void KeepVolumesOutOfDepthPeeling(vtkRenderer* renderer, bool mapperTakesPart);
  /** Turns it on again where it was turned off. */
  void GiveBackDepthPeeling();
  vtkWeakPointer<vtkRenderer> PeelingRenderer; ///< where it was turned off, if anywhere
  bool WarnedAboutDepthPeeling = false;

  /** Turns the view's FXAA off in distributed rendering (with a warning, once). */
  void KeepVolumeOutOfFXAA(vtkPVRenderView* view);
  vtkWeakPointer<vtkPVRenderView> FXAAView; ///< where it was turned off, if anywhere
  void GiveBackFXAA();
  bool WarnedAboutFXAA = false;

  /** Warns, once per change, that Use Separate Opacity Array is not honoured. */
  void WarnAboutSeparateOpacityArray();
  std::string SeparateOpacityWarning; ///< the last warning given ("" for none)

  vtkOpticalModelVolumeRepresentation(const vtkOpticalModelVolumeRepresentation&) = delete;
  void operator=(const vtkOpticalModelVolumeRepresentation&) = delete;
};

#endif
