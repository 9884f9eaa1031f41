#!/usr/bin/env bash
# The main job: build pfgen and pfsim, check the rigid five-bar of chapter 4 on its circle,
# generate its controller, and run the velocity scenario (Figure 4.6, experiment 2) with
# plots like the thesis' figures.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target pfgen pfsim
echo "== pfgen check models/five_bar.toml"
build/generator/pfgen check models/five_bar.toml
echo "== pfgen generate models/five_bar.toml -o demo/five_bar"
build/generator/pfgen generate models/five_bar.toml -o demo/five_bar
echo "== pfsim models/five_bar.toml --scenario velocity --out demo/velocity"
build/runtime/pfsim models/five_bar.toml --scenario velocity --out demo/velocity
echo
echo "Controller code: demo/five_bar/five_bar.hpp and five_bar.cpp"
echo "Plots: demo/velocity/trajectory.png, q.png, dq.png, u.png, xi.png, distance.png, eta.png and animation.gif (data: demo/velocity/series.csv)"
