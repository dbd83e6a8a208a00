#!/bin/bash
# A CT phantom of the BRW localizer (three N-plates that three turns and three flips map onto
# each other): --frameAxis alone leaves the three turns about the axis (exit 6, each pose in the
# report, no transform); with --frameFacing it registers on the truth; a hint naming no fiducial
# is refused before any work.
. "$(dirname "$0")/common.sh"

# poses_in REPORT COUNT: the report is ambiguous and lists COUNT poses (its alternatives: the
# pose and the others), each explaining every point the pose does, each judged.
poses_in() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["status"] == "ambiguous", r["status"]
alternatives = r["alternatives"]
assert len(alternatives) == int(sys.argv[2]), len(alternatives)
for a in alternatives:
    assert a["points_used"] == r["points_used"] and a["rms_residual_mm"] < 0.5 and a["verdict_passed"], a
assert "transform" not in r["outputs"] or r["outputs"]["transform"] is None, r["outputs"]
PY
}

# 320 x 320 mm slices (the hexagon is 280 mm across), 40 slices 2 mm apart, soft tissue.
# Seed, rotation (degrees), translation (mm), and the way localizer 3's plate then faces.
for pose in "3 3,-2,5 2,-3,4 anterior" "5 -4,2,125 -5,6,-10 left"; do
  set -- $pose
  name=brw$1
  "$PHANTOM" --pattern brw --size 320,320,40 --spacing 1,1,2 --rotation $2 --translation $3 --tissue --seed $1 \
    --progress none --outputVolume "$WORK/$name.nrrd" --truthTransform "$WORK/${name}_truth.tfm" >/dev/null ||
    fail "$name: the phantom"
  if [ "$1" = 3 ]; then # no hint, and the plate's facing alone, on the first pose only
    expect_exit 6 "5 other pose(s) explain the data" "$REG" --input "$WORK/$name.nrrd" --pattern brw \
      --outputTransform "$WORK/never.tfm" --report "$WORK/${name}_none.json" --progress none
    poses_in "$WORK/${name}_none.json" 6 || fail "$name without a hint: the report"
    # The plate's facing alone leaves it and its flip.
    expect_exit 6 "2 of the 6 poses face the given direction" "$REG" --input "$WORK/$name.nrrd" --pattern brw \
      --frameFacing localizer3-diagonal=$4 --outputTransform "$WORK/never.tfm" --progress none
  fi
  expect_exit 6 "3 of the 6 poses face the given direction" "$REG" --input "$WORK/$name.nrrd" --pattern brw \
    --frameAxis superior --outputTransform "$WORK/never.tfm" --report "$WORK/${name}_axis.json" --progress none
  grep -qF -- "--frameFacing" "$WORK/stderr" || fail "$name: the refusal does not name --frameFacing"
  poses_in "$WORK/${name}_axis.json" 6 || fail "$name with --frameAxis: the report"
  [ ! -e "$WORK/never.tfm" ] || fail "$name: an ambiguous run wrote its transform"
  "$REG" --input "$WORK/$name.nrrd" --pattern brw --frameAxis superior --frameFacing localizer3-diagonal=$4 \
    --outputTransform "$WORK/$name.tfm" --report "$WORK/$name.json" --target 0,0,0 --progress none \
    >"$WORK/out" 2>"$WORK/err" || { fail "$name with both hints exited $?"; cat "$WORK/err"; }
  # Stated tolerance: 0.05 degrees, 0.2 mm anywhere in a 100 mm cube.
  "$COMPARE" "$WORK/${name}_truth.tfm" "$WORK/$name.tfm" 0.05 0.2 || fail "$name: off the truth"
done

expect_exit 2 "\"localizer4-a\" is no fiducial of pattern \"brw\"" "$REG" --input "$WORK/brw3.nrrd" --pattern brw \
  --frameAxis superior --frameFacing localizer4-a=anterior --outputTransform "$WORK/never.tfm" --progress none
expect_exit 2 "is not <fiducial>=<direction>" "$REG" --input "$WORK/brw3.nrrd" --pattern brw \
  --frameFacing anterior --outputTransform "$WORK/never.tfm" --progress none
expect_exit 2 "unknown direction \"front\"" "$REG" --input "$WORK/brw3.nrrd" --pattern brw \
  --frameFacing localizer1-a=front --outputTransform "$WORK/never.tfm" --progress none
[ ! -e "$WORK/never.tfm" ] || fail "a refused run wrote a transform"
finish
