// Tests of volumeoptics-render: the file parsers with exact values, the option errors and
// exit codes, a fixed-seed fuzz of options and files, and renders of the generated test
// volumes (volumeoptics-render-make-test-volume, directory in $VOLUMEOPTICS_RENDER_TEST_DATA)
// against vtkOpticalModelRayCaster run directly. Runs under Xvfb (the PNG path).
#include "RenderTool.h"

#include "vtkCamera.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPNGReader.h"
#include "vtkPointData.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLImageDataReader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/stat.h>

using namespace vorender;

namespace
{

std::string DataDir()
{
  const char* d = std::getenv("VOLUMEOPTICS_RENDER_TEST_DATA");
  return d ? d : "test-data";
}
std::string Blob() { return DataDir() + "/blob.vti"; }
/// A scratch file in the data directory, named after the running test.
std::string Scratch(const std::string& name)
{
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return DataDir() + "/" + info->test_suite_name() + "." + info->name() + "." + name;
}
void WriteFile(const std::string& path, const std::string& text)
{
  std::ofstream f(path, std::ios::binary);
  f << text;
}
std::string ReadFile(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}
bool Exists(const std::string& path)
{
  struct stat s;
  return ::stat(path.c_str(), &s) == 0;
}

std::string EmptyDirectory()
{
  const std::string d = DataDir() + "/empty-directory";
  ::mkdir(d.c_str(), 0755);
  return d;
}

struct Result
{
  int Code;
  std::string Out, Err;
};
Result RunTool(const std::vector<std::string>& args)
{
  std::ostringstream out, err;
  const int code = Run(args, out, err);
  return { code, out.str(), err.str() };
}

/// The float image of --float-out: Radiance (RGBA) and Transmittance.
struct FloatImage
{
  int W = 0, H = 0;
  std::vector<float> Rgba, T;
};
FloatImage ReadFloat(const std::string& path)
{
  vtkNew<vtkXMLImageDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  FloatImage f;
  int dims[3];
  r->GetOutput()->GetDimensions(dims);
  f.W = dims[0];
  f.H = dims[1];
  auto* rad = vtkFloatArray::SafeDownCast(r->GetOutput()->GetPointData()->GetArray("Radiance"));
  auto* tr = vtkFloatArray::SafeDownCast(r->GetOutput()->GetPointData()->GetArray("Transmittance"));
  if (rad && tr)
  {
    f.Rgba.assign(rad->GetPointer(0), rad->GetPointer(0) + 4 * rad->GetNumberOfTuples());
    f.T.assign(tr->GetPointer(0), tr->GetPointer(0) + tr->GetNumberOfTuples());
  }
  return f;
}
FloatImage FromCaster(vtkImageData* o)
{
  FloatImage f;
  int dims[3];
  o->GetDimensions(dims);
  f.W = dims[0];
  f.H = dims[1];
  auto* rad = vtkFloatArray::SafeDownCast(o->GetPointData()->GetArray("Radiance"));
  auto* tr = vtkFloatArray::SafeDownCast(o->GetPointData()->GetArray("Transmittance"));
  f.Rgba.assign(rad->GetPointer(0), rad->GetPointer(0) + 4 * rad->GetNumberOfTuples());
  f.T.assign(tr->GetPointer(0), tr->GetPointer(0) + tr->GetNumberOfTuples());
  return f;
}

/// Finite, RGB >= 0, T in [0, 1], A = 1 - T (to float rounding: one subtraction, 2^-24
/// relative to 1), and something visible: some pixels see the volume (T < 0.99) and
/// some miss it entirely (T = 1, RGB = 0).
void ExpectValidImage(const FloatImage& f, int w, int h)
{
  ASSERT_EQ(f.W, w);
  ASSERT_EQ(f.H, h);
  ASSERT_EQ(f.T.size(), static_cast<std::size_t>(w) * h);
  int seen = 0, missed = 0;
  for (std::size_t i = 0; i < f.T.size(); ++i)
  {
    ASSERT_TRUE(std::isfinite(f.T[i]));
    ASSERT_GE(f.T[i], 0.0f);
    ASSERT_LE(f.T[i], 1.0f);
    for (int c = 0; c < 4; ++c)
    {
      ASSERT_TRUE(std::isfinite(f.Rgba[4 * i + c]));
      ASSERT_GE(f.Rgba[4 * i + c], 0.0f);
    }
    EXPECT_NEAR(f.Rgba[4 * i + 3], 1.0 - f.T[i], 6e-8);
    seen += f.T[i] < 0.99f;
    missed += f.T[i] == 1.0f && f.Rgba[4 * i] == 0 && f.Rgba[4 * i + 1] == 0 && f.Rgba[4 * i + 2] == 0;
  }
  EXPECT_GT(seen, 0);
  EXPECT_GT(missed, 0);
}

bool SameImage(const FloatImage& a, const FloatImage& b)
{
  return a.W == b.W && a.H == b.H && a.Rgba == b.Rgba && a.T == b.T;
}

// ---------------------------------------------------------------------------------------
// Transfer-function files

const char* const KnownJson = R"([
  {
    "ColorSpace" : "Lab",
    "Name" : "known",
    "NanColor" : [1, 0, 0],
    "Points" : [-1024.5, 0, 0.5, 0, 0.1, 0.25, 0.4, 0.2, 3000, 1e-7, 0.5, 1],
    "RGBPoints" : [-1024.5, 0, 0, 0, 0.1, 0.3, 0.6, 0.9, 3000, 1, 1, 0.125]
  },
  { "Name" : "second, ignored", "RGBPoints" : [0, 1, 1, 1] }
])";

TEST(TransferFunctionFiles, JsonReadsExactValues)
{
  std::string note = "unchanged";
  const TransferFunction tf = ParseTransferFunctionJson(KnownJson, "known", &note);
  EXPECT_EQ(note, "unchanged"); // Points given: no note
  EXPECT_EQ(tf.Name, "known");
  EXPECT_EQ(tf.ColorSpace, "Lab");
  ASSERT_EQ(tf.Color.size(), 3u);
  ASSERT_EQ(tf.Opacity.size(), 3u);
  // Exact: each is the double nearest the decimal text, as the compiler reads it.
  EXPECT_EQ(tf.Color[0].X, -1024.5);
  EXPECT_EQ(tf.Color[1].X, 0.1);
  EXPECT_EQ(tf.Color[1].R, 0.3);
  EXPECT_EQ(tf.Color[1].G, 0.6);
  EXPECT_EQ(tf.Color[1].B, 0.9);
  EXPECT_EQ(tf.Color[2].B, 0.125);
  EXPECT_EQ(tf.Opacity[1].X, 0.1);
  EXPECT_EQ(tf.Opacity[1].Opacity, 0.25);
  EXPECT_EQ(tf.Opacity[1].Midpoint, 0.4);
  EXPECT_EQ(tf.Opacity[1].Sharpness, 0.2);
  EXPECT_EQ(tf.Opacity[2].Opacity, 1e-7);
  EXPECT_EQ(tf.Opacity[2].Sharpness, 1.0);
  EXPECT_FALSE(tf.Normalized);

  // Written and read back: the same doubles (17 significant digits).
  const TransferFunction back = ParseTransferFunctionJson(WriteTransferFunctionJson(tf), "back");
  EXPECT_EQ(back.ColorSpace, tf.ColorSpace);
  ASSERT_EQ(back.Color.size(), tf.Color.size());
  ASSERT_EQ(back.Opacity.size(), tf.Opacity.size());
  for (std::size_t i = 0; i < tf.Color.size(); ++i)
  {
    EXPECT_EQ(back.Color[i].X, tf.Color[i].X);
    EXPECT_EQ(back.Color[i].R, tf.Color[i].R);
    EXPECT_EQ(back.Color[i].G, tf.Color[i].G);
    EXPECT_EQ(back.Color[i].B, tf.Color[i].B);
    EXPECT_EQ(back.Opacity[i].X, tf.Opacity[i].X);
    EXPECT_EQ(back.Opacity[i].Opacity, tf.Opacity[i].Opacity);
    EXPECT_EQ(back.Opacity[i].Midpoint, tf.Opacity[i].Midpoint);
    EXPECT_EQ(back.Opacity[i].Sharpness, tf.Opacity[i].Sharpness);
  }
}

TEST(TransferFunctionFiles, JsonWithoutPointsRampsOpacityAndSaysSo)
{
  std::string note;
  const TransferFunction tf =
    ParseTransferFunctionJson(R"({"RGBPoints": [-2, 0, 0, 1, 6, 1, 0, 0]})", "ramp", &note);
  ASSERT_EQ(tf.Opacity.size(), 2u);
  EXPECT_EQ(tf.Opacity[0].X, -2.0);
  EXPECT_EQ(tf.Opacity[0].Opacity, 0.0);
  EXPECT_EQ(tf.Opacity[1].X, 6.0);
  EXPECT_EQ(tf.Opacity[1].Opacity, 1.0);
  EXPECT_NE(note.find("no \"Points\""), std::string::npos) << note;
}

TEST(TransferFunctionFiles, NodeListReadsExactValues)
{
  const std::string text = "# scalar opacity r g b\n"
                           "\n"
                           "-1000   0     0    0   0\n"
                           "  0.1   0.05  0.3  0.6 0.9   # soft tissue\n"
                           "2.5e3   1e-7  1    1   0.125\n";
  const TransferFunction tf = ParseNodeList(text, "list");
  ASSERT_EQ(tf.Color.size(), 3u);
  ASSERT_EQ(tf.Opacity.size(), 3u);
  EXPECT_EQ(tf.Color[0].X, -1000.0);
  EXPECT_EQ(tf.Opacity[1].X, 0.1);
  EXPECT_EQ(tf.Opacity[1].Opacity, 0.05);
  EXPECT_EQ(tf.Color[1].R, 0.3);
  EXPECT_EQ(tf.Color[1].G, 0.6);
  EXPECT_EQ(tf.Color[1].B, 0.9);
  EXPECT_EQ(tf.Color[2].X, 2500.0);
  EXPECT_EQ(tf.Opacity[2].Opacity, 1e-7);
  EXPECT_EQ(tf.Color[2].B, 0.125);
  const TransferFunction back = ParseNodeList(WriteNodeList(tf), "back");
  ASSERT_EQ(back.Color.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
  {
    EXPECT_EQ(back.Color[i].X, tf.Color[i].X);
    EXPECT_EQ(back.Color[i].R, tf.Color[i].R);
    EXPECT_EQ(back.Color[i].G, tf.Color[i].G);
    EXPECT_EQ(back.Color[i].B, tf.Color[i].B);
    EXPECT_EQ(back.Opacity[i].Opacity, tf.Opacity[i].Opacity);
  }
}

// --tf FILE then --save-tf: the program reads the file and writes the same function.
TEST(TransferFunctionFiles, ProgramSavesTheFunctionItRead)
{
  const std::string json = Scratch("known.json"), saved = Scratch("saved.json");
  WriteFile(json, KnownJson);
  const Result r = RunTool({ Blob(), "--tf", json, "--save-tf", saved, "--size", "4x4",
    "--float-out", Scratch("f.vti") });
  ASSERT_EQ(r.Code, 0) << r.Err;
  EXPECT_EQ(ReadFile(saved), WriteTransferFunctionJson(ReadTransferFunctionFile(json)));
  // A node list cannot hold nodes at different scalars: exit code 4, saying why.
  const Result list = RunTool({ Blob(), "--tf", json, "--save-tf", Scratch("saved.txt"),
    "--size", "4x4", "--float-out", Scratch("f.vti") });
  EXPECT_EQ(list.Code, ExitOutput);
  EXPECT_NE(list.Err.find("node list cannot hold it"), std::string::npos) << list.Err;
}

TEST(TransferFunctionFiles, MalformedFilesAreRefusedNamingTheEntry)
{
  struct Case
  {
    bool Json;
    const char* Text;
    const char* Fragment;
  };
  const Case cases[] = {
    { true, R"({"RGBPoints": [0, 0, 0)", "not valid JSON" },
    { true, R"({"Points": [0, 0, 0.5, 0]})", "no \"RGBPoints\"" },
    { true, R"({"RGBPoints": [0, 0, 0, 0, 1]})", "multiple of 4" },
    { true, R"({"RGBPoints": []})", "multiple of 4" },
    { true, R"({"RGBPoints": [0, 0, "red", 0]})", "entry 3 is not a number" },
    { true, R"({"RGBPoints": [0, 0, 0, 2]})", "colour node 1" },
    { true, R"({"RGBPoints": [1, 0, 0, 0, 0, 1, 1, 1]})", "must not decrease" },
    { true, R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, 1.5, 0.5, 0]})", "opacity must be in 0..1" },
    { true, R"({"RGBPoints": [0, 0, 0, 0], "ColorSpace": "CMYK"})", "ColorSpace" },
    { true, R"([])", "empty JSON array" },
    { true, R"(42)", "expected a JSON object" },
    { false, "0 0 0 0\n", "line 1: 4 numbers, expected 5" },
    { false, "0 0 0 0 0\n1 0.5 zero 0 0\n", "line 2: 'zero'" },
    { false, "0 0 0 0 nan\n", "line 1: 'nan'" },
    { false, "0 0 0 0 1e999\n", "line 1: '1e999'" },
    { false, "# nothing\n\n", "no nodes" },
    { false, "0 -0.1 0 0 0\n", "opacity must be in 0..1" },
  };
  for (const Case& c : cases)
  {
    try
    {
      c.Json ? ParseTransferFunctionJson(c.Text, "case") : ParseNodeList(c.Text, "case");
      ADD_FAILURE() << "accepted: " << c.Text;
    }
    catch (const ToolError& e)
    {
      EXPECT_EQ(e.Code, ExitInput) << c.Text;
      EXPECT_NE(std::string(e.what()).find(c.Fragment), std::string::npos)
        << c.Text << " -> " << e.what();
    }
  }
}

// ---------------------------------------------------------------------------------------
// Camera files

std::string Pvcc(const std::string& props)
{
  return "<?xml version=\"1.0\"?>\n<PVCameraConfiguration description=\"ParaView camera "
         "configuration\" version=\"1.0\">\n  <Proxy group=\"views\" type=\"RenderView\" id=\"1\" "
         "servers=\"21\">\n" +
    props + "  </Proxy>\n</PVCameraConfiguration>\n";
}
std::string PvccProperty(const std::string& name, const std::vector<std::string>& values)
{
  std::string s = "    <Property name=\"" + name + "\" id=\"1." + name + "\" number_of_elements=\"" +
    std::to_string(values.size()) + "\">\n";
  for (std::size_t i = 0; i < values.size(); ++i)
  {
    s += "      <Element index=\"" + std::to_string(i) + "\" value=\"" + values[i] + "\"/>\n";
  }
  return s + "    </Property>\n";
}
std::string Number(double v)
{
  char b[32];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}
std::string PvccOf(vtkCamera* c)
{
  double p[3], f[3], u[3];
  c->GetPosition(p);
  c->GetFocalPoint(f);
  c->GetViewUp(u);
  auto v3 = [](const double* x) { return std::vector<std::string>{ Number(x[0]), Number(x[1]), Number(x[2]) }; };
  return Pvcc(PvccProperty("CameraPosition", v3(p)) + PvccProperty("CameraFocalPoint", v3(f)) +
    PvccProperty("CameraViewUp", v3(u)) +
    PvccProperty("CenterOfRotation", v3(f)) +
    PvccProperty("CameraViewAngle", { Number(c->GetViewAngle()) }) +
    PvccProperty("CameraParallelScale", { Number(c->GetParallelScale()) }) +
    PvccProperty("CameraParallelProjection", { c->GetParallelProjection() ? "1" : "0" }));
}

TEST(CameraFiles, ReadsParaViewsPropertiesExactly)
{
  const CameraFile c = ParseCameraFile(
    Pvcc(PvccProperty("CameraPosition", { "1.5", "-2.25", "30.1" }) +
      PvccProperty("CameraFocalPoint", { "0.1", "0.2", "0.3" }) +
      PvccProperty("CameraViewUp", { "0", "0", "1" }) +
      PvccProperty("CameraViewAngle", { "17.5" }) +
      PvccProperty("CameraParallelScale", { "4.75" }) +
      PvccProperty("CameraParallelProjection", { "1" })),
    "known");
  EXPECT_EQ(c.Position[0], 1.5);
  EXPECT_EQ(c.Position[1], -2.25);
  EXPECT_EQ(c.Position[2], 30.1);
  EXPECT_EQ(c.FocalPoint[0], 0.1);
  EXPECT_EQ(c.FocalPoint[2], 0.3);
  EXPECT_EQ(c.ViewUp[2], 1.0);
  EXPECT_EQ(c.ViewAngle, 17.5);
  EXPECT_EQ(c.ParallelScale, 4.75);
  EXPECT_TRUE(c.ParallelProjection);
}

TEST(CameraFiles, MalformedFilesAreRefusedNamingTheProperty)
{
  const std::string pos = PvccProperty("CameraPosition", { "0", "0", "10" });
  const std::string focal = PvccProperty("CameraFocalPoint", { "0", "0", "0" });
  const std::string up = PvccProperty("CameraViewUp", { "0", "1", "0" });
  const std::pair<std::string, const char*> cases[] = {
    { "<PVCameraConfiguration><Proxy>", "not well-formed XML" },
    { "<Camera/>", "expected <PVCameraConfiguration>" },
    { Pvcc(focal + up), "no CameraPosition property" },
    { Pvcc(PvccProperty("CameraPosition", { "0", "0" }) + focal + up), "CameraPosition has no element 2" },
    { Pvcc(PvccProperty("CameraPosition", { "0", "nan", "1" }) + focal + up), "CameraPosition element 1 'nan'" },
    { Pvcc(PvccProperty("CameraPosition", { "0", "0", "0" }) + focal + up), "equals CameraFocalPoint" },
    { Pvcc(pos + focal + PvccProperty("CameraViewUp", { "0", "0", "-3" })), "parallel to the view direction" },
    { Pvcc(pos + focal + PvccProperty("CameraViewUp", { "0", "0", "0" })), "CameraViewUp is zero" },
    { Pvcc(pos + focal + up + PvccProperty("CameraViewAngle", { "180" })), "CameraViewAngle" },
    { Pvcc(pos + focal + up + PvccProperty("CameraParallelProjection", { "1" }) +
        PvccProperty("CameraParallelScale", { "-1" })), "CameraParallelScale" },
    { Pvcc(pos + focal + up + PvccProperty("CameraParallelProjection", { "2" })), "must be 0 or 1" },
  };
  for (const auto& c : cases)
  {
    try
    {
      ParseCameraFile(c.first, "case");
      ADD_FAILURE() << "accepted: " << c.first;
    }
    catch (const ToolError& e)
    {
      EXPECT_EQ(e.Code, ExitInput);
      EXPECT_NE(std::string(e.what()).find(c.second), std::string::npos) << e.what();
    }
  }
}

// ---------------------------------------------------------------------------------------
// Options and exit codes

TEST(Options, RawLayoutReadsEveryField)
{
  const RawLayout r = ParseRawLayout("256,256,108,int16,0.9570312,0.9570312,1.5,62,be");
  EXPECT_EQ(r.Dimensions[0], 256);
  EXPECT_EQ(r.Dimensions[2], 108);
  EXPECT_EQ(r.ScalarType, VTK_SHORT);
  EXPECT_EQ(r.BytesPerValue, 2);
  EXPECT_EQ(r.Spacing[0], 0.9570312);
  EXPECT_EQ(r.Spacing[2], 1.5);
  EXPECT_EQ(r.HeaderBytes, 62);
  EXPECT_TRUE(r.BigEndian);
  const RawLayout d = ParseRawLayout("2,3,4,float32,1,1,1");
  EXPECT_EQ(d.HeaderBytes, 0);
  EXPECT_FALSE(d.BigEndian);
  EXPECT_EQ(ParseRawLayout("2,3,4,uint8,1,1,1,le").HeaderBytes, 0);
}

TEST(Options, ModelNamesMapToTheMappersEnum)
{
  ASSERT_EQ(ModelNames().size(), 7u);
  EXPECT_STREQ(ModelNames()[0].Name, "emission");
  EXPECT_STREQ(ModelNames()[1].Name, "absorption");
  EXPECT_STREQ(ModelNames()[2].Name, "emission-absorption");
  for (const auto& m : ModelNames())
  {
    const Options o = ParseOptions({ "v.vti", "--model", m.Name, "--out", "x.png" });
    EXPECT_EQ(o.Model, m.Model);
  }
  EXPECT_EQ(ParseOptions({ "v.vti", "--model", "emission", "--out", "x.png" }).Model,
    vtkOpticalModelVolumeMapper::EMISSION_ONLY);
  EXPECT_EQ(ParseOptions({ "v.vti", "--model=absorption", "--out", "x.png" }).Model,
    vtkOpticalModelVolumeMapper::ABSORPTION_ONLY);
  EXPECT_EQ(ParseOptions({ "v.vti", "--model", "emission-absorption", "--out", "x.png" }).Model,
    vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
  EXPECT_EQ(ParseOptions({ "v.vti", "--out", "x.png" }).Model,
    vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION); // the default
  const Options planned = ParseOptions({ "v.vti", "--target-error", "0.01", "--out", "x.png" });
  EXPECT_EQ(planned.Model, vtkOpticalModelVolumeMapper::AUTO); // a target error means AUTO
  EXPECT_EQ(planned.TargetError, 0.01);
}

TEST(Options, ErrorsGiveTheDocumentedCodeAndNameTheOption)
{
  const std::string vti = Blob(), out = Scratch("x.vti");
  struct Case
  {
    std::vector<std::string> Args;
    int Code;
    std::vector<std::string> Fragments;
  };
  const std::vector<Case> cases = {
    { { vti, "--frobnicate", "--float-out", out }, ExitUsage, { "unknown option '--frobnicate'" } },
    { { vti, "-x", "--float-out", out }, ExitUsage, { "unknown option '-x'" } },
    { { vti, "--float-out", out, "--size", "0x5" }, ExitUsage, { "--size", "'0x5'", "1..16384" } },
    { { vti, "--float-out", out, "--size", "-3x4" }, ExitUsage, { "--size", "1..16384" } },
    { { vti, "--float-out", out, "--size", "nanx4" }, ExitUsage, { "--size" } },
    { { vti, "--float-out", out, "--size", "64" }, ExitUsage, { "--size", "WxH" } },
    { { vti, "--float-out", out, "--size" }, ExitUsage, { "missing value for --size" } },
    { { vti, "--float-out", out, "--zoom", "0" }, ExitUsage, { "--zoom", "0.01..100" } },
    { { vti, "--float-out", out, "--azimuth", "400" }, ExitUsage, { "--azimuth", "-360..360" } },
    { { vti, "--float-out", out, "--elevation", "nan" }, ExitUsage, { "--elevation" } },
    { { vti, "--float-out", out, "--background", "1,2,3" }, ExitUsage, { "--background", "0..1" } },
    { { vti, "--float-out", out, "--background", "0,0" }, ExitUsage, { "--background" } },
    { { vti, "--float-out", out, "--model", "scattering" }, ExitUsage,
      { "--model", "emission, absorption, emission-absorption, single-scattering" } },
    { { vti, "--float-out", out, "--target-error", "0" }, ExitUsage, { "--target-error", "> 0" } },
    { { vti, "--float-out", out, "--preset", "rainbow" }, ExitUsage, { "--preset", "grey" } },
    { { vti, "--float-out", out, "--sample-distance", "-1" }, ExitUsage, { "--sample-distance", "> 0" } },
    { { vti, "--float-out", out, "--unit-distance", "0" }, ExitUsage, { "--unit-distance", "> 0" } },
    { { vti, "--float-out", out, "--threads", "-2" }, ExitUsage, { "--threads", "0..4096" } },
    { { vti, "--float-out", out, "--component", "-1" }, ExitUsage, { "--component" } },
    { { vti, "--float-out", out, "--raw", "1,2,3" }, ExitUsage, { "--raw", "DX,DY,DZ" } },
    { { vti, "--float-out", out, "--raw", "2,2,2,complex,1,1,1" }, ExitUsage, { "--raw type", "uint8" } },
    { { vti, "--float-out", out, "--raw", "2,2,2,uint8,1,0,1" }, ExitUsage, { "--raw spacing 2" } },
    { { vti, "--float-out", out, "--raw", "2,2,99999999,uint8,1,1,1" }, ExitUsage, { "--raw dimension 3" } },
    { { vti, "--float-out", out, "--raw", "2,2,2,uint8,1,1,1,12,middle" }, ExitUsage, { "--raw byte order" } },
    { { vti, "--out", "x.jpg" }, ExitUsage, { "--out", ".png" } },
    { { vti, "--float-out", "x.png" }, ExitUsage, { "--float-out", ".vti" } },
    { { vti }, ExitUsage, { "nothing to write" } },
    { { "--float-out", out }, ExitUsage, { "no input volume" } },
    { { vti, vti, "--float-out", out }, ExitUsage, { "more than one input" } },
    { { vti, "--float-out", out, "--preset", "hot", "--tf", "a.json" }, ExitUsage, { "--preset and --tf" } },
    { { vti, "--float-out", out, "--camera", "c.pvcc", "--zoom", "2" }, ExitUsage, { "--camera and" } },
    { { vti, "--help=yes" }, ExitUsage, { "--help takes no value" } },
    { { DataDir() + "/no-such.vti", "--float-out", out }, ExitInput, { "no-such.vti", "No such file" } },
    { { DataDir(), "--float-out", out, "--raw", "2,2,2,uint8,1,1,1" }, ExitInput, { "is a directory" } },
    { { DataDir() + "/blob.raw", "--float-out", out }, ExitInput, { "unknown volume format", "--raw" } },
    { { EmptyDirectory(), "--float-out", out }, ExitInput, { "as DICOM", "holds no files" } },
    { { DataDir() + "/blob.raw", "--float-out", out, "--raw", "20,16,13,uint16,1,1,1,12" }, ExitInput,
      { "blob.raw", "needs 8332 bytes", "has 7692" } },
    { { vti, "--float-out", out, "--array", "nope" }, ExitInput,
      { "no array 'nope'", "'density' (point, 1 component)", "'gradient' (point, 3 components)" } },
    { { vti, "--float-out", out, "--array", "gradient" }, ExitInput, { "--component 0..2 or magnitude" } },
    { { vti, "--float-out", out, "--array", "gradient", "--component", "3" }, ExitUsage,
      { "--component", "0..2" } },
    { { vti, "--float-out", out, "--component", "1" }, ExitUsage, { "--component", "valid: 0" } },
    { { vti, "--float-out", out, "--tf", DataDir() + "/none.json" }, ExitInput,
      { "transfer-function file", "none.json", "No such file" } },
    { { vti, "--float-out", out, "--camera", DataDir() + "/none.pvcc" }, ExitInput,
      { "camera file", "none.pvcc", "No such file" } },
    { { vti, "--float-out", DataDir() + "/no-dir/x.vti" }, ExitOutput, { "--float-out", "no-dir/x.vti" } },
  };
  for (const Case& c : cases)
  {
    const Result r = RunTool(c.Args);
    std::string cmd;
    for (const auto& a : c.Args)
    {
      cmd += a + " ";
    }
    EXPECT_EQ(r.Code, c.Code) << cmd << "\n" << r.Err;
    for (const auto& f : c.Fragments)
    {
      EXPECT_NE(r.Err.find(f), std::string::npos) << cmd << ": no '" << f << "' in\n" << r.Err;
    }
    EXPECT_NE(r.Err.find("volumeoptics-render: error: "), std::string::npos) << cmd;
  }
}

TEST(Options, HelpAndVersionSucceedAndDocumentTheExitCodes)
{
  const Result help = RunTool({ "--help" });
  EXPECT_EQ(help.Code, 0);
  EXPECT_NE(help.Out.find("Exit codes: 0 success; 1 usage error"), std::string::npos);
  EXPECT_NE(help.Out.find("3 render error; 4 an output file"), std::string::npos);
  for (const auto& m : ModelNames())
  {
    EXPECT_NE(help.Out.find(m.Name), std::string::npos);
  }
  for (const auto& p : PresetNames())
  {
    EXPECT_NE(help.Out.find(p.first + ": "), std::string::npos);
  }
  const Result version = RunTool({ "--version" });
  EXPECT_EQ(version.Code, 0);
  EXPECT_EQ(version.Out, VersionText());
  // The codes in the help are the ones Run returns.
  EXPECT_EQ(ExitUsage, 1);
  EXPECT_EQ(ExitInput, 2);
  EXPECT_EQ(ExitRender, 3);
  EXPECT_EQ(ExitOutput, 4);
}

// ---------------------------------------------------------------------------------------
// Fuzz: fixed seed, malformed options and files. Every run must end with a documented
// code; a non-zero code with an error message, a zero code with its output written.

std::string RandomBytes(std::mt19937& rng, std::size_t n)
{
  std::string s(n, '\0');
  for (auto& c : s)
  {
    c = static_cast<char>(rng() & 0xff);
  }
  return s;
}

void ExpectDefinedOutcome(const Result& r, const std::vector<std::string>& args, const std::string& out)
{
  std::string cmd;
  for (const auto& a : args)
  {
    cmd += "'" + a + "' ";
  }
  ASSERT_TRUE(r.Code >= 0 && r.Code <= 4) << cmd;
  if (r.Code != 0)
  {
    EXPECT_NE(r.Err.find("volumeoptics-render: error: "), std::string::npos) << cmd << "\n" << r.Err;
  }
  else
  {
    EXPECT_TRUE(Exists(out)) << cmd;
  }
}

TEST(Fuzz, MalformedOptionValues)
{
  std::mt19937 rng(20261215);
  const std::vector<std::string> tokens = { "", "-", "--", "-1", "0", "nan", "inf", "-inf", "1e999",
    "1e-999", "0x0", "x", "4x", "x4", "99999999999999999999", "1,2", ",,,", "1,,2", "=", "--size",
    "1.5", "2x2", "emission", "grey", "\xff\xfe", "0,0,0", "le", "8,8,8,uint8,1,1,1" };
  const std::vector<std::string> options = { "--size", "--zoom", "--azimuth", "--elevation",
    "--background", "--model", "--preset", "--sample-distance", "--target-error",
    "--unit-distance", "--threads",
    "--component", "--array", "--raw", "--camera", "--tf", "--out", "--float-out" };
  const std::string out = Scratch("out.vti");
  int failures = 0;
  for (int i = 0; i < 400; ++i)
  {
    std::vector<std::string> args = { Blob(), "--float-out", out, "--size", "6x5" };
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e)
    {
      const int kind = static_cast<int>(rng() % 4);
      const std::string& token = tokens[rng() % tokens.size()];
      if (kind == 0) // an option with a malformed value
      {
        args.push_back(options[rng() % options.size()]);
        args.push_back(token);
      }
      else if (kind == 1) // an option with no value, at the end
      {
        args.push_back(options[rng() % options.size()]);
      }
      else if (kind == 2) // --name=value form
      {
        args.push_back(options[rng() % options.size()] + "=" + token);
      }
      else // a random byte string anywhere
      {
        args.insert(args.begin() + static_cast<long>(rng() % (args.size() + 1)),
          RandomBytes(rng, 1 + rng() % 12));
      }
    }
    std::remove(out.c_str());
    const Result r = RunTool(args);
    ExpectDefinedOutcome(r, args, out);
    failures += r.Code != 0;
  }
  EXPECT_GT(failures, 300); // the edits are meant to be malformed: nearly all must fail
}

TEST(Fuzz, MalformedFiles)
{
  std::mt19937 rng(42);
  const std::string vti = ReadFile(Blob());
  const std::string raw = ReadFile(DataDir() + "/blob.raw");
  const std::string json = KnownJson;
  const std::string list = "0 0 0 0 0\n500 0.1 1 0.5 0\n1000 0.3 1 1 1\n";
  vtkNew<vtkCamera> cam;
  cam->SetPosition(4, 5, 40);
  cam->SetFocalPoint(4, 5, 5);
  const std::string pvcc = PvccOf(cam);
  // The generator's files of the other formats, to truncate and corrupt.
  const std::string mha = ReadFile(DataDir() + "/blob.mha");
  const std::string nrrd = ReadFile(DataDir() + "/blob.nrrd");
  const std::string mrc = ReadFile(DataDir() + "/blob.mrc");
  const std::string nii = ReadFile(DataDir() + "/blob.nii.gz");
  ASSERT_FALSE(mha.empty() || nrrd.empty() || mrc.empty() || nii.empty());
  const std::string out = Scratch("out.vti");
  struct Kind
  {
    const std::string* Valid;
    std::string Extension;
    std::string Option; ///< empty: the file is the volume
  };
  const std::vector<Kind> kinds = { { &json, ".json", "--tf" }, { &list, ".txt", "--tf" },
    { &pvcc, ".pvcc", "--camera" }, { &vti, ".vti", "" }, { &mha, ".mha", "" },
    { &nrrd, ".nrrd", "" }, { &mrc, ".mrc", "" }, { &raw, ".raw", "--raw" }, { &raw, ".nii", "" }, { &nii, ".nii.gz", "" } };
  int failures = 0, cases = 0;
  for (int i = 0; i < 500; ++i)
  {
    const Kind& k = kinds[i % kinds.size()];
    std::string text = *k.Valid;
    const int how = static_cast<int>(rng() % 4);
    if (how == 0) // truncated
    {
      text = text.substr(0, rng() % text.size());
    }
    else if (how == 1) // bytes overwritten
    {
      for (int n = 1 + static_cast<int>(rng() % 8); n > 0; --n)
      {
        text[rng() % text.size()] = static_cast<char>(rng() & 0xff);
      }
    }
    else if (how == 2) // garbage
    {
      text = RandomBytes(rng, rng() % 2048);
    }
    else // garbage inside (a header kept)
    {
      const std::size_t at = rng() % text.size();
      text.insert(at, RandomBytes(rng, 1 + rng() % 64));
    }
    const std::string file = Scratch(std::to_string(i) + k.Extension);
    WriteFile(file, text);
    std::vector<std::string> args = { "--float-out", out, "--size", "6x5" };
    if (k.Option.empty())
    {
      args.push_back(file);
    }
    else if (k.Option == "--raw")
    {
      args.insert(args.end(), { file, "--raw", "20,16,12,uint16,0.5,0.75,1,12" });
    }
    else
    {
      args.insert(args.end(), { Blob(), k.Option, file });
    }
    std::remove(out.c_str());
    const Result r = RunTool(args);
    ExpectDefinedOutcome(r, args, out);
    failures += r.Code != 0;
    ++cases;
    std::remove(file.c_str());
  }
  EXPECT_GT(failures, cases / 2);
}

// ---------------------------------------------------------------------------------------
// Renders

/// The volume, property and default camera the tool uses for blob.vti with the grey preset:
/// rendered here with the ray caster directly.
FloatImage DirectRender(int w, int h, int model, double azimuth, double elevation, double zoom)
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(Blob().c_str());
  reader->Update();
  vtkImageData* volume = reader->GetOutput();
  double range[2];
  volume->GetPointData()->GetScalars()->GetRange(range);
  double sp[3];
  volume->GetSpacing(sp);
  auto property = MakeProperty(Preset("grey"), range, std::cbrt(sp[0] * sp[1] * sp[2]));
  vtkNew<vtkCamera> camera;
  SetDefaultCamera(camera, volume, azimuth, elevation, zoom);
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(volume);
  caster->SetVolumeProperty(property);
  caster->SetCamera(camera);
  caster->SetOutputSize(w, h);
  caster->SetOpticalModel(model);
  caster->Update();
  return FromCaster(caster->GetOutput());
}

TEST(Render, FloatImageIsTheRayCastersAndThePngItsCompositeOverTheBackground)
{
  const std::string fl = Scratch("f.vti"), png = Scratch("p.png");
  const Result r = RunTool({ Blob(), "--float-out", fl, "--out", png, "--size", "40x30",
    "--azimuth", "25", "--elevation", "-35", "--zoom", "1.3", "--background", "0.2,0.4,0.6" });
  ASSERT_EQ(r.Code, 0) << r.Err;
  const FloatImage f = ReadFloat(fl);
  ExpectValidImage(f, 40, 30);
  // The same inputs through the ray caster directly: the same floats, bit for bit.
  EXPECT_TRUE(SameImage(f, DirectRender(40, 30, 2, 25, -35, 1.3)));

  vtkNew<vtkPNGReader> reader;
  reader->SetFileName(png.c_str());
  reader->Update();
  int dims[3];
  reader->GetOutput()->GetDimensions(dims);
  ASSERT_EQ(dims[0], 40);
  ASSERT_EQ(dims[1], 30);
  auto* px = vtkUnsignedCharArray::SafeDownCast(reader->GetOutput()->GetPointData()->GetScalars());
  ASSERT_TRUE(px);
  ASSERT_EQ(px->GetNumberOfComponents(), 3);
  // The mapper's window pixel is the ray caster's RGB + T * background in 8 bits: its
  // premultiplied RGB and its alpha each quantised to 8 bits (0.5/255, and 0.5/255 times
  // the background through T), and the blended result rounded (0.5/255):
  // (1 + 0.5 * background) / 255 per channel.
  const double background[3] = { 0.2, 0.4, 0.6 };
  double worst = 0;
  for (int i = 0; i < 40 * 30; ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double want = std::min(1.0, f.Rgba[4 * i + c] + f.T[i] * background[c]);
      const double bound = (1 + 0.5 * background[c]) / 255 + 1e-6;
      worst = std::max(worst, std::fabs(px->GetValue(3 * i + c) / 255.0 - want) / bound);
    }
  }
  EXPECT_LE(worst, 1.0); // the largest error in units of its channel's bound
}

TEST(Render, RawFilesGiveTheSameImageAsTheVti)
{
  const std::string a = Scratch("vti.vti"), b = Scratch("le.vti"), c = Scratch("be.vti");
  const std::vector<std::string> common = { "--size", "24x20", "--preset", "hot" };
  auto run = [&](std::vector<std::string> args, const std::string& out) {
    args.insert(args.end(), common.begin(), common.end());
    args.insert(args.end(), { "--float-out", out });
    const Result r = RunTool(args);
    EXPECT_EQ(r.Code, 0) << r.Err;
    return ReadFloat(out);
  };
  const FloatImage fromVti = run({ Blob() }, a);
  ExpectValidImage(fromVti, 24, 20);
  // The generator writes the same integers as uint16 (12-byte header, little-endian) and
  // big-endian without a header; the renderer sees the same values, range and geometry.
  const FloatImage le =
    run({ DataDir() + "/blob.raw", "--raw", "20,16,12,uint16,0.5,0.75,1,12" }, b);
  const FloatImage be =
    run({ DataDir() + "/blob-be.raw", "--raw", "20,16,12,uint16,0.5,0.75,1,be" }, c);
  EXPECT_TRUE(SameImage(fromVti, le));
  EXPECT_TRUE(SameImage(fromVti, be));
  // Read as little-endian, the big-endian file holds other values: a different image.
  const FloatImage wrong =
    run({ DataDir() + "/blob-be.raw", "--raw", "20,16,12,uint16,0.5,0.75,1,le" }, Scratch("w.vti"));
  EXPECT_FALSE(SameImage(fromVti, wrong));
}

// The generator writes the same float density in every format VTK reads here: each
// reader gives the same values on the same grid, so the same image, bit for bit.
TEST(Render, EveryFormatGivesTheSameImage)
{
  auto render = [&](const std::string& file) {
    const std::string out = Scratch(file + ".vti");
    const Result r = RunTool({ DataDir() + "/" + file, "--float-out", out, "--size", "24x20",
      "--azimuth", "30", "--elevation", "15" });
    EXPECT_EQ(r.Code, 0) << file << ": " << r.Err;
    return ReadFloat(out);
  };
  const FloatImage reference = render("blob.vti");
  ExpectValidImage(reference, 24, 20);
  // blob-dicom: the generator's DICOM series (a directory), pixels 0.5 x 0.75: the same
  // image only if the x and y spacings are not swapped.
  for (const char* file : { "blob.mha", "blob.nii.gz", "blob.nrrd", "blob.mrc", "blob-dicom" })
  {
    EXPECT_TRUE(SameImage(reference, render(file))) << file;
  }
}

TEST(Render, ModelsAreTheMappersAndDiffer)
{
  std::vector<FloatImage> images;
  for (const auto& m : ModelNames())
  {
    const std::string fl = Scratch(std::string(m.Name) + ".vti");
    const Result r = RunTool({ Blob(), "--model", m.Name, "--float-out", fl, "--size", "16x16" });
    ASSERT_EQ(r.Code, 0) << r.Err;
    images.push_back(ReadFloat(fl));
    EXPECT_TRUE(SameImage(images.back(), DirectRender(16, 16, m.Model, 0, 0, 1))) << m.Name;
  }
  EXPECT_FALSE(SameImage(images[0], images[1]));
  EXPECT_FALSE(SameImage(images[1], images[2]));
  EXPECT_FALSE(SameImage(images[0], images[2]));
  // The table's order is emission, absorption, emission-absorption (checked above).
  // Each name is its model (N. Max): emission only attenuates nothing (T = 1) and emits;
  // absorption only emits nothing (RGB = 0) and attenuates.
  const std::size_t n = images[0].T.size();
  double emitted = 0, absorbed = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    EXPECT_EQ(images[0].T[i], 1.0f);
    emitted += images[0].Rgba[4 * i] + images[0].Rgba[4 * i + 1] + images[0].Rgba[4 * i + 2];
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_EQ(images[1].Rgba[4 * i + c], 0.0f);
    }
    absorbed += 1.0 - images[1].T[i];
  }
  EXPECT_GT(emitted, 0.0);
  EXPECT_GT(absorbed, 0.0);
}

TEST(Render, CameraFileGivesTheViewItDescribes)
{
  // The default camera at azimuth 40, elevation 20, written as a .pvcc: the same image
  // as the options. Tolerance: the file holds the camera to 17 digits, but
  // OrthogonalizeViewUp recomputes the view-up, which may move it by a few 2^-53; rays
  // move by as much, and the float image by a few float roundings (4 * 2^-24).
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(Blob().c_str());
  reader->Update();
  vtkNew<vtkCamera> camera;
  SetDefaultCamera(camera, reader->GetOutput(), 40, 20, 1);
  const std::string pvcc = Scratch("view.pvcc");
  WriteFile(pvcc, PvccOf(camera));
  const std::string a = Scratch("a.vti"), b = Scratch("b.vti");
  ASSERT_EQ(RunTool({ Blob(), "--azimuth", "40", "--elevation", "20", "--size", "20x20",
              "--float-out", a }).Code, 0);
  const Result r = RunTool({ Blob(), "--camera", pvcc, "--size", "20x20", "--float-out", b });
  ASSERT_EQ(r.Code, 0) << r.Err;
  const FloatImage fa = ReadFloat(a), fb = ReadFloat(b);
  ExpectValidImage(fb, 20, 20);
  double worst = 0;
  for (std::size_t i = 0; i < fa.T.size(); ++i)
  {
    worst = std::max(worst, static_cast<double>(std::fabs(fa.T[i] - fb.T[i])));
  }
  EXPECT_LE(worst, 4 * 5.9604644775390625e-08);
  // And a different view is a different image.
  EXPECT_FALSE(SameImage(fa, DirectRender(20, 20, 2, 0, 0, 1)));
}

TEST(Render, ComponentsOfAVectorArray)
{
  const std::string a = Scratch("c0.vti"), b = Scratch("mag.vti");
  const Result r0 = RunTool({ Blob(), "--array", "gradient", "--component", "0", "--size", "16x16",
    "--float-out", a });
  ASSERT_EQ(r0.Code, 0) << r0.Err;
  const Result rm = RunTool({ Blob(), "--array", "gradient", "--component", "magnitude", "--size",
    "16x16", "--float-out", b });
  ASSERT_EQ(rm.Code, 0) << rm.Err;
  const FloatImage f0 = ReadFloat(a), fm = ReadFloat(b);
  ExpectValidImage(f0, 16, 16);
  ExpectValidImage(fm, 16, 16);
  EXPECT_FALSE(SameImage(f0, fm));
}

} // namespace
