#!/usr/bin/env bash
# vdb_photon — install the Debian 12 packages the build needs.
#
# Usage: scripts/install-deps.sh
# clang-14 and libclang-rt-14-dev (libFuzzer, sanitizer runtimes) are for `make fuzz`; dpkg-dev
# (dpkg-shlibdeps) lets `cpack -G DEB` find the runtime dependencies (`make deb-test`).
# Checks every package with dpkg-query first and returns at once when all are installed, so
# `make test` / `make demo` can call it on every run. Otherwise runs `apt-get update` and installs
# only the missing packages (noninteractive, --no-install-recommends), through sudo when not root.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  libopenvdb-dev libboost-iostreams-dev libembree-dev libopenexr-dev libopencolorio-dev
  libassimp-dev libflann-dev liblz4-dev libtbb-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libbenchmark-dev libpng-dev zlib1g-dev python3
  python3-numpy python3-matplotlib
  dpkg-dev
  clang-14 libclang-rt-14-dev
)

# Step 1: find what is missing ("install ok installed" is dpkg's status for a usable package).
missing=()
for pkg in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$pkg")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

# Step 2: install them, as root or through sudo.
if [[ $(id -u) -eq 0 ]]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "install-deps: missing packages (${missing[*]}) and not root, and sudo is not available" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
  "${missing[@]}"
