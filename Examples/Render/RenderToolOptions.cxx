// Command-line parsing of volumeoptics-render: every value is checked, and an error names
// the option, the value given and the valid range.
#include "RenderTool.h"

#include "vtkOpticalModelVolumeMapper.h"
#include "vtkType.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace vorender
{
namespace
{

/// Largest image side and largest raw dimension accepted: keeps the allocation of a
/// mistyped value (an extra digit) from exhausting memory before the file check.
constexpr int MaxImageSide = 16384;
constexpr int MaxRawDimension = 1 << 16;

[[noreturn]] void Bad(const std::string& option, const std::string& value, const std::string& valid)
{
  throw ToolError(ExitUsage, "bad value '" + value + "' for " + option + ": " + valid);
}

double ParseDouble(const std::string& option, const std::string& text, const std::string& valid)
{
  if (text.empty())
  {
    Bad(option, text, valid);
  }
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
  {
    Bad(option, text, valid);
  }
  return v;
}

long long ParseInteger(const std::string& option, const std::string& text, long long lo,
  long long hi, const std::string& valid)
{
  if (text.empty())
  {
    Bad(option, text, valid);
  }
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (end != text.c_str() + text.size() || errno == ERANGE || v < lo || v > hi)
  {
    Bad(option, text, valid);
  }
  return v;
}

std::vector<std::string> Split(const std::string& text, char separator)
{
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator))
  {
    parts.push_back(part);
  }
  if (!text.empty() && text.back() == separator)
  {
    parts.emplace_back();
  }
  return parts;
}

struct RawType
{
  const char* Name;
  int VtkType;
  int Bytes;
};
const RawType RawTypes[] = { { "int8", VTK_SIGNED_CHAR, 1 }, { "uint8", VTK_UNSIGNED_CHAR, 1 },
  { "int16", VTK_SHORT, 2 }, { "uint16", VTK_UNSIGNED_SHORT, 2 }, { "int32", VTK_INT, 4 },
  { "uint32", VTK_UNSIGNED_INT, 4 }, { "float32", VTK_FLOAT, 4 }, { "float64", VTK_DOUBLE, 8 } };

std::string RawTypeList()
{
  std::string s;
  for (const auto& t : RawTypes)
  {
    s += (s.empty() ? "" : ", ") + std::string(t.Name);
  }
  return s;
}

std::string ModelList()
{
  std::string s;
  for (const auto& m : ModelNames())
  {
    s += (s.empty() ? "" : ", ") + std::string(m.Name);
  }
  return s;
}

} // namespace

const std::vector<ModelName>& ModelNames()
{
  static const std::vector<ModelName> names = {
    { "emission", vtkOpticalModelVolumeMapper::EMISSION_ONLY },
    { "absorption", vtkOpticalModelVolumeMapper::ABSORPTION_ONLY },
    { "emission-absorption", vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION },
    { "single-scattering", vtkOpticalModelVolumeMapper::SINGLE_SCATTERING },
    { "single-scattering-shadows", vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS },
    { "multiple-scattering", vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING },
    { "auto", vtkOpticalModelVolumeMapper::AUTO },
  };
  return names;
}

RawLayout ParseRawLayout(const std::string& value)
{
  const std::string option = "--raw";
  const std::string form = "expected DX,DY,DZ,TYPE,SX,SY,SZ[,HEADER][,be|le] with DX..DZ in 1.." +
    std::to_string(MaxRawDimension) + ", TYPE one of " + RawTypeList() +
    ", spacing SX..SZ > 0 (world units per voxel), HEADER >= 0 bytes";
  std::vector<std::string> parts = Split(value, ',');
  if (parts.size() < 7 || parts.size() > 9)
  {
    Bad(option, value, form);
  }
  RawLayout raw;
  for (int i = 0; i < 3; ++i)
  {
    raw.Dimensions[i] = static_cast<int>(
      ParseInteger(option + " dimension " + std::to_string(i + 1), parts[i], 1, MaxRawDimension, form));
  }
  bool typeFound = false;
  for (const auto& t : RawTypes)
  {
    if (parts[3] == t.Name)
    {
      raw.ScalarType = t.VtkType;
      raw.BytesPerValue = t.Bytes;
      typeFound = true;
    }
  }
  if (!typeFound)
  {
    Bad(option + " type", parts[3], "one of " + RawTypeList());
  }
  for (int i = 0; i < 3; ++i)
  {
    raw.Spacing[i] = ParseDouble(option + " spacing " + std::to_string(i + 1), parts[4 + i], form);
    if (!(raw.Spacing[i] > 0))
    {
      Bad(option + " spacing " + std::to_string(i + 1), parts[4 + i], "a spacing > 0");
    }
  }
  for (std::size_t i = 7; i < parts.size(); ++i)
  {
    if (parts[i] == "be" || parts[i] == "le")
    {
      raw.BigEndian = parts[i] == "be";
    }
    else if (i == 7)
    {
      raw.HeaderBytes = ParseInteger(option + " header", parts[i], 0,
        std::numeric_limits<long long>::max() / 2, "a header size >= 0 bytes, then be or le");
    }
    else
    {
      Bad(option + " byte order", parts[i], "be or le");
    }
  }
  return raw;
}

Options ParseOptions(const std::vector<std::string>& args)
{
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i)
  {
    std::string name = args[i];
    std::string value;
    bool inlineValue = false;
    if (name.size() > 2 && name.compare(0, 2, "--") == 0)
    {
      const std::size_t eq = name.find('=');
      if (eq != std::string::npos)
      {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inlineValue = true;
      }
    }
    else if (!name.empty() && name[0] == '-' && name != "-")
    {
      if (name == "-h")
      {
        o.Help = true;
        continue;
      }
      throw ToolError(ExitUsage, "unknown option '" + name + "' (see --help)");
    }
    else
    {
      if (!o.Input.empty())
      {
        throw ToolError(ExitUsage,
          "more than one input volume: '" + o.Input + "' and '" + name + "' (give one)");
      }
      if (name.empty())
      {
        throw ToolError(ExitUsage, "empty input file name");
      }
      o.Input = name;
      continue;
    }
    auto flag = [&]() {
      if (inlineValue)
      {
        throw ToolError(ExitUsage, name + " takes no value (got '" + value + "')");
      }
    };
    auto next = [&]() -> std::string {
      if (inlineValue)
      {
        return value;
      }
      if (i + 1 >= args.size())
      {
        throw ToolError(ExitUsage, "missing value for " + name + " (see --help)");
      }
      return args[++i];
    };
    auto nonEmpty = [&](const std::string& v) {
      if (v.empty())
      {
        Bad(name, v, "a file name");
      }
      return v;
    };
    if (name == "--help")
    {
      flag();
      o.Help = true;
    }
    else if (name == "--version")
    {
      flag();
      o.Version = true;
    }
    else if (name == "--raw")
    {
      o.Raw = ParseRawLayout(next());
      o.HaveRaw = true;
    }
    else if (name == "--model")
    {
      const std::string v = next();
      bool found = false;
      for (const auto& m : ModelNames())
      {
        if (v == m.Name)
        {
          o.Model = m.Model;
          found = true;
        }
      }
      if (!found)
      {
        Bad(name, v, "one of " + ModelList());
      }
    }
    else if (name == "--array")
    {
      o.Array = next();
      if (o.Array.empty())
      {
        Bad(name, o.Array, "an array name");
      }
    }
    else if (name == "--component")
    {
      const std::string v = next();
      o.Component = v == "magnitude"
        ? -1
        : static_cast<int>(ParseInteger(name, v, 0, 1 << 20, "a component index >= 0 or magnitude"));
    }
    else if (name == "--preset")
    {
      o.PresetName = next();
      Preset(o.PresetName); // checks the name
    }
    else if (name == "--tf")
    {
      o.TfFile = nonEmpty(next());
    }
    else if (name == "--tf-rescale")
    {
      flag();
      o.RescaleTf = true;
    }
    else if (name == "--save-tf")
    {
      o.SaveTf = nonEmpty(next());
    }
    else if (name == "--azimuth" || name == "--elevation")
    {
      const std::string v = next();
      const double a = ParseDouble(name, v, "an angle in degrees, -360..360");
      if (a < -360 || a > 360)
      {
        Bad(name, v, "an angle in degrees, -360..360");
      }
      (name == "--azimuth" ? o.Azimuth : o.Elevation) = a;
    }
    else if (name == "--zoom")
    {
      const std::string v = next();
      o.Zoom = ParseDouble(name, v, "a factor in 0.01..100");
      if (o.Zoom < 0.01 || o.Zoom > 100)
      {
        Bad(name, v, "a factor in 0.01..100");
      }
    }
    else if (name == "--camera")
    {
      o.CameraPath = nonEmpty(next());
    }
    else if (name == "--size")
    {
      const std::string v = next();
      const std::string valid =
        "WxH with W and H integers in 1.." + std::to_string(MaxImageSide) + " (pixels)";
      const std::size_t x = v.find('x');
      if (x == std::string::npos)
      {
        Bad(name, v, valid);
      }
      try
      {
        o.Width = static_cast<int>(ParseInteger(name, v.substr(0, x), 1, MaxImageSide, valid));
        o.Height = static_cast<int>(ParseInteger(name, v.substr(x + 1), 1, MaxImageSide, valid));
      }
      catch (const ToolError&)
      {
        Bad(name, v, valid); // name the whole value, not one half
      }
    }
    else if (name == "--out")
    {
      o.Out = nonEmpty(next());
    }
    else if (name == "--float-out")
    {
      o.FloatOut = nonEmpty(next());
    }
    else if (name == "--sample-distance")
    {
      const std::string v = next();
      const std::string valid = "a distance > 0 in world units, or auto";
      o.SampleDistance = v == "auto" ? -1.0 : ParseDouble(name, v, valid);
      if (v != "auto" && !(o.SampleDistance > 0))
      {
        Bad(name, v, valid);
      }
    }
    else if (name == "--target-error")
    {
      const std::string v = next();
      const std::string valid = "an error > 0 (at most 1000) per channel of the displayed pixel";
      o.TargetError = ParseDouble(name, v, valid);
      if (!(o.TargetError > 0 && o.TargetError <= 1000))
      {
        Bad(name, v, valid);
      }
      o.Model = vtkOpticalModelVolumeMapper::AUTO;
    }
    else if (name == "--unit-distance")
    {
      const std::string v = next();
      const std::string valid = "a distance > 0 in world units, or auto";
      o.UnitDistance = v == "auto" ? 0.0 : ParseDouble(name, v, valid);
      if (v != "auto" && !(o.UnitDistance > 0))
      {
        Bad(name, v, valid);
      }
    }
    else if (name == "--background")
    {
      const std::string v = next();
      const std::string valid = "R,G,B with each in 0..1";
      const std::vector<std::string> parts = Split(v, ',');
      if (parts.size() != 3)
      {
        Bad(name, v, valid);
      }
      for (int c = 0; c < 3; ++c)
      {
        o.Background[c] = ParseDouble(name, parts[c], valid);
        if (o.Background[c] < 0 || o.Background[c] > 1)
        {
          Bad(name, v, valid);
        }
      }
    }
    else if (name == "--threads")
    {
      o.Threads = static_cast<int>(
        ParseInteger(name, next(), 0, 4096, "a thread count in 0..4096 (0: all cores)"));
    }
    else if (name == "--progress" || name == "--no-progress")
    {
      flag();
      o.Progress = name == "--progress" ? 1 : 0;
    }
    else
    {
      throw ToolError(ExitUsage, "unknown option '" + name + "' (see --help)");
    }
  }
  if (o.Help || o.Version)
  {
    return o;
  }
  if (o.Input.empty())
  {
    throw ToolError(ExitUsage, "no input volume given (see --help)");
  }
  if (!o.PresetName.empty() && !o.TfFile.empty())
  {
    throw ToolError(ExitUsage, "--preset and --tf both given: choose one");
  }
  if (o.RescaleTf && o.TfFile.empty())
  {
    throw ToolError(ExitUsage, "--tf-rescale needs --tf (presets always follow the data range)");
  }
  if (!o.CameraPath.empty() && (o.Azimuth != 0 || o.Elevation != 0 || o.Zoom != 1))
  {
    throw ToolError(ExitUsage,
      "--camera and --azimuth/--elevation/--zoom both given: the camera file sets the whole view");
  }
  if (o.Out.empty() && o.FloatOut.empty())
  {
    throw ToolError(ExitUsage, "nothing to write: give --out FILE.png and/or --float-out FILE.vti");
  }
  return o;
}

std::string VersionText()
{
  return "volumeoptics-render (VolumeOptics) " VOLUMEOPTICS_RENDER_VERSION "\n";
}

std::string HelpText()
{
  std::string presets;
  for (const auto& p : PresetNames())
  {
    presets += "                          " + p.first + ": " + p.second + "\n";
  }
  return std::string("Usage: volumeoptics-render [options] VOLUME\n"
                     "\n"
                     "Renders VOLUME with N. Max's optical models (VolumeOptics).\n"
                     "VOLUME: .vti, .mha/.mhd, .nrrd/.nhdr, .nii/.nii.gz, .mrc/.ccp4/.map,\n"
                     "a .dcm file or a directory of DICOM slices, or any file with --raw.\n"
                     "\n"
                     "Input:\n"
                     "  --raw DX,DY,DZ,TYPE,SX,SY,SZ[,HEADER][,be|le]\n"
                     "                        raw voxels, x fastest; TYPE one of\n"
                     "                        ") +
    RawTypeList() +
    ";\n"
    "                        spacing in world units; HEADER bytes skipped (default 0);\n"
    "                        byte order (default le)\n"
    "  --array NAME          point or cell array to render (default: the active scalars)\n"
    "  --component K|magnitude  component of a multi-component array\n"
    "Optics:\n"
    "  --model M             " +
    ModelList() +
    " (default emission-absorption)\n"
    "  --preset NAME         built-in transfer function over the data range (default grey):\n" +
    presets +
    "  --tf FILE             transfer function: ParaView colour-map .json (RGBPoints,\n"
    "                        optional Points), else a node list 'scalar opacity r g b' per line\n"
    "  --tf-rescale          stretch the --tf file's scalar range over the data's\n"
    "  --save-tf FILE        write the transfer function used (.json, else a node list)\n"
    "  --unit-distance U|auto  opacity unit distance, world units (default: preset's, else\n"
    "                        the geometric mean of the voxel spacing)\n"
    "  --sample-distance D|auto  world units between samples (default auto: half the\n"
    "                        smallest voxel spacing)\n"
    "  --target-error E      plan the model and the sampling for an error of at most E per\n"
    "                        channel of the displayed pixel (implies --model auto)\n"
    "View:\n"
    "  --azimuth A --elevation E  degrees (-360..360) about the volume's centre, from the\n"
    "                        default view: from +z looking at -z, +y up, volume fitted\n"
    "  --zoom Z              0.01..100 (vtkCamera::Zoom)\n"
    "  --camera FILE.pvcc    ParaView camera file (instead of azimuth/elevation/zoom)\n"
    "  --size WxH            pixels, 1..16384 each (default 512x512)\n"
    "  --background R,G,B    0..1 each (default 0,0,0)\n"
    "Output (at least one):\n"
    "  --out FILE.png        8-bit image from vtkOpticalModelVolumeMapper in a render window\n"
    "  --float-out FILE.vti  float image from vtkOpticalModelRayCaster: point arrays Radiance\n"
    "                        (premultiplied RGBA) and Transmittance; pixel = RGB + T * background\n"
    "Other:\n"
    "  --threads N           0..4096 (default 0: all cores)\n"
    "  --progress, --no-progress  progress bar on stderr (default: when it is a terminal)\n"
    "  --help, --version\n"
    "\n"
    "Exit codes: 0 success; 1 usage error (unknown option, bad or missing value);\n"
    "2 input error (volume, --tf or --camera file missing, unreadable or invalid);\n"
    "3 render error; 4 an output file could not be written.\n";
}

} // namespace vorender
