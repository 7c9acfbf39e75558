#include "StudyPlot.h"

#include "vtkAxis.h"
#include "vtkBrush.h"
#include "vtkChartLegend.h"
#include "vtkChartXY.h"
#include "vtkContextScene.h"
#include "vtkContextView.h"
#include "vtkDoubleArray.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPen.h"
#include "vtkPlotLine.h"
#include "vtkPlotPoints.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTable.h"
#include "vtkTextProperty.h"
#include "vtkWindowToImageFilter.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>

namespace vostudy
{
namespace
{
/// A log-axis range with some margin, widened to at least a factor `minRatio`.
void LogRange(double lo, double hi, double minRatio, double& outLo, double& outHi)
{
  if (!(lo > 0) || !(hi >= lo))
  {
    outLo = 1;
    outHi = 10;
    return;
  }
  double a = std::log10(lo), b = std::log10(hi);
  const double need = std::log10(minRatio);
  if (b - a < need)
  {
    const double mid = 0.5 * (a + b);
    a = mid - 0.5 * need;
    b = mid + 0.5 * need;
  }
  const double margin = 0.06 * (b - a);
  outLo = std::pow(10.0, a - margin);
  outHi = std::pow(10.0, b + margin);
}

void StyleAxis(vtkAxis* axis, const std::string& title, double lo, double hi)
{
  axis->SetTitle(title);
  axis->SetLogScale(true);
  axis->SetBehavior(vtkAxis::FIXED);
  axis->SetUnscaledRange(lo, hi);
  axis->GetTitleProperties()->SetFontSize(17);
  axis->GetTitleProperties()->BoldOff();
  axis->GetLabelProperties()->SetFontSize(14);
  axis->SetGridVisible(true);
  axis->GetGridPen()->SetColor(210, 210, 210, 255);
}
} // namespace

bool WriteLogLogChart(const std::string& path, const std::string& title, const std::string& xTitle,
  const std::string& yTitle, const std::vector<PlotSeries>& series, int width, int height)
{
  vtkNew<vtkContextView> view;
  view->GetRenderWindow()->SetOffScreenRendering(1);
  view->GetRenderWindow()->SetMultiSamples(0);
  view->GetRenderWindow()->SetSize(width, height);
  view->GetRenderer()->SetBackground(1, 1, 1);

  vtkNew<vtkChartXY> chart;
  view->GetScene()->AddItem(chart);
  chart->SetTitle(title);
  chart->GetTitleProperties()->SetFontSize(19);
  chart->SetShowLegend(true);
  vtkChartLegend* legend = chart->GetLegend();
  legend->SetInline(false);
  legend->SetHorizontalAlignment(vtkChartLegend::RIGHT);
  legend->SetVerticalAlignment(vtkChartLegend::TOP);
  legend->SetLabelSize(14);
  legend->GetBrush()->SetColor(255, 255, 255, 255);

  double xlo = std::numeric_limits<double>::infinity(), xhi = 0;
  double ylo = std::numeric_limits<double>::infinity(), yhi = 0;
  for (const PlotSeries& s : series)
  {
    for (std::size_t i = 0; i < s.X.size() && i < s.Y.size(); ++i)
    {
      if (s.X[i] > 0 && s.Y[i] > 0 && std::isfinite(s.X[i]) && std::isfinite(s.Y[i]))
      {
        xlo = std::min(xlo, s.X[i]);
        xhi = std::max(xhi, s.X[i]);
        ylo = std::min(ylo, s.Y[i]);
        yhi = std::max(yhi, s.Y[i]);
      }
    }
  }
  double x0, x1, y0, y1;
  LogRange(xlo, xhi, 10.0, x0, x1);
  LogRange(ylo, yhi, 10.0, y0, y1);

  for (const PlotSeries& s : series)
  {
    vtkNew<vtkTable> table;
    vtkNew<vtkDoubleArray> xs;
    xs->SetName("x");
    vtkNew<vtkDoubleArray> ys;
    ys->SetName(s.Label.c_str());
    for (std::size_t i = 0; i < s.X.size() && i < s.Y.size(); ++i)
    {
      if (s.X[i] > 0 && s.Y[i] > 0 && std::isfinite(s.X[i]) && std::isfinite(s.Y[i]))
      {
        // Points on the edge of the range (a floor line spanning the plot) are clamped in.
        xs->InsertNextValue(std::min(std::max(s.X[i], x0), x1));
        ys->InsertNextValue(s.Y[i]);
      }
    }
    if (xs->GetNumberOfTuples() == 0)
    {
      continue;
    }
    table->AddColumn(xs);
    table->AddColumn(ys);
    vtkPlot* plot = chart->AddPlot(s.Line ? vtkChart::LINE : vtkChart::POINTS);
    plot->SetInputData(table, 0, 1);
    plot->SetLabel(s.Label);
    plot->SetColor(s.Rgb[0], s.Rgb[1], s.Rgb[2], 255);
    if (auto* points = vtkPlotPoints::SafeDownCast(plot))
    {
      points->SetMarkerStyle(s.Marker);
      points->SetMarkerSize(s.MarkerSize);
    }
    if (s.Line)
    {
      plot->SetWidth(s.LineWidth);
      if (s.Dashed)
      {
        plot->GetPen()->SetLineType(vtkPen::DASH_LINE);
      }
    }
  }
  StyleAxis(chart->GetAxis(vtkAxis::BOTTOM), xTitle, x0, x1);
  StyleAxis(chart->GetAxis(vtkAxis::LEFT), yTitle, y0, y1);

  view->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(view->GetRenderWindow());
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputConnection(grab->GetOutputPort());
  writer->SetFileName(path.c_str());
  writer->Write();
  if (writer->GetErrorCode() != 0)
  {
    std::cerr << "error: could not write " << path << "\n";
    return false;
  }
  return true;
}

} // namespace vostudy
