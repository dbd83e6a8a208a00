#!/bin/bash
# A CT-like volume with no frame but many bright fiducial-sized blobs (Testing/noframe.py:
# calcification-like spheres of 3-5 mm through 2-4 slices each) is "no frame found" (exit 4) for
# every pattern that matters, never a pose and never the budget spent (exit 8). FRAMELESS_BLOBS
# and FRAMELESS_PATTERNS choose the cells (CMakeLists.txt runs 8 blobs apart from 15, 25, 40).
. "$(dirname "$0")/common.sh"
here=$(dirname "$0")

for blobs in ${FRAMELESS_BLOBS:-8 15 25 40}; do
  /usr/bin/python3 "$here/noframe.py" "$WORK/noframe$blobs.nrrd" 2 "$blobs" || fail "the frameless volume with $blobs blobs"
  for pattern in ${FRAMELESS_PATTERNS:-zframe-z001 paper leksell-g}; do
    # No time limit: the deterministic budget must end it, however slow the build (sanitizers).
    expect_exit 4 "no frame found" "$REG" --input "$WORK/noframe$blobs.nrrd" --pattern $pattern \
      --outputTransform "$WORK/none.tfm" --progress none --timeLimit 0
    [ ! -e "$WORK/none.tfm" ] || fail "$pattern on a frameless volume with $blobs blobs wrote a transform"
  done
done
finish
