#!/usr/bin/env bash
# Builds the web page template (three.js and web/src bundled into one HTML file) from web/:
# `npm ci` when web/node_modules is missing or older than package-lock.json, then the build.
# Usage: scripts/web-build.sh [OUT.html]   (default web/dist/osimskin-page.html)
set -euo pipefail
web="$(cd "$(dirname "$0")/../web" && pwd)"
cd "$web"
if [[ ! -d node_modules || package-lock.json -nt node_modules/.package-lock.json ]]; then
  npm ci --no-audit --no-fund
fi
if [[ $# -gt 0 ]]; then node build.mjs --out "$1"; else node build.mjs; fi
