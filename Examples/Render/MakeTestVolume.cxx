// Writes the small test volumes of volumeoptics-render's tests: a smooth blob on a
// 20x16x12 grid with spacing (0.5, 0.75, 1.0), as
//   DIR/blob.vti      float "density" (point scalars) and a 3-component "gradient" array,
//   DIR/blob.raw      the same density as raw uint16 little-endian, 12-byte header,
//   DIR/blob-be.raw   ... big-endian, no header,
//   DIR/blob.mha, DIR/blob.nii.gz  the float density (vtkMetaImageWriter, vtkNIFTIImageWriter),
//   DIR/blob.nrrd, DIR/blob.mrc    ... written here (VTK has no writer for them): an
//                     attached-data NRRD header and a 1024-byte MRC-2014 header, float32 LE.
//   DIR/blob-dicom/   the density as a DICOM series (VTK has no DICOM writer): 12 files,
//                     one axial slice each, uint16, explicit VR little endian (WriteDicom).
// density(x, y, z) = round(1000 exp(-r^2 / 8)), r the distance in world units from the
// grid's centre, so the raw and .vti volumes hold identical values.
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMetaImageWriter.h"
#include "vtkNIFTIImageWriter.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkXMLImageDataWriter.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <sys/stat.h>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace
{
/// One DICOM data element, explicit VR little endian (PS3.5 7.1.2): OB/OW have a 4-byte
/// length after 2 reserved bytes, the other VRs used here a 2-byte length. Values are
/// padded to even length (UI with NUL, text with a space).
void PutElement(std::string& out, std::uint16_t group, std::uint16_t element, const char* vr,
  std::string value)
{
  if (value.size() % 2)
  {
    value += std::strcmp(vr, "UI") == 0 ? '\0' : ' ';
  }
  auto put16 = [&](std::uint16_t v) { out += static_cast<char>(v & 0xff); out += static_cast<char>(v >> 8); };
  auto put32 = [&](std::uint32_t v) { put16(v & 0xffff); put16(v >> 16); };
  put16(group);
  put16(element);
  out += vr;
  if (std::strcmp(vr, "OB") == 0 || std::strcmp(vr, "OW") == 0)
  {
    put16(0);
    put32(static_cast<std::uint32_t>(value.size()));
  }
  else
  {
    put16(static_cast<std::uint16_t>(value.size()));
  }
  out += value;
}

std::string US(std::uint16_t v)
{
  return std::string{ static_cast<char>(v & 0xff), static_cast<char>(v >> 8) };
}

/// The uint16 volume (x fastest) as one DICOM CT file per z slice in `dir`: image
/// position (0, 0, z), rows along +y, columns along +x, PixelSpacing "row\column" =
/// "dy\dx", SliceThickness dz (what vtkDICOMImageReader takes as the z spacing).
bool WriteDicom(const std::string& dir, const int n[3], const double sp[3],
  const std::vector<std::uint16_t>& voxels)
{
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
  {
    return false;
  }
  const std::string root = "1.2.826.0.1.3680043.10.1337."; // a private UID root for tests
  auto decimal = [](double v) { std::string s = std::to_string(v); s.erase(s.find_last_not_of('0') + 1); if (s.back() == '.') s.pop_back(); return s; };
  for (int k = 0; k < n[2]; ++k)
  {
    const std::string instance = root + "3." + std::to_string(k + 1);
    std::string meta;
    PutElement(meta, 0x0002, 0x0001, "OB", std::string("\0\1", 2));
    PutElement(meta, 0x0002, 0x0002, "UI", "1.2.840.10008.5.1.4.1.1.2"); // CT Image Storage
    PutElement(meta, 0x0002, 0x0003, "UI", instance);
    PutElement(meta, 0x0002, 0x0010, "UI", "1.2.840.10008.1.2.1"); // explicit VR LE
    PutElement(meta, 0x0002, 0x0012, "UI", root + "0");
    std::string groupLength;
    PutElement(groupLength, 0x0002, 0x0000, "UL",
      std::string{ static_cast<char>(meta.size() & 0xff), static_cast<char>((meta.size() >> 8) & 0xff), 0, 0 });
    std::string data;
    PutElement(data, 0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.2");
    PutElement(data, 0x0008, 0x0018, "UI", instance);
    PutElement(data, 0x0008, 0x0060, "CS", "CT");
    PutElement(data, 0x0010, 0x0010, "PN", "Blob^Test");
    PutElement(data, 0x0018, 0x0050, "DS", decimal(sp[2]));
    PutElement(data, 0x0020, 0x000D, "UI", root + "1");
    PutElement(data, 0x0020, 0x000E, "UI", root + "2");
    PutElement(data, 0x0020, 0x0013, "IS", std::to_string(k + 1));
    PutElement(data, 0x0020, 0x0032, "DS", "0\\0\\" + decimal(k * sp[2]));
    PutElement(data, 0x0020, 0x0037, "DS", "1\\0\\0\\0\\1\\0");
    PutElement(data, 0x0020, 0x1041, "DS", decimal(k * sp[2]));
    PutElement(data, 0x0028, 0x0002, "US", US(1));
    PutElement(data, 0x0028, 0x0004, "CS", "MONOCHROME2");
    PutElement(data, 0x0028, 0x0010, "US", US(static_cast<std::uint16_t>(n[1]))); // rows
    PutElement(data, 0x0028, 0x0011, "US", US(static_cast<std::uint16_t>(n[0]))); // columns
    PutElement(data, 0x0028, 0x0030, "DS", decimal(sp[1]) + "\\" + decimal(sp[0]));
    PutElement(data, 0x0028, 0x0100, "US", US(16));
    PutElement(data, 0x0028, 0x0101, "US", US(16));
    PutElement(data, 0x0028, 0x0102, "US", US(15));
    PutElement(data, 0x0028, 0x0103, "US", US(0)); // unsigned
    std::string pixels;
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i)
      {
        // vtkDICOMImageReader turns the rows upside down (VTK's first row is the image's
        // bottom) and orders these files by decreasing position (found with a marked
        // voxel): written so, it gives back exactly the volume's voxels.
        pixels += US(voxels[i + n[0] * ((n[1] - 1 - j) + static_cast<std::size_t>(n[1]) * (n[2] - 1 - k))]);
      }
    }
    PutElement(data, 0x7FE0, 0x0010, "OW", pixels);
    char name[32];
    std::snprintf(name, sizeof name, "/slice-%02d.dcm", k + 1);
    std::ofstream out(dir + name, std::ios::binary);
    out << std::string(128, '\0') << "DICM" << groupLength << meta << data;
    if (!out.flush())
    {
      return false;
    }
  }
  return true;
}
}

int main(int argc, char* argv[])
{
  if (argc != 2)
  {
    std::cerr << "usage: volumeoptics-render-make-test-volume DIR\n";
    return 1;
  }
  const std::string dir = argv[1];
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
  {
    std::cerr << "cannot make directory " << dir << "\n";
    return 1;
  }
  const int n[3] = { 20, 16, 12 };
  const double sp[3] = { 0.5, 0.75, 1.0 };
  const double c[3] = { 0.5 * (n[0] - 1) * sp[0], 0.5 * (n[1] - 1) * sp[1], 0.5 * (n[2] - 1) * sp[2] };
  vtkNew<vtkImageData> image;
  image->SetDimensions(n[0], n[1], n[2]);
  image->SetSpacing(sp[0], sp[1], sp[2]);
  vtkNew<vtkFloatArray> density;
  density->SetName("density");
  density->SetNumberOfTuples(static_cast<vtkIdType>(n[0]) * n[1] * n[2]);
  vtkNew<vtkFloatArray> gradient;
  gradient->SetName("gradient");
  gradient->SetNumberOfComponents(3);
  gradient->SetNumberOfTuples(density->GetNumberOfTuples());
  std::vector<std::uint16_t> raw;
  for (int k = 0; k < n[2]; ++k)
  {
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i)
      {
        const double d[3] = { i * sp[0] - c[0], j * sp[1] - c[1], k * sp[2] - c[2] };
        const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        const double v = std::round(1000.0 * std::exp(-r2 / 8.0));
        const vtkIdType id = i + n[0] * (j + static_cast<vtkIdType>(n[1]) * k);
        density->SetValue(id, static_cast<float>(v));
        for (int a = 0; a < 3; ++a)
        {
          gradient->SetComponent(id, a, -v * d[a] / 4.0);
        }
        raw.push_back(static_cast<std::uint16_t>(v));
      }
    }
  }
  image->GetPointData()->SetScalars(density);
  image->GetPointData()->AddArray(gradient);
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->SetInputData(image);
  writer->SetFileName((dir + "/blob.vti").c_str());
  if (!writer->Write())
  {
    std::cerr << "cannot write " << dir << "/blob.vti\n";
    return 1;
  }
  std::ofstream le(dir + "/blob.raw", std::ios::binary), be(dir + "/blob-be.raw", std::ios::binary);
  le << std::string(12, 'H');
  for (std::uint16_t v : raw)
  {
    le.put(static_cast<char>(v & 0xff)).put(static_cast<char>(v >> 8));
    be.put(static_cast<char>(v >> 8)).put(static_cast<char>(v & 0xff));
  }
  if (!le.flush() || !be.flush())
  {
    std::cerr << "cannot write the raw files in " << dir << "\n";
    return 1;
  }

  vtkNew<vtkMetaImageWriter> meta;
  meta->SetInputData(image);
  meta->SetFileName((dir + "/blob.mha").c_str());
  meta->SetCompression(false);
  meta->Write();
  vtkNew<vtkNIFTIImageWriter> nifti;
  nifti->SetInputData(image);
  nifti->SetFileName((dir + "/blob.nii.gz").c_str());
  nifti->Write();

  // Little-endian float32 voxels, x fastest (this is a little-endian host: x86-64).
  const std::string voxels(reinterpret_cast<const char*>(density->GetPointer(0)),
    sizeof(float) * static_cast<std::size_t>(density->GetNumberOfTuples()));
  std::ofstream nrrd(dir + "/blob.nrrd", std::ios::binary);
  nrrd << "NRRD0004\ntype: float\ndimension: 3\nsizes: " << n[0] << " " << n[1] << " " << n[2]
       << "\nspacings: " << sp[0] << " " << sp[1] << " " << sp[2]
       << "\nendian: little\nencoding: raw\n\n"
       << voxels;
  // MRC-2014: NX NY NZ, MODE 2 (float32), start 0, grid MX MY MZ = N, cell lengths
  // = spacing * N, angles 90, axes 1 2 3, "MAP " and the little-endian stamp.
  char header[1024] = {};
  auto putInt = [&](int offset, std::int32_t v) { std::memcpy(header + offset, &v, 4); };
  auto putFloat = [&](int offset, float v) { std::memcpy(header + offset, &v, 4); };
  for (int a = 0; a < 3; ++a)
  {
    putInt(4 * a, n[a]);
    putInt(28 + 4 * a, n[a]);
    putFloat(40 + 4 * a, static_cast<float>(sp[a] * n[a]));
    putFloat(52 + 4 * a, 90.0f);
    putInt(64 + 4 * a, a + 1);
  }
  putInt(12, 2);
  std::memcpy(header + 208, "MAP ", 4);
  header[212] = 0x44;
  header[213] = 0x44;
  std::ofstream mrc(dir + "/blob.mrc", std::ios::binary);
  mrc.write(header, sizeof(header));
  mrc << voxels;
  if (meta->GetErrorCode() != 0 || nifti->GetErrorCode() != 0 || !nrrd.flush() || !mrc.flush())
  {
    std::cerr << "cannot write the .mha, .nii.gz, .nrrd or .mrc file in " << dir << "\n";
    return 1;
  }
  if (!WriteDicom(dir + "/blob-dicom", n, sp, raw))
  {
    std::cerr << "cannot write the DICOM series in " << dir << "/blob-dicom\n";
    return 1;
  }
  return 0;
}
