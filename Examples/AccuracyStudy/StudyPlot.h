// Log-log charts of error against time, drawn with VTK's charts (vtkChartXY in a
// vtkContextView, written through vtkWindowToImageFilter and vtkPNGWriter). Needs an X
// display (Xvfb is fine), like every VTK render window of this VTK build.
#pragma once

#include <string>
#include <vector>

namespace vostudy
{

struct PlotSeries
{
  std::string Label;
  std::vector<double> X, Y; ///< points; non-positive values cannot be drawn on a log axis and are dropped
  unsigned char Rgb[3] = { 0, 0, 0 };
  /// vtkPlotPoints marker style (0 none, 1 cross, 2 plus, 3 square, 4 circle, 5 diamond).
  int Marker = 4;
  float MarkerSize = 7;
  bool Line = false;   ///< connect the points in the given order
  bool Dashed = false; ///< dashed line
  float LineWidth = 2;
};

/// Writes a log-log scatter/line chart of the series to `path` (PNG); the legend sits to
/// the right of the plot area. Returns false (and prints why) on failure.
bool WriteLogLogChart(const std::string& path, const std::string& title, const std::string& xTitle,
  const std::string& yTitle, const std::vector<PlotSeries>& series, int width, int height);

} // namespace vostudy
