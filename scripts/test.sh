#!/usr/bin/env bash
# Installs what is missing, builds pfgen and runs the whole test suite; then builds it again
# with clang, AddressSanitizer and UBSan and runs the whole suite under them
# (scripts/sanitize.sh); then, from that build, a deterministic fuzz run (40000 executions
# from a fixed seed, about a minute) over the model loader and the expression parser
# (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)"
scripts/sanitize.sh
scripts/fuzz.sh --runs 40000
