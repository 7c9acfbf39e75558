# The VTK-free kernel: compiled once as position-independent objects that go both into
# the VTK module library and into a static library for the window-free kernel tests.
set(volumeoptics_kernel_sources
  src/BatchAvx2.cxx
  src/EffectPlan.cxx
  src/Gradient.cxx
  src/Levoy.cxx
  src/Math.cxx
  src/Ray.cxx
  src/Render.cxx
  src/TransferFunction.cxx
  src/Volume.cxx)
add_library(VolumeOpticsKernelObjects OBJECT ${volumeoptics_kernel_sources})
set_target_properties(VolumeOpticsKernelObjects PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_VISIBILITY_PRESET hidden)
# No fused multiply-adds from contraction: the AVX2 batch path reproduces the scalar path
# bit for bit (src/Batch.h), whatever -march a user adds.
if (CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(VolumeOpticsKernelObjects PRIVATE -ffp-contract=off)
endif ()
target_include_directories(VolumeOpticsKernelObjects PUBLIC
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>")

add_library(VolumeOpticsKernel STATIC $<TARGET_OBJECTS:VolumeOpticsKernelObjects>)
target_include_directories(VolumeOpticsKernel PUBLIC
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>")
find_package(Threads REQUIRED)
target_link_libraries(VolumeOpticsKernel PUBLIC Threads::Threads)
