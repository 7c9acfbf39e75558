// RegularStepTable (the regular-step fast path) on the mapper and the ray caster: on by
// default, reported by PrintSelf, acting (off gives the exact path), bit-identical with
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

TEST(RegularStepTable, OnByDefaultAndReported)
{
  auto mapper = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
  auto caster = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  EXPECT_TRUE(mapper->GetRegularStepTable());
  EXPECT_TRUE(caster->GetRegularStepTable());
  std::ostringstream off, on;
  caster->Print(on);
  EXPECT_NE(on.str().find("RegularStepTable: On"), std::string::npos);
  mapper->RegularStepTableOff();
  mapper->Print(off);
  EXPECT_NE(off.str().find("RegularStepTable: Off"), std::string::npos);
}

// The field spans about [-1, 1.95] (sin cos + 0.05 z); the opacity TF reaches at most 0.8
// per unit distance 1 and is smooth (neighbouring entries of the 4096 nearly equal), so
// at the automatic distance d = 0.5 a sample's tau is within 1e-3 of its entries'
// tau_max <= -ln(0.2) d = 0.80. Per sample the bound of Media.h (BuildStepTable), float
// rounding only: exp(-tau) 9 2^-24 tau_max <= 9 / e 2^-24 = 3.3 2^-24 (x e^-x <= 1/e),
// and 6.2 2^-24 for the exponential, for the opacity; times C <= 1 plus 7 2^-24 for a
// colour; 6 2^-24 for the float compositing and the positions (the TF's slope, at most
// 0.4 / 0.2 per scalar unit in sigma, times the field's gradient, < 0.5 per unit, times
// 2^-23 of the 35-unit box: < 2^-24 in tau). So 22.5 2^-24 = 1.34e-6 over at most 68
// samples (the 33-unit diagonal / d, + 2 ends): 9.1e-5, and the partial pieces' float
// compositing (2 per ray, a few 2^-24 each) fits in the 1e-4 of before.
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
  rc->SetRegularStepTable(false);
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
