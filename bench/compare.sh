#!/usr/bin/env bash
# Two builds of pfgen side by side on the chain benchmark: generation time (median of 5 runs
# of build/bench/generation_timer) and ns per call of the emitted feedback and
# transversal_feedback (bench/call_timer.cpp, g++ -O2), each pair timed in turns (A B A B
# ...) so that both see the same moments of the machine. For a before/after claim.
# usage: bench/compare.sh BEFORE_SOURCE_TREE AFTER_SOURCE_TREE [N ...]   (default N: 3 6 12)
# Each tree must have build/generator/pfgen and build/bench/generation_timer built.
set -euo pipefail
before=$(cd "$1" && pwd)
after=$(cd "$2" && pwd)
shift 2
sizes=${*:-"3 6 12"}
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flags="-std=c++17 -O2 -march=x86-64"
median_in_turns() {  # two commands; prints the median of 7 runs of each, "A B"
  local a=() b=()
  for _ in 1 2 3 4 5 6 7; do a+=("$($1)"); b+=("$($2)"); done
  printf '%s\n' "${a[@]}" | sort -g | sed -n 4p | tr '\n' ' '
  printf '%s\n' "${b[@]}" | sort -g | sed -n 4p
}
total() { /usr/bin/python3 -c "import json,sys; print(json.loads(sys.argv[1])['total'])" "$1"; }
echo "| N | generation s (before) | (after) | feedback ops (before) | (after) | feedback ns (before) | (after) | transversal_feedback ns (before) | (after) |"
echo "|---|---|---|---|---|---|---|---|---|"
for n in $sizes; do
  model=$PWD/bench/models/chain$n.toml
  gen_a=$(total "$("$before/build/bench/generation_timer" 5 "$model")")
  gen_b=$(total "$("$after/build/bench/generation_timer" 5 "$model")")
  row="| $n | $(printf %.4f "$gen_a") | $(printf %.4f "$gen_b")"
  for side in before after; do
    tree=$before
    [[ $side == after ]] && tree=$after
    "$tree/build/generator/pfgen" generate "$model" -o "$work/$side$n" --quiet
    g++ $flags -c "$work/$side$n/chain$n.cpp" -o "$work/$side$n.o"
    for f in feedback transversal_feedback; do
      g++ $flags -DEMITTED -DEMITTED_HEADER="\"$work/$side$n/chain$n.hpp\"" -DNS=chain$n \
          -DFUNCTION=$f -DKIND=3 bench/call_timer.cpp "$work/$side$n.o" -o "$work/$side$f$n"
    done
  done
  ops() { grep -E "^//   feedback " "$1" | sed -E 's/.* ([0-9]+) ops.*/\1/'; }
  row="$row | $(ops "$work/before$n/chain$n.hpp") | $(ops "$work/after$n/chain$n.hpp")"
  for f in feedback transversal_feedback; do
    read -r a b < <(median_in_turns "$work/before$f$n" "$work/after$f$n")
    row="$row | $a | $b"
  done
  echo "$row |"
done
