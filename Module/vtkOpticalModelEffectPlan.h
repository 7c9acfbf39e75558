/**
 * @class   vtkOpticalModelEffectPlan
 * @brief   What an OpticalModel of AUTO decided for the last render: effects, step, errors.
 *
 * vtkOpticalModelVolumeMapper and vtkOpticalModelRayCaster with SetOpticalModelToAuto()
 * plan each render from the scene and their TargetError (the largest absolute error per
 * channel of the displayed pixel, radiance units): the optical model the scene calls for
 * (effects that change no pixel skipped exactly; absorption skipped in an optically thin
 * medium with a bound), the sample distance (world units) by step halving on a sparse grid
 * of the frame's rays, and the early-termination error; for multiple scattering the samples
 * per pixel from the noise of a pilot. A plan is reused while the scene it was made from is
 * unchanged. GetLastPlan() of either returns this object; PrintSelf prints the plan in
 * words. See docs/effect-plan.md.
 *
 * The setters are for the renderers that fill it.
 */
#ifndef vtkOpticalModelEffectPlan_h
#define vtkOpticalModelEffectPlan_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkObject.h"

#include <string> // for the effects' names and reasons
#include <vector> // for the effects

class VOLUMEOPTICS_EXPORT vtkOpticalModelEffectPlan : public vtkObject
{
public:
  static vtkOpticalModelEffectPlan* New();
  vtkTypeMacro(vtkOpticalModelEffectPlan, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Whether a render has been planned since the last Reset (false: the getters are 0).
  vtkGetMacro(Valid, bool);
  /// The optical model rendered (vtkOpticalModelVolumeMapper::EMISSION_ONLY, ...).
  vtkGetMacro(OpticalModel, int);
  /// The sample distance rendered, world units.
  vtkGetMacro(SampleDistance, double);
  vtkGetMacro(EarlyTerminationError, double);
  vtkGetMacro(TargetError, double);
  /// Rigorous bounds: the skipped effects' sum, and early termination.
  vtkGetMacro(SkippedEffectsBound, double);
  vtkGetMacro(TerminationBound, double);
  /// The step's error, estimated (NaN where not estimated).
  vtkGetMacro(StepErrorEstimate, double);
  /// Multiple scattering kept: the noise bound (held with the plan's stated confidence,
  /// see vo::EffectPlan::NoiseBound), settled from the render's own samples; else 0.
  vtkGetMacro(NoiseBound, double);
  /// The samples (light paths) per pixel and render the plan chose (multiple scattering).
  vtkGetMacro(SamplesPerPixel, int);
  /// The four above added.
  vtkGetMacro(EstimatedTotalError, double);
  /// Whether the last render reused the plan of an earlier one (nothing it depends on
  /// changed: volume, TFs, property, lights, camera, depth, clipping, target, image size),
  /// and how many plans the renderer has made so far.
  vtkGetMacro(Reused, bool);
  vtkGetMacro(NumberOfPlannings, vtkIdType);

  int GetNumberOfEffects() const { return static_cast<int>(this->Effects.size()); }
  /// Effect i's name ("absorption", "emission", "sampling step", ...), whether it is on,
  /// why, and the error bound of skipping it (0 when on or exact). Out of range: "", false, 0.
  const char* GetEffectName(int i) const;
  bool GetEffectOn(int i) const;
  const char* GetEffectReason(int i) const;
  double GetEffectErrorBound(int i) const;
  /// The plan in words, one effect per line.
  const char* GetDescription() const { return this->Description.c_str(); }

  void Reset();
  void SetPlan(int model, double sampleDistance, double terminationError, double target,
    double skippedBound, double terminationBound, double stepEstimate, double total,
    const std::string& description);
  void SetPlanning(double noiseBound, int samplesPerPixel, bool reused, vtkIdType plannings);
  void AddEffect(const std::string& name, bool on, const std::string& why, double bound);

protected:
  vtkOpticalModelEffectPlan() = default;
  ~vtkOpticalModelEffectPlan() override = default;

private:
  vtkOpticalModelEffectPlan(const vtkOpticalModelEffectPlan&) = delete;
  void operator=(const vtkOpticalModelEffectPlan&) = delete;

  struct Effect
  {
    std::string Name;
    bool On = true;
    std::string Why;
    double ErrorBound = 0.0;
  };
  bool Valid = false;
  int OpticalModel = 0;
  double SampleDistance = 0.0;
  double EarlyTerminationError = 0.0;
  double TargetError = 0.0;
  double SkippedEffectsBound = 0.0;
  double TerminationBound = 0.0;
  double StepErrorEstimate = 0.0;
  double EstimatedTotalError = 0.0;
  double NoiseBound = 0.0;
  int SamplesPerPixel = 0;
  bool Reused = false;
  vtkIdType NumberOfPlannings = 0;
  std::vector<Effect> Effects;
  std::string Description;
};

#endif
