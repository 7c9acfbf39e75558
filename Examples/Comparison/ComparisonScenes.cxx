#include "ComparisonScenes.h"

#include "CTHeadScene.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkImageReader2.h"
#include "vtkLevoyClassifier.h"
#include "vtkLevoyShader.h"
#include "vtkMRCReader.h"
#include "vtkNetCDFCFReader.h"
#include "vtkNew.h"
#include "vtkOpenDXReader.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRectilinearGrid.h"
#include "vtkTornadoSource.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <utility>

namespace vocmp
{
namespace
{
constexpr double Pi = 3.14159265358979323846;
using Nodes = std::vector<std::pair<double, double>>;
using ColourNodes = std::vector<std::array<double, 4>>;

vtkSmartPointer<vtkColorTransferFunction> MakeColour(const ColourNodes& nodes)
{
  auto colour = vtkSmartPointer<vtkColorTransferFunction>::New();
  for (const auto& n : nodes)
  {
    colour->AddRGBPoint(n[0], n[1], n[2], n[3]);
  }
  return colour;
}

vtkSmartPointer<vtkVolumeProperty> MakeProperty(
  vtkColorTransferFunction* color, const Nodes& opacityPoints, double unitDistance)
{
  vtkNew<vtkPiecewiseFunction> opacity;
  for (const auto& p : opacityPoints)
  {
    opacity->AddPoint(p.first, p.second);
  }
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(unitDistance);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  return property;
}

/// A scalar-TF DVR with its --check levels.
Dvr MakeDvr(vtkColorTransferFunction* color, const Nodes& opacity, double unitDistance,
  double zeroBelow, double visibleAbove)
{
  Dvr d;
  d.Property = MakeProperty(color, opacity, unitDistance);
  d.ZeroBelow = zeroBelow;
  d.VisibleAbove = visibleAbove;
  return d;
}

bool FileExists(const std::string& path)
{
  return std::ifstream(path, std::ios::binary).good();
}

/// The message every scene gives when its data are missing.
bool Missing(const std::string& path)
{
  std::cerr << "error: " << path << " does not exist. Run scripts/fetch-data.sh DIR (it "
            << "downloads and checks the gallery's data) and pass --data DIR, or set "
               "VOLUMEOPTICS_DATA_DIR.\n";
  return false;
}

/// A copy of a reader's output whose point scalars exist, its extent moved to start at
/// 0 with the origin moved to match (the same world positions: the views index slices
/// from 0); null (and a message) if there are no scalars.
vtkSmartPointer<vtkImageData> Scalars(vtkImageData* image, const std::string& path)
{
  if (!image || image->GetNumberOfPoints() < 8 || !image->GetPointData()->GetScalars())
  {
    std::cerr << "error: could not read a volume from " << path << ".\n";
    return nullptr;
  }
  auto copy = vtkSmartPointer<vtkImageData>::New();
  copy->ShallowCopy(image);
  int extent[6];
  double origin[3], spacing[3];
  copy->GetExtent(extent);
  copy->GetOrigin(origin);
  copy->GetSpacing(spacing);
  for (int a = 0; a < 3; ++a)
  {
    origin[a] += extent[2 * a] * spacing[a];
  }
  copy->SetExtent(0, extent[1] - extent[0], 0, extent[3] - extent[2], 0, extent[5] - extent[4]);
  copy->SetOrigin(origin);
  return copy;
}

// ---------------------------------------------------------------------------------------
// The CT head: as the main job's comparison, and with Levoy's classification.

bool MakeCTHead(const std::string& dataDir, Scene& scene)
{
  scene.Volume = voex::ReadCTHead(dataDir);
  if (!scene.Volume)
  {
    return false;
  }
  scene.Name = "CT head";
  scene.Unit = "HU";
  scene.SliceZ = 62; // z = 93 mm: through the cranium above the orbits, brain inside
  scene.ClipRange[0] = -120; // soft tissue (fat -100, brain and muscle 20..80 HU): air and
  scene.ClipRange[1] = 120;  // bone are clipped away
  scene.IsoValue = 400;
  scene.UseCTHeadCamera = true;
  const double u = voex::CTHeadOpacityUnitDistance();
  scene.Good.Property = voex::MakeCTHeadProperty();
  scene.Good.ZeroBelow = -500;
  scene.Good.VisibleAbove = -350;
  vtkColorTransferFunction* color = scene.Good.Property->GetRGBTransferFunction();
  // Too sparse: only the densest bone (teeth, petrous bone): skin and skull are missed.
  scene.Sparse = MakeDvr(color, { { -1024, 0 }, { 1400, 0 }, { 3000, 0.5 } }, u, 1400, 0);
  // Too dense: everything above air is nearly opaque, the skin hides all inside (the DVR
  // degenerates into an iso-surface of the skin).
  scene.Dense =
    MakeDvr(color, { { -1024, 0 }, { -600, 0 }, { -400, 0.9 }, { 3000, 0.9 } }, u, -600, -400);
  scene.Notes = "ProMED CT 0051 from InVesalius' examples, 256 x 256 x 108 int16 in Hounsfield "
                "units, 0.96 x 0.96 x 1.5 mm. The examples' skin-and-bone TF.";
  return true;
}

/// Levoy's step 1 on the CT head: isovalue contours for the skin (the air/tissue boundary)
/// and the bone, shaded per voxel with Phong under a headlight along the scene's view.
vtkSmartPointer<vtkImageData> LevoyClassify(const Scene& scene, double thicknessScale)
{
  vtkNew<vtkLevoyClassifier> classifier;
  classifier->SetInputData(scene.Volume);
  // (f_v HU, alpha_v, r mm): r is the world thickness of the transition.
  classifier->AddIsoValue(-500, 0.35, 1.5 * thicknessScale); // skin: air -1000 | tissue 0
  classifier->AddIsoValue(500, 0.95, 1.0 * thicknessScale);  // bone: tissue | bone >= 1000
  vtkSmartPointer<vtkColorTransferFunction> colour = MakeColour({
    { -1024, 0.85, 0.55, 0.42 },
    { 150, 0.90, 0.62, 0.50 },
    { 350, 0.96, 0.92, 0.84 },
    { 3000, 1.00, 1.00, 0.95 },
  });
  vtkNew<vtkCamera> camera;
  SetupSceneCamera(scene, camera);
  vtkNew<vtkLevoyShader> shader;
  shader->SetInputConnection(classifier->GetOutputPort());
  shader->SetColorTransferFunction(colour);
  shader->SetAmbient(0.3);
  shader->SetDiffuse(0.7);
  shader->SetSpecular(0.25);
  shader->SetSpecularPower(24);
  shader->SetCamera(camera); // the view direction; no light added: a white headlight
  shader->Update();
  auto rgba = vtkSmartPointer<vtkImageData>::New();
  rgba->ShallowCopy(shader->GetOutput());
  return rgba;
}

vtkSmartPointer<vtkVolumeProperty> ClassifiedProperty(double unitDistance)
{
  // Dependent components: RGB from components 0-2, the opacity (4th) through the identity
  // on [0, 1], so that the classifier's opacity is used as it is.
  auto property = MakeProperty(MakeColour({ { 0, 1, 1, 1 } }), { { 0, 0 }, { 1, 1 } }, unitDistance);
  property->IndependentComponentsOff();
  return property;
}

bool MakeCTHeadLevoy(const std::string& dataDir, Scene& scene)
{
  if (!MakeCTHead(dataDir, scene))
  {
    return false;
  }
  scene.Name = "CT head, Levoy's classification";
  const double u = voex::CTHeadOpacityUnitDistance();
  // Good: transitions of Levoy's thickness r; too sparse: r a fifth of a voxel, so most
  // voxels at the surfaces miss the contour and the surfaces fall apart; too dense: r
  // eight times wider, the skin becomes a thick opaque shell.
  const double scales[3] = { 1.0, 0.15, 8.0 };
  Dvr* dvrs[3] = { &scene.Good, &scene.Sparse, &scene.Dense };
  for (int i = 0; i < 3; ++i)
  {
    dvrs[i]->Property = ClassifiedProperty(u);
    dvrs[i]->Classified = LevoyClassify(scene, scales[i]);
  }
  scene.Notes = "The CT head through Levoy's (1988) pipeline: vtkLevoyClassifier (isovalue "
                "contours: skin at -500 HU, opacity 0.35, r = 1.5 mm; bone at 500 HU, opacity "
                "0.95, r = 1 mm) and vtkLevoyShader (Phong with gradient normals, headlight), "
                "rendered pre-classified. Row 2 varies r: 0.15 r (too sparse), r, 8 r (too dense).";
  return true;
}

// ---------------------------------------------------------------------------------------
// The MRI head (VolPack's example).

bool MakeMRIHead(const std::string& dataDir, Scene& scene)
{
  const std::string path = dataDir + "/mri-head/brainsmall.den";
  const int dims[3] = { 128, 128, 84 };
  const long long header = 62; // VolPack's .den header
  std::ifstream probe(path, std::ios::binary | std::ios::ate);
  if (!probe)
  {
    return Missing(path);
  }
  if (static_cast<long long>(probe.tellg()) != header + 1LL * dims[0] * dims[1] * dims[2])
  {
    std::cerr << "error: " << path << " is not the 62-byte header + 128 x 128 x 84 bytes of "
              << "brainsmall.den; run scripts/fetch-data.sh again.\n";
    return false;
  }
  vtkNew<vtkImageReader2> reader;
  reader->SetFileName(path.c_str());
  reader->SetFileDimensionality(3);
  reader->SetHeaderSize(header);
  reader->SetDataScalarTypeToUnsignedChar();
  reader->SetDataExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1);
  // Voxel units (the file gives no spacing; isotropic looks anatomically right). With
  // FileLowerLeft on, x runs posterior (the face at x = 0), -y superior, z left-right:
  // the z slices are sagittal.
  reader->SetDataSpacing(1, 1, 1);
  reader->FileLowerLeftOn();
  reader->Update();
  scene.Volume = Scalars(reader->GetOutput(), path);
  if (!scene.Volume)
  {
    return false;
  }
  scene.Name = "MRI head";
  scene.Unit = "(MR signal, 8-bit)";
  scene.SliceZ = 42; // the mid-sagittal plane
  scene.ClipRange[0] = 40; // brain tissue; background (< 10) and scalp fat (> 100) clipped
  scene.ClipRange[1] = 100;
  scene.IsoValue = 45;
  // From the side the slice faces (+z: the combined view keeps the iso-surface at z below
  // the slice), a little from the front, the top of the head (-y) up.
  scene.ViewFrom[0] = -0.5;
  scene.ViewFrom[1] = 0;
  scene.ViewFrom[2] = 1;
  scene.ViewUp[0] = 0;
  scene.ViewUp[1] = -1;
  scene.ViewUp[2] = 0;
  scene.Azimuth = 0;
  scene.Elevation = 15;
  scene.CameraZoom = 1.3;
  vtkSmartPointer<vtkColorTransferFunction> color = MakeColour({
    { 0, 0.0, 0.0, 0.0 },
    { 30, 0.55, 0.35, 0.30 },
    { 60, 0.85, 0.70, 0.60 },
    { 100, 1.0, 0.95, 0.85 },
    { 255, 1.0, 1.0, 1.0 },
  });
  const double u = 1.0; // one voxel
  scene.Good = MakeDvr(color, { { 0, 0 }, { 25, 0 }, { 45, 0.05 }, { 80, 0.15 }, { 255, 0.3 } }, u, 25, 45);
  scene.Sparse = MakeDvr(color, { { 0, 0 }, { 95, 0 }, { 140, 0.4 }, { 255, 0.4 } }, u, 95, 0);
  scene.Dense = MakeDvr(color, { { 0, 0 }, { 10, 0 }, { 20, 0.9 }, { 255, 0.9 } }, u, 10, 20);
  scene.Notes = "VolPack's example brainsmall.den (UNC SoftLab), 128 x 128 x 84 8-bit MR "
                "signal in voxel units (the file has no spacing); the slice is the mid-sagittal plane.";
  return true;
}

// ---------------------------------------------------------------------------------------
// A molecular electron density: the X-ray map of PDB entry 1JZV (CCP4).

bool MakeElectronDensity(const std::string& dataDir, Scene& scene)
{
  const std::string path = dataDir + "/electron-density/1jzv.ccp4";
  if (!FileExists(path))
  {
    return Missing(path);
  }
  vtkNew<vtkMRCReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  scene.Volume = Scalars(reader->GetOutput(), path);
  if (!scene.Volume)
  {
    return false;
  }
  scene.Name = "electron density (PDB 1JZV)";
  scene.Unit = "(map units, sigma 0.40)";
  int dims[3];
  scene.Volume->GetDimensions(dims);
  scene.SliceZ = dims[2] / 2;
  scene.ClipRange[0] = 0.4; // one sigma and up: where the atoms are
  scene.ClipRange[1] = 3.0;
  scene.IsoValue = 0.8; // two sigma: the usual contour of a density map
  scene.ViewFrom[0] = 0.3;
  scene.ViewFrom[1] = -1;
  scene.ViewFrom[2] = 0.2;
  scene.Azimuth = -20;
  scene.Elevation = 35; // the slice seen from above
  vtkSmartPointer<vtkColorTransferFunction> color = MakeColour({
    { -1, 0.1, 0.2, 0.6 },
    { 0.6, 0.2, 0.45, 1.0 },
    { 1.5, 0.6, 0.9, 1.0 },
    { 3.0, 1.0, 1.0, 0.8 },
    { 9.1, 1.0, 0.9, 0.3 },
  });
  const double u = 1.0; // Angstrom, about two voxels
  scene.Good = MakeDvr(color, { { -1, 0 }, { 0.5, 0 }, { 1.0, 0.15 }, { 3.0, 0.6 }, { 9.1, 0.9 } }, u, 0.5, 1.0);
  scene.Sparse = MakeDvr(color, { { -1, 0 }, { 2.5, 0 }, { 4.0, 0.6 }, { 9.1, 0.9 } }, u, 2.5, 0);
  scene.Dense = MakeDvr(color, { { -1, 0 }, { -0.3, 0 }, { 0.0, 0.9 }, { 9.1, 0.9 } }, u, -0.3, 0.0);
  scene.Notes = "The X-ray electron density map of PDB entry 1JZV (GridDataFormats' test "
                "file), CCP4 float32 96 x 76 x 70 at 0.55 x 0.55 x 0.56 Angstrom, read with "
                "vtkMRCReader. Mean 0, sigma 0.40; the iso-surface is the 2-sigma contour.";
  return true;
}

// ---------------------------------------------------------------------------------------
// A storm simulation's cloud water (OpenDX's sample data).

bool MakeCloudWater(const std::string& dataDir, Scene& scene)
{
  const std::string path = dataDir + "/storm/cloudwater.dx";
  if (!FileExists(path))
  {
    return Missing(path);
  }
  vtkNew<vtkOpenDXReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  scene.Volume = Scalars(reader->GetOutput(), path);
  if (!scene.Volume)
  {
    return false;
  }
  scene.Name = "storm: cloud water";
  scene.Unit = "g/kg";
  int dims[3];
  scene.Volume->GetDimensions(dims); // 25 x 8 x 14: y is height
  scene.SliceZ = dims[2] / 2;        // a vertical cross-section through the storm
  scene.ClipRange[0] = 0.05;
  scene.ClipRange[1] = 2.0;
  scene.IsoValue = 0.1;
  scene.ViewFrom[0] = 0.2;
  scene.ViewFrom[1] = 0.25;
  scene.ViewFrom[2] = 1;
  scene.ViewUp[0] = 0;
  scene.ViewUp[1] = 1;
  scene.ViewUp[2] = 0;
  scene.Azimuth = -30;
  scene.Elevation = 20;
  scene.CameraZoom = 1.1; // the storm is flat: its bounding sphere leaves empty space
  vtkSmartPointer<vtkColorTransferFunction> color = MakeColour({
    { 0, 0.55, 0.60, 0.70 },
    { 0.3, 0.80, 0.83, 0.90 },
    { 1.0, 0.95, 0.96, 1.0 },
    { 4.2, 1.0, 1.0, 1.0 },
  });
  const double u = 1000; // m: opacity per km of cloud
  scene.Good = MakeDvr(color, { { 0, 0 }, { 0.02, 0 }, { 0.1, 0.05 }, { 1.0, 0.3 }, { 4.2, 0.6 } }, u, 0.02, 0.1);
  scene.Sparse = MakeDvr(color, { { 0, 0 }, { 1.5, 0 }, { 2.5, 0.5 }, { 4.2, 0.6 } }, u, 1.5, 0);
  scene.Dense = MakeDvr(color, { { 0, 0 }, { 0.001, 0 }, { 0.005, 0.95 }, { 4.2, 0.95 } }, u, 0.001, 0.005);
  scene.Notes = "OpenDX's sample cloudwater.dx: cloud water mixing ratio of a severe-storm "
                "simulation, 25 x 14 x 8 float32 (big-endian binary) on a 4.2 x 4.2 x 2.2 km "
                "grid, y up; read with vtkOpenDXReader, whose output permutes the file's axes "
                "into VTK's (the file's second delta is along z).";
  return true;
}

// ---------------------------------------------------------------------------------------
// The Southern Ocean's temperature (Levitus climatology), on a polar grid.

/// Levitus' land marker, and what this scene stores for land and for outside the map.
constexpr double LevitusLand = -1e10;
constexpr double LandValue = -1000; // deg C: far below every TF node (see the notes)

bool MakeOceanTemperature(const std::string& dataDir, Scene& scene)
{
  const std::string path = dataDir + "/ocean/levitus_climatology.cdf";
  if (!FileExists(path))
  {
    return Missing(path);
  }
  vtkNew<vtkNetCDFCFReader> reader;
  reader->SetFileName(path.c_str());
  reader->SphericalCoordinatesOff();
  reader->UpdateMetaData();
  reader->SetVariableArrayStatus("SALT", 0);
  reader->SetVariableArrayStatus("TEMP", 1);
  reader->SetOutputTypeToRectilinear();
  reader->Update();
  vtkRectilinearGrid* grid = vtkRectilinearGrid::SafeDownCast(reader->GetOutput());
  vtkDataArray* temp = grid ? grid->GetPointData()->GetArray("TEMP") : nullptr;
  int gdims[3] = { 0, 0, 0 };
  if (grid)
  {
    grid->GetDimensions(gdims);
  }
  if (!temp || gdims[0] != 360 || gdims[1] != 180 || gdims[2] < 2)
  {
    std::cerr << "error: " << path << ": expected TEMP on a 360 x 180 x N longitude/latitude/"
              << "depth grid (vtkNetCDFCFReader, rectilinear output).\n";
    return false;
  }
  // The source grid: longitude 20.5..379.5 and latitude -89.5..89.5 in 1 degree steps;
  // depth levels (metres, negative down, surface first).
  const double lon0 = grid->GetXCoordinates()->GetComponent(0, 0);
  const double lat0 = grid->GetYCoordinates()->GetComponent(0, 0);
  std::vector<double> depth(gdims[2]);
  for (int k = 0; k < gdims[2]; ++k)
  {
    depth[k] = -grid->GetZCoordinates()->GetComponent(k, 0); // metres below the surface
  }
  auto source = [&](int i, int j, int k)
  {
    i = ((i % 360) + 360) % 360; // longitude wraps
    return temp->GetComponent((static_cast<vtkIdType>(k) * gdims[1] + j) * gdims[0] + i, 0);
  };
  // The target grid: a south-polar azimuthal equidistant map (distance from the pole in
  // km along the meridian, 111.19 km per degree of latitude on a 6371 km sphere) out to
  // 35 S, 100 km per point; depth 0..5000 m every 100 m, exaggerated 400 times (one
  // level = 40 km), the surface on top (+z).
  const double kmPerDegree = 6371.0 * Pi / 180.0;
  const double maxColatitude = 55.0; // degrees: 35 S
  const double step = 100.0;         // km
  const int half = static_cast<int>(std::ceil(maxColatitude * kmPerDegree / step));
  const int n = 2 * half + 1;
  const int levels = 51;
  const double levelMetres = 100.0, exaggeration = 400.0;
  auto volume = vtkSmartPointer<vtkImageData>::New();
  volume->SetDimensions(n, n, levels);
  volume->SetSpacing(step, step, levelMetres * exaggeration / 1000.0);
  volume->SetOrigin(-half * step, -half * step, 0);
  vtkNew<vtkFloatArray> values;
  values->SetName("TEMP");
  values->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * levels);
  for (int kz = 0; kz < levels; ++kz)
  {
    const double d = (levels - 1 - kz) * levelMetres; // depth of this layer, m
    int k0 = 0;
    while (k0 + 2 < gdims[2] && depth[k0 + 1] < d)
    {
      ++k0;
    }
    const double wz = std::min(1.0, std::max(0.0, (d - depth[k0]) / (depth[k0 + 1] - depth[k0])));
    for (int jy = 0; jy < n; ++jy)
    {
      for (int ix = 0; ix < n; ++ix)
      {
        const double x = (ix - half) * step, y = (jy - half) * step;
        const double colatitude = std::sqrt(x * x + y * y) / kmPerDegree;
        double value = LandValue;
        if (colatitude <= maxColatitude)
        {
          // East longitude clockwise seen from above (from +z), 0 E towards +y.
          const double lon = std::atan2(x, y) * 180.0 / Pi;
          const double lat = colatitude - 90.0;
          const double fi = lon - lon0, fj = std::max(0.0, lat - lat0);
          const int i0 = static_cast<int>(std::floor(fi)), j0 = static_cast<int>(fj);
          const double wx = fi - i0, wy = fj - j0;
          // Trilinear in (longitude, latitude, depth); land if any corner is land.
          double sum = 0;
          bool land = false;
          for (int c = 0; c < 8 && !land; ++c)
          {
            const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
            const double f = source(i0 + di, std::min(j0 + dj, gdims[1] - 1), k0 + dk);
            land = f <= 0.5 * LevitusLand;
            sum += (di ? wx : 1 - wx) * (dj ? wy : 1 - wy) * (dk ? wz : 1 - wz) * f;
          }
          value = land ? LandValue : sum;
        }
        values->SetValue((static_cast<vtkIdType>(kz) * n + jy) * n + ix, static_cast<float>(value));
      }
    }
  }
  volume->GetPointData()->SetScalars(values);
  scene.Volume = volume;
  scene.Name = "Southern Ocean temperature (Levitus)";
  scene.Unit = "deg C";
  scene.SliceZ = levels - 1 - 2; // 200 m deep
  scene.ClipRange[0] = -2;
  scene.ClipRange[1] = 8;
  scene.IsoValue = 3;
  scene.ViewFrom[0] = 0;
  scene.ViewFrom[1] = -1;
  scene.ViewFrom[2] = 1.2;
  scene.Azimuth = 0;
  scene.Elevation = 0;
  scene.CameraZoom = 1.25;
  vtkSmartPointer<vtkColorTransferFunction> color = MakeColour({
    { -2, 0.20, 0.25, 0.90 },
    { 2, 0.10, 0.75, 0.95 },
    { 6, 0.30, 0.90, 0.40 },
    { 12, 0.95, 0.90, 0.20 },
    { 20, 0.95, 0.35, 0.10 },
    { 30, 0.80, 0.05, 0.05 },
  });
  const double u = 100; // km of the map (a level is 40 km)
  // Good: cold water faint, warm water denser, so the warm north rim and the cold
  // Antarctic water are told apart through each other.
  scene.Good = MakeDvr(color, { { -3, 0 }, { -2.5, 0 }, { -1.5, 0.02 }, { 4, 0.04 }, { 12, 0.2 }, { 30, 0.4 } }, u, -2.5, -1.5);
  scene.Sparse = MakeDvr(color, { { -3, 0 }, { 12, 0 }, { 18, 0.5 }, { 30, 0.5 } }, u, 12, 0);
  scene.Dense = MakeDvr(color, { { -3, 0 }, { -2.5, 0 }, { -2.2, 0.95 }, { 30, 0.95 } }, u, -2.5, -2.2);
  scene.Notes = "Levitus' annual temperature climatology (NOAA, from Ferret's data sets), "
                "read with vtkNetCDFCFReader, resampled onto a south-polar azimuthal "
                "equidistant map to 35 S (100 km per point) and 0-5000 m every 100 m "
                "(vertical exaggeration 400), trilinear in longitude, latitude and depth. "
                "Land (Levitus' -1e10, and beyond 35 S) is stored as -1000 deg C: far below "
                "every TF's first node and the slice's clip range, so land has zero opacity "
                "and no colour, and a sample interpolated towards a land node is invisible as "
                "soon as the land weight exceeds about 1% (the coastlines stay sharp). Any "
                "grid cell with a land corner is land.";
  return true;
}

// ---------------------------------------------------------------------------------------
// Crawfis' tornado.

bool MakeTornado(const std::string&, Scene& scene)
{
  vtkNew<vtkTornadoSource> source;
  source->SetDimensions(96, 96, 96);
  source->Update();
  scene.Volume = Scalars(source->GetOutput(), "vtkTornadoSource");
  if (!scene.Volume)
  {
    return false;
  }
  scene.Name = "tornado (Crawfis), velocity magnitude";
  scene.Unit = "(unitless)";
  scene.SliceZ = 72; // z = 0.75, where the funnel is wide
  scene.ClipRange[0] = 0.15; // the funnel's wall (the magnitude runs from 0 to 0.31)
  scene.ClipRange[1] = 0.32;
  scene.IsoValue = 0.2;
  scene.Azimuth = -20;
  scene.Elevation = 15;
  vtkSmartPointer<vtkColorTransferFunction> color = MakeColour({
    { 0, 0.10, 0.10, 0.35 },
    { 0.1, 0.20, 0.45, 0.90 },
    { 0.2, 0.95, 0.85, 0.30 },
    { 0.26, 1.00, 0.45, 0.10 },
    { 0.32, 1.00, 1.00, 1.00 },
  });
  const double u = 0.02; // of the unit cube: about two voxels
  scene.Good = MakeDvr(color, { { 0, 0 }, { 0.1, 0 }, { 0.2, 0.1 }, { 0.32, 0.5 } }, u, 0.1, 0.2);
  scene.Sparse = MakeDvr(color, { { 0, 0 }, { 0.27, 0 }, { 0.3, 0.5 }, { 0.32, 0.5 } }, u, 0.27, 0);
  scene.Dense = MakeDvr(color, { { 0, 0 }, { 0.02, 0 }, { 0.04, 0.9 }, { 0.32, 0.9 } }, u, 0.02, 0.04);
  scene.Notes = "Crawfis' procedural tornado (vtkTornadoSource, time 0) on 96^3 points of "
                "the unit cube; the magnitude of the velocity.";
  return true;
}

const std::vector<SceneEntry> Table = {
  { "ct-head", "CT head", "ct-head/matrix.dat", MakeCTHead },
  { "ct-head-levoy", "CT head, Levoy's classification", "ct-head/matrix.dat", MakeCTHeadLevoy },
  { "mri-head", "MRI head", "mri-head/brainsmall.den", MakeMRIHead },
  { "electron-density", "electron density of PDB 1JZV", "electron-density/1jzv.ccp4",
    MakeElectronDensity },
  { "cloud-water", "storm simulation: cloud water", "storm/cloudwater.dx", MakeCloudWater },
  { "ocean-temperature", "Southern Ocean temperature", "ocean/levitus_climatology.cdf",
    MakeOceanTemperature },
  { "tornado", "tornado (Crawfis)", "", MakeTornado },
};
}

const std::vector<SceneEntry>& SceneTable()
{
  return Table;
}

const SceneEntry* FindScene(const std::string& name)
{
  for (const SceneEntry& e : Table)
  {
    if (name == e.Name)
    {
      return &e;
    }
  }
  return nullptr;
}

bool SceneDataPresent(const SceneEntry& entry, const std::string& dataDir, std::string& missing)
{
  std::istringstream files(entry.DataFiles);
  std::string file;
  while (files >> file)
  {
    if (!FileExists(dataDir + "/" + file))
    {
      missing = dataDir + "/" + file;
      return false;
    }
  }
  return true;
}

void SetupSceneCamera(const Scene& scene, vtkCamera* camera)
{
  if (scene.UseCTHeadCamera)
  {
    voex::SetupCTHeadCamera(camera, scene.Volume);
  }
  else
  {
    double b[6];
    scene.Volume->GetBounds(b);
    const double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
    const double radius =
      0.5 * std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) + (b[5] - b[4]) * (b[5] - b[4]));
    const double viewAngle = 30.0;
    const double distance = 1.02 * radius / std::sin(0.5 * viewAngle * Pi / 180.0);
    const double* f = scene.ViewFrom;
    const double len = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    camera->SetViewAngle(viewAngle);
    camera->SetFocalPoint(c[0], c[1], c[2]);
    camera->SetPosition(c[0] + distance * f[0] / len, c[1] + distance * f[1] / len, c[2] + distance * f[2] / len);
    camera->SetViewUp(scene.ViewUp[0], scene.ViewUp[1], scene.ViewUp[2]);
    camera->OrthogonalizeViewUp();
    camera->SetClippingRange(std::max(distance - radius, 1e-3 * distance), distance + radius);
  }
  camera->Azimuth(scene.Azimuth);
  camera->Elevation(scene.Elevation);
  camera->OrthogonalizeViewUp();
  camera->Zoom(scene.CameraZoom);
}

void MakeSyntheticScene(int n, Scene& scene)
{
  struct Blob
  {
    double Centre[3], Sigma, Amplitude; // centre and sigma in units of the box edge
  };
  const Blob blobs[] = {
    { { 0.38, 0.42, 0.45 }, 0.12, 1.0 },
    { { 0.64, 0.55, 0.52 }, 0.10, 0.85 },
    { { 0.50, 0.62, 0.70 }, 0.08, 0.7 },
  };
  auto volume = vtkSmartPointer<vtkImageData>::New();
  volume->SetDimensions(n, n, n);
  volume->SetSpacing(1, 1, 1);
  volume->SetOrigin(0, 0, 0);
  vtkNew<vtkFloatArray> values;
  values->SetName("blobs");
  values->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * n);
  vtkIdType id = 0;
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int i = 0; i < n; ++i, ++id)
      {
        const double u[3] = { i / (n - 1.0), j / (n - 1.0), k / (n - 1.0) };
        double f = 0;
        for (const Blob& b : blobs)
        {
          double r2 = 0;
          for (int a = 0; a < 3; ++a)
          {
            r2 += (u[a] - b.Centre[a]) * (u[a] - b.Centre[a]);
          }
          f += b.Amplitude * std::exp(-r2 / (2 * b.Sigma * b.Sigma));
        }
        values->SetValue(id, static_cast<float>(f));
      }
    }
  }
  volume->GetPointData()->SetScalars(values);
  scene.Volume = volume;
  scene.Name = "synthetic blobs " + std::to_string(n) + "^3";
  scene.Unit = "(unitless)";
  scene.SliceZ = n / 2;
  scene.ClipRange[0] = 0.3; // partly outside the iso-surface (f0 = 0.5): seen in 3-D
  scene.ClipRange[1] = 0.6;
  scene.IsoValue = 0.5;
  scene.UseCTHeadCamera = true; // the front view, as the CT head
  scene.CameraZoom = 1.6;       // the blobs fill the middle of the box
  vtkSmartPointer<vtkColorTransferFunction> color = MakeColour({
    { 0.0, 0.6, 0.1, 0.1 }, // red >= 0.6 wherever the opacity is not zero
    { 0.5, 0.9, 0.5, 0.1 },
    { 1.2, 1.0, 1.0, 0.7 },
  });
  // The good TF starts at f0 so that its footprint is the iso-surface's (CheckViews).
  scene.Good = MakeDvr(color, { { 0, 0 }, { 0.5, 0 }, { 0.6, 0.3 }, { 1.2, 0.6 } }, 1.0, 0.5, 0.6);
  scene.Sparse = MakeDvr(color, { { 0, 0 }, { 0.85, 0 }, { 1.2, 0.5 } }, 1.0, 0.85, 0);
  scene.Dense = MakeDvr(color, { { 0, 0 }, { 0.1, 0 }, { 0.15, 1.0 }, { 1.2, 1.0 } }, 1.0, 0.1, 0.15);
}

} // namespace vocmp
