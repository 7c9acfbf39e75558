#include "vtkOpticalModelSceneOptions.h"

#include "vtkImageData.h"
#include "vtkObject.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkContourValues.h"
#include "vtkVolumeMapper.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <sstream>

namespace
{
const char* BlendModeName(int mode)
{
  static const char* names[] = { "COMPOSITE_BLEND", "MAXIMUM_INTENSITY_BLEND",
    "MINIMUM_INTENSITY_BLEND", "AVERAGE_INTENSITY_BLEND", "ADDITIVE_BLEND", "ISOSURFACE_BLEND",
    "SLICE_BLEND" };
  return mode >= 0 && mode < 7 ? names[mode] : nullptr;
}
}

vtkOpticalModelSceneOptions::vtkOpticalModelSceneOptions(vtkObject* owner)
  : Owner(owner)
{
}

void vtkOpticalModelSceneOptions::WarnOnChange(const std::string& topic, const std::string& message)
{
  if (this->Said.IsNew(topic, message))
  {
    vtkWarningWithObjectMacro(this->Owner, << message);
  }
}

void vtkOpticalModelSceneOptions::Update(
  vtkVolumeMapper* mapper, vtkImageData* image, vtkVolumeProperty* property)
{
  // Blend mode.
  const int mode = mapper->GetBlendMode();
  this->VtkBlendMode = mode;
  std::string blendWarning;
  switch (mode)
  {
    case vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND:
      this->Blend = vo::BlendMode::MaximumIntensity;
      break;
    case vtkVolumeMapper::MINIMUM_INTENSITY_BLEND:
      this->Blend = vo::BlendMode::MinimumIntensity;
      break;
    case vtkVolumeMapper::AVERAGE_INTENSITY_BLEND:
      this->Blend = vo::BlendMode::AverageIntensity;
      break;
    case vtkVolumeMapper::ADDITIVE_BLEND:
      this->Blend = vo::BlendMode::Additive;
      break;
    case vtkVolumeMapper::ISOSURFACE_BLEND:
      this->Blend = vo::BlendMode::IsoSurface;
      break;
    case vtkVolumeMapper::SLICE_BLEND:
    {
      vtkPlane* plane = property ? vtkPlane::SafeDownCast(property->GetSliceFunction()) : nullptr;
      const double* o = plane ? plane->GetOrigin() : nullptr;
      const double* n = plane ? plane->GetNormal() : nullptr;
      const vo::ClipPlane slice = plane
        ? vo::ClipPlane{ { o[0], o[1], o[2] }, { n[0], n[1], n[2] } }
        : vo::ClipPlane{ { 0, 0, 0 }, { 0, 0, 0 } };
      if (vo::IsFinite(slice.Origin) && vo::IsFinite(slice.Normal) && vo::Length(slice.Normal) > 0)
      {
        this->Blend = vo::BlendMode::Slice;
        this->SlicePlane = slice;
      }
      else
      {
        this->Blend = vo::BlendMode::Composite;
        blendWarning = "BlendMode SLICE_BLEND needs a vtkPlane with a finite origin and a nonzero "
                       "finite normal as the volume property's SliceFunction; rendering "
                       "COMPOSITE_BLEND (the optical model) instead.";
      }
      break;
    }
    case vtkVolumeMapper::COMPOSITE_BLEND:
      this->Blend = vo::BlendMode::Composite;
      break;
    default:
      this->Blend = vo::BlendMode::Composite;
      blendWarning = BlendModeName(mode)
        ? std::string("BlendMode ") + BlendModeName(mode) +
          " is not implemented by this mapper; rendering COMPOSITE_BLEND (the optical model) "
          "instead."
        : "BlendMode " + std::to_string(mode) +
          " is not a vtkVolumeMapper blend mode; rendering COMPOSITE_BLEND (the optical model) "
          "instead.";
  }
  this->WarnOnChange("BlendMode", blendWarning);

  // Iso-surface values: the finite ones; without any, nothing is rendered (as VTK's GPU
  // mapper renders nothing without contours).
  this->IsoValues.clear();
  std::string isoWarning;
  if (this->Blend == vo::BlendMode::IsoSurface)
  {
    vtkContourValues* values = property ? property->GetIsoSurfaceValues() : nullptr;
    int dropped = 0;
    for (int i = 0; values && i < values->GetNumberOfContours(); ++i)
    {
      const double v = values->GetValue(i);
      (std::isfinite(v) ? (this->IsoValues.push_back(v), 0) : ++dropped);
    }
    if (this->IsoValues.empty())
    {
      isoWarning = "BlendMode ISOSURFACE_BLEND with no finite iso-surface value in the volume "
                   "property (vtkVolumeProperty::GetIsoSurfaceValues): nothing is rendered.";
    }
    else if (dropped > 0)
    {
      isoWarning = std::to_string(dropped) + " iso-surface values are not finite and are ignored.";
    }
    if (property && property->GetShade())
    {
      isoWarning += std::string(isoWarning.empty() ? "" : " ") +
        "Shade is not implemented for ISOSURFACE_BLEND: the surfaces are rendered unshaded, "
        "in the colour and opacity of the transfer functions at their values.";
    }
  }
  this->WarnOnChange("IsoSurfaceValues", isoWarning);

  const double* range = mapper->GetAverageIPScalarRange();
  std::string rangeWarning;
  this->AverageRange[0] = -1.0e300;
  this->AverageRange[1] = 1.0e300;
  if (this->Blend == vo::BlendMode::AverageIntensity)
  {
    if (range[0] <= range[1]) // false for NaN
    {
      this->AverageRange[0] = range[0];
      this->AverageRange[1] = range[1];
    }
    else
    {
      std::ostringstream why;
      why << "AverageIPScalarRange [" << range[0] << ", " << range[1]
          << "] is empty or not a number; averaging over all scalars instead.";
      rangeWarning = why.str();
    }
  }
  this->WarnOnChange("AverageIPScalarRange", rangeWarning);

  // Clipping planes, in world coordinates.
  this->Clip.Planes.clear();
  std::string planeWarning;
  if (vtkPlaneCollection* planes = mapper->GetClippingPlanes())
  {
    for (int i = 0; i < planes->GetNumberOfItems(); ++i)
    {
      vtkPlane* plane = planes->GetItem(i);
      if (!plane)
      {
        continue;
      }
      const double* o = plane->GetOrigin();
      const double* n = plane->GetNormal();
      vo::ClipPlane p{ { o[0], o[1], o[2] }, { n[0], n[1], n[2] } };
      if (!vo::IsFinite(p.Origin) || !vo::IsFinite(p.Normal) || !(vo::Length(p.Normal) > 0))
      {
        std::ostringstream why;
        why << "ClippingPlanes: plane " << i << " (origin " << o[0] << " " << o[1] << " " << o[2]
            << ", normal " << n[0] << " " << n[1] << " " << n[2]
            << ") has a zero or non-finite normal or origin; it is ignored.";
        planeWarning += why.str();
        continue;
      }
      this->Clip.Planes.push_back(p);
    }
  }
  this->WarnOnChange("ClippingPlanes", planeWarning);

  // Cropping, from the volume's coordinates to the kernel's index coordinates (index 0 at
  // the extent's first point).
  vo::CroppingRegions& crop = this->Clip.Cropping;
  crop.Enabled = false;
  std::string croppingWarning;
  if (mapper->GetCropping() && image)
  {
    const double* planes = mapper->GetCroppingRegionPlanes();
    const double* origin = image->GetOrigin();
    const double* spacing = image->GetSpacing();
    const int* extent = image->GetExtent();
    bool valid = true;
    for (int a = 0; a < 3; ++a)
    {
      valid = valid && std::isfinite(planes[2 * a]) && std::isfinite(planes[2 * a + 1]) &&
        planes[2 * a] <= planes[2 * a + 1] && spacing[a] != 0;
      for (int side = 0; side < 2; ++side)
      {
        crop.Planes[2 * a + side] = (planes[2 * a + side] - origin[a]) / spacing[a] - extent[2 * a];
        valid = valid && std::isfinite(crop.Planes[2 * a + side]); // e.g. 1e300 / 1e-300
      }
      if (spacing[a] < 0)
      {
        std::swap(crop.Planes[2 * a], crop.Planes[2 * a + 1]);
      }
    }
    if (valid)
    {
      crop.Enabled = true;
      crop.Flags = mapper->GetCroppingRegionFlags();
    }
    else
    {
      std::ostringstream why;
      why << "CroppingRegionPlanes (" << planes[0] << ", " << planes[1] << ", " << planes[2]
          << ", " << planes[3] << ", " << planes[4] << ", " << planes[5]
          << ") are not finite with min <= max per axis (or not finite in voxels); rendering "
             "without cropping.";
      croppingWarning = why.str();
    }
  }
  this->WarnOnChange("Cropping", croppingWarning);
}

void vtkOpticalModelSceneOptions::Apply(vo::Scene& scene, vo::RenderSettings& settings)
{
  scene.Clip = this->Clip;
  settings.Blend = this->Blend;
  settings.AverageIntensityRange[0] = this->AverageRange[0];
  settings.AverageIntensityRange[1] = this->AverageRange[1];
  settings.IsoValues = this->IsoValues;
  settings.SlicePlane = this->SlicePlane;
  std::string classifiedWarning;
  if (scene.Classified && this->Blend != vo::BlendMode::Composite)
  {
    settings.Blend = vo::BlendMode::Composite;
    classifiedWarning = std::string("BlendMode ") + BlendModeName(this->VtkBlendMode) +
      " projects a scalar, but the input is pre-classified RGBA (four dependent "
      "components); rendering COMPOSITE_BLEND (the optical model) instead.";
  }
  this->WarnOnChange("ClassifiedBlendMode", classifiedWarning);
}
