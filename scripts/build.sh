#!/usr/bin/env bash
# Configures and builds VolumeOptics against ParaView's VTK in build/ (or $BUILD_DIR).
# Extra arguments go to the CMake configure step; VOLUMEOPTICS_BUILD_TARGETS limits what is
# built.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=/usr/bin/python3 "$@"
# VOLUMEOPTICS_BUILD_TARGETS (space-separated) builds only those targets (the main job).
targets=()
for t in ${VOLUMEOPTICS_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build" -j "$(nproc)" "${targets[@]}"
