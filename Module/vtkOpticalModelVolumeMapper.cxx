#include "vtkOpticalModelVolumeMapper.h"

#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRenderCore.h"
#include "vtkOpticalModelSceneOptions.h"

#include "vtkCamera.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderUtilities.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtkTimerLog.h"
#include "vtkVolume.h"
#include "vtk_glew.h"


/**
 * Draws the kernel's premultiplied float image over the renderer's viewport: one texel
 * per pixel with nearest filtering (no resampling, no half-pixel shift), blended as
 * dst = src.rgb + (1 - src.a) dst, which is L + T * background for every optical model
 * (emission only has a = 0, absorption only rgb = 0). Depth is neither tested nor
 * written: the rays already stopped at the geometry's depth.
 */
class vtkOpticalModelImageDisplay
{
public:
  void Draw(vtkRenderer* ren, const vo::Image& image)
  {
    auto* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
    if (!renWin)
    {
      return;
    }
    if (!this->Texture)
    {
      this->Texture = vtkSmartPointer<vtkTextureObject>::New();
    }
    this->Texture->SetContext(renWin);
    this->Texture->SetMinificationFilter(vtkTextureObject::Nearest);
    this->Texture->SetMagnificationFilter(vtkTextureObject::Nearest);
    this->Texture->SetWrapS(vtkTextureObject::ClampToEdge);
    this->Texture->SetWrapT(vtkTextureObject::ClampToEdge);
    this->Texture->Create2DFromRaw(image.Width, image.Height, 4, VTK_FLOAT,
      const_cast<float*>(image.Radiance.data()));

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
    if (!this->Quad->Program || !this->Quad->Program->GetCompiled())
    {
      return;
    }

    vtkOpenGLState* state = renWin->GetState();
    vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
    vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
    vtkOpenGLState::ScopedglBlendFuncSeparate blendFunc(state);
    vtkOpenGLState::ScopedglDepthMask depthMask(state);
    state->vtkglEnable(GL_BLEND);
    state->vtkglDisable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_FALSE);
    state->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

    this->Texture->Activate();
    this->Quad->Program->SetUniformi("radiance", this->Texture->GetTextureUnit());
    this->Quad->Render();
    this->Texture->Deactivate();
  }

  void Release(vtkWindow* window)
  {
    this->Quad.reset();
    if (this->Texture)
    {
      this->Texture->ReleaseGraphicsResources(window);
    }
  }

private:
  vtkSmartPointer<vtkTextureObject> Texture;
  std::unique_ptr<vtkOpenGLQuadHelper> Quad;
};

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
  this->LastNumberOfSamples = 0;
  this->LastSampleDistance = 0;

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
  const bool interactive = vol->GetAllocatedRenderTime() < 1.0;
  if (this->AutoAdjustSampleDistances && interactive)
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
  vo::PixelRays rays;
  if (!this->Core->RaysFromCamera(camera, ren->GetTiledAspectRatio(), width, height, false, rays))
  {
    return;
  }

  // Opaque geometry has been drawn already; its depth ends the rays.
  this->Depth.resize(static_cast<std::size_t>(width) * height);
  ren->GetRenderWindow()->GetZbufferData(
    x0, y0, x0 + width - 1, y0 + height - 1, this->Depth.data());

  vtkRenderWindow* renWin = ren->GetRenderWindow();
  vo::RenderControl control;
  control.Abort = [renWin]() { return renWin->CheckAbortStatus() != 0; };
  control.Progress = [this](double fraction) {
    this->InvokeEvent(vtkCommand::VolumeMapperRenderProgressEvent, &fraction);
  };
  this->SceneOptions->Update(this, input, vol->GetProperty());
  this->Core->SetSceneOptions(this->SceneOptions.get());
  const vo::RenderStats stats = this->Core->Render(rays, this->Depth.data(), *this->Frame, control);
  this->LastNumberOfSamples = stats.Segments;
  this->Core->GetLastPlan(this->LastPlan);
  if (stats.Aborted)
  {
    return; // the window discards this frame
  }
  this->Display->Draw(ren, *this->Frame);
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
  os << indent << "LastSampleDistance: " << this->LastSampleDistance << "\n";
  os << indent << "LastNumberOfSamples: " << this->LastNumberOfSamples << "\n";
  os << indent << "LastPlan:\n";
  this->LastPlan->PrintSelf(os, indent.GetNextIndent());
}
