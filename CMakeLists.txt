cmake_minimum_required(VERSION 3.16)

# As a VTK remote module, VTK's vtk_module_build enters this directory because the
# module's vtk.module is here; the module's own build rules live in Module/.
if (NOT CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  add_subdirectory(Module)
  return ()
endif ()

project(VolumeOptics VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()
option(BUILD_SHARED_LIBS "Build shared libraries" ON)
option(VOLUMEOPTICS_BUILD_TESTING "Build the test suite" ON)
option(VOLUMEOPTICS_BUILD_EXAMPLES "Build the examples and benchmarks" ON)
option(VOLUMEOPTICS_BUILD_PLUGIN "Build the ParaView plugin (needs ParaView's VTK)" ON)
option(VOLUMEOPTICS_SANITIZE
  "Build this project's targets with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if (VOLUMEOPTICS_SANITIZE)
  if (NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "VOLUMEOPTICS_SANITIZE needs GCC or Clang")
  endif ()
  # Directory-scoped, so only the targets defined below (module, kernel, tests, examples,
  # plugin) are instrumented; VTK and ParaView are imported, not rebuilt. GCC's
  # -fsanitize=undefined leaves out float-cast-overflow (a NaN or out-of-range float
  # converted to int, e.g. a table index): named here. No recovery: any report fails.
  set(volumeoptics_sanitize_flags
    -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  add_compile_options(${volumeoptics_sanitize_flags})
  add_link_options(${volumeoptics_sanitize_flags})
endif ()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")

set(volumeoptics_vtk_components
  CommonCore CommonDataModel CommonExecutionModel CommonMath CommonSystem
  RenderingCore RenderingVolume RenderingOpenGL2 glew)
# jsoncpp and IOXMLParser: the command-line renderer's TF and camera files. Requesting them
# here lets VTK's package find what they link to (Debian's VTK 9.1 uses the system JsonCpp).
set(volumeoptics_vtk_test_components
  CommonTransforms IOImage ImagingCore RenderingVolumeOpenGL2 InteractionStyle FiltersCore FiltersSources
  ChartsCore ViewsContext2D RenderingContextOpenGL2 IOXML IOXMLParser jsoncpp)

if (VOLUMEOPTICS_BUILD_PLUGIN)
  # ParaView's VTK, found through ParaView; pin the system Python so VTK::Python resolves.
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
  find_package(ParaView 5.11 REQUIRED COMPONENTS RemotingViews)
endif ()
find_package(VTK 9.1 REQUIRED COMPONENTS ${volumeoptics_vtk_components}
  OPTIONAL_COMPONENTS ${volumeoptics_vtk_test_components})
message(STATUS "VolumeOptics: VTK ${VTK_VERSION} from ${VTK_DIR}")

# vtk_module_build enters a module's directory at the same relative path under
# CMAKE_BINARY_DIR; for the vtk.module at the top of this repository that would be the
# top binary directory itself ("binary directory already used"). The standalone build
# therefore scans a copy of vtk.module placed in a build subdirectory whose
# CMakeLists.txt enters Module/ -- the same rules VTK's tree uses. See docs/build.md.
set(volumeoptics_module_entry "${CMAKE_BINARY_DIR}/VolumeOpticsModuleEntry")
configure_file(vtk.module "${volumeoptics_module_entry}/vtk.module" COPYONLY)
file(WRITE "${volumeoptics_module_entry}/CMakeLists.txt"
  "add_subdirectory(\"${CMAKE_SOURCE_DIR}/Module\" Module)\n")

vtk_module_scan(
  MODULE_FILES "${volumeoptics_module_entry}/vtk.module"
  REQUEST_MODULES VolumeOptics::VolumeOptics
  PROVIDES_MODULES volumeoptics_modules
  ENABLE_TESTS OFF)
vtk_module_build(
  MODULES ${volumeoptics_modules}
  INSTALL_EXPORT VolumeOptics
  PACKAGE VolumeOptics
  CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/VolumeOptics"
  HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/VolumeOptics"
  TEST_DIRECTORY_NAME NONE)

# The CMake package: find_package(VolumeOptics) then link VolumeOptics::VolumeOptics.
# vtk_module_build installs the targets (VolumeOptics-targets.cmake) and the module
# properties; this config file finds VTK and includes them.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/VolumeOpticsConfig.cmake.in
  "${CMAKE_BINARY_DIR}/VolumeOpticsConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/VolumeOptics")
write_basic_package_version_file("${CMAKE_BINARY_DIR}/VolumeOpticsConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/VolumeOpticsConfig.cmake"
  "${CMAKE_BINARY_DIR}/VolumeOpticsConfigVersion.cmake"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/VolumeOptics")

if (VOLUMEOPTICS_BUILD_TESTING)
  enable_testing()
  add_subdirectory(Testing)
endif ()
if (VOLUMEOPTICS_BUILD_EXAMPLES)
  add_subdirectory(Examples)
endif ()
if (VOLUMEOPTICS_BUILD_PLUGIN)
  add_subdirectory(Plugin)
endif ()
