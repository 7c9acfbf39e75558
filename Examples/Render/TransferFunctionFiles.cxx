// Transfer functions of volumeoptics-render: ParaView's colour-map JSON (through VTK's
// bundled jsoncpp), the node list, the presets, and the vtkVolumeProperty they make.
#include "RenderTool.h"

#include "CTHeadScene.h"

#include "vtkColorTransferFunction.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolumeProperty.h"
#include "vtk_jsoncpp.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace vorender
{
namespace
{

std::string Number(double v)
{
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

[[noreturn]] void BadTf(const std::string& source, const std::string& what)
{
  throw ToolError(ExitInput, "transfer function " + source + ": " + what);
}

/// Checks what the mapper needs of a parsed function: nodes, finite values in range,
/// non-decreasing scalars.
void Validate(const TransferFunction& tf, const std::string& source)
{
  if (tf.Color.empty())
  {
    BadTf(source, "no colour nodes");
  }
  if (tf.Opacity.empty())
  {
    BadTf(source, "no opacity nodes");
  }
  auto unit = [](double v) { return v >= 0 && v <= 1; };
  for (std::size_t i = 0; i < tf.Color.size(); ++i)
  {
    const auto& n = tf.Color[i];
    const std::string at = "colour node " + std::to_string(i + 1) + " (scalar " + Number(n.X) + ")";
    if (!std::isfinite(n.X))
    {
      BadTf(source, at + ": the scalar is not finite");
    }
    if (!unit(n.R) || !unit(n.G) || !unit(n.B))
    {
      BadTf(source, at + ": r, g, b must be in 0..1");
    }
    if (!unit(n.Midpoint) || !unit(n.Sharpness))
    {
      BadTf(source, at + ": midpoint and sharpness must be in 0..1");
    }
    if (i > 0 && n.X < tf.Color[i - 1].X)
    {
      BadTf(source, at + ": scalars must not decrease");
    }
  }
  for (std::size_t i = 0; i < tf.Opacity.size(); ++i)
  {
    const auto& n = tf.Opacity[i];
    const std::string at =
      "opacity node " + std::to_string(i + 1) + " (scalar " + Number(n.X) + ")";
    if (!std::isfinite(n.X))
    {
      BadTf(source, at + ": the scalar is not finite");
    }
    if (!unit(n.Opacity))
    {
      BadTf(source, at + ": opacity must be in 0..1");
    }
    if (!unit(n.Midpoint) || !unit(n.Sharpness))
    {
      BadTf(source, at + ": midpoint and sharpness must be in 0..1");
    }
    if (i > 0 && n.X < tf.Opacity[i - 1].X)
    {
      BadTf(source, at + ": scalars must not decrease");
    }
  }
}

std::string ReadWholeFile(const std::string& path, const std::string& what)
{
  CheckReadableFile(path, what, false);
  std::ifstream in(path, std::ios::binary);
  if (!in)
  {
    throw ToolError(ExitInput, "cannot open " + what + " '" + path + "': " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad())
  {
    throw ToolError(ExitInput, "cannot read " + what + " '" + path + "': " + std::strerror(errno));
  }
  return text.str();
}

bool EndsWith(const std::string& s, const std::string& tail)
{
  if (s.size() < tail.size())
  {
    return false;
  }
  std::string end = s.substr(s.size() - tail.size());
  std::transform(end.begin(), end.end(), end.begin(), [](unsigned char c) { return std::tolower(c); });
  return end == tail;
}

const char* const ColorSpaces[] = { "RGB", "HSV", "Lab", "Diverging" };

} // namespace

TransferFunction ParseTransferFunctionJson(
  const std::string& text, const std::string& source, std::string* note)
{
  Json::CharReaderBuilder builder;
  builder["collectComments"] = false;
  Json::Value root;
  std::string errors;
  std::istringstream in(text);
  if (!Json::parseFromStream(builder, in, &root, &errors))
  {
    // jsoncpp's message starts with the line and column.
    while (!errors.empty() && (errors.back() == '\n' || errors.back() == ' '))
    {
      errors.pop_back();
    }
    BadTf(source, "not valid JSON: " + errors);
  }
  if (root.isArray())
  {
    if (root.empty())
    {
      BadTf(source, "an empty JSON array: expected colour-map objects");
    }
    root = Json::Value(root[0]);
  }
  if (!root.isObject())
  {
    BadTf(source, "expected a JSON object (or an array of them) with \"RGBPoints\"");
  }
  TransferFunction tf;
  if (root.isMember("Name") && root["Name"].isString())
  {
    tf.Name = root["Name"].asString();
  }
  if (root.isMember("ColorSpace"))
  {
    const Json::Value& space = root["ColorSpace"];
    const std::string name = space.isString() ? space.asString() : std::string();
    bool known = false;
    for (const char* s : ColorSpaces)
    {
      known = known || name == s;
    }
    if (!known)
    {
      BadTf(source, "\"ColorSpace\" must be one of RGB, HSV, Lab, Diverging");
    }
    tf.ColorSpace = name;
  }
  auto numbers = [&](const char* key, std::size_t stride) {
    const Json::Value& a = root[key];
    if (!a.isArray())
    {
      BadTf(source, std::string("\"") + key + "\" must be an array of numbers");
    }
    if (a.empty() || a.size() % stride != 0)
    {
      BadTf(source, std::string("\"") + key + "\" has " + std::to_string(a.size()) +
          " numbers: expected a positive multiple of " + std::to_string(stride));
    }
    std::vector<double> v;
    for (Json::ArrayIndex i = 0; i < a.size(); ++i)
    {
      if (!a[i].isNumeric())
      {
        BadTf(source, std::string("\"") + key + "\" entry " + std::to_string(i + 1) +
            " is not a number");
      }
      v.push_back(a[i].asDouble());
    }
    return v;
  };
  if (!root.isMember("RGBPoints"))
  {
    BadTf(source, "no \"RGBPoints\" array");
  }
  const std::vector<double> rgb = numbers("RGBPoints", 4);
  for (std::size_t i = 0; i < rgb.size(); i += 4)
  {
    tf.Color.push_back({ rgb[i], rgb[i + 1], rgb[i + 2], rgb[i + 3] });
  }
  if (root.isMember("Points"))
  {
    const std::vector<double> p = numbers("Points", 4);
    for (std::size_t i = 0; i < p.size(); i += 4)
    {
      tf.Opacity.push_back({ p[i], p[i + 1], p[i + 2], p[i + 3] });
    }
  }
  else
  {
    tf.Opacity.push_back({ tf.Color.front().X, 0.0 });
    tf.Opacity.push_back({ tf.Color.back().X, 1.0 });
    if (note)
    {
      *note = "transfer function " + source +
        ": no \"Points\" (opacity); using a ramp from 0 to 1 over the colour range";
    }
  }
  Validate(tf, source);
  return tf;
}

TransferFunction ParseNodeList(const std::string& text, const std::string& source)
{
  TransferFunction tf;
  std::istringstream in(text);
  std::string line;
  int lineNumber = 0;
  while (std::getline(in, line))
  {
    ++lineNumber;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos)
    {
      line.erase(hash);
    }
    std::istringstream fields(line);
    std::vector<double> v;
    std::string field;
    while (fields >> field)
    {
      char* end = nullptr;
      errno = 0;
      const double x = std::strtod(field.c_str(), &end);
      if (*end != '\0' || errno == ERANGE || !std::isfinite(x))
      {
        BadTf(source, "line " + std::to_string(lineNumber) + ": '" + field +
            "' is not a finite number (expected: scalar opacity r g b)");
      }
      v.push_back(x);
    }
    if (v.empty())
    {
      continue;
    }
    if (v.size() != 5)
    {
      BadTf(source, "line " + std::to_string(lineNumber) + ": " + std::to_string(v.size()) +
          " numbers, expected 5: scalar opacity r g b");
    }
    tf.Opacity.push_back({ v[0], v[1] });
    tf.Color.push_back({ v[0], v[2], v[3], v[4] });
  }
  if (tf.Color.empty())
  {
    BadTf(source, "no nodes (expected lines 'scalar opacity r g b')");
  }
  Validate(tf, source);
  return tf;
}

TransferFunction ReadTransferFunctionFile(const std::string& path, std::string* note)
{
  const std::string text = ReadWholeFile(path, "transfer-function file");
  return EndsWith(path, ".json") ? ParseTransferFunctionJson(text, "'" + path + "'", note)
                                 : ParseNodeList(text, "'" + path + "'");
}

std::string WriteTransferFunctionJson(const TransferFunction& tf)
{
  std::string s = "[\n  {\n    \"Name\": \"" + (tf.Name.empty() ? "volumeoptics" : tf.Name) +
    "\",\n    \"ColorSpace\": \"" + tf.ColorSpace + "\",\n    \"RGBPoints\": [";
  for (std::size_t i = 0; i < tf.Color.size(); ++i)
  {
    const auto& n = tf.Color[i];
    s += std::string(i ? ",\n      " : "\n      ") + Number(n.X) + ", " + Number(n.R) + ", " +
      Number(n.G) + ", " + Number(n.B);
  }
  s += "\n    ],\n    \"Points\": [";
  for (std::size_t i = 0; i < tf.Opacity.size(); ++i)
  {
    const auto& n = tf.Opacity[i];
    s += std::string(i ? ",\n      " : "\n      ") + Number(n.X) + ", " + Number(n.Opacity) +
      ", " + Number(n.Midpoint) + ", " + Number(n.Sharpness);
  }
  return s + "\n    ]\n  }\n]\n";
}

std::string WriteNodeList(const TransferFunction& tf)
{
  bool sameScalars = tf.Color.size() == tf.Opacity.size();
  for (std::size_t i = 0; sameScalars && i < tf.Color.size(); ++i)
  {
    sameScalars = tf.Color[i].X == tf.Opacity[i].X;
  }
  bool linear = tf.ColorSpace == "RGB";
  for (const auto& n : tf.Color)
  {
    linear = linear && n.Midpoint == 0.5 && n.Sharpness == 0.0;
  }
  for (const auto& n : tf.Opacity)
  {
    linear = linear && n.Midpoint == 0.5 && n.Sharpness == 0.0;
  }
  if (!sameScalars || !linear)
  {
    throw ToolError(ExitOutput,
      std::string("this transfer function has ") +
        (!sameScalars ? "colour and opacity nodes at different scalars"
                      : "midpoints, sharpness or a colour space other than RGB") +
        ": a node list cannot hold it; save it as .json");
  }
  std::string s = "# scalar opacity r g b\n";
  for (std::size_t i = 0; i < tf.Color.size(); ++i)
  {
    s += Number(tf.Color[i].X) + " " + Number(tf.Opacity[i].Opacity) + " " +
      Number(tf.Color[i].R) + " " + Number(tf.Color[i].G) + " " + Number(tf.Color[i].B) + "\n";
  }
  return s;
}

std::vector<std::pair<std::string, std::string>> PresetNames()
{
  return { { "grey", "grey ramp, opacity 0 to 0.1 over the data range" },
    { "hot", "black-red-yellow-white, the lowest 20% transparent" },
    { "ct-skin-bone", "CT in Hounsfield units: skin and bone (the examples' CT head)" } };
}

TransferFunction Preset(const std::string& name)
{
  TransferFunction tf;
  tf.Name = name;
  if (name == "grey")
  {
    tf.Normalized = true;
    tf.Color = { { 0, 0, 0, 0 }, { 1, 1, 1, 1 } };
    tf.Opacity = { { 0, 0 }, { 1, 0.1 } };
  }
  else if (name == "hot")
  {
    tf.Normalized = true;
    tf.Color = { { 0, 0, 0, 0 }, { 0.4, 0.9, 0, 0 }, { 0.8, 1, 0.9, 0 }, { 1, 1, 1, 1 } };
    tf.Opacity = { { 0, 0 }, { 0.2, 0 }, { 1, 0.3 } };
  }
  else if (name == "ct-skin-bone")
  {
    // The one definition of this scene's functions is Examples/Common; read its nodes.
    vtkSmartPointer<vtkVolumeProperty> p = voex::MakeCTHeadProperty();
    vtkColorTransferFunction* color = p->GetRGBTransferFunction();
    vtkPiecewiseFunction* opacity = p->GetScalarOpacity();
    double node[6];
    for (int i = 0; i < color->GetSize(); ++i)
    {
      color->GetNodeValue(i, node);
      tf.Color.push_back({ node[0], node[1], node[2], node[3], node[4], node[5] });
    }
    for (int i = 0; i < opacity->GetSize(); ++i)
    {
      opacity->GetNodeValue(i, node);
      tf.Opacity.push_back({ node[0], node[1], node[2], node[3] });
    }
    tf.UnitDistance = p->GetScalarOpacityUnitDistance();
  }
  else
  {
    std::string valid;
    for (const auto& p : PresetNames())
    {
      valid += (valid.empty() ? "" : ", ") + p.first;
    }
    throw ToolError(ExitUsage, "bad value '" + name + "' for --preset: one of " + valid);
  }
  return tf;
}

vtkSmartPointer<vtkVolumeProperty> MakeProperty(
  const TransferFunction& tf, const double range[2], double unitDistance)
{
  // Normalized functions: t in [0, 1] -> range[0] + t * (range[1] - range[0]). A constant
  // volume has an empty range; a width of 1 keeps the nodes distinct.
  const double width = range[1] > range[0] ? range[1] - range[0] : 1.0;
  auto x = [&](double t) { return tf.Normalized ? range[0] + t * width : t; };
  vtkNew<vtkColorTransferFunction> color;
  if (tf.ColorSpace == "HSV")
  {
    color->SetColorSpaceToHSV();
  }
  else if (tf.ColorSpace == "Lab")
  {
    color->SetColorSpaceToLab();
  }
  else if (tf.ColorSpace == "Diverging")
  {
    color->SetColorSpaceToDiverging();
  }
  for (const auto& n : tf.Color)
  {
    color->AddRGBPoint(x(n.X), n.R, n.G, n.B, n.Midpoint, n.Sharpness);
  }
  vtkNew<vtkPiecewiseFunction> opacity;
  for (const auto& n : tf.Opacity)
  {
    opacity->AddPoint(x(n.X), n.Opacity, n.Midpoint, n.Sharpness);
  }
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(unitDistance);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  return property;
}

} // namespace vorender
