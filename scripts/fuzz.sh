#!/usr/bin/env bash
# Fuzzes the model loader and the expression parser with libFuzzer (clang, with
# AddressSanitizer and UndefinedBehaviorSanitizer) for SECONDS (default 60), starting from
# the committed corpus: models/, tests/bad_models/, tests/fuzz/corpus/. A crash is written
# to build-fuzz/crashes/ and makes the script fail; turn it into a test in tests/bad_models.
set -euo pipefail
cd "$(dirname "$0")/.."
# `--runs N` instead: N executions from a fixed seed, the same every time (what CI runs).
limit="-max_total_time=${1:-60}"
if [[ "${1:-}" == "--runs" ]]; then
  limit="-runs=${2:?--runs needs a count} -seed=1"
fi
flags="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -g -O1"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPFGEN_FUZZ=ON \
  -DPFGEN_BUILD_TESTS=OFF -DPFGEN_WERROR=OFF -DCMAKE_CXX_FLAGS="$flags" > /dev/null
cmake --build build-fuzz -j "$(nproc)" --target model_fuzzer > /dev/null
mkdir -p build-fuzz/corpus build-fuzz/crashes
export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1
build-fuzz/tests/fuzz/model_fuzzer $limit -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/crashes/ -print_final_stats=1 \
  build-fuzz/corpus models tests/bad_models tests/fuzz/corpus > build-fuzz/fuzz.log 2>&1 || {
  # A crash: the report's head (what went wrong, where) and the reproducer's name.
  grep -m1 -A30 -E "^==[0-9]+==ERROR|^==[0-9]+== ERROR|uncaught exception|deadly signal" build-fuzz/fuzz.log
  grep -E "^(SUMMARY|artifact_prefix|Test unit written)" build-fuzz/fuzz.log
  exit 1
}
grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb)" build-fuzz/fuzz.log
