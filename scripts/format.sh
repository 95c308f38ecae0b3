#!/usr/bin/env bash
# Formats every C++ source with the repository's .clang-format (clang-format 14, Debian's);
# --check changes nothing and fails, naming the files, where a source is not formatted.
set -euo pipefail
cd "$(dirname "$0")/.."
format=$(command -v clang-format-14 || command -v clang-format)
mapfile -t files < <(git ls-files 'src/*.cpp' 'src/*.hpp' 'bench/*.cpp' 'bench/*.hpp' 'fuzz/*.cpp' 'tests/*.cpp' 'tests/*.hpp')
if [ "${1:-}" = "--check" ]; then
  if ! out=$("$format" --dry-run -Werror "${files[@]}" 2>&1); then
    printf 'not formatted (run scripts/format.sh):\n' >&2
    printf '%s\n' "$out" | grep -o '^[^:]*\.[ch]pp' | sort -u | sed 's/^/  /' >&2
    exit 1
  fi
else
  "$format" -i "${files[@]}"
fi
