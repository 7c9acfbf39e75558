# volumeoptics-classification-order-study: Levoy's classify-then-interpolate order
# (vtkLevoyClassifier -> vtkLevoyShader -> RGBA volume) against interpolate-then-classify
# (the scalar volume through a 1-D transfer function), on an analytic sphere and the CT
# head: images, error against converged references, time (issue 3;
# docs/classification-order.md). Entered from Examples/CMakeLists.txt, after the shared
# scene library VolumeOpticsExamplesCommon. The ray caster needs no window.
if (NOT TARGET VolumeOpticsExamplesCommon)
  message(WARNING "volumeoptics-classification-order-study needs Examples/Common; not building it.")
  return ()
endif ()

add_executable(volumeoptics-classification-order-study ClassificationOrderStudy.cxx)
target_link_libraries(volumeoptics-classification-order-study PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics
  VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::CommonMath
  VTK::IOImage VTK::RenderingCore)
vtk_module_autoinit(
  TARGETS volumeoptics-classification-order-study
  MODULES VTK::RenderingCore VTK::IOImage)
