#!/usr/bin/env bash
# Idempotent install of every Debian 12 package occloop builds, tests or runs with.
# Installs only what is missing; safe to run again. Needs root or sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  sumo sumo-tools
  libeigen3-dev libfcl-dev libompl-dev libosmesa6-dev libopencv-dev
  libtorch-dev libgloo-dev libopenblas0-pthread
  nlohmann-json3-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libzip-dev
  libbenchmark-dev libgtest-dev libgmock-dev
  python3-numpy python3-yaml zip
  pybind11-dev python3-dev python3-pytest
  chromium fonts-liberation
  clang libclang-rt-14-dev
  slurm-wlm munge
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: missing packages (${missing[*]}) and not root; run as root" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
