// volumeoptics-render: renders any volume VTK reads with vtkOpticalModelVolumeMapper (PNG)
// and vtkOpticalModelRayCaster (float image). The pieces are a library so that the tests
// call them directly: option parsing, the transfer-function and camera files, the
// readers, and Run(), the whole program with its exit code. docs/render-tool.md.
#pragma once

#include "vtkSmartPointer.h"

#include <array>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

class vtkCamera;
class vtkImageData;
class vtkVolumeProperty;

namespace vorender
{

/// The program's exit codes (documented in --help).
enum ExitCode
{
  ExitOk = 0,
  ExitUsage = 1,  ///< unknown option, missing or out-of-range value
  ExitInput = 2,  ///< volume, transfer-function or camera file missing, unreadable or invalid
  ExitRender = 3, ///< the render failed (no window, the renderer reported an error)
  ExitOutput = 4  ///< an output file could not be written
};

/// Thrown by every parser and reader; Run() prints the message and returns the code.
class ToolError : public std::runtime_error
{
public:
  ToolError(ExitCode code, const std::string& message)
    : std::runtime_error(message)
    , Code(code)
  {
  }
  ExitCode Code;
};

/// A transfer function as the files store it. Scalars in the data's units; colour and
/// opacity in [0, 1]; opacity per ScalarOpacityUnitDistance (see the mapper).
struct TransferFunction
{
  struct ColorNode
  {
    double X, R, G, B;
    double Midpoint = 0.5, Sharpness = 0.0;
  };
  struct OpacityNode
  {
    double X, Opacity;
    double Midpoint = 0.5, Sharpness = 0.0;
  };
  std::string Name;
  std::string ColorSpace = "RGB"; ///< RGB, HSV, Lab or Diverging (vtkColorTransferFunction)
  std::vector<ColorNode> Color;     ///< sorted by X, at least one
  std::vector<OpacityNode> Opacity; ///< sorted by X, at least one
  /// Presets are defined on [0, 1] and stretched over the data's scalar range.
  bool Normalized = false;
  /// The preset's own ScalarOpacityUnitDistance in world units, 0: the program's default.
  double UnitDistance = 0.0;
};

/// ParaView's colour-map JSON: an object, or an array of them (the first is used), with
/// "RGBPoints" (x, r, g, b, ...) and optional "Points" (x, opacity, midpoint, sharpness,
/// ...), "ColorSpace" and "Name". Without "Points" the opacity ramps from 0 to 1 over the
/// colour range (ParaView's default) and `note` says so. `source` names the input in
/// messages. Throws ToolError(ExitInput) naming the entry at fault.
TransferFunction ParseTransferFunctionJson(
  const std::string& text, const std::string& source, std::string* note = nullptr);
/// The node list: one node per line, "scalar opacity r g b"; '#' starts a comment.
TransferFunction ParseNodeList(const std::string& text, const std::string& source);
/// Reads FILE: *.json as ParaView's JSON, anything else as a node list.
TransferFunction ReadTransferFunctionFile(const std::string& path, std::string* note = nullptr);
/// Writes the two formats (every value with 17 significant digits, so they read back
/// exactly). The node list holds only colour and opacity nodes at the same scalars,
/// linear (midpoint 0.5, sharpness 0) in RGB; it throws ToolError(ExitOutput) otherwise.
std::string WriteTransferFunctionJson(const TransferFunction& tf);
std::string WriteNodeList(const TransferFunction& tf);

/// The built-in presets (name, one-line description), and one by name.
std::vector<std::pair<std::string, std::string>> PresetNames();
TransferFunction Preset(const std::string& name); ///< ToolError(ExitUsage) if unknown

/// Volume property for a transfer function; normalized ones are mapped onto `range`.
vtkSmartPointer<vtkVolumeProperty> MakeProperty(
  const TransferFunction& tf, const double range[2], double unitDistance);

/// A camera as a ParaView .pvcc file stores it.
struct CameraFile
{
  std::array<double, 3> Position{}, FocalPoint{}, ViewUp{};
  double ViewAngle = 30.0;      ///< degrees
  double ParallelScale = 1.0;   ///< world units
  bool ParallelProjection = false;
};
CameraFile ParseCameraFile(const std::string& xmlText, const std::string& source);
CameraFile ReadCameraFile(const std::string& path);

/// --raw DX,DY,DZ,TYPE,SX,SY,SZ[,HEADER][,be|le]
struct RawLayout
{
  std::array<int, 3> Dimensions{};
  int ScalarType = 0;                 ///< VTK_UNSIGNED_CHAR, ...
  int BytesPerValue = 0;
  std::array<double, 3> Spacing{};    ///< world units per voxel
  long long HeaderBytes = 0;
  bool BigEndian = false;
};
RawLayout ParseRawLayout(const std::string& value); ///< ToolError(ExitUsage)

/// The optical models by their option names (the one table).
struct ModelName
{
  const char* Name;
  int Model; ///< vtkOpticalModelVolumeMapper::OpticalModels
};
const std::vector<ModelName>& ModelNames();

/// Everything the command line sets.
struct Options
{
  std::string Input;
  bool HaveRaw = false;
  RawLayout Raw;
  int Model = 2;
  std::string Array;   ///< empty: the active scalars
  int Component = -2;  ///< -2: not given, -1: magnitude, >= 0: that component
  std::string PresetName;
  std::string TfFile;
  bool RescaleTf = false;
  std::string SaveTf;
  double Azimuth = 0.0, Elevation = 0.0, Zoom = 1.0; ///< degrees, degrees, factor
  std::string CameraPath;
  int Width = 512, Height = 512;
  std::string Out, FloatOut;
  double SampleDistance = -1.0; ///< world units; <= 0: automatic
  double TargetError = 1.0e-3;  ///< --model auto: per channel of the displayed pixel
  double UnitDistance = 0.0;    ///< world units; 0: automatic
  std::array<double, 3> Background{ { 0.0, 0.0, 0.0 } };
  int Progress = -1; ///< -1: when stderr is a terminal, 0: never, 1: always
  int Threads = 0;
  bool Help = false, Version = false;
};
/// Parses argv[1..]; throws ToolError(ExitUsage) naming the option and the valid range.
Options ParseOptions(const std::vector<std::string>& args);
std::string HelpText();
std::string VersionText();

/// Throws ToolError(ExitInput) naming `what`, the path and the reason (missing, no
/// permission, a directory where a file is expected).
void CheckReadableFile(const std::string& path, const std::string& what, bool directoryAllowed);

/// Reads the volume (by extension, or raw with `raw`); throws ToolError(ExitInput).
vtkSmartPointer<vtkImageData> ReadVolume(const std::string& path, const RawLayout* raw);
/// Makes the chosen array the active point (or cell) scalars of a shallow copy and returns
/// it; `range` receives the scalar range of the chosen component (or magnitude).
/// Throws ToolError(ExitInput) listing the available arrays and components.
vtkSmartPointer<vtkImageData> SelectScalars(
  vtkImageData* volume, const std::string& array, int& component, double range[2]);

/// The default view: from +z towards -z with +y up (ParaView's), the bounding sphere of
/// the volume filling the view angle, then azimuth and elevation (degrees, about the
/// centre) and zoom (vtkCamera::Zoom).
void SetDefaultCamera(vtkCamera* camera, vtkImageData* volume, double azimuth, double elevation,
  double zoom);

/// The whole program: arguments after the program name, diagnostics to `err`, normal
/// output (help, version) to `out`. Returns an ExitCode.
int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

} // namespace vorender
