#!/usr/bin/env bash
# The window-free tests under AddressSanitizer + UndefinedBehaviorSanitizer (including
# float-cast-overflow), in build-sanitize/ (or $SANITIZE_BUILD_DIR); any report fails.
# Only this project's code is instrumented (CMake option VOLUMEOPTICS_SANITIZE); VTK is
# used as installed. Covered: the kernel suite (twice: as is, and on the scalar path,
# since ASan does not see the AVX2 gathers' loads), and the VTK suites that need no window
# (ray caster, adapter, Levoy filters, OpenDX reader, tornado source, progressive ray caster). The mapper tests are left out: they render through Mesa
# in an X window, and Mesa is not instrumented. Extra arguments go to the configure step.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SANITIZE_BUILD_DIR:-$root/build-sanitize}"
# RelWithDebInfo: optimised like the shipped build (the kernel's inlining is where index
# arithmetic happens), with line numbers in the reports.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVOLUMEOPTICS_SANITIZE=ON \
  -DVOLUMEOPTICS_BUILD_EXAMPLES=OFF -DPython3_EXECUTABLE=/usr/bin/python3 "$@"
# Only the two test binaries (not the plugin, the Python tests or the install test).
cmake --build "$build" -j "$(nproc)" --target volumeoptics-kernel-tests volumeoptics-vtk-tests
# Leak detection stays on (ASan's default): the window-free VTK tests leak nothing, so
# detect_leaks=0 is not needed. No X display is needed either.
export ASAN_OPTIONS="abort_on_error=0:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
# abort_on_error: UBSan then raises SIGABRT, on which the random-scene test prints its scene.
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:abort_on_error=1"
# Small enough to keep the run to minutes under the sanitizers' slowdown, large enough
# to reach every generator branch (see Testing/Kernel/TestRandomScenes.cxx).
export VOLUMEOPTICS_RANDOM_SCENES="${VOLUMEOPTICS_RANDOM_SCENES:-400}"
cd "$build"
window_free='^(kernel\.|vtk\.(RayCaster|RayCasterBadInput|LevoyClassifier|LevoyFilters|LevoyShader|VtkAdapter|OpenDXReader|TornadoSource|ProgressiveRayCaster)\.|vtk\.STDThreadBackend\.RayCaster)'
# Both runs always run; the exit status is the first failure's.
status=0
echo "test-sanitizers: kernel suite on the scalar path (VOLUMEOPTICS_TEST_SIMD=0)"
VOLUMEOPTICS_TEST_SIMD=0 ctest --output-on-failure -j "$(nproc)" -L kernel || status=$?
echo "test-sanitizers: kernel suite and window-free VTK suites"
ctest --output-on-failure -j "$(nproc)" -R "$window_free" || { [ "$status" -ne 0 ] || status=$?; }
exit "$status"
