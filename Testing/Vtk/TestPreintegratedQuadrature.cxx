// PREINTEGRATED (vo::Quadrature::Preintegrated) on the mapper and the ray caster: the
// enumeration's last value (the clamp keeps it), named by PrintSelf, rendering with
// RegularStepTable on (its default: ignored by this rule) without a warning, the same
// image with it off and with UseSimd off (same bits: the packet path is the scalar one),
// and within the analytic rule's image by the rule's bound on a scene whose colour does
// not vary (where the two are the same to rounding).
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

TEST(PreintegratedQuadrature, ClampedAndReported)
{
  auto mapper = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
  auto caster = vtkSmartPointer<vtkOpticalModelRayCaster>::New();
  mapper->SetQuadrature(vtkOpticalModelVolumeMapper::PREINTEGRATED);
  EXPECT_EQ(mapper->GetQuadrature(), 4);
  mapper->SetQuadrature(99);
  EXPECT_EQ(mapper->GetQuadrature(), vtkOpticalModelVolumeMapper::PREINTEGRATED);
  caster->SetQuadrature(99);
  EXPECT_EQ(caster->GetQuadrature(), vtkOpticalModelVolumeMapper::PREINTEGRATED);
  std::ostringstream printed;
  caster->Print(printed);
  EXPECT_NE(printed.str().find("Quadrature: Preintegrated"), std::string::npos) << printed.str();
}

TEST(PreintegratedQuadrature, RendersWithoutWarningsAndAsTheScalarPath)
{
  // The mapper tests' blob with its opacity, and a constant colour: there Preintegrated
  // is exact for the table as rendered, as Analytic.
  auto p = MakeProperty({ { 0, 0.0 }, { 20, 0.05 }, { 60, 0.4 }, { 100, 0.9 } },
    { { 0, { 1, 0.5, 0.25 } }, { 100, { 1, 0.5, 0.25 } } }, 1.0);
  auto cam = vtkSmartPointer<vtkCamera>::New();
  LookAtMapperBlob(cam);
  auto rc = MakeCaster(MapperBlob(), p, cam, 48, 40);
  rc->SetEarlyTerminationError(0.0);
  rc->SetQuadrature(vtkOpticalModelVolumeMapper::PREINTEGRATED);
  MessageLog log(rc);
  ASSERT_TRUE(rc->GetRegularStepTable()); // the default
  const Output table = Execute(rc);
  EXPECT_EQ(log.Count(), 0u) << log.All();
  rc->SetRegularStepTable(false);
  const Output exact = Execute(rc);
  rc->SetUseSimd(false);
  const Output portable = Execute(rc);
  ASSERT_EQ(table.Rgba.size(), exact.Rgba.size());
  ASSERT_EQ(table.Rgba.size(), portable.Rgba.size());
  EXPECT_EQ(0, std::memcmp(table.Rgba.data(), exact.Rgba.data(), table.Rgba.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(table.Rgba.data(), portable.Rgba.data(), table.Rgba.size() * sizeof(float)));
  EXPECT_TRUE(AllFinite(table));
  rc->SetQuadrature(vtkOpticalModelVolumeMapper::ANALYTIC);
  const Output analytic = Execute(rc);
  double worst = 0, brightest = 0;
  for (std::size_t i = 0; i < analytic.Rgba.size(); ++i)
  {
    worst = std::max(worst, std::fabs(static_cast<double>(analytic.Rgba[i]) - table.Rgba[i]));
    brightest = std::max(brightest, static_cast<double>(analytic.Rgba[i]));
  }
  EXPECT_GT(brightest, 0.1); // the volume is seen
  // Same optics to rounding per piece (kernel.Preintegrated.ConstantColourEqualsAnalytic:
  // float radiances, a few 2^-24 per piece) over at most 82 pieces a ray (the blob's
  // 20-unit diagonal / the automatic 0.25, + 2 partial ones): 82 x 8 2^-24 = 3.9e-5.
  EXPECT_LE(worst, 3.9e-5);
}
