#!/usr/bin/env bash
# The main job: builds pfgen and checks the rigid five-bar of chapter 4 on its circle
# (the conditions of Theorems 3.3.1 and 3.3.5, symbolically and along the path).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target pfgen
build/generator/pfgen check models/five_bar.toml
