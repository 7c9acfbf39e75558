// Private helpers shared by vtkLevoyClassifier and vtkLevoyShader (header-only, not
// installed): from a vtkImageData and its scalars to the kernel's vo::GridField, the
// kernel's ParallelFor on vtkSMPTools, progress/abort, and diagnostics as VTK messages.
#ifndef vtkLevoyInternals_h
#define vtkLevoyInternals_h

#include "vo/Levoy.h"
#include "vtkVolumeOpticsInternals.h"

#include "vtkAlgorithm.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPointData.h"
#include "vtkSMPTools.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkVersionMacros.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace vtkLevoyInternals
{
using vtkVolumeOpticsInternals::ConvertToFloat;
using vtkVolumeOpticsInternals::IndexToWorld;
using vtkVolumeOpticsInternals::RunThreaded;
using vtkVolumeOpticsInternals::ShouldAbort;

/// Names of the arrays the filters produce.
constexpr const char* OpacityName = "Opacity";
constexpr const char* GradientMagnitudeName = "GradientMagnitude";
constexpr const char* NormalsName = "Normals";
constexpr const char* RGBAName = "RGBA";

/// The scalars of an input image as the kernel sees them.
struct Field
{
  vo::GridField View;
  std::vector<float> Converted; ///< the float copy, unless the input is float already
  vtkIdType NonFinite = 0;
  double Range[2] = { 0, 0 }; ///< of the finite values; {0, 0} if there are none
  bool Integral = false;      ///< the input type is an integer type
};

/// Whether an extent holds no point.
inline bool IsEmptyExtent(const int extent[6])
{
  return extent[1] < extent[0] || extent[3] < extent[2] || extent[5] < extent[4];
}

/**
 * RequestInformation of both filters: they produce any sub-extent, so a request by piece
 * number (UpdatePiece, ParaView, MPI) reaches RequestData as that piece's extent, split
 * by the executive's vtkExtentTranslator.
 */
inline void DeclareSubExtents(vtkInformationVector* outputVector)
{
  if (vtkInformation* outInfo = outputVector->GetInformationObject(0))
  {
    outInfo->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1);
  }
}

/**
 * RequestUpdateExtent of both filters: the output's update extent grown by one layer on
 * every side and clamped to the whole extent (as vtkImageGradient does), so that every
 * point produced has the neighbours its central differences use, and a piece's
 * gradients are those of the whole volume. An empty request stays empty. A request by
 * piece number asks for one more ghost level instead: a source that splits the whole
 * extent into pieces then adds the same layer to the piece.
 */
inline void RequestGhostLayer(vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  if (!inInfo || !inInfo->Has(SDDP::WHOLE_EXTENT()))
  {
    return;
  }
  int whole[6], extent[6];
  inInfo->Get(SDDP::WHOLE_EXTENT(), whole);
  if (outInfo && outInfo->Has(SDDP::UPDATE_EXTENT()))
  {
    outInfo->Get(SDDP::UPDATE_EXTENT(), extent);
  }
  else
  {
    std::copy(whole, whole + 6, extent);
  }
  if (!IsEmptyExtent(extent))
  {
    for (int a = 0; a < 3; ++a)
    {
      extent[2 * a] = std::max(extent[2 * a] - 1, whole[2 * a]);
      extent[2 * a + 1] = std::min(extent[2 * a + 1] + 1, whole[2 * a + 1]);
    }
  }
  inInfo->Set(SDDP::UPDATE_EXTENT(), extent, 6);
  if (outInfo && outInfo->Has(SDDP::UPDATE_NUMBER_OF_PIECES()) &&
    outInfo->Get(SDDP::UPDATE_NUMBER_OF_PIECES()) > 1)
  {
    const int ghost = outInfo->Has(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS())
      ? outInfo->Get(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS())
      : 0;
    inInfo->Set(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS(), ghost + 1);
  }
}

/// What one execution computes: the kernel's piece (the output box within the input,
/// which carries the ghost layer, and the whole extent), and whether the whole volume
/// is empty (then the input is reported as empty; an empty piece of a non-empty volume
/// is produced silently).
struct Piece
{
  vo::LevoyPiece Kernel;
  bool WholeIsEmpty = false;
};

/**
 * The filters' output: exactly the requested update extent (the input's extent if none
 * is requested; within the input's extent), with the input's point and cell data
 * passed through over it: shared as is when the input has that extent, else cropped.
 * False (after an error on `owner`) if there is no input. `piece` gets what to compute.
 */
inline bool PassInput(vtkObject* owner, vtkInformationVector** inputVector,
  vtkInformationVector* outputVector, vtkImageData* input, vtkImageData* output, Piece& piece)
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  if (!input || !output)
  {
    vtkErrorWithObjectMacro(owner, << "No input image.");
    return false;
  }
  int inExtent[6], whole[6], extent[6];
  input->GetExtent(inExtent);
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  if (inInfo && inInfo->Has(SDDP::WHOLE_EXTENT()))
  {
    inInfo->Get(SDDP::WHOLE_EXTENT(), whole);
  }
  else
  {
    std::copy(inExtent, inExtent + 6, whole);
  }
  if (outInfo && outInfo->Has(SDDP::UPDATE_EXTENT()))
  {
    outInfo->Get(SDDP::UPDATE_EXTENT(), extent);
  }
  else
  {
    std::copy(inExtent, inExtent + 6, extent);
  }
  if (!IsEmptyExtent(extent))
  {
    bool inside = true;
    for (int a = 0; a < 3; ++a)
    {
      inside = inside && extent[2 * a] >= inExtent[2 * a] && extent[2 * a + 1] <= inExtent[2 * a + 1];
    }
    if (!inside)
    {
      vtkErrorWithObjectMacro(owner,
        << "The input's extent (" << inExtent[0] << " " << inExtent[1] << " " << inExtent[2] << " "
        << inExtent[3] << " " << inExtent[4] << " " << inExtent[5]
        << ") does not contain the requested update extent (" << extent[0] << " " << extent[1]
        << " " << extent[2] << " " << extent[3] << " " << extent[4] << " " << extent[5]
        << "); the output is their intersection.");
      for (int a = 0; a < 3; ++a)
      {
        extent[2 * a] = std::max(extent[2 * a], inExtent[2 * a]);
        extent[2 * a + 1] = std::min(extent[2 * a + 1], inExtent[2 * a + 1]);
      }
    }
  }

  piece.WholeIsEmpty = IsEmptyExtent(whole);
  for (int a = 0; a < 3; ++a)
  {
    piece.Kernel.OutputMin[a] = extent[2 * a] - inExtent[2 * a];
    piece.Kernel.OutputMax[a] = extent[2 * a + 1] - inExtent[2 * a];
    piece.Kernel.WholeMin[a] = whole[2 * a] - inExtent[2 * a];
    piece.Kernel.WholeMax[a] = whole[2 * a + 1] - inExtent[2 * a];
  }
  if (std::equal(extent, extent + 6, inExtent))
  {
    output->CopyStructure(input);
    output->GetPointData()->PassData(input->GetPointData());
    output->GetCellData()->PassData(input->GetCellData());
    return true;
  }
  // The ghost layer is not part of the output: pass through a cropped copy.
  vtkNew<vtkImageData> cropped;
  cropped->ShallowCopy(input);
  if (IsEmptyExtent(extent))
  {
    cropped->Initialize();
    cropped->CopyStructure(input);
    cropped->SetExtent(extent);
  }
  else
  {
    cropped->Crop(extent);
  }
  output->CopyStructure(cropped);
  output->GetPointData()->PassData(cropped->GetPointData());
  output->GetCellData()->PassData(cropped->GetCellData());
  return true;
}

inline void Report(vtkObject* owner, const vo::Diagnostics& messages)
{
  for (const vo::Diagnostic& m : messages)
  {
    if (m.Severity == vo::Diagnostic::Level::Error)
    {
      vtkErrorWithObjectMacro(owner, << m.Text);
    }
    else
    {
      vtkWarningWithObjectMacro(owner, << m.Text);
    }
  }
}

/**
 * Checks `scalars` of `image` (null: none found; `cellScalars`: they were cell data) and
 * builds the kernel's view of them, converting to float unless they are float already.
 * Reports on `owner` what is wrong; returns false if there is nothing to compute from,
 * and the caller then writes its defined zero output. NaN/Inf voxels, a volume one
 * point thick and a singular placement are reported here too.
 */
inline bool PrepareField(
  vtkObject* owner, vtkImageData* image, vtkDataArray* scalars, bool cellScalars, Field& out)
{
  if (!image || image->GetNumberOfPoints() <= 0)
  {
    vtkErrorWithObjectMacro(owner, << "The input image is empty: there is nothing to compute.");
    return false;
  }
  if (!scalars)
  {
    vtkErrorWithObjectMacro(owner,
      << "The input has no point scalars (set them, or choose an array with "
         "SetInputArrayToProcess); the output is the defined zero.");
    return false;
  }
  if (cellScalars)
  {
    vtkErrorWithObjectMacro(owner,
      << "Cell scalars are not supported: gradients are taken between points. Convert them "
         "with vtkCellDataToPointData first; the output is the defined zero.");
    return false;
  }
  if (scalars->GetNumberOfComponents() != 1)
  {
    vtkErrorWithObjectMacro(owner,
      << "The scalars have " << scalars->GetNumberOfComponents()
      << " components; Levoy's classification and shading need one (extract a component "
         "first). The output is the defined zero.");
    return false;
  }
  const vtkIdType n = image->GetNumberOfPoints();
  if (scalars->GetNumberOfTuples() != n)
  {
    vtkErrorWithObjectMacro(owner,
      << "The scalar array has " << scalars->GetNumberOfTuples() << " tuples but the image has "
      << n << " points; the output is the defined zero.");
    return false;
  }

  int dims[3];
  image->GetDimensions(dims);
  out.View.Dims[0] = dims[0];
  out.View.Dims[1] = dims[1];
  out.View.Dims[2] = dims[2];
  out.View.IndexToWorld = IndexToWorld(image);
  out.Integral = scalars->GetDataType() != VTK_FLOAT && scalars->GetDataType() != VTK_DOUBLE;

  vtkFloatArray* asFloat = vtkFloatArray::SafeDownCast(scalars);
  if (asFloat)
  {
    out.View.Values = asFloat->GetPointer(0);
  }
  else
  {
    out.Converted.resize(static_cast<std::size_t>(n));
    bool converted = false;
    if (scalars->HasStandardMemoryLayout())
    {
      switch (scalars->GetDataType())
      {
        vtkTemplateMacro(ConvertToFloat(
          static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)), n, 1.0, out.Converted.data());
          converted = true);
      }
    }
    if (!converted)
    {
      for (vtkIdType i = 0; i < n; ++i)
      {
        out.Converted[i] = static_cast<float>(scalars->GetComponent(i, 0));
      }
    }
    out.View.Values = out.Converted.data();
  }

  // Finite range and count of bad voxels. min/max and integer sums are exact, so the
  // result does not depend on how the work is split.
  const float* v = out.View.Values;
  const vtkIdType chunk = 1 << 16;
  const vtkIdType chunks = (n + chunk - 1) / chunk;
  std::vector<float> lo(chunks), hi(chunks);
  std::vector<vtkIdType> bad(chunks);
  vtkSMPTools::For(0, chunks, 1, [&](vtkIdType b, vtkIdType e) {
    for (vtkIdType c = b; c < e; ++c)
    {
      float l = std::numeric_limits<float>::infinity(), h = -l;
      vtkIdType nb = 0;
      for (vtkIdType i = c * chunk, end = std::min(n, (c + 1) * chunk); i < end; ++i)
      {
        if (std::isfinite(v[i]))
        {
          l = std::min(l, v[i]);
          h = std::max(h, v[i]);
        }
        else
        {
          ++nb;
        }
      }
      lo[c] = l;
      hi[c] = h;
      bad[c] = nb;
    }
  });
  float l = std::numeric_limits<float>::infinity(), h = -l;
  for (vtkIdType c = 0; c < chunks; ++c)
  {
    l = std::min(l, lo[c]);
    h = std::max(h, hi[c]);
    out.NonFinite += bad[c];
  }
  if (l <= h)
  {
    out.Range[0] = l;
    out.Range[1] = h;
  }
  if (out.NonFinite > 0)
  {
    vtkWarningWithObjectMacro(owner,
      << out.NonFinite
      << " voxels are NaN or infinite; every voxel whose stencil (itself and its axis "
         "neighbours) holds one gets opacity 0, colour 0 and gradient 0.");
  }
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] == 1)
    {
      vtkWarningWithObjectMacro(owner,
        << "The volume is one point thick along axis " << a
        << ": the derivative along it is taken as 0.");
    }
  }
  if (!vo::GradientOperator(out.View).Valid())
  {
    vtkErrorWithObjectMacro(owner,
      << "The image's spacing and direction matrix are singular or not finite: there is no "
         "gradient. The output is the defined zero.");
    return false;
  }
  return true;
}

/// The kernel's ParallelFor on vtkSMPTools, with tasks of about 64k voxels.
inline vo::ParallelFor SMPFor(int rowLength)
{
  const vtkIdType grain = std::max<vtkIdType>(1, (1 << 16) / std::max(rowLength, 1));
  return [grain](std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body) {
    vtkSMPTools::For(0, static_cast<vtkIdType>(n), grain,
      [&](vtkIdType begin, vtkIdType end) { body(begin, end); });
  };
}

/// Progress between chunks of kernel work; stops the kernel when the algorithm aborts.
inline vo::ProgressCallback Progress(vtkAlgorithm* algorithm)
{
  return [algorithm](double fraction) {
    algorithm->UpdateProgress(fraction);
    return !ShouldAbort(algorithm);
  };
}

/**
 * A float array of `components` x `tuples` for an output, not initialised: the kernel
 * writes every value (the defined zero included), and Zero() clears it where the kernel
 * does not run. `cache` keeps the array of the previous execution; it is reused when it
 * has that shape and nothing but the cache holds it any more (the executive has cleared
 * the output, and nobody kept a reference), as vtkImageData::AllocateScalars reuses
 * memory: re-executing then touches no fresh pages, and in a virtual machine the page
 * faults of a new 256^3 array cost as much as classifying it. With `keep` off (the
 * output's ReleaseDataFlag), nothing is cached.
 */
inline vtkSmartPointer<vtkFloatArray> OutputArray(vtkSmartPointer<vtkFloatArray>& cache,
  bool keep, const char* name, int components, vtkIdType tuples)
{
  vtkSmartPointer<vtkFloatArray> a;
  if (cache && cache->GetReferenceCount() == 1 && cache->GetNumberOfComponents() == components &&
    cache->GetNumberOfTuples() == tuples)
  {
    a = cache;
  }
  else
  {
    a = vtkSmartPointer<vtkFloatArray>::New();
    a->SetNumberOfComponents(components);
    a->SetNumberOfTuples(tuples);
  }
  a->SetName(name);
  a->Modified();
  cache = keep ? a : nullptr;
  return a;
}

/// Sets every value of `a` (may be null) to 0; std::fill, not vtkDataArray::Fill, which
/// goes through a virtual call per component (seconds for a 256^3 volume).
inline void Zero(vtkFloatArray* a)
{
  if (a)
  {
    std::fill_n(a->GetPointer(0), a->GetNumberOfValues(), 0.0f);
  }
}

} // namespace vtkLevoyInternals

#endif
