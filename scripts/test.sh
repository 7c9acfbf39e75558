#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what it needs, builds,
# and runs every test through CTest under Xvfb (VTK renders through Mesa llvmpipe).
# -noreset: Xvfb otherwise resets when its last client disconnects, and a window opened
# during the reset fails ("bad X server connection"); ParaView opens and closes a probe
# window before each view.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/install-deps.sh"
BUILD_DIR="$build" "$root/scripts/build.sh"
cd "$build"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" ctest --output-on-failure -j "$(nproc)"
