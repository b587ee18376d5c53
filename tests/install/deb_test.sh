#!/usr/bin/env bash
# Builds the Debian package with CPack and checks it: dpkg-deb -I must list the Debian runtime
# libraries that dpkg-shlibdeps found (OpenVDB, Embree, OpenEXR, OpenColorIO, TBB), the package
# must hold the binary, the bundled OCIO config and the docs, and the binary unpacked from it
# (dpkg-deb -x, nothing is installed on this machine) must render with a clean environment.
#
# Usage: tests/install/deb_test.sh BUILD_DIR SOURCE_DIR   (`make deb-test`; `make test` runs it)
# The package is left in BUILD_DIR/package/.
set -euo pipefail

build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vdbp-deb.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

fail() { echo "deb_test: FAIL: $*" >&2; exit 1; }
command -v dpkg-shlibdeps >/dev/null || fail "dpkg-shlibdeps is missing (Debian package dpkg-dev; scripts/install-deps.sh)"

# Step 1: build the package (timeout: it should take seconds).
rm -rf "$build/package"
(cd "$build" && timeout 300 cpack -G DEB -B "$build/package") >"$tmp/cpack.log" 2>&1 ||
  { cat "$tmp/cpack.log" >&2; fail "cpack -G DEB failed"; }
debs=("$build"/package/vdb-photon_*.deb)
[[ -f "${debs[0]}" ]] || fail "cpack wrote no vdb-photon_*.deb into $build/package"
deb=${debs[0]}

# Step 2: its control data.
dpkg-deb -I "$deb" >"$tmp/info.txt"
depends=$(sed -n 's/^ Depends: //p' "$tmp/info.txt")
[[ -n "$depends" ]] || { cat "$tmp/info.txt" >&2; fail "the package has no Depends line"; }
for lib in libopenvdb libembree3 libopenexr libopencolorio libtbb libc6 libstdc++6; do
  [[ "$depends" == *"$lib"* ]] || fail "Depends lacks $lib: $depends"
done
grep -q "^ Package: vdb-photon$" "$tmp/info.txt" || fail "the package is not named vdb-photon"

# Step 3: its files.
dpkg-deb -c "$deb" >"$tmp/files.txt"
for f in ./usr/bin/vdb_photon ./usr/share/vdb_photon/ocio/config.ocio ./usr/share/doc/vdb_photon/README.md; do
  grep -q " $f\$" "$tmp/files.txt" || fail "the package has no $f"
done

# Step 4: the unpacked binary renders from its own tree, with a clean environment.
dpkg-deb -x "$deb" "$tmp/root"
mkdir -p "$tmp/cwd"
cp "$src/vdb_samples/cloud.json" "$src/vdb_samples/cloud.vdb" "$tmp/"
(cd "$tmp/cwd" && env -i PATH=/usr/bin:/bin "$tmp/root/usr/bin/vdb_photon" render ../cloud.json \
   -o deb.exr --resolution 32 24 --photons 2000 --spp 1 -v) 2>"$tmp/render.log" ||
  { cat "$tmp/render.log" >&2; fail "the packaged binary did not render"; }
grep -q "config '$tmp/root/usr/share/vdb_photon/ocio/config.ocio'" "$tmp/render.log" ||
  fail "the packaged binary did not use its own bundled config"
[[ -s "$tmp/cwd/deb.exr" ]] || fail "the packaged binary wrote no image"

echo "deb_test: ok ($(basename "$deb"), $(stat -c %s "$deb") bytes)"
echo "deb_test: Depends: $depends"
