#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what it needs, runs the
# window-free tests under AddressSanitizer + UndefinedBehaviorSanitizer in build-sanitize/
# (scripts/test-sanitizers.sh), then builds and runs every test through CTest under Xvfb
# (VTK renders through Mesa llvmpipe). The exit status is non-zero if the sanitizer run or
# the suite failed.
# -noreset: Xvfb otherwise resets when its last client disconnects, and a window opened
# during the reset fails ("bad X server connection"); ParaView opens and closes a probe
# window before each view.
# VOLUMEOPTICS_SKIP_SANITIZERS=1 skips the sanitizer run (a quick local check).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/install-deps.sh"
# The real data (pinned Debian packages, checked): the gallery's tests render it and are
# skipped without it, so a failed fetch (no archive reachable) only skips them.
"$root/scripts/fetch-data.sh" || echo "test.sh: scripts/fetch-data.sh failed; the tests that need real data will be skipped"
sanitizers=0
if [ "${VOLUMEOPTICS_SKIP_SANITIZERS:-0}" != 1 ]; then
  bash "$root/scripts/test-sanitizers.sh" || sanitizers=$?
  if [ "$sanitizers" -ne 0 ]; then
    echo "test.sh: the sanitizer run failed (exit $sanitizers, see above); running the normal suite"
  fi
fi
BUILD_DIR="$build" "$root/scripts/build.sh"
cd "$build"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" ctest --output-on-failure -j "$(nproc)"
exit "$sanitizers"
