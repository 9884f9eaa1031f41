#!/usr/bin/env bash
# Builds everything with clang, AddressSanitizer and UndefinedBehaviorSanitizer (the
# `sanitize` preset, build-sanitize/) and runs the whole test suite under them. The same
# build holds the fuzzer (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
# CLN allocates process-lifetime tables it never frees: leak reports at exit are not ours.
# The build runs pfgen (generating the float variants), so the options apply to it too.
export ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --preset sanitize > /dev/null
cmake --build --preset sanitize -j "$(nproc)"
ctest --preset sanitize -j "$(nproc)"
