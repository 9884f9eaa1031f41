#!/usr/bin/env bash
# Runs an emitted self-test once per seed FIRST..LAST (PFGEN_TEST_SEED): a controller's
# self-test must pass on every seed, not on the default one only (issue 30.3).
# Usage: run_seeds.sh SELF_TEST FIRST LAST
set -euo pipefail
test_binary=$1
failed=0
for seed in $(seq "$2" "$3"); do
  if ! PFGEN_TEST_SEED=$seed "$test_binary" > /dev/null 2>&1; then
    echo "FAILED with PFGEN_TEST_SEED=$seed:"
    PFGEN_TEST_SEED=$seed "$test_binary" | grep FAILED | head -5 || true
    failed=1
  fi
done
exit $failed
