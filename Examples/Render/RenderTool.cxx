// volumeoptics-render's Run(): options -> volume -> transfer function -> camera -> the
// mapper's PNG and the ray caster's float image, with a progress bar and exit codes.
#include "RenderTool.h"

#include "CTHeadScene.h"

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkCommand.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkOutputWindow.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLImageDataWriter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <unistd.h>

namespace vorender
{
namespace
{

/// VTK's messages go to the program's error stream, one line each, prefixed.
class StreamOutputWindow : public vtkOutputWindow
{
public:
  static StreamOutputWindow* New();
  vtkTypeMacro(StreamOutputWindow, vtkOutputWindow);
  void DisplayText(const char* text) override
  {
    if (this->Stream && text)
    {
      *this->Stream << "volumeoptics-render: VTK: " << text;
      const std::size_t n = std::char_traits<char>::length(text);
      if (n == 0 || text[n - 1] != '\n')
      {
        *this->Stream << "\n";
      }
    }
  }
  // The base class also logs these through vtkLogger (to stderr, in colour): one copy.
  void DisplayErrorText(const char* text) override { this->DisplayText(text); }
  void DisplayWarningText(const char* text) override { this->DisplayText(text); }
  void DisplayGenericWarningText(const char* text) override { this->DisplayText(text); }
  void DisplayDebugText(const char* text) override { this->DisplayText(text); }
  std::ostream* Stream = nullptr;
};
vtkStandardNewMacro(StreamOutputWindow);

/// Installs a StreamOutputWindow for the life of Run() and puts the previous one back.
class OutputWindowScope
{
public:
  explicit OutputWindowScope(std::ostream& err)
    : Previous(vtkOutputWindow::GetInstance())
  {
    this->Window->Stream = &err;
    vtkOutputWindow::SetInstance(this->Window);
  }
  ~OutputWindowScope() { vtkOutputWindow::SetInstance(this->Previous); }

private:
  vtkSmartPointer<vtkOutputWindow> Previous;
  vtkNew<StreamOutputWindow> Window;
};

/// A one-line bar on the error stream, shown once a render has taken half a second (or
/// at once with --progress), from the fraction the mapper or the ray caster reports.
class ProgressBar
{
public:
  ProgressBar(std::ostream& err, int mode)
    : Err(err)
  {
    this->Enabled = mode == 1 || (mode == -1 && ::isatty(STDERR_FILENO));
    this->ShowAtOnce = mode == 1;
    this->Callback->SetClientData(this);
    this->Callback->SetCallback(&ProgressBar::OnProgress);
  }
  void Watch(vtkObject* o, unsigned long event, const std::string& label)
  {
    o->AddObserver(event, this->Callback);
    this->Label = label;
    this->Start = std::chrono::steady_clock::now();
    this->Drawn = false;
  }
  void Finish()
  {
    if (this->Drawn)
    {
      this->Draw(1.0);
      this->Err << "\n";
      this->Drawn = false;
    }
  }

private:
  static void OnProgress(vtkObject*, unsigned long, void* self, void* data)
  {
    auto* bar = static_cast<ProgressBar*>(self);
    if (!bar->Enabled || !data)
    {
      return;
    }
    const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - bar->Start).count();
    if (bar->ShowAtOnce || bar->Drawn || seconds > 0.5)
    {
      bar->Draw(*static_cast<double*>(data));
    }
  }
  void Draw(double fraction)
  {
    fraction = std::isfinite(fraction) ? std::min(1.0, std::max(0.0, fraction)) : 0.0;
    const int width = 40, filled = static_cast<int>(fraction * width);
    this->Err << "\r" << this->Label << " [" << std::string(filled, '#')
              << std::string(width - filled, ' ') << "] " << static_cast<int>(100 * fraction)
              << "%" << std::flush;
    this->Drawn = true;
  }
  std::ostream& Err;
  bool Enabled = false, ShowAtOnce = false, Drawn = false;
  std::string Label;
  std::chrono::steady_clock::time_point Start;
  vtkNew<vtkCallbackCommand> Callback;
};

/// Records whether an object raised an error (the message went to the output window).
class ErrorFlag
{
public:
  ErrorFlag()
  {
    this->Callback->SetClientData(this);
    this->Callback->SetCallback(&ErrorFlag::Record);
  }
  void Watch(vtkObject* o) { o->AddObserver(vtkCommand::ErrorEvent, this->Callback); }
  std::string Message;

private:
  static void Record(vtkObject*, unsigned long, void* self, void* data)
  {
    auto* f = static_cast<ErrorFlag*>(self);
    std::string m = data ? static_cast<const char*>(data) : "unknown error";
    const std::size_t colon = m.find("): ");
    m = colon == std::string::npos ? m : m.substr(colon + 3);
    m = m.substr(0, m.find('\n')); // the executive appends the whole request
    f->Message += (f->Message.empty() ? "" : "; ") + m;
  }
  vtkNew<vtkCallbackCommand> Callback;
};

bool EndsWithNoCase(std::string s, std::string tail)
{
  if (s.size() < tail.size())
  {
    return false;
  }
  s = s.substr(s.size() - tail.size());
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s == tail;
}

void ApplyCameraFile(vtkCamera* camera, const CameraFile& c)
{
  camera->SetPosition(c.Position.data());
  camera->SetFocalPoint(c.FocalPoint.data());
  camera->SetViewUp(c.ViewUp.data());
  camera->OrthogonalizeViewUp();
  camera->SetViewAngle(c.ViewAngle);
  camera->SetParallelScale(c.ParallelScale);
  camera->SetParallelProjection(c.ParallelProjection);
}

int VectorModeOf(int component)
{
  return component == -1 ? vtkOpticalModelVolumeMapper::MAGNITUDE : vtkOpticalModelVolumeMapper::COMPONENT;
}

int RunChecked(const Options& o, std::ostream& out, std::ostream& err)
{
  if (!o.Out.empty() && !EndsWithNoCase(o.Out, ".png"))
  {
    throw ToolError(ExitUsage, "bad value '" + o.Out + "' for --out: a file name ending in .png");
  }
  if (!o.FloatOut.empty() && !EndsWithNoCase(o.FloatOut, ".vti"))
  {
    throw ToolError(ExitUsage, "bad value '" + o.FloatOut + "' for --float-out: a file name ending in .vti");
  }
  // Every input is read and checked before anything renders.
  vtkSmartPointer<vtkImageData> volume = ReadVolume(o.Input, o.HaveRaw ? &o.Raw : nullptr);
  int component = o.Component;
  double range[2];
  vtkSmartPointer<vtkImageData> scalars = SelectScalars(volume, o.Array, component, range);
  const int components =
    scalars->GetPointData()->GetScalars() ? scalars->GetPointData()->GetScalars()->GetNumberOfComponents()
                                          : scalars->GetCellData()->GetScalars()->GetNumberOfComponents();

  TransferFunction tf;
  if (!o.TfFile.empty())
  {
    std::string note;
    tf = ReadTransferFunctionFile(o.TfFile, &note);
    if (!note.empty())
    {
      err << "volumeoptics-render: " << note << "\n";
    }
    if (o.RescaleTf)
    {
      // The file's scalar span [lo, hi] -> [0, 1], then over the data range in MakeProperty.
      const double lo = std::min(tf.Color.front().X, tf.Opacity.front().X);
      const double hi = std::max(tf.Color.back().X, tf.Opacity.back().X);
      const double w = hi > lo ? hi - lo : 1.0;
      for (auto& n : tf.Color)
      {
        n.X = (n.X - lo) / w;
      }
      for (auto& n : tf.Opacity)
      {
        n.X = (n.X - lo) / w;
      }
      tf.Normalized = true;
    }
  }
  else
  {
    tf = Preset(o.PresetName.empty() ? "grey" : o.PresetName);
  }
  double spacing[3];
  volume->GetSpacing(spacing);
  const double meanSpacing = std::cbrt(std::fabs(spacing[0] * spacing[1] * spacing[2]));
  const double unitDistance = o.UnitDistance > 0 ? o.UnitDistance
    : tf.UnitDistance > 0                       ? tf.UnitDistance
                                                : meanSpacing;
  vtkSmartPointer<vtkVolumeProperty> property = MakeProperty(tf, range, unitDistance);
  if (!o.SaveTf.empty())
  {
    TransferFunction used = tf;
    if (used.Normalized)
    {
      const double w = range[1] > range[0] ? range[1] - range[0] : 1.0;
      for (auto& n : used.Color)
      {
        n.X = range[0] + n.X * w;
      }
      for (auto& n : used.Opacity)
      {
        n.X = range[0] + n.X * w;
      }
      used.Normalized = false;
    }
    const std::string text =
      EndsWithNoCase(o.SaveTf, ".json") ? WriteTransferFunctionJson(used) : WriteNodeList(used);
    std::ofstream file(o.SaveTf, std::ios::binary);
    if (!(file << text) || !file.flush())
    {
      throw ToolError(ExitOutput, "cannot write --save-tf file '" + o.SaveTf + "'");
    }
  }

  vtkNew<vtkCamera> camera;
  if (!o.CameraPath.empty())
  {
    ApplyCameraFile(camera, ReadCameraFile(o.CameraPath));
  }
  else
  {
    SetDefaultCamera(camera, scalars, o.Azimuth, o.Elevation, o.Zoom);
  }

  ProgressBar progress(err, o.Progress);
  if (!o.FloatOut.empty())
  {
    vtkNew<vtkOpticalModelRayCaster> caster;
    ErrorFlag failed;
    failed.Watch(caster);
    caster->SetInputData(scalars);
    caster->SetVolumeProperty(property);
    caster->SetCamera(camera);
    caster->SetOutputSize(o.Width, o.Height);
    caster->SetOpticalModel(o.Model);
    caster->SetSampleDistance(o.SampleDistance);
    caster->SetTargetError(o.TargetError);
    caster->SetNumberOfThreads(o.Threads);
    // The float image may be composited over any background later: the caster's default
    // BackgroundRadianceBound (1) keeps early termination within its error for all of them.
    if (components > 1)
    {
      caster->SetVectorMode(VectorModeOf(component));
      caster->SetVectorComponent(std::max(0, component));
    }
    progress.Watch(caster, vtkCommand::ProgressEvent, "float image");
    caster->Update();
    progress.Finish();
    if (!failed.Message.empty())
    {
      throw ToolError(ExitRender, "the ray caster failed: " + failed.Message);
    }
    vtkNew<vtkXMLImageDataWriter> writer;
    ErrorFlag writeFailed;
    writeFailed.Watch(writer);
    writer->SetInputData(caster->GetOutput());
    writer->SetFileName(o.FloatOut.c_str());
    if (!writer->Write() || !writeFailed.Message.empty())
    {
      throw ToolError(ExitOutput, "cannot write --float-out file '" + o.FloatOut + "'" +
          (writeFailed.Message.empty() ? "" : ": " + writeFailed.Message));
    }
    out << "wrote " << o.FloatOut << " (" << o.Width << "x" << o.Height << ", float)\n";
  }

  if (!o.Out.empty())
  {
    const char* display = std::getenv("DISPLAY");
    if (!display || !*display)
    {
      throw ToolError(ExitRender,
        "--out needs an X display for the render window (run under xvfb-run); --float-out needs none");
    }
    vtkNew<vtkOpticalModelVolumeMapper> mapper;
    ErrorFlag failed;
    failed.Watch(mapper);
    mapper->SetInputData(scalars);
    mapper->SetOpticalModel(o.Model);
    mapper->SetSampleDistance(o.SampleDistance);
    mapper->SetTargetError(o.TargetError);
    mapper->SetNumberOfThreads(o.Threads);
    mapper->AutoAdjustSampleDistancesOff(); // one still image: never the coarse interactive step
    if (components > 1)
    {
      mapper->SetVectorMode(VectorModeOf(component));
      mapper->SetVectorComponent(std::max(0, component));
    }
    vtkNew<vtkVolume> prop;
    prop->SetMapper(mapper);
    prop->SetProperty(property);
    vtkNew<vtkRenderer> renderer;
    renderer->SetBackground(o.Background.data());
    renderer->AddVolume(prop);
    renderer->SetActiveCamera(camera);
    renderer->ResetCameraClippingRange();
    vtkNew<vtkRenderWindow> window;
    failed.Watch(window);
    window->SetMultiSamples(0);
    window->SetOffScreenRendering(1);
    window->SetSize(o.Width, o.Height);
    window->AddRenderer(renderer);
    progress.Watch(mapper, vtkCommand::VolumeMapperRenderProgressEvent, "image");
    window->Render();
    progress.Finish();
    if (!failed.Message.empty())
    {
      throw ToolError(ExitRender, "the render failed: " + failed.Message);
    }
    mapper->RemoveAllObservers(); // ReadWindow renders again: no second bar
    failed.Watch(mapper);
    const voex::Rgb8Image image = voex::ReadWindow(window);
    if (image.Width != o.Width || image.Height != o.Height || !failed.Message.empty())
    {
      throw ToolError(ExitRender, "the render window gave a " + std::to_string(image.Width) + "x" +
          std::to_string(image.Height) + " image for --size " + std::to_string(o.Width) + "x" +
          std::to_string(o.Height) + (failed.Message.empty() ? "" : ": " + failed.Message));
    }
    if (!voex::WritePNG(image, o.Out))
    {
      throw ToolError(ExitOutput, "cannot write --out file '" + o.Out + "'");
    }
    out << "wrote " << o.Out << " (" << o.Width << "x" << o.Height << ")\n";
  }
  return ExitOk;
}

} // namespace

int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
  OutputWindowScope messages(err);
  try
  {
    const Options o = ParseOptions(args);
    if (o.Help)
    {
      out << HelpText();
      return ExitOk;
    }
    if (o.Version)
    {
      out << VersionText();
      return ExitOk;
    }
    return RunChecked(o, out, err);
  }
  catch (const ToolError& e)
  {
    err << "volumeoptics-render: error: " << e.what() << "\n";
    if (e.Code == ExitUsage)
    {
      err << "volumeoptics-render: see --help for the options and their ranges\n";
    }
    return e.Code;
  }
  catch (const std::bad_alloc&)
  {
    err << "volumeoptics-render: error: out of memory reading or rendering the volume\n";
    return ExitInput;
  }
}

} // namespace vorender
