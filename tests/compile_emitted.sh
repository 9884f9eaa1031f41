#!/usr/bin/env bash
# Compiles every emitted model in generated/ for the host (C++17, strict warnings, no
# exceptions, no RTTI) and for a Cortex-M4 (arm-none-eabi-g++), checks that the objects
# reference no allocation or exception symbols, and writes the stack use per function.
# Usage: tests/compile_emitted.sh OUTDIR [WARNING FLAGS]   (run from the source tree; the
# flags default to the project's set for emitted code, PFGEN_EMITTED_WARNINGS in CMake)
set -euo pipefail
out=${1:?usage: compile_emitted.sh OUTDIR [WARNING FLAGS]}
shift
warnings=${*:--Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wdouble-promotion -Werror}
mkdir -p "$out"
if ! command -v arm-none-eabi-g++ > /dev/null; then
  echo "arm-none-eabi-g++ not found: run scripts/install-deps.sh" >&2
  exit 1
fi
forbidden='malloc|free|calloc|realloc|_Znw|_Zna|_Zdl|_Zda|__cxa_|_Unwind|__gxx_personality'
status=0
: > "$out/stack-usage.txt"
for dir in generated/*/; do
  name=$(basename "$dir")
  src="$dir/$name.cpp"
  g++ -std=c++17 $warnings -fno-exceptions -fno-rtti -O2 \
      -c "$src" -o "$out/$name.host.o"
  arm-none-eabi-g++ -std=c++17 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
      -fno-exceptions -fno-rtti -O2 $warnings -fstack-usage \
      -c "$src" -o "$out/$name.arm.o"
  for object in "$out/$name.host.o" "$out/$name.arm.o"; do
    nm_tool=nm
    [[ $object == *.arm.o ]] && nm_tool=arm-none-eabi-nm
    if "$nm_tool" -u "$object" | grep -E "$forbidden"; then
      echo "FAIL: $object references allocation or exception symbols" >&2
      status=1
    fi
  done
  su="$out/$name.arm.su"
  [[ -f $su ]] || su="$(dirname "$out/$name.arm.o")/$name.arm.su"
  if [[ -f $su ]]; then
    sed "s|^|$name: |" "$su" >> "$out/stack-usage.txt"
  fi
  echo "ok: $name (host and cortex-m4, no allocation or exception symbols)"
done
exit $status
