# volumeoptics-accuracy-study: error against time for every traversal, quadrature, step,
# interpolation and early-termination setting, and VTK's two mappers, on an analytic scene,
# the CT head and the MRI head (issue 4; docs/accuracy.md). Entered from
# Examples/CMakeLists.txt, after the shared scene library VolumeOpticsExamplesCommon.
set(volumeoptics_accuracy_modules
  VTK::ChartsCore VTK::ViewsContext2D VTK::RenderingContext2D VTK::RenderingContextOpenGL2
  VTK::RenderingFreeType VTK::RenderingVolume VTK::RenderingVolumeOpenGL2 VTK::RenderingOpenGL2
  VTK::IOImage VTK::CommonDataModel)
foreach (_module IN LISTS volumeoptics_accuracy_modules)
  if (NOT TARGET "${_module}")
    message(WARNING "volumeoptics-accuracy-study needs ${_module}; not building it.")
    return ()
  endif ()
endforeach ()
if (NOT TARGET VolumeOpticsExamplesCommon)
  message(WARNING "volumeoptics-accuracy-study needs Examples/Common; not building it.")
  return ()
endif ()

add_executable(volumeoptics-accuracy-study
  AccuracyStudy.cxx
  StudyPlot.cxx StudyPlot.h
  ScatteringStudy.cxx ScatteringStudy.h
  StudyScenes.cxx StudyScenes.h)
target_link_libraries(volumeoptics-accuracy-study PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics ${volumeoptics_accuracy_modules})
# The OpenGL2 factory overrides (render window, volume mappers, the 2-D context device)
# and the FreeType text renderer of the charts.
vtk_module_autoinit(
  TARGETS volumeoptics-accuracy-study
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::RenderingContextOpenGL2
          VTK::RenderingFreeType VTK::RenderingVolume VTK::RenderingCore VTK::IOImage)

# Bad options are named (exit code 2, before any display or data is needed).
if (VOLUMEOPTICS_BUILD_TESTING)
  add_test(NAME examples.accuracy.unknown_part
    COMMAND volumeoptics-accuracy-study --parts ea,moon)
  set_tests_properties(examples.accuracy.unknown_part PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "error: --parts: 'moon' is not a part; the parts are: ea, auto, scattering")
  add_test(NAME examples.accuracy.bad_target
    COMMAND volumeoptics-accuracy-study --auto-targets 0.1,-1)
  set_tests_properties(examples.accuracy.bad_target PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "error: --auto-targets: '-1' is not a positive error")
endif ()
