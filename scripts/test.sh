#!/usr/bin/env bash
# Installs what is missing, builds pfgen and runs the whole test suite; then builds it again
# with clang, AddressSanitizer and UBSan and runs the whole suite under them
# (scripts/sanitize.sh); then, from that build, a deterministic fuzz run (40000 executions
# from a fixed seed, about a minute) over the model loader and the expression parser
# (scripts/fuzz.sh). Prints the time of each phase at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
phases=()
phase() {  # phase NAME COMMAND...: runs it and records its wall time
  local name=$1 start=$SECONDS
  shift
  "$@"
  phases+=("$(printf '%-24s %5d s' "$name" $((SECONDS - start)))")
}
phase "install-deps" scripts/install-deps.sh
# Ninja and ccache (preset release; the cache lives in ~/.cache/ccache, so a later run on
# the same machine is warm).
phase "configure (Release)" cmake --preset release
phase "build (Release)" cmake --build --preset release -j "$(nproc)"
phase "tests (Release)" ctest --test-dir build --output-on-failure -j "$(nproc)"
phase "sanitized build + tests" scripts/sanitize.sh
phase "fuzz (40000 runs)" scripts/fuzz.sh --runs 40000
echo "test.sh: phases"
printf '  %s\n' "${phases[@]}"
echo "  total                    $SECONDS s"
