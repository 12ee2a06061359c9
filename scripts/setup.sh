#!/usr/bin/env bash
# Installs what puppetsearch needs to build and test, from Debian's packages.
# Idempotent and quick when everything is already there. Needs root for apt-get.
set -euo pipefail

packages=(
  g++ cmake ninja-build ccache pkg-config
  gcc-avr avr-libc simavr libsimavr-dev libelf-dev
  libeigen3-dev libcli11-dev libfmt-dev nlohmann-json3-dev libsqlite3-dev
  libassimp-dev assimp-utils
  libgtest-dev libgmock-dev libbenchmark-dev
  liblbfgspp-dev libhnswlib-dev
  clang libclang-rt-14-dev
  libcpp-httplib-dev nodejs chromium
  pybind11-dev python3-dev python3-numpy python3-pytest
  blender xvfb xauth
)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
else

echo "setup: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: run as root to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The web page's npm packages (three.js, bundled into the page by the build;
# playwright-core for the browser test), pinned by web/package-lock.json. Debian's
# npm only where node came without one.
cd "$(dirname "$0")/../web"
if [ ! -f node_modules/three/package.json ] || [ ! -f node_modules/playwright-core/package.json ] ||
   [ package-lock.json -nt node_modules/.package-lock.json ]; then
  if ! command -v npm >/dev/null; then
    if [ "$(id -u)" -ne 0 ]; then sudo apt-get install -y -qq --no-install-recommends npm
    else apt-get install -y -qq --no-install-recommends npm; fi
  fi
  npm ci --no-audit --no-fund
else
  echo "setup: web/node_modules up to date"
fi
