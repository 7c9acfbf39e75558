/**
 * @class   vtkTornadoSource
 * @brief   Crawfis' procedural tornado: a velocity field on the unit cube.
 *
 * The vector field that Roger A. Crawfis (The Ohio State University) wrote as the C
 * function `gen_tornado(xs, ys, zs, time, tornado)` in tornadoSrc.c, published on his
 * page of test data (web.cse.ohio-state.edu/~crawfis.3/Data/Tornado/, archived by the
 * Internet Archive) and widely used as a flow-visualization test case (e.g. by Inviwo
 * and TTK-based codes). It is the lecture's "Tornado Visualization" example. This class
 * re-implements the formula (not the code). With x, y, z in [0, 1] and t = Time:
 * @code
 *   xc = 0.5 + 0.1 sin(0.04 t + 10 z)          centre of the funnel at height z
 *   yc = 0.5 + 0.1 cos(0.03 t + 3 z)
 *   r  = 0.1 + 0.4 z^2 + 0.1 z sin(8 z)        funnel radius
 *   r2 = 0.2 + 0.1 z                           damping width
 *   d  = sqrt((x - xc)^2 + (y - yc)^2)         distance from the centre line
 *   s  = |r - d|;  s = (s > r2) ? 0.8 - s : 1
 *   z0 = max(0, 0.1 (0.1 - d z))               updraft
 *   q  = sqrt(d^2 + z0^2)
 *   s  = (r + r2 - q) s / (q + 1e-11) / (1 + z)
 *   v  = ( s (y - yc) + 0.1 (x - xc),  -s (x - xc) + 0.1 (y - yc),  s z0 )
 * @endcode
 * (the original's own comment notes that the `0.8 - s` branch makes the magnitude
 * discontinuous where |r - d| = r2; kept, since it is the published field). The
 * magnitude is largest along the funnel; at time 0 it runs from 0 to about 0.31 over the
 * cube (the original's comment says "0.0 to around 0.4").
 *
 * Output: vtkImageData of Dimensions (default 64 x 64 x 64) points spanning the unit
 * cube (origin 0, spacing 1 / (n - 1) per axis, as the original maps index to [0, 1]),
 * with the float point arrays "Velocity" (3 components, the active vectors) and
 * "VelocityMagnitude" (|v|, the active scalars: what a volume renderer shows). The
 * values are unitless, as in the original. Evaluated in double precision and stored as
 * float; multithreaded with vtkSMPTools over z (bit-for-bit the same for any thread
 * count). Produces any requested sub-extent of the whole extent.
 */
#ifndef vtkTornadoSource_h
#define vtkTornadoSource_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkImageAlgorithm.h"

class VOLUMEOPTICS_EXPORT vtkTornadoSource : public vtkImageAlgorithm
{
public:
  static vtkTornadoSource* New();
  vtkTypeMacro(vtkTornadoSource, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** Number of points along x, y and z, each at least 2 (default 64). */
  vtkSetVector3Macro(Dimensions, int);
  vtkGetVector3Macro(Dimensions, int);
  ///@}

  ///@{
  /** The formula's time t (default 0): the funnel's centre line turns with it. */
  vtkSetMacro(Time, double);
  vtkGetMacro(Time, double);
  ///@}

  /** The formula above at one point (x, y, z) and time t; v receives the velocity. */
  static void EvaluateVelocity(double x, double y, double z, double t, double v[3]);

protected:
  vtkTornadoSource();
  ~vtkTornadoSource() override = default;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int Dimensions[3] = { 64, 64, 64 };
  double Time = 0;

private:
  vtkTornadoSource(const vtkTornadoSource&) = delete;
  void operator=(const vtkTornadoSource&) = delete;
};

#endif
