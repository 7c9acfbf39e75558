#include "vtkOpticalModelRenderCore.h"
#include "vtkOpticalModelEffectPlan.h"
#include "vtkOpticalModelSceneOptions.h"
#include "vtkVolumeOpticsInternals.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPiecewiseFunction.h"
#include "vtkSMPTools.h"
#include "vtkVersionMacros.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>
#include <utility>

namespace
{
// Beyond this many steps per ray a render would take hours: the sample distance is
// raised to keep the count bounded (absurd inputs must not hang).
constexpr double MaxStepsPerRay = 1 << 20;

vo::Mat4 ToMat4(const vtkMatrix4x4* m)
{
  vo::Mat4 r;
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      r(i, j) = m->GetElement(i, j);
    }
  }
  return r;
}


std::string Describe(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}

// Cache keys: what a cached object was built from, as a list of words (pointers, times,
// sizes, the bits of doubles), compared as a whole.
std::uint64_t Word(const void* p)
{
  return static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(p));
}
std::uint64_t Word(double v)
{
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return bits;
}
/// The storage an array is read from (an array in VTK's standard layout; other layouts
/// would build a copy just to answer, so they are keyed on identity and MTime alone).
std::uint64_t StorageWord(vtkDataArray* a)
{
  return a->HasStandardMemoryLayout() ? Word(a->GetVoidPointer(0)) : 0;
}
/// The modification time of an object (0 for none), as a key word.
std::uint64_t MTimeWord(vtkObject* o)
{
  return o ? static_cast<std::uint64_t>(o->GetMTime()) : 0;
}

// ---- the transfer functions' own domain ---------------------------------------------
//
// Tables cover the scalar interval spanned by the TF nodes (not the data), so that data
// outliers change nothing and every piece of a distributed volume gets the same table.
// Resolution rule: at least EntriesPerNodeInterval entries per smallest interval between
// two nodes of one function, at least the requested table size, at most MaxTableEntries.
// A node of a piecewise-linear TF that falls between two entries is cut off (the table
// is exact at entries only), so a thin tent loses up to (entry spacing) / (its half width)
// of its peak: below 0.4% with 256 entries per smallest node interval. The CT and MRI TFs
// (smallest interval 150 of 4024, 15 of 255) get 6868 and 4353 entries; TFs with denser
// nodes reach the 65536 cap.
constexpr double EntriesPerNodeInterval = 256;
constexpr int MaxTableEntries = 1 << 16;

struct NodeRange
{
  double Lo = std::numeric_limits<double>::infinity();
  double Hi = -std::numeric_limits<double>::infinity();
  double SmallestSpacing = std::numeric_limits<double>::infinity();
  /// Some function is not clamped (0 beyond its end nodes) or has out-of-range colours:
  /// its value outside the nodes is not its end nodes' value.
  bool ZeroOutside = false;

  void Add(int count, const std::function<double(int)>& x, bool clamped)
  {
    for (int i = 0; i < count; ++i)
    {
      const double xi = x(i);
      if (!std::isfinite(xi))
      {
        continue;
      }
      this->Lo = std::min(this->Lo, xi);
      this->Hi = std::max(this->Hi, xi);
      if (i > 0 && xi > x(i - 1))
      {
        this->SmallestSpacing = std::min(this->SmallestSpacing, xi - x(i - 1));
      }
    }
    this->ZeroOutside = this->ZeroOutside || (count > 0 && !clamped);
  }
  void Add(vtkPiecewiseFunction* f)
  {
    if (f)
    {
      this->Add(f->GetSize(),
        [f](int i) {
          double node[4];
          f->GetNodeValue(i, node);
          return node[0];
        },
        f->GetClamping() != 0);
    }
  }
  void Add(vtkColorTransferFunction* f)
  {
    if (f)
    {
      // Colours given for out-of-range scalars differ from the end nodes: keep a guard.
      const bool ends = f->GetUseBelowRangeColor() || f->GetUseAboveRangeColor();
      this->Add(f->GetSize(),
        [f](int i) {
          double node[6];
          f->GetNodeValue(i, node);
          return node[0];
        },
        f->GetClamping() != 0 && !ends);
    }
  }
};

/// The scalar interval [Lo, Hi] and entry count of a table of functions with these nodes.
struct TableDomain
{
  double Lo = 0, Hi = 1;
  int Size = 2;
};

TableDomain DomainOf(const NodeRange& nodes, int requestedSize)
{
  TableDomain d;
  if (!(nodes.Lo <= nodes.Hi))
  {
    return d; // no node anywhere: VTK's functions are 0 everywhere, any domain will do
  }
  double lo = nodes.Lo, hi = nodes.Hi;
  // The kernel looks scalars up in float as (s - lo) * (n - 1) / (hi - lo): the interval
  // must be resolvable in float around its ends (2^-20 relative) and keep the scale far
  // from overflow (1e-30 per entry). A narrower TF (a single node, or nodes at 0 and
  // 1e-36) is tabulated over that minimal interval centred on its nodes.
  const double minSpan =
    std::max(std::max(std::fabs(lo), std::fabs(hi)) * 0x1p-20, 1e-30 * MaxTableEntries);
  if (!(hi - lo >= minSpan))
  {
    const double centre = 0.5 * lo + 0.5 * hi;
    lo = centre - 0.5 * minSpan;
    hi = centre + 0.5 * minSpan;
  }
  const double span = hi - lo;
  const double wanted = EntriesPerNodeInterval * span / std::min(nodes.SmallestSpacing, span) + 1;
  const int n = static_cast<int>(std::clamp(std::ceil(wanted),
    static_cast<double>(std::clamp(requestedSize, 2, MaxTableEntries)),
    static_cast<double>(MaxTableEntries)));
  d.Lo = lo;
  d.Hi = hi;
  d.Size = n;
  if (nodes.ZeroOutside)
  {
    // One guard entry beyond each end, on the same lattice, holding the functions' value
    // outside their nodes (0 for an unclamped function): the kernel clamps lookups to the
    // end entries, so every scalar beyond the guards gets exactly VTK's outside value,
    // and only scalars within one entry of an end node see the ramp to it.
    const double delta = span / (n - 1);
    d.Lo = lo - delta;
    d.Hi = hi + delta;
    d.Size = n + 2;
  }
  return d;
}

/// Coordinates in [0, n - 1] of a table over `d`, clamped as the kernel clamps; NaN for a
/// non-finite scalar (empty space).
double TableCoordinate(const TableDomain& d, double s)
{
  if (!std::isfinite(s))
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double x = (s - d.Lo) / (d.Hi - d.Lo) * (d.Size - 1);
  return std::clamp(x, 0.0, d.Size - 1.0);
}
}

vtkOpticalModelRenderCore::vtkOpticalModelRenderCore(vtkObject* owner)
  : Owner(owner)
{
}

void vtkOpticalModelRenderCore::Report(Severity severity, const std::string& message) const
{
  if (severity == Severity::Error)
  {
    vtkErrorWithObjectMacro(this->Owner, << message);
  }
  else
  {
    vtkWarningWithObjectMacro(this->Owner, << message);
  }
}

void vtkOpticalModelRenderCore::ReportOnce(
  const std::string& topic, Severity severity, const std::string& message)
{
  if (this->Reported.IsNew(topic, message))
  {
    this->Report(severity, message);
  }
}

bool vtkOpticalModelRenderCore::Prepare(vtkImageData* image, vtkDataArray* scalars,
  bool cellScalars, vtkMatrix4x4* placement, vtkVolumeProperty* property,
  const vtkOpticalModelParameters& params)
{
  if (!image || image->GetNumberOfPoints() <= 0)
  {
    this->Report(Severity::Error, "The input is empty: there is no volume to render.");
    return false;
  }
  if (!scalars)
  {
    this->Report(Severity::Error,
      "The input has no point scalars to render (nor cell scalars): nothing is rendered.");
    return false;
  }
  if (!property)
  {
    this->Report(Severity::Error, "No volume property is set: nothing is rendered.");
    return false;
  }
  if (!this->PrepareScalars(image, scalars, cellScalars, property, params))
  {
    return false;
  }
  vtkDataArray* rendered = this->Derived ? this->Derived.Get() : scalars;
  if (!this->PrepareGeometry(image, rendered, placement))
  {
    return false;
  }
  // AUTO (6) renders what its FullModel shows: that model decides what is honoured.
  this->WarnIgnoredSettings(property, params.OpticalModel == 6 ? params.FullModel : params.OpticalModel);
  this->PrepareUnitDistance(property);
  const bool ready = this->UseClassified
    ? this->PrepareClassifiedVolume(rendered, property, params.TransferFunctionTableSize)
    : this->PrepareScalarVolume(rendered) &&
      this->PrepareTransferFunction(property, params.TransferFunctionTableSize);
  return ready && this->PrepareSettings(property, params);
}

bool vtkOpticalModelRenderCore::PrepareScalars(vtkImageData* image, vtkDataArray* scalars,
  bool cellScalars, vtkVolumeProperty* property, const vtkOpticalModelParameters& params)
{
  const int components = scalars->GetNumberOfComponents();
  this->UseClassified = components == 4 && !property->GetIndependentComponents();
  const bool vector = components != 1 && !this->UseClassified;
  constexpr int Magnitude = 0, Component = 1; // vtkOpticalModelVolumeMapper::VectorModes
  if (vector && params.VectorMode != Magnitude && params.VectorMode != Component)
  {
    this->Report(Severity::Error,
      "Scalars with " + std::to_string(components) +
        " components have no meaning with VectorMode DISABLED: give one component "
        "(classified by the transfer functions), set VectorMode to MAGNITUDE or COMPONENT, or "
        "give four with IndependentComponents off (pre-classified RGB + opacity, VTK's "
        "dependent-components convention). Nothing is rendered.");
    return false;
  }
  if (vector && params.VectorMode == Component &&
    (params.VectorComponent < 0 || params.VectorComponent >= components))
  {
    this->Report(Severity::Error,
      "VectorComponent " + std::to_string(params.VectorComponent) + " is not a component of " +
        "the " + std::to_string(components) + "-component scalars. Nothing is rendered.");
    return false;
  }
  if (!vector && !cellScalars)
  {
    this->Derived = nullptr;
    return true;
  }

  // Cell data: point values as vtkCellDataToPointData gives them, the mean of the (up to
  // 8) cells around each point. Vectors: their magnitude or one component, per tuple.
  int dims[3];
  image->GetDimensions(dims);
  int cells[3];
  for (int a = 0; a < 3; ++a)
  {
    cells[a] = std::max(dims[a] - 1, 1);
  }
  if (cellScalars &&
    scalars->GetNumberOfTuples() != static_cast<vtkIdType>(cells[0]) * cells[1] * cells[2])
  {
    this->Report(Severity::Error,
      "The cell scalar array has " + std::to_string(scalars->GetNumberOfTuples()) +
        " tuples but the image has " + std::to_string(image->GetNumberOfCells()) +
        " cells. Nothing is rendered.");
    return false;
  }
  const int outComponents = vector ? 1 : components;
  const std::vector<std::uint64_t> key = { Word(static_cast<const void*>(scalars)),
    scalars->GetMTime(), StorageWord(scalars),
    static_cast<std::uint64_t>(cellScalars),
    static_cast<std::uint64_t>(vector ? params.VectorMode : -1),
    static_cast<std::uint64_t>(vector ? params.VectorComponent : -1),
    static_cast<std::uint64_t>(dims[0]), static_cast<std::uint64_t>(dims[1]),
    static_cast<std::uint64_t>(dims[2]) };
  if (this->Derived && key == this->DerivedKey)
  {
    return true;
  }
  auto valueOf = [&](vtkIdType tuple, int c) {
    if (!vector)
    {
      return scalars->GetComponent(tuple, c);
    }
    if (params.VectorMode == Component)
    {
      return scalars->GetComponent(tuple, params.VectorComponent);
    }
    double sum = 0;
    for (int k = 0; k < components; ++k)
    {
      const double v = scalars->GetComponent(tuple, k);
      sum += v * v;
    }
    return std::sqrt(sum);
  };
  vtkNew<vtkFloatArray> derived;
  derived->SetNumberOfComponents(outComponents);
  const vtkIdType points = image->GetNumberOfPoints();
  derived->SetNumberOfTuples(points);
  float* out = derived->GetPointer(0);
  vtkSMPTools::For(0, points, 4096, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType p = begin; p < end; ++p)
    {
      if (!cellScalars)
      {
        for (int c = 0; c < outComponents; ++c)
        {
          out[outComponents * p + c] = static_cast<float>(valueOf(p, c));
        }
        continue;
      }
      const vtkIdType slice = static_cast<vtkIdType>(dims[0]) * dims[1];
      const int ijk[3] = { static_cast<int>(p % dims[0]), static_cast<int>((p / dims[0]) % dims[1]),
        static_cast<int>(p / slice) };
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a)
      {
        lo[a] = std::max(ijk[a] - 1, 0);
        hi[a] = std::min(ijk[a], cells[a] - 1);
      }
      for (int c = 0; c < outComponents; ++c)
      {
        double sum = 0;
        int count = 0;
        for (int k = lo[2]; k <= hi[2]; ++k)
        {
          for (int j = lo[1]; j <= hi[1]; ++j)
          {
            for (int i = lo[0]; i <= hi[0]; ++i, ++count)
            {
              const vtkIdType cell =
                i + static_cast<vtkIdType>(cells[0]) * (j + static_cast<vtkIdType>(cells[1]) * k);
              sum += valueOf(cell, c);
            }
          }
        }
        out[outComponents * p + c] = static_cast<float>(sum / count);
      }
    }
  });
  this->Derived = derived;
  this->DerivedKey = key;
  return true;
}

bool vtkOpticalModelRenderCore::PrepareGeometry(
  vtkImageData* image, vtkDataArray* scalars, vtkMatrix4x4* placement)
{
  int dims[3];
  image->GetDimensions(dims);
  const vtkIdType numPoints = image->GetNumberOfPoints();
  if (scalars->GetNumberOfTuples() != numPoints)
  {
    this->Report(Severity::Error,
      "The scalar array has " + std::to_string(scalars->GetNumberOfTuples()) +
        " tuples but the image has " + std::to_string(numPoints) + " points: nothing is rendered.");
    return false;
  }
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 2)
    {
      this->Report(Severity::Warning,
        "The volume is one point thick along axis " + std::to_string(a) +
          ": point scalars enclose no cell, so nothing is rendered. Resample it to at least "
          "two points along every axis to see it as a slab.");
      return false;
    }
  }

  // World <- index: the volume's placement, the image's direction, spacing and origin,
  // and the offset of the extent's first point.
  const vo::Mat4 i2w = placement
    ? ToMat4(placement) * vtkVolumeOpticsInternals::IndexToWorld(image)
    : vtkVolumeOpticsInternals::IndexToWorld(image);
  vo::Mat4& w2i = this->WorldToIndex;
  if (!vo::IsAffine(i2w) || !vo::Invert(i2w, w2i))
  {
    this->Report(Severity::Error,
      "The volume's placement (spacing, direction and volume matrix) is singular, "
      "non-affine or not finite: nothing is rendered.");
    return false;
  }

  // Bounds and the smallest step between points, in world units.
  double lo[3] = { 1e300, 1e300, 1e300 }, hi[3] = { -1e300, -1e300, -1e300 };
  for (int corner = 0; corner < 8; ++corner)
  {
    const vo::Vec3 p = vo::TransformPoint(i2w,
      { (corner & 1) ? dims[0] - 1.0 : 0.0, (corner & 2) ? dims[1] - 1.0 : 0.0,
        (corner & 4) ? dims[2] - 1.0 : 0.0 });
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  double smallest = 1e300;
  for (int a = 0; a < 3; ++a)
  {
    this->WorldBounds[2 * a] = lo[a];
    this->WorldBounds[2 * a + 1] = hi[a];
    smallest = std::min(smallest, vo::Length({ i2w(0, a), i2w(1, a), i2w(2, a) }));
  }
  this->SmallestWorldSpacing = smallest;
  this->WorldDiagonal = vo::Length({ hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] });

  std::copy(dims, dims + 3, this->Dims);
  return true;
}

bool vtkOpticalModelRenderCore::ConvertScalars(
  vtkDataArray* scalars, std::vector<float>& values, double scale)
{
  const vtkIdType n = scalars->GetNumberOfTuples() * scalars->GetNumberOfComponents();
  values.resize(static_cast<std::size_t>(n));
  switch (scalars->GetDataType())
  {
    vtkTemplateMacro(vtkVolumeOpticsInternals::ConvertToFloat(
      static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)), n, scale, values.data()));
    default:
      this->Report(Severity::Error,
        std::string("Scalars of type ") + scalars->GetDataTypeAsString() +
          " are not supported: nothing is rendered.");
      return false;
  }
  return true;
}

void vtkOpticalModelRenderCore::ReportNonFinite(std::int64_t count)
{
  if (count > 0)
  {
    this->Report(Severity::Warning,
      std::to_string(count) +
        " voxels are NaN or infinite; the cells that touch them are rendered as empty space.");
  }
}

bool vtkOpticalModelRenderCore::ScalarsReadInPlace(vtkDataArray* scalars) const
{
  return scalars->GetDataType() == VTK_FLOAT && scalars->GetNumberOfComponents() == 1 &&
    scalars->HasStandardMemoryLayout();
}

bool vtkOpticalModelRenderCore::ReadsInputInPlace() const
{
  return this->UseClassified ? this->Classified.ReadsInPlace() : this->Volume.ReadsInPlace();
}

bool vtkOpticalModelRenderCore::PrepareScalarVolume(vtkDataArray* scalars)
{
  // A float array is read in place, so its storage (pointer) is part of the key.
  const std::vector<std::uint64_t> key = { Word(static_cast<const void*>(scalars)),
    scalars->GetMTime(), StorageWord(scalars),
    static_cast<std::uint64_t>(scalars->GetDataType()), static_cast<std::uint64_t>(this->Dims[0]),
    static_cast<std::uint64_t>(this->Dims[1]), static_cast<std::uint64_t>(this->Dims[2]) };
  if (key == this->VolumeKey && !this->Volume.Empty())
  {
    this->Volume.SetWorldToIndex(this->WorldToIndex); // a moved volume: nothing rebuilt
    return true;
  }
  if (this->ScalarsReadInPlace(scalars))
  {
    this->Volume = vo::ScalarVolume(this->Dims[0], this->Dims[1], this->Dims[2],
      static_cast<const float*>(scalars->GetVoidPointer(0)), this->WorldToIndex);
  }
  else
  {
    std::vector<float> values;
    if (!this->ConvertScalars(scalars, values, 1.0))
    {
      return false;
    }
    this->Volume = vo::ScalarVolume(this->Dims[0], this->Dims[1], this->Dims[2],
      std::move(values), this->WorldToIndex);
  }
  ++this->VolumeBuilds;
  this->VolumeKey = key;
  this->ReportNonFinite(this->Volume.NonFiniteCount());
  return true;
}

bool vtkOpticalModelRenderCore::PrepareClassifiedVolume(
  vtkDataArray* scalars, vtkVolumeProperty* property, int tableSize)
{
  vtkPiecewiseFunction* opacityFunction = property->GetScalarOpacity(0);
  const std::vector<std::uint64_t> key = { Word(static_cast<const void*>(scalars)),
    scalars->GetMTime(), StorageWord(scalars),
    static_cast<std::uint64_t>(scalars->GetDataType()),
    Word(static_cast<const void*>(opacityFunction)),
    MTimeWord(opacityFunction), static_cast<std::uint64_t>(tableSize),
    static_cast<std::uint64_t>(this->Dims[0]), static_cast<std::uint64_t>(this->Dims[1]),
    static_cast<std::uint64_t>(this->Dims[2]) };
  if (key == this->ClassifiedKey && !this->Classified.Empty())
  {
    this->Classified.SetWorldToIndex(this->WorldToIndex);
    return true;
  }
  // VTK's dependent-components convention: components 0-2 are the colour (unsigned char
  // scaled to [0, 1]), component 3 goes through the scalar opacity function, tabulated
  // over its own nodes as the scalar path's table is (data outliers change nothing).
  std::vector<float> values;
  const double scale = scalars->GetDataType() == VTK_UNSIGNED_CHAR ? 1.0 / 255.0 : 1.0;
  if (!this->ConvertScalars(scalars, values, 1.0))
  {
    return false;
  }
  NodeRange nodes;
  nodes.Add(opacityFunction);
  const TableDomain domain = DomainOf(nodes, tableSize);
  const int n = domain.Size;
  std::vector<double> opacity(n);
  opacityFunction->GetTable(domain.Lo, domain.Hi, n, opacity.data());
  for (std::size_t p = 0; p < values.size(); p += 4)
  {
    const double x = TableCoordinate(domain, values[p + 3]);
    if (!std::isfinite(x))
    {
      values[p + 3] = std::numeric_limits<float>::quiet_NaN(); // the kernel reads NaN as empty
      continue;
    }
    const int i = std::min(static_cast<int>(x), n - 2);
    const double w = std::clamp(x - i, 0.0, 1.0);
    const double alpha = std::clamp(opacity[i] + w * (opacity[i + 1] - opacity[i]), 0.0, 1.0);
    for (int c = 0; c < 3; ++c)
    {
      // Opacity-weighted, so that interpolation weights colours by opacity (Levoy).
      values[p + c] = static_cast<float>(alpha * std::max(values[p + c] * scale, 0.0));
    }
    values[p + 3] = static_cast<float>(alpha);
  }
  this->Classified = vo::ClassifiedVolume(this->Dims[0], this->Dims[1], this->Dims[2],
    std::move(values), this->WorldToIndex);
  this->ClassifiedMaxColour = vo::MaxUnweightedColour(this->Classified);
  ++this->VolumeBuilds;
  this->ClassifiedKey = key;
  this->ReportNonFinite(this->Classified.NonFiniteCount());
  return true;
}

bool vtkOpticalModelRenderCore::PrepareTransferFunction(vtkVolumeProperty* property, int tableSize)
{
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  const bool rgb3 = property->GetColorChannels(0) == 3;
  vtkColorTransferFunction* colour = rgb3 ? property->GetRGBTransferFunction(0) : nullptr;
  vtkPiecewiseFunction* grey = rgb3 ? nullptr : property->GetGrayTransferFunction(0);
  const std::vector<std::uint64_t> key = { Word(static_cast<const void*>(opacity)),
    MTimeWord(opacity),
    Word(static_cast<const void*>(colour)), MTimeWord(colour), Word(static_cast<const void*>(grey)),
    MTimeWord(grey), Word(this->UnitDistance), static_cast<std::uint64_t>(tableSize) };
  if (key == this->TableKey && this->Table.Size() > 0)
  {
    return true;
  }
  NodeRange nodes;
  nodes.Add(opacity);
  nodes.Add(colour);
  nodes.Add(grey);
  const TableDomain domain = DomainOf(nodes, tableSize);
  const double lo = domain.Lo, hi = domain.Hi;
  const int n = domain.Size;
  std::vector<double> alpha(n), rgb(3 * n);
  opacity->GetTable(lo, hi, n, alpha.data());
  if (colour)
  {
    colour->GetTable(lo, hi, n, rgb.data());
  }
  else
  {
    std::vector<double> g(n);
    grey->GetTable(lo, hi, n, g.data());
    for (int i = 0; i < n; ++i)
    {
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g[i];
    }
  }
  this->Table = vo::TransferFunctionTable(lo, hi, alpha, rgb, this->UnitDistance);
  this->TableKey = key;
  return true;
}
void vtkOpticalModelRenderCore::PrepareUnitDistance(vtkVolumeProperty* property)
{
  const double unit = property->GetScalarOpacityUnitDistance(0);
  this->UnitDistance = unit;
  if (!(unit > 0) || !std::isfinite(unit))
  {
    this->ReportOnce("ScalarOpacityUnitDistance", Severity::Error,
      "ScalarOpacityUnitDistance " + Describe(unit) + " is not finite and positive; using 1.");
    this->UnitDistance = 1.0;
  }
  else
  {
    this->ClearReport("ScalarOpacityUnitDistance");
  }
}

void vtkOpticalModelRenderCore::WarnIgnoredSettings(vtkVolumeProperty* property, int model)
{
  // Each warning names the setting and what is rendered instead, once per change.
  auto warnIf = [this](bool condition, const std::string& topic, const std::string& message) {
    if (condition)
    {
      this->ReportOnce(topic, Severity::Warning, message);
    }
    else
    {
      this->ClearReport(topic);
    }
  };
  // Single scattering (3, 4) shades: Phong with gradient normals.
  warnIf(property->GetShade(0) != 0 && model != 3 && model != 4, "Shade",
    "Shade is on, but Phong shading is implemented only in the single-scattering models "
    "(SINGLE_SCATTERING, SINGLE_SCATTERING_SHADOWS): the volume is rendered unshaded.");
  warnIf(vtkVolumeOpticsInternals::UsesGradientOpacity(property), "GradientOpacity",
    "A gradient opacity function is set, but gradient opacity is not implemented: the "
    "volume is rendered with the scalar opacity alone (as if DisableGradientOpacity were on).");
  warnIf(property->GetTransferFunctionMode() != vtkVolumeProperty::TF_1D, "TransferFunctionMode",
    "TransferFunctionMode is 2D, but 2-D transfer functions are not implemented: the volume "
    "is rendered with the 1-D colour and scalar opacity functions.");
  warnIf(vtkVolumeOpticsInternals::NumberOfLabels(property) > 0, "LabelMaps",
    "Label-map transfer functions are set (SetLabelColor / SetLabelScalarOpacity), but label "
    "maps are not implemented: the volume is rendered with the component-0 functions, as if "
    "there were no label map.");
  warnIf(vtkVolumeOpticsInternals::IsCubicInterpolation(property), "InterpolationType",
    "InterpolationType is cubic, which is not implemented: the volume is rendered with "
    "trilinear interpolation.");
}

bool vtkOpticalModelRenderCore::PrepareSettings(
  vtkVolumeProperty* property, const vtkOpticalModelParameters& params)
{
  vo::RenderSettings& s = this->Settings;
  // AUTO (6) plans each render from FullModel: the image it must reproduce.
  constexpr int Auto = 6;
  this->PlanRequested = params.OpticalModel == Auto;
  s.Model = static_cast<vo::OpticalModel>(
    std::clamp(this->PlanRequested ? params.FullModel : params.OpticalModel, 0, 5));
  this->TargetError = params.TargetError;
  if (this->PlanRequested && !(params.TargetError > 0 && std::isfinite(params.TargetError)))
  {
    this->TargetError = 1.0e-3;
    this->ReportOnce("TargetError", Severity::Error,
      "TargetError " + Describe(params.TargetError) + " is not finite and positive; using 1e-3.");
  }
  else
  {
    this->ClearReport("TargetError");
  }
  s.Scattering.SamplesPerPixel = std::max(params.SamplesPerPixel, 1);
  s.Scattering.Seed = static_cast<std::uint32_t>(params.Seed);
  s.Scattering.Shadows =
    params.ShadowMethod == 1 ? vo::ShadowMethod::LightVolume : vo::ShadowMethod::ShadowRays;
#if VTK_VERSION_NUMBER >= VTK_VERSION_CHECK(9, 2, 0)
  this->PhaseAnisotropy = property->GetScatteringAnisotropy();
#else
  this->PhaseAnisotropy = 0.0; // no ScatteringAnisotropy before VTK 9.2: isotropic
#endif
  vo::PhongShading& phong = s.Scattering.Shading;
  phong.Enabled = property->GetShade(0) != 0 &&
    (s.Model == vo::OpticalModel::SingleScattering || s.Model == vo::OpticalModel::SingleScatteringShadows);
  phong.Ambient = property->GetAmbient(0);
  phong.Diffuse = property->GetDiffuse(0);
  phong.Specular = property->GetSpecular(0);
  phong.SpecularPower = property->GetSpecularPower(0);
  const bool scatters = vo::IsScattering(s.Model);
  if (scatters && params.CompositingOrder == 1)
  {
    this->ReportOnce("ScatteringOrder", Severity::Warning,
      "CompositingOrder is BackToFront, but the scattering models integrate front to back "
      "only: rendering front to back.");
  }
  else
  {
    this->ClearReport("ScatteringOrder");
  }
  s.Order = params.CompositingOrder == 1 ? vo::CompositingOrder::BackToFront
                                         : vo::CompositingOrder::FrontToBack;
  s.Interp = property->GetInterpolationType() == VTK_NEAREST_INTERPOLATION
    ? vo::Interpolation::Nearest
    : vo::Interpolation::Trilinear;
  s.Walk = static_cast<vo::Traversal>(std::clamp(params.Traversal, 0, 2));
  s.Rule = static_cast<vo::Quadrature>(std::clamp(params.Quadrature, 0, 4));
  s.Jitter = params.Jitter;
  s.JitterSeed = static_cast<std::uint32_t>(params.JitterSeed);
  s.Simd = params.UseSimd;
  s.RegularStepTable = params.RegularStepTable;

  // SampleDistance <= 0 asks for the automatic distance (the default); only a value the
  // API cannot mean (NaN, infinity) is an error, reported once per value.
  double step = params.SampleDistance;
  std::string stepName = "SampleDistance " + Describe(step);
  if (!std::isfinite(step))
  {
    step = this->AutomaticSampleDistance();
    stepName = "The automatic sample distance " + Describe(step);
    this->ReportOnce("SampleDistance", Severity::Error,
      "SampleDistance " + Describe(params.SampleDistance) +
        " is not finite; using the automatic sample distance, half the smallest voxel "
        "spacing, " + Describe(step) + ".");
  }
  else
  {
    this->ClearReport("SampleDistance");
    if (step <= 0)
    {
      step = this->AutomaticSampleDistance();
      stepName = "The automatic sample distance " + Describe(step);
    }
  }
  if (params.SampleDistanceScale > 1 && std::isfinite(params.SampleDistanceScale))
  {
    step *= params.SampleDistanceScale;
    stepName = "The interactive sample distance " + Describe(step);
  }
  if (this->WorldDiagonal / step > MaxStepsPerRay)
  {
    step = this->WorldDiagonal / MaxStepsPerRay;
    this->ReportOnce("SampleDistanceSteps", Severity::Warning,
      stepName + " would take more than 2^20 steps across the volume; using " + Describe(step) +
        ".");
  }
  else
  {
    this->ClearReport("SampleDistanceSteps");
  }
  s.SampleDistance = step;

  s.EarlyTerminationError = params.EarlyTerminationError;
  if (!(s.EarlyTerminationError >= 0))
  {
    this->ReportOnce("EarlyTerminationError", Severity::Error,
      "EarlyTerminationError " + Describe(params.EarlyTerminationError) +
        " is not >= 0; using 1e-3.");
    s.EarlyTerminationError = 1.0e-3;
  }
  else
  {
    this->ClearReport("EarlyTerminationError");
  }
  s.BackgroundRadianceBound =
    std::isfinite(params.BackgroundRadianceBound) && params.BackgroundRadianceBound >= 0
    ? params.BackgroundRadianceBound
    : 1.0;
  this->NumberOfThreads = std::max(params.NumberOfThreads, 0);
  return true;
}

void vtkOpticalModelRenderCore::PrintParameters(
  const vtkOpticalModelParameters& p, ostream& os, vtkIndent indent)
{
  static const char* models[] = { "EmissionOnly", "AbsorptionOnly", "EmissionAbsorption",
    "SingleScattering", "SingleScatteringShadows", "MultipleScattering" };
  static const char* walks[] = { "Equidistant", "VoxelWalk", "CellWalk" };
  static const char* rules[] = { "Riemann", "Midpoint", "Trapezoid", "Analytic", "Preintegrated" };
  if (p.OpticalModel == 6)
  {
    os << indent << "OpticalModel: Auto (TargetError " << p.TargetError << ", FullModel "
       << models[std::clamp(p.FullModel, 0, 5)] << ")\n";
  }
  else
  {
    os << indent << "OpticalModel: " << models[std::clamp(p.OpticalModel, 0, 5)] << "\n";
  }
  os << indent << "SamplesPerPixel: " << p.SamplesPerPixel << " (seed " << p.Seed << ")\n";
  os << indent << "ShadowMethod: " << (p.ShadowMethod == 1 ? "LightVolume" : "ShadowRays") << "\n";
  os << indent << "CompositingOrder: " << (p.CompositingOrder == 1 ? "BackToFront" : "FrontToBack")
     << "\n";
  os << indent << "Traversal: " << walks[std::clamp(p.Traversal, 0, 2)] << "\n";
  os << indent << "Quadrature: " << rules[std::clamp(p.Quadrature, 0, 4)] << "\n";
  os << indent << "SampleDistance: " << p.SampleDistance
     << (p.SampleDistance <= 0 ? " (automatic: half the smallest voxel spacing)" : "") << "\n";
  static const char* vectorModes[] = { "Disabled", "Magnitude", "Component" };
  os << indent << "VectorMode: " << vectorModes[std::clamp(p.VectorMode, -1, 1) + 1]
     << " (component " << p.VectorComponent << ")\n";
  os << indent << "Jitter: " << (p.Jitter ? "On" : "Off") << " (seed " << p.JitterSeed << ")\n";
  os << indent << "UseSimd: " << (p.UseSimd ? "On" : "Off")
     << (vo::SimdAvailable() ? " (AVX2 available)" : " (no AVX2 on this CPU or build)") << "\n";
  os << indent << "RegularStepTable: " << (p.RegularStepTable ? "On" : "Off") << "\n";
  os << indent << "EarlyTerminationError: " << p.EarlyTerminationError << "\n";
  os << indent << "NumberOfThreads: " << p.NumberOfThreads << "\n";
}

bool vtkOpticalModelRenderCore::RaysFromCamera(
  vtkCamera* camera, double aspect, int width, int height, bool fromEye, vo::PixelRays& rays)
{
  vtkMatrix4x4* worldToClip = camera->GetCompositeProjectionTransformMatrix(aspect, -1, 1);
  vo::Mat4 clipToWorld;
  const double* eye = camera->GetPosition();
  bool valid = vo::Invert(ToMat4(worldToClip), clipToWorld);
  if (valid)
  {
    rays = vo::PixelRays(clipToWorld, { eye[0], eye[1], eye[2] }, width, height, fromEye);
    // The corner rays span all the others: if they are finite and not empty, all are.
    for (int corner = 0; corner < 4 && valid; ++corner)
    {
      const vo::Ray r = rays.Generate((corner & 1) ? width - 1 : 0, (corner & 2) ? height - 1 : 0);
      valid = vo::IsFinite(r.Origin) && vo::IsFinite(r.Direction) && std::isfinite(r.TMax) &&
        r.TMax > 0 && std::isfinite(r.EyeDistance);
    }
  }
  if (!valid)
  {
    rays = vo::PixelRays();
    this->ReportOnce("Camera", Severity::Error,
      "The camera's projection cannot be inverted (view-up parallel to the direction of "
      "projection, a zero view angle or parallel scale, or equal near and far clipping "
      "planes): nothing is rendered (a transparent image).");
    return false;
  }
  this->ClearReport("Camera");
  return true;
}

bool vtkOpticalModelRenderCore::VolumeBehindEye(vtkCamera* camera) const
{
  if (camera->GetParallelProjection())
  {
    return false; // the near plane may lie behind the position: the clipping range decides
  }
  const double* eye = camera->GetPosition();
  const double* dop = camera->GetDirectionOfProjection();
  const double* b = this->WorldBounds;
  for (int corner = 0; corner < 8; ++corner)
  {
    const double p[3] = { b[(corner & 1) ? 1 : 0], b[(corner & 2) ? 3 : 2],
      b[(corner & 4) ? 5 : 4] };
    if ((p[0] - eye[0]) * dop[0] + (p[1] - eye[1]) * dop[1] + (p[2] - eye[2]) * dop[2] > 0)
    {
      return false;
    }
  }
  return true;
}

void vtkOpticalModelRenderCore::GetWorldBounds(double bounds[6]) const
{
  std::copy(this->WorldBounds, this->WorldBounds + 6, bounds);
}

bool vtkOpticalModelRenderCore::ToKernelLight(vtkLight* light, vo::Light& out)
{
  if (!light || !light->GetSwitch())
  {
    return false;
  }
  // Irradiance = intensity times colour (the diffuse colour, which vtkLight::SetColor
  // sets); headlights and camera lights are placed in the world by their transform.
  const double* colour = light->GetDiffuseColor();
  for (int c = 0; c < 3; ++c)
  {
    out.Irradiance[c] = std::max(light->GetIntensity() * colour[c], 0.0);
  }
  double position[3], focal[3];
  light->GetTransformedPosition(position);
  light->GetTransformedFocalPoint(focal);
  out.Position = { position[0], position[1], position[2] };
  out.Direction = { focal[0] - position[0], focal[1] - position[1], focal[2] - position[2] };
  out.Type = light->GetPositional() ? vo::Light::Kind::Positional : vo::Light::Kind::Directional;
  out.ConeAngleDegrees = light->GetConeAngle();
  out.SpotExponent = light->GetExponent();
  return true;
}

void vtkOpticalModelRenderCore::SetLighting(vtkLightCollection* lights, const double background[3])
{
  this->Lights.clear();
  if (lights)
  {
    vtkCollectionSimpleIterator it;
    lights->InitTraversal(it);
    for (vtkLight* light = lights->GetNextLight(it); light; light = lights->GetNextLight(it))
    {
      vo::Light l;
      if (ToKernelLight(light, l))
      {
        this->Lights.push_back(l);
      }
    }
  }
  for (int c = 0; c < 3; ++c)
  {
    this->BackgroundRadiance[c] = background[c];
  }
}

void vtkOpticalModelRenderCore::MakeScene(const vo::PixelRays& rays, PixelDepths depth,
  vo::Scene& scene, vo::RenderSettings& settings)
{
  if (this->UseClassified)
  {
    scene.Classified = &this->Classified;
    scene.ClassifiedUnitDistance = this->UnitDistance;
    scene.ClassifiedMaxColour = this->ClassifiedMaxColour;
  }
  else
  {
    scene.Volume = &this->Volume;
    scene.TransferFunction = &this->Table;
  }
  scene.Rays = rays;
  scene.Depth = depth.End;
  scene.StartDepth = depth.Start;
  settings = this->Settings;
  if (this->SceneOptions)
  {
    this->SceneOptions->Apply(scene, settings);
  }
  const bool scatters = vo::IsScattering(settings.Model) && settings.Blend == vo::BlendMode::Composite;
  if (scatters)
  {
    scene.Lights = this->Lights;
    std::copy(this->BackgroundRadiance, this->BackgroundRadiance + 3, scene.BackgroundRadiance);
    scene.PhaseAnisotropy = this->PhaseAnisotropy;
    scene.LightVolumes = &this->LightVolumes;
    const std::string why = vo::Validate(scene, settings);
    if (!why.empty())
    {
      this->ReportOnce("Scattering", Severity::Error,
        "The scattering model cannot render this scene: " + why + "; the image is transparent.");
    }
    else
    {
      this->ClearReport("Scattering");
    }
  }
}

namespace
{
/// What an effect plan depends on besides the volume and the table (keyed by the caller):
/// the placement, the rays (their corner and centre rays), the per-pixel depths, the
/// clipping, the lights, the background, the phase, the requested settings, the target.
std::vector<std::uint64_t> PlanKeyOf(
  const vo::Scene& scene, const vo::RenderSettings& s, double targetError)
{
  std::vector<std::uint64_t> k;
  auto add = [&k](double v) { k.push_back(Word(v)); };
  auto addVec = [&add](const vo::Vec3& v) { add(v.x), add(v.y), add(v.z); };
  for (double v : scene.Volume ? scene.Volume->WorldToIndex().m : vo::Mat4().m)
  {
    add(v);
  }
  const int w = scene.Rays.Width(), h = scene.Rays.Height();
  k.push_back(static_cast<std::uint64_t>(w)), k.push_back(static_cast<std::uint64_t>(h));
  for (const auto& px : { std::array<int, 2>{ 0, 0 }, std::array<int, 2>{ w - 1, 0 },
         std::array<int, 2>{ 0, h - 1 }, std::array<int, 2>{ w - 1, h - 1 },
         std::array<int, 2>{ w / 2, h / 2 } })
  {
    const vo::Ray r = scene.Rays.Generate(px[0], px[1]);
    addVec(r.Origin), addVec(r.Direction), add(r.TMin), add(r.TMax), add(r.EyeDistance);
  }
  for (const float* depths : { scene.Depth, scene.StartDepth })
  {
    std::uint64_t depth = 0; // FNV-1a of the depths' bits
    if (depths)
    {
      depth = 1469598103934665603ull;
      const auto* bytes = reinterpret_cast<const unsigned char*>(depths);
      for (std::size_t i = 0; i < sizeof(float) * static_cast<std::size_t>(w) * h; ++i)
      {
        depth = (depth ^ bytes[i]) * 1099511628211ull;
      }
    }
    k.push_back(depth);
  }
  for (const vo::ClipPlane& p : scene.Clip.Planes)
  {
    addVec(p.Origin), addVec(p.Normal);
  }
  k.push_back(scene.Clip.Cropping.Enabled);
  for (double v : scene.Clip.Cropping.Planes)
  {
    add(v);
  }
  k.push_back(static_cast<std::uint64_t>(scene.Clip.Cropping.Flags));
  for (const vo::Light& l : scene.Lights)
  {
    k.push_back(static_cast<std::uint64_t>(l.Type));
    add(l.Irradiance[0]), add(l.Irradiance[1]), add(l.Irradiance[2]);
    addVec(l.Direction), addVec(l.Position), add(l.ConeAngleDegrees), add(l.SpotExponent);
  }
  add(scene.BackgroundRadiance[0]), add(scene.BackgroundRadiance[1]), add(scene.BackgroundRadiance[2]);
  add(scene.PhaseAnisotropy);
  k.insert(k.end(), { static_cast<std::uint64_t>(s.Model), static_cast<std::uint64_t>(s.Order),
                      static_cast<std::uint64_t>(s.Interp), static_cast<std::uint64_t>(s.Blend),
                      static_cast<std::uint64_t>(s.Jitter), s.JitterSeed, s.SkipEmptySpace, s.Simd,
                      s.RegularStepTable });
  add(s.SampleDistance), add(s.EarlyTerminationError), add(s.BackgroundRadianceBound);
  const vo::ScatteringSettings& sc = s.Scattering;
  k.insert(k.end(), { static_cast<std::uint64_t>(sc.Shadows),
                      static_cast<std::uint64_t>(sc.SamplesPerPixel), sc.Seed, sc.Shading.Enabled });
  add(sc.EmissionRadiance[0]), add(sc.EmissionRadiance[1]), add(sc.EmissionRadiance[2]);
  add(sc.Shading.Ambient), add(sc.Shading.Diffuse), add(sc.Shading.Specular);
  add(sc.Shading.SpecularPower);
  add(targetError);
  return k;
}
} // namespace

namespace
{
/// vtkSMPTools as the kernel's ParallelFor.
void SmpFor(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body)
{
  // A call covers one chunk of rows (vo::RenderChunkCount). Up to 8 rows per task: the
  // kernel walks a task's rows column by column, so neighbouring rays share cached
  // voxels (2 rows per task made frames 1.2-1.4x slower); at least 4 tasks per chunk to
  // balance rays of very different cost.
  const vtkIdType grain = std::clamp<vtkIdType>(static_cast<vtkIdType>(n) / 4, 1, 8);
  vtkSMPTools::For(0, static_cast<vtkIdType>(n), grain,
    [&](vtkIdType begin, vtkIdType end) { body(begin, end); });
}
} // namespace

vo::RenderStats vtkOpticalModelRenderCore::Render(const vo::PixelRays& rays, PixelDepths depth,
  vo::Image& image, const vo::RenderControl& control, vo::RadianceAccumulator* accumulator,
  std::vector<float>* radianceStdError, int progressiveLevels)
{
  vo::Scene scene;
  vo::RenderSettings settings;
  this->MakeScene(rays, depth, scene, settings);
  // Pixels are independent, so the image does not depend on the backend or thread count.
  vo::RenderStats stats;
  this->Planned = false;
  if (this->PlanRequested)
  {
    // A plan is kept while everything it was made from is unchanged (planning renders the
    // check grid several times, as much as a small frame).
    std::vector<std::uint64_t> key = PlanKeyOf(scene, settings, this->TargetError);
    key.insert(key.end(), this->VolumeKey.begin(), this->VolumeKey.end());
    key.insert(key.end(), this->TableKey.begin(), this->TableKey.end());
    this->PlanReused = key == this->PlanKey;
    if (!this->PlanReused)
    {
      vtkVolumeOpticsInternals::RunThreaded(this->NumberOfThreads, [&]() {
        vo::EffectPlanRequest request;
        request.TargetError = this->TargetError;
        this->CachedPlan = vo::PlanEffects(scene, settings, request, SmpFor);
      });
      this->PlanKey = std::move(key);
      ++this->Plannings;
    }
    this->LastPlan = this->CachedPlan; // settled below for this frame's image
    this->Planned = true;
    settings = this->LastPlan.Settings;
  }
  if (vo::IsScattering(settings.Model) && settings.Blend == vo::BlendMode::Composite)
  {
    vo::RadianceAccumulator fresh;
    vo::RadianceAccumulator& samples = accumulator ? *accumulator : fresh;
    vtkVolumeOpticsInternals::RunThreaded(this->NumberOfThreads,
      [&]() { stats = vo::RenderScatteringSamples(scene, settings, samples, SmpFor, control); });
    samples.Write(image, radianceStdError);
    if (this->Planned)
    {
      if (settings.Model == vo::OpticalModel::MultipleScattering)
      {
        vo::SettleNoise(this->LastPlan, scene, samples);
      }
      else
      {
        vo::SettleTermination(this->LastPlan, scene, image);
      }
    }
    return stats;
  }
  if (radianceStdError)
  {
    radianceStdError->assign(3 * static_cast<std::size_t>(rays.Width()) * rays.Height(), 0.f);
  }
  settings.ProgressiveLevels = progressiveLevels;
  vtkVolumeOpticsInternals::RunThreaded(this->NumberOfThreads, [&]() {
    stats = vo::Render(scene, settings, image, SmpFor, control);
    if (this->Planned)
    {
      vo::SettleTermination(this->LastPlan, scene, image);
    }
  });
  return stats;
}

void vtkOpticalModelRenderCore::GetLastPlan(vtkOpticalModelEffectPlan* plan) const
{
  plan->Reset();
  if (!this->Planned)
  {
    return;
  }
  const vo::EffectPlan& p = this->LastPlan;
  plan->SetPlan(static_cast<int>(p.Settings.Model), p.Settings.SampleDistance,
    p.Settings.EarlyTerminationError, p.TargetError, p.SkippedEffectsBound, p.TerminationBound,
    p.StepErrorEstimate, p.EstimatedTotalError, p.Describe());
  plan->SetPlanning(p.NoiseBound, p.Settings.Scattering.SamplesPerPixel, this->PlanReused, this->Plannings);
  for (const vo::PlannedEffect& e : p.Effects)
  {
    plan->AddEffect(e.Name, e.On, e.Why, e.ErrorBound);
  }
}

bool vtkOpticalModelRenderCore::PixelErrorEstimate(const vo::PixelRays& rays, PixelDepths depth,
  const vo::Image& image, std::vector<float>& estimate)
{
  if (!this->Planned)
  {
    return false;
  }
  vo::Scene scene;
  vo::RenderSettings settings;
  this->MakeScene(rays, depth, scene, settings);
  vtkVolumeOpticsInternals::RunThreaded(this->NumberOfThreads,
    [&]() { estimate = vo::PixelErrorEstimate(scene, this->LastPlan, image, SmpFor); });
  return true;
}
