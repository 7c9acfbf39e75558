#!/usr/bin/env bash
# Fetches the example volumes into data/ (or $1, or $VOLUMEOPTICS_DATA_DIR) from Debian
# packages at pinned versions, checking SHA-256 sums of the packages and of every file
# used. Idempotent: a file already present with the right checksum is not fetched again.
#
#   data/ct-head/matrix.dat    CT head (ProMED CT 0051, from InVesalius' Cranium.inv3):
#                              raw int16 little-endian, 256 x 256 x 108, x fastest,
#                              spacing 0.9570312 x 0.9570312 x 1.5 mm, Hounsfield units
#   data/ct-head/main.plist    its InVesalius header (shape, spacing, orientation)
#   data/mri-head/brainsmall.den
#                              MRI head (UNC SoftLab, VolPack's example): 62-byte header,
#                              then uint8 128 x 128 x 84, x fastest
# The gallery's further scenes (docs/gallery.md):
#   data/electron-density/1jzv.ccp4
#                              X-ray electron density map of PDB 1JZV (GridDataFormats'
#                              test file), CCP4 float32 96 x 76 x 70
#   data/storm/cloudwater.dx   severe-storm simulation's cloud water (OpenDX sample),
#                              big-endian binary float32 25 x 14 x 8
#   data/storm/watermolecule.dx
#                              water molecule electron density (OpenDX sample), ASCII
#   data/ocean/levitus_climatology.cdf
#                              Levitus ocean temperature/salinity climatology (Ferret's
#                              data sets), netCDF-3, 360 x 180 x 20, land = -1e10
#
# Packages (downloaded with `apt-get download`, never installed):
#   invesalius-examples 3.1.99998-4 (GPL-2), libvolpack1-dev 1.0b3-9 (BSD-3),
#   python3-griddataformats 1.0.1-1 (LGPL-3; PDB data public), dxsamples 4.4.0-5
#   (IBM Public License 1.0), ferret-datasets 7.6.0-5 (NOAA Ferret, permissive).
# If a package cannot be downloaded (offline machine), put its .deb into
# $VOLUMEOPTICS_DEB_DIR and run again; it is checked against the same checksum.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="${1:-${VOLUMEOPTICS_DATA_DIR:-$root/data}}"

CT_PKG=invesalius-examples
CT_VER=3.1.99998-4
CT_DEB_SHA=f2f14bdfef6dc3812eafc5013d133c6c18370aaab5666b78d54af2e7db432f97
CT_INV3_PATH=./usr/share/doc/invesalius-examples/examples/Cranium.inv3
CT_INV3_SHA=3b34f11f7c4f557f4c65cd6543c412a2f6ceb0cfecfd9c41184420e02d9b7e2a
CT_MATRIX_SHA=d87fd5e6aaf2c4fdf4f3fe28ee3335192fc2464ed8e9682fc78530cb837938da
CT_PLIST_SHA=0a729438bc2756e8534b9fdfc935f96fdaf8f06c750633a0b5ba195701b85867

MRI_PKG=libvolpack1-dev
MRI_VER=1.0b3-9
MRI_DEB_SHA=4a44a0b82e73bc9bcc9b1de70cb0ab8411b3fa2b48ddb11a0b1f5d326ed86c08
MRI_DEN_PATH=./usr/share/doc/libvolpack1-dev/examples/brainsmall.den
MRI_DEN_SHA=eebfa050a1775f556718c2c9716cb624bc2270392e82176b1ce4812b36d4f286

DENSITY_PKG=python3-griddataformats
DENSITY_VER=1.0.1-1
DENSITY_DEB_SHA=f73b38221edffb76b1868c48a2e8ded04582fdfe3fbe74d72d0bc0742b615a8a
DENSITY_PATH=./usr/lib/python3/dist-packages/gridData/tests/datafiles/1jzv.ccp4
DENSITY_SHA=0c8c43074ad5b9e4be76a5ddbfae72b6f6c39eb10fa7352600e0abb0c66c0314

DX_PKG=dxsamples
DX_VER=4.4.0-5
DX_DEB_SHA=be23657da3ea2ba39aca5806f4fd9a583f73264d5bb562dcc655be1b711631ca
DX_DIR=./usr/share/dx/samples/data
CLOUD_SHA=657d514bf638bd7c0943adf9a0cd53649f58ddeb66034e3772cfd449e551dca6
WATER_SHA=de92370ba0a520fd34acced1480f3bee9aafe3ac3370a2d3646e30ac9bda9a90

OCEAN_PKG=ferret-datasets
OCEAN_VER=7.6.0-5
OCEAN_DEB_SHA=e5770222647ebfe2ab77b845e07a7e05cb6fed7b12dec9ae287a1f8046031744
OCEAN_PATH=./usr/share/ferret-vis/data/levitus_climatology.cdf
OCEAN_SHA=6cf0c43e2b5b790a25547eb90194c0468ab508a40636c1e67b42e892c3b7596b

die() {
  echo "fetch-data.sh: error: $*" >&2
  exit 1
}

for tool in sha256sum tar dpkg-deb; do
  command -v "$tool" >/dev/null || die "'$tool' is required"
done

sha_ok() { # file expected-sha
  [[ -f "$1" ]] && [[ "$(sha256sum "$1" | cut -d' ' -f1)" == "$2" ]]
}

check() { # file expected-sha
  local got
  got="$(sha256sum "$1" | cut -d' ' -f1)"
  [[ "$got" == "$2" ]] || die "checksum mismatch for $1: got $got, expected $2"
}

tmp=""
cleanup() { if [[ -n "$tmp" ]]; then rm -rf "$tmp"; fi; }
trap cleanup EXIT
workdir() {
  if [[ -z "$tmp" ]]; then
    tmp="$(mktemp -d)"
    # apt-get download drops privileges to _apt when run as root; let it write here.
    if [[ $EUID -eq 0 ]] && getent passwd _apt >/dev/null; then
      chown _apt "$tmp" 2>/dev/null || chmod 0777 "$tmp"
    fi
  fi
}

# fetch_deb package version sha -> prints the path of the verified .deb
fetch_deb() {
  local pkg="$1" ver="$2" sha="$3" deb
  workdir
  local name="${pkg}_${ver}_"
  if [[ -n "${VOLUMEOPTICS_DEB_DIR:-}" ]]; then
    for deb in "$VOLUMEOPTICS_DEB_DIR/$name"*.deb; do
      if sha_ok "$deb" "$sha"; then
        echo "$deb"
        return
      fi
    done
  fi
  command -v apt-get >/dev/null || die "apt-get is required to download $pkg=$ver"
  echo "fetch-data.sh: downloading $pkg=$ver" >&2
  (cd "$tmp" && apt-get download -q "$pkg=$ver" >&2) ||
    die "could not download $pkg=$ver (is the Debian 12 'main' archive in the apt sources, and apt-get update done?); or put its .deb into \$VOLUMEOPTICS_DEB_DIR"
  deb="$(find "$tmp" -maxdepth 1 -name "$name*.deb" | head -n 1)"
  [[ -n "$deb" ]] || die "apt-get download produced no .deb for $pkg=$ver"
  check "$deb" "$sha"
  echo "$deb"
}

# extract_from_deb deb path-in-package destination-file
extract_from_deb() {
  local deb="$1" path="$2" dest="$3" out="$tmp/extract"
  rm -rf "$out" && mkdir -p "$out"
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$out" "$path" || die "$path not found in $deb"
  mv "$out/$path" "$dest"
}

# --- CT head --------------------------------------------------------------------------
ct="$data/ct-head"
if sha_ok "$ct/matrix.dat" "$CT_MATRIX_SHA" && sha_ok "$ct/main.plist" "$CT_PLIST_SHA"; then
  echo "fetch-data.sh: $ct/matrix.dat present, checksum OK"
else
  mkdir -p "$ct"
  deb="$(fetch_deb "$CT_PKG" "$CT_VER" "$CT_DEB_SHA")"
  extract_from_deb "$deb" "$CT_INV3_PATH" "$tmp/Cranium.inv3"
  check "$tmp/Cranium.inv3" "$CT_INV3_SHA"
  # An .inv3 is a gzip tar with one top directory holding matrix.dat and the plists.
  mkdir -p "$tmp/inv3"
  tar -xzf "$tmp/Cranium.inv3" -C "$tmp/inv3" --strip-components=1 --wildcards \
    '*/matrix.dat' '*/main.plist'
  check "$tmp/inv3/matrix.dat" "$CT_MATRIX_SHA"
  check "$tmp/inv3/main.plist" "$CT_PLIST_SHA"
  chmod 0644 "$tmp/inv3/matrix.dat" "$tmp/inv3/main.plist"
  mv "$tmp/inv3/matrix.dat" "$tmp/inv3/main.plist" "$ct/"
  echo "fetch-data.sh: wrote $ct/matrix.dat"
fi
# Confirm the layout the examples assume from the header (the checksum pins it too).
if command -v python3 >/dev/null; then
  python3 - "$ct/main.plist" <<'EOF'
import plistlib, sys
d = plistlib.load(open(sys.argv[1], "rb"))
m = d["matrix"]
assert m["dtype"] == "int16" and m["shape"] == [108, 256, 256], m
assert [round(s, 7) for s in d["spacing"]] == [0.9570312, 0.9570312, 1.5], d["spacing"]
assert d["orientation"] == 1, d["orientation"]  # InVesalius: 1 = axial slices
print("fetch-data.sh: main.plist: %s, %s %s (z, y, x), spacing %s mm, axial"
      % (d["name"], m["dtype"], m["shape"], d["spacing"]))
EOF
fi

# --- MRI head -------------------------------------------------------------------------
mri="$data/mri-head"
if sha_ok "$mri/brainsmall.den" "$MRI_DEN_SHA"; then
  echo "fetch-data.sh: $mri/brainsmall.den present, checksum OK"
else
  mkdir -p "$mri"
  deb="$(fetch_deb "$MRI_PKG" "$MRI_VER" "$MRI_DEB_SHA")"
  extract_from_deb "$deb" "$MRI_DEN_PATH" "$tmp/brainsmall.den"
  check "$tmp/brainsmall.den" "$MRI_DEN_SHA"
  mv "$tmp/brainsmall.den" "$mri/"
  echo "fetch-data.sh: wrote $mri/brainsmall.den"
fi

# --- The gallery's files: one .deb each, every file checked ------------------------------
# fetch_files package version deb-sha dir (path-in-package sha destination-name)...
fetch_files() {
  local pkg="$1" ver="$2" debsha="$3" dir="$4" all=1 deb="" path sha name
  shift 4
  local args=("$@") i
  for ((i = 0; i < ${#args[@]}; i += 3)); do
    sha_ok "$dir/${args[i + 2]}" "${args[i + 1]}" || all=0
  done
  if [[ $all == 1 ]]; then
    echo "fetch-data.sh: $pkg files present in $dir, checksums OK"
    return
  fi
  mkdir -p "$dir"
  deb="$(fetch_deb "$pkg" "$ver" "$debsha")"
  for ((i = 0; i < ${#args[@]}; i += 3)); do
    path="${args[i]}" sha="${args[i + 1]}" name="${args[i + 2]}"
    extract_from_deb "$deb" "$path" "$tmp/$name"
    check "$tmp/$name" "$sha"
    chmod 0644 "$tmp/$name"
    mv "$tmp/$name" "$dir/$name"
    echo "fetch-data.sh: wrote $dir/$name"
  done
}

fetch_files "$DENSITY_PKG" "$DENSITY_VER" "$DENSITY_DEB_SHA" "$data/electron-density" \
  "$DENSITY_PATH" "$DENSITY_SHA" 1jzv.ccp4
fetch_files "$DX_PKG" "$DX_VER" "$DX_DEB_SHA" "$data/storm" \
  "$DX_DIR/cloudwater.dx" "$CLOUD_SHA" cloudwater.dx \
  "$DX_DIR/watermolecule.dx" "$WATER_SHA" watermolecule.dx
fetch_files "$OCEAN_PKG" "$OCEAN_VER" "$OCEAN_DEB_SHA" "$data/ocean" \
  "$OCEAN_PATH" "$OCEAN_SHA" levitus_climatology.cdf

echo "fetch-data.sh: data in $data"
