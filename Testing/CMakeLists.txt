find_package(GTest REQUIRED)
include(GoogleTest)

# Kernel tests: no VTK, no window.
add_executable(volumeoptics-kernel-tests
  Kernel/TestClassified.cxx
  Kernel/TestClosedForms.cxx
  Kernel/TestCompositing.cxx
  Kernel/TestCornerLayout.cxx
  Kernel/TestDepthSegments.cxx
  Kernel/TestEffectPlan.cxx
  Kernel/TestEffectPlanRandom.cxx
  Kernel/TestGeometry.cxx
  Kernel/TestLevoy.cxx
  Kernel/TestBlendModes.cxx
  Kernel/TestClipping.cxx
  Kernel/TestNumericalRobustness.cxx
  Kernel/TestPackets.cxx
  Kernel/TestProgressive.cxx
  Kernel/TestRandomScenes.cxx
  Kernel/TestRenderControl.cxx
  Kernel/TestScattering.cxx
  Kernel/TestScatteringSampling.cxx
  Kernel/TestTiles.cxx
  Kernel/TestTraversals.cxx
  Kernel/TestAnalytic.cxx
  Kernel/TestPreintegrated.cxx
  Kernel/TestClassifiedSteps.cxx)
target_link_libraries(volumeoptics-kernel-tests PRIVATE VolumeOpticsKernel GTest::gtest_main)
target_include_directories(volumeoptics-kernel-tests PRIVATE Kernel)
# VOLUMEOPTICS_TEST_SIMD=0 runs the suite on the scalar path (Kernel/ScalarPathSwitch.cxx):
# the tests' calls of vo::Render and vo::SimdAvailable are redirected with GNU ld's --wrap.
if (CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_sources(volumeoptics-kernel-tests PRIVATE Kernel/ScalarPathSwitch.cxx)
  target_link_options(volumeoptics-kernel-tests PRIVATE
    "LINKER:--wrap=_ZN2vo6RenderERKNS_5SceneERKNS_14RenderSettingsERNS_5ImageERKSt8functionIFvlRKS8_IFvllEEEERKNS_13RenderControlE"
    "LINKER:--wrap=_ZN2vo13SimdAvailableEv")
endif ()
gtest_discover_tests(volumeoptics-kernel-tests
  TEST_PREFIX "kernel."
  PROPERTIES LABELS kernel
  DISCOVERY_MODE PRE_TEST)

# VTK-level tests: the ray caster without a window, the mapper in a render window (the
# suite runs under Xvfb, see scripts/test.sh).
add_executable(volumeoptics-vtk-tests
  Vtk/TestGalleryInputs.cxx
  Vtk/TestLevoyFilters.cxx
  Vtk/TestMapper.cxx
  Vtk/TestMapperDepthPeeling.cxx
  Vtk/TestRayCaster.cxx
  Vtk/TestRegularStepTable.cxx
  Vtk/TestPreintegratedQuadrature.cxx
  Vtk/TestScatteringVtk.cxx
  Vtk/TestBlendClipCrop.cxx
  Vtk/TestEffectPlanVtk.cxx
  Vtk/TestProgressAbort.cxx
  Vtk/TestProgressiveLod.cxx
  Vtk/TestVtkAdapter.cxx)
target_link_libraries(volumeoptics-vtk-tests PRIVATE
  VolumeOptics::VolumeOptics
  VTK::CommonTransforms
  VTK::FiltersCore
  VTK::FiltersSources
  VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2
  GTest::gtest_main)
target_include_directories(volumeoptics-vtk-tests PRIVATE Vtk)
vtk_module_autoinit(TARGETS volumeoptics-vtk-tests
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
gtest_discover_tests(volumeoptics-vtk-tests
  TEST_PREFIX "vtk."
  PROPERTIES LABELS vtk
  DISCOVERY_MODE PRE_TEST)

if (VOLUMEOPTICS_BUILD_PLUGIN AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/Python/CMakeLists.txt")
  add_subdirectory(Python)
endif ()

# cmake --install gives a package that a downstream project finds and links.
add_test(NAME install.find_package
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/Install/run-install-test.sh"
    "${CMAKE_BINARY_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/Install/Downstream"
    "${CMAKE_CURRENT_BINARY_DIR}/install-test" "${VTK_DIR}")
set_tests_properties(install.find_package PROPERTIES LABELS install)
# The gallery-input tests read the fetched OpenDX samples from <repo>/data when present.
set_source_files_properties(Vtk/TestGalleryInputs.cxx PROPERTIES
  COMPILE_DEFINITIONS "VOLUMEOPTICS_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
