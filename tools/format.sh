#!/usr/bin/env bash
# Applies .clang-format to the C++ sources (src, include, tests), or with --check lists the files
# that differ from it and exits 1 (the test suite runs the check). Needs clang-format (tools/setup.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
command -v clang-format >/dev/null || { echo "format: clang-format missing (run tools/setup.sh)" >&2; exit 2; }
mapfile -t files < <(find src include tests -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.inc' -o -name '*.h' \) \
  -not -path 'tests/data/*' | LC_ALL=C sort)
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! clang-format --style=file "$f" | cmp -s - "$f"; then echo "format: $f differs from .clang-format"; bad=1; fi
  done
  [ "$bad" -eq 0 ] && echo "format: ${#files[@]} files follow .clang-format"
  exit "$bad"
fi
clang-format --style=file -i "${files[@]}"
echo "format: formatted ${#files[@]} files"
