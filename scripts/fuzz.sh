#!/usr/bin/env bash
# Fuzzes the model loader, the expression parser and (for small models that load) the
# emitter with libFuzzer (clang, with AddressSanitizer and UndefinedBehaviorSanitizer) for
# SECONDS (default 60), starting from the committed corpus: models/, tests/bad_models/,
# tests/hostile_models/, tests/fuzz/corpus/. The fuzzer is built
# in build-sanitize/ (the `sanitize` preset, shared with scripts/sanitize.sh). A crash is
# written to build-sanitize/fuzz/crashes/ and makes the script fail; turn it into a test in
# tests/bad_models (and its input into tests/fuzz/corpus/regression_*.toml).
set -euo pipefail
cd "$(dirname "$0")/.."
# `--runs N` instead: N executions from a fixed seed, the same every time (what CI runs).
limit="-max_total_time=${1:-60}"
if [[ "${1:-}" == "--runs" ]]; then
  limit="-runs=${2:?--runs needs a count} -seed=1"
fi
cmake --preset sanitize > /dev/null
cmake --build --preset sanitize -j "$(nproc)" --target model_fuzzer > /dev/null
out=build-sanitize/fuzz
mkdir -p "$out/corpus" "$out/crashes"
export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1
# The seeds of models/ without the 6- and 7-joint robots: every mutation of those would load
# a whole arm from its URDF again (tens of milliseconds under ASan, a fifth of the run's
# time); the double pendulum and the hostile URDFs of tests/fuzz/corpus cover [robot].
rm -rf "$out/seeds" && mkdir -p "$out/seeds"
for model in models/*.toml; do
  grep -qE '^urdf = "robots/(ur5_robot|panda)\.urdf"' "$model" || cp "$model" "$out/seeds/"
done
build-sanitize/tests/fuzz/model_fuzzer $limit -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$out/crashes/" -print_final_stats=1 \
  "$out/corpus" "$out/seeds" tests/bad_models tests/hostile_models tests/fuzz/corpus > "$out/fuzz.log" 2>&1 || {
  # A crash: the report's head (what went wrong, where) and the reproducer's name.
  grep -m1 -A30 -E "^==[0-9]+==ERROR|^==[0-9]+== ERROR|uncaught exception|deadly signal" "$out/fuzz.log"
  grep -E "^(SUMMARY|artifact_prefix|Test unit written)" "$out/fuzz.log"
  exit 1
}
grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb)" "$out/fuzz.log"
