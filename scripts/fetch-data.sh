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
#
# Packages (downloaded with `apt-get download`, never installed):
#   invesalius-examples 3.1.99998-4 (GPL-2), libvolpack1-dev 1.0b3-9 (BSD-3).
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

echo "fetch-data.sh: data in $data"
