#!/usr/bin/env bash
# Formats the C++ sources with the tree's .clang-format (ITK's style), or with --check lists the
# files that differ from it and fails. Arguments after the flag: files (default: every tracked one).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
check=0
if [ "${1:-}" = "--check" ]; then
  check=1
  shift
fi
formatter=$(command -v clang-format-14 || true)
if [ -z "$formatter" ]; then
  bash scripts/setup.sh clang-format-14
  formatter=$(command -v clang-format-14)
fi
if [ $# -gt 0 ]; then
  files=("$@")
else
  mapfile -t files < <(git ls-files '*.h' '*.hxx' '*.cxx')
fi
if [ "$check" -eq 0 ]; then
  "$formatter" -i "${files[@]}"
  exit 0
fi
unformatted=()
for f in "${files[@]}"; do
  "$formatter" "$f" | cmp -s - "$f" || unformatted+=("$f")
done
if [ ${#unformatted[@]} -gt 0 ]; then
  echo "format: ${#unformatted[@]} file(s) differ from .clang-format: ${unformatted[*]}" >&2
  echo "format: run bash scripts/format.sh to format them" >&2
  exit 1
fi
echo "format: ${#files[@]} files follow .clang-format"
