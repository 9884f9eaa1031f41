#!/usr/bin/env bash
# Installs what is missing, builds pfgen and runs the whole test suite; then builds it again
# with clang, AddressSanitizer and UBSan and runs the whole suite under them
# (scripts/sanitize.sh); then, from that build, a deterministic fuzz run (40000 executions
# from a fixed seed, about a minute) over the model loader and the expression parser
# (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Ninja and ccache (preset release; the cache lives in ~/.cache/ccache, so a later run on
# the same machine is warm).
cmake --preset release
cmake --build --preset release -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)"
scripts/sanitize.sh
scripts/fuzz.sh --runs 40000
