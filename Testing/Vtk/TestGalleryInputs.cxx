// The gallery's inputs (issue 13): vtkOpenDXReader round-trips .dx files this test writes
// (ASCII and binary, both byte orders, permuted and reversed axes, vectors, cell data) to
// exact values and positions, and refuses malformed files with a message and an empty
// output; vtkTornadoSource against Crawfis' formula evaluated independently here.
#include "VtkTestUtilities.h"
#include "vtkOpenDXReader.h"
#include "vtkTornadoSource.h"

#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace vo_vtk_test;

namespace
{
/// A scratch file name under the test's working directory, unique per test.
std::string ScratchFile(const std::string& name)
{
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string("gallery-") + info->name() + "-" + name;
}

void WriteFile(const std::string& path, const std::string& contents)
{
  std::ofstream out(path, std::ios::binary);
  out << contents;
}

/// Big- or little-endian bytes of a value.
template <typename T>
std::string Bytes(T value, bool bigEndian)
{
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  const bool nativeBig = first == 0;
  std::string s(sizeof(T), '\0');
  for (std::size_t i = 0; i < sizeof(T); ++i)
  {
    s[i] = static_cast<char>(nativeBig == bigEndian ? b[i] : b[sizeof(T) - 1 - i]);
  }
  return s;
}

/// A float value for DX index (i0, i1, i2) that no other index shares and whose
/// decimal form with 9 significant digits reads back to the same float.
float ValueAt(int i0, int i1, int i2, int c = 0)
{
  return static_cast<float>(std::sin(1.0 + i0 + 7.0 * i1 + 53.0 * i2 + 0.25 * c) * 1000.0);
}

std::string Float9(float v)
{
  char s[32];
  std::snprintf(s, sizeof s, "%.9g", static_cast<double>(v));
  return s;
}

struct ReadResult
{
  vtkSmartPointer<vtkImageData> Image;
  std::string Messages;
  std::size_t MessageCount = 0;
};

ReadResult Read(const std::string& path, const char* fieldName = nullptr)
{
  vtkNew<vtkOpenDXReader> reader;
  MessageLog log(reader);
  reader->SetFileName(path.c_str());
  reader->SetFieldName(fieldName);
  reader->Update();
  ReadResult r;
  r.Image = vtkSmartPointer<vtkImageData>::New();
  r.Image->ShallowCopy(reader->GetOutput());
  r.Messages = log.All();
  r.MessageCount = log.Count();
  return r;
}

/// Checks every point of `image` against a grid of counts n (DX order, last fastest),
/// origin o and deltas d (3 world components each): the output point that holds DX item
/// (i0, i1, i2) lies exactly at o + i0 d0 + i1 d1 + i2 d2 and holds ValueAt(i0, i1, i2, c).
void ExpectGrid(vtkImageData* image, const int n[3], const double o[3], const double d[3][3],
  int components, bool cellData = false)
{
  vtkDataArray* a = cellData ? image->GetCellData()->GetScalars() : image->GetPointData()->GetScalars();
  ASSERT_NE(a, nullptr);
  ASSERT_EQ(a->GetNumberOfComponents(), components);
  int m[3];
  for (int p = 0; p < 3; ++p)
  {
    m[p] = cellData ? std::max(1, n[p] - 1) : n[p];
  }
  ASSERT_EQ(a->GetNumberOfTuples(), static_cast<vtkIdType>(m[0]) * m[1] * m[2]);
  for (int i0 = 0; i0 < m[0]; ++i0)
  {
    for (int i1 = 0; i1 < m[1]; ++i1)
    {
      for (int i2 = 0; i2 < m[2]; ++i2)
      {
        // The DX position of the item (a cell's: of its first corner).
        double x[3];
        for (int a3 = 0; a3 < 3; ++a3)
        {
          x[a3] = o[a3] + i0 * d[0][a3] + i1 * d[1][a3] + i2 * d[2][a3];
        }
        // Which output point is there: the reader's spacing and origin must place one
        // exactly (the test's numbers are binary fractions, so no rounding occurs).
        vtkIdType id;
        if (cellData)
        {
          // The cell spans x to x + d0 + d1 + d2 (the deltas of axes with one point
          // only do not count): find the output cell that holds its centre.
          double centre[3];
          for (int a3 = 0; a3 < 3; ++a3)
          {
            centre[a3] = x[a3];
            for (int p = 0; p < 3; ++p)
            {
              centre[a3] += n[p] > 1 ? 0.5 * d[p][a3] : 0;
            }
          }
          int ijk[3];
          double pc[3];
          ASSERT_EQ(image->ComputeStructuredCoordinates(centre, ijk, pc), 1);
          for (int a3 = 0; a3 < 3; ++a3)
          {
            ASSERT_EQ(pc[a3], image->GetDimensions()[a3] > 1 ? 0.5 : 0.0); // the exact centre
          }
          id = image->ComputeCellId(ijk);
        }
        else
        {
          id = image->FindPoint(x);
          ASSERT_GE(id, 0);
          double p[3];
          image->GetPoint(id, p);
          for (int a3 = 0; a3 < 3; ++a3)
          {
            ASSERT_EQ(p[a3], x[a3]) << "item (" << i0 << "," << i1 << "," << i2 << ")";
          }
        }
        for (int c = 0; c < components; ++c)
        {
          ASSERT_EQ(a->GetComponent(id, c), ValueAt(i0, i1, i2, c))
            << "item (" << i0 << "," << i1 << "," << i2 << "), component " << c;
        }
      }
    }
  }
}

/// An ASCII file: a field named "density" on counts n, origin o, deltas d.
std::string AsciiFile(const int n[3], const double o[3], const double d[3][3], int components = 1)
{
  std::ostringstream s;
  s << "# an ASCII test field\n"
    << "object 1 class gridpositions counts " << n[0] << " " << n[1] << " " << n[2] << "\n"
    << "origin " << o[0] << " " << o[1] << " " << o[2] << "\n";
  for (int p = 0; p < 3; ++p)
  {
    s << "delta " << d[p][0] << " " << d[p][1] << " " << d[p][2] << "\n";
  }
  s << "object 2 class gridconnections counts " << n[0] << " " << n[1] << " " << n[2] << "\n"
    << "object 3 class array type float rank " << (components > 1 ? 1 : 0);
  if (components > 1)
  {
    s << " shape " << components;
  }
  s << " items " << n[0] * n[1] * n[2] << " data follows\n";
  int column = 0;
  for (int i0 = 0; i0 < n[0]; ++i0)
  {
    for (int i1 = 0; i1 < n[1]; ++i1)
    {
      for (int i2 = 0; i2 < n[2]; ++i2)
      {
        for (int c = 0; c < components; ++c)
        {
          s << Float9(ValueAt(i0, i1, i2, c)) << (++column % 5 == 0 ? "\n" : "  ");
        }
      }
    }
  }
  s << "\nattribute \"dep\" string \"positions\"\n"
    << "object \"density\" class field\n"
    << "component \"positions\" value 1\ncomponent \"connections\" value 2\n"
    << "component \"data\" value 3\n";
  return s.str();
}

/// A binary file as OpenDX's samples are: header, `end`, then the values at offset 0.
std::string BinaryFile(const int n[3], const double o[3], const double d[3][3], bool bigEndian,
  bool cellData = false)
{
  int m[3];
  for (int p = 0; p < 3; ++p)
  {
    m[p] = cellData ? std::max(1, n[p] - 1) : n[p];
  }
  std::ostringstream s;
  s << "object 1 class array type float rank 0 items " << m[0] * m[1] * m[2] << " "
    << (bigEndian ? "msb" : "lsb") << " ieee data 0\n"
    << "attribute \"dep\" string \"" << (cellData ? "connections" : "positions") << "\"\n"
    << "object 2 class gridconnections counts " << n[0] << " " << n[1] << " " << n[2] << "\n"
    << "attribute \"element type\" string \"cubes\"\n"
    << "object 3 class gridpositions counts " << n[0] << " " << n[1] << " " << n[2] << "\n"
    << "origin " << o[0] << " " << o[1] << " " << o[2] << "\n";
  for (int p = 0; p < 3; ++p)
  {
    s << "delta " << d[p][0] << " " << d[p][1] << " " << d[p][2] << "\n";
  }
  s << "object \"cloud\" class field\ncomponent \"data\" value 1\n"
    << "component \"connections\" value 2\ncomponent \"positions\" value 3\n#\nend\n";
  for (int i0 = 0; i0 < m[0]; ++i0)
  {
    for (int i1 = 0; i1 < m[1]; ++i1)
    {
      for (int i2 = 0; i2 < m[2]; ++i2)
      {
        s << Bytes(ValueAt(i0, i1, i2), bigEndian);
      }
    }
  }
  return s.str();
}
}

TEST(OpenDXReader, AsciiRoundTripAxisAligned)
{
  const int n[3] = { 5, 4, 3 };
  const double o[3] = { -1.5, 2, 0.25 };
  const double d[3][3] = { { 0.5, 0, 0 }, { 0, 0.25, 0 }, { 0, 0, 2 } };
  const std::string path = ScratchFile("a.dx");
  WriteFile(path, AsciiFile(n, o, d));
  const ReadResult r = Read(path);
  EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
  int dims[3];
  r.Image->GetDimensions(dims);
  // DX axis 0 (slowest in the file) is x: the output is x fastest with 5 points along x.
  EXPECT_EQ(dims[0], 5);
  EXPECT_EQ(dims[1], 4);
  EXPECT_EQ(dims[2], 3);
  EXPECT_STREQ(r.Image->GetPointData()->GetScalars()->GetName(), "density");
  EXPECT_EQ(r.Image->GetPointData()->GetScalars()->GetDataType(), VTK_FLOAT);
  ExpectGrid(r.Image, n, o, d, 1);
  EXPECT_EQ(vtkOpenDXReader::CanReadFile(path.c_str()), 1);
}

TEST(OpenDXReader, AsciiVectorsAndReversedAxis)
{
  const int n[3] = { 3, 4, 2 };
  const double o[3] = { 4, 0, 1 };
  const double d[3][3] = { { -1, 0, 0 }, { 0, 0.5, 0 }, { 0, 0, 0.125 } };
  const std::string path = ScratchFile("v.dx");
  WriteFile(path, AsciiFile(n, o, d, 3));
  const ReadResult r = Read(path);
  EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
  double origin[3], spacing[3];
  r.Image->GetOrigin(origin);
  r.Image->GetSpacing(spacing);
  EXPECT_EQ(origin[0], 2.0); // 4 + 2 * (-1): the smallest x
  EXPECT_EQ(spacing[0], 1.0);
  ExpectGrid(r.Image, n, o, d, 3);
}

TEST(OpenDXReader, BinaryBothByteOrdersPermutedAxes)
{
  // As cloudwater.dx: the second delta along z, the third along y.
  const int n[3] = { 6, 5, 3 };
  const double o[3] = { 0, 0, 0 };
  const double d[3][3] = { { 4096, 0, 0 }, { 0, 0, 4160 }, { 0, 2208, 0 } };
  for (const bool big : { true, false })
  {
    SCOPED_TRACE(big ? "msb" : "lsb");
    const std::string path = ScratchFile(big ? "msb.dx" : "lsb.dx");
    WriteFile(path, BinaryFile(n, o, d, big));
    const ReadResult r = Read(path);
    EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
    int dims[3];
    r.Image->GetDimensions(dims);
    EXPECT_EQ(dims[0], 6);
    EXPECT_EQ(dims[1], 3); // y: DX axis 2
    EXPECT_EQ(dims[2], 5); // z: DX axis 1
    double spacing[3];
    r.Image->GetSpacing(spacing);
    EXPECT_EQ(spacing[1], 2208.0);
    EXPECT_EQ(spacing[2], 4160.0);
    ExpectGrid(r.Image, n, o, d, 1);
  }
}

TEST(OpenDXReader, BinaryCellData)
{
  const int n[3] = { 4, 3, 3 };
  const double o[3] = { 1, 1, 1 };
  const double d[3][3] = { { 0.5, 0, 0 }, { 0, 0.5, 0 }, { 0, 0, -0.5 } };
  const std::string path = ScratchFile("cells.dx");
  WriteFile(path, BinaryFile(n, o, d, true, true));
  const ReadResult r = Read(path);
  EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
  EXPECT_EQ(r.Image->GetPointData()->GetScalars(), nullptr);
  ExpectGrid(r.Image, n, o, d, 1, true);
}

TEST(OpenDXReader, BinaryFollowsAndTypes)
{
  // `data follows` with raw bytes on the next line; int16 and float64 values, no field
  // object (one array and one gridpositions).
  struct Case
  {
    const char* Type;
    int VtkType;
  };
  for (const Case c : { Case{ "short", VTK_SHORT }, Case{ "double", VTK_DOUBLE } })
  {
    SCOPED_TRACE(c.Type);
    std::string s = "object 1 class gridpositions counts 2 3\norigin 0 0\ndelta 1 0\ndelta 0 1\n"
                    "object 2 class array type ";
    s += c.Type;
    s += " rank 0 items 6 lsb binary data follows\n";
    for (int i = 0; i < 6; ++i)
    {
      const int v = (i * 37) % 11 - 5;
      s += c.VtkType == VTK_SHORT ? Bytes(static_cast<std::int16_t>(v), false)
                                  : Bytes(static_cast<double>(v) + 0.125, false);
    }
    s += "\nattribute \"dep\" string \"positions\"\n";
    const std::string path = ScratchFile(std::string(c.Type) + ".dx");
    WriteFile(path, s);
    const ReadResult r = Read(path);
    EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
    vtkDataArray* a = r.Image->GetPointData()->GetScalars();
    ASSERT_NE(a, nullptr);
    EXPECT_EQ(a->GetDataType(), c.VtkType);
    int dims[3];
    r.Image->GetDimensions(dims);
    EXPECT_EQ(dims[0], 2);
    EXPECT_EQ(dims[1], 3);
    EXPECT_EQ(dims[2], 1);
    for (int i0 = 0; i0 < 2; ++i0)
    {
      for (int i1 = 0; i1 < 3; ++i1)
      {
        const int v = ((i0 * 3 + i1) * 37) % 11 - 5;
        EXPECT_EQ(a->GetComponent(i0 + 2 * i1, 0), c.VtkType == VTK_SHORT ? v : v + 0.125);
      }
    }
  }
}

TEST(OpenDXReader, FieldByName)
{
  const int n[3] = { 2, 2, 2 };
  const double o[3] = { 0, 0, 0 };
  const double d[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  std::string s = AsciiFile(n, o, d);
  s += "object 4 class array items 8 data follows\n1 2 3 4 5 6 7 8\n"
       "object \"second\" class field\ncomponent \"positions\" value 1\n"
       "component \"data\" value 4\n";
  const std::string path = ScratchFile("two.dx");
  WriteFile(path, s);
  ReadResult r = Read(path, "second");
  EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
  EXPECT_STREQ(r.Image->GetPointData()->GetScalars()->GetName(), "second");
  // Item (i0, i1, i2) = 1 + 4 i0 + 2 i1 + i2 lies at VTK point i0 + 2 i1 + 4 i2.
  EXPECT_EQ(r.Image->GetPointData()->GetScalars()->GetComponent(1, 0), 5.0);
  EXPECT_EQ(r.Image->GetPointData()->GetScalars()->GetComponent(4, 0), 2.0);
  r = Read(path);
  EXPECT_STREQ(r.Image->GetPointData()->GetScalars()->GetName(), "density"); // the first
  r = Read(path, "third");
  EXPECT_EQ(r.Image->GetNumberOfPoints(), 0);
  EXPECT_NE(r.Messages.find("no field named \"third\" (the file has \"density\", \"second\")"),
    std::string::npos)
    << r.Messages;
}

TEST(OpenDXReader, MalformedFilesAreRefusedWithAMessage)
{
  const int n[3] = { 3, 2, 2 };
  const double o[3] = { 0, 0, 0 };
  const double d[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  const std::string good = BinaryFile(n, o, d, true);
  const std::string ascii = AsciiFile(n, o, d);
  auto replace = [](std::string s, const std::string& from, const std::string& to)
  {
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? s : s.replace(at, from.size(), to);
  };
  struct Case
  {
    std::string Name, Contents, Expected;
  };
  const std::vector<Case> cases = {
    { "empty", "", "no field object" },
    { "truncated binary", good.substr(0, good.size() - 3), "the file ends inside the binary data" },
    { "item count", replace(good, "items 12", "items 13"), "the array has 13 items, the grid 12 points" },
    { "huge item count", replace(good, "items 12", "items 99999999999999"), "items" },
    { "counts mismatch", replace(good, "gridconnections counts 3 2 2", "gridconnections counts 3 2 3"),
      "the gridconnections counts differ" },
    { "oblique", replace(good, "delta 0 1 0", "delta 0.5 1 0"), "oblique" },
    { "same axis", replace(good, "delta 0 1 0", "delta 0 0 1"), "two deltas lie along the same axis" },
    { "unknown class", replace(good, "class gridconnections", "class regulararray"),
      "object class 'regulararray' is not supported" },
    { "external data", replace(good, "data 0", "data file other.bin,0"), "another file" },
    { "bad type", replace(good, "type float", "type quaternion"), "type 'quaternion' is not supported" },
    { "no end", good.substr(0, good.find("#\nend\n")), "but no 'end' line" },
    { "unterminated quote", replace(good, "\"cubes\"", "\"cubes"), "unterminated quoted string" },
    { "not a number", replace(ascii, Float9(ValueAt(1, 0, 1)), "1.2.3"), "is not a finite number" },
    { "short ascii", ascii.substr(0, ascii.find("data follows") + 13) + "1 2 3\n",
      "the file ends inside the data" },
    { "garbage", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), "not an OpenDX header keyword" },
    { "missing deltas", replace(good, "delta 0 0 1\n", ""), "2 deltas for 3 counts" },
    { "bad dep", replace(good, "\"positions\"", "\"faces\""), "dep \"faces\" is not supported" },
  };
  for (const Case& c : cases)
  {
    SCOPED_TRACE(c.Name);
    const std::string path = ScratchFile("bad.dx");
    WriteFile(path, c.Contents);
    const ReadResult r = Read(path);
    EXPECT_EQ(r.Image->GetNumberOfPoints(), 0);
    EXPECT_NE(r.Messages.find(c.Expected), std::string::npos) << r.Messages;
    EXPECT_NE(r.Messages.find(path), std::string::npos) << "the message names the file";
  }
  const ReadResult missing = Read(ScratchFile("does-not-exist.dx"));
  EXPECT_EQ(missing.Image->GetNumberOfPoints(), 0);
  EXPECT_NE(missing.Messages.find("Cannot open"), std::string::npos) << missing.Messages;
  EXPECT_EQ(vtkOpenDXReader::CanReadFile(ScratchFile("does-not-exist.dx").c_str()), 0);
}

TEST(OpenDXReader, CorruptedFilesNeverCrash)
{
  // Fixed-seed corruption of a valid binary and a valid ASCII file: overwritten bytes and
  // truncation. Each read either succeeds with a consistent image or reports an error and
  // gives an empty output.
  const int n[3] = { 4, 3, 2 };
  const double o[3] = { 0, 0, 0 };
  const double d[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  const std::string sources[2] = { BinaryFile(n, o, d, false), AsciiFile(n, o, d) };
  std::mt19937 rng(20261219);
  int refused = 0, read = 0;
  for (int trial = 0; trial < 300; ++trial)
  {
    std::string s = sources[trial % 2];
    std::uniform_int_distribution<std::size_t> at(0, s.size() - 1);
    const int edits = 1 + trial % 4;
    for (int e = 0; e < edits; ++e)
    {
      s[at(rng)] = static_cast<char>(rng() & 0xff);
    }
    if (trial % 5 == 0)
    {
      s.resize(at(rng));
    }
    const std::string path = ScratchFile("fuzz.dx");
    WriteFile(path, s);
    const ReadResult r = Read(path);
    vtkDataArray* a = r.Image->GetPointData()->GetScalars();
    if (!a)
    {
      a = r.Image->GetCellData()->GetScalars();
    }
    if (r.Image->GetNumberOfPoints() == 0)
    {
      ++refused;
      EXPECT_GE(r.MessageCount, 1u) << "trial " << trial << ": empty output without a message";
    }
    else
    {
      ++read;
      ASSERT_NE(a, nullptr) << "trial " << trial;
      EXPECT_TRUE(a->GetNumberOfTuples() == r.Image->GetNumberOfPoints() ||
        a->GetNumberOfTuples() == r.Image->GetNumberOfCells())
        << "trial " << trial;
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_GT(read, 0); // a byte in the data section changes a value only
}

namespace
{
/// Crawfis' tornado at (x, y, z), time t, written from the published formula a second
/// time and in another form (polar offsets, std::hypot, the branches spelled out), so
/// that a slip in either version shows as a difference.
void TornadoReference(double x, double y, double z, double t, double v[3], double& branchMargin)
{
  const double kPi = 3.14159265358979323846;
  const double cx = 0.5 + 0.1 * std::cos(0.04 * t + 10 * z - kPi / 2); // = 0.5 + 0.1 sin(...)
  const double cy = 0.5 + 0.1 * std::cos(0.03 * t + 3 * z);
  const double radius = 0.1 + z * (0.4 * z + 0.1 * std::sin(8 * z));
  const double damping = 0.2 + 0.1 * z;
  const double ex = x - cx, ey = y - cy;
  const double dist = std::hypot(ex, ey);
  const double off = std::fabs(dist - radius);
  branchMargin = std::fabs(off - damping);
  const double factor = off <= damping ? 1.0 : 0.8 - off;
  double updraft = 0.01 - 0.1 * dist * z;
  if (updraft < 0)
  {
    updraft = 0;
  }
  const double q = std::hypot(dist, updraft);
  const double scale = factor * (radius + damping - q) / ((q + 1e-11) * (1 + z));
  v[0] = 0.1 * ex + scale * ey;
  v[1] = 0.1 * ey - scale * ex;
  v[2] = updraft * scale;
}
}

TEST(TornadoSource, MatchesTheFormulaAtEveryPoint)
{
  vtkNew<vtkTornadoSource> source;
  source->SetDimensions(17, 13, 11);
  source->SetTime(25);
  source->Update();
  vtkImageData* out = source->GetOutput();
  int dims[3];
  out->GetDimensions(dims);
  EXPECT_EQ(dims[0], 17);
  EXPECT_EQ(dims[1], 13);
  EXPECT_EQ(dims[2], 11);
  double spacing[3], origin[3];
  out->GetSpacing(spacing);
  out->GetOrigin(origin);
  EXPECT_EQ(spacing[0], 1.0 / 16);
  EXPECT_EQ(spacing[1], 1.0 / 12);
  EXPECT_EQ(spacing[2], 1.0 / 10);
  EXPECT_EQ(origin[0], 0.0);
  vtkDataArray* velocity = out->GetPointData()->GetVectors();
  vtkDataArray* magnitude = out->GetPointData()->GetScalars();
  ASSERT_NE(velocity, nullptr);
  ASSERT_NE(magnitude, nullptr);
  EXPECT_STREQ(velocity->GetName(), "Velocity");
  EXPECT_STREQ(magnitude->GetName(), "VelocityMagnitude");
  double largest = 0;
  int compared = 0;
  for (vtkIdType id = 0; id < out->GetNumberOfPoints(); ++id)
  {
    const int i = static_cast<int>(id % 17), j = static_cast<int>(id / 17 % 13),
              k = static_cast<int>(id / (17 * 13));
    double v[3], margin;
    TornadoReference(i / 16.0, j / 12.0, k / 10.0, 25, v, margin);
    if (margin < 1e-9)
    {
      continue; // on the formula's discontinuity the two evaluations may take either side
    }
    ++compared;
    // Both evaluate in double (differences ~1e-15 relative, amplified at most by the
    // 1/(q + 1e-11) factor's conditioning: far below float's), then store as float:
    // rounding to nearest errs by at most 2^-24 relative.
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_NEAR(velocity->GetComponent(id, c), v[c], std::fabs(v[c]) * 0x1p-24 + 1e-12)
        << "point (" << i << "," << j << "," << k << ") component " << c;
    }
    const double m = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    EXPECT_NEAR(magnitude->GetComponent(id, 0), m, m * 0x1p-24 + 1e-12);
    largest = std::max(largest, m);
  }
  EXPECT_GT(compared, 17 * 13 * 11 - 10);
  EXPECT_GT(largest, 0.1); // a real field, not zeros
}

TEST(TornadoSource, FormulaAtHandPickedPoints)
{
  // On the funnel's centre line at z = 0 (x = xc, y = yc): d = 0, z0 = 0.01, q = 0.01,
  // s = 1 (|r - d| = 0.1 <= r2 = 0.2), scale = (0.1 + 0.2 - 0.01) / (0.01 + 1e-11):
  // only the updraft is left, v = (0, 0, 0.01 * scale).
  double v[3];
  const double xc = 0.5, yc = 0.5 + 0.1; // sin(0) = 0, cos(0) = 1 at t = 0, z = 0
  vtkTornadoSource::EvaluateVelocity(xc, yc, 0, 0, v);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[1], 0.0);
  // About ten roundings of 2^-53 relative each on a value of 0.29: below 1e-15; 1e-14
  // leaves room for the libm's sin/cos (correct to an ulp or so).
  EXPECT_NEAR(v[2], 0.01 * 0.29 / (0.01 + 1e-11), 1e-14);
  // At (0, 0, 1), t = 0, every quantity by hand and the reference agree.
  double ref[3], margin;
  vtkTornadoSource::EvaluateVelocity(0, 0, 1, 0, v);
  TornadoReference(0, 0, 1, 0, ref, margin);
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_NEAR(v[c], ref[c], 1e-14);
  }
}

TEST(TornadoSource, SubExtentEqualsWholeAndTimeTurnsTheField)
{
  vtkNew<vtkTornadoSource> whole;
  whole->SetDimensions(12, 10, 9);
  whole->Update();
  vtkNew<vtkTornadoSource> part;
  part->SetDimensions(12, 10, 9);
  const int sub[6] = { 3, 8, 2, 9, 4, 6 };
  part->UpdateExtent(sub);
  vtkImageData* p = part->GetOutput();
  int extent[6];
  p->GetExtent(extent);
  for (int a = 0; a < 6; ++a)
  {
    EXPECT_EQ(extent[a], sub[a]);
  }
  for (int k = sub[4]; k <= sub[5]; ++k)
  {
    for (int j = sub[2]; j <= sub[3]; ++j)
    {
      for (int i = sub[0]; i <= sub[1]; ++i)
      {
        int ijk[3] = { i, j, k };
        const vtkIdType a = whole->GetOutput()->ComputePointId(ijk);
        const vtkIdType b = p->ComputePointId(ijk);
        EXPECT_EQ(whole->GetOutput()->GetPointData()->GetScalars()->GetComponent(a, 0),
          p->GetPointData()->GetScalars()->GetComponent(b, 0));
      }
    }
  }
  vtkNew<vtkTornadoSource> later;
  later->SetDimensions(12, 10, 9);
  later->SetTime(40);
  later->Update();
  double difference = 0;
  for (vtkIdType id = 0; id < later->GetOutput()->GetNumberOfPoints(); ++id)
  {
    difference = std::max(difference,
      std::fabs(later->GetOutput()->GetPointData()->GetScalars()->GetComponent(id, 0) -
        whole->GetOutput()->GetPointData()->GetScalars()->GetComponent(id, 0)));
  }
  EXPECT_GT(difference, 0.01);
}

TEST(TornadoSource, TooFewPointsIsAnError)
{
  vtkNew<vtkTornadoSource> source;
  MessageLog log(source);
  source->SetDimensions(1, 8, 8);
  source->Update();
  EXPECT_EQ(source->GetOutput()->GetNumberOfPoints(), 0);
  EXPECT_TRUE(log.Has("must be at least 2 along each axis")) << log.All();
}

namespace
{
/// The gallery's data directory: $VOLUMEOPTICS_DATA_DIR, else <repo>/data.
std::string GalleryDataDirectory()
{
  const char* env = std::getenv("VOLUMEOPTICS_DATA_DIR");
  return env && *env ? std::string(env) : std::string(VOLUMEOPTICS_SOURCE_DIR) + "/data";
}

std::string Slurp(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}

TEST(OpenDXReader, OpenDXSampleFilesWhenFetched)
{
  // The two OpenDX samples of the gallery (scripts/fetch-data.sh), against values taken
  // from the files here by hand-written decoding: cloudwater.dx (binary, big-endian, the
  // second delta along z) and watermolecule.dx (ASCII, `component "data" 1`).
  const std::string dir = GalleryDataDirectory() + "/storm";
  const std::string cloud = dir + "/cloudwater.dx", water = dir + "/watermolecule.dx";
  if (!std::ifstream(cloud).good() || !std::ifstream(water).good())
  {
    GTEST_SKIP() << "no " << cloud << " / " << water
                 << ": run scripts/fetch-data.sh (or set VOLUMEOPTICS_DATA_DIR)";
  }
  {
    const ReadResult r = Read(cloud);
    EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
    int dims[3];
    r.Image->GetDimensions(dims);
    EXPECT_EQ(dims[0], 25);
    EXPECT_EQ(dims[1], 8);  // the file's third axis, delta along y (height)
    EXPECT_EQ(dims[2], 14); // the file's second axis, delta along z
    double spacing[3];
    r.Image->GetSpacing(spacing);
    EXPECT_EQ(spacing[0], 4166.667);
    EXPECT_EQ(spacing[1], 2214.286);
    EXPECT_EQ(spacing[2], 4153.846);
    const std::string bytes = Slurp(cloud);
    const std::size_t data = bytes.find("\nend\n") + 5; // `data 0`: right after `end`
    ASSERT_EQ(bytes.size() - data, 2800u * 4);
    vtkDataArray* a = r.Image->GetPointData()->GetScalars();
    ASSERT_NE(a, nullptr);
    EXPECT_STREQ(a->GetName(), "cloudwater");
    for (int item = 0; item < 2800; ++item)
    {
      const unsigned char* b = reinterpret_cast<const unsigned char*>(bytes.data()) + data + 4 * item;
      const std::uint32_t bits = (std::uint32_t(b[0]) << 24) | (std::uint32_t(b[1]) << 16) |
        (std::uint32_t(b[2]) << 8) | std::uint32_t(b[3]);
      float v;
      std::memcpy(&v, &bits, 4);
      const int i0 = item / (14 * 8), i1 = item / 8 % 14, i2 = item % 8;
      ASSERT_EQ(a->GetComponent(i0 + 25 * (i2 + 8 * i1), 0), v) << "item " << item;
    }
  }
  {
    const ReadResult r = Read(water);
    EXPECT_EQ(r.MessageCount, 0u) << r.Messages;
    int dims[3];
    r.Image->GetDimensions(dims);
    EXPECT_EQ(dims[0], 40);
    EXPECT_EQ(dims[1], 60);
    EXPECT_EQ(dims[2], 20);
    double origin[3];
    r.Image->GetOrigin(origin);
    EXPECT_EQ(origin[0], -1.0);
    EXPECT_EQ(origin[1], -3.0);
    EXPECT_EQ(origin[2], -2.0);
    const std::string text = Slurp(water);
    const std::size_t start = text.find("data follows");
    ASSERT_NE(start, std::string::npos);
    std::istringstream numbers(text.substr(text.find('\n', start) + 1));
    vtkDataArray* a = r.Image->GetPointData()->GetScalars();
    ASSERT_NE(a, nullptr);
    for (int item = 0; item < 48000; ++item)
    {
      double v;
      ASSERT_TRUE(numbers >> v) << "item " << item;
      const int i0 = item / (60 * 20), i1 = item / 20 % 60, i2 = item % 20;
      ASSERT_EQ(a->GetComponent(i0 + 40 * (i1 + 60 * i2), 0), static_cast<float>(v))
        << "item " << item;
    }
  }
}
