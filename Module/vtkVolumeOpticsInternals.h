// Private helpers shared by the module's VTK classes (header-only, not installed): the
// image's placement as a kernel matrix, scalars to float, vtkSMPTools with a parallel
// backend, the abort check, and the whole-extent request of filters whose every output
// depends on every input point.
#ifndef vtkVolumeOpticsInternals_h
#define vtkVolumeOpticsInternals_h

#include "vo/Math.h"

#include "vtkAlgorithm.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkSMPTools.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkVersionMacros.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <string>
#include <type_traits>
#include <utility>

namespace vtkVolumeOpticsInternals
{

/// world <- index for the image's points, counted from the first point of its extent.
inline vo::Mat4 IndexToWorld(vtkImageData* image)
{
  int extent[6];
  image->GetExtent(extent);
  vtkNew<vtkMatrix4x4> m;
  image->ComputeIndexToPhysicalMatrix(image->GetOrigin(), image->GetSpacing(),
    image->GetDirectionMatrix()->GetData(), m->GetData());
  vtkNew<vtkMatrix4x4> offset;
  for (int a = 0; a < 3; ++a)
  {
    offset->SetElement(a, 3, extent[2 * a]);
  }
  vtkMatrix4x4::Multiply4x4(m, offset, m);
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

/// The last message said per topic (a setting), so that a setting's warning is said once
/// per change of the setting, not once per render. An empty message means the setting is
/// fine again: its next problem is said even if it is the same as before.
class MessageMemory
{
public:
  /// Whether `message` should be said now (non-empty and not the last one of `topic`).
  bool IsNew(const std::string& topic, const std::string& message)
  {
    std::string& last = this->Last[topic];
    const bool fresh = !message.empty() && message != last;
    last = message;
    return fresh;
  }

private:
  std::map<std::string, std::string> Last;
};

/// in * scale as float, in parallel.
template <class T>
void ConvertToFloat(const T* in, vtkIdType n, double scale, float* out)
{
  vtkSMPTools::For(0, n, 65536, [&](vtkIdType b, vtkIdType e) {
    for (vtkIdType i = b; i < e; ++i)
    {
      out[i] = static_cast<float>(in[i] * scale);
    }
  });
}

/// Runs `work` with at most `numberOfThreads` threads (0: all). ParaView's VTK defaults to
/// the Sequential backend; unless the user chose a backend (VTK_SMP_BACKEND_IN_USE), the
/// work runs on STDThread, as the renderer does. Voxels are independent, so the result
/// does not depend on this choice.
template <class Work>
void RunThreaded(int numberOfThreads, Work&& work)
{
  // vtkSMPTools::LocalScope exists since VTK 9.1, the oldest VTK this module builds with.
#if VTK_VERSION_NUMBER >= VTK_VERSION_CHECK(9, 1, 0)
  vtkSMPTools::Config config;
  if (std::string(vtkSMPTools::GetBackend()) == "Sequential" &&
    !std::getenv("VTK_SMP_BACKEND_IN_USE"))
  {
    config.Backend = "STDThread";
  }
  config.MaxNumberOfThreads = std::max(numberOfThreads, 0);
  vtkSMPTools::LocalScope(config, [&]() { work(); });
#else
  (void)numberOfThreads;
  work();
#endif
}

// vtkAlgorithm::CheckAbort() (which also honours a container algorithm) appeared during
// the 9.2 development cycle; older VTK (9.1, 9.2.x releases) only has the AbortExecute flag.
template <class A, class = void>
struct HasCheckAbort : std::false_type
{
};
template <class A>
struct HasCheckAbort<A, std::void_t<decltype(std::declval<A&>().CheckAbort())>> : std::true_type
{
};
template <class A>
bool ShouldAbort(A* algorithm)
{
  if constexpr (HasCheckAbort<A>::value)
  {
    return algorithm->CheckAbort();
  }
  else
  {
    return algorithm->GetAbortExecute() != 0;
  }
}

// vtkVolumeProperty settings whose API differs between VTK 9.1 and later: detected, not
// assumed, so the module builds against every VTK it supports. Unknown API: not set.
template <class P, class = void>
struct HasGradientOpacityQuery : std::false_type
{
};
template <class P>
struct HasGradientOpacityQuery<P, std::void_t<decltype(std::declval<P&>().HasGradientOpacity(0))>>
  : std::true_type
{
};
/// Whether the property asks for gradient opacity: a function set, not disabled and not the
/// identity. VTK 9.1's GetGradientOpacity() creates a default function that is 1 everywhere,
/// so a property shared with VTK's own mappers "has" one that changes nothing.
template <class P>
bool UsesGradientOpacity(P* property)
{
  if constexpr (HasGradientOpacityQuery<P>::value)
  {
    if (!property->HasGradientOpacity(0) || property->GetDisableGradientOpacity(0))
    {
      return false;
    }
    vtkPiecewiseFunction* gradientOpacity = property->GetStoredGradientOpacity(0);
    if (gradientOpacity == nullptr)
    {
      return false;
    }
    // Clamping off makes the function 0 outside its range, which is not the identity.
    bool identity = gradientOpacity->GetClamping() != 0 && gradientOpacity->GetSize() > 0;
    for (int node = 0; identity && node < gradientOpacity->GetSize(); ++node)
    {
      double value[4];
      gradientOpacity->GetNodeValue(node, value);
      identity = value[1] == 1.0;
    }
    return !identity;
  }
  else
  {
    return false;
  }
}

template <class P, class = void>
struct HasLabelMaps : std::false_type
{
};
template <class P>
struct HasLabelMaps<P, std::void_t<decltype(std::declval<P&>().GetNumberOfLabels())>>
  : std::true_type
{
};
/// Number of label-map transfer functions of the property (0 before label maps existed).
template <class P>
std::size_t NumberOfLabels(P* property)
{
  if constexpr (HasLabelMaps<P>::value)
  {
    return property->GetNumberOfLabels();
  }
  else
  {
    return 0;
  }
}

/// Whether the property asks for cubic interpolation (VTK_CUBIC_INTERPOLATION, VTK 9.3+).
template <class P>
bool IsCubicInterpolation(P* property)
{
#ifdef VTK_CUBIC_INTERPOLATION
  return property->GetInterpolationType() == VTK_CUBIC_INTERPOLATION;
#else
  (void)property;
  return false;
#endif
}

template <class C, class = void>
struct HasExplicitProjection : std::false_type
{
};
template <class C>
struct HasExplicitProjection<C,
  std::void_t<decltype(std::declval<C&>().GetUseExplicitProjectionTransformMatrix())>>
  : std::true_type
{
};
/// Copies a camera's explicit projection matrix and its use flag, which
/// vtkCamera::DeepCopy leaves out (where the VTK version has them).
template <class C>
void CopyExplicitProjection(C* from, C* to)
{
  if constexpr (HasExplicitProjection<C>::value)
  {
    to->SetExplicitProjectionTransformMatrix(from->GetExplicitProjectionTransformMatrix());
    to->SetUseExplicitProjectionTransformMatrix(from->GetUseExplicitProjectionTransformMatrix());
  }
}

/// RequestUpdateExtent for an algorithm that needs its whole input image whatever part of
/// the output is requested.
inline void RequestWholeInputExtent(vtkInformationVector** inputVector)
{
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  if (inInfo && inInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
  {
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(),
      inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()), 6);
  }
}

} // namespace vtkVolumeOpticsInternals

#endif
