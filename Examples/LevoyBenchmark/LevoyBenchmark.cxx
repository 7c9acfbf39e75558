// volumeoptics-levoy-benchmark: throughput of vtkLevoyClassifier (Levoy's isovalue-contour
// opacity) against the same opacity computed with stock VTK filters, in the same run.
//
// Volumes: a synthetic N^3 float volume (default 256^3: three Gaussian blobs, spacing 1)
// and, if present, the CT head (Examples/Common's loader; scripts/fetch-data.sh fetches
// it), int16, with Levoy's skin and bone contours.
//
// Stock pipelines for alpha = alpha_v max(0, 1 - |f - f_v| / (r |grad f|)):
//   A. vtkImageGradient (3-D, HandleBoundaries) -> vtkImageMagnitude -> r |grad f| + tiny
//      (vtkImageShiftScale); |f - f_v| (vtkImageShiftScale, vtkImageMathematics ABS);
//      their quotient (vtkImageMathematics DIVIDE); alpha_v (1 - q) (vtkImageShiftScale);
//      max(0, .) (vtkImageThreshold). The tiny offset (1e-300) makes 0 / 0 at f = f_v,
//      |grad f| = 0 give alpha_v and d / 0 give 0, Levoy's two zero-gradient cases; without
//      it one of them is wrong whatever DivideByZeroToC says.
//   B. vtkImageGradient -> vtkImageMagnitude, then vtkArrayCalculator with the whole
//      formula, zero-gradient cases included, in one expression.
// Every pipeline runs threaded: the imaging filters on vtkMultiThreader (all cores by
// default), vtkLevoyClassifier and vtkArrayCalculator on vtkSMPTools (STDThread).
// The methods run round robin (--repeats timed rounds after a warm-up round), so that all
// see the same mix of machine load; median and minimum are reported. The opacities are
// compared voxel by voxel; vtkImageGradient's border handling (the border point
// replicated: half the one-sided difference) differs from the classifier's one-sided
// differences, so border voxels are compared separately.
#include "vtkLevoyClassifier.h"
#include "vtkLevoyShader.h"

#ifdef VOLUMEOPTICS_LEVOY_HAVE_CTHEAD
#include "CTHeadScene.h"
#endif

#include "vtkArrayCalculator.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkImageGradient.h"
#include "vtkImageMagnitude.h"
#include "vtkImageMathematics.h"
#include "vtkImageShiftScale.h"
#include "vtkImageThreshold.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkSMPTools.h"
#include "vtkSmartPointer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace
{
struct Contour
{
  double Value, Opacity, Thickness;
};

struct Options
{
  int Size = 256;
  int Repeats = 5;
  int Threads = 0;
  bool CTHead = true;
  std::string DataDir;
};

void Usage()
{
  std::cout << "usage: volumeoptics-levoy-benchmark [options]\n"
               "  --size N      synthetic volume of N^3 points (default 256)\n"
               "  --repeats N   timed executions per pipeline (default 5)\n"
               "  --threads N   threads for every pipeline (default 0: all cores)\n"
               "  --data DIR    directory holding ct-head/matrix.dat (default\n"
               "                $VOLUMEOPTICS_DATA_DIR or <repo>/data)\n"
               "  --no-ct       skip the CT head\n";
}

double NowMs()
{
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

std::string ReadFirst(const char* path, const char* key)
{
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
  {
    if (!key || line.rfind(key, 0) == 0)
    {
      const std::size_t colon = key ? line.find(':') : std::string::npos;
      std::string v = colon == std::string::npos ? line : line.substr(colon + 1);
      v.erase(0, v.find_first_not_of(" \t"));
      return v;
    }
  }
  return "unknown";
}

/// Runs `work` with the STDThread SMP backend (ParaView's VTK defaults to Sequential).
void WithThreads(int threads, const std::function<void()>& work)
{
#if VTK_MAJOR_VERSION > 9 || (VTK_MAJOR_VERSION == 9 && VTK_MINOR_VERSION >= 2)
  vtkSMPTools::Config config;
  if (std::string(vtkSMPTools::GetBackend()) == "Sequential" && !std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    config.Backend = "STDThread";
  }
  config.MaxNumberOfThreads = threads;
  vtkSMPTools::LocalScope(config, work);
#else
  (void)threads;
  work();
#endif
}

vtkSmartPointer<vtkImageData> Synthetic(int n)
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(n, n, n);
  img->SetSpacing(1, 1, 1);
  vtkNew<vtkFloatArray> f;
  f->SetName("f");
  f->SetNumberOfTuples(img->GetNumberOfPoints());
  float* v = f->GetPointer(0);
  const double c[3][3] = { { 0.35, 0.4, 0.5 }, { 0.65, 0.55, 0.45 }, { 0.5, 0.5, 0.7 } };
  const double w[3] = { 0.15, 0.12, 0.1 };
  vtkSMPTools::For(0, n, [&](vtkIdType k0, vtkIdType k1) {
    for (vtkIdType k = k0; k < k1; ++k)
    {
      for (int j = 0; j < n; ++j)
      {
        for (int i = 0; i < n; ++i)
        {
          const double x[3] = { double(i) / (n - 1), double(j) / (n - 1), double(k) / (n - 1) };
          double s = 0;
          for (int b = 0; b < 3; ++b)
          {
            const double d2 = (x[0] - c[b][0]) * (x[0] - c[b][0]) +
              (x[1] - c[b][1]) * (x[1] - c[b][1]) + (x[2] - c[b][2]) * (x[2] - c[b][2]);
            s += std::exp(-d2 / (2 * w[b] * w[b]));
          }
          v[i + static_cast<vtkIdType>(n) * (j + static_cast<vtkIdType>(n) * k)] =
            static_cast<float>(1000.0 * s);
        }
      }
    }
  });
  img->GetPointData()->SetScalars(f);
  return img;
}

/// Stock pipeline A for one contour; returns the output opacity array (double).
struct StockMath
{
  vtkNew<vtkImageGradient> Gradient;
  vtkNew<vtkImageMagnitude> Magnitude;
  vtkNew<vtkImageShiftScale> HalfWidth, Offset, OneMinus;
  vtkNew<vtkImageMathematics> Abs, Divide;
  vtkNew<vtkImageThreshold> Clamp;

  StockMath(vtkImageData* input, const Contour& c, int threads)
  {
    this->Gradient->SetInputData(input);
    this->Gradient->SetDimensionality(3);
    this->Gradient->HandleBoundariesOn();
    this->Magnitude->SetInputConnection(this->Gradient->GetOutputPort());
    // r |grad f| + tiny, in double: (m + tiny / r) r.
    this->HalfWidth->SetInputConnection(this->Magnitude->GetOutputPort());
    this->HalfWidth->SetShift(1e-300 / c.Thickness);
    this->HalfWidth->SetScale(c.Thickness);
    this->HalfWidth->SetOutputScalarTypeToDouble();
    // |f - f_v|
    this->Offset->SetInputData(input);
    this->Offset->SetShift(-c.Value);
    this->Offset->SetScale(1.0);
    this->Offset->SetOutputScalarTypeToDouble();
    this->Abs->SetInputConnection(0, this->Offset->GetOutputPort());
    this->Abs->SetOperationToAbsoluteValue();
    this->Divide->SetInputConnection(0, this->Abs->GetOutputPort());
    this->Divide->SetInputConnection(1, this->HalfWidth->GetOutputPort());
    this->Divide->SetOperationToDivide();
    // alpha_v (1 - q) = (q - 1) (-alpha_v)
    this->OneMinus->SetInputConnection(this->Divide->GetOutputPort());
    this->OneMinus->SetShift(-1.0);
    this->OneMinus->SetScale(-c.Opacity);
    this->OneMinus->SetOutputScalarTypeToDouble();
    // max(0, .): keep [0, VTK_DOUBLE_MAX], replace the rest by 0. ThresholdByLower(0) with
    // ReplaceIn would not do: its lower bound is VTK_DOUBLE_MIN = -1e299, and d / tiny
    // reaches -1e302 where the gradient is 0 (the CT head's air).
    this->Clamp->SetInputConnection(this->OneMinus->GetOutputPort());
    this->Clamp->ThresholdByUpper(0.0);
    this->Clamp->ReplaceInOff();
    this->Clamp->ReplaceOutOn();
    this->Clamp->SetOutValue(0.0);
    this->Clamp->SetOutputScalarTypeToDouble();
    if (threads > 0)
    {
      for (vtkThreadedImageAlgorithm* a : { static_cast<vtkThreadedImageAlgorithm*>(this->Gradient),
             static_cast<vtkThreadedImageAlgorithm*>(this->Magnitude),
             static_cast<vtkThreadedImageAlgorithm*>(this->HalfWidth),
             static_cast<vtkThreadedImageAlgorithm*>(this->Offset),
             static_cast<vtkThreadedImageAlgorithm*>(this->Abs),
             static_cast<vtkThreadedImageAlgorithm*>(this->Divide),
             static_cast<vtkThreadedImageAlgorithm*>(this->OneMinus),
             static_cast<vtkThreadedImageAlgorithm*>(this->Clamp) })
      {
        a->SetNumberOfThreads(threads);
      }
    }
  }
  void Run()
  {
    this->Gradient->Modified();
    this->Offset->Modified();
    this->Clamp->Update();
  }
  vtkDataArray* Result() { return this->Clamp->GetOutput()->GetPointData()->GetScalars(); }
};

/// Stock pipeline B: gradient magnitude, then the formula in vtkArrayCalculator.
struct StockCalculator
{
  vtkNew<vtkImageGradient> Gradient;
  vtkNew<vtkImageMagnitude> Magnitude;
  vtkNew<vtkImageData> Both;
  vtkNew<vtkArrayCalculator> Calculator;
  vtkSmartPointer<vtkDataArray> F; // the input scalars under the name "f" (shared memory)

  StockCalculator(vtkImageData* input, const Contour& c, int threads)
  {
    vtkDataArray* scalars = input->GetPointData()->GetScalars();
    this->F.TakeReference(scalars->NewInstance());
    this->F->ShallowCopy(scalars);
    this->F->SetName("f");
    this->Gradient->SetInputData(input);
    this->Gradient->SetDimensionality(3);
    this->Gradient->HandleBoundariesOn();
    this->Magnitude->SetInputConnection(this->Gradient->GetOutputPort());
    if (threads > 0)
    {
      this->Gradient->SetNumberOfThreads(threads);
      this->Magnitude->SetNumberOfThreads(threads);
    }
    this->Calculator->SetInputData(this->Both);
    this->Calculator->SetAttributeTypeToPointData();
    this->Calculator->AddScalarArrayName("f");
    this->Calculator->AddScalarArrayName("m");
    std::ostringstream e;
    e.precision(17);
    e << "if(m == 0, if(f == " << c.Value << ", " << c.Opacity << ", 0), " << c.Opacity
      << " * max(0, 1 - abs(f - " << c.Value << ") / (" << c.Thickness << " * m)))";
    this->Calculator->SetFunction(e.str().c_str());
    this->Calculator->SetResultArrayName("Opacity");
    this->Calculator->SetResultArrayType(VTK_DOUBLE);
  }
  void Run()
  {
    this->Gradient->Modified();
    this->Magnitude->Update();
    this->Both->ShallowCopy(this->Magnitude->GetOutput());
    vtkDataArray* m = this->Both->GetPointData()->GetScalars();
    m->SetName("m");
    this->Both->GetPointData()->AddArray(this->F);
    this->Both->Modified();
    this->Calculator->Update();
  }
  vtkDataArray* Result()
  {
    return vtkImageData::SafeDownCast(this->Calculator->GetOutput())->GetPointData()->GetArray("Opacity");
  }
};

struct Comparison
{
  double MaxInterior = 0;
  vtkIdType BorderDiffering = 0, Border = 0;
};

/// Our float opacity against a stock double one; "differing" on the border means by
/// more than float rounding (1e-6).
Comparison Compare(vtkImageData* img, vtkDataArray* ours, vtkDataArray* stock)
{
  Comparison c;
  int d[3];
  img->GetDimensions(d);
  vtkIdType p = 0;
  for (int k = 0; k < d[2]; ++k)
  {
    for (int j = 0; j < d[1]; ++j)
    {
      for (int i = 0; i < d[0]; ++i, ++p)
      {
        const double diff = std::fabs(ours->GetComponent(p, 0) - stock->GetComponent(p, 0));
        const bool border = i == 0 || j == 0 || k == 0 || i == d[0] - 1 || j == d[1] - 1 || k == d[2] - 1;
        if (border)
        {
          ++c.Border;
          c.BorderDiffering += diff > 1e-6;
        }
        else
        {
          c.MaxInterior = std::max(c.MaxInterior, diff);
        }
      }
    }
  }
  return c;
}

struct Row
{
  std::string Volume, Method;
  int Threads;
  double MedianMs, MinMs;
  double Voxels;
  std::string Note;
};

/// One pipeline to time: `Run` re-executes it (the work between Modified() and Update()).
struct Method
{
  std::string Label;
  int Threads;
  std::function<void()> Run;
  std::vector<double> Ms;
};

void Benchmark(const std::string& name, vtkImageData* img, const std::vector<Contour>& contours,
  const Options& o, std::vector<Row>& rows)
{
  const double voxels = static_cast<double>(img->GetNumberOfPoints());
  const int all = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = o.Threads > 0 ? o.Threads : all;
  std::cout << name << ": " << img->GetDimensions()[0] << " x " << img->GetDimensions()[1]
            << " x " << img->GetDimensions()[2] << " points, "
            << img->GetPointData()->GetScalars()->GetDataTypeAsString() << "\n"
            << std::flush;
  auto update = [](vtkAlgorithm* a, int t) {
    WithThreads(t, [&]() {
      a->Modified();
      a->Update();
    });
  };

  // vtkLevoyClassifier with one contour (the stock pipelines' formula), on all threads and
  // on one (separate instances, so that each keeps its output memory).
  const Contour& c0 = contours.front();
  vtkNew<vtkLevoyClassifier> classifier, serial;
  for (vtkLevoyClassifier* c : { classifier.Get(), serial.Get() })
  {
    c->SetInputData(img);
    c->AddIsoValue(c0.Value, c0.Opacity, c0.Thickness);
  }
  classifier->SetNumberOfThreads(threads);
  serial->SetNumberOfThreads(1);
  StockMath stockA(img, c0, o.Threads);
  StockCalculator stockB(img, c0, o.Threads);

  // Context: all contours with normals and gradient magnitude; the shader on the output
  // of another classifier instance (its output shares the classifier's arrays).
  vtkNew<vtkLevoyClassifier> full, forShader;
  for (vtkLevoyClassifier* c : { full.Get(), forShader.Get() })
  {
    c->SetInputData(img);
    for (const Contour& c1 : contours)
    {
      c->AddIsoValue(c1.Value, c1.Opacity, c1.Thickness);
    }
    c->ComputeNormalsOn();
    c->ComputeGradientMagnitudeOn();
    c->SetNumberOfThreads(threads);
  }
  vtkNew<vtkColorTransferFunction> ctf;
  double range[2];
  img->GetPointData()->GetScalars()->GetRange(range);
  ctf->AddRGBPoint(range[0], 0.2, 0.1, 0.05);
  ctf->AddRGBPoint(range[1], 1.0, 0.95, 0.9);
  vtkNew<vtkLevoyShader> shader;
  shader->SetInputConnection(forShader->GetOutputPort());
  shader->SetColorTransferFunction(ctf);
  shader->AddLightDirection(-1, 1, -1);
  shader->SetNumberOfThreads(threads);
  update(forShader, threads);

  std::ostringstream fullLabel;
  fullLabel << "vtkLevoyClassifier, " << contours.size()
            << " contours + normals + gradient magnitude";
  std::vector<Method> methods = {
    { "vtkLevoyClassifier, 1 contour", threads, [&]() { update(classifier, threads); }, {} },
    { "vtkLevoyClassifier, 1 contour", 1, [&]() { update(serial, 1); }, {} },
    { "stock A: gradient, magnitude, 6 arithmetic filters", threads,
      [&]() { WithThreads(threads, [&]() { stockA.Run(); }); }, {} },
    { "  of which vtkImageGradient + vtkImageMagnitude", threads,
      [&]() {
        WithThreads(threads, [&]() {
          stockA.Gradient->Modified();
          stockA.Magnitude->Update();
        });
      },
      {} },
    { "stock B: gradient, magnitude, vtkArrayCalculator", threads,
      [&]() { WithThreads(threads, [&]() { stockB.Run(); }); }, {} },
    { fullLabel.str(), threads, [&]() { update(full, threads); }, {} },
    { "vtkLevoyShader (1 light, RGBA out)", threads, [&]() { update(shader, threads); }, {} },
  };
  // Round robin, one warm-up round: every method sees the same mix of machine load.
  for (int round = 0; round <= o.Repeats; ++round)
  {
    for (Method& m : methods)
    {
      const double t0 = NowMs();
      m.Run();
      if (round > 0)
      {
        m.Ms.push_back(NowMs() - t0);
      }
    }
  }

  vtkDataArray* ours = classifier->GetOutput()->GetPointData()->GetArray("Opacity");
  auto note = [&](vtkDataArray* stock) {
    std::ostringstream s;
    if (!stock)
    {
      s << "no result";
      return s.str();
    }
    const Comparison cmp = Compare(img, ours, stock);
    s << "max abs diff (interior) " << cmp.MaxInterior << "; border voxels differing "
      << cmp.BorderDiffering << " / " << cmp.Border;
    return s.str();
  };
  for (std::size_t i = 0; i < methods.size(); ++i)
  {
    const Method& m = methods[i];
    const std::string n = i == 2 ? note(stockA.Result()) : (i == 4 ? note(stockB.Result()) : "");
    rows.push_back({ name, m.Label, m.Threads, Median(m.Ms), *std::min_element(m.Ms.begin(), m.Ms.end()),
      voxels, n });
  }
}
}

int main(int argc, char* argv[])
{
  Options o;
  for (int a = 1; a < argc; ++a)
  {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc)
      {
        std::cerr << "error: " << arg << " needs a value\n";
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--size")
    {
      o.Size = std::max(3, std::atoi(value().c_str()));
    }
    else if (arg == "--repeats")
    {
      o.Repeats = std::max(1, std::atoi(value().c_str()));
    }
    else if (arg == "--threads")
    {
      o.Threads = std::max(0, std::atoi(value().c_str()));
    }
    else if (arg == "--data")
    {
      o.DataDir = value();
    }
    else if (arg == "--no-ct")
    {
      o.CTHead = false;
    }
    else
    {
      Usage();
      return arg == "--help" || arg == "-h" ? 0 : 2;
    }
  }

  const std::string loadBefore = ReadFirst("/proc/loadavg", nullptr);
  std::vector<Row> rows;
  {
    auto img = Synthetic(o.Size);
    Benchmark("synthetic " + std::to_string(o.Size) + "^3 float", img, { { 400.0, 0.8, 2.0 }, { 800.0, 0.5, 1.0 } }, o, rows);
  }
#ifdef VOLUMEOPTICS_LEVOY_HAVE_CTHEAD
  if (o.CTHead)
  {
    auto ct = voex::ReadCTHead(o.DataDir.empty() ? voex::DefaultDataDirectory() : o.DataDir);
    if (ct)
    {
      // Levoy's skin (air/tissue boundary, HU -500) and bone (HU 500) contours, r in mm.
      Benchmark("CT head 256 x 256 x 108 int16", ct, { { -500.0, 0.3, 1.5 }, { 500.0, 0.9, 1.0 } }, o, rows);
    }
    else
    {
      std::cout << "(CT head not found: skipped)\n";
    }
  }
#else
  if (o.CTHead)
  {
    std::cout << "(built without Examples/Common's CT head loader: skipped)\n";
  }
#endif
  const std::string loadAfter = ReadFirst("/proc/loadavg", nullptr);

  std::cout << "\nMachine: " << ReadFirst("/proc/cpuinfo", "model name") << ", "
            << std::thread::hardware_concurrency() << " logical CPUs; VTK "
            << voex::VtkVersion() << "; load average before " << loadBefore
            << ", after " << loadAfter << "\n";
  std::cout << o.Repeats << " timed rounds after one warm-up round, methods interleaved; "
               "Mvoxel/s from the median.\n\n";
  std::cout << "| volume | method | threads | median ms | min ms | Mvoxel/s | notes |\n"
            << "|---|---|---:|---:|---:|---:|---|\n";
  for (const Row& r : rows)
  {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "%.1f | %.1f | %.1f", r.MedianMs, r.MinMs,
      r.Voxels / (r.MedianMs * 1e3));
    std::cout << "| " << r.Volume << " | " << r.Method << " | " << r.Threads << " | " << buf << " | "
              << r.Note << " |\n";
  }
  return 0;
}
