#!/usr/bin/env bash
# vdb_photon — set up the time-against-error benchmark's peers (tools/bench_error.py).
#
# Usage: tools/bench_setup.sh
# Installs (only what is missing; tests never need any of it):
#   - Debian: python3-numpy python3-matplotlib (the driver; scripts/install-deps.sh has them too),
#     blender (Cycles, Debian's 3.4.1), libllvm19 (Mitsuba's LLVM JIT: Debian's default libLLVM is
#     too old for Dr.Jit), python3-venv, libopenvdb-tools (OpenVDB's vdb_render, the peer of
#     tools/bench_single.py)
#   - PyPI: mitsuba (and its drjit) into out/bench/venv, a venv that sees Debian's numpy
# Then checks that each peer starts. Run it once; bench_error.py finds the peers by itself.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(python3-numpy python3-matplotlib python3-venv blender libllvm19 libopenvdb-tools)
missing=()
for pkg in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$pkg")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  SUDO=()
  [[ $(id -u) -eq 0 ]] || SUDO=(sudo)
  echo "bench_setup: installing ${missing[*]}"
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
    "${missing[@]}"
fi

VENV=out/bench/venv
if [[ ! -x $VENV/bin/python ]]; then
  echo "bench_setup: creating $VENV (Mitsuba 3 from PyPI)"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
"$VENV/bin/python" -c 'import mitsuba' 2>/dev/null || "$VENV/bin/pip" install -q mitsuba

echo "bench_setup: $(blender --version 2>/dev/null | head -1)"
echo "bench_setup: vdb_render $(vdb_render -version 2>&1 | head -1)"
DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so "$VENV/bin/python" -c \
  'import mitsuba as mi; mi.set_variant("llvm_ad_rgb"); print("bench_setup: Mitsuba", mi.__version__, mi.variant())'
