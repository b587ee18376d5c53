#!/usr/bin/env bash
# Installs the build into a temporary prefix and renders from there the way a farm node would:
# a clean environment (no $OCIO, a minimal PATH), the working directory elsewhere, the binary
# reached through the prefix, a symlink and a moved prefix. The installed binary must find the
# bundled OpenColorIO config relative to itself (<prefix>/share/vdb_photon/ocio/config.ocio), and
# without it must refuse with exit 3 and write nothing.
#
# Usage: tests/install/install_test.sh BUILD_DIR SOURCE_DIR   (registered in CTest as install_prefix)
set -euo pipefail

build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vdbp-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

fail() { echo "install_test: FAIL: $*" >&2; exit 1; }

# Step 1: install.
cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" ||
  { cat "$tmp/install.log" >&2; fail "cmake --install $build --prefix $tmp/prefix failed"; }
for f in bin/vdb_photon share/vdb_photon/ocio/config.ocio share/doc/vdb_photon/README.md \
         share/doc/vdb_photon/scene-format.md bin/vdbp-farm share/vdb_photon/pipeline/vdbp_farm/cli.py; do
  [[ -e "$tmp/prefix/$f" ]] || fail "the install has no $f"
done
[[ -x "$tmp/prefix/bin/vdb_photon" ]] || fail "bin/vdb_photon is not executable"

# A scene in a folder of its own, the cwd in another.
mkdir -p "$tmp/scene" "$tmp/cwd"
cp "$src/vdb_samples/cloud.json" "$src/vdb_samples/cloud.vdb" "$tmp/scene/"
cd "$tmp/cwd"

# Run the installed binary with nothing from this shell but the sanitizer settings (so the test
# also runs in the ASan build) and a minimal PATH.
clean_run() {
  local keep=()
  for v in ASAN_OPTIONS LSAN_OPTIONS UBSAN_OPTIONS; do
    [[ -n "${!v:-}" ]] && keep+=("$v=${!v}")
  done
  env -i PATH=/usr/bin:/bin HOME="$tmp" "${keep[@]}" "$@"
}

# Step 2: render through the prefix, through a symlink, and from a moved prefix.
render_check() {  # BINARY OUT CONFIG_DIR
  local bin=$1 out=$2 cfg=$3
  clean_run "$bin" render ../scene/cloud.json -o "$out" --resolution 32 24 --photons 2000 --spp 1 \
    --threads 2 -v 2>"$tmp/render.log" ||
    { local rc=$?; cat "$tmp/render.log" >&2; fail "$bin render exited $rc"; }
  [[ -s "$out" ]] || fail "$bin wrote no $out"
  [[ "$(od -An -tx1 -N4 "$out" | tr -d ' ')" == "762f3101" ]] || fail "$out is not an OpenEXR file"
  grep -q "config '$cfg/share/vdb_photon/ocio/config.ocio'.*bundled" "$tmp/render.log" ||
    { cat "$tmp/render.log" >&2; fail "$bin did not use the bundled config under $cfg"; }
}

render_check "$tmp/prefix/bin/vdb_photon" prefix.exr "$tmp/prefix"
clean_run "$tmp/prefix/bin/vdb_photon" --version >"$tmp/version.txt" || fail "--version failed"
grep -q "vdb_photon" "$tmp/version.txt" || fail "--version printed no version"

# The installed farm tool finds its package and, by default, the installed binary.
if command -v python3 >/dev/null; then
  clean_run "$tmp/prefix/bin/vdbp-farm" submit ../scene/cloud.json --frames 1-2 -o 'out.####.exr' \
    --dry-run >"$tmp/farm.txt" 2>&1 || { cat "$tmp/farm.txt" >&2; fail "installed vdbp-farm --dry-run failed"; }
  grep -q -- "^    step 2 .*-- $tmp/prefix/bin/vdb_photon render" "$tmp/farm.txt" ||
    { cat "$tmp/farm.txt" >&2; fail "installed vdbp-farm does not run the installed vdb_photon"; }
fi

mkdir -p "$tmp/links"
ln -s "$tmp/prefix/bin/vdb_photon" "$tmp/links/vdb_photon"
render_check "$tmp/links/vdb_photon" symlink.exr "$tmp/prefix"

mv "$tmp/prefix" "$tmp/moved"
render_check "$tmp/moved/bin/vdb_photon" moved.exr "$tmp/moved"

# Step 3: without its config the installed binary refuses, with code 3 and no output.
rm "$tmp/moved/share/vdb_photon/ocio/config.ocio"
set +e
clean_run "$tmp/moved/bin/vdb_photon" render ../scene/cloud.json -o noconfig.exr \
  --resolution 32 24 --photons 2000 --spp 1 2>"$tmp/noconfig.log"
code=$?
set -e
[[ $code -eq 3 ]] || { cat "$tmp/noconfig.log" >&2; fail "without a config: exit $code, expected 3"; }
grep -q "no OpenColorIO config" "$tmp/noconfig.log" || fail "without a config: no clear message"
[[ ! -e noconfig.exr ]] || fail "without a config: an output was written"

echo "install_test: ok (installed, rendered from the prefix, a symlink and a moved prefix; missing config refused)"
