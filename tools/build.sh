#!/usr/bin/env bash
# Configures and builds esvo (Release) into build/. Used by demo.sh and test.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${ESVO_BUILD_DIR:-$root/build}"
jobs="${ESVO_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="${ESVO_BUILD_TYPE:-Release}" ${ESVO_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j "$jobs"
