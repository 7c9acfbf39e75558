#include "vtkOpticalModelVolumeMapper.h"

#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelRenderCore.h"
#include "vtkOpticalModelSceneOptions.h"

#include "vtkCamera.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderPass.h"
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
#include <map>
#include <string>


/// A stage of vtkDualDepthPeelingPass that renders volumes, and the window depths
/// ([0, 1]) it gives, read back from its textures: viewport-sized, row by row from the
/// bottom, two per texel (the pass's (-near, far) encoding) except Opaque.
struct vtkOpticalModelPeelingDepths
{
  /// The pass's stage is not public: they are told apart by the samplers its shader code
  /// for the stage declares.
  enum class Stage
  {
    None,               ///< not a volume stage (or not that pass): draw as usual
    OutsideTranslucent, ///< before and behind all translucent geometry (two segments)
    Peel,               ///< between the last peel and the new one (two segments)
    AlphaBlend          ///< what is left between the peels after the last one (one)
  };
  Stage Current = Stage::None;
  int Width = 0, Height = 0;
  std::vector<float> Outer, Inner, Opaque, Range;
};
using PeelingStage = vtkOpticalModelPeelingDepths::Stage;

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
 *
 * Under vtkDualDepthPeelingPass it draws a stage's results instead through the pass's own
 * shader code (BeginPeelingStage, DrawPeelingStage; docs/paraview.md).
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

  /// Lets `pass` complete the stage's shader (its code calls castRay() once or twice per
  /// pixel, for the segments it computes) and reads back the depth textures it binds.
  bool BeginPeelingStage(vtkRenderer* ren, vtkOpenGLRenderPass* pass,
    vtkAbstractVolumeMapper* mapper, vtkVolume* vol, vtkOpticalModelPeelingDepths& depths)
  {
    auto* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
    if (!renWin)
    {
      return false;
    }
    vtkOpenGLQuadHelper* quad = this->PeelingQuad(renWin, pass, mapper, vol, depths.Current);
    if (!quad)
    {
      return false;
    }
    vtkShaderProgram* program = quad->Program;
    pass->SetShaderParameters(program, mapper, vol, quad->VAO);
    int width, height, x0, y0;
    ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
    depths.Width = width;
    depths.Height = height;
    vtkOpenGLState* state = renWin->GetState();
    switch (depths.Current)
    {
      case PeelingStage::OutsideTranslucent:
        return ReadSampler(state, program, "outerDepthTex", GL_RG, 2, width, height,
                 depths.Outer) &&
          ReadSampler(state, program, "innerDepthTex", GL_RG, 2, width, height, depths.Inner);
      case PeelingStage::Peel:
        return ReadSampler(state, program, "outerDepthTex", GL_RG, 2, width, height,
                 depths.Outer) &&
          ReadSampler(state, program, "innerDepthTex", GL_RG, 2, width, height, depths.Inner) &&
          ReadSampler(
            state, program, "opaqueDepthTex", GL_DEPTH_COMPONENT, 1, width, height, depths.Opaque);
      case PeelingStage::AlphaBlend:
        return ReadSampler(state, program, "depthRangeTex", GL_RG, 2, width, height, depths.Range);
      default:
        return false;
    }
  }

  /// Draws the stage with the pass's shader code: its castRay() calls get, in call order,
  /// `first` and `second` (premultiplied RGBA per ray, the viewport magnified to them);
  /// the pass's blending and draw buffers as it set them.
  void DrawPeelingStage(vtkRenderer* ren, vtkOpenGLRenderPass* pass,
    vtkAbstractVolumeMapper* mapper, vtkVolume* vol, PeelingStage stage,
    const vo::Image& first, const vo::Image& second)
  {
    auto* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
    vtkOpenGLQuadHelper* quad =
      renWin ? this->PeelingQuad(renWin, pass, mapper, vol, stage) : nullptr;
    if (!quad)
    {
      return;
    }
    this->Ready(this->Radiance, renWin);
    this->Ready(this->SecondCast, renWin);
    this->Radiance->Create2DFromRaw(
      first.Width, first.Height, 4, VTK_FLOAT, const_cast<float*>(first.Radiance.data()));
    this->SecondCast->Create2DFromRaw(
      second.Width, second.Height, 4, VTK_FLOAT, const_cast<float*>(second.Radiance.data()));
    vtkShaderProgram* program = quad->Program;
    pass->SetShaderParameters(program, mapper, vol, quad->VAO);
    int width, height, x0, y0;
    ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
    const float inverseSize[2] = { 1.0f / width, 1.0f / height };
    program->SetUniform2f("in_inverseWindowSize", inverseSize);
    vtkOpenGLState* state = renWin->GetState();
    // The pass culls back faces for the GPU mapper's box; the quad has no back to cull.
    vtkOpenGLState::ScopedglEnableDisable cull(state, GL_CULL_FACE);
    state->vtkglDisable(GL_CULL_FACE);
    vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
    vtkOpenGLState::ScopedglDepthMask depthMask(state);
    state->vtkglDisable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_FALSE);
    this->Radiance->Activate();
    this->SecondCast->Activate();
    program->SetUniformi("firstCast", this->Radiance->GetTextureUnit());
    program->SetUniformi("secondCast", this->SecondCast->GetTextureUnit());
    quad->Render();
    this->SecondCast->Deactivate();
    this->Radiance->Deactivate();
  }

  void Release(vtkWindow* window)
  {
    this->Quad.reset();
    this->PeelingQuads.clear();
    for (vtkTextureObject* t :
      { this->Radiance.Get(), this->Background.Get(), this->SecondCast.Get() })
    {
      if (t)
      {
        t->ReleaseGraphicsResources(window);
      }
    }
  }

private:
  /// The full-viewport quad whose fragment shader holds the GPU mapper's tags that the
  /// pass fills for a volume stage (//VTK::DepthPeeling::Dec, //VTK::CallWorker::Impl)
  /// and the functions its code calls: castRay() returns the CPU's result for the segment
  /// of that call (first or second), transparent for an empty segment as the GPU
  /// mapper's. One program per stage's code; null (and stage None) outside a volume stage.
  vtkOpenGLQuadHelper* PeelingQuad(vtkOpenGLRenderWindow* renWin, vtkOpenGLRenderPass* pass,
    vtkAbstractVolumeMapper* mapper, vtkVolume* vol, PeelingStage& stage)
  {
    std::string fs = vtkOpenGLRenderUtilities::GetFullScreenQuadFragmentShaderTemplate();
    vtkShaderProgram::Substitute(fs, "//VTK::FSQ::Decl",
      "//VTK::DepthPeeling::Dec\n"
      "uniform vec2 in_inverseWindowSize;\n"
      "uniform sampler2D firstCast;\n"
      "uniform sampler2D secondCast;\n"
      // Above any alpha: the back segment is always composited (the CPU cast it anyway).
      "const float g_opacityThreshold = 2.0;\n"
      "int castCount = 0;\n"
      "void initializeRayCast() {}\n"
      "vec4 castRay(float zStart, float zEnd)\n"
      "{\n"
      "  vec4 segmentColor = castCount == 0 ? texture2D(firstCast, texCoord)\n"
      "                                    : texture2D(secondCast, texCoord);\n"
      "  ++castCount;\n"
      "  return zStart < zEnd ? segmentColor : vec4(0.0);\n"
      "}\n");
    vtkShaderProgram::Substitute(fs, "//VTK::FSQ::Impl", "//VTK::CallWorker::Impl");
    std::string vs = vtkOpenGLRenderUtilities::GetFullScreenQuadVertexShader();
    std::string gs;
    if (!pass->PreReplaceShaderValues(vs, gs, fs, mapper, vol) ||
      !pass->PostReplaceShaderValues(vs, gs, fs, mapper, vol))
    {
      stage = PeelingStage::None;
      return nullptr;
    }
    auto declares = [&fs](const char* sampler) { return fs.find(sampler) != std::string::npos; };
    stage = declares("depthRangeTex")   ? PeelingStage::AlphaBlend
      : declares("lastFrontColorTex") ? PeelingStage::Peel
      : declares("outerDepthTex")     ? PeelingStage::OutsideTranslucent
                                      : PeelingStage::None;
    if (stage == PeelingStage::None)
    {
      return nullptr;
    }
    std::unique_ptr<vtkOpenGLQuadHelper>& quad = this->PeelingQuads[fs];
    if (!quad)
    {
      quad.reset(new vtkOpenGLQuadHelper(renWin, vs.c_str(), fs.c_str(), gs.c_str()));
    }
    else
    {
      renWin->GetShaderCache()->ReadyShaderProgram(quad->Program);
    }
    return quad->Program && quad->Program->GetCompiled() ? quad.get() : nullptr;
  }

  /// Reads back the viewport-sized texture the pass bound to sampler `name` of `program`
  /// (`components` floats a texel in `format`); false if there is none of that size.
  static bool ReadSampler(vtkOpenGLState* state, vtkShaderProgram* program, const char* name,
    GLenum format, int components, int width, int height, std::vector<float>& out)
  {
    const auto handle = static_cast<GLuint>(program->GetHandle());
    const GLint location = glGetUniformLocation(handle, name);
    GLint unit = -1;
    if (location >= 0)
    {
      glGetUniformiv(handle, location, &unit);
    }
    if (unit < 0)
    {
      return false;
    }
    vtkOpenGLState::ScopedglActiveTexture activeTexture(state);
    state->vtkglActiveTexture(GL_TEXTURE0 + unit);
    GLint texture = 0, texelsX = 0, texelsY = 0;
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &texture);
    glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_WIDTH, &texelsX);
    glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_HEIGHT, &texelsY);
    if (texture == 0 || texelsX != width || texelsY != height)
    {
      return false;
    }
    out.resize(static_cast<std::size_t>(components) * width * height);
    glGetTexImage(GL_TEXTURE_2D, 0, format, GL_FLOAT, out.data());
    return true;
  }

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
  vtkSmartPointer<vtkTextureObject> SecondCast;
  std::unique_ptr<vtkOpenGLQuadHelper> Quad;
  std::map<std::string, std::unique_ptr<vtkOpenGLQuadHelper>> PeelingQuads; // by shader code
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

/// The pixel (of `size` along an axis) under the centre of ray `i` of `rays` along it.
int PixelUnderRay(int i, int rays, int size)
{
  return std::min(size - 1, static_cast<int>((i + 0.5) * size / rays));
}

/// The depth-peeling pass found in the volume's keys (where the pass puts itself for the
/// mappers that take part, vtkOpenGLRenderPass::RenderPasses()), or null.
vtkOpenGLRenderPass* DepthPeelingPassOf(vtkVolume* vol)
{
  vtkInformation* info = vol->GetPropertyKeys();
  if (!info || !info->Has(vtkOpenGLRenderPass::RenderPasses()))
  {
    return nullptr;
  }
  for (int i = 0, n = info->Length(vtkOpenGLRenderPass::RenderPasses()); i < n; ++i)
  {
    vtkObjectBase* pass = info->Get(vtkOpenGLRenderPass::RenderPasses(), i);
    if (pass && pass->IsA("vtkDualDepthPeelingPass"))
    {
      return static_cast<vtkOpenGLRenderPass*>(pass);
    }
  }
  return nullptr;
}

/// The depth segments [start, end] of the castRay() calls that the pass's code for the
/// stage makes at texel p, in call order (an empty segment included: its call returns
/// transparent), computed from the same depths as that code does; returns their number.
int StageSegments(const vtkOpticalModelPeelingDepths& d, std::size_t p, float segment[2][2])
{
  using Stage = PeelingStage;
  int n = 0;
  auto add = [&](float start, float end) {
    segment[n][0] = start;
    segment[n][1] = end;
    ++n;
  };
  if (d.Current == Stage::OutsideTranslucent)
  {
    // inner: (-nearest, farthest) translucent depth, x = -1 where there is none; outer.y:
    // opaque depth, < 0 where there is none. Front of all translucent geometry, and
    // behind it down to the opaque geometry; the whole ray where there is none.
    const float innerNear = d.Inner[2 * p], innerFar = d.Inner[2 * p + 1];
    const float opaque = d.Outer[2 * p + 1];
    const bool hasOpaque = opaque >= 0.0f, hasTranslucent = innerNear != -1.0f;
    float front[2] = { 1.0f, -1.0f }, back[2] = { 1.0f, -1.0f };
    if (!hasTranslucent)
    {
      back[0] = 0.0f;
      back[1] = hasOpaque ? innerFar : 1.0f;
    }
    else
    {
      front[0] = 0.0f;
      front[1] = -innerNear;
      back[0] = innerFar;
      back[1] = hasOpaque ? opaque : 1.0f;
    }
    for (const float* range : { front, back })
    {
      if (range[0] < range[1])
      {
        add(range[0], range[1]);
      }
    }
  }
  else if (d.Current == Stage::Peel)
  {
    // From the last peels (outer) to the new ones (inner), in front and at the back;
    // outer.x = -1: peeled through already. Clamped to the opaque depth.
    const float outerNear = d.Outer[2 * p], outerFar = d.Outer[2 * p + 1];
    const float innerNear = d.Inner[2 * p], innerFar = d.Inner[2 * p + 1];
    if (outerNear == -1.0f)
    {
      return 0;
    }
    const float frontStart = -outerNear, backStart = innerFar, backEnd = outerFar;
    float frontEnd = -innerNear;
    const bool onlyBack = frontStart == backStart && frontEnd == backEnd;
    const bool noInner = innerNear == -1.0f;
    if (noInner)
    {
      frontEnd = outerFar; // the last peel: the front segment runs to the outer far depth
    }
    const bool endBehindOpaque = frontEnd >= d.Opaque[p];
    if (endBehindOpaque)
    {
      frontEnd = d.Opaque[p];
    }
    if (!onlyBack)
    {
      add(frontStart, frontEnd);
    }
    if (!endBehindOpaque && !noInner)
    {
      add(backStart, backEnd);
    }
  }
  else if (d.Current == Stage::AlphaBlend && d.Range[2 * p] != -1.0f)
  {
    add(-d.Range[2 * p], d.Range[2 * p + 1]);
  }
  return n;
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
  // Under the depth-peeling pass, each call is one of its stages (docs/paraview.md).
  vtkOpenGLRenderPass* peelingPass =
    this->TakePartInDepthPeeling ? DepthPeelingPassOf(vol) : nullptr;
  vtkOpticalModelPeelingDepths peeling;
  if (peelingPass && !this->Display->BeginPeelingStage(ren, peelingPass, this, vol, peeling))
  {
    if (peeling.Current != PeelingStage::None)
    {
      vtkErrorMacro(<< "The depth-peeling pass's depth textures could not be read back: the "
                       "volume is not drawn in this stage.");
      return;
    }
    peelingPass = nullptr; // the pass is in no volume stage: drawn as usual
  }
  // The stages of a peeled frame share the first one's rays.
  const bool laterStage =
    peelingPass && peeling.Current != PeelingStage::OutsideTranslucent;
  // An interactive frame casts one ray per f x f pixels, drawn as a block.
  const double imageStep = laterStage ? this->PeelingImageStep
    : lod ? this->NextImageSampleDistance(budget, this->LastFrameSeconds, params.SampleDistanceScale)
          : 1.0;
  const int raysX = std::max(1, static_cast<int>(std::ceil(width / imageStep)));
  const int raysY = std::max(1, static_cast<int>(std::ceil(height / imageStep)));
  vo::PixelRays rays;
  if (!this->Core->RaysFromCamera(camera, ren->GetTiledAspectRatio(), raysX, raysY, false, rays))
  {
    return;
  }
  this->LastImageSampleDistance = imageStep;
  vtkRenderWindow* renWin = ren->GetRenderWindow();
  vo::RenderControl control;
  control.Abort = [renWin]() { return renWin->CheckAbortStatus() != 0; };
  control.Progress = [this](double fraction) {
    this->InvokeEvent(vtkCommand::VolumeMapperRenderProgressEvent, &fraction);
  };
  this->SceneOptions->Update(this, input, vol->GetProperty());
  this->Core->SetSceneOptions(this->SceneOptions.get());
  if (peelingPass)
  {
    if (!laterStage)
    {
      this->PeelingImageStep = imageStep;
      this->LastNumberOfPeelingStages = 0;
      this->LastFrameSeconds = 0; // the stages' times add up to the frame's
    }
    this->RenderPeelingStage(ren, vol, peelingPass, peeling, rays, control);
    this->LastFrameSeconds += vtkTimerLog::GetUniversalTime() - startSeconds;
    this->LastFrameImageSampleDistance = imageStep;
    this->LastFrameSampleScale = params.SampleDistanceScale;
    this->LastFrameInteractive = lod;
    return;
  }
  this->LastNumberOfPeelingStages = 0;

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
        const int py = PixelUnderRay(y, raysY, height);
        for (int x = 0; x < raysX; ++x)
        {
          const int px = PixelUnderRay(x, raysX, width);
          coarse[static_cast<std::size_t>(y) * raysX + x] =
            this->Depth[static_cast<std::size_t>(py) * width + px];
        }
      }
      this->Depth.swap(coarse);
    }
    depth = this->Depth.data();
  }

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

void vtkOpticalModelVolumeMapper::RenderPeelingStage(vtkRenderer* ren, vtkVolume* vol,
  vtkOpenGLRenderPass* pass, const vtkOpticalModelPeelingDepths& depths, const vo::PixelRays& rays,
  const vo::RenderControl& control)
{
  // Each ray's segments of this stage, as window depths: [Start, End], in the order the
  // pass's code asks for them; a missing one is empty (start 1, end 0).
  const int raysX = rays.Width(), raysY = rays.Height();
  const std::size_t n = static_cast<std::size_t>(raysX) * raysY;
  std::vector<float> start[2], end[2];
  for (int i = 0; i < 2; ++i)
  {
    start[i].assign(n, 1.0f);
    end[i].assign(n, 0.0f);
  }
  bool anyFirst = false, anySecond = false;
  for (int y = 0; y < raysY; ++y)
  {
    const int py = PixelUnderRay(y, raysY, depths.Height);
    for (int x = 0; x < raysX; ++x)
    {
      const std::size_t ray = static_cast<std::size_t>(y) * raysX + x;
      const std::size_t texel =
        static_cast<std::size_t>(py) * depths.Width + PixelUnderRay(x, raysX, depths.Width);
      float segment[2][2];
      const int count = StageSegments(depths, texel, segment);
      for (int i = 0; i < count; ++i)
      {
        start[i][ray] = segment[i][0];
        end[i][ray] = segment[i][1];
      }
      // Empty segments cost nothing to cast (transparent); only non-empty ones count.
      anyFirst = anyFirst || (count > 0 && segment[0][0] < segment[0][1]);
      anySecond = anySecond || (count == 2 && segment[1][0] < segment[1][1]);
    }
  }
  ++this->LastNumberOfPeelingStages;
  if (!anyFirst && !anySecond)
  {
    // The volume adds nothing in this stage: drawn nowhere, as where the GPU mapper's
    // box covers no pixel.
    this->LastNumberOfSamples = 0;
    return;
  }
  // Scattering: every stage is a render of its own (no accumulation across frames).
  const vo::RenderStats first =
    this->Core->Render(rays, { end[0].data(), start[0].data() }, *this->Frame, control);

  this->LastNumberOfSamples = first.Segments;
  if (!this->SecondCast)
  {
    this->SecondCast.reset(new vo::Image);
  }
  vo::RenderStats second;
  if (anySecond && !first.Aborted)
  {
    second =
      this->Core->Render(rays, { end[1].data(), start[1].data() }, *this->SecondCast, control);
    this->LastNumberOfSamples += second.Segments;
  }
  else
  {
    this->SecondCast->Resize(raysX, raysY);
    this->SecondCast->Clear();
  }
  this->Core->GetLastPlan(this->LastPlan);
  this->AccumulatedSamples = 0;
  if (first.Aborted || second.Aborted)
  {
    return; // the window discards this frame
  }
  if (this->SortLastCompositing)
  {
    KeepLightForSortLastCompositing(*this->Frame);
    KeepLightForSortLastCompositing(*this->SecondCast);
  }
  this->Display->DrawPeelingStage(
    ren, pass, this, vol, depths.Current, *this->Frame, *this->SecondCast);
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
  os << indent << "TakePartInDepthPeeling: " << (this->TakePartInDepthPeeling ? "On" : "Off")
     << " (stages last frame: " << this->LastNumberOfPeelingStages << ")\n";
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
