# volumeoptics-levoy-benchmark: vtkLevoyClassifier against the same opacity from stock VTK
# filters, in the same run (results in docs/levoy.md). Built from Examples/CMakeLists.txt
# (add_subdirectory(LevoyBenchmark)), or on its own against an installed VolumeOptics:
#   cmake -S Examples/LevoyBenchmark -B build-levoy-bench \
#     -DVolumeOptics_DIR=<prefix>/lib/cmake/VolumeOptics -DVTK_DIR=<VTK's cmake dir>
cmake_minimum_required(VERSION 3.16)
if (NOT TARGET VolumeOptics::VolumeOptics)
  project(VolumeOpticsLevoyBenchmark LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif ()
  find_package(VolumeOptics REQUIRED)
endif ()

# The stock filters: vtkImageGradient (ImagingGeneral), vtkImageMagnitude and
# vtkImageMathematics (ImagingMath), vtkImageShiftScale and vtkImageThreshold
# (ImagingCore), vtkArrayCalculator (FiltersCore). The CT head loader needs IOImage and
# RenderingCore.
find_package(VTK COMPONENTS CommonCore CommonDataModel ImagingCore ImagingGeneral
  ImagingMath FiltersCore OPTIONAL_COMPONENTS IOImage RenderingCore)
foreach (_levoy_module IN ITEMS CommonCore CommonDataModel ImagingCore ImagingGeneral ImagingMath FiltersCore)
  if (NOT TARGET "VTK::${_levoy_module}")
    message(WARNING "volumeoptics-levoy-benchmark needs VTK::${_levoy_module}; not building it.")
    return ()
  endif ()
endforeach ()

add_executable(volumeoptics-levoy-benchmark LevoyBenchmark.cxx)
target_link_libraries(volumeoptics-levoy-benchmark PRIVATE VolumeOptics::VolumeOptics
  VTK::CommonCore VTK::CommonDataModel VTK::ImagingCore VTK::ImagingGeneral VTK::ImagingMath
  VTK::FiltersCore)

# The CT head comes through Examples/Common's loader: its library when the examples build
# it, else its source compiled here.
set(_levoy_common "${CMAKE_CURRENT_SOURCE_DIR}/../Common")
if (TARGET VolumeOpticsExamplesCommon)
  target_link_libraries(volumeoptics-levoy-benchmark PRIVATE VolumeOpticsExamplesCommon)
  target_compile_definitions(volumeoptics-levoy-benchmark PRIVATE VOLUMEOPTICS_LEVOY_HAVE_CTHEAD)
elseif (EXISTS "${_levoy_common}/CTHeadScene.cxx" AND TARGET VTK::IOImage AND TARGET VTK::RenderingCore)
  target_sources(volumeoptics-levoy-benchmark PRIVATE "${_levoy_common}/CTHeadScene.cxx")
  target_include_directories(volumeoptics-levoy-benchmark PRIVATE "${_levoy_common}")
  get_filename_component(_levoy_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
  target_compile_definitions(volumeoptics-levoy-benchmark PRIVATE VOLUMEOPTICS_LEVOY_HAVE_CTHEAD
    "VOLUMEOPTICS_SOURCE_DIR=\"${_levoy_root}\"")
  target_link_libraries(volumeoptics-levoy-benchmark PRIVATE VTK::IOImage VTK::RenderingCore)
else ()
  message(STATUS "volumeoptics-levoy-benchmark: no CT head loader (Examples/Common); synthetic volume only")
endif ()
