#include "vtkOpticalModelVolumeRepresentation.h"

#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkCellData.h"
#include "vtkDataObject.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkLogger.h"
#include "vtkOpticalModelEffectPlan.h"
#include "vtkMath.h"
#include "vtkMultiProcessController.h"
#include "vtkPointData.h"
#include "vtkObjectFactory.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPVRenderView.h"
#include "vtkProp.h"
#include "vtkPropCollection.h"
#include "vtkRenderer.h"
#include "vtkVolumeProperty.h"

vtkStandardNewMacro(vtkOpticalModelVolumeRepresentation);

//------------------------------------------------------------------------------
vtkOpticalModelVolumeRepresentation::vtkOpticalModelVolumeRepresentation()
{
  // The superclass made a vtkMultiBlockVolumeMapper; nothing references it yet.
  this->VolumeMapper = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
  // The mapper rewrites its plan at the end of each render.
  this->GetOpticalModelMapper()->GetLastPlan()->AddObserver(
    vtkCommand::ModifiedEvent, this, &vtkOpticalModelVolumeRepresentation::LogPlan);
}

//------------------------------------------------------------------------------
const char* vtkOpticalModelVolumeRepresentation::GetOpticalModelPlan()
{
  vtkOpticalModelEffectPlan* plan = this->GetOpticalModelMapper()->GetLastPlan();
  return plan->GetValid() ? plan->GetDescription() : "";
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::LogPlan()
{
  const std::string plan = this->GetOpticalModelPlan();
  if (plan.empty() || plan == this->LoggedPlan)
  {
    return; // nothing planned, or the plan of the frame before (logged once)
  }
  this->LoggedPlan = plan;
  vtkLog(INFO, << "Optical Model Volume, Auto's plan for the last render:\n" << plan);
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
vtkOpticalModelForwardMacro(SamplesPerPixel, int);
vtkOpticalModelForwardMacro(Seed, int);
vtkOpticalModelForwardMacro(ShadowMethod, int);
vtkOpticalModelForwardMacro(ProgressiveLevels, int);
vtkOpticalModelForwardMacro(MaximumImageSampleDistance, double);
vtkOpticalModelForwardMacro(RegularStepTable, bool);
vtkOpticalModelForwardMacro(TakePartInDepthPeeling, bool);
#undef vtkOpticalModelForwardMacro

//------------------------------------------------------------------------------
// The models decide whether the ranks render their pieces or one rank the whole volume:
// a change between the two re-executes RequestData (MarkModified).
void vtkOpticalModelVolumeRepresentation::SetOpticalModel(int model)
{
  this->GetOpticalModelMapper()->SetOpticalModel(model);
  this->RegatherIfNeeded();
}
int vtkOpticalModelVolumeRepresentation::GetOpticalModel()
{
  return this->GetOpticalModelMapper()->GetOpticalModel();
}
void vtkOpticalModelVolumeRepresentation::SetFullModel(int model)
{
  this->GetOpticalModelMapper()->SetFullModel(model);
  this->RegatherIfNeeded();
}
int vtkOpticalModelVolumeRepresentation::GetFullModel()
{
  return this->GetOpticalModelMapper()->GetFullModel();
}

void vtkOpticalModelVolumeRepresentation::RegatherIfNeeded()
{
  vtkMultiProcessController* controller = vtkMultiProcessController::GetGlobalController();
  if (controller && controller->GetNumberOfProcesses() > 1 &&
    this->NeedsWholeVolume() != this->HoldsWholeVolume)
  {
    this->MarkModified();
  }
}

//------------------------------------------------------------------------------
bool vtkOpticalModelVolumeRepresentation::NeedsWholeVolume()
{
  // Shadow rays and scattered paths leave the sample's neighbourhood: a piece alone lacks
  // the medium they cross. Emission only is additive, and IceT's 8-bit over operator
  // does not saturate: where the pieces' light sums past 255 the composite wraps around
  // (measured: 255 levels, dark pixels where 1 rank renders white), so one rank renders
  // the whole volume and clamps once. Absorption, emission-absorption and single
  // scattering without shadows keep light <= alpha (no overflow) and depend on the view
  // ray's samples only, which the pieces split exactly.
  vtkOpticalModelVolumeMapper* mapper = this->GetOpticalModelMapper();
  const int model = mapper->GetOpticalModel() == vtkOpticalModelVolumeMapper::AUTO
    ? mapper->GetFullModel()
    : mapper->GetOpticalModel();
  return model == vtkOpticalModelVolumeMapper::EMISSION_ONLY ||
    model == vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS ||
    model == vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING;
}

//------------------------------------------------------------------------------
namespace
{
/// The pieces (image data on one lattice, possibly sharing boundary points) as one image
/// of their union extent; the arrays are those of the first non-empty piece.
vtkSmartPointer<vtkImageData> MergePieces(
  const std::vector<vtkSmartPointer<vtkDataObject>>& pieces)
{
  std::vector<vtkImageData*> images;
  int extent[6] = { VTK_INT_MAX, VTK_INT_MIN, VTK_INT_MAX, VTK_INT_MIN, VTK_INT_MAX, VTK_INT_MIN };
  for (const auto& piece : pieces)
  {
    auto* image = vtkImageData::SafeDownCast(piece);
    if (!image || image->GetNumberOfPoints() == 0)
    {
      continue;
    }
    images.push_back(image);
    const int* e = image->GetExtent();
    for (int axis = 0; axis < 3; ++axis)
    {
      extent[2 * axis] = std::min(extent[2 * axis], e[2 * axis]);
      extent[2 * axis + 1] = std::max(extent[2 * axis + 1], e[2 * axis + 1]);
    }
  }
  auto merged = vtkSmartPointer<vtkImageData>::New();
  if (images.empty())
  {
    return merged;
  }
  merged->SetExtent(extent);
  merged->SetOrigin(images[0]->GetOrigin());
  merged->SetSpacing(images[0]->GetSpacing());
  merged->SetDirectionMatrix(images[0]->GetDirectionMatrix());
  // Points, then cells (a piece's cells are those between its points).
  for (const bool cells : { false, true })
  {
    auto attributes = [cells](vtkImageData* image) -> vtkDataSetAttributes* {
      return cells ? static_cast<vtkDataSetAttributes*>(image->GetCellData())
                   : image->GetPointData();
    };
    vtkDataSetAttributes* out = attributes(merged);
    const vtkIdType count = cells ? merged->GetNumberOfCells() : merged->GetNumberOfPoints();
    out->CopyAllocate(attributes(images[0]), count);
    const int last = cells ? 1 : 0; // a cell's index runs to the last point but one
    for (vtkImageData* image : images)
    {
      vtkDataSetAttributes* in = attributes(image);
      int e[6];
      image->GetExtent(e);
      for (int k = e[4]; k <= std::max(e[4], e[5] - last); ++k)
      {
        for (int j = e[2]; j <= std::max(e[2], e[3] - last); ++j)
        {
          for (int i = e[0]; i <= std::max(e[0], e[1] - last); ++i)
          {
            int ijk[3] = { i, j, k };
            const vtkIdType from = cells ? image->ComputeCellId(ijk) : image->ComputePointId(ijk);
            const vtkIdType to = cells ? merged->ComputeCellId(ijk) : merged->ComputePointId(ijk);
            if (from >= 0 && to >= 0)
            {
              out->CopyData(in, from, to);
            }
          }
        }
      }
    }
    out->SetNumberOfTuples(count);
    // The pieces' ghost layers are real points of the whole volume.
    out->RemoveArray(vtkDataSetAttributes::GhostArrayName());
  }
  return merged;
}
}

//------------------------------------------------------------------------------
int vtkOpticalModelVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->Superclass::RequestData(request, inputVector, outputVector))
  {
    return 0;
  }
  vtkMultiProcessController* controller = vtkMultiProcessController::GetGlobalController();
  this->HoldsWholeVolume = false;
  if (!controller || controller->GetNumberOfProcesses() < 2 || !this->NeedsWholeVolume())
  {
    return 1; // each rank renders its piece, composited by the view
  }
  // Emission only, shadows and multiple scattering: rank 0 gathers the pieces and renders
  // the whole volume; the other ranks render nothing and add nothing to the composite.
  // Every rank reaches this point in the same pipeline update, as the collective Gather
  // needs.
  auto local = vtkSmartPointer<vtkImageData>::New();
  if (auto* piece = vtkImageData::SafeDownCast(this->Cache))
  {
    local->ShallowCopy(piece);
  }
  else if (this->Cache)
  {
    vtkWarningMacro(<< "Emission only, shadows and multiple scattering on several ranks need "
                       "the whole volume on one rank; a "
                    << this->Cache->GetClassName()
                    << " is not gathered, so each rank renders its piece alone (light paths "
                       "end at the piece's faces, emission may wrap past white).");
  }
  std::vector<vtkSmartPointer<vtkDataObject>> pieces;
  controller->Gather(local, pieces, 0);
  this->HoldsWholeVolume = true;
  if (controller->GetLocalProcessId() == 0)
  {
    vtkSmartPointer<vtkImageData> whole = MergePieces(pieces);
    this->Cache = whole;
    whole->GetBounds(this->DataBounds);
  }
  else
  {
    this->Cache = vtkSmartPointer<vtkImageData>::New();
    vtkMath::UninitializeBounds(this->DataBounds);
  }
  return 1;
}

//------------------------------------------------------------------------------
namespace
{
/// Whether the view renders remotely or on several ranks (then its compositor renders
/// over black, adds the background and applies FXAA after compositing).
bool IsDistributed(vtkPVRenderView* view)
{
  return view &&
    (view->GetUseDistributedRenderingForRender() || view->GetUseDistributedRenderingForLODRender());
}

/// Whether a visible prop other than volumes and 2-D overlays draws something (a prop
/// without bounds, as ParaView's hidden helpers, draws nothing): what FXAA acts on.
bool SurfacesDrawn(vtkRenderer* renderer)
{
  vtkPropCollection* props = renderer ? renderer->GetViewProps() : nullptr;
  const int count = props ? props->GetNumberOfItems() : 0;
  for (int i = 0; i < count; ++i)
  {
    auto* prop = vtkProp::SafeDownCast(props->GetItemAsObject(i));
    const bool surface =
      prop && prop->GetVisibility() && !prop->IsA("vtkVolume") && !prop->IsA("vtkActor2D");
    const double* b = surface ? prop->GetBounds() : nullptr;
    if (b && b[0] <= b[1] && b[2] <= b[3] && b[4] <= b[5])
    {
      return true;
    }
  }
  return false;
}
}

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
  // Remote and parallel renders clear the renderer to black (the compositor adds the
  // background afterwards), which would take the scattering models' environment light
  // away: give the mapper the view's background, read here before the render clears it.
  const bool distributed = IsDistributed(view);
  mapper->SetUseCompositedBackground(distributed);
  if (distributed)
  {
    mapper->SetCompositedBackground(view->GetRenderer()->GetBackground());
  }
  this->KeepVolumesOutOfDepthPeeling(
    view ? view->GetRenderer() : nullptr, mapper->GetTakePartInDepthPeeling());
  this->KeepVolumeOutOfFXAA(view);
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::KeepVolumeOutOfFXAA(vtkPVRenderView* view)
{
  // A local render applies FXAA before the volumes (vtkOpenGLRenderer: volumes need no
  // antialiasing), so the window holds the mapper's image. A distributed render (pvserver,
  // or pvbatch on several ranks) applies it after compositing, to the whole image
  // (vtkSynchronizedRenderers::PushImageToScreen): it smeared the volume's edges by up to
  // 11 8-bit levels, so it is turned off there. In a local render with nothing but
  // volumes and 2-D overlays, FXAA filters the bare one-colour background, which changes
  // no pixel and cost 30-70 ms a frame at 1024x768 (Mesa llvmpipe): turned off too,
  // silently. The view renders this frame after the representations' render requests and
  // reads UseFXAA then, so what is decided here acts on this frame.
  const bool distributed = IsDistributed(view);
  vtkRenderer* renderer = view ? view->GetRenderer() : nullptr;
  const bool plainBackground =
    renderer && !renderer->GetGradientBackground() && !renderer->GetTexturedBackground();
  const bool needed = view && !distributed && (SurfacesDrawn(renderer) || !plainBackground);
  if (needed || !view)
  {
    this->GiveBackFXAA(); // if this representation had turned it off
    return;
  }
  if (!view->GetUseFXAA())
  {
    return;
  }
  view->SetUseFXAA(false);
  this->FXAAView = view;
  if (distributed && !this->WarnedAboutFXAA)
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
void vtkOpticalModelVolumeRepresentation::KeepVolumesOutOfDepthPeeling(
  vtkRenderer* renderer, bool mapperTakesPart)
{
  // With DepthPeelingForVolumes, vtkDualDepthPeelingPass calls the volume mapper once per
  // stage into its own framebuffers. The mapper takes part (TakePartInDepthPeeling, on by
  // default): nothing to do. If it does not, it would draw a whole image each time and the
  // view would fill with garbage: then peeling for volumes is turned off and the volume
  // is drawn after the translucent geometry (rays still stop at opaque depth): right for
  // translucent surfaces behind the volume, while surfaces in front of it are shown
  // behind it.
  if (mapperTakesPart)
  {
    this->GiveBackDepthPeeling(); // if it had been turned off before
    return;
  }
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
    vtkWarningMacro(<< "Depth Peeling For Volumes is off in the Optical Model Volume's mapper "
                       "(TakePartInDepthPeeling): it is turned off in this view while the "
                       "representation renders. Translucent geometry is drawn before the "
                       "volume: correct behind the volume, but shown behind it when it is in "
                       "front.");
  }
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::GiveBackDepthPeeling()
{
  if (this->PeelingRenderer)
  {
    this->PeelingRenderer->SetUseDepthPeelingForVolumes(true); // what was turned off above
    this->PeelingRenderer = nullptr;
  }
}

//------------------------------------------------------------------------------
bool vtkOpticalModelVolumeRepresentation::RemoveFromView(vtkView* view)
{
  this->GiveBackDepthPeeling();
  this->GiveBackFXAA();
  return this->Superclass::RemoveFromView(view);
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::GiveBackFXAA()
{
  if (this->FXAAView)
  {
    this->FXAAView->SetUseFXAA(true); // what KeepVolumeOutOfFXAA turned off
    this->FXAAView = nullptr;
  }
}

//------------------------------------------------------------------------------
void vtkOpticalModelVolumeRepresentation::SetVisibility(bool visible)
{
  if (!visible)
  {
    this->GiveBackFXAA(); // a hidden volume needs no protection from it
  }
  this->Superclass::SetVisibility(visible);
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
