# Examples and benchmarks on real data (fetch it with scripts/fetch-data.sh).
#
#   volumeoptics-render-models  the CT head under each optical model, PNGs + timing table
#   volumeoptics-benchmark      this mapper against vtkFixedPointVolumeRayCastMapper:
#                               time and error against a converged reference
#   volumeoptics-compare        slices, iso-surfaces and DVR side by side (Comparison/)
#   volumeoptics-scattering     the six optical models on the CT head and a cloud (docs/scattering.md)
#   volumeoptics-render         command-line renderer for any volume VTK reads
#                               (docs/render-tool.md)
#   volumeoptics-interactive-timing  progressive levels, level of detail, window path
#                               (docs/progressive.md)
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
# Samples per second inside the integrator (window-free ray caster), docs/benchmark.md.
add_executable(volumeoptics-kernel-speed Benchmark/KernelSpeed.cxx)
target_link_libraries(volumeoptics-kernel-speed PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)
# 1 against 2 threads, frame by frame, in a window (docs/benchmark.md, "Thread scaling").
add_executable(volumeoptics-thread-scaling Benchmark/ThreadScaling.cxx)
target_link_libraries(volumeoptics-thread-scaling PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)

add_executable(volumeoptics-scattering Scattering/Scattering.cxx)
target_link_libraries(volumeoptics-scattering PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)
target_compile_definitions(volumeoptics-scattering PRIVATE
  "VOLUMEOPTICS_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

# Register the OpenGL2 / VolumeOpenGL2 object factory overrides (render window, volume
# mappers' OpenGL helpers) in the executables.
vtk_module_autoinit(
  TARGETS volumeoptics-render-models volumeoptics-benchmark volumeoptics-scattering
          volumeoptics-kernel-speed volumeoptics-thread-scaling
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
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics VolumeOpticsKernel)
vtk_module_autoinit(TARGETS volumeoptics-effect-plan-study
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)

# The analytic quadrature against the midpoint rule, time and error (docs/analytic.md);
# kernel only, so that it also builds against an earlier kernel for before/after figures.
add_executable(volumeoptics-analytic-benchmark AnalyticBenchmark/AnalyticBenchmark.cxx)
target_link_libraries(volumeoptics-analytic-benchmark PRIVATE VolumeOpticsKernel)

# Progressive refinement, level of detail and the window path's cost (docs/progressive.md).
add_executable(volumeoptics-interactive-timing Interactive/InteractiveTiming.cxx)
target_link_libraries(volumeoptics-interactive-timing PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics)
vtk_module_autoinit(
  TARGETS volumeoptics-interactive-timing
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::RenderingVolume
          VTK::RenderingCore VTK::IOImage)
