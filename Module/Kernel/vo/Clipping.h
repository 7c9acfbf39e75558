// VolumeOptics kernel: the parts of a volume a ray may see -- clipping half-spaces (world)
// and VTK's 27 cropping regions (the volume's index space).
#pragma once

#include "vo/Math.h"

#include <vector>

namespace vo
{

/// A world half-space kept by clipping: the points x with Normal . (x - Origin) >= 0, the
/// side the normal points to (as VTK's mappers keep it). Normal need not be unit.
struct ClipPlane
{
  Vec3 Origin;
  Vec3 Normal;
};

/// vtkVolumeMapper's cropping: two planes per axis cut the index box into 3 x 3 x 3
/// regions; region (i, j, k) (0 below the first plane of its axis, 1 between, 2 beyond
/// the second) is visible if bit i + 3 j + 9 k of Flags is set, so VTK's presets
/// (VTK_CROP_SUBVOLUME = 0x2000, FENCE, CROSS and their inverses) carry over unchanged.
struct CroppingRegions
{
  bool Enabled = false;
  /// x0, x1, y0, y1, z0, z1 in the volume's continuous index coordinates; finite,
  /// first <= second per axis.
  double Planes[6] = { 0, 0, 0, 0, 0, 0 };
  int Flags = 0x0002000;
};

/// What of the volume is visible. With no plane and cropping off every ray sees its whole
/// box range, and the image is bit for bit the one without clipping.
struct Clipping
{
  std::vector<ClipPlane> Planes;
  CroppingRegions Cropping;

  bool Active() const { return !this->Planes.empty() || this->Cropping.Enabled; }
};

} // namespace vo
