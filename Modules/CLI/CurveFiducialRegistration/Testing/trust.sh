#!/bin/bash
# Through the tool: never a confident wrong pose, never an endless search.
. "$(dirname "$0")/common.sh"
here=$(dirname "$0")

# A synthetic Z-frame with tissue, tilted slices and --frameAxis superior: the pose facing that
# way, right (main once answered "ambiguous" at 9.7 mm RMS here).
"$PHANTOM" --pattern zframe-z001 --tissue --seed 4 --tilt 15 --calcifications 4 --outputVolume "$WORK/z.nrrd" \
  --truthTransform "$WORK/truth.tfm" --progress none >/dev/null || fail "the Z-frame phantom"
"$REG" --input "$WORK/z.nrrd" --pattern zframe-z001 --frameAxis superior --outputTransform "$WORK/z.tfm" --report "$WORK/z.json" \
  --progress none >"$WORK/out" 2>"$WORK/err" || { fail "the Z-frame phantom with --frameAxis exited $?"; cat "$WORK/err"; }
"$COMPARE" "$WORK/truth.tfm" "$WORK/z.tfm" 0.1 0.1 || fail "the Z-frame phantom's pose is off the truth"
/usr/bin/python3 - "$WORK/z.json" <<'PY' || fail "the Z-frame phantom's report"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["status"] == "converged" and r["rms_residual_mm"] < 0.5, (r["status"], r["rms_residual_mm"])
assert r["verdict"]["passed"] and r["search"]["hypotheses"] > 0, (r["verdict"], r["search"])
assert r["scale_check"] is not None and not r["scale_check"]["warning"], r["scale_check"]
PY

# 8: the time limit spent: its own status, what to do, no transform.
expect_exit 8 "--timeLimit" "$REG" --input "$WORK/z.nrrd" --pattern zframe-z001 --frameAxis superior --timeLimit 0.000001 \
  --outputTransform "$WORK/late.tfm" --progress none
# The clock is read at every hypothesis: a microsecond ends the search at its first, before any pose.
grep -qE "is not trusted|before any placement of the pattern explained the points" "$WORK/stderr" ||
  fail "a spent time limit must say that no pose found so far is trusted"
[ ! -e "$WORK/late.tfm" ] || fail "a search out of time wrote a transform"

# 4: a CT-like volume with bright fiducial-sized blobs and no frame.
/usr/bin/python3 "$here/noframe.py" "$WORK/noframe.nrrd" 2 8 || fail "the frameless volume"
# No time limit: the deterministic budget must end it, however slow the build (sanitizers).
expect_exit 4 "no frame found" "$REG" --input "$WORK/noframe.nrrd" --pattern zframe-z001 --outputTransform "$WORK/none.tfm" \
  --report "$WORK/none.json" --progress none --timeLimit 0
grep -qE "no more than chance|no placement of the pattern explains" "$WORK/stderr" ||
  fail "no frame found must say the best match is no better than chance, or that none explains the points"
[ ! -e "$WORK/none.tfm" ] || fail "a frameless volume wrote a transform"
finish
