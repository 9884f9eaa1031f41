#!/usr/bin/env bash
# Fuzzes the model loader and the expression parser with libFuzzer (clang, with
# AddressSanitizer and UndefinedBehaviorSanitizer) for SECONDS (default 60), starting from
# the committed corpus: models/, tests/bad_models/, tests/fuzz/corpus/. A crash is written
# to build-fuzz/crashes/ and makes the script fail; turn it into a test in tests/bad_models.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
flags="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -g -O1"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPFGEN_FUZZ=ON \
  -DPFGEN_BUILD_TESTS=OFF -DPFGEN_WERROR=OFF -DCMAKE_CXX_FLAGS="$flags" > /dev/null
cmake --build build-fuzz -j "$(nproc)" --target model_fuzzer > /dev/null
mkdir -p build-fuzz/corpus build-fuzz/crashes
export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1
build-fuzz/tests/fuzz/model_fuzzer -max_total_time="$seconds" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/crashes/ -print_final_stats=1 \
  build-fuzz/corpus models tests/bad_models tests/fuzz/corpus 2>&1 | tail -n 25
