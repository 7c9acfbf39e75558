#!/usr/bin/env bash
# Screenshots of the ParaView GUI with the "Optical Model Volume" representation, for
# docs/paraview.md: the Qt GUI runs on a private Xvfb display, gui_scene.py sets up the
# scene, and capture_x_screen.py grabs the screen.
# Usage: docs/paraview/make_screenshots.sh PLUGIN   (writes docs/paraview/*.png)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
plugin="$(realpath "$1")"
display=":$((50 + RANDOM % 400))"
Xvfb "$display" -screen 0 1100x1600x24 -nolisten tcp &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
sleep 2
shot() { # model, output file
  DISPLAY="$display" VOLUMEOPTICS_PLUGIN="$plugin" VOLUMEOPTICS_MODEL="$1" \
    paraview -geometry 1100x1600+0+0 --dr --script="$here/gui_scene.py" > /dev/null 2>&1 &
  local gui=$!
  sleep "${VOLUMEOPTICS_GUI_WAIT:-60}" # start-up, plugin, first render (software GL)
  DISPLAY="$display" python3 "$here/capture_x_screen.py" "$2"
  kill "$gui" 2>/dev/null || true
  wait "$gui" 2>/dev/null || true
}
shot "Emission and Absorption" "$here/gui-emission-absorption.png"
shot "Absorption Only" "$here/gui-absorption-only.png"
shot "Auto" "$here/gui-auto-plan.png"
