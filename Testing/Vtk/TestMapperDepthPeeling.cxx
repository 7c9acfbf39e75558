// The mapper under vtkDualDepthPeelingPass (a renderer with UseDepthPeeling and
// UseDepthPeelingForVolumes, ParaView's defaults): a translucent plane in front of,
// behind and through the volume is composited in depth order. The expected image is
// computed from separate renders: (C, T) the volume's image over black and its
// transmittance (from its images over black and over white), (P, Tp) the plane's, and for
// the plane through the volume the two halves of the volume cut at the plane by a
// clipping plane (an exact cut on the same sample lattice, as the peeling's depth
// segments are: TestDepthSegments): nearer over farther, L = L_near + T_near L_far.
#include "VtkTestUtilities.h"

#include "vtkOpticalModelVolumeMapper.h"

#include "vtkActor.h"
#include "vtkPlane.h"
#include "vtkPlaneSource.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"

#include <algorithm>
#include <iostream>

using namespace vo_vtk_test;

namespace
{
constexpr int Size = 72; // window pixels per side

struct Scene
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkOpticalModelVolumeMapper> Mapper;
  vtkNew<vtkVolume> Volume;
  vtkNew<vtkPlaneSource> PlaneSource;
  vtkNew<vtkActor> Plane;

  Scene()
  {
    this->Window->SetOffScreenRendering(1);
    this->Window->SetSize(Size, Size);
    this->Window->SetMultiSamples(0);
    this->Window->AddRenderer(this->Renderer);
    this->Renderer->SetUseDepthPeeling(1);
    this->Renderer->SetUseDepthPeelingForVolumes(true);
    this->Renderer->SetMaximumNumberOfPeels(4);
    this->Renderer->SetOcclusionRatio(0.0);
    this->Mapper->SetInputData(MapperBlob());
    this->Mapper->SetAutoAdjustSampleDistances(false);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(MapperBlobProperty());
    this->Renderer->AddVolume(this->Volume);
    // A plane across the view, over part of the volume (x, y in [2, 9.5] x [1, 8]).
    this->PlaneSource->SetOrigin(2.0, 1.0, 0.0);
    this->PlaneSource->SetPoint1(9.5, 1.0, 0.0);
    this->PlaneSource->SetPoint2(2.0, 8.0, 0.0);
    vtkNew<vtkPolyDataMapper> planeMapper;
    planeMapper->SetInputConnection(this->PlaneSource->GetOutputPort());
    this->Plane->SetMapper(planeMapper);
    vtkProperty* p = this->Plane->GetProperty();
    p->SetColor(0.2, 0.9, 0.3);
    p->SetAmbient(1.0);
    p->SetDiffuse(0.0);
    p->SetSpecular(0.0);
    p->SetOpacity(0.5);
    this->Renderer->AddActor(this->Plane);
    vtkCamera* cam = this->Renderer->GetActiveCamera();
    cam->SetFocalPoint(5.75, 5.7, 6.0);
    cam->SetPosition(5.75, 5.7, 40.0);
    cam->SetViewUp(0, 1, 0);
    cam->SetViewAngle(30);
    this->Renderer->ResetCameraClippingRange(-1, 13, -1, 13, -6, 20);
  }

  void PlaceAt(double z)
  {
    this->PlaneSource->SetCenter(5.75, 4.5, z);
  }

  /// The window over black and its transmittance (from the image over white), 8-bit RGB.
  void Capture(std::vector<float>& radiance, std::vector<float>& transmittance)
  {
    this->Renderer->SetBackground(0, 0, 0);
    radiance = RenderedRgb(this->Window, Size, Size);
    this->Renderer->SetBackground(1, 1, 1);
    transmittance = RenderedRgb(this->Window, Size, Size);
    for (std::size_t i = 0; i < radiance.size(); ++i)
    {
      transmittance[i] -= radiance[i];
    }
    this->Renderer->SetBackground(0, 0, 0);
  }
};

/// One 8-bit level.
constexpr float Level = 1.0f / 255.0f;
}

namespace
{
void CheckPlaneInFrontBehindAndThrough(int model)
{
  Scene scene;
  scene.Mapper->SetOpticalModel(model);
  std::vector<float> C, T, P, Tp, nearC, nearT, farC, farT, ignored;
  scene.Plane->SetVisibility(0);
  scene.Capture(C, T);
  const double planeDepths[3] = { 14.0, -3.0, 6.0 }; // in front, behind, through the core
  for (double z : planeDepths)
  {
    SCOPED_TRACE("plane at z = " + std::to_string(z));
    scene.PlaceAt(z);
    // The plane alone; the volume's halves nearer and farther than it.
    scene.Plane->SetVisibility(1);
    scene.Volume->SetVisibility(0);
    scene.Capture(P, Tp);
    scene.Plane->SetVisibility(0);
    scene.Volume->SetVisibility(1);
    const bool through = z > 0 && z < 11.9;
    if (through)
    {
      vtkNew<vtkPlane> keepNear, keepFar; // a clipping plane keeps where its normal points
      keepNear->SetOrigin(0, 0, z);
      keepNear->SetNormal(0, 0, 1);
      keepFar->SetOrigin(0, 0, z);
      keepFar->SetNormal(0, 0, -1);
      scene.Mapper->AddClippingPlane(keepNear);
      scene.Capture(nearC, nearT);
      scene.Mapper->RemoveAllClippingPlanes();
      scene.Mapper->AddClippingPlane(keepFar);
      scene.Capture(farC, farT);
      scene.Mapper->RemoveAllClippingPlanes();
    }
    scene.Plane->SetVisibility(1);
    const std::vector<float> both = RenderedRgb(scene.Window, Size, Size);
    EXPECT_GE(scene.Mapper->GetLastNumberOfPeelingStages(), 2) << "the mapper took part";

    // Rounding, in 8-bit levels: each image read is rounded (0.5 level), a transmittance
    // from two of them is within 1/255, which times what lies behind (<= 1) is one level;
    // and the pass keeps each layer's blend in 8-bit textures (its colour 0.5 level, its
    // alpha 0.5/255 times what lies behind, 0.5 level). Two layers: 0.5 (near) + 1 (its
    // T) + 0.5 (far) + 0.5 (the result) + 2 x 1 (the pass) = 4.5 levels; three layers
    // (through): 0.5 + 1 + (0.5 + 1 + 0.5) + 0.5 + 3 x 1 = 7 levels.
    const float tolerance = (through ? 7.0f : 4.5f) * Level;
    // Emission only has alpha 0 (T = 1): its image over white saturates, so T is not
    // read from it; and where light saturates the 8-bit image, sums are not compared.
    const bool emissionOnly = model == vtkOpticalModelVolumeMapper::EMISSION_ONLY;
    float worst = 0;
    int overlapping = 0, discriminating = 0;
    for (std::size_t i = 0; i < both.size(); ++i)
    {
      if (emissionOnly)
      {
        T[i] = 1;
        if (through)
        {
          nearT[i] = 1;
        }
        const float brightest = std::max({ both[i], C[i] + P[i], through ? nearC[i] : 0.0f });
        if (brightest >= 1 - Level)
        {
          continue;
        }
      }
      float expected;
      if (through)
      {
        expected = nearC[i] + nearT[i] * (P[i] + Tp[i] * farC[i]);
      }
      else if (z > 0)
      {
        expected = P[i] + Tp[i] * C[i];
      }
      else
      {
        expected = C[i] + T[i] * P[i];
      }
      worst = std::max(worst, std::fabs(both[i] - expected));
      // A wrong order differs here: the plane wholly behind the volume (what the mapper
      // showed before it took part) when it is in front or through, wholly in front when
      // it is behind.
      const float swapped = z > 0 ? C[i] + T[i] * P[i] : P[i] + Tp[i] * C[i];
      // The plane over volume with light or opacity.
      overlapping += P[i] > 8 * Level && (C[i] > 8 * Level || T[i] < 1 - 8 * Level);
      discriminating += std::fabs(swapped - expected) > 2 * tolerance;
    }
    EXPECT_LE(worst, tolerance) << "worst " << worst / Level << " levels";
    std::cout << "model " << model << ", plane at z = " << z << ": worst " << worst / Level
              << " levels\n";
    EXPECT_GT(overlapping, Size * Size / 20) << "the plane covers the volume";
    EXPECT_GT(discriminating, Size * Size / 50) << "the order is visible in the image";
  }
}
}

TEST(MapperDepthPeeling, TranslucentPlaneInFrontBehindAndThroughTheVolume)
{
  CheckPlaneInFrontBehindAndThrough(vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION);
}

// Emission only (alpha 0: the pass's encodings carry light without opacity) and
// absorption only (no light: the volume only darkens what lies behind it).
TEST(MapperDepthPeeling, EmissionOnlyAndAbsorptionOnlyUnderPeeling)
{
  for (int model :
    { vtkOpticalModelVolumeMapper::EMISSION_ONLY, vtkOpticalModelVolumeMapper::ABSORPTION_ONLY })
  {
    SCOPED_TRACE("optical model " + std::to_string(model));
    CheckPlaneInFrontBehindAndThrough(model);
  }
}

// Opaque geometry inside the volume ends the rays under the peeling too (the pass's opaque
// depth): the translucent plane in front over the volume-and-opaque image drawn without
// translucent geometry (no peeling; the mapper reads the depth buffer there).
TEST(MapperDepthPeeling, OpaqueGeometryInsideTheVolumeEndsTheRays)
{
  Scene scene;
  vtkNew<vtkPlaneSource> wallSource; // opaque, through the blob's core, over part of it
  wallSource->SetOrigin(4.0, 3.0, 5.0);
  wallSource->SetPoint1(11.0, 3.0, 5.0);
  wallSource->SetPoint2(4.0, 10.0, 5.0);
  vtkNew<vtkPolyDataMapper> wallMapper;
  wallMapper->SetInputConnection(wallSource->GetOutputPort());
  vtkNew<vtkActor> wall;
  wall->SetMapper(wallMapper);
  wall->GetProperty()->SetColor(0.9, 0.1, 0.8);
  wall->GetProperty()->SetAmbient(1.0);
  wall->GetProperty()->SetDiffuse(0.0);
  scene.Renderer->AddActor(wall);
  scene.PlaceAt(14.0);
  std::vector<float> V, T, P, Tp, alone, ignored;
  scene.Plane->SetVisibility(0);
  scene.Capture(V, T); // the volume over the wall, over the background
  wall->SetVisibility(0);
  scene.Capture(alone, ignored); // the volume without the wall
  wall->SetVisibility(1);
  scene.Plane->SetVisibility(1);
  scene.Volume->SetVisibility(0);
  wall->SetVisibility(0);
  scene.Capture(P, Tp);
  scene.Volume->SetVisibility(1);
  wall->SetVisibility(1);
  const std::vector<float> both = RenderedRgb(scene.Window, Size, Size);
  EXPECT_GE(scene.Mapper->GetLastNumberOfPeelingStages(), 2) << "the mapper took part";
  // Two layers, as the plane in front above: 4.5 levels.
  const float tolerance = 4.5f * Level;
  float worst = 0;
  int wallSeen = 0;
  for (std::size_t i = 0; i < both.size(); ++i)
  {
    worst = std::max(worst, std::fabs(both[i] - (P[i] + Tp[i] * V[i])));
    // Under the plane, where the wall changes what is seen of the volume.
    wallSeen += P[i] > 8 * Level && std::fabs(V[i] - alone[i]) > 10 * Level;
  }
  EXPECT_LE(worst, tolerance) << "worst " << worst / Level << " levels";
  std::cout << "opaque wall in the volume: worst " << worst / Level << " levels\n";
  EXPECT_GT(wallSeen, Size * Size / 50) << "the wall is seen through the plane";
}

// Off, the mapper does not take part (and draws its whole image in every stage).
TEST(MapperDepthPeeling, OffTakesNoPart)
{
  Scene scene;
  scene.PlaceAt(14.0);
  scene.Mapper->SetTakePartInDepthPeeling(false);
  scene.Window->Render();
  EXPECT_EQ(scene.Mapper->GetLastNumberOfPeelingStages(), 0);
  scene.Mapper->SetTakePartInDepthPeeling(true);
  scene.Window->Render();
  EXPECT_GE(scene.Mapper->GetLastNumberOfPeelingStages(), 2);
}
