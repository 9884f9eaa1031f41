#!/usr/bin/env bash
# Robots from URDF, pfgen against Orocos KDL (docs/performance.md, "Robots"): generation time
# of the UR5 and the Panda, the emitted UR5 code's compile time, emitted inverse_dynamics,
# dynamics and mass_matrix against KDL's RNE, forward-dynamics and JntToMass solvers in one
# program (bench/robots/robot_timer.cpp), and an N-link spatial chain (spatial_chain.py)
# for how generation time, memory and inverse_dynamics operations grow with N.
# usage: bench/robots/run.sh [N ...]   (default chain sizes: 4 8 12 16 20)
set -euo pipefail
cd "$(dirname "$0")/../.."
sizes=${*:-"4 8 12 16 20"}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j "$(nproc)" --target pfgen generation_timer > /dev/null
work=$(pwd)/build/bench_robots
rm -rf "$work" && mkdir -p "$work"
flags="-std=c++17 -O2 -march=x86-64"
# shellcheck disable=SC2207
kdl=($(pkg-config --cflags --libs orocos-kdl urdfdom))
field() { /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['$1'])"; }
ops() { grep -E "^//   $1 " "$2" | sed -E 's/.* ([0-9]+) ops.*/\1/'; }

echo "| robot | N | generation s | compile s (-O2) | inverse_dynamics ns | KDL RNE ns | ratio | dynamics ns | KDL FD ns | ratio | mass_matrix ns | KDL JntToMass ns | ratio | inverse_dynamics ops |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
robot() {
  local name=$1 model=$2 urdf=$3 base=$4 tip=$5 locked=$6
  local gen dir compile times n
  gen=$(build/bench/generation_timer 5 "$model" | field total)
  dir=$work/$name
  build/generator/pfgen generate "$model" -o "$dir" --quiet
  compile=$( { /usr/bin/time -f "%e" g++ $flags -c "$dir/$name.cpp" -o "$dir/$name.o"; } 2>&1 )
  g++ $flags -I tests/support -I "$dir" -DMODEL_HEADER="\"$name.hpp\"" -DNS="$name" \
      -DURDF="\"$urdf\"" -DBASE="\"$base\"" -DTIP="\"$tip\"" ${locked:+-DLOCKED="$locked"} \
      bench/robots/robot_timer.cpp "$dir/$name.o" "${kdl[@]}" -o "$dir/timer"
  times=$("$dir/timer")
  n=$(grep -E "inline constexpr int kDof" "$dir/$name.hpp" | sed -E 's/.*= ([0-9]+);.*/\1/')
  /usr/bin/python3 - "$name" "$n" "$gen" "$compile" "$times" "$(ops inverse_dynamics "$dir/$name.hpp")" <<'PY'
import json, sys
name, n, gen, compile_s, times, ops = sys.argv[1:]
t = json.loads(times)
def pair(a, b):
    return f"{t[a]:.0f} | {t[b]:.0f} | {t[a] / t[b]:.2f}x"
print(f"| {name} | {n} | {float(gen):.3f} | {float(compile_s):.2f} | {pair('inverse_dynamics_ns', 'kdl_rne_ns')} | "
      f"{pair('dynamics_ns', 'kdl_fd_ns')} | {pair('mass_matrix_ns', 'kdl_mass_ns')} | {ops} |")
PY
}
robot ur5_circle models/ur5_circle.toml models/robots/ur5_robot.urdf base_link tool0 ""
robot panda_line models/panda_line.toml models/robots/panda.urdf panda_link0 panda_hand \
      '{{"panda_finger_joint1", 0.02}, {"panda_finger_joint2", 0.02}}'

echo
echo "| spatial chain N | generation s | peak MiB | inverse_dynamics ops | ops / N | mass_matrix ops | dynamics ops |"
echo "|---|---|---|---|---|---|---|"
for n in $sizes; do
  python3 bench/robots/spatial_chain.py "$n" > "$work/spatial_chain$n.urdf"
  cat > "$work/spatial_chain$n.toml" <<TOML
name = "spatial_chain$n"
[robot]
urdf = "spatial_chain$n.urdf"
tip = "tool"
[output]
y = ["tool_x", "tool_y", "tool_z"]
[path]
constraint = ["y1 - 0.1", "y3 - 0.5"]
TOML
  if ! /usr/bin/time -f "%e %M" -o "$work/usage$n" build/generator/pfgen generate \
      "$work/spatial_chain$n.toml" -o "$work/spatial_chain$n" --quiet 2> "$work/error$n"; then
    echo "| $n | refused: $(sed -E 's/^[^ ]+ error: //' "$work/error$n" | head -1) | | | | | |"
    continue
  fi
  read -r seconds kib < "$work/usage$n"
  header=$work/spatial_chain$n/spatial_chain$n.hpp
  id_ops=$(ops inverse_dynamics "$header")
  echo "| $n | $seconds | $((kib / 1024)) | $id_ops | $((id_ops / n)) | $(ops mass_matrix "$header") | $(ops dynamics "$header") |"
done
