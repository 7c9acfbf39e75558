#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what it needs, fetches the real
# data, builds, renders the CT head with every optical model (images in output/, a
# timing table), renders the comparison of slices, iso-surfaces and volume rendering
# (output/comparison.png and a timing table; docs/comparison.md), and runs the short
# accuracy-vs-time study against VTK's own mappers (CSV, plots and a table in
# output/accuracy/). With VOLUMEOPTICS_GALLERY=1 it also renders the gallery of the
# lecture's scenes (docs/gallery.md) into output/gallery/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
# Only the programs this job runs (the tests and the plugin are scripts/test.sh's).
# (the gallery, below, runs volumeoptics-compare too).
programs="volumeoptics-render-models volumeoptics-compare volumeoptics-accuracy-study"
BUILD_DIR="$build" VOLUMEOPTICS_BUILD_TARGETS="$programs" "$root/scripts/build.sh"
mkdir -p "$root/output"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" \
  "$build/bin/volumeoptics-render-models" "$root/data" "$root/output"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" \
  "$build/bin/volumeoptics-compare" --data "$root/data" --out "$root/output/comparison.png"
xvfb-run -a -s "-screen 0 1024x768x24 -noreset" \
  "$build/bin/volumeoptics-accuracy-study" --short --data "$root/data" --out "$root/output/accuracy"
# The gallery: 127 s of CPU (75 s wall-clock on the 2-core development machine,
# docs/gallery.md), so it is not in the default job, which must stay under 10 minutes.
if [ "${VOLUMEOPTICS_GALLERY:-0}" = 1 ]; then
  BUILD_DIR="$build" bash "$root/Examples/Gallery/make-gallery.sh" "$root/output/gallery"
fi
