#!/usr/bin/env bash
# Installs what is missing, builds pfgen, runs the whole test suite, then a deterministic
# fuzz run (20000 executions from a fixed seed) over the model loader and the expression
# parser with AddressSanitizer and UBSan (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)"
scripts/fuzz.sh --runs 20000
