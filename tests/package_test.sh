#!/usr/bin/env bash
# The installed package works for a user's project: installs the build tree into a
# temporary prefix, configures tests/consumer/ against it (find_package(pfgen CONFIG)),
# builds it and runs its tests (the emitted self-test, a closed loop and a simulator built
# with pfgen_add_simulator); the installed pfsim on a user's model file (a plugin); the same
# for the tutorial's project (docs/tutorial/) with models/five_bar.toml.
# Usage: package_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -x "$work/prefix/bin/pfgen" && test -x "$work/prefix/bin/pfsim"
test -f "$work/prefix/include/pfgen/runtime/closed_loop.hpp"
# The templates are embedded in pfgen: nothing reads them from the installed tree.
test ! -e "$work/prefix/share/pfgen/templates"
"$work/prefix/bin/pfgen" --version
cmake -S tests/consumer -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DPFGEN_CONSUMER_MODEL="$PWD/models/puck_circle.toml" > "$work/configure.log"
cmake --build "$work/consumer" -j 2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
ctest --test-dir "$work/consumer" --output-on-failure
# Both forms of pfgen_add_controller: a library of its own and an existing executable, each
# with its closed loop and its self-test.
listed=$(ctest --test-dir "$work/consumer" -N)
grep -q "Total Tests: 5" <<< "$listed"
grep -q "firmware_puck_circle_test_self_test" <<< "$listed"
# Firmware never keeps stale code (issue 30): a model in a file whose stem is not its name,
# naming a waypoint CSV; editing the CSV regenerates the controller (the depfile), its code is
# compiled once for the firmware and the self-test, and a NAME that is not the model's fails
# at configure time with a message.
mkdir "$work/stale"
cp models/five_bar_waypoints.toml "$work/stale/my_clover.toml"
cp models/five_bar_clover.csv "$work/stale/"
cmake -S tests/consumer_stale -B "$work/stale_build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DPFGEN_STALE_MODEL="$work/stale/my_clover.toml" > "$work/configure.log"
cmake --build "$work/stale_build" -j 2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
ctest --test-dir "$work/stale_build" --output-on-failure > "$work/ctest.log" || { cat "$work/ctest.log"; exit 1; }
before=$("$work/stale_build/firmware")
test "$(find "$work/stale_build" -name 'five_bar_waypoints.cpp.o' | wc -l)" -eq 1
# Move the first waypoint by a millimetre.
sed -i 's/^0.050000,/0.051000,/' "$work/stale/five_bar_clover.csv"
grep -q '^0.051000,' "$work/stale/five_bar_clover.csv"
cmake --build "$work/stale_build" -j 2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
after=$("$work/stale_build/firmware")
test -n "$before" && test "$before" != "$after" || { echo "stale firmware: $before $after"; exit 1; }
if cmake -S tests/consumer_stale -B "$work/stale_wrong" -DCMAKE_PREFIX_PATH="$work/prefix" \
     -DPFGEN_STALE_MODEL="$work/stale/my_clover.toml" -DPFGEN_STALE_NAME=my_clover \
     > "$work/wrong.log" 2>&1; then
  echo "a NAME that is not the model's was accepted"; exit 1
fi
grep -q 'NAME my_clover is not the name of the model' "$work/wrong.log" || { cat "$work/wrong.log"; exit 1; }
# The installed pfsim, from a folder outside the source tree: the thesis' scenarios of a
# built-in model by its name, and a model file of the user's through a plugin, built once
# with the installed headers (an edited five-bar: r = 0.08 m needs 11.12 N m (11.116), not 15.23).
mkdir "$work/user" "$work/user/scenarios"
(cd "$work/user" && "$work/prefix/bin/pfsim" five_bar --list) > "$work/list.txt"
grep -qx "velocity" "$work/list.txt"
sed 's/^r = 0.05 /r = 0.08 /' models/five_bar.toml > "$work/user/arm.toml"
grep -q "^r = 0.08 " "$work/user/arm.toml"
cp models/scenarios/five_bar.toml "$work/user/scenarios/five_bar.toml"
(cd "$work/user" && "$work/prefix/bin/pfsim" arm.toml --scenario velocity --json \
   --cache "$work/cache") > "$work/user.json"
grep -q '"ok": true' "$work/user.json"
grep -q '"max_abs_u": 11.11' "$work/user.json" || { cat "$work/user.json"; exit 1; }
test -n "$(find "$work/cache/plugins" -name 'five_bar-*.so')"
cmake -S docs/tutorial -B "$work/tutorial" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DMODEL="$PWD/models/five_bar.toml" > "$work/configure.log"
cmake --build "$work/tutorial" -j 2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
ctest --test-dir "$work/tutorial" --output-on-failure
"$work/tutorial/closed_loop"
