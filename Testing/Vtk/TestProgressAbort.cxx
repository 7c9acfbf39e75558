// Progress and abort through VTK under the STDThread backend, whose pool never runs work
// on the calling thread: the kernel reports between chunks of rows from the caller.
#include "VtkTestUtilities.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkVolume.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

using namespace vo_vtk_test;

namespace
{
constexpr int W = 64, H = 48;
const double Zero[3] = { 0, 0, 0 };

vtkSmartPointer<vtkImageData> Field()
{
  const int n[3] = { 12, 10, 9 };
  const double sp[3] = { 1, 1, 1 };
  return MakeImage(n, sp, Zero, [](double x, double y, double z) { return x + y + z; });
}

vtkSmartPointer<vtkVolumeProperty> Property()
{
  return MakeProperty({ { 0, 0.1 }, { 30, 0.5 } }, { { 0, { 1, 0.5, 0.2 } }, { 30, { 0.2, 0.5, 1 } } }, 1.0);
}

void LookAt(vtkCamera* cam)
{
  cam->SetFocalPoint(5.5, 4.5, 4);
  cam->SetPosition(5.5, 4.5, 30);
  cam->SetViewUp(0, 1, 0);
  cam->SetViewAngle(30);
}

/// Calls `f(fraction)` for every event `event` that `object` invokes with a double.
struct ProgressRecorder
{
  std::vector<double> Fractions;
  std::function<void(double)> Then;
  vtkNew<vtkCallbackCommand> Callback;
  ProgressRecorder(vtkObject* object, unsigned long event)
  {
    this->Callback->SetClientData(this);
    this->Callback->SetCallback([](vtkObject*, unsigned long, void* self, void* data) {
      auto* me = static_cast<ProgressRecorder*>(self);
      const double f = *static_cast<double*>(data);
      me->Fractions.push_back(f);
      if (me->Then)
      {
        me->Then(f);
      }
    });
    object->AddObserver(event, this->Callback);
  }
  /// Fractions strictly between 0 and 1: reports made while the work was running.
  int During() const
  {
    return static_cast<int>(std::count_if(
      this->Fractions.begin(), this->Fractions.end(), [](double f) { return f > 0 && f < 1; }));
  }
};

struct STDThreadBackend : ::testing::Test
{
  void SetUp() override { ASSERT_TRUE(vtkSMPTools::SetBackend("STDThread")); }
};

struct Window
{
  vtkNew<vtkRenderWindow> RenWin;
  vtkNew<vtkRenderer> Ren;
  vtkNew<vtkOpticalModelVolumeMapper> Mapper;
  Window()
  {
    this->RenWin->SetSize(W, H);
    this->RenWin->SetMultiSamples(0);
    this->RenWin->OffScreenRenderingOn();
    this->RenWin->AddRenderer(this->Ren);
    this->Mapper->SetInputData(Field());
    this->Mapper->SetSampleDistance(0.25);
    vtkNew<vtkVolume> vol;
    vol->SetMapper(this->Mapper);
    vol->SetProperty(Property());
    this->Ren->AddVolume(vol);
    LookAt(this->Ren->GetActiveCamera());
    this->Ren->ResetCameraClippingRange();
  }
};
}

TEST_F(STDThreadBackend, MapperReportsProgressDuringARender)
{
  Window win;
  ProgressRecorder progress(win.Mapper, vtkCommand::VolumeMapperRenderProgressEvent);
  win.RenWin->Render();
  EXPECT_GT(win.Mapper->GetLastNumberOfSamples(), 0);
  EXPECT_GE(progress.During(), 4) << "one report per chunk of rows";
  ASSERT_FALSE(progress.Fractions.empty());
  EXPECT_EQ(progress.Fractions.back(), 1.0);
  for (std::size_t i = 1; i < progress.Fractions.size(); ++i)
  {
    EXPECT_GT(progress.Fractions[i], progress.Fractions[i - 1]);
  }
}

// The window's abort check (AbortCheckEvent, SetAbortRender) stops the mapper after the
// first chunk: far fewer samples than a whole frame, and no further progress. The window
// invokes AbortCheckEvent at most every 0.2 s, so the first progress report waits 0.25 s
// before arming the observer: the next poll then surely asks it.
TEST_F(STDThreadBackend, RenderWindowAbortStopsTheMapper)
{
  Window win;
  win.RenWin->Render();
  const vtkIdType full = win.Mapper->GetLastNumberOfSamples();
  ASSERT_GT(full, 0);
  ProgressRecorder progress(win.Mapper, vtkCommand::VolumeMapperRenderProgressEvent);
  bool armed = false;
  progress.Then = [&](double) {
    if (!armed)
    {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      armed = true;
    }
  };
  vtkNew<vtkCallbackCommand> abort;
  abort->SetClientData(&armed);
  abort->SetCallback([](vtkObject* caller, unsigned long, void* armedFlag, void*) {
    if (*static_cast<bool*>(armedFlag))
    {
      static_cast<vtkRenderWindow*>(caller)->SetAbortRender(1);
    }
  });
  win.RenWin->AddObserver(vtkCommand::AbortCheckEvent, abort);
  win.Ren->GetActiveCamera()->Azimuth(1); // a new frame
  win.RenWin->Render();
  EXPECT_EQ(progress.Fractions.size(), 1u) << "stopped after the first chunk";
  EXPECT_LT(win.Mapper->GetLastNumberOfSamples(), full / 4);
}

// The ray caster reports ProgressEvent during RequestData and honours AbortExecute set by
// a progress observer: the output is then transparent.
TEST_F(STDThreadBackend, RayCasterReportsProgressAndHonoursAbortExecute)
{
  vtkNew<vtkCamera> cam;
  LookAt(cam);
  cam->SetClippingRange(1, 60);
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(Field());
  caster->SetVolumeProperty(Property());
  caster->SetCamera(cam);
  caster->SetOutputSize(W, H);
  caster->SetSampleDistance(0.25);
  {
    ProgressRecorder progress(caster, vtkCommand::ProgressEvent);
    caster->Update();
    EXPECT_GE(progress.During(), 4);
    caster->RemoveAllObservers();
  }
  const vtkIdType full = caster->GetLastNumberOfSamples();
  ASSERT_GT(full, 0);

  ProgressRecorder progress(caster, vtkCommand::ProgressEvent);
  progress.Then = [&](double f) {
    if (f > 0 && f < 1)
    {
      caster->SetAbortExecute(1);
    }
  };
  caster->SetSampleDistance(0.2); // re-execute
  caster->Update();
  EXPECT_EQ(progress.During(), 1) << "stopped after the first chunk";
  EXPECT_LT(caster->GetLastNumberOfSamples(), full / 4);
  auto* t = vtkFloatArray::SafeDownCast(caster->GetOutput()->GetPointData()->GetArray("Transmittance"));
  ASSERT_NE(t, nullptr);
  for (vtkIdType i = 0; i < t->GetNumberOfTuples(); ++i)
  {
    ASSERT_EQ(t->GetValue(i), 1.f) << "an aborted render is transparent";
  }
}
