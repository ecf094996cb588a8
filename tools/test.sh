#!/usr/bin/env bash
# The README's test command: setup (Debian packages), build everything, run the whole test suite.
#
# The suite runs on a copy of the source tree (tracked and untracked files, without what .gitignore
# ignores and without .git) in build/isolated/esvo, built in build/isolated/esvo/build. The copy has
# nothing beside it, so a test that reached outside the checkout fails here as it would in a user's
# clone or a release tarball. ESVO_TEST_IN_PLACE=1 builds and tests the tree itself instead.
# Arguments are passed to ctest (e.g. -L unit, -R Eval).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/tools/setup.sh"
if [ "${ESVO_TEST_IN_PLACE:-0}" != 1 ]; then
  copy="${ESVO_TEST_COPY_DIR:-$root/build/isolated/esvo}"
  mkdir -p "$copy"
  # -a keeps modification times, so an unchanged file is not rebuilt; --delete drops removed files
  # (ignored ones such as the copy's own build tree are left alone).
  rsync -a --delete --exclude=/.git --filter=':- .gitignore' "$root/" "$copy/"
  echo "test: testing a copy of the tree in $copy"
  ESVO_TEST_IN_PLACE=1 exec "$copy/tools/test.sh" "$@"
fi
"$root/tools/build.sh"
build="${ESVO_BUILD_DIR:-$root/build}"
cd "$build"
ctest --output-on-failure -j "${ESVO_JOBS:-$(nproc)}" "$@"
