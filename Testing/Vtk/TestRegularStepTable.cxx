// RegularStepTable (the regular-step fast path) on the mapper and the ray caster: off by
// default (no image changes), reported by PrintSelf, acting when on, bit-identical with
// UseSimd on and off, and within its error bound of the exact image.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkCamera.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

using namespace vo_vtk_test;

TEST(RegularStepTable, OffByDefaultAndReported)
{
  auto mapper = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
  auto caster = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  EXPECT_FALSE(mapper->GetRegularStepTable());
  EXPECT_FALSE(caster->GetRegularStepTable());
  std::ostringstream off, on;
  caster->Print(off);
  EXPECT_NE(off.str().find("RegularStepTable: Off"), std::string::npos);
  mapper->RegularStepTableOn();
  mapper->Print(on);
  EXPECT_NE(on.str().find("RegularStepTable: On"), std::string::npos);
}

// The field spans about [-1, 1.95] (sin cos + 0.05 z), the table 4096 entries over it,
// so neighbouring entries differ by dS = 3 / 4095 in scalar; the opacity TF rises at most
// 0.4 per scalar unit to at most 0.8 (unit distance 1), so sigma = -ln(1 - alpha) changes by
// at most dSigma = 0.4 / (1 - 0.8) dS = 1.5e-3 per entry, the colour by dC <= dS / 3. At
// the automatic distance d = 0.5 the per-sample bound of Media.h (BuildStepTable) is
// (2 dC dSigma d + (dSigma d)^2) / 8 + 6 2^-24 (float rounding) < 4.5e-7, over at most
// 70 samples (the 35-unit diagonal / d): 3.2e-5; 1e-4 leaves room for the partial pieces'
// float compositing (2 per ray, a few 2^-24 each).
TEST(RegularStepTable, ActsWithinItsBoundAndIsTheSameWithAndWithoutSimd)
{
  const int n[3] = { 20, 20, 20 };
  const double sp[3] = { 1, 1, 1 }, origin[3] = { 0, 0, 0 };
  auto img = MakeImage(n, sp, origin,
    [](double x, double y, double z) { return std::sin(x * 0.4) * std::cos(y * 0.3) + z * 0.05; });
  auto p = MakeProperty({ { -1, 0.0 }, { 0.5, 0.2 }, { 2, 0.8 } }, { { -1, { 1, 1, 0 } }, { 2, { 0, 1, 1 } } }, 1.0);
  auto cam = vtkSmartPointer<vtkCamera>::New();
  cam->SetFocalPoint(10, 10, 10);
  cam->SetPosition(30, 25, 60);
  auto rc = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  rc->SetInputData(img);
  rc->SetVolumeProperty(p);
  rc->SetCamera(cam);
  rc->SetOutputSize(64, 48);
  const Output exact = Execute(rc);
  rc->SetRegularStepTable(true);
  const Output fast = Execute(rc);
  rc->SetUseSimd(false);
  const Output portable = Execute(rc);
  ASSERT_EQ(exact.Rgba.size(), fast.Rgba.size());
  ASSERT_EQ(fast.Rgba.size(), portable.Rgba.size());
  EXPECT_EQ(0, std::memcmp(fast.Rgba.data(), portable.Rgba.data(), fast.Rgba.size() * sizeof(float)));
  double worst = 0;
  for (std::size_t i = 0; i < exact.Rgba.size(); ++i)
  {
    worst = std::max(worst, std::fabs(static_cast<double>(exact.Rgba[i]) - fast.Rgba[i]));
  }
  EXPECT_GT(worst, 0.0); // the setting does act
  EXPECT_LE(worst, 1e-4);
}
