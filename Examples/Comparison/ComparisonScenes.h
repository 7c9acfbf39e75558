// The scenes of volumeoptics-compare (docs/comparison.md, docs/gallery.md): one dataset
// each, with what every view of the comparison needs: the reader, the slice and its clip
// range, the iso value f0, the good, too sparse and too dense transfer functions, and the
// camera. One table (SceneTable) names them; the program and the gallery script take
// their names from it.
#pragma once

#include "vtkSmartPointer.h"

#include <string>
#include <vector>

class vtkCamera;
class vtkImageData;
class vtkVolumeProperty;

namespace vocmp
{

/// The DVR of one transfer function: its property and, for a pre-classified scene
/// (Levoy's classification), the RGBA volume it renders instead of the scalar volume.
struct Dvr
{
  vtkSmartPointer<vtkVolumeProperty> Property;
  vtkSmartPointer<vtkImageData> Classified; ///< null: the scene's scalar volume
  /// For --check (scalar TFs only): the value below which the TF's opacity is zero, and a
  /// level above which its opacity is at least its minimum there (see CheckViews).
  double ZeroBelow = 0;
  double VisibleAbove = 0;
};

/// One dataset with what each view needs. Scalar values are in the data's unit (`Unit`).
struct Scene
{
  std::string Name;
  std::string Unit;
  vtkSmartPointer<vtkImageData> Volume; ///< scalars: the slice, the iso-surface, the DVR
  int SliceZ = 0;                       ///< index of the slice along z
  double ClipRange[2] = { 0, 1 };       ///< only values in this range are coloured on it
  double IsoValue = 0;                  ///< f0
  Dvr Good, Sparse, Dense;
  /// The camera: looking at the volume's centre from direction ViewFrom (world), ViewUp
  /// up, the bounding sphere filling the 30 degree view angle; then Azimuth and Elevation
  /// (degrees, vtkCamera's) and Zoom. UseCTHeadCamera: the examples' CT head camera
  /// (voex::SetupCTHeadCamera) instead of ViewFrom / ViewUp.
  bool UseCTHeadCamera = false;
  double ViewFrom[3] = { 0, -1, 0 };
  double ViewUp[3] = { 0, 0, 1 };
  double Azimuth = -35;
  double Elevation = 30;
  double CameraZoom = 1;
  /// What the gallery says about the data and the choices (one paragraph, plain text).
  std::string Notes;
};

/// A named scene: its builder and the files (relative to the data directory) it reads.
struct SceneEntry
{
  const char* Name;
  const char* Title;
  const char* DataFiles; ///< space separated; empty for generated scenes
  bool (*Make)(const std::string& dataDir, Scene& scene);
};
/// Every scene, in the gallery's order. "synthetic" is not here: it takes its grid size
/// from --synthetic N (MakeSyntheticScene).
const std::vector<SceneEntry>& SceneTable();
/// The entry named `name`, or null.
const SceneEntry* FindScene(const std::string& name);

/// Three Gaussian blobs on an n^3 grid of spacing 1 (the test's analytic input).
void MakeSyntheticScene(int n, Scene& scene);

/// The scene's camera (see Scene).
void SetupSceneCamera(const Scene& scene, vtkCamera* camera);

/// Whether every file of the entry exists under dataDir; `missing` names the first absent.
bool SceneDataPresent(const SceneEntry& entry, const std::string& dataDir, std::string& missing);

} // namespace vocmp
