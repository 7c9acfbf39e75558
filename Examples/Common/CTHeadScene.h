// The CT head scene shared by the examples and the benchmark: where the data lives, how it
// is read, its transfer functions and its camera, plus small helpers for timing, images
// and machine information. One place, so that every program renders the same scene.
#pragma once

#include "vtkOpticalModelVolumeMapper.h"
#include "vtkSmartPointer.h"

#include <string>
#include <vector>

class vtkCamera;
class vtkImageData;
class vtkRenderWindow;
class vtkVolumeProperty;

namespace voex
{

/// The CT head (ProMED CT 0051, from InVesalius' Cranium.inv3), as scripts/fetch-data.sh
/// stores it: raw int16 little-endian, x fastest, in Hounsfield units.
constexpr int CTHeadDimensions[3] = { 256, 256, 108 };
constexpr double CTHeadSpacing[3] = { 0.95703119999999997, 0.95703119999999997, 1.5 };
constexpr const char* CTHeadFile = "ct-head/matrix.dat";
/// The standard image size of the scene.
constexpr int ImageSize = 512;

/// $VOLUMEOPTICS_DATA_DIR if set, else <repository>/data.
std::string DefaultDataDirectory();
/// <repository>/output.
std::string DefaultOutputDirectory();

/// Reads the CT head from dataDir/ct-head/matrix.dat with vtkImageReader2. The file's rows
/// run from the top of each slice (vtkImageReader2's default, FileLowerLeft off), which
/// gives patient coordinates: +x to the patient's left, +y posterior, +z superior.
/// Returns null after printing to stderr what is missing and that scripts/fetch-data.sh
/// fetches it.
vtkSmartPointer<vtkImageData> ReadCTHead(const std::string& dataDir);

/// The standard skin-and-bone transfer functions (see the .cxx for the values); linear
/// interpolation, shading off.
vtkSmartPointer<vtkVolumeProperty> MakeCTHeadProperty();
/// ScalarOpacityUnitDistance of MakeCTHeadProperty, in mm.
double CTHeadOpacityUnitDistance();

/// The standard camera: looking at the face from the front (along +y), head up (+z),
/// the whole volume in view with a 30 degree view angle. The clipping range encloses the
/// volume.
void SetupCTHeadCamera(vtkCamera* camera, vtkImageData* volume);

/// Milliseconds on a monotonic clock.
double NowMs();
/// Median of the values (the mean of the two middle ones for an even count); 0 if empty.
double Median(std::vector<double> values);

/// A window-free rendering result: premultiplied linear RGB radiance and transmittance.
struct FloatImage
{
  int Width = 0;
  int Height = 0;
  std::vector<float> Rgb;           ///< 3 per pixel, from the bottom row up
  std::vector<float> Transmittance; ///< 1 per pixel
};
/// Copies the "Radiance" and "Transmittance" arrays of vtkOpticalModelRayCaster's output.
FloatImage FromRayCasterOutput(vtkImageData* output);
/// A timed window-free render of the kind the benchmark and the study take as reference:
/// vtkOpticalModelRayCaster, emission + absorption with its default traversal and the rule
/// `quadrature` (a vtkOpticalModelVolumeMapper::Quadratures value), no early
/// termination, size x size. resetClippingRange false keeps the camera's own clipping
/// range (a renderer's). ms and samples of the Update().
FloatImage RenderReference(vtkImageData* volume, vtkVolumeProperty* property, vtkCamera* camera,
  int size, double step, int threads, bool resetClippingRange, double& ms, long long& samples,
  int quadrature = vtkOpticalModelVolumeMapper::MIDPOINT);

/// An 8-bit RGB image, from the bottom row up (OpenGL/VTK order).
struct Rgb8Image
{
  int Width = 0;
  int Height = 0;
  std::vector<unsigned char> Rgb;
};
/// Tone mapping of the examples: pixel = RGB + T * background, clamped to [0, 1], rounded
/// to 8 bits (linear values, no gamma).
Rgb8Image ToneMap(const FloatImage& image, const double background[3]);
/// Reads the render window's colour buffer (vtkWindowToImageFilter, back buffer, RGB,
/// re-rendering first).
Rgb8Image ReadWindow(vtkRenderWindow* window);
/// Writes a PNG with vtkPNGWriter; false (and a message) on failure.
bool WritePNG(const Rgb8Image& image, const std::string& path);

/// Error of an 8-bit image against float linear RGB over a black background, clamped to
/// [0, 1] as the framebuffer clamps, in units of [0, 1]; over all pixels and channels.
struct ImageError
{
  double Rmse = 0;
  double MaxAbs = 0;
  /// Fraction of channel values off by more than 2/255.
  double FractionAbove2 = 0;
};
ImageError CompareToReference(const Rgb8Image& image, const FloatImage& reference);
/// The same measure between two float images (both over black, clamped).
ImageError CompareFloat(const FloatImage& a, const FloatImage& b);
/// A grey map of the per-pixel largest channel error of `image` against `reference` (as in
/// CompareToReference), multiplied by `gain` and clamped: white = error >= 1 / gain.
Rgb8Image ErrorMap(const Rgb8Image& image, const FloatImage& reference, double gain);

/// Makes a directory and its parents; false (and a message) on failure.
bool MakeDirectories(const std::string& path);

/// The full VTK version (e.g. 9.2.20230111); the plain one where the build gives no full
/// string (Debian's VTK 9.1 prints an empty one).
std::string VtkVersion();
/// The "model name" of /proc/cpuinfo, and the number of online CPUs.
std::string CpuModel();
int LogicalCpuCount();
/// The three load averages of /proc/loadavg ("1 min, 5 min, 15 min").
std::string LoadAverage();
/// CPU time of the whole process (all threads), ms.
double CpuMs();
/// The OpenGL renderer string of a window that has rendered (e.g. "llvmpipe (...)").
std::string GLRendererName(vtkRenderWindow* window);

/// Parses "--name value" and "--name=value" options and "--flag" switches (the names in
/// `switches`, which take no value); positional arguments are kept in order.
class Options
{
public:
  Options(int argc, char* argv[], const std::vector<std::string>& switches = {});
  bool Has(const std::string& name) const;
  std::string Get(const std::string& name, const std::string& fallback) const;
  double GetDouble(const std::string& name, double fallback) const;
  int GetInt(const std::string& name, int fallback) const;
  const std::vector<std::string>& Positional() const { return this->Args; }
  /// Names given that are not in `known`; prints them and returns false if any.
  bool CheckKnown(const std::vector<std::string>& known) const;

private:
  std::vector<std::pair<std::string, std::string>> Named;
  std::vector<std::string> Args;
};

} // namespace voex
