#include "vtkOpticalModelVolumeMapper.h"

#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRenderCore.h"
#include "vtkOpticalModelSceneOptions.h"

#include "vtkCamera.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderUtilities.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkPropCollection.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtkTimerLog.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtk_glew.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>


/**
 * Draws the kernel's premultiplied float image over the renderer's viewport: one texel
 * per ray with nearest filtering (no resampling, no half-pixel shift; a coarse
 * interactive image is magnified to blocks), blended as dst = src.rgb + (1 - src.a) dst,
 * which is L + T * background for every optical model (emission only has a = 0,
 * absorption only rgb = 0). Depth is neither tested nor written: the rays already stopped
 * at the geometry's depth.
 *
 * For progressive refinement it can also keep what the renderer drew before the volume
 * (SaveBackground, an exact 8-bit copy) and put it back (RestoreBackground), so that each
 * level is blended over the same pixels and the last one gives the window the bits of a
 * one-pass render.
 */
class vtkOpticalModelImageDisplay
{
public:
  void Draw(vtkRenderer* ren, const vo::Image& image)
  {
    auto* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
    if (!renWin || !this->ReadyQuad(renWin))
    {
      return;
    }
    this->Ready(this->Radiance, renWin);
    this->Radiance->Create2DFromRaw(image.Width, image.Height, 4, VTK_FLOAT,
      const_cast<float*>(image.Radiance.data()));
    vtkOpenGLState* state = renWin->GetState();
    vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
    vtkOpenGLState::ScopedglBlendFuncSeparate blendFunc(state);
    state->vtkglEnable(GL_BLEND);
    state->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    this->DrawTexture(renWin, this->Radiance);
  }

  /// Copies the renderer's viewport of the window's colour buffer (what was drawn
  /// before the volume); false if the window cannot give an exact copy.
  bool SaveBackground(vtkRenderer* ren)
  {
    auto* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
    if (!renWin || renWin->GetMultiSamples() > 1 || !this->ReadyQuad(renWin))
    {
      return false; // a multisampled buffer cannot be copied to a texture
    }
    int width, height, x0, y0;
    ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
    this->Ready(this->Background, renWin);
    if (!this->Background->Allocate2D(width, height, 4, VTK_UNSIGNED_CHAR))
    {
      return false;
    }
    this->Background->CopyFromFrameBuffer(x0, y0, 0, 0, width, height);
    return true;
  }

  /// Puts the saved pixels back (unblended).
  void RestoreBackground(vtkRenderer* ren)
  {
    auto* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
    if (!renWin || !this->Background || !this->ReadyQuad(renWin))
    {
      return;
    }
    vtkOpenGLState* state = renWin->GetState();
    vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
    state->vtkglDisable(GL_BLEND);
    this->DrawTexture(renWin, this->Background);
  }

  void Release(vtkWindow* window)
  {
    this->Quad.reset();
    for (vtkTextureObject* t : { this->Radiance.Get(), this->Background.Get() })
    {
      if (t)
      {
        t->ReleaseGraphicsResources(window);
      }
    }
  }

private:
  void Ready(vtkSmartPointer<vtkTextureObject>& texture, vtkOpenGLRenderWindow* renWin)
  {
    if (!texture)
    {
      texture = vtkSmartPointer<vtkTextureObject>::New();
    }
    texture->SetContext(renWin);
    texture->SetMinificationFilter(vtkTextureObject::Nearest);
    texture->SetMagnificationFilter(vtkTextureObject::Nearest);
    texture->SetWrapS(vtkTextureObject::ClampToEdge);
    texture->SetWrapT(vtkTextureObject::ClampToEdge);
  }

  bool ReadyQuad(vtkOpenGLRenderWindow* renWin)
  {
    if (!this->Quad)
    {
      std::string fs = vtkOpenGLRenderUtilities::GetFullScreenQuadFragmentShaderTemplate();
      vtkShaderProgram::Substitute(fs, "//VTK::FSQ::Decl", "uniform sampler2D radiance;");
      vtkShaderProgram::Substitute(
        fs, "//VTK::FSQ::Impl", "gl_FragData[0] = texture2D(radiance, texCoord);");
      this->Quad.reset(new vtkOpenGLQuadHelper(renWin,
        vtkOpenGLRenderUtilities::GetFullScreenQuadVertexShader().c_str(), fs.c_str(), ""));
    }
    else
    {
      renWin->GetShaderCache()->ReadyShaderProgram(this->Quad->Program);
    }
    return this->Quad->Program && this->Quad->Program->GetCompiled();
  }

  /// The texture over the viewport, depth neither tested nor written; blending as set.
  void DrawTexture(vtkOpenGLRenderWindow* renWin, vtkTextureObject* texture)
  {
    vtkOpenGLState* state = renWin->GetState();
    vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
    vtkOpenGLState::ScopedglDepthMask depthMask(state);
    state->vtkglDisable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_FALSE);
    texture->Activate();
    this->Quad->Program->SetUniformi("radiance", texture->GetTextureUnit());
    this->Quad->Render();
    texture->Deactivate();
  }

  vtkSmartPointer<vtkTextureObject> Radiance;
  vtkSmartPointer<vtkTextureObject> Background;
  std::unique_ptr<vtkOpenGLQuadHelper> Quad;
};

namespace
{
/// Whether a prop of the renderer other than volumes and 2-D overlays may have written
/// depth under the volume (then the depth buffer is read to stop the rays there). A prop
/// with no bounds (an actor of empty data, as a host's hidden helpers) draws nothing.
bool OpaqueGeometryDrawn(vtkRenderer* ren)
{
  vtkPropCollection* props = ren->GetViewProps();
  vtkCollectionSimpleIterator it;
  props->InitTraversal(it);
  while (vtkProp* prop = props->GetNextProp(it))
  {
    if (!prop->GetVisibility() || prop->IsA("vtkVolume") || prop->IsA("vtkActor2D"))
    {
      continue;
    }
    const double* bounds = prop->GetBounds();
    const bool drawsSomething = bounds && bounds[0] <= bounds[1] && bounds[2] <= bounds[3] &&
      bounds[4] <= bounds[5];
    if (drawsSomething && prop->HasOpaqueGeometry())
    {
      return true;
    }
  }
  return false;
}

/// Gives every pixel with light an alpha that survives 8-bit storage and sort-last
/// compositing (see SetSortLastCompositing): alpha 1/255 where it is below.
void KeepLightForSortLastCompositing(vo::Image& image)
{
  constexpr float smallestAlpha = 1.0f / 255.0f; // one level of an 8-bit alpha channel
  float* pixel = image.Radiance.data();
  for (std::size_t i = 0, n = image.Radiance.size() / 4; i < n; ++i, pixel += 4)
  {
    if (pixel[3] < smallestAlpha && (pixel[0] > 0.0f || pixel[1] > 0.0f || pixel[2] > 0.0f))
    {
      pixel[3] = smallestAlpha;
    }
  }
}
}

vtkStandardNewMacro(vtkOpticalModelVolumeMapper);

vtkOpticalModelVolumeMapper::vtkOpticalModelVolumeMapper()
  : LastPlan(vtkOpticalModelEffectPlan::New())
  , Core(new vtkOpticalModelRenderCore(this))
  , SceneOptions(new vtkOpticalModelSceneOptions(this))
  , Display(new vtkOpticalModelImageDisplay)
  , Frame(new vo::Image)
{
}

vtkOpticalModelVolumeMapper::~vtkOpticalModelVolumeMapper()
{
  this->LastPlan->Delete();
}

vtkOpticalModelEffectPlan* vtkOpticalModelVolumeMapper::GetLastPlan()
{
  return this->LastPlan;
}

double vtkOpticalModelVolumeMapper::NextImageSampleDistance(
  double budgetSeconds, double lastSeconds, double sampleScale) const
{
  // A frame's cost is taken as proportional to its rays times its samples per ray,
  // pixels / f^2 / sampleScale: the last frame's time at its f and scale predicts the f
  // that fills the budget. Each interactive frame corrects the estimate again, so a fixed
  // overhead (which does not shrink with f) is absorbed after a few frames.
  if (!(lastSeconds > 0) || !(budgetSeconds > 0))
  {
    return this->LastImageSampleDistance > 0 ? this->LastImageSampleDistance : 1.0;
  }
  const double predicted = this->LastFrameImageSampleDistance *
    std::sqrt(lastSeconds / budgetSeconds * (this->LastFrameSampleScale / sampleScale));
  // Between interactive frames, go halfway (in log scale) to the prediction: on a loaded
  // machine one frame's time is noisy, and the full step overreacts to it (alternating
  // between too coarse and too slow frames). From a still frame, the full step.
  const double f =
    this->LastFrameInteractive ? std::sqrt(this->LastFrameImageSampleDistance * predicted) : predicted;
  return std::clamp(std::isfinite(f) ? f : 1.0, 1.0, this->MaximumImageSampleDistance);
}

void vtkOpticalModelVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  // TimeToDraw is this call's time on every path, early returns and aborts included.
  struct DrawTimer
  {
    vtkOpticalModelVolumeMapper* Mapper;
    vtkNew<vtkTimerLog> Timer;
    ~DrawTimer()
    {
      this->Timer->StopTimer();
      this->Mapper->TimeToDraw = this->Timer->GetElapsedTime();
    }
  } drawTimer{ this, {} };
  drawTimer.Timer->StartTimer();
  const double startSeconds = vtkTimerLog::GetUniversalTime();
  this->LastNumberOfSamples = 0;
  this->LastSampleDistance = 0;
  this->LastImageSampleDistance = 0;

  vtkImageData* input = vtkImageData::SafeDownCast(this->GetInput());
  if (!input && this->GetInput())
  {
    vtkErrorMacro(<< "The input is a " << this->GetInput()->GetClassName()
                  << "; only vtkImageData is rendered: nothing is drawn.");
    return;
  }
  int cellFlag = 0;
  vtkDataArray* scalars = input ? this->GetScalars(input, this->ScalarMode, this->ArrayAccessMode,
                                    this->ArrayId, this->ArrayName, cellFlag)
                                : nullptr;
  vtkOpticalModelParameters params = vtkOpticalModelParameters::Of(this);
  params.BackgroundRadianceBound = 1.0; // an 8-bit framebuffer holds radiance <= 1
  // The renderer gives the volume 1 / DesiredUpdateRate seconds (shared among its props);
  // VTK's mappers take less than a second as an interactive frame.
  const double budget = vol->GetAllocatedRenderTime();
  const bool lod = this->AutoAdjustSampleDistances && budget < 1.0;
  if (lod)
  {
    params.SampleDistanceScale = this->InteractiveSampleDistanceFactor;
  }
  if (!this->Core->Prepare(
        input, scalars, cellFlag == 1, vol->GetMatrix(), vol->GetProperty(), params))
  {
    return;
  }
  this->LastSampleDistance = this->Core->SampleDistanceInUse();

  int width, height, x0, y0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  vtkCamera* camera = ren->GetActiveCamera();
  if (width <= 0 || height <= 0 || this->Core->VolumeBehindEye(camera))
  {
    return; // nothing of the volume can be seen
  }
  // An interactive frame casts one ray per f x f pixels, drawn as a block.
  const double imageStep = lod
    ? this->NextImageSampleDistance(budget, this->LastFrameSeconds, params.SampleDistanceScale)
    : 1.0;
  const int raysX = std::max(1, static_cast<int>(std::ceil(width / imageStep)));
  const int raysY = std::max(1, static_cast<int>(std::ceil(height / imageStep)));
  vo::PixelRays rays;
  if (!this->Core->RaysFromCamera(camera, ren->GetTiledAspectRatio(), raysX, raysY, false, rays))
  {
    return;
  }
  this->LastImageSampleDistance = imageStep;

  // Opaque geometry drawn already ends the rays at its depth; with none, the buffer holds
  // the far plane everywhere, where the rays end anyway, so it is not read back.
  const float* depth = nullptr;
  if (OpaqueGeometryDrawn(ren))
  {
    this->Depth.resize(static_cast<std::size_t>(width) * height);
    ren->GetRenderWindow()->GetZbufferData(
      x0, y0, x0 + width - 1, y0 + height - 1, this->Depth.data());
    if (raysX != width || raysY != height)
    {
      // The depth under each coarse ray's centre.
      std::vector<float> coarse(static_cast<std::size_t>(raysX) * raysY);
      for (int y = 0; y < raysY; ++y)
      {
        const int py = std::min(height - 1, static_cast<int>((y + 0.5) * height / raysY));
        for (int x = 0; x < raysX; ++x)
        {
          const int px = std::min(width - 1, static_cast<int>((x + 0.5) * width / raysX));
          coarse[static_cast<std::size_t>(y) * raysX + x] =
            this->Depth[static_cast<std::size_t>(py) * width + px];
        }
      }
      this->Depth.swap(coarse);
    }
    depth = this->Depth.data();
  }

  vtkRenderWindow* renWin = ren->GetRenderWindow();
  vo::RenderControl control;
  control.Abort = [renWin]() { return renWin->CheckAbortStatus() != 0; };
  control.Progress = [this](double fraction) {
    this->InvokeEvent(vtkCommand::VolumeMapperRenderProgressEvent, &fraction);
  };
  // A still frame refines progressively: each level is shown in the window (over the
  // pixels drawn before the volume, kept aside) while the next one is cast.
  const bool progressive = !lod && this->ProgressiveLevels > 0 && this->Display->SaveBackground(ren);
  if (progressive)
  {
    control.Level = [this, ren, renWin](const vo::Image& image, int level, int levels) {
      if (level + 1 < levels)
      {
        this->Display->Draw(ren, image);
        {
          // Frame() leaves the whole window's viewport set: keep the renderer's.
          vtkOpenGLState* state = static_cast<vtkOpenGLRenderWindow*>(renWin)->GetState();
          vtkOpenGLState::ScopedglViewport viewport(state);
          vtkOpenGLState::ScopedglScissor scissor(state);
          renWin->Frame();
        }
        this->Display->RestoreBackground(ren);
      }
    };
  }
  this->SceneOptions->Update(this, input, vol->GetProperty());
  this->Core->SetSceneOptions(this->SceneOptions.get());
  vo::RadianceAccumulator* accumulator = nullptr;
  if (this->Core->Scatters())
  {
    this->Core->SetLighting(ren->GetLights(), this->EnvironmentBackground(ren));
    accumulator = this->AccumulatorFor(ren, vol, input, raysX, raysY, lod);
  }
  const vo::RenderStats stats = this->Core->Render(rays, depth, *this->Frame, control,
    accumulator, nullptr, progressive ? this->ProgressiveLevels : 0);
  this->LastNumberOfSamples = stats.Segments;
  this->Core->GetLastPlan(this->LastPlan);
  this->AccumulatedSamples = accumulator ? static_cast<int>(accumulator->Samples()) : 0;
  if (stats.Aborted)
  {
    return; // the window discards this frame
  }
  if (this->SortLastCompositing)
  {
    KeepLightForSortLastCompositing(*this->Frame);
  }
  this->Display->Draw(ren, *this->Frame);
  this->LastFrameSeconds = vtkTimerLog::GetUniversalTime() - startSeconds;
  this->LastFrameImageSampleDistance = imageStep;
  this->LastFrameSampleScale = params.SampleDistanceScale;
  this->LastFrameInteractive = lod;
}

vo::RadianceAccumulator* vtkOpticalModelVolumeMapper::AccumulatorFor(
  vtkRenderer* ren, vtkVolume* vol, vtkImageData* input, int width, int height, bool interactive)
{
  // Still frames of an unchanged scene refine the same estimate; anything that changes the
  // image (the camera, the volume's matrix or property, the input, the lights, the
  // background, a setting of this mapper, the viewport's size) starts again. Interactive
  // frames are never accumulated.
  std::vector<unsigned long long> key = { ren->GetActiveCamera()->GetMTime(), vol->GetMTime(),
    vol->GetProperty()->GetMTime(), input->GetMTime(), this->GetMTime(),
    static_cast<unsigned long long>(width), static_cast<unsigned long long>(height) };
  const double* background = this->EnvironmentBackground(ren);
  for (double b : { background[0], background[1], background[2] })
  {
    unsigned long long bits;
    std::memcpy(&bits, &b, sizeof bits);
    key.push_back(bits);
  }
  vtkLightCollection* lights = ren->GetLights();
  vtkCollectionSimpleIterator it;
  lights->InitTraversal(it);
  for (vtkLight* light = lights->GetNextLight(it); light; light = lights->GetNextLight(it))
  {
    key.push_back(reinterpret_cast<std::uintptr_t>(light));
    key.push_back(light->GetMTime());
  }
  if (!this->Accumulated)
  {
    this->Accumulated.reset(new vo::RadianceAccumulator);
  }
  if (interactive || key != this->AccumulatedKey)
  {
    this->Accumulated->Reset(width, height);
    this->AccumulatedKey = interactive ? std::vector<unsigned long long>() : key;
  }
  return this->Accumulated.get();
}

const double* vtkOpticalModelVolumeMapper::EnvironmentBackground(vtkRenderer* ren) const
{
  return this->UseCompositedBackground ? this->CompositedBackground : ren->GetBackground();
}

vtkIdType vtkOpticalModelVolumeMapper::GetNumberOfVolumeBuilds() const
{
  return static_cast<vtkIdType>(this->Core->GetVolumeBuildCount());
}

bool vtkOpticalModelVolumeMapper::GetReadsInputInPlace() const
{
  return this->Core->ReadsInputInPlace();
}

void vtkOpticalModelVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Display->Release(window);
}

bool vtkOpticalModelVolumeMapper::IsSimdAvailable()
{
  return vo::SimdAvailable();
}

void vtkOpticalModelVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  vtkOpticalModelRenderCore::PrintParameters(vtkOpticalModelParameters::Of(this), os, indent);
  os << indent << "AutoAdjustSampleDistances: " << (this->AutoAdjustSampleDistances ? "On" : "Off")
     << " (interactive factor " << this->InteractiveSampleDistanceFactor << ")\n";
  os << indent << "MaximumImageSampleDistance: " << this->MaximumImageSampleDistance << "\n";
  os << indent << "ProgressiveLevels: " << this->ProgressiveLevels << "\n";
  os << indent << "SortLastCompositing: " << (this->SortLastCompositing ? "On" : "Off") << "\n";
  os << indent << "UseCompositedBackground: " << (this->UseCompositedBackground ? "On" : "Off")
     << " (" << this->CompositedBackground[0] << ", " << this->CompositedBackground[1] << ", "
     << this->CompositedBackground[2] << ")\n";
  os << indent << "LastSampleDistance: " << this->LastSampleDistance << "\n";
  os << indent << "LastImageSampleDistance: " << this->LastImageSampleDistance << "\n";
  os << indent << "LastNumberOfSamples: " << this->LastNumberOfSamples << "\n";
  os << indent << "LastPlan:\n";
  this->LastPlan->PrintSelf(os, indent.GetNextIndent());
  os << indent << "AccumulatedSamples: " << this->AccumulatedSamples << "\n";
}
