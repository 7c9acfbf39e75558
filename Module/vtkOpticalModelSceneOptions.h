/**
 * @class   vtkOpticalModelSceneOptions
 * @brief   vtkVolumeMapper's blend mode, clipping planes and cropping as kernel settings (private).
 *
 * Translates what a vtkVolumeMapper says about which part of the volume is seen and how
 * a ray combines it:
 * - ClippingPlanes (vtkAbstractMapper, world coordinates): each keeps the side its normal
 *   points to, as VTK's mappers do; rays are cut exactly at the planes.
 * - Cropping, CroppingRegionPlanes (in the volume's coordinates: value = origin + spacing
 *   * structured index along each of the image's axes, as VTK defines them) and
 *   CroppingRegionFlags (the 27 regions, VTK's bit order and presets).
 * - BlendMode: COMPOSITE (the optical model), MAXIMUM_INTENSITY, MINIMUM_INTENSITY,
 *   AVERAGE_INTENSITY (with AverageIPScalarRange), ADDITIVE, ISOSURFACE (the volume
 *   property's iso-surface values, unshaded) and SLICE (the property's SliceFunction, a
 *   vtkPlane) as vo::BlendMode defines them. A SLICE without a usable plane, or an unknown
 *   mode, is rendered as COMPOSITE, with a warning naming it.
 * Every setting that cannot be honoured is warned about by name, once per change, saying
 * what is rendered instead.
 */
#ifndef vtkOpticalModelSceneOptions_h
#define vtkOpticalModelSceneOptions_h

#include "vo/Render.h"
#include "vtkVolumeOpticsInternals.h"

#include <string>
#include <vector>

class vtkImageData;
class vtkObject;
class vtkVolumeMapper;
class vtkVolumeProperty;

class vtkOpticalModelSceneOptions
{
public:
  explicit vtkOpticalModelSceneOptions(vtkObject* owner);

  /// Reads the mapper's settings for its input `image` (may be null: nothing is cropped)
  /// and the iso-surface values of `property` (may be null: none).
  void Update(vtkVolumeMapper* mapper, vtkImageData* image, vtkVolumeProperty* property);

  /// Puts them into the scene and settings about to be rendered. A non-composite blend
  /// mode on pre-classified voxels (no scalar to project) falls back to composite.
  void Apply(vo::Scene& scene, vo::RenderSettings& settings);

private:
  /// Warns with `message` unless it is the last one given for `topic` (empty: no problem).
  void WarnOnChange(const std::string& topic, const std::string& message);

  vtkObject* Owner;
  vo::Clipping Clip;
  vo::BlendMode Blend = vo::BlendMode::Composite;
  int VtkBlendMode = 0;  ///< the vtkVolumeMapper::BlendModes value read
  double AverageRange[2] = { -1.0e300, 1.0e300 };
  std::vector<double> IsoValues;
  vo::ClipPlane SlicePlane{ { 0, 0, 0 }, { 0, 0, 1 } };
  vtkVolumeOpticsInternals::MessageMemory Said; // each warning once per change

};

#endif
