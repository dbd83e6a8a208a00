#!/bin/bash
# Through the image: a 400-slice head-CT-like volume of the Leksell G N-localizer box
# with metal streaks in its lower slices registers with no --roi; the wrong pattern and the
# same volume without its rods are never converged. LEKSELL_PART: rods (the volume with its rods),
# norods (without), both (default), poses (8 more seeds and poses, each registered right), or
# norods140 (140 slices without rods, streaks in a third of them); CMakeLists.txt runs them apart.
. "$(dirname "$0")/common.sh"
part=${LEKSELL_PART:-both}

# 256 x 256 x 400 voxels of 1 x 1 x 0.5 mm: soft tissue through every slice, the box's rods in
# the middle slices only, and 6 metal pieces (dental fillings, pins) in the first third of the
# slices, each casting bright and dark streaks across its slices (seed 4 puts 5 of them among
# the rods). Coarse in-plane pixels keep it cheap: about 6 s of CPU to render, 2 to register.
scene=(--pattern leksell-g --size 256,256,400 --spacing 1,1,0.5 --rotation 3,-2,5 --translation 2,-3,4
  --tissue --streaks 6 --seed 4 --progress none)

if [ "$part" = poses ]; then
  # seed, rotation (degrees), translation (mm), metal streak sources: each registers right.
  for pose in "1 8,-4,20 5,10,-6 6" "2 -5,6,-40 -8,4,10 6" "3 2,2,90 0,0,0 6" "5 -3,-7,170 6,-6,3 6" \
    "6 10,5,-120 -3,9,-5 6" "7 15,-10,30 5,10,-6 12" "8 0,0,0 0,0,0 20" "9 -20,3,60 4,-4,8 12"; do
    set -- $pose
    rm -f "$WORK/pose.tfm"
    "$PHANTOM" --pattern leksell-g --size 256,256,400 --spacing 1,1,0.5 --rotation $2 --translation $3 --tissue --streaks $4 \
      --seed $1 --progress none --outputVolume "$WORK/pose.nrrd" --truthTransform "$WORK/pose_truth.tfm" >/dev/null || fail "pose $pose: the phantom"
    "$REG" --input "$WORK/pose.nrrd" --pattern leksell-g --outputTransform "$WORK/pose.tfm" --timeLimit 0 --progress none \
      >"$WORK/out" 2>"$WORK/err" || { fail "pose $pose: exited $?"; head -c 400 "$WORK/err"; echo; continue; }
    "$COMPARE" "$WORK/pose_truth.tfm" "$WORK/pose.tfm" 0.05 0.2 || fail "pose $pose: off the truth"
  done
elif [ "$part" = norods140 ]; then
  # 140 slices of the same scene without rods: its streaks sweep across a few slices as tracks
  # that rise about 3 mm, which must not be taken for rods (exit 4, not 5 "does not fit").
  "$PHANTOM" "${scene[@]/#256,256,400/256,256,140}" --noFiducials --outputVolume "$WORK/norods140.nrrd" >/dev/null \
    || fail "the 140-slice Leksell phantom without rods"
  expect_exit 4 "no frame found" "$REG" --input "$WORK/norods140.nrrd" --pattern leksell-g --outputTransform "$WORK/norods140.tfm" \
    --timeLimit 0 --progress none
  [ ! -e "$WORK/norods140.tfm" ] || fail "the 140-slice Leksell volume without rods wrote a transform"
elif [ "$part" != norods ]; then
"$PHANTOM" "${scene[@]}" --outputVolume "$WORK/leksell.nrrd" --truthTransform "$WORK/truth.tfm" \
  --truthJson "$WORK/truth.json" --truthPoints "$WORK/truth.csv" >/dev/null || fail "the Leksell phantom"

# The volume is what this test claims: rods in the middle slices only, at least 40 slices
# without rods above and below them, and streaks among the rods' slices.
/usr/bin/python3 - "$WORK/truth.json" "$WORK/truth.csv" <<'PY' || fail "the Leksell phantom is not the scene this test claims"
import csv, json, sys
truth = json.load(open(sys.argv[1]))
points = list(csv.DictReader(open(sys.argv[2])))
# The points file numbers only the slices with crossings: the image's slice index from z (axial grid).
slices = sorted({round((float(p["z"]) - truth["origin_lps_mm"][2]) / truth["spacing_mm"][2]) for p in points})
assert slices[0] >= 40 and slices[-1] <= 359, (slices[0], slices[-1])
assert len(slices) == slices[-1] - slices[0] + 1, "a slice among the rods' slices misses them"
z = [float(p["z"]) for p in points]
among = [s for s in truth["streak_sources"] if min(z) <= s["center_lps_mm"][2] <= max(z) and s["bands"] > 0]
assert len(among) >= 3, truth["streak_sources"]
print("rods in slices %d-%d, %d of %d streak sources among them" % (slices[0], slices[-1], len(among), len(truth["streak_sources"])))
PY

# Registered with no region, and no time limit: the deterministic budget alone must end it.
"$REG" --input "$WORK/leksell.nrrd" --pattern leksell-g --outputTransform "$WORK/leksell.tfm" --report "$WORK/leksell.json" \
  --timeLimit 0 --progress none >"$WORK/out" 2>"$WORK/err" || { fail "the Leksell phantom exited $?"; cat "$WORK/err"; }
# Stated tolerance: 0.05 degrees, 0.2 mm anywhere in a 100 mm cube (measured: 0.004 deg, 0.015 mm).
"$COMPARE" "$WORK/truth.tfm" "$WORK/leksell.tfm" 0.05 0.2 || fail "the Leksell phantom's pose is off the truth"
/usr/bin/python3 - "$WORK/leksell.json" "$WORK/truth.json" "$WORK/truth.csv" <<'PY' || fail "the Leksell phantom's report"
import csv, json, sys
r = json.load(open(sys.argv[1]))
truth = json.load(open(sys.argv[2]))
rods = {round((float(p["z"]) - truth["origin_lps_mm"][2]) / truth["spacing_mm"][2]) for p in csv.DictReader(open(sys.argv[3]))}
assert r["status"] == "converged" and r["verdict"]["passed"], (r["status"], r["message"])
assert r["region_of_interest"] is None, r["region_of_interest"]
assert not r["search"]["budget_spent"], r["search"]
# The streaked slices among the rods hold more blobs than rods (9), and are used.
streaked = [s for s in r["slices"] if s["points_found"] > 9 and s["image_slice_index"] in rods]
assert len(streaked) >= 10 and sum(s["used"] for s in streaked) >= 10, [(s["index"], s["points_found"], s["used"]) for s in streaked]
# No slice without rods is used: the blobs of the streaked slices below the box explain nothing.
# (3 slices of margin: a rod's rounded end, 1 mm, shows in the slab past its last crossing.)
outside = [s["image_slice_index"] for s in r["slices"] if s["used"] and not min(rods) - 3 <= s["image_slice_index"] <= max(rods) + 3]
assert not outside, ("slices without rods used", outside)
print("converged: %d of %d slices used, %d hypotheses" % (r["slices_used"], len(r["slices"]), r["search"]["hypotheses"]))
PY

# The wrong pattern on that volume: refused (no frame, does not fit, or ambiguous), never a transform.
for pattern in paper zframe-z003; do
  "$REG" --input "$WORK/leksell.nrrd" --pattern $pattern --outputTransform "$WORK/wrong.tfm" --timeLimit 0 \
    --progress none >"$WORK/stdout" 2>"$WORK/stderr"
  code=$?
  case $code in
    4) grep -qF "no frame found" "$WORK/stderr" || fail "$pattern on the Leksell box: exit 4 without \"no frame found\"" ;;
    5) grep -qF "is the pattern right?" "$WORK/stderr" || fail "$pattern on the Leksell box: exit 5 without \"is the pattern right?\"" ;;
    6) grep -qF "ambiguous" "$WORK/stderr" || fail "$pattern on the Leksell box: exit 6 without \"ambiguous\"" ;;
    *) fail "$pattern on the Leksell box exited $code, expected 4, 5 or 6"; sed 's/^/    /' "$WORK/stderr" ;;
  esac
  echo "     $pattern: exit $code: $(head -c 200 "$WORK/stderr" | tr '\n' ' ')"
  [ ! -e "$WORK/wrong.tfm" ] || fail "$pattern on the Leksell box wrote a transform"
done
fi

# The same volume with the rods removed (tissue, box, metal, streaks and noise as they were): 4.
if [ "$part" != rods ] && [ "$part" != norods140 ]; then
"$PHANTOM" "${scene[@]}" --noFiducials --outputVolume "$WORK/norods.nrrd" >/dev/null || fail "the Leksell phantom without rods"
expect_exit 4 "no frame found" "$REG" --input "$WORK/norods.nrrd" --pattern leksell-g --outputTransform "$WORK/norods.tfm" \
  --timeLimit 0 --progress none
[ ! -e "$WORK/norods.tfm" ] || fail "the Leksell volume without rods wrote a transform"
fi
finish
