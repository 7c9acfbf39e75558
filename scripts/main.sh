#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what it needs, fetches the real
# data, builds, renders the CT head with every optical model (images in output/, a
# timing table), and runs the short accuracy-vs-time study against VTK's own mappers
# (CSV, plots and a table in output/accuracy/).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
BUILD_DIR="$build" "$root/scripts/build.sh"
mkdir -p "$root/output"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" \
  "$build/bin/volumeoptics-render-models" "$root/data" "$root/output"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" \
  "$build/bin/volumeoptics-accuracy-study" --short --data "$root/data" --out "$root/output/accuracy"
