#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what it needs, fetches the real
# data, builds, and renders the CT head with every optical model, writing images to
# output/ and printing the timing table.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
BUILD_DIR="$build" "$root/scripts/build.sh"
mkdir -p "$root/output"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" \
  "$build/bin/volumeoptics-render-models" "$root/data" "$root/output"
