#!/usr/bin/env bash
# Builds everything with AddressSanitizer and UndefinedBehaviorSanitizer (the `sanitize`
# preset) and runs the whole test suite under them.
set -euo pipefail
cd "$(dirname "$0")/.."
# CLN allocates process-lifetime tables it never frees: leak reports at exit are not ours.
export ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --preset sanitize > /dev/null
cmake --build --preset sanitize -j "$(nproc)"
ctest --preset sanitize -j "$(nproc)"
