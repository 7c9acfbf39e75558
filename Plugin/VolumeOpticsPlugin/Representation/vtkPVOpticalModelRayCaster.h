/**
 * @class   vtkPVOpticalModelRayCaster
 * @brief   vtkOpticalModelRayCaster with its camera and volume property given as plain
 *          settings, for a ParaView filter.
 *
 * ParaView has no proxies for a vtkCamera or a vtkVolumeProperty, so this subclass owns
 * both and exposes what a filter panel can set: the camera's position, focal point,
 * view-up, view angle (or parallel scale with ParallelProjection), and the colour map,
 * opacity function, unit distance and interpolation of the volume property. Everything
 * else (the optical model, sampling, output size) is the superclass's.
 *
 * @sa vtkOpticalModelRayCaster
 */
#ifndef vtkPVOpticalModelRayCaster_h
#define vtkPVOpticalModelRayCaster_h

#include "VolumeOpticsRepresentationModule.h" // for export macro
#include "vtkOpticalModelRayCaster.h"

#include "vtkNew.h" // for vtkNew

class vtkCamera;
class vtkColorTransferFunction;
class vtkPiecewiseFunction;
class vtkVolumeProperty;

class VOLUMEOPTICSREPRESENTATION_EXPORT vtkPVOpticalModelRayCaster : public vtkOpticalModelRayCaster
{
public:
  static vtkPVOpticalModelRayCaster* New();
  vtkTypeMacro(vtkPVOpticalModelRayCaster, vtkOpticalModelRayCaster);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** The camera (world units, degrees), as vtkCamera's setters of the same names. */
  void SetCameraPosition(double x, double y, double z);
  void SetCameraFocalPoint(double x, double y, double z);
  void SetCameraViewUp(double x, double y, double z);
  void SetCameraViewAngle(double degrees);
  void SetCameraParallelProjection(bool parallel);
  void SetCameraParallelScale(double scale);
  ///@}

  ///@{
  /** The volume property: colour map, opacity function, unit distance, interpolation. */
  void SetColorTransferFunction(vtkColorTransferFunction* colors);
  void SetScalarOpacityFunction(vtkPiecewiseFunction* opacity);
  void SetScalarOpacityUnitDistance(double distance);
  void SetInterpolationType(int type);
  ///@}

  /** Includes the colour map's and the opacity function's modification times. */
  vtkMTimeType GetMTime() override;

protected:
  vtkPVOpticalModelRayCaster();
  ~vtkPVOpticalModelRayCaster() override;

private:
  vtkPVOpticalModelRayCaster(const vtkPVOpticalModelRayCaster&) = delete;
  void operator=(const vtkPVOpticalModelRayCaster&) = delete;

  vtkNew<vtkCamera> OwnCamera;
  vtkNew<vtkVolumeProperty> OwnProperty;
};

#endif
