#include "vtkOpticalModelVolumeRepresentation.h"

#include "vtkColorTransferFunction.h"
#include "vtkDataObject.h"
#include "vtkInformation.h"
#include "vtkObjectFactory.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPVRenderView.h"
#include "vtkPropCollection.h"
#include "vtkRenderer.h"
#include "vtkVolumeProperty.h"

vtkStandardNewMacro(vtkOpticalModelVolumeRepresentation);

//------------------------------------------------------------------------------
vtkOpticalModelVolumeRepresentation::vtkOpticalModelVolumeRepresentation()
{
  // The superclass made a vtkMultiBlockVolumeMapper; nothing references it yet.
  this->VolumeMapper = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
}

//------------------------------------------------------------------------------
vtkOpticalModelVolumeRepresentation::~vtkOpticalModelVolumeRepresentation() = default;

//------------------------------------------------------------------------------
vtkOpticalModelVolumeMapper* vtkOpticalModelVolumeRepresentation::GetOpticalModelMapper()
{
  // VolumeMapper is only ever assigned in the constructor above.
  return static_cast<vtkOpticalModelVolumeMapper*>(this->VolumeMapper.GetPointer());
}

//------------------------------------------------------------------------------
// Each setting is a setter that writes the mapper and a getter that reads it.
#define vtkOpticalModelForwardMacro(name, type)                                                \
  void vtkOpticalModelVolumeRepresentation::Set##name(type value)                              \
  {                                                                                            \
    this->GetOpticalModelMapper()->Set##name(value);                                           \
  }                                                                                            \
  type vtkOpticalModelVolumeRepresentation::Get##name()                                        \
  {                                                                                            \
    return this->GetOpticalModelMapper()->Get##name();                                         \
  }

vtkOpticalModelForwardMacro(OpticalModel, int);
vtkOpticalModelForwardMacro(CompositingOrder, int);
vtkOpticalModelForwardMacro(SampleDistance, double);
vtkOpticalModelForwardMacro(EarlyTerminationError, double);
vtkOpticalModelForwardMacro(Traversal, int);
vtkOpticalModelForwardMacro(Quadrature, int);
vtkOpticalModelForwardMacro(Jitter, bool);
vtkOpticalModelForwardMacro(JitterSeed, int);
vtkOpticalModelForwardMacro(AutoAdjustSampleDistances, bool);
vtkOpticalModelForwardMacro(InteractiveSampleDistanceFactor, double);
vtkOpticalModelForwardMacro(TargetError, double);
vtkOpticalModelForwardMacro(FullModel, int);
vtkOpticalModelForwardMacro(SamplesPerPixel, int);
vtkOpticalModelForwardMacro(Seed, int);
vtkOpticalModelForwardMacro(ShadowMethod, int);
vtkOpticalModelForwardMacro(ProgressiveLevels, int);
vtkOpticalModelForwardMacro(MaximumImageSampleDistance, double);
#undef vtkOpticalModelForwardMacro

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  vtkOpticalModelVolumeMapper* mapper = this->GetOpticalModelMapper();

  // The superclass sets these on vtkSmartVolumeMapper / vtkMultiBlockVolumeMapper only.
  // vtkScalarsToColors' MAGNITUDE (0) and COMPONENT (1) are the mapper's VectorModes;
  // without independent components (Map Scalars off) ParaView reads component 0 as the
  // superclass does.
  vtkColorTransferFunction* colors = this->Property->GetRGBTransferFunction(0);
  const bool independent = this->Property->GetIndependentComponents() != 0;
  const int mode = independent && colors ? colors->GetVectorMode() : vtkScalarsToColors::COMPONENT;
  mapper->SetVectorMode(mode == vtkScalarsToColors::MAGNITUDE
      ? vtkOpticalModelVolumeMapper::MAGNITUDE
      : vtkOpticalModelVolumeMapper::COMPONENT);
  mapper->SetVectorComponent(independent && colors ? colors->GetVectorComponent() : 0);

  this->WarnAboutSeparateOpacityArray();

  // IceT composites this process's image with the others' (parallel or client-server).
  auto* view = vtkPVRenderView::SafeDownCast(this->GetView());
  mapper->SetSortLastCompositing(view && view->GetUseOrderedCompositing());
  this->KeepVolumesOutOfDepthPeeling(view ? view->GetRenderer() : nullptr);
  this->KeepVolumeOutOfFXAA(view);
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::KeepVolumeOutOfFXAA(vtkPVRenderView* view)
{
  // A local render applies FXAA before the volumes (vtkOpenGLRenderer: volumes need no
  // antialiasing), so the window holds the mapper's image. A distributed render (pvserver,
  // or pvbatch on several ranks) applies it after compositing, to the whole image
  // (vtkSynchronizedRenderers::PushImageToScreen): it smeared the volume's edges by up to
  // 11 8-bit levels. The view renders this frame after the representations' render
  // requests and reads UseFXAA then, so turning it off here acts on this frame.
  const bool distributed = view &&
    (view->GetUseDistributedRenderingForRender() || view->GetUseDistributedRenderingForLODRender());
  if (!distributed || !view->GetUseFXAA())
  {
    return;
  }
  view->SetUseFXAA(false);
  this->FXAAView = view;
  if (!this->WarnedAboutFXAA)
  {
    this->WarnedAboutFXAA = true;
    vtkWarningMacro(<< "FXAA is turned off in this view while the Optical Model Volume "
                       "representation is shown: in remote and parallel rendering ParaView "
                       "applies FXAA to the composited image, volumes included, which "
                       "changes the volume's pixels near its silhouette (a local render "
                       "keeps volumes out of FXAA).");
  }
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::KeepVolumesOutOfDepthPeeling(vtkRenderer* renderer)
{
  // With DepthPeelingForVolumes, vtkDualDepthPeelingPass calls the volume mapper once per
  // peel into its own framebuffers; this mapper draws a whole image each time and the
  // view fills with garbage. Without it the volume is drawn after the translucent
  // geometry (rays still stop at opaque depth): right for translucent surfaces behind
  // the volume, while surfaces in front of it are shown behind it.
  if (!renderer || !renderer->GetUseDepthPeeling() || !renderer->GetUseDepthPeelingForVolumes())
  {
    return;
  }
  renderer->SetUseDepthPeelingForVolumes(false);
  this->PeelingRenderer = renderer;
  // Without translucent geometry the change makes no difference: say nothing then.
  bool translucent = false;
  vtkCollectionSimpleIterator it;
  vtkPropCollection* props = renderer->GetViewProps();
  props->InitTraversal(it);
  while (vtkProp* prop = props->GetNextProp(it))
  {
    translucent = translucent ||
      (prop->GetVisibility() && prop->HasTranslucentPolygonalGeometry() &&
        prop != this->GetRenderedProp());
  }
  if (translucent && !this->WarnedAboutDepthPeeling)
  {
    this->WarnedAboutDepthPeeling = true;
    vtkWarningMacro(<< "Depth Peeling For Volumes is not supported by the Optical Model Volume "
                       "representation: it is turned off in this view while the "
                       "representation renders. Translucent geometry is drawn before the "
                       "volume: correct behind the volume, but shown behind it when it is in "
                       "front.");
  }
}

//------------------------------------------------------------------------------
bool vtkOpticalModelVolumeRepresentation::RemoveFromView(vtkView* view)
{
  if (this->PeelingRenderer)
  {
    this->PeelingRenderer->SetUseDepthPeelingForVolumes(true); // what was turned off above
    this->PeelingRenderer = nullptr;
  }
  if (this->FXAAView)
  {
    this->FXAAView->SetUseFXAA(true); // what was turned off above
    this->FXAAView = nullptr;
  }
  return this->Superclass::RemoveFromView(view);
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::WarnAboutSeparateOpacityArray()
{
  // The superclass appends the opacity array to the colour array as a second component
  // (dependent components); the mapper classifies one scalar, component 0 of that
  // array, through both transfer functions (see UpdateMapperParameters).
  std::string message;
  if (this->UseSeparateOpacityArray)
  {
    const char* colors = nullptr;
    if (vtkInformation* info = this->GetInputArrayInformation(0))
    {
      colors = info->Get(vtkDataObject::FIELD_NAME());
    }
    message = "Use Separate Opacity Array (opacity array '" + this->OpacityArrayName +
      "') is not supported by the Optical Model Volume representation: its mapper classifies "
      "one scalar through both transfer functions, so the opacity is taken from the colour "
      "array '" +
      std::string(colors ? colors : "") + "' instead.";
  }
  if (message != this->SeparateOpacityWarning)
  {
    this->SeparateOpacityWarning = message;
    if (!message.empty())
    {
      vtkWarningMacro(<< message);
    }
  }
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "OpticalModelMapper:\n";
  this->GetOpticalModelMapper()->PrintSelf(os, indent.GetNextIndent());
}
