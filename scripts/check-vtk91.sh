#!/usr/bin/env bash
# Builds the module, its tests and its examples against Debian 12's own VTK 9.1
# (libvtk9-dev, plugin off) and runs the test suite; with --benchmark it also runs
# volumeoptics-benchmark there, so both mappers come from Debian's release VTK build; with
# --accuracy-study it builds only volumeoptics-accuracy-study and runs it there instead
# (docs/accuracy.md, "VTK 9.1"), its output copied back.
#
# libvtk9-dev cannot be installed beside paraview-dev, so this happens in a Debian 12
# chroot made with debootstrap from this machine's own apt sources (root needed; about
# 2 GB and 5 minutes the first time, kept for the next run). The committed tree (HEAD)
# is what gets built. Not part of .ci/run.
#
#   scripts/check-vtk91.sh [--benchmark | --accuracy-study] [--no-tests] [-- program options]
#     chroot in $VOLUMEOPTICS_VTK91_ROOT (default /var/tmp/volumeoptics-vtk91); the CT
#     head from $VOLUMEOPTICS_DATA_DIR (default <repo>/data); options after -- go to
#     volumeoptics-benchmark (default --frames 21) or to volumeoptics-accuracy-study
#     (default --parts ea,auto; its --out is the chroot's /src/output/accuracy, copied to
#     $VOLUMEOPTICS_VTK91_STUDY_OUT, default <repo>/output/accuracy-vtk91); --no-tests
#     skips the test suite.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
root="${VOLUMEOPTICS_VTK91_ROOT:-/var/tmp/volumeoptics-vtk91}"
data="${VOLUMEOPTICS_DATA_DIR:-$repo/data}"
benchmark=0
study=0
tests=1
while [ $# -gt 0 ]; do
  case $1 in
    --benchmark) benchmark=1 ;;
    --accuracy-study) study=1 ;;
    --no-tests) tests=0 ;;
    --) shift; break ;;
    *) echo "check-vtk91: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[ $((benchmark + study)) -le 1 ] || { echo "check-vtk91: --benchmark or --accuracy-study, not both" >&2; exit 2; }
benchmark_args="${*:---frames 21}"
study_args="${*:---parts ea,auto}"
study_out="${VOLUMEOPTICS_VTK91_STUDY_OUT:-$repo/output/accuracy-vtk91}"
# The tree is built in the chroot's $src: the study has its own, so that it and a
# benchmark run of another checkout do not remove each other's build.
src=/src
[ "$study" -eq 0 ] || src=/src-accuracy
[ "$(id -u)" -eq 0 ] || { echo "check-vtk91: needs root (debootstrap, chroot)" >&2; exit 1; }

# One run per chroot at a time: a run unmounts on exit what it mounted (/proc, /sys, /dev),
# which would pull them from under another run in the same chroot.
mkdir -p "$(dirname "$root")"
exec 9> "$root.lock"
flock -n 9 || { echo "check-vtk91: waiting for another run using $root" >&2; flock 9; }

packages="libvtk9-dev cmake g++ make libgtest-dev libbenchmark-dev xvfb xauth libgl1-mesa-dri"

if [ ! -x "$root/usr/bin/apt-get" ]; then # debootstrap done (the packages come below)
  command -v debootstrap > /dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap
  # The first Debian archive this machine's apt uses (deb822 or one-line sources).
  mirror="$(awk '/^URIs:/ { print $2; exit }' /etc/apt/sources.list.d/*.sources 2> /dev/null || true)"
  [ -n "$mirror" ] || mirror="$(awk '$1 == "deb" { print $2; exit }' /etc/apt/sources.list)"
  debootstrap --variant=minbase bookworm "$root" "$mirror"
fi

mounted=()
cleanup() {
  # A process of the chroot may still hold /dev for a moment: detach lazily then.
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    umount -R "${mounted[i]}" 2> /dev/null || umount -R -l "${mounted[i]}" 2> /dev/null || true
  done
}
trap cleanup EXIT
for m in proc sys dev; do
  if ! mountpoint -q "$root/$m"; then
    case $m in
      proc) mount -t proc proc "$root/proc" ;;
      sys) mount -t sysfs sys "$root/sys" ;;
      dev) mount --rbind /dev "$root/dev" ;;
    esac
    mounted+=("$root/$m")
  fi
done
cp /etc/resolv.conf "$root/etc/resolv.conf"
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root bash -c "$1"; }

# shellcheck disable=SC2086
in_root "dpkg-query -W $packages > /dev/null 2>&1 || { apt-get update -q &&
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $packages; }"

if [ "$study" -eq 1 ] && [ -d "$root$src/build" ]; then
  # The study keeps its build: only the files that changed are copied (and get a new time),
  # so only they are rebuilt (git archive gives every file the commit's time).
  fresh="$root$src.new"
  rm -rf "$fresh"
  mkdir -p "$fresh"
  git -C "$repo" archive HEAD | tar -x -C "$fresh"
  (cd "$fresh" && find . -type f) | while read -r f; do
    cmp -s "$fresh/$f" "$root$src/$f" || { mkdir -p "$(dirname "$root$src/$f")" && cp "$fresh/$f" "$root$src/$f"; }
  done
  rm -rf "$fresh"
else
  rm -rf "$root$src"
  mkdir -p "$root$src"
  git -C "$repo" archive HEAD | tar -x -C "$root$src"
fi
if [ -d "$data" ]; then
  rm -rf "$root$src/data"
  cp -rL "$data" "$root$src/data"
fi
echo "check-vtk91: building $(git -C "$repo" rev-parse --short HEAD) of $repo"

build_targets=""
[ "$study" -eq 0 ] || build_targets="--target volumeoptics-accuracy-study"
in_root "cmake -S $src -B $src/build -DCMAKE_BUILD_TYPE=Release -DVOLUMEOPTICS_BUILD_PLUGIN=OFF \
  -DVTK_DIR=/usr/lib/x86_64-linux-gnu/cmake/vtk-9.1 && cmake --build $src/build -j\$(nproc) $build_targets"
if [ "$tests" -eq 1 ] && [ "$study" -eq 0 ]; then
  in_root "cd $src/build && xvfb-run -a -s '-screen 0 1024x768x24 -noreset' ctest --output-on-failure -j\$(nproc)"
fi
if [ "$benchmark" -eq 1 ]; then
  in_root "xvfb-run -a -s '-screen 0 1024x768x24 -noreset' $src/build/bin/volumeoptics-benchmark \
    $benchmark_args --data $src/data"
fi
if [ "$study" -eq 1 ]; then
  in_root "xvfb-run -a -s '-screen 0 1024x768x24 -noreset' $src/build/bin/volumeoptics-accuracy-study \
    $study_args --data $src/data --out $src/output/accuracy"
  mkdir -p "$study_out"
  cp -r "$root$src/output/accuracy/." "$study_out/"
  echo "check-vtk91: the study's output is in $study_out"
fi
