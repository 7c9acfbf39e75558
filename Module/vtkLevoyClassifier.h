/**
 * @class   vtkLevoyClassifier
 * @brief   Levoy's (1988) gradient-based opacity classification of a scalar volume.
 *
 * Step 1 of Levoy's ray-casting pipeline, opacity half: every point of the input
 * vtkImageData gets an opacity from its scalar value f and the magnitude of the gradient
 * of f, by one of Levoy's two classifiers:
 *
 * - ISOVALUE_CONTOURS (default): one or more contours (f_v, alpha_v, r), each
 *   @code
 *   alpha = alpha_v                              if |grad f| = 0 and f = f_v
 *           alpha_v (1 - |f_v - f| / (r |grad f|))  if |grad f| > 0 and |f_v - f| <= r |grad f|
 *           0                                    otherwise
 *   @endcode
 *   i.e. a triangle of half-width r |grad f| around f_v in value space, which shows a
 *   surface of world thickness about 2 r whatever the local steepness of f. Several
 *   contours combine as 1 - prod_n (1 - alpha_n).
 * - REGION_BOUNDARIES: tissues f_v1 < ... < f_vN with opacities alpha_vn; between two
 *   neighbours the opacity is interpolated linearly in f and multiplied by
 *   GradientScale |grad f|, clamped to 1; 0 outside [f_v1, f_vN]. Only the boundaries
 *   between tissues, where |grad f| is large, show.
 *
 * Gradients are central differences in world units: index-space differences mapped by the
 * inverse transpose of the image's index-to-world map, so spacing and the direction
 * matrix are honoured (exact for linear fields); one-sided at the borders; an axis one
 * point thick has zero derivative along it. Units: r is a world length, |grad f| is in
 * scalar units per world length, GradientScale in world length per scalar unit. Scalars
 * are compared with f_v at float precision (they are converted to float once).
 *
 * Output: the input image with its point data passed through (the active scalars stay
 * the input's) and the float point arrays
 * - "Opacity" (1 component), always;
 * - "GradientMagnitude" (1 component) with ComputeGradientMagnitude on;
 * - "Normals" (3 components, set as the active normals) with ComputeNormals on:
 *   Levoy's N = grad f / |grad f|, pointing towards higher values; 0 where grad f = 0.
 *
 * Bad input has a defined output. A NaN or infinite voxel changes only the points whose
 * stencil (the point and its axis neighbours) contains it; those get opacity 0,
 * gradient magnitude 0 and normal 0 (one warning with the count). No input, empty
 * image, missing, cell or multi-component scalars, or a singular placement: an error,
 * and every output array is 0. A contour with r not finite and > 0, or a non-finite
 * f_v or NaN alpha_v: an error, and the contour is ignored; alpha_v outside [0, 1] is
 * clamped with a warning. Tissue values not strictly increasing or not finite: an error
 * and opacity 0. Every output value is finite.
 *
 * The work is multithreaded with vtkSMPTools (NumberOfThreads, 0 = all cores; the
 * STDThread backend unless VTK_SMP_BACKEND_IN_USE selects one). Each point depends on its
 * own stencil only, so the output is bit-for-bit the same for any thread count.
 *
 * Pieces (streaming, MPI): the input is asked for the requested update extent grown by
 * one layer on every side, clamped to the whole extent (as vtkImageGradient does), so
 * that the central differences at a piece's faces have their neighbours. The output is
 * exactly the requested extent (the input's arrays passed through are cropped to it),
 * and equals the whole-extent output on its points bit for bit. A request by piece
 * number (UpdatePiece, ParaView, MPI) is split into an extent by the executive's
 * vtkExtentTranslator (the filter declares CAN_PRODUCE_SUB_EXTENT) and asks its input
 * for one more ghost level, which a source that splits pieces turns into the same layer.
 *
 * @sa vtkLevoyShader (colours by Phong shading; takes this filter's output)
 */
#ifndef vtkLevoyClassifier_h
#define vtkLevoyClassifier_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr
#include <vector> // for the contour and tissue lists

class VOLUMEOPTICS_EXPORT vtkLevoyClassifier : public vtkImageAlgorithm
{
public:
  static vtkLevoyClassifier* New();
  vtkTypeMacro(vtkLevoyClassifier, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum ClassificationModes
  {
    ISOVALUE_CONTOURS = 0,
    REGION_BOUNDARIES = 1
  };

  ///@{
  /** Which of Levoy's classifiers to use (default ISOVALUE_CONTOURS). */
  vtkSetClampMacro(ClassificationMode, int, ISOVALUE_CONTOURS, REGION_BOUNDARIES);
  vtkGetMacro(ClassificationMode, int);
  void SetClassificationModeToIsoValueContours() { this->SetClassificationMode(ISOVALUE_CONTOURS); }
  void SetClassificationModeToRegionBoundaries() { this->SetClassificationMode(REGION_BOUNDARIES); }
  ///@}

  ///@{
  /**
   * Isovalue contours: value f_v (scalar units), opacity alpha_v in [0, 1] and transition
   * thickness r > 0 (world units: the opacity falls to 0 at a distance r from the
   * isosurface). Contours are combined in the order added.
   */
  void AddIsoValue(double value, double opacity, double thickness);
  void RemoveAllIsoValues();
  int GetNumberOfIsoValues() const { return static_cast<int>(this->IsoValues.size()); }
  /** (f_v, alpha_v, r) of contour `index`; false if there is no such contour. */
  bool GetIsoValue(int index, double contour[3]) const;
  ///@}

  ///@{
  /**
   * Region-boundary tissues: value f_vn and opacity alpha_vn in [0, 1], added in strictly
   * increasing order of value.
   */
  void AddTissue(double value, double opacity);
  void RemoveAllTissues();
  int GetNumberOfTissues() const { return static_cast<int>(this->Tissues.size()); }
  /** (f_vn, alpha_vn) of tissue `index`; false if there is no such tissue. */
  bool GetTissue(int index, double tissue[2]) const;
  ///@}

  ///@{
  /**
   * Region boundaries: world length per scalar unit by which |grad f| is scaled into an
   * opacity factor (Levoy's formula is 1, the default). For data whose steepest
   * boundaries have |grad f| = G, about 1 / G makes them reach the tissue opacities.
   */
  vtkSetClampMacro(GradientScale, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(GradientScale, double);
  ///@}

  ///@{
  /** Also output "GradientMagnitude" / "Normals" (default off). */
  vtkSetMacro(ComputeGradientMagnitude, bool);
  vtkGetMacro(ComputeGradientMagnitude, bool);
  vtkBooleanMacro(ComputeGradientMagnitude, bool);
  vtkSetMacro(ComputeNormals, bool);
  vtkGetMacro(ComputeNormals, bool);
  vtkBooleanMacro(ComputeNormals, bool);
  ///@}

  ///@{
  /** Maximum number of threads (0, the default: all cores). */
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  /** Points given the defined zero output in the last execution (bad stencils). */
  vtkGetMacro(LastNumberOfBadStencils, vtkIdType);

protected:
  vtkLevoyClassifier();
  ~vtkLevoyClassifier() override;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int ClassificationMode = ISOVALUE_CONTOURS;
  double GradientScale = 1.0;
  bool ComputeGradientMagnitude = false;
  bool ComputeNormals = false;
  int NumberOfThreads = 0;
  vtkIdType LastNumberOfBadStencils = 0;

private:
  vtkLevoyClassifier(const vtkLevoyClassifier&) = delete;
  void operator=(const vtkLevoyClassifier&) = delete;

  struct Contour
  {
    double Value, Opacity, Thickness;
  };
  struct Tissue
  {
    double Value, Opacity;
  };
  std::vector<Contour> IsoValues;
  std::vector<Tissue> Tissues;
  struct Cache;
  std::unique_ptr<Cache> ArrayCache;
};

#endif
