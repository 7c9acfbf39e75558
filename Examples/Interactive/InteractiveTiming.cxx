// volumeoptics-interactive-timing: the numbers of docs/progressive.md, on the CT head.
//
//   window    the window path's cost: vtkOpticalModelVolumeMapper in a render window
//             against vtkOpticalModelRayCaster (no window) on the same scene, same run
//   peeling   the same with a translucent plane through the head under dual depth
//             peeling for volumes (ParaView's default): the mapper renders every stage
//   levels    progressive refinement: the time at which each level is complete, as a
//             fraction of the whole render (the lecture's table beside it), and the
//             progressive render's total against a one-pass render
//   lod       level of detail: still frames, then interactive frames at several desired
//             update rates (vtkRenderWindow::SetDesiredUpdateRate, as an interactor sets
//             it), rotating the camera between frames; the frame time against 1 / rate
//
// Times are medians of repeated frames; the load average is printed with them.
#include "CTHeadScene.h"

#include "vtkActor.h"
#include "vtkCallbackCommand.h"
#include "vtkCellArray.h"
#include "vtkCamera.h"
#include "vtkCommand.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpticalModelRayCaster.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace
{
void PrintHeader(vtkRenderWindow* window)
{
  std::printf("VTK %s; %s, %d CPUs; OpenGL: %s; load average %s\n", voex::VtkVersion().c_str(),
    voex::CpuModel().c_str(), voex::LogicalCpuCount(),
    window ? voex::GLRendererName(window).c_str() : "-", voex::LoadAverage().c_str());
}

struct MapperWindow
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkVolume> Volume;
  MapperWindow(vtkVolumeMapper* mapper, vtkImageData* head, vtkVolumeProperty* property, int w, int h)
  {
    this->Window->SetSize(w, h);
    this->Window->SetMultiSamples(0);
    this->Window->OffScreenRenderingOn();
    this->Window->AddRenderer(this->Renderer);
    this->Volume->SetMapper(mapper);
    this->Volume->SetProperty(property);
    this->Renderer->AddVolume(this->Volume);
    voex::SetupCTHeadCamera(this->Renderer->GetActiveCamera(), head);
    this->Window->SetDesiredUpdateRate(0.0001); // vtkRenderWindowInteractor's still rate
  }
  /// One frame, ms (the camera turned by `degrees` first).
  double Frame(double degrees = 0)
  {
    if (degrees != 0)
    {
      this->Renderer->GetActiveCamera()->Azimuth(degrees);
      this->Renderer->ResetCameraClippingRange();
    }
    const double t0 = voex::NowMs();
    this->Window->Render();
    return voex::NowMs() - t0;
  }
};

/// A translucent square (opacity 0.5) facing the camera through the middle of the head,
/// over the central half of the view, drawn under dual depth peeling for volumes.
void AddPeeledPlane(vtkRenderer* renderer, vtkImageData* head)
{
  double b[6];
  head->GetBounds(b);
  const double y = 0.5 * (b[2] + b[3]);
  const double x0 = 0.75 * b[0] + 0.25 * b[1], x1 = 0.25 * b[0] + 0.75 * b[1];
  const double z0 = 0.75 * b[4] + 0.25 * b[5], z1 = 0.25 * b[4] + 0.75 * b[5];
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(x0, y, z0);
  points->InsertNextPoint(x1, y, z0);
  points->InsertNextPoint(x1, y, z1);
  points->InsertNextPoint(x0, y, z1);
  vtkNew<vtkCellArray> quad;
  const vtkIdType ids[4] = { 0, 1, 2, 3 };
  quad->InsertNextCell(4, ids);
  vtkNew<vtkPolyData> plane;
  plane->SetPoints(points);
  plane->SetPolys(quad);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(plane);
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(0.2, 0.9, 0.3);
  actor->GetProperty()->SetOpacity(0.5);
  renderer->AddActor(actor);
  renderer->SetUseDepthPeeling(1);
  renderer->SetUseDepthPeelingForVolumes(true);
}

void WindowPath(vtkImageData* head, vtkVolumeProperty* property, int frames, bool peeled)
{
  std::printf("\n## window path%s: mapper in a window vs the ray caster (median of %d frames)\n",
    peeled ? " under depth peeling, a translucent plane through the head" : "", frames);
  std::printf("| size | ray caster ms | mapper window ms | mapper TimeToDraw ms | window / caster |%s\n",
    peeled ? " peeling stages | not peeled ms | peeled / not peeled |" : "");
  std::printf("|---|---|---|---|---|%s\n", peeled ? "---|---|---|" : "");
  for (int size : { 256, 512 })
  {
    vtkNew<vtkOpticalModelVolumeMapper> mapper, notPeeledMapper;
    mapper->SetInputData(head);
    notPeeledMapper->SetInputData(head);
    MapperWindow win(mapper, head, property, size, size);
    // Peeled: the same plane without peeling for volumes (the volume drawn after it).
    std::unique_ptr<MapperWindow> notPeeled;
    if (peeled)
    {
      AddPeeledPlane(win.Renderer, head);
      notPeeled.reset(new MapperWindow(notPeeledMapper, head, property, size, size));
      AddPeeledPlane(notPeeled->Renderer, head);
      notPeeled->Renderer->SetUseDepthPeelingForVolumes(false);
    }
    vtkNew<vtkOpticalModelRayCaster> caster;
    caster->SetInputData(head);
    caster->SetVolumeProperty(property);
    caster->SetCamera(win.Renderer->GetActiveCamera());
    caster->SetOutputSize(size, size);
    caster->ResetClippingRangeOff(); // the window's own clipping range, as the mapper
    win.Frame();
    caster->Update();
    std::vector<double> casterMs, windowMs, drawMs, notPeeledMs;
    for (int f = 0; f < frames; ++f)
    {
      // Alternate them so that load changes hit all alike.
      windowMs.push_back(win.Frame());
      if (peeled)
      {
        notPeeledMs.push_back(notPeeled->Frame());
      }
      drawMs.push_back(1000.0 * mapper->GetTimeToDraw());
      caster->Modified();
      const double t0 = voex::NowMs();
      caster->Update();
      casterMs.push_back(voex::NowMs() - t0);
    }
    const double c = voex::Median(casterMs), w = voex::Median(windowMs);
    std::printf("| %d | %.1f | %.1f | %.1f | %.3f |", size, c, w, voex::Median(drawMs), w / c);
    if (peeled)
    {
      const double n = voex::Median(notPeeledMs);
      std::printf(" %d | %.1f | %.3f |", mapper->GetLastNumberOfPeelingStages(), n, w / n);
    }
    std::printf("\n");
  }
}

void Levels(vtkImageData* head, vtkVolumeProperty* property, int size, int levels, int repeats)
{
  vtkNew<vtkCamera> camera;
  voex::SetupCTHeadCamera(camera, head);
  vtkNew<vtkOpticalModelRayCaster> caster;
  caster->SetInputData(head);
  caster->SetVolumeProperty(property);
  caster->SetCamera(camera);
  caster->SetOutputSize(size, size);
  caster->Update(); // builds the volume and the table once
  struct Clock
  {
    double Start = 0;
    std::vector<double> Done;
  } clock;
  vtkNew<vtkCallbackCommand> onLevel;
  onLevel->SetClientData(&clock);
  onLevel->SetCallback([](vtkObject*, unsigned long, void* data, void*) {
    auto* c = static_cast<Clock*>(data);
    c->Done.push_back(voex::NowMs() - c->Start);
  });
  caster->AddObserver(vtkOpticalModelRayCaster::LevelEvent, onLevel);
  std::vector<std::vector<double>> fraction(levels + 1);
  std::vector<double> progressiveMs, onePassMs;
  for (int r = 0; r < repeats; ++r)
  {
    caster->SetProgressiveLevels(0);
    caster->Modified();
    double t0 = voex::NowMs();
    caster->Update();
    onePassMs.push_back(voex::NowMs() - t0);
    caster->SetProgressiveLevels(levels);
    clock.Done.clear();
    clock.Start = voex::NowMs();
    caster->Update();
    const double total = voex::NowMs() - clock.Start;
    progressiveMs.push_back(total);
    for (std::size_t k = 0; k < clock.Done.size(); ++k)
    {
      fraction[k].push_back(100.0 * clock.Done[k] / total);
    }
    fraction[levels].push_back(100.0);
  }
  const char* lecture[] = { "3.4", "7.3", "13.6", "28.9", "45.4", "100" };
  std::printf("\n## progressive levels: %d x %d, %d levels (median of %d renders)\n", size, size,
    levels + 1, repeats);
  std::printf("| level | pixels cast | time done, %% (measured) | lecture |\n|---|---|---|---|\n");
  for (int k = 0; k <= levels; ++k)
  {
    const int s = 1 << (levels - k);
    const double pixels = 100.0 * ((size + s - 1) / s) * ((size + s - 1) / s) / (double(size) * size);
    std::printf("| %d (stride %d) | %.2f %% | %.1f | %s |\n", k, s, pixels,
      voex::Median(fraction[k]), levels == 5 ? lecture[k] : "-");
  }
  std::printf("one-pass %.1f ms, progressive %.1f ms (ratio %.3f)\n", voex::Median(onePassMs),
    voex::Median(progressiveMs), voex::Median(progressiveMs) / voex::Median(onePassMs));
}

void LevelOfDetail(vtkImageData* head, vtkVolumeProperty* property, int w, int h, int frames)
{
  std::printf("\n## level of detail: %d x %d, camera turned 2 degrees per frame\n", w, h);
  std::printf("| mapper | frame | target ms | median ms (last %d) | median / target | image "
              "sample distance |\n|---|---|---|---|---|---|\n",
    frames);
  vtkNew<vtkOpticalModelVolumeMapper> ours;
  ours->SetInputData(head);
  vtkNew<vtkFixedPointVolumeRayCastMapper> fixedPoint;
  fixedPoint->SetInputData(head);
  const std::pair<const char*, vtkVolumeMapper*> mappers[] = { { "this mapper", ours },
    { "vtkFixedPointVolumeRayCastMapper", fixedPoint } };
  for (const auto& m : mappers)
  {
    MapperWindow win(m.second, head, property, w, h);
    win.Frame();
    std::vector<double> still;
    for (int f = 0; f < 3; ++f)
    {
      still.push_back(win.Frame(2));
    }
    const double stillMs = voex::Median(still);
    std::printf("| %s | still | - | %.1f | - | 1 |\n", m.first, stillMs);
    for (double rate : { 2.0, 5.0, 10.0, 15.0 })
    {
      win.Window->SetDesiredUpdateRate(rate);
      std::vector<double> ms, isd;
      for (int f = 0; f < 2 * frames; ++f) // the first half lets the estimate settle
      {
        const double t = win.Frame(2);
        if (f >= frames)
        {
          ms.push_back(t);
          isd.push_back(m.second == ours.Get() ? ours->GetLastImageSampleDistance()
                                               : fixedPoint->GetImageSampleDistance());
        }
      }
      const double median = voex::Median(ms);
      std::printf("| %s | %.0f /s | %.1f | %.1f | %.2f | %.2f (still / interactive %.1fx) |\n",
        m.first, rate, 1000.0 / rate, median, median * rate / 1000.0, voex::Median(isd),
        stillMs / median);
      win.Window->SetDesiredUpdateRate(0.0001);
    }
  }
}
}

int main(int argc, char* argv[])
{
  voex::Options opt(argc, argv, { "help" });
  if (opt.Has("help") || !opt.CheckKnown({ "data", "part", "frames", "help" }))
  {
    std::cout << "usage: volumeoptics-interactive-timing [--data DIR] [--part window|peeling|levels|lod|all]\n"
                 "       [--frames N]   (run under xvfb-run; see docs/progressive.md)\n";
    return opt.Has("help") ? 0 : 1;
  }
  auto head = voex::ReadCTHead(opt.Get("data", voex::DefaultDataDirectory()));
  if (!head)
  {
    return 1;
  }
  auto property = voex::MakeCTHeadProperty();
  const std::string part = opt.Get("part", "all");
  const int frames = opt.GetInt("frames", 9);
  {
    vtkNew<vtkOpticalModelVolumeMapper> probe;
    probe->SetInputData(head);
    MapperWindow win(probe, head, property, 64, 64);
    win.Frame();
    PrintHeader(win.Window);
  }
  if (part == "window" || part == "all")
  {
    WindowPath(head, property, frames, false);
  }
  if (part == "peeling")
  {
    WindowPath(head, property, frames, true);
  }
  if (part == "levels" || part == "all")
  {
    Levels(head, property, 512, 5, frames);
    Levels(head, property, 1024, 5, std::max(3, frames / 3));
  }
  if (part == "lod" || part == "all")
  {
    LevelOfDetail(head, property, 1024, 768, frames);
  }
  return 0;
}
