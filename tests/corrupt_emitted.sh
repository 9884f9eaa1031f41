#!/usr/bin/env bash
# The emitted self-tests can fail: for each model, the plain self-test passes on the emitted
# code and fails on a copy with one coefficient changed (M[0] of mass_matrix scaled by
# 1.001, then J[0] of output_jacobian), naming the check that caught it.
# Usage: corrupt_emitted.sh PFGEN MODEL.toml...
set -euo pipefail
pfgen=$1
shift
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flags="-std=c++17 -O1 -Wall -Wextra -Wpedantic -Werror"
jobs_max=${PFGEN_TEST_JOBS:-2}

check_model() {
  local model=$1 name dir status=0
  name=$(basename "$model" .toml)
  dir=$work/$name
  "$pfgen" generate "$model" -o "$dir" --tests=plain -q
  # The self-test is compiled once and linked with the emitted code and its corrupted copies.
  c++ $flags -I"$dir" -c "$dir/${name}_test.cpp" -o "$dir/test.o"
  c++ $flags -I"$dir" "$dir/$name.cpp" "$dir/test.o" -o "$dir/ok"
  if ! "$dir/ok" > "$dir/ok.log"; then
    echo "FAIL $name: the self-test fails on the emitted code"; cat "$dir/ok.log"; status=1
  fi
  # function, output array, the check expected to catch it
  for corruption in "mass_matrix M dynamics" "output_jacobian J output_jacobian"; do
    read -r function array check <<< "$corruption"
    sed -e "/^Status $function(/,/^}/ s/^  $array\[0\] = \(.*\);\$/  $array[0] = 1.001 * (\1);/" \
      "$dir/$name.cpp" > "$dir/corrupt.cpp"
    if cmp -s "$dir/$name.cpp" "$dir/corrupt.cpp"; then
      echo "FAIL $name: found no $array[0] in $function to corrupt"; status=1; continue
    fi
    c++ $flags -I"$dir" "$dir/corrupt.cpp" "$dir/test.o" -o "$dir/bad"
    if "$dir/bad" > "$dir/bad.log"; then
      echo "FAIL $name: the self-test passes with $function corrupted"; status=1
    elif ! grep -q "^FAILED $check" "$dir/bad.log"; then
      echo "FAIL $name: corrupted $function, but no 'FAILED $check' line:"; cat "$dir/bad.log"
      status=1
    else
      echo "ok   $name: corrupted $function caught: $(grep -m1 "^FAILED $check" "$dir/bad.log" | cut -c1-120)"
    fi
  done
  return $status
}

# Models are checked two at a time (PFGEN_TEST_JOBS); each one's lines are printed together.
for model in "$@"; do
  while (( $(jobs -rp | wc -l) >= jobs_max )); do wait -n || true; done
  name=$(basename "$model" .toml)
  ( check_model "$model" > "$work/$name.out" 2>&1; echo $? > "$work/$name.status" ) &
done
wait
status=0
for model in "$@"; do
  name=$(basename "$model" .toml)
  cat "$work/$name.out"
  [[ "$(cat "$work/$name.status")" == 0 ]] || status=1
done
exit $status
