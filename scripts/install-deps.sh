#!/usr/bin/env bash
# Installs the Debian packages pfgen needs, and only those that are missing.
# Usage: scripts/install-deps.sh [--minimal]
#   The core set (generator, runtime, tests) is always installed; the ARM toolchain
#   (firmware build check), gnuplot (plots) and clang (fuzzing) too unless --minimal is given.
#   bench/run.sh installs python3-sympy itself (a benchmark dependency only).
set -euo pipefail

core=(cmake g++ make ninja-build ccache pkg-config libginac-dev libcln-dev libeigen3-dev libfmt-dev
      liburdfdom-dev liborocos-kdl-dev libgtest-dev libtomlplusplus-dev libcli11-dev libbenchmark-dev
      python3-sympy)
# Plots, the firmware build and its emulator, MuJoCo (pfsim's independent plant; its CMake
# target needs qhull) and clang's libFuzzer for scripts/fuzz.sh.
extra=(gnuplot-nox gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
       qemu-system-arm libmujoco-dev libqhull-dev clang libclang-rt-14-dev)

packages=("${core[@]}")
if [[ "${1:-}" != "--minimal" ]]; then
  packages+=("${extra[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all packages present"
  exit 0
fi

sudo=""
if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
