#!/usr/bin/env bash
# The installed package works for a user's project: installs the build tree into a
# temporary prefix, configures tests/consumer/ against it (find_package(pfgen CONFIG)),
# builds it and runs its tests (the emitted self-test and a closed loop); the same for the
# tutorial's project (docs/tutorial/) with models/five_bar.toml.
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
grep -q "Total Tests: 4" <<< "$listed"
grep -q "firmware_puck_circle_test_self_test" <<< "$listed"
cmake -S docs/tutorial -B "$work/tutorial" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DMODEL="$PWD/models/five_bar.toml" > "$work/configure.log"
cmake --build "$work/tutorial" -j 2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
ctest --test-dir "$work/tutorial" --output-on-failure
"$work/tutorial/closed_loop"
