#!/usr/bin/env bash
# The emitted self-tests can fail: for each model, the plain self-test passes on the emitted
# code and fails on every copy in which one emitted function's first output is changed
# (by 0.001 (1 + |value|), just before the function returns ok), one function at a time.
# Usage: corrupt_emitted.sh PFGEN MODEL.toml...
set -euo pipefail
pfgen=$1
shift
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flags="-std=c++17 -O1 -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wdouble-promotion -Werror"
jobs_max=${PFGEN_TEST_JOBS:-2}

# The source with FUNCTION's first output (the last pointer parameter) changed just before
# its final `return Status::ok;` / `return true;`.
corrupt() {
  awk -v f="$2" '
    $0 ~ "^(Status|bool) " f "\\(" { inside = 1; out = $0; sub(/\).*/, "", out); n = split(out, a, "*"); out = a[n]; gsub(/ /, "", out) }
    inside && /^  return (Status::ok|true);$/ { last = NR }
    { line[NR] = $0 }
    inside && /^}$/ { inside = 0; if (last) { line[last] = "  " out "[0] += 0.001 * (1.0 + std::abs(" out "[0]));\n" line[last]; last = 0 } }
    END { for (i = 1; i <= NR; ++i) print line[i] }
  ' "$1"
}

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
  # Every function of the API (the header's; a waypoint path's overloads once) in turn: its
  # first output nudged just before it returns ok.
  local functions
  functions=$(sed -n 's/^\(Status\|bool\) \([a-z_]*\)(const Params& p.*/\2/p' "$dir/$name.hpp" | sort -u)
  for function in $functions; do
    # A waypoint path's init_path_state gives the warm start of the projection, which the
    # functions refine by Newton's method: a nudged start converges to the same point, so
    # there is nothing for the self-test to see (tests/waypoint_emitted_test.cpp checks it).
    if [[ $function == init_path_state ]]; then
      continue
    fi
    # Without a projection tangential_coordinates has no outputs (kTangential = 0).
    if [[ $function == tangential_coordinates ]] && grep -q "kTangential = 0;" "$dir/$name.hpp"; then
      continue
    fi
    # Without a [sketch] (or a robot's frames) sketch writes nothing.
    if [[ $function == sketch ]] && grep -q "kSketchPoints = 0;" "$dir/$name.hpp"; then
      continue
    fi
    corrupt "$dir/$name.cpp" "$function" > "$dir/corrupt.cpp"
    if cmp -s "$dir/$name.cpp" "$dir/corrupt.cpp"; then
      echo "FAIL $name: found nothing to corrupt in $function"; status=1; continue
    fi
    c++ $flags -I"$dir" "$dir/corrupt.cpp" "$dir/test.o" -o "$dir/bad"
    if "$dir/bad" > "$dir/bad.log"; then
      echo "FAIL $name: the self-test passes with $function corrupted"; status=1
    else
      echo "ok   $name: corrupted $function caught: $(grep -m1 "^FAILED" "$dir/bad.log" | cut -c1-110)"
    fi
  done
  return $status
}

# Models are checked two at a time (PFGEN_TEST_JOBS); each one's lines are printed together.
for model in "$@"; do
  while (( $(jobs -rp | wc -l) >= jobs_max )); do wait -n || true; done
  name=$(basename "$model" .toml)
  (
    if check_model "$model" > "$work/$name.out" 2>&1; then echo 0; else echo 1; fi \
      > "$work/$name.status"
  ) &
done
wait
status=0
for model in "$@"; do
  name=$(basename "$model" .toml)
  cat "$work/$name.out"
  [[ "$(cat "$work/$name.status")" == 0 ]] || status=1
done
exit $status
