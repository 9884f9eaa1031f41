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
# The two tests that only compile the emitted code with g++ (for the host and the Cortex-M4,
# and every corrupted copy) check nothing the sanitizers see and already ran in the Release
# suite: left out here to keep CI short.
ctest --preset sanitize -j "$(nproc)" \
  -E "emitted_code_builds_for_host_and_cortex_m4|emitted_self_tests_fail_on_corrupted_code"
