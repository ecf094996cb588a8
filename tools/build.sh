#!/usr/bin/env bash
# Configures and builds esvo (Release) into build/ (ESVO_BUILD_DIR). Used by demo.sh and test.sh.
#   tools/build.sh             every target: library, esvo-cli, tests, benchmarks
#   tools/build.sh esvo-cli    only the named targets and what they need
# ESVO_BUILD_TYPE, ESVO_CMAKE_ARGS and ESVO_JOBS (default: all cores) adjust the build.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${ESVO_BUILD_DIR:-$root/build}"
jobs="${ESVO_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="${ESVO_BUILD_TYPE:-Release}" ${ESVO_CMAKE_ARGS:-} >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j "$jobs" "${targets[@]}"
