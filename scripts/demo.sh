#!/usr/bin/env bash
# One command on a fresh machine: install what is missing, build, run the main job on the
# embedded default (the gait2392 walk in ../shared/data). Output goes to ./osimskin-demo.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# The program alone: the tests, benchmarks and fuzzers are the test script's to build.
OSIMSKIN_TARGET=osimskin_cli scripts/build.sh
exec build/osimskin demo -o osimskin-demo "$@"
