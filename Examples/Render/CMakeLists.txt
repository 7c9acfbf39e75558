# volumeoptics-render: a command-line renderer for any volume VTK reads
# (docs/render-tool.md). Parsing, readers and Run() are a library for the tests.
set(volumeoptics_render_vtk_modules VTK::IOXML VTK::IOXMLParser VTK::jsoncpp VTK::IOImage
  VTK::CommonTransforms)
foreach (_module IN LISTS volumeoptics_render_vtk_modules)
  if (NOT TARGET "${_module}")
    message(WARNING "volumeoptics-render needs ${_module}; not building it.")
    return ()
  endif ()
endforeach ()

add_library(VolumeOpticsRenderTool STATIC
  RenderTool.h RenderTool.cxx RenderToolOptions.cxx TransferFunctionFiles.cxx
  CameraFile.cxx VolumeInput.cxx)
target_include_directories(VolumeOpticsRenderTool PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_definitions(VolumeOpticsRenderTool PRIVATE
  "VOLUMEOPTICS_RENDER_VERSION=\"${PROJECT_VERSION}\"")
target_link_libraries(VolumeOpticsRenderTool PUBLIC
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics ${volumeoptics_render_vtk_modules})

add_executable(volumeoptics-render main.cxx)
target_link_libraries(volumeoptics-render PRIVATE VolumeOpticsRenderTool)

# Writes the tests' small volumes at test time (nothing large is committed).
add_executable(volumeoptics-render-make-test-volume MakeTestVolume.cxx)
target_link_libraries(volumeoptics-render-make-test-volume PRIVATE
  VTK::CommonDataModel VTK::IOXML VTK::IOImage)

set(volumeoptics_render_targets VolumeOpticsRenderTool volumeoptics-render)

if (VOLUMEOPTICS_BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(volumeoptics-render-tests TestRenderTool.cxx)
  target_link_libraries(volumeoptics-render-tests PRIVATE VolumeOpticsRenderTool GTest::gtest_main)
  list(APPEND volumeoptics_render_targets volumeoptics-render-tests)
  set(_data "${CMAKE_CURRENT_BINARY_DIR}/test-data")
  # The in-process tests (parsers, exit codes, fuzz, renders) read the generated volumes.
  add_test(NAME render.make-test-volume COMMAND volumeoptics-render-make-test-volume "${_data}")
  set_tests_properties(render.make-test-volume PROPERTIES FIXTURES_SETUP render_data LABELS render)
  gtest_discover_tests(volumeoptics-render-tests
    TEST_PREFIX "render."
    PROPERTIES LABELS render FIXTURES_REQUIRED render_data TIMEOUT 60
      ENVIRONMENT "VOLUMEOPTICS_RENDER_TEST_DATA=${_data}"
    DISCOVERY_MODE PRE_TEST)
  # The program itself, as a shell runs it: exit codes and the files it writes.
  add_test(NAME render.program
    COMMAND "${CMAKE_COMMAND}" "-DTOOL=$<TARGET_FILE:volumeoptics-render>" "-DDATA=${_data}"
      -P "${CMAKE_CURRENT_SOURCE_DIR}/TestProgram.cmake")
  set_tests_properties(render.program PROPERTIES LABELS render FIXTURES_REQUIRED render_data
    TIMEOUT 60)
endif ()

vtk_module_autoinit(
  TARGETS ${volumeoptics_render_targets}
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::RenderingVolume
          VTK::RenderingCore VTK::IOImage VTK::IOXML)
