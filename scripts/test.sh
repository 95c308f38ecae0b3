#!/usr/bin/env bash
# One command on a fresh machine: install what is missing, build, run every test; then run
# each libFuzzer target for a bounded time (FUZZ_SECONDS, default 20; 0 skips fuzzing).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
(cd build && ctest --output-on-failure -j "${OSIMSKIN_JOBS:-2}")
if [ "${FUZZ_SECONDS:-20}" != "0" ]; then
  scripts/fuzz.sh "${FUZZ_SECONDS:-20}"
fi
