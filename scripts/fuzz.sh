#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) in ./build-fuzz and runs each for
# SECONDS (default 60), starting from its regression inputs in fuzz/corpus/<name>/ plus a few
# real files from the shared data. Any crash, leak or sanitizer report fails the script; the
# input that caused it is left in build-fuzz/crashes/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
jobs=${OSIMSKIN_JOBS:-$(nproc 2>/dev/null || echo 2)}
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOSIMSKIN_BUILD_FUZZ=ON \
  -DOSIMSKIN_BUILD_TESTS=OFF -DOSIMSKIN_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS='-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined' >/dev/null
targets=$(cd fuzz && ls fuzz_*.cpp | sed 's/\.cpp$//')
cmake --build build-fuzz -j "$jobs" --target $targets
data=${OSIMSKIN_DATA:-../shared/data}
mkdir -p build-fuzz/crashes
status=0
for t in $targets; do
  name=${t#fuzz_}
  seeds=build-fuzz/seeds/$name
  rm -rf "$seeds"; mkdir -p "$seeds"
  [ -d "fuzz/corpus/$name" ] && cp fuzz/corpus/"$name"/* "$seeds"/ 2>/dev/null || true
  case $name in
    osim) find "$data" -name '*.osim' -size -200k | head -n 4 | while read -r f; do cp "$f" "$seeds/"; done || true ;;
    storage) find "$data" \( -name '*.mot' -o -name '*.sto' \) -size -60k | head -n 6 | while read -r f; do cp "$f" "$seeds/"; done || true ;;
    trc) find "$data" -name '*.trc' -size -200k | head -n 3 | while read -r f; do cp "$f" "$seeds/"; done || true ;;
    vtp) find "$data" -name '*.vtp' -size -30k | head -n 6 | while read -r f; do cp "$f" "$seeds/"; done || true ;;
    obj) find "$data" -name 'markers.obj' | head -n 1 | while read -r f; do cp "$f" "$seeds/"; done || true ;;
  esac
  echo "fuzz: $t for ${seconds}s"
  if ! (cd build-fuzz/crashes && ../fuzz/"$t" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
        -timeout=10 -print_final_stats=0 ../seeds/"$name" >../"$t".log 2>&1); then
    echo "fuzz: $t FAILED (see build-fuzz/$t.log; inputs in build-fuzz/crashes/)"; tail -n 30 "build-fuzz/$t.log"
    status=1
  fi
done
exit $status
