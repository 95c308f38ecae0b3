#!/usr/bin/env bash
# Configures and builds osimskin in ./build (Release). Extra arguments go to cmake.
# OSIMSKIN_WERROR=ON (set by CI) turns warnings into errors.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${OSIMSKIN_JOBS:-$(nproc 2>/dev/null || echo 2)}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DOSIMSKIN_WERROR="${OSIMSKIN_WERROR:-OFF}" "$@" >/dev/null
cmake --build build -j "$jobs"
