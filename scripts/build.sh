#!/usr/bin/env bash
# Configures and builds osimskin in ./build (Release). Extra arguments go to cmake.
# OSIMSKIN_TARGET=name builds that target alone (the demo builds only the program, osimskin_cli).
# OSIMSKIN_WERROR=ON (set by CI) turns warnings into errors; unset, an existing build keeps its
# setting (so the demo after a CI run in the same clone does not rebuild everything).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${OSIMSKIN_JOBS:-$(nproc 2>/dev/null || echo 2)}
werror=()
[ -n "${OSIMSKIN_WERROR:-}" ] && werror=(-DOSIMSKIN_WERROR="$OSIMSKIN_WERROR")
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${werror[@]}" "$@" >/dev/null
target=()
[ -n "${OSIMSKIN_TARGET:-}" ] && target=(--target "$OSIMSKIN_TARGET")
cmake --build build -j "$jobs" "${target[@]}"
