#!/usr/bin/env bash
# Regenerates generated/NAME/ for every model in models/ (run from anywhere).
# Usage: scripts/regenerate.sh [PFGEN]   (default: build/generator/pfgen)
set -euo pipefail
cd "$(dirname "$0")/.."
pfgen=${1:-build/generator/pfgen}
for model in models/*.toml; do
  name=$(basename "$model" .toml)
  "$pfgen" generate "$model" -o "generated/$name"
done
