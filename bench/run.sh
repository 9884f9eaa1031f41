#!/usr/bin/env bash
# The chain benchmark, pfgen and SymPy side by side in one run (docs/performance.md).
# usage: bench/run.sh [N ...]   (default: 2 3 4 6 8 10 12; models from bench/models/chainN.toml)
# Needs Debian's python3-sympy (installed if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${*:-"2 3 4 6 8 10 12"}
if ! /usr/bin/python3 -c "import sympy" 2>/dev/null; then
  sudo=""; [[ $(id -u) -ne 0 ]] && sudo=sudo
  $sudo apt-get install -y --no-install-recommends python3-sympy
fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j "$(nproc)" --target pfgen generation_timer > /dev/null
work=$(pwd)/build/bench_work
mkdir -p "$work"
flags="-std=c++17 -O2 -march=x86-64"
results="$work/results.jsonl"
# Medians of 7 runs of two timers taken in turns (A B A B ...), so that both see the same
# moments of a machine whose speed drifts; prints "A B".
median_in_turns() {
  local a=() b=()
  for _ in 1 2 3 4 5 6 7; do a+=("$("$1")"); b+=("$("$2")"); done
  printf '%s\n' "${a[@]}" | sort -g | sed -n 4p | tr '\n' ' '
  printf '%s\n' "${b[@]}" | sort -g | sed -n 4p
}
: > "$results"
for n in $sizes; do
  model=bench/models/chain$n.toml
  echo "chain$n ..." >&2
  gen=$(build/bench/generation_timer 5 "$model")
  build/generator/pfgen generate "$model" -o "$work/chain$n" --quiet
  ours_ops=$(grep -E "^//   feedback " "$work/chain$n/chain$n.hpp" | sed -E 's/.* ([0-9]+) ops.*/\1/')
  g++ $flags -c "$work/chain$n/chain$n.cpp" -o "$work/chain$n.o"
  functions=""
  for spec in mass_matrix:1 coriolis_matrix:2 gravity_vector:1 dissipation_vector:2 input_matrix:1 \
              output:1 output_jacobian:1 dynamics:3 transversal_coordinates:1 tangential_coordinates:1 \
              decoupling_matrix:1 drift_terms:1 feedback:3 transversal_feedback:3; do
    f=${spec%:*}
    g++ $flags -DEMITTED -DEMITTED_HEADER="\"$work/chain$n/chain$n.hpp\"" -DNS=chain$n -DFUNCTION=$f \
        -DKIND=${spec#*:} bench/call_timer.cpp "$work/chain$n.o" -o "$work/$f$n"
    functions="$functions${functions:+, }\"$f\": $("$work/$f$n")"
  done
  /usr/bin/time -f "%M" -o "$work/mem$n" build/generator/pfgen generate "$model" -o "$work/chain${n}_mem" --quiet
  sym=$(/usr/bin/python3 bench/sympy_chain.py "$model" "$work/sympy$n.cpp")
  params=$(echo "$sym" | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['parameters'])")
  g++ $flags -DSYMPY -DDOF=$n -DPARAMETERS=$params bench/call_timer.cpp "$work/sympy$n.cpp" -o "$work/sympy$n"
  read -r ours_ns sympy_ns < <(median_in_turns "$work/feedback$n" "$work/sympy$n")
  echo "{\"n\": $n, \"pfgen\": $gen, \"feedback_ops\": $ours_ops, \"feedback_ns\": $ours_ns, \"peak_kib\": $(cat "$work/mem$n"), \"sympy\": $sym, \"sympy_ns\": $sympy_ns, \"functions\": {$functions}}" >> "$results"
done
/usr/bin/python3 bench/table.py "$results"
