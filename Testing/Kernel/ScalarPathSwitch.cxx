// Runs the kernel suite on the scalar path when the environment says
// VOLUMEOPTICS_TEST_SIMD=0: the AVX2 gathers are invisible to AddressSanitizer, so the
// sanitizer run (scripts/test-sanitizers.sh) repeats the suite this way, and the scalar
// path's index arithmetic is then checked on every scene of every test.
//
// The library is not changed: the test binary is linked with --wrap for vo::Render and
// vo::SimdAvailable (GNU ld, see Testing/CMakeLists.txt), so the tests' calls land here.
// Render gets Simd = false; SimdAvailable reports false, so the tests that compare the
// SIMD path with the scalar one skip (they would compare the scalar path with itself).
#include "vo/Render.h"

#include <cstdlib>
#include <cstring>

namespace
{
bool ScalarPathForced()
{
  static const bool forced = [] {
    const char* v = std::getenv("VOLUMEOPTICS_TEST_SIMD");
    return v && std::strcmp(v, "0") == 0;
  }();
  return forced;
}
} // namespace

// The linker's names for vo::Render and vo::SimdAvailable (Itanium C++ ABI, LP64): a
// mismatch leaves __real_* undefined, so the link fails rather than the switch.
#define VO_RENDER_SYMBOL(prefix)                                                             \
  prefix##_ZN2vo6RenderERKNS_5SceneERKNS_14RenderSettingsERNS_5ImageERKSt8functionIFvlRKS8_IFvllEEEERKNS_13RenderControlE
#define VO_SIMD_AVAILABLE_SYMBOL(prefix) prefix##_ZN2vo13SimdAvailableEv

extern "C"
{
  vo::RenderStats VO_RENDER_SYMBOL(__real_)(const vo::Scene&, const vo::RenderSettings&,
    vo::Image&, const vo::ParallelFor&, const vo::RenderControl&);
  bool VO_SIMD_AVAILABLE_SYMBOL(__real_)();

  vo::RenderStats VO_RENDER_SYMBOL(__wrap_)(const vo::Scene& scene,
    const vo::RenderSettings& settings, vo::Image& image, const vo::ParallelFor& parallelFor,
    const vo::RenderControl& control)
  {
    if (!ScalarPathForced())
    {
      return VO_RENDER_SYMBOL(__real_)(scene, settings, image, parallelFor, control);
    }
    vo::RenderSettings scalar = settings;
    scalar.Simd = false;
    return VO_RENDER_SYMBOL(__real_)(scene, scalar, image, parallelFor, control);
  }

  bool VO_SIMD_AVAILABLE_SYMBOL(__wrap_)()
  {
    return !ScalarPathForced() && VO_SIMD_AVAILABLE_SYMBOL(__real_)();
  }
}
