#include "vtkOpticalModelEffectPlan.h"

#include "vtkObjectFactory.h"

vtkStandardNewMacro(vtkOpticalModelEffectPlan);

void vtkOpticalModelEffectPlan::Reset()
{
  this->Valid = false;
  this->OpticalModel = 0;
  this->SampleDistance = this->EarlyTerminationError = this->TargetError = 0.0;
  this->SkippedEffectsBound = this->TerminationBound = 0.0;
  this->StepErrorEstimate = this->EstimatedTotalError = this->NoiseBound = 0.0;
  this->SamplesPerPixel = 0;
  this->Reused = false;
  this->NumberOfPlannings = 0;
  this->Effects.clear();
  this->Description.clear();
  this->Modified();
}

void vtkOpticalModelEffectPlan::SetPlan(int model, double sampleDistance,
  double terminationError, double target, double skippedBound, double terminationBound,
  double stepEstimate, double total, const std::string& description)
{
  this->Valid = true;
  this->OpticalModel = model;
  this->SampleDistance = sampleDistance;
  this->EarlyTerminationError = terminationError;
  this->TargetError = target;
  this->SkippedEffectsBound = skippedBound;
  this->TerminationBound = terminationBound;
  this->StepErrorEstimate = stepEstimate;
  this->EstimatedTotalError = total;
  this->Description = description;
  this->Modified();
}

void vtkOpticalModelEffectPlan::SetPlanning(
  double noiseBound, int samplesPerPixel, bool reused, vtkIdType plannings)
{
  this->NoiseBound = noiseBound;
  this->SamplesPerPixel = samplesPerPixel;
  this->Reused = reused;
  this->NumberOfPlannings = plannings;
  this->Modified();
}

void vtkOpticalModelEffectPlan::AddEffect(
  const std::string& name, bool on, const std::string& why, double bound)
{
  this->Effects.push_back({ name, on, why, bound });
}

const char* vtkOpticalModelEffectPlan::GetEffectName(int i) const
{
  return i >= 0 && i < this->GetNumberOfEffects() ? this->Effects[i].Name.c_str() : "";
}

bool vtkOpticalModelEffectPlan::GetEffectOn(int i) const
{
  return i >= 0 && i < this->GetNumberOfEffects() && this->Effects[i].On;
}

const char* vtkOpticalModelEffectPlan::GetEffectReason(int i) const
{
  return i >= 0 && i < this->GetNumberOfEffects() ? this->Effects[i].Why.c_str() : "";
}

double vtkOpticalModelEffectPlan::GetEffectErrorBound(int i) const
{
  return i >= 0 && i < this->GetNumberOfEffects() ? this->Effects[i].ErrorBound : 0.0;
}

void vtkOpticalModelEffectPlan::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  if (!this->Valid)
  {
    os << indent << "(no render planned)\n";
    return;
  }
  std::string line;
  for (char c : this->Description)
  {
    if (c == '\n')
    {
      os << indent << line << "\n";
      line.clear();
    }
    else
    {
      line += c;
    }
  }
  if (!line.empty())
  {
    os << indent << line << "\n";
  }
  os << indent << (this->Reused ? "reused from an earlier render" : "planned for this render")
     << " (" << this->NumberOfPlannings << " plans made)\n";
}
