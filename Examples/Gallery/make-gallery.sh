#!/usr/bin/env bash
# Renders the gallery (docs/gallery.md): every scene of volumeoptics-compare
# (--list-scenes) in the comparison layout, one PNG each, and a timing log.
#
#   bash Examples/Gallery/make-gallery.sh [OUTDIR] [WxH]
#
# OUTDIR defaults to <repo>/output/gallery (docs/gallery/ holds the committed run);
# the data directory is $VOLUMEOPTICS_DATA_DIR, else <repo>/data (scripts/fetch-data.sh
# fills it). Needs a build (scripts/build.sh, or $BUILD_DIR) and runs under xvfb-run
# unless DISPLAY is set. A scene whose data are missing is reported and skipped.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${BUILD_DIR:-$root/build}"
out="${1:-$root/output/gallery}"
size="${2:-1600x1200}"
data="${VOLUMEOPTICS_DATA_DIR:-$root/data}"
compare="$build/bin/volumeoptics-compare"
[[ -x "$compare" ]] || { echo "make-gallery.sh: $compare not built (scripts/build.sh)" >&2; exit 1; }
mkdir -p "$out"
run() {
  if [[ -n "${DISPLAY:-}" ]]; then "$@"; else xvfb-run -a -s "-screen 0 1024x768x24 -noreset" "$@"; fi
}
# CPU seconds (user + system) of all finished child processes so far, from bash's `times`
# run in this shell (a subshell would count its own children only), into variable $1:
# unlike the wall-clock time, it hardly depends on what else the machine runs.
times_file="$(mktemp)"
trap 'rm -f "$times_file"' EXIT
child_cpu() {
  times >"$times_file"
  printf -v "$1" '%s' "$(tail -n 1 "$times_file" | awk '{ s = 0
    for (i = 1; i <= NF; ++i) { split($i, p, "m"); s += p[1] * 60 + p[2] }
    printf "%.1f", s }')"
}
log="$out/gallery-timings.md"
printf '| scene | exit code | wall-clock s | CPU s |\n|---|---:|---:|---:|\n' >"$log"
status=0
start=$(date +%s)
while IFS=$'\t' read -r scene title files; do
  t0=$(date +%s.%N)
  child_cpu c0
  rc=0
  run "$compare" --scene "$scene" --data "$data" --size "$size" --out "$out/$scene.png" \
    >"$out/$scene.txt" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  seconds=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
  child_cpu c1
  cpu=$(awk -v a="$c0" -v b="$c1" 'BEGIN { printf "%.1f", b - a }')
  case $rc in
    0) echo "make-gallery.sh: $scene ($title): $out/$scene.png, ${seconds} s (${cpu} s CPU)" ;;
    4) echo "make-gallery.sh: $scene: skipped, data missing ($files; run scripts/fetch-data.sh)" ;;
    *) echo "make-gallery.sh: $scene FAILED (exit $rc), see $out/$scene.txt"; status=1 ;;
  esac
  echo "| $scene | $rc | $seconds | $cpu |" >>"$log"
done < <("$compare" --list-scenes)
child_cpu total_cpu
echo "make-gallery.sh: all scenes in $(( $(date +%s) - start )) s, $total_cpu s CPU; times in $log"
exit "$status"
