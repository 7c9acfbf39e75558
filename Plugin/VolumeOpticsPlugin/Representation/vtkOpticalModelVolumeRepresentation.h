/**
 * @class   vtkOpticalModelVolumeRepresentation
 * @brief   ParaView volume representation of image data that renders with
 *          vtkOpticalModelVolumeMapper.
 *
 * vtkImageVolumeRepresentation with its volume mapper replaced by a
 * vtkOpticalModelVolumeMapper. Everything else (data delivery, transfer functions,
 * the outline shown on ranks without data, ordered compositing) is the superclass's.
 * The mapper's settings are forwarded: the setters write the mapper, the getters read it.
 *
 * The superclass's forwards to vtkSmartVolumeMapper / vtkMultiBlockVolumeMapper
 * (render mode, vector mode, 2D transfer functions, partitioned data sets) do not
 * apply to this mapper and are ignored; see vtkOpticalModelVolumeMapper for what it
 * renders (single-component point or cell scalars of vtkImageData, no shading).
 *
 * @sa vtkOpticalModelVolumeMapper vtkImageVolumeRepresentation
 */
#ifndef vtkOpticalModelVolumeRepresentation_h
#define vtkOpticalModelVolumeRepresentation_h

#include "VolumeOpticsRepresentationModule.h" // for export macro
#include "vtkImageVolumeRepresentation.h"

class vtkOpticalModelVolumeMapper;

class VOLUMEOPTICSREPRESENTATION_EXPORT vtkOpticalModelVolumeRepresentation
  : public vtkImageVolumeRepresentation
{
public:
  static vtkOpticalModelVolumeRepresentation* New();
  vtkTypeMacro(vtkOpticalModelVolumeRepresentation, vtkImageVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** Forwarded to vtkOpticalModelVolumeMapper (same values and defaults). */
  void SetOpticalModel(int model);
  int GetOpticalModel();
  void SetCompositingOrder(int order);
  int GetCompositingOrder();
  void SetSampleDistance(double distance);
  double GetSampleDistance();
  void SetEarlyTerminationError(double error);
  double GetEarlyTerminationError();
  ///@}

  /** The mapper this representation renders with (never null). */
  vtkOpticalModelVolumeMapper* GetOpticalModelMapper();

protected:
  vtkOpticalModelVolumeRepresentation();
  ~vtkOpticalModelVolumeRepresentation() override;

private:
  vtkOpticalModelVolumeRepresentation(const vtkOpticalModelVolumeRepresentation&) = delete;
  void operator=(const vtkOpticalModelVolumeRepresentation&) = delete;
};

#endif
