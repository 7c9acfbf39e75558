find_package(GTest REQUIRED)
include(GoogleTest)

# Kernel tests: no VTK, no window.
add_executable(volumeoptics-kernel-tests
  Kernel/TestClosedForms.cxx
  Kernel/TestCompositing.cxx
  Kernel/TestGeometry.cxx)
target_link_libraries(volumeoptics-kernel-tests PRIVATE VolumeOpticsKernel GTest::gtest_main)
target_include_directories(volumeoptics-kernel-tests PRIVATE Kernel)
gtest_discover_tests(volumeoptics-kernel-tests
  TEST_PREFIX "kernel."
  PROPERTIES LABELS kernel
  DISCOVERY_MODE PRE_TEST)
