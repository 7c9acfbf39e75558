#!/usr/bin/env bash
# Installs the build tree into a scratch prefix, then configures, builds and runs a
# downstream project that only does find_package(VolumeOptics).
set -euo pipefail
build="$1"; source_dir="$2"; scratch="$3"; vtk_dir="$4"
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" > "$scratch.install.log" 2>&1 || { cat "$scratch.install.log"; exit 1; }
cmake -S "$source_dir" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$scratch/prefix" -DVTK_DIR="$vtk_dir"
cmake --build "$scratch/build"
LD_LIBRARY_PATH="$scratch/prefix/lib:${LD_LIBRARY_PATH:-}" "$scratch/build/downstream"
