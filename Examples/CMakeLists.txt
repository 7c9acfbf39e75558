# Examples and benchmarks on real data (fetch it with scripts/fetch-data.sh).
#
#   volumeoptics-render-models  the CT head under each optical model, PNGs + timing table
#   volumeoptics-benchmark      this mapper against vtkFixedPointVolumeRayCastMapper:
#                               time and error against a converged reference
#   volumeoptics-compare        slices, iso-surfaces and DVR side by side (Comparison/)
#   volumeoptics-render         command-line renderer for any volume VTK reads
#                               (docs/render-tool.md)
set(volumeoptics_examples_vtk_modules
  VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::CommonSystem
  VTK::IOImage VTK::ImagingCore VTK::RenderingCore VTK::RenderingVolume
  VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
foreach (_module IN LISTS volumeoptics_examples_vtk_modules)
  if (NOT TARGET "${_module}")
    message(WARNING "VolumeOptics examples need ${_module}; not building them.")
    return ()
  endif ()
endforeach ()

# The shared CT head scene: data location, reader, transfer functions, camera, helpers.
add_library(VolumeOpticsExamplesCommon STATIC Common/CTHeadScene.cxx Common/CTHeadScene.h)
target_include_directories(VolumeOpticsExamplesCommon PUBLIC
  "${CMAKE_CURRENT_SOURCE_DIR}/Common")
target_compile_definitions(VolumeOpticsExamplesCommon PRIVATE
  "VOLUMEOPTICS_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
target_link_libraries(VolumeOpticsExamplesCommon PUBLIC ${volumeoptics_examples_vtk_modules}
  VolumeOptics::VolumeOptics)

add_executable(volumeoptics-render-models RenderModels/RenderModels.cxx)
target_link_libraries(volumeoptics-render-models PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)

add_executable(volumeoptics-benchmark Benchmark/Benchmark.cxx)
target_link_libraries(volumeoptics-benchmark PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)

# Register the OpenGL2 / VolumeOpenGL2 object factory overrides (render window, volume
# mappers' OpenGL helpers) in the executables.
vtk_module_autoinit(
  TARGETS volumeoptics-render-models volumeoptics-benchmark
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::RenderingVolume
          VTK::RenderingCore VTK::IOImage)

# Levoy classifier throughput against stock VTK filters (docs/levoy.md).
if (EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/LevoyBenchmark/CMakeLists.txt")
  add_subdirectory(LevoyBenchmark)
endif ()
add_subdirectory(Render)
add_subdirectory(AccuracyStudy)
add_subdirectory(ClassificationOrderStudy)
add_subdirectory(Comparison)

# What the effect plan (OpticalModel AUTO) chooses on real scenes, and at what cost and
# error (docs/effect-plan.md).
add_executable(volumeoptics-effect-plan-study EffectPlan/EffectPlanStudy.cxx
  AccuracyStudy/StudyScenes.cxx)
target_include_directories(volumeoptics-effect-plan-study PRIVATE AccuracyStudy)
target_link_libraries(volumeoptics-effect-plan-study PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)
vtk_module_autoinit(TARGETS volumeoptics-effect-plan-study
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
