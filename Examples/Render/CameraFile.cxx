// ParaView's camera configuration (.pvcc): a PVCameraConfiguration root whose Proxy holds
// <Property name="CameraPosition"> elements with <Element index= value=> children.
#include "RenderTool.h"

#include "vtkMath.h"
#include "vtkNew.h"
#include "vtkSmartPointer.h"
#include "vtkXMLDataElement.h"
#include "vtkXMLUtilities.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

namespace vorender
{
namespace
{

[[noreturn]] void BadCamera(const std::string& source, const std::string& what)
{
  throw ToolError(ExitInput, "camera file " + source + ": " + what);
}

/// Every <Property name=...> in the tree, by name: its elements' values by index.
void CollectProperties(vtkXMLDataElement* e, std::map<std::string, std::map<int, std::string>>& out)
{
  if (e->GetName() && std::strcmp(e->GetName(), "Property") == 0 && e->GetAttribute("name"))
  {
    auto& values = out[e->GetAttribute("name")];
    for (int i = 0; i < e->GetNumberOfNestedElements(); ++i)
    {
      vtkXMLDataElement* c = e->GetNestedElement(i);
      if (c->GetName() && std::strcmp(c->GetName(), "Element") == 0 && c->GetAttribute("index") &&
        c->GetAttribute("value"))
      {
        char* end = nullptr;
        const long index = std::strtol(c->GetAttribute("index"), &end, 10);
        if (*end == '\0' && index >= 0 && index < 16)
        {
          values[static_cast<int>(index)] = c->GetAttribute("value");
        }
      }
    }
  }
  for (int i = 0; i < e->GetNumberOfNestedElements(); ++i)
  {
    CollectProperties(e->GetNestedElement(i), out);
  }
}

} // namespace

CameraFile ParseCameraFile(const std::string& xmlText, const std::string& source)
{
  if (xmlText.find('\0') != std::string::npos)
  {
    BadCamera(source, "contains NUL bytes: not an XML text file");
  }
  vtkSmartPointer<vtkXMLDataElement> root;
  root.TakeReference(vtkXMLUtilities::ReadElementFromString(xmlText.c_str()));
  if (!root)
  {
    BadCamera(source, "not well-formed XML");
  }
  if (!root->GetName() || std::strcmp(root->GetName(), "PVCameraConfiguration") != 0)
  {
    BadCamera(source, std::string("the root element is <") + (root->GetName() ? root->GetName() : "") +
        ">, expected <PVCameraConfiguration> (ParaView's .pvcc)");
  }
  std::map<std::string, std::map<int, std::string>> properties;
  CollectProperties(root, properties);
  auto get = [&](const char* name, int count, bool required, double* out) {
    const auto it = properties.find(name);
    if (it == properties.end())
    {
      if (required)
      {
        BadCamera(source, std::string("no ") + name + " property");
      }
      return false;
    }
    for (int i = 0; i < count; ++i)
    {
      const auto v = it->second.find(i);
      if (v == it->second.end())
      {
        BadCamera(source, std::string(name) + " has no element " + std::to_string(i));
      }
      char* end = nullptr;
      errno = 0;
      out[i] = std::strtod(v->second.c_str(), &end);
      if (v->second.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(out[i]))
      {
        BadCamera(source, std::string(name) + " element " + std::to_string(i) + " '" + v->second +
            "' is not a finite number");
      }
    }
    return true;
  };
  CameraFile c;
  get("CameraPosition", 3, true, c.Position.data());
  get("CameraFocalPoint", 3, true, c.FocalPoint.data());
  get("CameraViewUp", 3, true, c.ViewUp.data());
  get("CameraViewAngle", 1, false, &c.ViewAngle);
  get("CameraParallelScale", 1, false, &c.ParallelScale);
  double parallel = 0;
  if (get("CameraParallelProjection", 1, false, &parallel))
  {
    if (parallel != 0 && parallel != 1)
    {
      BadCamera(source, "CameraParallelProjection must be 0 or 1");
    }
    c.ParallelProjection = parallel == 1;
  }
  double direction[3], up[3] = { c.ViewUp[0], c.ViewUp[1], c.ViewUp[2] };
  vtkMath::Subtract(c.FocalPoint.data(), c.Position.data(), direction);
  const double distance = vtkMath::Norm(direction);
  if (!(distance > 0))
  {
    BadCamera(source, "CameraPosition equals CameraFocalPoint: no view direction");
  }
  double side[3];
  vtkMath::Cross(direction, up, side);
  // Parallel within about 1e-6 rad (or a zero view-up): the view's roll is undefined.
  if (!(vtkMath::Norm(side) > 1e-6 * distance * vtkMath::Norm(up)))
  {
    BadCamera(source, "CameraViewUp is zero or parallel to the view direction");
  }
  if (!(c.ViewAngle > 0 && c.ViewAngle < 180))
  {
    BadCamera(source, "CameraViewAngle must be in (0, 180) degrees");
  }
  if (c.ParallelProjection && !(c.ParallelScale > 0))
  {
    BadCamera(source, "CameraParallelScale must be > 0 (world units) with parallel projection");
  }
  return c;
}

CameraFile ReadCameraFile(const std::string& path)
{
  CheckReadableFile(path, "camera file", false);
  std::ifstream in(path, std::ios::binary);
  if (!in)
  {
    throw ToolError(ExitInput, "cannot open camera file '" + path + "': " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParseCameraFile(text.str(), "'" + path + "'");
}

} // namespace vorender
