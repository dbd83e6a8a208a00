#!/usr/bin/env bash
# The tree's shape, before anything is built: every C++ file formatted by .clang-format
# (scripts/format.sh), no function over 80 lines and no source file over 800 (scripts/check-sizes.py).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh" clang-format-14 universal-ctags
bash "$here/scripts/format.sh" --check
python3 "$here/scripts/check-sizes.py"
