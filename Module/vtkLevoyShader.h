/**
 * @class   vtkLevoyShader
 * @brief   Levoy's (1988) per-voxel Phong shading: a pre-classified RGBA volume.
 *
 * Step 1 of Levoy's ray-casting pipeline, colour half. Every point of the input
 * vtkImageData gets a colour by Phong shading with the gradient of its scalar f as the
 * surface normal, and an opacity from the input's "Opacity" array (what
 * vtkLevoyClassifier adds), giving the pre-classified volume that a renderer
 * interpolates (classify, then interpolate).
 *
 * With c the colour transfer function at f, N the unit normal, L_l the unit direction
 * towards light l of RGB intensity I_l, V the unit direction towards the eye and
 * H_l = (L_l + V) / |L_l + V|:
 * @code
 *   C = ka c + cue(x) sum_l I_l [kd c max(N.L_l, 0) + ks max(N.H_l, 0)^n]
 * @endcode
 * (ka, kd, ks, n = Ambient, Diffuse, Specular, SpecularPower; the specular term only
 * where N.L_l > 0, and none for a light straight behind the volume, L_l = -V). Where
 * grad f = 0 there is no normal and C = ka c: ambient only (no zero vector is ever
 * normalised). With TwoSidedLighting on (default) N = +-grad f / |grad f| facing the eye;
 * off, N = -grad f / |grad f| (out of dense objects, VTK's convention). Depth cueing
 * (Levoy's 1 / (k1 + k2 d)) divides the diffuse and specular terms, d being the distance
 * along the view direction from the front of the bounding box of the whole extent (the
 * same for every piece). The view is
 * parallel: one view direction for all points (the Camera's direction of projection if
 * a camera is set, else ViewDirection). Gradients are those of vtkLevoyClassifier (world
 * units, spacing and direction matrix honoured, one-sided at the borders).
 *
 * Output: the input image with its point data passed through, plus the float point
 * array "RGBA", 4 components, set as the active scalars. This is VTK's dependent
 * components convention (vtkVolumeProperty::IndependentComponentsOff with 4 components:
 * RGB is the colour, the 4th component the opacity), and precisely:
 * - components 0-2 are the shaded colour C, NOT premultiplied by opacity: linear, >= 0,
 *   finite, not clamped to 1 (ambient + diffuse + specular can exceed 1);
 * - component 3 is the opacity alpha in [0, 1], copied from the input's opacity array
 *   (clamped; NaN becomes 0). It is the classifier's opacity, unitless; a VTK-style
 *   renderer reads it as the opacity of one ScalarOpacityUnitDistance.
 * A renderer must premultiply, (alpha C, alpha), before interpolating between voxels
 * (Levoy's erratum: interpolate opacity-weighted colours), so that a transparent voxel's
 * colour does not bleed into its neighbours.
 *
 * Lights: the directions added with AddLightDirection plus every switched-on vtkLight
 * added with AddLight (scene lights from Position to FocalPoint; headlights along the
 * view direction; camera lights through the camera's light transform, which needs a
 * Camera; positional lights are treated as directional, with a warning). Intensity
 * times DiffuseColor is a light's RGB intensity. With no light at all, one white
 * headlight of intensity 1 is used, as vtkRenderer does.
 *
 * The colour transfer function is sampled over the finite data range of the input: one
 * entry per integer value for integer scalars spanning at most 2^20 values (exact),
 * otherwise ColorTableSize entries interpolated linearly. In the latter case a piece's
 * range is its own, so pieces of float data can differ from the whole-extent output by
 * the table's interpolation error (a transfer function linear between its nodes: by
 * rounding only).
 *
 * Bad input has a defined output. A NaN or infinite voxel changes only the points whose
 * stencil (the point and its axis neighbours) contains it; those get (0, 0, 0, 0).
 * No input, empty image, missing, cell or multi-component scalars, a singular
 * placement, or no colour transfer function: an error and RGBA = 0 everywhere. No
 * opacity array: a warning and alpha = 1 everywhere. An opacity array of the wrong
 * shape: an error and alpha = 0. Non-finite parameters: an error and the documented
 * substitute (vtkVolumeProperty's defaults; a (0, 0, -1) view direction; bad lights are
 * dropped). Every output value is finite and >= 0 for every finite setting: a colour
 * whose true value exceeds the float range (a tiny DepthCueConstant at the front of the
 * volume, intensities near DBL_MAX) is stored as FLT_MAX; settings beyond 1e+-60 of
 * the ordinary range are computed with wide exponents, so that no intermediate overflow
 * or underflow changes the result.
 *
 * Multithreaded with vtkSMPTools like vtkLevoyClassifier; bit-for-bit the same output
 * for any thread count. Pieces as vtkLevoyClassifier: one ghost layer is requested and
 * exactly the requested extent produced; the opacity array is read on the input's
 * extent, ghost layer included.
 *
 * @sa vtkLevoyClassifier
 */
#ifndef vtkLevoyShader_h
#define vtkLevoyShader_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <array>  // for light directions
#include <memory> // for std::unique_ptr
#include <vector> // for light directions

class vtkCamera;
class vtkColorTransferFunction;
class vtkLight;
class vtkLightCollection;

class VOLUMEOPTICS_EXPORT vtkLevoyShader : public vtkImageAlgorithm
{
public:
  static vtkLevoyShader* New();
  vtkTypeMacro(vtkLevoyShader, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** The colour transfer function c(f) (required). */
  virtual void SetColorTransferFunction(vtkColorTransferFunction*);
  vtkGetObjectMacro(ColorTransferFunction, vtkColorTransferFunction);
  ///@}

  ///@{
  /** Phong coefficients, with vtkVolumeProperty's ranges and defaults (0.1, 0.7, 0.2, 10). */
  vtkSetClampMacro(Ambient, double, 0.0, 1.0);
  vtkGetMacro(Ambient, double);
  vtkSetClampMacro(Diffuse, double, 0.0, 1.0);
  vtkGetMacro(Diffuse, double);
  vtkSetClampMacro(Specular, double, 0.0, 1.0);
  vtkGetMacro(Specular, double);
  vtkSetClampMacro(SpecularPower, double, 0.0, 128.0);
  vtkGetMacro(SpecularPower, double);
  ///@}

  ///@{
  /**
   * Directional lights given as the direction in which the light travels (from the
   * light into the scene, as from a vtkLight's position to its focal point), with a grey
   * intensity >= 0.
   */
  void AddLightDirection(double dx, double dy, double dz, double intensity = 1.0);
  void RemoveAllLightDirections();
  int GetNumberOfLightDirections() const { return static_cast<int>(this->LightDirections.size()); }
  ///@}

  ///@{
  /** vtkLights (see the class description for how each type is used). */
  void AddLight(vtkLight* light);
  void RemoveAllLights();
  vtkGetObjectMacro(Lights, vtkLightCollection);
  ///@}

  ///@{
  /**
   * The view direction (direction of projection, from the eye into the scene; default
   * (0, 0, -1), VTK's default camera). Used when no Camera is set.
   */
  vtkSetVector3Macro(ViewDirection, double);
  vtkGetVector3Macro(ViewDirection, double);
  ///@}

  ///@{
  /**
   * Optional camera: its direction of projection replaces ViewDirection, and it places
   * camera lights and headlights.
   */
  virtual void SetCamera(vtkCamera*);
  vtkGetObjectMacro(Camera, vtkCamera);
  ///@}

  ///@{
  /** Light both sides of a surface, the normal facing the eye (default on). */
  vtkSetMacro(TwoSidedLighting, bool);
  vtkGetMacro(TwoSidedLighting, bool);
  vtkBooleanMacro(TwoSidedLighting, bool);
  ///@}

  ///@{
  /**
   * Depth cueing (default off): diffuse and specular are divided by k1 + k2 d, d the
   * world distance along the view direction from the front of the volume. k1 =
   * DepthCueConstant > 0 (default 1), k2 = DepthCueSlope >= 0 per world length (default 0).
   */
  vtkSetMacro(DepthCueing, bool);
  vtkGetMacro(DepthCueing, bool);
  vtkBooleanMacro(DepthCueing, bool);
  vtkSetClampMacro(DepthCueConstant, double, 0.0, VTK_DOUBLE_MAX); // 0 is refused at execution
  vtkGetMacro(DepthCueConstant, double);
  vtkSetClampMacro(DepthCueSlope, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(DepthCueSlope, double);
  ///@}

  ///@{
  /** Name of the input point array holding the opacity (default "Opacity"). */
  vtkSetStringMacro(OpacityArrayName);
  vtkGetStringMacro(OpacityArrayName);
  ///@}

  ///@{
  /** Entries of the sampled colour transfer function for non-integer data (default 4096). */
  vtkSetClampMacro(ColorTableSize, int, 2, 1 << 20);
  vtkGetMacro(ColorTableSize, int);
  ///@}

  ///@{
  /** Maximum number of threads (0, the default: all cores). */
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  /** Points given the defined zero output in the last execution (bad stencils). */
  vtkGetMacro(LastNumberOfBadStencils, vtkIdType);

  vtkMTimeType GetMTime() override;

protected:
  vtkLevoyShader();
  ~vtkLevoyShader() override;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  vtkColorTransferFunction* ColorTransferFunction = nullptr;
  double Ambient = 0.1;
  double Diffuse = 0.7;
  double Specular = 0.2;
  double SpecularPower = 10.0;
  vtkLightCollection* Lights = nullptr;
  double ViewDirection[3] = { 0, 0, -1 };
  vtkCamera* Camera = nullptr;
  bool TwoSidedLighting = true;
  bool DepthCueing = false;
  double DepthCueConstant = 1.0;
  double DepthCueSlope = 0.0;
  char* OpacityArrayName = nullptr;
  int ColorTableSize = 4096;
  int NumberOfThreads = 0;
  vtkIdType LastNumberOfBadStencils = 0;

private:
  vtkLevoyShader(const vtkLevoyShader&) = delete;
  void operator=(const vtkLevoyShader&) = delete;

  std::vector<std::array<double, 4>> LightDirections; // dx, dy, dz, intensity
  struct Cache;
  std::unique_ptr<Cache> ArrayCache;
};

#endif
