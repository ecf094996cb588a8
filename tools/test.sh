#!/usr/bin/env bash
# The README's test command: setup (Debian packages), build, run the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/tools/setup.sh"
"$root/tools/build.sh"
build="${ESVO_BUILD_DIR:-$root/build}"
cd "$build"
ctest --output-on-failure -j "${ESVO_JOBS:-$(nproc)}" "$@"
