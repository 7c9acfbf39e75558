// VolumeOptics kernel (internal): the entry points of the scattering integrators
// (src/Scattering.cxx) that Render.cxx calls.
#pragma once

#include "vo/Render.h"

#include <string>

namespace vo
{
namespace detail
{

/// What is wrong with a scene or settings for a scattering model; empty if renderable.
std::string ValidateScattering(const Scene& scene, const RenderSettings& settings);

} // namespace detail
} // namespace vo
