# Shared helpers for scripts/test and scripts/demo. Source it, do not run it.
# shellcheck shell=bash

WETDEM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-${WETDEM_ROOT}/build}"
BUILD_TYPE="Release"
JOBS="$(nproc 2>/dev/null || echo 2)"

WETDEM_DEBIAN_PACKAGES=(cmake g++ make libeigen3-dev catch2 libbenchmark-dev libcli11-dev)

die() {
  echo "error: $*" >&2
  exit 1
}

# Make sure the Debian packages the build needs are installed. As root, install
# missing ones; otherwise say how to install them and stop.
check_dependencies() {
  if ! command -v dpkg >/dev/null 2>&1; then
    echo "note: dpkg not found; not checking for Debian packages" >&2
    return 0
  fi

  local pkg
  local missing=()
  for pkg in "${WETDEM_DEBIAN_PACKAGES[@]}"; do
    if ! dpkg -s "${pkg}" 2>/dev/null | grep -q '^Status: install ok installed$'; then
      missing+=("${pkg}")
    fi
  done
  if [[ ${#missing[@]} -eq 0 ]]; then
    return 0
  fi

  if [[ "$(id -u)" -eq 0 ]]; then
    echo "Installing missing Debian packages: ${missing[*]}"
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
  else
    echo "Missing Debian packages; install them with:" >&2
    echo "  sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
}

# configure [extra cmake arguments...]
configure() {
  cmake -S "${WETDEM_ROOT}" -B "${BUILD_DIR}" -DCMAKE_BUILD_TYPE="${BUILD_TYPE}" "$@"
}

# build [extra cmake --build arguments...]
build() {
  cmake --build "${BUILD_DIR}" --config "${BUILD_TYPE}" -j "${JOBS}" "$@"
}
