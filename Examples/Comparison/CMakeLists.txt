# volumeoptics-compare: slices (vtkImageSlice, scalar clipping), iso-surfaces
# (vtkFlyingEdges3D) and this module's DVR side by side with one shared camera, plus the
# TF contrast and every optical model (issue 13; docs/comparison.md). Entered from
# Examples/CMakeLists.txt after the shared scene library VolumeOpticsExamplesCommon.
if (NOT TARGET VolumeOpticsExamplesCommon)
  message(WARNING "volumeoptics-compare needs Examples/Common; not building it.")
  return ()
endif ()
# Beyond the examples' modules: the outline and the contour filter, the text labels, the
# interactor style, and the gallery scenes' readers (vtkMRCReader is in IOImage).
find_package(VTK QUIET COMPONENTS FiltersCore FiltersModeling FiltersSources
  InteractionStyle RenderingFreeType IONetCDF)
set(volumeoptics_compare_vtk_modules
  VTK::FiltersCore VTK::FiltersModeling VTK::FiltersSources VTK::InteractionStyle
  VTK::RenderingFreeType VTK::IONetCDF)
foreach (_module IN LISTS volumeoptics_compare_vtk_modules)
  if (NOT TARGET "${_module}")
    message(WARNING "volumeoptics-compare needs ${_module}; not building it.")
    return ()
  endif ()
endforeach ()

add_executable(volumeoptics-compare Comparison.cxx ComparisonScenes.cxx ComparisonScenes.h)
target_link_libraries(volumeoptics-compare PRIVATE
  VolumeOpticsExamplesCommon VolumeOptics::VolumeOptics ${volumeoptics_compare_vtk_modules})
vtk_module_autoinit(
  TARGETS volumeoptics-compare
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::RenderingVolume
          VTK::RenderingCore VTK::RenderingFreeType VTK::InteractionStyle VTK::IOImage)

# The comparison on the analytic volume at a small size, with the program's own checks
# of the written PNG (exit code 3 on a failed check). Runs under Xvfb like the suite.
if (VOLUMEOPTICS_BUILD_TESTING)
  add_test(NAME examples.comparison.synthetic
    COMMAND volumeoptics-compare --synthetic 32 --size 640x480 --check
      --out "${CMAKE_CURRENT_BINARY_DIR}/comparison-synthetic.png")
  set_tests_properties(examples.comparison.synthetic PROPERTIES LABELS examples TIMEOUT 300)
  # A bad option value is named with its valid range (the exit code, 2, is in --help).
  add_test(NAME examples.comparison.bad_size
    COMMAND volumeoptics-compare --synthetic 16 --size 12by3)
  set_tests_properties(examples.comparison.bad_size PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "error: --size 12by3 is not WxH with 120 <= W <= 8192")
  # The gallery's scenes (docs/gallery.md) on the fetched data, small: each renders
  # headless and no view is empty. Without the data (scripts/fetch-data.sh) the program
  # exits with 4 and a message naming the missing file, and CTest reports the test as
  # skipped. The data directory is VOLUMEOPTICS_DATA_DIR at test time, else <repo>/data.
  foreach (_scene IN ITEMS ct-head-levoy mri-head electron-density cloud-water
      ocean-temperature tornado)
    add_test(NAME examples.gallery.${_scene}
      COMMAND volumeoptics-compare --scene ${_scene} --size 480x360 --check-nonempty
        --out "${CMAKE_CURRENT_BINARY_DIR}/gallery-${_scene}.png")
    set_tests_properties(examples.gallery.${_scene} PROPERTIES LABELS "examples;gallery"
      SKIP_RETURN_CODE 4 TIMEOUT 300)
  endforeach ()
  add_test(NAME examples.comparison.unknown_scene
    COMMAND volumeoptics-compare --scene moon)
  set_tests_properties(examples.comparison.unknown_scene PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "error: --scene moon is not a scene; the scenes are: ct-head ")
endif ()
