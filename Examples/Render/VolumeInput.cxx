// Reading the volume of volumeoptics-render: the reader by extension, checks before any
// allocation (file size, declared size against memory), errors that name the file.
#include "RenderTool.h"

#include "vtkAlgorithm.h"
#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkCommand.h"
#include "vtkDICOMImageReader.h"
#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkImageData.h"
#include "vtkImageReader2.h"
#include "vtkInformation.h"
#include "vtkMRCReader.h"
#include "vtkMath.h"
#include "vtkMetaImageReader.h"
#include "vtkNIFTIImageReader.h"
#include "vtkNew.h"
#include "vtkNrrdReader.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTransform.h"
#include "vtkXMLImageDataReader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vorender
{
namespace
{

std::string Lower(std::string s)
{
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool EndsWith(const std::string& s, const std::string& tail)
{
  return s.size() >= tail.size() && Lower(s.substr(s.size() - tail.size())) == tail;
}

/// Collects the ErrorEvents of the objects it watches (and keeps them off the output window).
class ErrorCollector
{
public:
  ErrorCollector() { this->Callback->SetCallback(&ErrorCollector::Record); this->Callback->SetClientData(this); }
  void Watch(vtkObject* o) { o->AddObserver(vtkCommand::ErrorEvent, this->Callback); }
  std::string Messages;

private:
  static void Record(vtkObject*, unsigned long, void* self, void* data)
  {
    std::string m = data ? static_cast<const char*>(data) : "";
    // VTK's messages start "ERROR: In file, line N\nvtkClass (0x...): text"; keep the text.
    const std::size_t colon = m.find("): ");
    if (colon != std::string::npos)
    {
      m = m.substr(colon + 3);
    }
    m = m.substr(0, m.find('\n')); // the executive appends the whole request
    while (!m.empty() && m.back() == ' ')
    {
      m.pop_back();
    }
    auto& all = static_cast<ErrorCollector*>(self)->Messages;
    all += (all.empty() ? "" : "; ") + m;
  }
  vtkNew<vtkCallbackCommand> Callback;
};

long long FileSize(const std::string& path)
{
  struct stat s;
  return ::stat(path.c_str(), &s) == 0 ? static_cast<long long>(s.st_size) : -1;
}

double PhysicalMemoryBytes()
{
  const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && size > 0 ? static_cast<double>(pages) * size : 1.0e18;
}

/// The MRC header's sizes are checked against the file before vtkMRCReader allocates
/// them, so that a corrupt header is an error rather than a huge allocation (the header
/// is 1024 bytes plus NSYMBT extended bytes, little- or big-endian).
void CheckMrcHeader(const std::string& path)
{
  unsigned char h[1024];
  std::ifstream in(path, std::ios::binary);
  const long long size = FileSize(path);
  if (!in.read(reinterpret_cast<char*>(h), sizeof(h)))
  {
    throw ToolError(ExitInput, "'" + path + "' is not an MRC/CCP4 file: shorter than the 1024-byte header (" +
        std::to_string(size) + " bytes)");
  }
  for (int big = 0; big < 2; ++big)
  {
    auto word = [&](int offset) {
      const unsigned char* b = h + offset;
      const std::uint32_t u = big ? (std::uint32_t(b[0]) << 24 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[2]) << 8 | b[3])
                                  : (std::uint32_t(b[3]) << 24 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[1]) << 8 | b[0]);
      return static_cast<std::int32_t>(u);
    };
    const long long nx = word(0), ny = word(4), nz = word(8), mode = word(12), extra = word(92);
    const int modeBytes[] = { 1, 2, 4, 4, 8, 0, 2 };
    if (nx < 1 || ny < 1 || nz < 1 || mode < 0 || mode > 6 || modeBytes[mode] == 0 || extra < 0)
    {
      continue;
    }
    const double need = 1024.0 + extra + double(nx) * ny * nz * modeBytes[mode];
    if (need <= static_cast<double>(size))
    {
      return;
    }
    throw ToolError(ExitInput, "'" + path + "': the MRC header declares " + std::to_string(nx) + "x" +
        std::to_string(ny) + "x" + std::to_string(nz) + " voxels of mode " + std::to_string(mode) +
        " (" + std::to_string(static_cast<long long>(need)) + " bytes with the header), the file has " +
        std::to_string(size));
  }
  throw ToolError(ExitInput, "'" + path + "' is not an MRC/CCP4 file: the header's sizes or mode are invalid");
}

/// ParaView 5.11's vtkNrrdReader never returned, or crashed, on headers without the blank
/// line that ends them (found by the fuzz test), reads the header only up to a NUL byte,
/// and expands "data file" patterns through sprintf: so the header is checked here first,
/// as that reader reads it, and only the layouts it handles safely are passed on.
void CheckNrrdHeader(const std::string& path)
{
  auto bad = [&](const std::string& why) {
    throw ToolError(ExitInput, "cannot read volume '" + path + "' as NRRD: " + why);
  };
  std::ifstream in(path, std::ios::binary);
  std::string buffer(0x400000, '\0'); // the reader's 4 MB header window
  in.read(&buffer[0], static_cast<std::streamsize>(buffer.size() - 1));
  buffer.resize(static_cast<std::size_t>(in.gcount()));
  std::size_t end = std::string::npos, skip = 0;
  for (std::size_t i = buffer.find('\n'); i != std::string::npos; i = buffer.find('\n', i + 1))
  {
    if (i + 1 < buffer.size() && buffer[i + 1] == '\n')
    {
      end = i + 1;
      skip = 1;
      break;
    }
    if (i + 2 < buffer.size() && buffer[i + 1] == '\r' && buffer[i + 2] == '\n')
    {
      end = i + 1;
      skip = 2;
      break;
    }
  }
  if (end == std::string::npos)
  {
    bad("the header has no blank line ending it");
  }
  const std::string header = buffer.substr(0, end);
  if (header.find('\0') != std::string::npos)
  {
    bad("the header contains NUL bytes");
  }
  std::istringstream lines(header);
  std::string line;
  std::getline(lines, line);
  if (line.compare(0, 4, "NRRD") != 0)
  {
    bad("no NRRD magic line");
  }
  int dimensions = 0;
  std::vector<long long> sizes;
  std::string type, dataFile;
  while (std::getline(lines, line))
  {
    if (!line.empty() && line.back() == '\r')
    {
      line.pop_back();
    }
    const std::size_t colon = line.find(": ");
    if (line.empty() || line[0] == '#' || colon == std::string::npos)
    {
      continue;
    }
    const std::string field = line.substr(0, colon);
    std::string value = line.substr(colon + 2);
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t") + 1);
    std::istringstream words(value);
    if (field == "dimension" || field == "space dimension")
    {
      if (!(words >> dimensions) || dimensions < 1 || dimensions > 4)
      {
        bad("'" + field + ": " + value + "': expected 1..4");
      }
    }
    else if (field == "space")
    {
      dimensions = 3; // as the reader: every space is 3-D
    }
    else if (field == "sizes" || field == "spacings")
    {
      std::vector<double> v;
      std::string w;
      while (words >> w)
      {
        char* e = nullptr;
        v.push_back(std::strtod(w.c_str(), &e));
        if (*e != '\0' || !std::isfinite(v.back()))
        {
          bad("'" + field + ": " + value + "': '" + w + "' is not a number");
        }
      }
      if (dimensions == 0 || static_cast<int>(v.size()) != dimensions)
      {
        bad("'" + field + ": " + value + "' after dimension " + std::to_string(dimensions) +
          ": expected one value per dimension, after the dimension field");
      }
      if (field == "sizes")
      {
        sizes.clear();
        for (double x : v)
        {
          if (!(x >= 1 && x <= (1 << 20)) || x != std::floor(x))
          {
            bad("'sizes: " + value + "': each size must be an integer in 1..1048576");
          }
          sizes.push_back(static_cast<long long>(x));
        }
      }
    }
    else if (field == "type")
    {
      type = value;
    }
    else if (field == "data file" || field == "datafile")
    {
      if (value.find(' ') != std::string::npos || value.find('%') != std::string::npos)
      {
        bad("'" + field + ": " + value + "': only a single detached data file is supported");
      }
      dataFile = value;
    }
  }
  if (sizes.empty())
  {
    bad("no 'sizes' field");
  }
  static const std::pair<const char*, int> typeBytes[] = { { "signed char", 1 }, { "int8", 1 },
    { "int8_t", 1 }, { "uchar", 1 }, { "unsigned char", 1 }, { "uint8", 1 }, { "uint8_t", 1 },
    { "short", 2 }, { "short int", 2 }, { "signed short", 2 }, { "signed short int", 2 },
    { "int16", 2 }, { "int16_t", 2 }, { "ushort", 2 }, { "unsigned short", 2 },
    { "unsigned short int", 2 }, { "uint16", 2 }, { "uint16_t", 2 }, { "int", 4 },
    { "signed int", 4 }, { "int32", 4 }, { "int32_t", 4 }, { "uint", 4 }, { "unsigned int", 4 },
    { "uint32", 4 }, { "uint32_t", 4 }, { "float", 4 }, { "double", 8 } };
  int bytes = 0;
  for (const auto& t : typeBytes)
  {
    bytes = type == t.first ? t.second : bytes;
  }
  if (bytes == 0)
  {
    bad("type '" + type + "' is missing or not one vtkNrrdReader reads");
  }
  double values = bytes;
  for (long long n : sizes)
  {
    values *= static_cast<double>(n);
  }
  std::string dataPath = path;
  double offset = static_cast<double>(end + skip);
  if (!dataFile.empty())
  {
    const std::size_t slash = path.rfind('/');
    dataPath = dataFile[0] == '/' || slash == std::string::npos ? dataFile : path.substr(0, slash + 1) + dataFile;
    offset = 0;
    CheckReadableFile(dataPath, "NRRD data file", false);
  }
  if (offset + values > static_cast<double>(FileSize(dataPath)))
  {
    bad("the header declares " + std::to_string(static_cast<long long>(values)) + " bytes of voxels, '" +
      dataPath + "' holds " + std::to_string(FileSize(dataPath) - static_cast<long long>(offset)));
  }
}

} // namespace

void CheckReadableFile(const std::string& path, const std::string& what, bool directoryAllowed)
{
  struct stat s;
  if (::stat(path.c_str(), &s) != 0)
  {
    throw ToolError(ExitInput, "cannot read " + what + " '" + path + "': " + std::strerror(errno));
  }
  if (S_ISDIR(s.st_mode) && !directoryAllowed)
  {
    throw ToolError(ExitInput, "cannot read " + what + " '" + path + "': it is a directory");
  }
  if (::access(path.c_str(), R_OK) != 0)
  {
    throw ToolError(ExitInput, "cannot read " + what + " '" + path + "': " + std::strerror(errno));
  }
}

vtkSmartPointer<vtkImageData> ReadVolume(const std::string& path, const RawLayout* raw)
{
  struct stat s;
  const bool isDirectory = ::stat(path.c_str(), &s) == 0 && S_ISDIR(s.st_mode);
  CheckReadableFile(path, "volume", isDirectory && !raw);

  vtkSmartPointer<vtkAlgorithm> reader; // vtkXMLImageDataReader is no vtkImageAlgorithm
  std::string kind;
  auto cannot = [&](const std::string& why) {
    throw ToolError(ExitInput, "cannot read volume '" + path + "' as " + kind + ": " + why);
  };
  if (raw)
  {
    kind = "raw";
    const long long size = FileSize(path);
    const double need = raw->HeaderBytes +
      double(raw->Dimensions[0]) * raw->Dimensions[1] * raw->Dimensions[2] * raw->BytesPerValue;
    if (need > static_cast<double>(size))
    {
      cannot("--raw needs " + std::to_string(static_cast<long long>(need)) +
        " bytes (header + voxels), the file has " + std::to_string(size));
    }
    auto r = vtkSmartPointer<vtkImageReader2>::New();
    r->SetFileName(path.c_str());
    r->SetFileDimensionality(3);
    r->SetDataScalarType(raw->ScalarType);
    r->SetNumberOfScalarComponents(1);
    r->SetDataExtent(0, raw->Dimensions[0] - 1, 0, raw->Dimensions[1] - 1, 0, raw->Dimensions[2] - 1);
    r->SetDataSpacing(raw->Spacing[0], raw->Spacing[1], raw->Spacing[2]);
    r->SetHeaderSize(static_cast<unsigned long>(raw->HeaderBytes));
    if (raw->BigEndian)
    {
      r->SetDataByteOrderToBigEndian();
    }
    else
    {
      r->SetDataByteOrderToLittleEndian();
    }
    reader = r;
  }
  else if (isDirectory || EndsWith(path, ".dcm"))
  {
    kind = "DICOM";
    auto r = vtkSmartPointer<vtkDICOMImageReader>::New();
    if (isDirectory)
    {
      // vtkDICOMImageReader says "Couldn't get sorted files" for an empty directory.
      bool anyFile = false;
      if (DIR* d = ::opendir(path.c_str()))
      {
        while (dirent* e = ::readdir(d))
        {
          anyFile = anyFile || (e->d_name[0] != '.');
        }
        ::closedir(d);
      }
      if (!anyFile)
      {
        cannot("the directory holds no files (expected the slices of one DICOM series)");
      }
      r->SetDirectoryName(path.c_str());
    }
    else
    {
      if (!r->CanReadFile(path.c_str()))
      {
        cannot("not a DICOM file vtkDICOMImageReader reads");
      }
      r->SetFileName(path.c_str());
    }
    reader = r;
  }
  else if (EndsWith(path, ".vti"))
  {
    kind = "VTK XML image data";
    auto r = vtkSmartPointer<vtkXMLImageDataReader>::New();
    if (!r->CanReadFile(path.c_str()))
    {
      cannot("not a VTK XML ImageData file");
    }
    r->SetFileName(path.c_str());
    reader = r;
  }
  else if (EndsWith(path, ".mha") || EndsWith(path, ".mhd"))
  {
    kind = "MetaImage";
    auto r = vtkSmartPointer<vtkMetaImageReader>::New();
    if (!r->CanReadFile(path.c_str()))
    {
      cannot("not a MetaImage header");
    }
    r->SetFileName(path.c_str());
    reader = r;
  }
  else if (EndsWith(path, ".nrrd") || EndsWith(path, ".nhdr"))
  {
    kind = "NRRD";
    CheckNrrdHeader(path);
    auto r = vtkSmartPointer<vtkNrrdReader>::New();
    r->SetFileName(path.c_str());
    reader = r;
  }
  else if (EndsWith(path, ".nii") || EndsWith(path, ".nii.gz"))
  {
    kind = "NIfTI";
    auto r = vtkSmartPointer<vtkNIFTIImageReader>::New();
    if (!r->CanReadFile(path.c_str()))
    {
      cannot("not a NIfTI-1/2 file");
    }
    r->SetFileName(path.c_str());
    reader = r;
  }
  else if (EndsWith(path, ".mrc") || EndsWith(path, ".ccp4") || EndsWith(path, ".map"))
  {
    kind = "MRC/CCP4";
    CheckMrcHeader(path);
    auto r = vtkSmartPointer<vtkMRCReader>::New();
    r->SetFileName(path.c_str());
    reader = r;
  }
  else
  {
    throw ToolError(ExitInput, "unknown volume format of '" + path +
        "': expected .vti, .mha, .mhd, .nrrd, .nhdr, .nii, .nii.gz, .mrc, .ccp4, .map, .dcm, a "
        "DICOM directory, or --raw for raw voxels");
  }

  ErrorCollector errors;
  errors.Watch(reader);
  errors.Watch(reader->GetExecutive());
  reader->UpdateInformation();
  if (!errors.Messages.empty())
  {
    cannot(errors.Messages);
  }
  // The declared size, before anything is allocated.
  vtkInformation* info = reader->GetOutputInformation(0);
  int extent[6] = { 0, -1, 0, -1, 0, -1 };
  if (info->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
  {
    info->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent);
  }
  double points = 1;
  for (int a = 0; a < 3; ++a)
  {
    points *= std::max(0, extent[2 * a + 1] - extent[2 * a] + 1);
  }
  if (points * 8 > PhysicalMemoryBytes())
  {
    cannot("the file declares " + std::to_string(extent[1] - extent[0] + 1) + "x" +
      std::to_string(extent[3] - extent[2] + 1) + "x" + std::to_string(extent[5] - extent[4] + 1) +
      " voxels, more than this machine's memory holds");
  }
  reader->Update();
  if (!errors.Messages.empty())
  {
    cannot(errors.Messages);
  }
  vtkImageData* out = vtkImageData::SafeDownCast(reader->GetOutputDataObject(0));
  if (!out || out->GetNumberOfPoints() == 0)
  {
    cannot("the file holds no voxels");
  }
  int dims[3];
  out->GetDimensions(dims);
  if (dims[0] < 2 || dims[1] < 2 || dims[2] < 2)
  {
    cannot("the volume is " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
      std::to_string(dims[2]) + " points: volume rendering needs at least 2 along each axis");
  }
  double spacing[3];
  out->GetSpacing(spacing);
  for (int a = 0; a < 3; ++a)
  {
    if (!std::isfinite(spacing[a]) || spacing[a] == 0)
    {
      cannot("the voxel spacing along axis " + std::to_string(a) + " is " + std::to_string(spacing[a]));
    }
  }
  vtkSmartPointer<vtkImageData> volume = out;
  if (kind == "DICOM")
  {
    // DICOM's PixelSpacing is (row spacing, column spacing), i.e. y then x (PS3.3
    // C.7.6.2.1.1); vtkDICOMImageReader stores the first value as the x spacing. Swapped
    // back here, so that non-square pixels keep their shape (checked by the tests' series).
    volume->SetSpacing(spacing[1], spacing[0], spacing[2]);
  }
  return volume;
}

vtkSmartPointer<vtkImageData> SelectScalars(
  vtkImageData* volume, const std::string& array, int& component, double range[2])
{
  auto list = [&]() {
    std::string s;
    for (int pass = 0; pass < 2; ++pass)
    {
      vtkFieldData* fd = pass == 0 ? static_cast<vtkFieldData*>(volume->GetPointData())
                                   : static_cast<vtkFieldData*>(volume->GetCellData());
      for (int i = 0; i < fd->GetNumberOfArrays(); ++i)
      {
        vtkDataArray* a = fd->GetArray(i);
        if (a && a->GetName())
        {
          s += std::string(s.empty() ? "" : ", ") + "'" + a->GetName() + "' (" +
            (pass == 0 ? "point" : "cell") + ", " + std::to_string(a->GetNumberOfComponents()) +
            " component" + (a->GetNumberOfComponents() == 1 ? "" : "s") + ")";
        }
      }
    }
    return s.empty() ? std::string("none") : s;
  };
  vtkDataArray* chosen = nullptr;
  bool cell = false;
  if (!array.empty())
  {
    chosen = volume->GetPointData()->GetArray(array.c_str());
    if (!chosen)
    {
      chosen = volume->GetCellData()->GetArray(array.c_str());
      cell = chosen != nullptr;
    }
    if (!chosen)
    {
      throw ToolError(ExitInput, "no array '" + array + "' in the volume (--array); available: " + list());
    }
  }
  else
  {
    chosen = volume->GetPointData()->GetScalars();
    if (!chosen)
    {
      chosen = volume->GetCellData()->GetScalars();
      cell = chosen != nullptr;
    }
    if (!chosen && volume->GetPointData()->GetNumberOfArrays() > 0)
    {
      chosen = volume->GetPointData()->GetArray(0);
    }
    if (!chosen)
    {
      throw ToolError(ExitInput, "the volume has no scalar array to render; available: " + list());
    }
  }
  const std::string arrayName = chosen->GetName() ? chosen->GetName() : "(unnamed)";
  const int n = chosen->GetNumberOfComponents();
  if (n > 1 && component == -2)
  {
    throw ToolError(ExitInput, "array '" + arrayName + "' has " + std::to_string(n) +
        " components: choose one with --component 0.." + std::to_string(n - 1) + " or magnitude");
  }
  if (component >= n || (n == 1 && component == -1))
  {
    throw ToolError(ExitUsage, "bad value for --component: array '" + arrayName + "' has " +
        std::to_string(n) + " component" + (n == 1 ? " (valid: 0)" : "s (valid: 0.." + std::to_string(n - 1) + " or magnitude)"));
  }
  if (n == 1)
  {
    component = 0;
  }
  chosen->GetRange(range, component);
  if (!std::isfinite(range[0]) || !std::isfinite(range[1]))
  {
    throw ToolError(ExitInput, "array '" + arrayName + "' holds non-finite values (range " +
        std::to_string(range[0]) + ".." + std::to_string(range[1]) + ")");
  }
  auto copy = vtkSmartPointer<vtkImageData>::New();
  copy->ShallowCopy(volume);
  if (cell)
  {
    copy->GetPointData()->Initialize(); // the mapper takes point scalars first
    copy->GetCellData()->SetScalars(chosen);
  }
  else
  {
    copy->GetPointData()->SetScalars(chosen);
  }
  return copy;
}

void SetDefaultCamera(
  vtkCamera* camera, vtkImageData* volume, double azimuth, double elevation, double zoom)
{
  double b[6];
  volume->GetBounds(b);
  const double centre[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  // The bounding sphere fills the view angle (as vtkRenderer::ResetCamera).
  double radius = 0.5 *
    std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) + (b[5] - b[4]) * (b[5] - b[4]));
  radius = radius > 0 ? radius : 1.0;
  const double viewAngle = 30.0; // degrees, VTK's default
  const double distance = radius / std::sin(vtkMath::RadiansFromDegrees(0.5 * viewAngle));
  // Azimuth about +y, then elevation towards +y about the rotated x axis, on both the
  // offset from the centre and the view-up, so every angle (also +-90) is well defined.
  vtkNew<vtkTransform> rotation;
  rotation->RotateY(azimuth);
  rotation->RotateX(-elevation);
  double offset[3] = { 0, 0, distance }, up[3] = { 0, 1, 0 };
  rotation->TransformVector(offset, offset);
  rotation->TransformVector(up, up);
  camera->SetFocalPoint(centre);
  camera->SetPosition(centre[0] + offset[0], centre[1] + offset[1], centre[2] + offset[2]);
  camera->SetViewUp(up);
  camera->SetViewAngle(viewAngle);
  camera->Zoom(zoom);
}

} // namespace vorender
