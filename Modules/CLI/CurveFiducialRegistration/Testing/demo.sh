#!/bin/bash
# The README's first command: no arguments at all runs the demo (into a new directory of $TMPDIR).
. "$(dirname "$0")/common.sh"
TMPDIR="$WORK" "$REG" >"$WORK/out" 2>"$WORK/err" || { fail "the demo exited $?"; cat "$WORK/err"; }
cat "$WORK/out"
demos=("$WORK"/CurveFiducialDemo-*)
[ ${#demos[@]} -eq 1 ] && [ -d "${demos[0]}" ] || fail "the demo made no directory in \$TMPDIR"
mv "${demos[0]}" "$WORK/demo"
grep -q "Recovered against the truth" "$WORK/out" || fail "no comparison with the truth"
for f in dicom truth.json truth_image_from_device.tfm image_from_robot.tfm report.json qc.png; do
  [ -e "$WORK/demo/$f" ] || fail "the demo did not write $f"
done
# The recovered pose against the truth, read back from the transform files with ITK.
"$COMPARE" "$WORK/demo/truth_image_from_device.tfm" "$WORK/demo/image_from_robot.tfm" 0.5 0.5 || fail "the demo's pose is off"
# The printed errors are the same figures.
rotation=$(sed -n 's/.*error *rotation \([0-9.]*\) deg.*/\1/p' "$WORK/out")
awk -v r="$rotation" 'BEGIN { exit !(r != "" && r < 0.5) }' || fail "printed rotation error \"$rotation\""
grep -q '"schema": "curve-fiducial-registration-report/1"' "$WORK/demo/report.json" || fail "the report has no schema"
# A PNG signature.
[ "$(head -c 8 "$WORK/demo/qc.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "qc.png is not a PNG"
# Any argument is not the demo: 3D Slicer's Apply without an input volume passes the defaults.
"$REG" --pattern paper --algorithm robust --frameAxis none --noise 0 --resampleSpacing 0 --progress auto \
  --outputTransform "$WORK/slicer.tfm" >"$WORK/out" 2>"$WORK/err"
code=$?
[ $code -eq 2 ] || fail "defaults without an input exited $code, not 2"
grep -q "no input" "$WORK/err" || fail "no \"no input\" message: $(cat "$WORK/err")"
[ ! -e "$WORK/slicer.tfm" ] || fail "a transform was written without an input"
[ "$(ls -d "$WORK"/CurveFiducialDemo-* 2>/dev/null | wc -l)" -eq 0 ] || fail "the demo ran for a call with arguments"
finish
