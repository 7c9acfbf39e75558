// volumeoptics-compare: slices, iso-surfaces and direct volume rendering side by side
// (issue 13, "the comparison"; docs/comparison.md).
//
// One dataset, one vtkCamera shared by every renderer, one window of viewports, one PNG:
//   row 1: a colour-coded, scalar-clipped slice with the volume's outline | an iso-surface
//          at f0 | DVR with vtkOpticalModelVolumeMapper | the slice and the iso-surface
//          inside the DVR (the mapper stops each ray at the depth of opaque geometry)
//   row 2: DVR with a too sparse, a good and a too dense transfer function
//   row 3: DVR with each optical model the mapper has (read from its clamp range, so new
//          models appear here without changing the program)
// Each view's render time is printed. --check reads the written PNG back and verifies
// properties of the views against values computed independently from the data (see
// CheckViews); the test runs it on the analytic --synthetic volume.
#include "CTHeadScene.h"
#include "ComparisonScenes.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkClipPolyData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFlyingEdges3D.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkImageProperty.h"
#include "vtkImageSlice.h"
#include "vtkImageSliceMapper.h"
#include "vtkInteractorStyleTrackballCamera.h"
#include "vtkLookupTable.h"
#include "vtkNew.h"
#include "vtkLight.h"
#include "vtkMath.h"
#include "vtkOpticalModelVolumeMapper.h"
#include "vtkOutlineFilter.h"
#include "vtkPNGReader.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkTextActor.h"
#include "vtkTextProperty.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace
{
// Exit codes.
constexpr int ExitOk = 0;
constexpr int ExitFailure = 1;  // data missing or unreadable, no display, PNG not written
constexpr int ExitUsage = 2;    // bad command line
constexpr int ExitCheckFailed = 3;
constexpr int ExitDataMissing = 4; // the scene's files are absent (CTest skips on it)

/// Row 3: the optical models shown, in order, with their display names and the background
/// each is seen against. A model added to the mapper (the scattering models) is one more
/// line here; the layout follows the list's length.
struct ModelInfo
{
  int Model; ///< vtkOpticalModelVolumeMapper::OpticalModels
  const char* Name;
  double Background[3];
  /// Scattering models: the shadow method and the light paths per pixel and render (the
  /// view is rendered twice, and still frames of multiple scattering add up).
  int ShadowMethod = vtkOpticalModelVolumeMapper::SHADOW_RAYS;
  int SamplesPerPixel = 1;
  /// Scattering models: a headlight of irradiance 4 pi, so that an isotropic phase function
  /// (1 / (4 pi) per steradian) scatters as much light as the emission + absorption view
  /// emits (albedo = colour); the renderer's default headlight (1) would leave them dim.
  bool BrightHeadlight = false;
};
const ModelInfo ModelTable[] = {
  { vtkOpticalModelVolumeMapper::EMISSION_ONLY, "emission only", { 0, 0, 0 } },
  { vtkOpticalModelVolumeMapper::ABSORPTION_ONLY, "absorption only", { 1, 1, 1 } },
  { vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION, "emission + absorption", { 0, 0, 0 } },
  { vtkOpticalModelVolumeMapper::SINGLE_SCATTERING, "single scattering (headlight)", { 0, 0, 0 },
    vtkOpticalModelVolumeMapper::SHADOW_RAYS, 1, true },
  // A light volume: shadow rays per sample cost 60-80x emission + absorption (docs/scattering.md).
  { vtkOpticalModelVolumeMapper::SINGLE_SCATTERING_SHADOWS, "single scattering, shadows (light volume)",
    { 0, 0, 0 }, vtkOpticalModelVolumeMapper::LIGHT_VOLUME, 1, true },
  { vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING, "multiple scattering (2 x 4 paths/pixel)", { 0, 0, 0 },
    vtkOpticalModelVolumeMapper::SHADOW_RAYS, 4, true },
  { vtkOpticalModelVolumeMapper::AUTO, "Auto (planned, target error 1e-3)", { 0, 0, 0 } },
};

using vocmp::Dvr;
using vocmp::Scene;

/// A viewport: where it is, what it shows, and its render time.
struct View
{
  std::string Label;
  vtkSmartPointer<vtkRenderer> Renderer;
  vtkSmartPointer<vtkOpticalModelVolumeMapper> Mapper; // null for geometry-only views
  vtkSmartPointer<vtkTextActor> Text;
  double Background[3] = { 0, 0, 0 };
  double FirstMs = 0, SecondMs = 0;
};

struct Window
{
  vtkNew<vtkRenderWindow> RenderWindow;
  std::vector<View> Views;
  View* Slice = nullptr;
  View* Iso = nullptr;
  View* Combined = nullptr;
  View* Good = nullptr;
  View* Sparse = nullptr;
  View* Dense = nullptr;
  std::vector<View*> Models; ///< row 3, one per optical model
};

vtkSmartPointer<vtkImageSlice> MakeClippedSlice(const Scene& scene)
{
  // Colour coding of [lo, hi] (blue to red); values outside get alpha 0, i.e. they are
  // not drawn: the lecture's scalar clipping. No colour of the table is white or black,
  // so outline and background pixels are told apart from slice pixels in CheckViews.
  vtkNew<vtkLookupTable> table;
  table->SetTableRange(scene.ClipRange[0], scene.ClipRange[1]);
  table->SetHueRange(0.667, 0.0);
  table->SetSaturationRange(1, 1);
  table->SetValueRange(1, 1);
  table->SetAlphaRange(1, 1);
  table->SetNumberOfTableValues(256);
  table->SetBelowRangeColor(0, 0, 0, 0);
  table->SetAboveRangeColor(0, 0, 0, 0);
  table->UseBelowRangeColorOn();
  table->UseAboveRangeColorOn();
  table->Build();
  vtkNew<vtkImageSliceMapper> mapper;
  mapper->SetInputData(scene.Volume);
  mapper->SetOrientationToZ();
  mapper->SetSliceNumber(scene.SliceZ);
  auto slice = vtkSmartPointer<vtkImageSlice>::New();
  slice->SetMapper(mapper);
  slice->GetProperty()->SetLookupTable(table);
  slice->GetProperty()->UseLookupTableScalarRangeOn();
  slice->GetProperty()->SetInterpolationTypeToNearest(); // one colour per voxel
  return slice;
}

vtkSmartPointer<vtkActor> MakeOutline(const Scene& scene)
{
  vtkNew<vtkOutlineFilter> outline;
  outline->SetInputData(scene.Volume);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(outline->GetOutputPort());
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(1, 1, 1);
  actor->GetProperty()->LightingOff(); // exactly white
  return actor;
}

vtkSmartPointer<vtkActor> MakeIsoSurface(vtkAlgorithm* surface)
{
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(surface->GetOutputPort());
  mapper->ScalarVisibilityOff();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  vtkProperty* p = actor->GetProperty();
  p->SetColor(0.95, 0.9, 0.8);
  p->SetAmbient(0.25); // never black, even where the surface is seen edge-on
  p->SetDiffuse(0.75);
  p->SetSpecular(0.2);
  p->SetSpecularPower(20);
  return actor;
}

vtkSmartPointer<vtkVolume> MakeVolume(const Scene& scene, const Dvr& dvr, int model,
  vtkSmartPointer<vtkOpticalModelVolumeMapper>& mapperOut)
{
  mapperOut = vtkSmartPointer<vtkOpticalModelVolumeMapper>::New();
  // A pre-classified scene renders its RGBA volume; slice and iso-surface keep the scalars.
  mapperOut->SetInputData(dvr.Classified ? dvr.Classified.Get() : scene.Volume.Get());
  mapperOut->SetOpticalModel(model);
  // SampleDistance stays automatic: half the smallest voxel spacing.
  auto volume = vtkSmartPointer<vtkVolume>::New();
  volume->SetMapper(mapperOut);
  volume->SetProperty(dvr.Property);
  return volume;
}

/// Builds every view of the three rows into `w` (the camera is shared by all renderers).
void BuildViews(const Scene& scene, vtkCamera* camera, vtkFlyingEdges3D* contour, Window& w)
{
  auto addView = [&](const std::string& label, const double bg[3]) -> View&
  {
    w.Views.emplace_back();
    View& v = w.Views.back();
    v.Label = label;
    v.Renderer = vtkSmartPointer<vtkRenderer>::New();
    v.Renderer->SetActiveCamera(camera);
    std::copy(bg, bg + 3, v.Background);
    v.Renderer->SetBackground(bg[0], bg[1], bg[2]);
    return v;
  };
  const double black[3] = { 0, 0, 0 };
  const int ea = vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION;
  char text[256];
  w.Views.reserve(16); // the View* members below must stay valid

  // Row 1.
  std::snprintf(text, sizeof text, "slice z=%d, clipped to %g..%g", scene.SliceZ,
    scene.ClipRange[0], scene.ClipRange[1]);
  View& slice = addView(text, black);
  slice.Renderer->AddViewProp(MakeClippedSlice(scene));
  slice.Renderer->AddActor(MakeOutline(scene));
  std::snprintf(text, sizeof text, "iso-surface f0=%g", scene.IsoValue);
  View& iso = addView(text, black);
  iso.Renderer->AddActor(MakeIsoSurface(contour));
  View& dvr = addView("DVR (good TF)", black);
  dvr.Renderer->AddVolume(MakeVolume(scene, scene.Good, ea, dvr.Mapper));
  View& combined = addView("slice + iso in DVR", black);
  combined.Renderer->AddViewProp(MakeClippedSlice(scene));
  combined.Renderer->AddActor(MakeOutline(scene));
  // The iso-surface below the slice only, so that the slice is seen on the cut surface
  // instead of hidden inside it.
  vtkNew<vtkPlane> slicePlane;
  double origin[3], spacing[3];
  scene.Volume->GetOrigin(origin);
  scene.Volume->GetSpacing(spacing);
  slicePlane->SetOrigin(0, 0, origin[2] + scene.SliceZ * spacing[2]);
  slicePlane->SetNormal(0, 0, -1); // vtkClipPolyData keeps the side the normal points to
  vtkNew<vtkClipPolyData> below;
  below->SetInputConnection(contour->GetOutputPort());
  below->SetClipFunction(slicePlane);
  combined.Renderer->AddActor(MakeIsoSurface(below));
  combined.Renderer->AddVolume(MakeVolume(scene, scene.Good, ea, combined.Mapper));
  const std::size_t row1 = w.Views.size();

  // Row 2: the transfer function decides what DVR shows.
  View& sparse = addView("DVR, TF too sparse", black);
  sparse.Renderer->AddVolume(MakeVolume(scene, scene.Sparse, ea, sparse.Mapper));
  View& good = addView("DVR, TF good", black);
  good.Renderer->AddVolume(MakeVolume(scene, scene.Good, ea, good.Mapper));
  View& dense = addView("DVR, TF too dense", black);
  dense.Renderer->AddVolume(MakeVolume(scene, scene.Dense, ea, dense.Mapper));
  const std::size_t row2 = w.Views.size();

  // Row 3: the optical models of ModelTable (AUTO with the mapper's default TargetError).
  for (const ModelInfo& m : ModelTable)
  {
    const bool scattering = m.Model >= vtkOpticalModelVolumeMapper::SINGLE_SCATTERING &&
      m.Model <= vtkOpticalModelVolumeMapper::MULTIPLE_SCATTERING;
    if (scattering && scene.Good.Classified)
    {
      // Pre-classified voxels carry colour and opacity, not an albedo and an extinction:
      // the scattering models do not apply (the mapper would refuse them with an error).
      continue;
    }
    View& v = addView(std::string("DVR, ") + m.Name, m.Background);
    v.Renderer->AddVolume(MakeVolume(scene, scene.Good, m.Model, v.Mapper));
    v.Mapper->SetShadowMethod(m.ShadowMethod);
    v.Mapper->SetSamplesPerPixel(m.SamplesPerPixel);
    if (m.BrightHeadlight)
    {
      vtkNew<vtkLight> light;
      light->SetLightTypeToHeadlight();
      light->SetIntensity(4.0 * vtkMath::Pi());
      v.Renderer->AddLight(light);
    }
  }
  const std::size_t row3 = w.Views.size();

  // Viewports: each row split evenly; row 1 on top.
  const std::size_t rows[3][2] = { { 0, row1 }, { row1, row2 }, { row2, row3 } };
  for (int r = 0; r < 3; ++r)
  {
    const std::size_t count = rows[r][1] - rows[r][0];
    for (std::size_t c = 0; c < count; ++c)
    {
      View& v = w.Views[rows[r][0] + c];
      v.Renderer->SetViewport(double(c) / count, (2 - r) / 3.0, double(c + 1) / count, (3 - r) / 3.0);
    }
  }
  w.Slice = &w.Views[0];
  w.Iso = &w.Views[1];
  w.Combined = &w.Views[3];
  w.Good = &w.Views[2]; // the same size as the iso view: compared pixel by pixel
  w.Sparse = &w.Views[row1];
  w.Dense = &w.Views[row1 + 2];
  for (std::size_t i = row2; i < row3; ++i)
  {
    w.Models.push_back(&w.Views[i]);
  }
}

/// Labels, sized to the viewports; top left, white on dark and black on white views.
/// Returns the label height in pixels (CheckViews leaves that band out).
int AddLabels(Window& w, int windowHeight)
{
  const int rowHeight = windowHeight / 3;
  const int fontSize = std::max(9, std::min(20, rowHeight / 22));
  for (View& v : w.Views)
  {
    v.Text = vtkSmartPointer<vtkTextActor>::New();
    v.Text->SetInput(v.Label.c_str());
    vtkTextProperty* tp = v.Text->GetTextProperty();
    tp->SetFontSize(fontSize);
    tp->SetVerticalJustificationToTop();
    const double grey = v.Background[0] > 0.5 ? 0.0 : 1.0;
    tp->SetColor(grey, grey, grey);
    v.Text->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    v.Text->GetPositionCoordinate()->SetValue(0.02, 0.97);
    v.Renderer->AddViewProp(v.Text);
  }
  // The text's top sits 3% of the row below the viewport's top; two font sizes cover a
  // line with its descenders.
  return static_cast<int>(std::ceil(0.03 * rowHeight)) + 2 * fontSize + 4;
}

bool ParseSize(const std::string& s, int& width, int& height)
{
  int consumed = 0;
  if (std::sscanf(s.c_str(), "%dx%d%n", &width, &height, &consumed) != 2 ||
    consumed != static_cast<int>(s.size()))
  {
    return false;
  }
  return width >= 120 && width <= 8192 && height >= 90 && height <= 8192;
}

bool ParseInt(const std::string& s, int& value)
{
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || !end || *end || v < -1000000 || v > 1000000)
  {
    return false;
  }
  value = static_cast<int>(v);
  return true;
}

void Usage()
{
  std::cout
    << "usage: volumeoptics-compare [options]\n"
       "Slices, iso-surfaces and direct volume rendering of one dataset, one shared camera,\n"
       "one window of viewports, written to one PNG; a table of render times on stdout.\n"
       "  --scene NAME     the dataset (default ct-head; --list-scenes lists them; the\n"
       "                   gallery, docs/gallery.md, renders each)\n"
       "  --data DIR       directory holding the scenes' data (default $VOLUMEOPTICS_DATA_DIR\n"
       "                   or <repo>/data; scripts/fetch-data.sh DIR fetches it)\n"
       "  --synthetic N    instead of a scene, N^3 analytic Gaussian blobs (8 <= N <= 256)\n"
       "  --out FILE.png   output image (default <repo>/output/comparison.png)\n"
       "  --size WxH       window size in pixels (default 1600x1200; 120x90 .. 8192x8192)\n"
       "  --interactive    after writing the PNG, open the window with the usual VTK\n"
       "                   interaction (trackball camera; q quits); needs a display\n"
       "  --check          read the PNG back and check the views against the data\n"
       "                   (exit code 3 if a check fails; scalar-TF scenes only)\n"
       "  --check-nonempty read the PNG back and check only that no view is empty\n"
       "  --list-scenes    print the scene names, their titles and data files\n"
       "  --help           this text\n"
       "Exit codes: 0 success, 1 data unreadable/display/output failure, 2 bad command line,\n"
       "3 check failed, 4 the scene's data files are not in the data directory.\n"
       "Headless: run under xvfb-run -a -s \"-screen 0 1024x768x24\" (VTK needs an X server).\n";
}

// ---------------------------------------------------------------------------------------
// --check: properties of the written image, derived from the data.

/// Trilinear interpolation of the volume in index space, with the bounds the checks use.
class Field
{
public:
  explicit Field(vtkImageData* volume)
  {
    volume->GetDimensions(this->Dims);
    volume->GetOrigin(this->Origin);
    volume->GetSpacing(this->Spacing);
    vtkDataArray* a = volume->GetPointData()->GetScalars();
    this->Values.resize(a->GetNumberOfTuples());
    for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    {
      this->Values[i] = a->GetComponent(i, 0);
    }
    // G: a bound on |grad T| (per index unit): each partial derivative of the trilinear
    // interpolant is a convex combination of forward differences along its axis.
    // M: the largest mixed second difference over all cells: the off-diagonal entries of
    // the trilinear interpolant's Hessian (its diagonal is zero) are bounded by it.
    double maxDiff[3] = { 0, 0, 0 };
    for (int k = 0; k < this->Dims[2]; ++k)
    {
      for (int j = 0; j < this->Dims[1]; ++j)
      {
        for (int i = 0; i < this->Dims[0]; ++i)
        {
          const double f = this->At(i, j, k);
          if (i + 1 < this->Dims[0])
          {
            maxDiff[0] = std::max(maxDiff[0], std::abs(this->At(i + 1, j, k) - f));
          }
          if (j + 1 < this->Dims[1])
          {
            maxDiff[1] = std::max(maxDiff[1], std::abs(this->At(i, j + 1, k) - f));
          }
          if (k + 1 < this->Dims[2])
          {
            maxDiff[2] = std::max(maxDiff[2], std::abs(this->At(i, j, k + 1) - f));
          }
          if (i + 1 < this->Dims[0] && j + 1 < this->Dims[1])
          {
            this->M = std::max(this->M, std::abs(this->At(i + 1, j + 1, k) - this->At(i + 1, j, k) -
                                          this->At(i, j + 1, k) + f));
          }
          if (i + 1 < this->Dims[0] && k + 1 < this->Dims[2])
          {
            this->M = std::max(this->M, std::abs(this->At(i + 1, j, k + 1) - this->At(i + 1, j, k) -
                                          this->At(i, j, k + 1) + f));
          }
          if (j + 1 < this->Dims[1] && k + 1 < this->Dims[2])
          {
            this->M = std::max(this->M, std::abs(this->At(i, j + 1, k + 1) - this->At(i, j + 1, k) -
                                          this->At(i, j, k + 1) + f));
          }
        }
      }
    }
    this->G = std::sqrt(maxDiff[0] * maxDiff[0] + maxDiff[1] * maxDiff[1] + maxDiff[2] * maxDiff[2]);
  }

  double At(int i, int j, int k) const
  {
    return this->Values[(static_cast<std::size_t>(k) * this->Dims[1] + j) * this->Dims[0] + i];
  }

  double Trilinear(const double p[3]) const
  {
    int i0[3];
    double t[3];
    for (int a = 0; a < 3; ++a)
    {
      const double x = std::min(std::max(p[a], 0.0), this->Dims[a] - 1.0);
      i0[a] = std::min(static_cast<int>(x), this->Dims[a] - 2);
      t[a] = x - i0[a];
    }
    double f = 0;
    for (int c = 0; c < 8; ++c)
    {
      const int d[3] = { c & 1, (c >> 1) & 1, (c >> 2) & 1 };
      double w = 1;
      for (int a = 0; a < 3; ++a)
      {
        w *= d[a] ? t[a] : 1 - t[a];
      }
      f += w * this->At(i0[0] + d[0], i0[1] + d[1], i0[2] + d[2]);
    }
    return f;
  }

  /// The maximum of T along the part of the world ray eye + s dir (dir of unit length,
  /// from <= s <= to) inside the index box, sampled every `step` index units, and T at
  /// that part's ends. Returns false if it misses the box. Sampled maximum <= true
  /// maximum <= sampled maximum + G * step / 2 (G bounds |dT/ds| per index unit).
  bool RayMaximum(const double eye[3], const double dir[3], double step, double& maxT,
    double& entryT, double& exitT, double& indexPerWorld, double from = 0,
    double to = 1e300) const
  {
    double o[3], d[3];
    for (int a = 0; a < 3; ++a)
    {
      o[a] = (eye[a] - this->Origin[a]) / this->Spacing[a];
      d[a] = dir[a] / this->Spacing[a];
    }
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    indexPerWorld = len;
    for (double& x : d)
    {
      x /= len; // unit length in index space
    }
    double t0 = from * len, t1 = std::min(to, 1e300 / len) * len;
    for (int a = 0; a < 3; ++a)
    {
      const double hi = this->Dims[a] - 1.0;
      if (std::abs(d[a]) < 1e-15)
      {
        if (o[a] < 0 || o[a] > hi)
        {
          return false;
        }
        continue;
      }
      double ta = (0 - o[a]) / d[a], tb = (hi - o[a]) / d[a];
      if (ta > tb)
      {
        std::swap(ta, tb);
      }
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 < t1))
    {
      return false;
    }
    maxT = -1e300;
    const int n = static_cast<int>(std::ceil((t1 - t0) / step));
    for (int s = 0; s <= n; ++s)
    {
      const double t = std::min(t0 + s * step, t1);
      const double p[3] = { o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2] };
      const double f = this->Trilinear(p);
      maxT = std::max(maxT, f);
      if (s == 0)
      {
        entryT = f;
      }
      if (s == n)
      {
        exitT = f;
      }
    }
    return true;
  }

  int Dims[3];
  double Origin[3];
  double Spacing[3];
  std::vector<double> Values;
  double G = 0;
  double M = 0;
};

struct Rgb8
{
  int Width = 0, Height = 0;
  std::vector<unsigned char> Rgb; // bottom row first
  const unsigned char* At(int x, int y) const
  {
    return &this->Rgb[3 * (static_cast<std::size_t>(y) * this->Width + x)];
  }
};

bool ReadPNG(const std::string& path, Rgb8& image)
{
  vtkNew<vtkPNGReader> reader;
  if (!reader->CanReadFile(path.c_str()))
  {
    std::cerr << "check: cannot read back " << path << "\n";
    return false;
  }
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  vtkDataArray* a = data->GetPointData()->GetScalars();
  if (!a || a->GetNumberOfComponents() < 3)
  {
    std::cerr << "check: " << path << " is not an RGB image\n";
    return false;
  }
  image.Width = dims[0];
  image.Height = dims[1];
  image.Rgb.resize(3 * static_cast<std::size_t>(dims[0]) * dims[1]);
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      image.Rgb[3 * i + c] = static_cast<unsigned char>(a->GetComponent(i, c));
    }
  }
  return true;
}

/// Pixel bounds of a view in the window, and the world ray through a pixel's centre.
struct PixelRays
{
  PixelRays(View& v, int width, int height)
    : Renderer(v.Renderer)
  {
    const double* vp = v.Renderer->GetViewport();
    this->X0 = static_cast<int>(std::lround(vp[0] * width));
    this->X1 = static_cast<int>(std::lround(vp[2] * width));
    this->Y0 = static_cast<int>(std::lround(vp[1] * height));
    this->Y1 = static_cast<int>(std::lround(vp[3] * height));
  }
  void Ray(int x, int y, double eye[3], double dir[3]) const
  {
    double p[2][4];
    for (int z = 0; z < 2; ++z)
    {
      this->Renderer->SetDisplayPoint(x + 0.5, y + 0.5, z);
      this->Renderer->DisplayToWorld();
      this->Renderer->GetWorldPoint(p[z]);
      for (int a = 0; a < 3; ++a)
      {
        p[z][a] /= p[z][3];
      }
    }
    double len = 0;
    for (int a = 0; a < 3; ++a)
    {
      eye[a] = p[0][a];
      dir[a] = p[1][a] - p[0][a];
      len += dir[a] * dir[a];
    }
    len = std::sqrt(len);
    for (int a = 0; a < 3; ++a)
    {
      dir[a] /= len;
    }
  }
  vtkRenderer* Renderer;
  int X0, X1, Y0, Y1;
};

bool IsBackground(const unsigned char* px, const double bg[3])
{
  for (int c = 0; c < 3; ++c)
  {
    if (px[c] != static_cast<unsigned char>(std::lround(bg[c] * 255)))
    {
      return false;
    }
  }
  return true;
}

/// Every view shows something: not all its pixels are the background colour. PNG values
/// are 8-bit, hence finite.
bool CheckNonEmpty(Window& w, const Rgb8& image, int labelBand)
{
  bool ok = true;
  for (View& v : w.Views)
  {
    PixelRays r(v, image.Width, image.Height);
    long long shown = 0;
    for (int y = r.Y0; y < r.Y1 - labelBand; ++y)
    {
      for (int x = r.X0; x < r.X1; ++x)
      {
        shown += IsBackground(image.At(x, y), v.Background) ? 0 : 1;
      }
    }
    std::cout << "check: " << v.Label << ": " << shown << " non-background pixels\n";
    if (shown == 0)
    {
      std::cout << "check FAILED: view \"" << v.Label << "\" is empty\n";
      ok = false;
    }
  }
  return ok;
}

/// Where the ray eye + t dir meets the slice plane z = zPlane, as continuous (i, j) point
/// indices of `field`, and how many of the 4 points around it lie in [lo, hi]; false if
/// the ray runs along the plane, meets it behind the eye, or within the outer half voxel
/// (where the mapper's border handling decides).
bool SliceHit(const Field& field, int sliceZ, const double eye[3], const double dir[3],
  double lo, double hi, double& t, int& cornersInRange)
{
  if (std::abs(dir[2]) < 1e-9)
  {
    return false;
  }
  const double zPlane = field.Origin[2] + sliceZ * field.Spacing[2];
  t = (zPlane - eye[2]) / dir[2];
  const double qi = (eye[0] + t * dir[0] - field.Origin[0]) / field.Spacing[0];
  const double qj = (eye[1] + t * dir[1] - field.Origin[1]) / field.Spacing[1];
  if (t <= 0 || qi < 0.5 || qj < 0.5 || qi > field.Dims[0] - 1.5 || qj > field.Dims[1] - 1.5)
  {
    return false;
  }
  cornersInRange = 0;
  for (int c = 0; c < 4; ++c)
  {
    const double f = field.At(static_cast<int>(qi) + (c & 1), static_cast<int>(qj) + (c >> 1), sliceZ);
    cornersInRange += (f >= lo && f <= hi) ? 1 : 0;
  }
  return true;
}

struct Counter
{
  std::string Name;
  long long Checked = 0, Failed = 0;
  void Add(bool ok)
  {
    ++this->Checked;
    this->Failed += ok ? 0 : 1;
  }
};

/// The minimum of the opacity TF over [lo, hi] and of its colour's best channel there:
/// max over channels of the channel's minimum (sampled densely; the TFs are piecewise
/// linear, so their extrema over an interval are at the ends or at nodes, all of which a
/// 4096-point sampling of the small test TFs' node spacing resolves within 1e-3).
void TFMinima(vtkVolumeProperty* p, double lo, double hi, double& opacityMin, double& colourMin)
{
  opacityMin = 1e300;
  double channelMin[3] = { 1e300, 1e300, 1e300 };
  for (int s = 0; s <= 4096; ++s)
  {
    const double f = lo + (hi - lo) * s / 4096.0;
    opacityMin = std::min(opacityMin, p->GetScalarOpacity()->GetValue(f));
    double rgb[3];
    p->GetRGBTransferFunction()->GetColor(f, rgb);
    for (int c = 0; c < 3; ++c)
    {
      channelMin[c] = std::min(channelMin[c], rgb[c]);
    }
  }
  colourMin = std::max({ channelMin[0], channelMin[1], channelMin[2] });
}

/// The checks. Every pixel is either checked against a condition computed from the data
/// (not from the renderer) or left out because the condition is ambiguous there; a check
/// also fails if it examined too few pixels to mean anything.
bool CheckViews(const Scene& scene, Window& w, const std::string& path, int labelBand)
{
  Rgb8 image;
  if (!ReadPNG(path, image))
  {
    return false;
  }
  const Field field(scene.Volume);
  const double step = 0.1; // index units, for the ray maxima
  const double maxError = field.G * step / 2; // sampled max may be this much too low
  std::vector<Counter> counters;
  bool ok = true;
  // Each check must decide at least 0.25% of the smallest viewport's pixels, so that none
  // passes on a handful (e.g. when ambiguity bands cover everything on a coarse grid).
  long long minimumPixels = static_cast<long long>(image.Width) * image.Height;
  for (View& v : w.Views)
  {
    const PixelRays r(v, image.Width, image.Height);
    minimumPixels = std::min<long long>(minimumPixels, (r.X1 - r.X0) * (r.Y1 - r.Y0 - labelBand) / 400);
  }

  ok = CheckNonEmpty(w, image, labelBand) && ok;

  // 1. The slice: a pixel whose ray hits the slice rectangle at in-plane index point q
  // shows, with nearest interpolation, the colour of the voxel nearest to q. Where the
  // four voxels around q are all outside the clip range the pixel must be background;
  // where all four are inside it must not be (the lookup table has no black). Pixels of
  // the exactly white outline (the table has no white) in front of the slice and pixels
  // near a clip boundary are not examined.
  {
    Counter outside{ "slice: outside the clip range -> background" };
    Counter inside{ "slice: inside the clip range -> coloured" };
    View& v = *w.Slice;
    PixelRays r(v, image.Width, image.Height);
    const double lo = scene.ClipRange[0], hi = scene.ClipRange[1];
    long long outlinePixels = 0;
    for (int y = r.Y0; y < r.Y1 - labelBand; ++y)
    {
      for (int x = r.X0; x < r.X1; ++x)
      {
        double eye[3], dir[3], t;
        int nIn;
        r.Ray(x, y, eye, dir);
        if (!SliceHit(field, scene.SliceZ, eye, dir, lo, hi, t, nIn))
        {
          continue;
        }
        const unsigned char* px = image.At(x, y);
        const bool white = px[0] == 255 && px[1] == 255 && px[2] == 255;
        const bool bg = IsBackground(px, v.Background);
        if (white)
        {
          ++outlinePixels; // the outline in front of the slice: not examined
        }
        else if (nIn == 0)
        {
          outside.Add(bg);
        }
        else if (nIn == 4)
        {
          inside.Add(!bg);
        }
      }
    }
    counters.push_back(outside);
    counters.push_back(inside);
    std::cout << "check: slice: " << outlinePixels << " outline pixels over the slice left out\n";
  }

  // Per pixel of the iso-surface and DVR views: T_max, the maximum of the trilinear
  // interpolant T of the data along the pixel's ray (T is what the mapper samples, and
  // flying edges places its vertices where T = f0 on cell edges).
  auto forEachRay = [&](View& v, auto&& visit)
  {
    PixelRays r(v, image.Width, image.Height);
    for (int y = r.Y0; y < r.Y1 - labelBand; ++y)
    {
      for (int x = r.X0; x < r.X1; ++x)
      {
        double eye[3], dir[3], maxT, entryT, exitT, indexPerWorld;
        r.Ray(x, y, eye, dir);
        const bool hitsBox = field.RayMaximum(eye, dir, step, maxT, entryT, exitT, indexPerWorld);
        visit(image.At(x, y), hitsBox, maxT, std::max(entryT, exitT), indexPerWorld);
      }
    }
  };

  // 2. The iso-surface. On a flying-edges triangle, T differs from f0 by at most 3 M: its
  // vertices have T = f0, and linear interpolation of T over the triangle (which is f0)
  // errs by at most 1/2 max|v^T H v| <= 1/2 * 2 M * |v|^2 with |v| <= sqrt(3) (a cell's
  // diagonal). So a ray with T_max + maxError < f0 - 3M misses the surface: background.
  // A ray that enters and leaves the box below f0 - 3M and reaches T_max > f0 + 3M crosses
  // the surface (which separates the grid points above f0 from those below): shaded, and
  // with ambient 0.25 never black.
  const double delta = 3 * field.M;
  {
    Counter miss{ "iso: T_max < f0 - 3M -> background" };
    Counter hit{ "iso: T_max > f0 + 3M -> surface" };
    View& v = *w.Iso;
    forEachRay(v,
      [&](const unsigned char* px, bool hitsBox, double maxT, double endT, double)
      {
        const bool bg = IsBackground(px, v.Background);
        if (!hitsBox || maxT + maxError < scene.IsoValue - delta)
        {
          miss.Add(bg);
        }
        else if (maxT > scene.IsoValue + delta && endT < scene.IsoValue - delta)
        {
          hit.Add(!bg);
        }
      });
    counters.push_back(miss);
    counters.push_back(hit);
    std::cout << "check: G = " << field.G << " (|grad T| bound per index unit), M = " << field.M
              << " (mixed second difference), iso ambiguity 3M = " << delta << "\n";
  }

  // 3. The DVR footprints. A TF whose opacity is zero below z gives exactly background
  // where T_max + maxError < z (every sample the mapper takes is <= T_max: nothing is
  // emitted or absorbed). Where the opacity is at least a > 0 for f >= s, a ray with
  // T_max > s + G' d (d the mapper's sample distance in index units, G' = G) stays at f >= s
  // over at least 2d (T rises and falls at most G per index unit), so at least one whole
  // sampling segment of world length d_w has extinction >= a / u (VTK's opacity a per unit
  // distance u gives extinction -ln(1 - a) / u >= a / u): its opacity is at least
  // 1 - exp(-a d_w / u), and the pixel (radiance >= c_min (1 - T_end), c_min the brightest
  // channel's minimum over the TF's support) is at least c_min (1 - exp(-a d_w / u)).
  // That bound must exceed 2/255 (rounding and early termination's 1e-3) for the check
  // to be valid; it is verified.
  // colourBound >= 0 replaces c_min (see the optical-model row below).
  auto footprint = [&](View& v, vtkVolumeProperty* property, double zeroBelow, double visibleAbove,
                     bool checkVisible, const std::string& name, double colourBound = -1)
  {
    Counter none{ name + ": T_max < zero-opacity level -> background" };
    Counter some{ name + ": T_max well above the visible level -> not background" };
    const double dWorld = v.Mapper->GetLastSampleDistance();
    double range[2];
    scene.Volume->GetScalarRange(range);
    double aMin, cIgnored, aIgnored, cSupport;
    TFMinima(property, visibleAbove, range[1], aMin, cIgnored);
    TFMinima(property, zeroBelow, range[1], aIgnored, cSupport);
    // The premise of the background check: the TF's opacity is zero up to zeroBelow.
    double aBelow = 0;
    for (int s = 0; s <= 4096; ++s)
    {
      const double f = range[0] + (zeroBelow - range[0]) * s / 4096.0;
      aBelow = std::max(aBelow, property->GetScalarOpacity()->GetValue(f));
    }
    if (aBelow != 0)
    {
      std::cout << "check FAILED: " << name << ": the TF's opacity is not zero below " << zeroBelow
                << " (up to " << aBelow << ")\n";
      ok = false;
    }
    const double u = property->GetScalarOpacityUnitDistance();
    const double c = colourBound >= 0 ? colourBound : cSupport;
    const double brightness = c * (1 - std::exp(-aMin * dWorld / u));
    if (checkVisible && !(brightness > 2.0 / 255))
    {
      std::cout << "check FAILED: " << name << ": premise of the visibility check fails (bound "
                << brightness * 255 << "/255)\n";
      ok = false;
    }
    forEachRay(v,
      [&](const unsigned char* px, bool hitsBox, double maxT, double endT, double indexPerWorld)
      {
        const bool bg = IsBackground(px, v.Background);
        const double dIndex = dWorld * indexPerWorld;
        if (!hitsBox || maxT + maxError < zeroBelow)
        {
          none.Add(bg);
        }
        else if (checkVisible && maxT > visibleAbove + field.G * dIndex && endT < visibleAbove)
        {
          some.Add(!bg);
        }
      });
    counters.push_back(none);
    if (checkVisible)
    {
      counters.push_back(some);
    }
  };
  footprint(*w.Sparse, scene.Sparse.Property, scene.Sparse.ZeroBelow, 0, false, "DVR too sparse");
  footprint(*w.Good, scene.Good.Property, scene.Good.ZeroBelow, scene.Good.VisibleAbove, true, "DVR good");
  footprint(*w.Dense, scene.Dense.Property, scene.Dense.ZeroBelow, scene.Dense.VisibleAbove, true,
    "DVR too dense");
  // The optical-model row (all with the good TF). Where the opacity is zero there is no
  // medium, so every model, also one added later, gives background. The visible bound
  // holds for the three fixed models (AUTO picks its own step, so only the background
  // check applies to it): emission + absorption as derived
  // above; emission only emits c a / u per unit length, at least c (1 - exp(-a d_w / u))
  // over one segment (x >= 1 - exp(-x)); absorption only ignores colour and darkens the
  // white background by at least 1 - exp(-a d_w / u) in every channel (c_min = 1).
  for (View* m : w.Models)
  {
    const int model = m->Mapper->GetOpticalModel();
    const bool known = model == vtkOpticalModelVolumeMapper::EMISSION_ONLY ||
      model == vtkOpticalModelVolumeMapper::ABSORPTION_ONLY ||
      model == vtkOpticalModelVolumeMapper::EMISSION_ABSORPTION;
    footprint(*m, scene.Good.Property, scene.Good.ZeroBelow, scene.Good.VisibleAbove, known, m->Label,
      model == vtkOpticalModelVolumeMapper::ABSORPTION_ONLY ? 1.0 : -1.0);
  }

  // 4. "The iso-surface view is opaque where the DVR is": when the good TF's opacity is
  // zero below f0 (the synthetic scene), every pixel the good DVR shows has T_max >= f0
  // (up to maxError), so outside the ambiguity band f0 +- 3M the iso view must be opaque
  // there. Compared pixel by pixel between the two views (same size, same camera).
  if (scene.Good.ZeroBelow >= scene.IsoValue)
  {
    Counter both{ "DVR good shows a pixel -> the iso-surface covers it" };
    // Walk the DVR view and look up the same pixel of the iso view.
    PixelRays rIso(*w.Iso, image.Width, image.Height), r(*w.Good, image.Width, image.Height);
    const bool sameSize = (rIso.X1 - rIso.X0 == r.X1 - r.X0) && (rIso.Y1 - rIso.Y0 == r.Y1 - r.Y0);
    if (sameSize)
    {
      for (int y = r.Y0; y < r.Y1 - labelBand; ++y)
      {
        for (int x = r.X0; x < r.X1; ++x)
        {
          if (IsBackground(image.At(x, y), w.Good->Background))
          {
            continue;
          }
          double eye[3], dir[3], maxT, entryT, exitT, ipw;
          r.Ray(x, y, eye, dir);
          if (!field.RayMaximum(eye, dir, step, maxT, entryT, exitT, ipw) ||
            maxT < scene.IsoValue + delta || std::max(entryT, exitT) > scene.IsoValue - delta)
          {
            continue; // in the ambiguity band
          }
          both.Add(!IsBackground(image.At(rIso.X0 + x - r.X0, rIso.Y0 + y - r.Y0), w.Iso->Background));
        }
      }
      counters.push_back(both);
    }
    else
    {
      std::cout << "check: the iso and DVR views differ in size; pixel comparison skipped\n";
    }
  }

  // 5. Depth compositing: the mapper ends each ray at opaque geometry. In the combined
  // view, take pixels whose ray hits the slice where all four voxels around the hit are
  // inside the clip range (the slice is drawn there, opaque), from an eye above the slice
  // plane (the combined view's iso-surface is cut away above it, so none is in front), and
  // whose ray in front of the slice stays below the good TF's zero-opacity level (no
  // volume emission or absorption in front). There the combined pixel must be
  // the slice view's pixel: nothing behind the slice may be added. The pixels where the
  // ray behind the slice surely shows volume (as in check 3: a mapper that ignored the
  // depth would add at least the verified 2/255 there) must be at least 0.25% of the
  // viewport, so that the comparison decides something.
  {
    Counter same{ "combined: in-range slice with nothing in front -> the slice view's pixel" };
    View& v = *w.Combined;
    PixelRays r(v, image.Width, image.Height), rSlice(*w.Slice, image.Width, image.Height);
    const double zPlane = field.Origin[2] + scene.SliceZ * field.Spacing[2];
    const double frontLimit = scene.Good.ZeroBelow;
    const bool sameSize = (rSlice.X1 - rSlice.X0 == r.X1 - r.X0) && (rSlice.Y1 - rSlice.Y0 == r.Y1 - r.Y0);
    long long decisive = 0;
    for (int y = r.Y0; sameSize && y < r.Y1 - labelBand; ++y)
    {
      for (int x = r.X0; x < r.X1; ++x)
      {
        double eye[3], dir[3], t;
        int nIn;
        r.Ray(x, y, eye, dir);
        if (!SliceHit(field, scene.SliceZ, eye, dir, scene.ClipRange[0], scene.ClipRange[1], t, nIn) ||
          eye[2] <= zPlane)
        {
          continue;
        }
        double frontMax, behindMax, e0, e1, ipw;
        if (nIn != 4 || !field.RayMaximum(eye, dir, step, frontMax, e0, e1, ipw, 0, t) ||
          frontMax + maxError >= frontLimit)
        {
          continue;
        }
        const unsigned char* a = image.At(x, y);
        const unsigned char* b = image.At(rSlice.X0 + x - r.X0, rSlice.Y0 + y - r.Y0);
        same.Add(a[0] == b[0] && a[1] == b[1] && a[2] == b[2]);
        const double dIndex = v.Mapper->GetLastSampleDistance() * ipw;
        if (field.RayMaximum(eye, dir, step, behindMax, e0, e1, ipw, t) &&
          behindMax > scene.Good.VisibleAbove + field.G * dIndex && e1 < scene.Good.VisibleAbove)
        {
          ++decisive;
        }
      }
    }
    if (sameSize)
    {
      counters.push_back(same);
      const long long minimum = minimumPixels;
      std::cout << "check " << (decisive >= minimum ? "ok" : "FAILED") << ": combined: " << decisive
                << " of these pixels have volume behind the slice (at least " << minimum << " needed)\n";
      ok = ok && decisive >= minimum;
    }
  }

  for (const Counter& c : counters)
  {
    const long long minimum = minimumPixels;
    const bool pass = c.Failed == 0 && c.Checked >= minimum;
    std::cout << "check " << (pass ? "ok" : "FAILED") << ": " << c.Name << ": " << c.Failed
              << " of " << c.Checked << " pixels wrong" << (c.Checked < minimum
                   ? " (too few pixels decidable: at least " + std::to_string(minimum) +
                     " needed; a larger --synthetic N or --size narrows the ambiguity bands)"
                   : std::string())
              << "\n";
    ok = ok && pass;
  }
  return ok;
}
}

int main(int argc, char* argv[])
{
  const std::vector<std::string> switches = { "help", "interactive", "check", "check-nonempty",
    "list-scenes" };
  voex::Options opt(argc, argv, switches);
  if (opt.Has("help"))
  {
    Usage();
    return ExitOk;
  }
  if (opt.Has("list-scenes"))
  {
    for (const vocmp::SceneEntry& e : vocmp::SceneTable())
    {
      std::cout << e.Name << "\t" << e.Title << "\t" << (*e.DataFiles ? e.DataFiles : "(generated)")
                << "\n";
    }
    return ExitOk;
  }
  std::vector<std::string> known = switches;
  known.insert(known.end(), { "data", "synthetic", "out", "size", "scene" });
  if (!opt.CheckKnown(known))
  {
    std::cerr << "run volumeoptics-compare --help for the options\n";
    return ExitUsage;
  }
  // voex::Options reads a value option at the very end as "1": say what is missing.
  for (const char* valued : { "--data", "--synthetic", "--out", "--size", "--scene" })
  {
    if (argc > 1 && std::string(argv[argc - 1]) == valued)
    {
      std::cerr << "error: " << valued << " needs a value (see --help)\n";
      return ExitUsage;
    }
  }
  if (!opt.Positional().empty())
  {
    std::cerr << "error: unexpected argument " << opt.Positional()[0]
              << " (options start with --; see --help)\n";
    return ExitUsage;
  }
  int width = 1600, height = 1200;
  if (opt.Has("size") && !ParseSize(opt.Get("size", ""), width, height))
  {
    std::cerr << "error: --size " << opt.Get("size", "")
              << " is not WxH with 120 <= W <= 8192 and 90 <= H <= 8192 (e.g. 1600x1200)\n";
    return ExitUsage;
  }
  int synthetic = 0;
  if (opt.Has("synthetic"))
  {
    if (!ParseInt(opt.Get("synthetic", ""), synthetic) || synthetic < 8 || synthetic > 256)
    {
      std::cerr << "error: --synthetic " << opt.Get("synthetic", "")
                << " is not an integer N with 8 <= N <= 256\n";
      return ExitUsage;
    }
    if (opt.Has("data") || opt.Has("scene"))
    {
      std::cerr << "error: --synthetic excludes --data and --scene\n";
      return ExitUsage;
    }
  }
  const std::string sceneName = opt.Get("scene", "ct-head");
  const vocmp::SceneEntry* entry = vocmp::FindScene(sceneName);
  if (!synthetic && !entry)
  {
    std::cerr << "error: --scene " << sceneName << " is not a scene; the scenes are:";
    for (const vocmp::SceneEntry& e : vocmp::SceneTable())
    {
      std::cerr << " " << e.Name;
    }
    std::cerr << "\n";
    return ExitUsage;
  }
  const std::string out = opt.Get("out", voex::DefaultOutputDirectory() + "/comparison.png");
  if (out.size() < 4 || out.substr(out.size() - 4) != ".png")
  {
    std::cerr << "error: --out " << out << " must name a .png file\n";
    return ExitUsage;
  }
  if (!std::getenv("DISPLAY"))
  {
    std::cerr << "error: no X display (DISPLAY is unset); VTK renders through X here. Run under "
                 "xvfb-run -a -s \"-screen 0 1024x768x24\" volumeoptics-compare ...\n";
    return ExitFailure;
  }
  if (!std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    vtkSMPTools::SetBackend("STDThread"); // ParaView's VTK defaults to Sequential
  }

  Scene scene;
  const std::string dataDir = opt.Get("data", voex::DefaultDataDirectory());
  std::string missing;
  if (synthetic > 0)
  {
    vocmp::MakeSyntheticScene(synthetic, scene);
  }
  else if (!vocmp::SceneDataPresent(*entry, dataDir, missing))
  {
    std::cerr << "error: scene " << entry->Name << " needs " << missing << ", which does not "
              << "exist. Run scripts/fetch-data.sh DIR (it downloads and checks the data) and "
              << "pass --data DIR, or set VOLUMEOPTICS_DATA_DIR.\n";
    return ExitDataMissing;
  }
  else if (!entry->Make(dataDir, scene))
  {
    return ExitFailure;
  }
  if (opt.Has("check") && (scene.Good.Classified || scene.Sparse.Classified || scene.Dense.Classified))
  {
    std::cerr << "error: --check derives its conditions from scalar transfer functions; scene "
              << sceneName << " is pre-classified (use --check-nonempty)\n";
    return ExitUsage;
  }
  const std::size_t slash = out.find_last_of('/');
  if (slash != std::string::npos && slash > 0 && !voex::MakeDirectories(out.substr(0, slash)))
  {
    return ExitFailure;
  }

  // One camera for all views (the scene's: for the CT head the examples' front view,
  // turned so that the axial slice is seen from above at an angle rather than edge-on).
  vtkNew<vtkCamera> camera;
  vocmp::SetupSceneCamera(scene, camera);

  // The iso-surface is shared by the iso and the combined views; timed on its own.
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(scene.Volume);
  contour->SetValue(0, scene.IsoValue);
  contour->ComputeNormalsOn();
  const double c0 = voex::NowMs();
  contour->Update();
  const double contourMs = voex::NowMs() - c0;

  Window w;
  BuildViews(scene, camera, contour, w);
  const int labelBand = AddLabels(w, height);
  vtkRenderWindow* renWin = w.RenderWindow;
  renWin->SetSize(width, height);
  renWin->SetMultiSamples(0);
  renWin->SetOffScreenRendering(opt.Has("interactive") ? 0 : 1);
  renWin->SetWindowName("VolumeOptics: slices, iso-surfaces and volume rendering");
  for (View& v : w.Views)
  {
    renWin->AddRenderer(v.Renderer);
  }
  // The clipping range encloses every prop of the combined view (it has them all); the
  // renderers then keep the shared camera's range.
  w.Views[3].Renderer->ResetCameraClippingRange();

  // Two still renders: the first also builds each mapper's kernel volume and uploads
  // the geometry; the second is the steady frame. vtkRenderer's own clock per view.
  for (int pass = 0; pass < 2; ++pass)
  {
    renWin->Render();
    renWin->WaitForCompletion();
    for (View& v : w.Views)
    {
      (pass == 0 ? v.FirstMs : v.SecondMs) = 1000.0 * v.Renderer->GetLastRenderTimeInSeconds();
    }
  }

  voex::Rgb8Image frame = voex::ReadWindow(renWin);
  if (frame.Width != width || frame.Height != height)
  {
    std::cerr << "error: the window gave a " << frame.Width << "x" << frame.Height
              << " image, not " << width << "x" << height << "\n";
    return ExitFailure;
  }
  if (!voex::WritePNG(frame, out))
  {
    return ExitFailure;
  }

  std::cout << "# volumeoptics-compare: " << scene.Name << "\n\n"
            << (scene.Notes.empty() ? std::string() : "- data: " + scene.Notes + "\n")
            << "- image: " << out << " (" << width << "x" << height << "), VTK "
            << voex::VtkVersion() << ", SMP " << vtkSMPTools::GetBackend() << " ("
            << vtkSMPTools::GetEstimatedNumberOfThreads() << " threads), OpenGL "
            << voex::GLRendererName(renWin) << "\n"
            << "- iso-surface: vtkFlyingEdges3D at " << scene.IsoValue << " " << scene.Unit << ", "
            << contour->GetOutput()->GetNumberOfCells() << " triangles in " << contourMs
            << " ms\n\n"
            << "| view | viewport (px) | first render ms | second render ms | DVR sample distance |\n"
            << "|---|---|---:|---:|---:|\n";
  for (View& v : w.Views)
  {
    int* size = v.Renderer->GetSize();
    char line[512];
    std::snprintf(line, sizeof line, "| %s | %dx%d | %.1f | %.1f | %s |\n", v.Label.c_str(),
      size[0], size[1], v.FirstMs, v.SecondMs,
      v.Mapper ? std::to_string(v.Mapper->GetLastSampleDistance()).c_str() : "-");
    std::cout << line;
  }
  std::cout << "\nms: vtkRenderer::GetLastRenderTimeInSeconds of each viewport (the mapper's CPU "
               "ray casting and compositing included; OpenGL work of geometry may finish later). "
               "The first render also builds each mapper's volume and uploads geometry.\n";

  int rc = ExitOk;
  if (opt.Has("check-nonempty") && !opt.Has("check"))
  {
    std::cout << "\n";
    Rgb8 image;
    if (!ReadPNG(out, image) || !CheckNonEmpty(w, image, labelBand))
    {
      std::cout << "check: FAILED\n";
      rc = ExitCheckFailed;
    }
    else
    {
      std::cout << "check: all views non-empty\n";
    }
  }
  if (opt.Has("check"))
  {
    std::cout << "\n";
    if (!CheckViews(scene, w, out, labelBand))
    {
      std::cout << "check: FAILED\n";
      rc = ExitCheckFailed;
    }
    else
    {
      std::cout << "check: all passed\n";
    }
  }

  if (opt.Has("interactive"))
  {
    std::cout << "\ninteractive: the usual VTK trackball camera; every view follows the shared "
                 "camera; q or closing the window quits." << std::endl;
    vtkNew<vtkRenderWindowInteractor> interactor;
    vtkNew<vtkInteractorStyleTrackballCamera> style;
    interactor->SetInteractorStyle(style);
    interactor->SetRenderWindow(renWin);
    interactor->Initialize();
    renWin->Render();
    interactor->Start();
  }
  return rc;
}
