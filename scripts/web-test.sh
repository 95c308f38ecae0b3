#!/usr/bin/env bash
# Builds the web page template and runs the browser tests of the exported glTF files and page
# (web/test/*.test.mjs, headless Debian chromium via playwright-core).
# Usage: scripts/web-test.sh [BUILD_DIR]   (default ./build, which must hold the osimskin CLI)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
"$root/scripts/web-build.sh" "$build/web/osimskin-page.html"
cd "$root/web"
OSIMSKIN_CLI="${OSIMSKIN_CLI:-$build/osimskin}" OSIMSKIN_WEB_PAGE="$build/web/osimskin-page.html" npm test
