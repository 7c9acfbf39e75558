// The scenes of the accuracy study: an analytic scene whose line integrals are computed
// here, independently of the renderer, and the MRI head (the CT head comes from
// Examples/Common). Every scene is a volume, a volume property (linear interpolation,
// shading off), a camera and a description.
#pragma once

#include "CTHeadScene.h" // voex::FloatImage

#include "vtkSmartPointer.h"

#include <string>

class vtkCamera;
class vtkImageData;
class vtkVolumeProperty;

namespace vostudy
{

/// The analytic scene: a 64^3 point grid of spacing 1 (box [0, 63]^3) holding a smooth
/// float field in [0, 1] (a spherical shell and two Gaussian blobs), a piecewise-linear
/// opacity TF with a narrow peak and a piecewise-linear RGB colour TF, seen through a
/// parallel camera looking down the z axis. Along such an axis-aligned ray the trilinear
/// interpolant of the grid is linear in z inside every cell, so the line integral of the
/// emission + absorption model can be computed to double precision (see ExactImage).
namespace analytic
{
constexpr int Points = 64;
vtkSmartPointer<vtkImageData> MakeVolume();
/// ScalarOpacityUnitDistance 1 (one voxel).
vtkSmartPointer<vtkVolumeProperty> MakeProperty();
/// Parallel projection, looking along -z from above the box, +y up; the box fills the
/// view. Pixel centres never fall on a cell face or a voxel centre in x or y.
void SetupCamera(vtkCamera* camera);

/// The exact image of the scene (emission + absorption, trilinear field, the TFs as VTK
/// defines them: opacity and colour linear between their nodes, sigma = -ln(1 - alpha) / u)
/// for the camera of SetupCamera and a width x height image. Per ray: the field is linear in
/// z in each cell; each cell's piece is cut where the field crosses a TF node; on each
/// sub-piece alpha and colour are linear in t, the optical depth has a closed form
/// (integral of -ln(1 - alpha), alpha linear) and the radiance integral is done with
/// 16-point Gauss-Legendre (the integrand is analytic there, its optical depth < 1/2).
/// Nothing of the renderer is used (no TF table, no traversal code).
voex::FloatImage ExactImage(vtkImageData* volume, int width, int height);
}

/// The MRI head (UNC SoftLab, VolPack's brainsmall.den): 62-byte header, then uint8
/// 128 x 128 x 84, x fastest. Axes as stored: x anterior -> posterior, y superior ->
/// inferior, z across the head (sagittal slices). The file gives no spacing; 1 x 1 x 1 is
/// assumed (the head's proportions look right with it).
namespace mri
{
constexpr int Dimensions[3] = { 128, 128, 84 };
constexpr const char* File = "mri-head/brainsmall.den";
/// Null (and a message saying that scripts/fetch-data.sh fetches it) if missing.
vtkSmartPointer<vtkImageData> ReadVolume(const std::string& dataDir);
/// Skin faint and pinkish, brain tissue grey-white, fat bright; unit distance 1 voxel.
vtkSmartPointer<vtkVolumeProperty> MakeProperty();
/// A perspective view of the face and the left side from in front, 40 degrees off axis
/// (rays cross the grid obliquely), head up, 30 degree view angle.
void SetupCamera(vtkCamera* camera, vtkImageData* volume);
}

} // namespace vostudy
