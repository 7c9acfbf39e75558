// Progressive refinement in the ray caster and the mapper, and the mapper's level of
// detail for interactive frames (vtkRenderWindow::DesiredUpdateRate). Speeds are measured
// by Examples/Interactive, not asserted here; these tests check what each frame holds.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkPlaneSource.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>

using namespace vo_vtk_test;

namespace
{
constexpr int W = 150, H = 110;

/// The pixel at the lower-left corner of (x, y)'s s x s square.
int Anchor(int x, int y, int s)
{
  return (y / s * s) * W + x / s * s;
}

bool SamePixel(const Output& a, int i, const Output& b, int j)
{
  return std::memcmp(&a.Rgba[4 * i], &b.Rgba[4 * j], 4 * sizeof(float)) == 0 && a.T[i] == b.T[j];
}

struct Caster
{
  vtkNew<vtkOpticalModelRayCaster> Filter;
  vtkNew<vtkCamera> Camera;
  vtkSmartPointer<vtkVolumeProperty> Property = MapperBlobProperty();
  Caster()
  {
    LookAtMapperBlob(this->Camera);
    this->Filter->SetInputData(MapperBlob());
    this->Filter->SetVolumeProperty(this->Property);
    this->Filter->SetCamera(this->Camera);
    this->Filter->SetOutputSize(W, H);
    this->Filter->SetSampleDistance(0.2);
  }
};

/// The caster's output arrays as they are (no update).
Output CurrentOutput(vtkOpticalModelRayCaster* filter)
{
  Output o;
  o.W = W;
  o.H = H;
  vtkImageData* out = filter->GetOutput();
  auto* rad = vtkFloatArray::SafeDownCast(out->GetPointData()->GetArray("Radiance"));
  auto* tr = vtkFloatArray::SafeDownCast(out->GetPointData()->GetArray("Transmittance"));
  if (rad && tr && rad->GetNumberOfTuples() == W * H && tr->GetNumberOfTuples() == W * H)
  {
    o.Rgba.assign(rad->GetPointer(0), rad->GetPointer(0) + 4 * W * H);
    o.T.assign(tr->GetPointer(0), tr->GetPointer(0) + W * H);
  }
  return o;
}

/// Copies the output at each LevelEvent, and optionally aborts after level StopAfter.
struct LevelRecorder
{
  vtkOpticalModelRayCaster* Filter = nullptr;
  std::vector<Output> Levels;
  std::vector<std::array<int, 2>> Calls;
  int StopAfter = -1;
  vtkNew<vtkCallbackCommand> Callback;

  explicit LevelRecorder(vtkOpticalModelRayCaster* filter)
    : Filter(filter)
  {
    this->Callback->SetClientData(this);
    this->Callback->SetCallback([](vtkObject*, unsigned long, void* self, void* data) {
      auto* r = static_cast<LevelRecorder*>(self);
      const int* which = static_cast<const int*>(data);
      r->Calls.push_back({ which[0], which[1] });
      r->Levels.push_back(CurrentOutput(r->Filter));
      if (which[0] == r->StopAfter)
      {
        r->Filter->SetAbortExecute(1);
      }
    });
    filter->AddObserver(vtkOpticalModelRayCaster::LevelEvent, this->Callback);
  }
};
}

TEST(ProgressiveRayCaster, LevelsShowCastPixelsAndTheOutputIsTheOnePassImage)
{
  Caster c;
  const Output reference = Execute(c.Filter);
  ASSERT_FALSE(Transparent(reference));
  constexpr int N = 4;
  c.Filter->SetProgressiveLevels(N);
  LevelRecorder recorder(c.Filter);
  const Output out = Execute(c.Filter);
  EXPECT_EQ(out.Rgba, reference.Rgba);
  EXPECT_EQ(out.T, reference.T);
  ASSERT_EQ(recorder.Calls.size(), static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k)
  {
    EXPECT_EQ(recorder.Calls[k][0], k);
    EXPECT_EQ(recorder.Calls[k][1], N + 1);
    // Level k has cast the 2^(N-k) lattice; every pixel holds the one-pass pixel at the
    // corner of its square.
    const int s = 1 << (N - k);
    for (int y = 0; y < H; ++y)
    {
      for (int x = 0; x < W; ++x)
      {
        ASSERT_EQ(recorder.Levels[k].T.size(), static_cast<std::size_t>(W * H));
        ASSERT_TRUE(SamePixel(recorder.Levels[k], y * W + x, reference, Anchor(x, y, s)))
          << "level " << k << ", pixel " << x << ", " << y;
      }
    }
  }
}

TEST(ProgressiveRayCaster, AbortAfterALevelLeavesAValidImage)
{
  Caster c;
  const Output reference = Execute(c.Filter);
  c.Filter->SetProgressiveLevels(3);
  LevelRecorder recorder(c.Filter);
  recorder.StopAfter = 1;
  c.Filter->Update();
  const Output out = CurrentOutput(c.Filter);
  ASSERT_EQ(recorder.Calls.size(), 2u);
  ASSERT_EQ(out.T.size(), static_cast<std::size_t>(W * H));
  ASSERT_TRUE(AllFinite(out));
  const int s = 1 << (3 - 1);
  int copies = 0;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      const int i = y * W + x;
      const bool cast = SamePixel(out, i, reference, i);
      ASSERT_TRUE(cast || SamePixel(out, i, reference, Anchor(x, y, s))) << x << ", " << y;
      copies += !cast;
    }
  }
  EXPECT_GT(copies, 0) << "the abort stopped the refinement";
  c.Filter->SetAbortExecute(0);
}

namespace
{
struct Window
{
  vtkNew<vtkRenderWindow> RenWin;
  vtkNew<vtkRenderer> Ren;
  vtkNew<vtkOpticalModelVolumeMapper> Mapper;
  vtkNew<vtkVolume> Volume;
  explicit Window(bool withGeometry)
  {
    this->RenWin->SetSize(W, H);
    this->RenWin->SetMultiSamples(0);
    this->RenWin->OffScreenRenderingOn();
    this->RenWin->AddRenderer(this->Ren);
    this->Ren->SetBackground(0.2, 0.3, 0.1);
    this->Mapper->SetInputData(MapperBlob());
    this->Mapper->SetSampleDistance(0.2);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(MapperBlobProperty());
    this->Ren->AddVolume(this->Volume);
    if (withGeometry)
    {
      // An opaque plane through the blob: rays stop at its depth.
      vtkNew<vtkPlaneSource> plane;
      plane->SetOrigin(-2, -2, 6.0);
      plane->SetPoint1(9, -2, 6.0);
      plane->SetPoint2(-2, 7, 6.0);
      vtkNew<vtkPolyDataMapper> pm;
      pm->SetInputConnection(plane->GetOutputPort());
      vtkNew<vtkActor> actor;
      actor->SetMapper(pm);
      actor->GetProperty()->LightingOff();
      actor->GetProperty()->SetColor(0, 0.8, 0.3);
      this->Ren->AddActor(actor);
    }
    LookAtMapperBlob(this->Ren->GetActiveCamera());
    this->Ren->ResetCameraClippingRange();
  }
  std::vector<float> Pixels() { return RenderedRgb(this->RenWin, W, H); }
};
}

TEST(ProgressiveMapper, StillFrameIsTheOnePassFrameBitForBit)
{
  for (bool geometry : { false, true })
  {
    Window win(geometry);
    const std::vector<float> onePass = win.Pixels();
    int progressCalls = 0;
    vtkNew<vtkCallbackCommand> count;
    count->SetClientData(&progressCalls);
    count->SetCallback([](vtkObject*, unsigned long, void* n, void*) { ++*static_cast<int*>(n); });
    win.Mapper->AddObserver(vtkCommand::VolumeMapperRenderProgressEvent, count);
    win.Mapper->SetProgressiveLevels(5);
    const std::vector<float> progressive = win.Pixels();
    EXPECT_EQ(progressive, onePass) << (geometry ? "with" : "without") << " opaque geometry";
    // Six levels, one chunk or more per pass: more progress reports than the one-pass
    // render's RenderChunkCount(110) = 8 chunks.
    EXPECT_GT(progressCalls, 8);
    EXPECT_EQ(win.Mapper->GetLastImageSampleDistance(), 1.0);
  }
}

TEST(LevelOfDetail, InteractiveFramesCoarsenToTheBudgetAndStillFramesAreFull)
{
  Window win(true);
  const std::vector<float> still = win.Pixels();
  EXPECT_EQ(win.Mapper->GetLastImageSampleDistance(), 1.0);
  // A budget far below the full frame's time: the next frame casts fewer rays, within
  // the largest image sample distance.
  win.RenWin->SetDesiredUpdateRate(1.0e5);
  win.Pixels();
  const double coarse = win.Mapper->GetLastImageSampleDistance();
  EXPECT_GT(coarse, 1.0);
  EXPECT_LE(coarse, win.Mapper->GetMaximumImageSampleDistance());
  EXPECT_EQ(win.Mapper->GetLastSampleDistance(), 0.2 * win.Mapper->GetInteractiveSampleDistanceFactor());
  win.Mapper->SetMaximumImageSampleDistance(3.0);
  win.Pixels();
  EXPECT_LE(win.Mapper->GetLastImageSampleDistance(), 3.0);
  // Progressive refinement is for still frames: an interactive one is one pass.
  win.Mapper->SetProgressiveLevels(4);
  win.Pixels();
  EXPECT_GT(win.Mapper->GetLastImageSampleDistance(), 1.0);
  // Back to a still rate (vtkRenderWindowInteractor's StillUpdateRate): full quality,
  // the first frame's pixels.
  win.RenWin->SetDesiredUpdateRate(0.0001);
  EXPECT_EQ(win.Pixels(), still);
  EXPECT_EQ(win.Mapper->GetLastImageSampleDistance(), 1.0);
  EXPECT_EQ(win.Mapper->GetLastSampleDistance(), 0.2);
  // Without AutoAdjustSampleDistances an interactive frame is full quality too.
  win.Mapper->AutoAdjustSampleDistancesOff();
  win.RenWin->SetDesiredUpdateRate(1.0e5);
  EXPECT_EQ(win.Pixels(), still);
  EXPECT_EQ(win.Mapper->GetLastImageSampleDistance(), 1.0);
}

TEST(LevelOfDetail, AGenerousBudgetKeepsEveryPixel)
{
  Window win(false);
  const std::vector<float> still = win.Pixels();
  // 0.9 s per frame is interactive (below a second) but far more than this small frame
  // needs: every pixel is cast, only the sample distance is coarser.
  win.RenWin->SetDesiredUpdateRate(1.0 / 0.9);
  win.Pixels();
  EXPECT_EQ(win.Mapper->GetLastImageSampleDistance(), 1.0);
  EXPECT_EQ(win.Mapper->GetLastSampleDistance(), 0.4);
}
