#!/bin/bash
# Both tools run as 3D Slicer runs them: the command line built from their own --xml by
# slicer_cli.py the way Slicer's CLI logic builds it (numbers and enumerations always passed
# with their defaults, strings and files only when set, booleans only when true, points and
# regions converted from Slicer's RAS to the LPS the XML asks for, one --target per point).
. "$(dirname "$0")/common.sh"
SLICER_CLI="$(dirname "$0")/slicer_cli.py"

# run_as_slicer EXECUTABLE VALUES_JSON: builds the command line into $WORK/argv and runs it.
run_as_slicer() {
  python3 "$SLICER_CLI" command "$1" "$2" "$WORK/returns.params" >"$WORK/argv" || { fail "slicer_cli.py command $1"; return 1; }
  mapfile -t argv <"$WORK/argv"
  echo "     $(basename "${argv[0]}") ${argv[*]:1}"
  rm -f "$WORK/returns.params"
  "${argv[@]}" >"$WORK/stdout" 2>"$WORK/stderr"
}

# The phantom, with the panel's defaults except what a user would set: its volume and its truth
# are nodes of the scene (Slicer names temporary files for them).
cat >"$WORK/phantom.json" <<JSON
{ "rotation": "15,-10,40", "translation": "4,-6,10", "size": "64,64,40", "spacing": "1.2,1.2,2",
  "tissue": true, "seed": "11", "outputVolume": "$WORK/ct.nrrd", "truthTransform": "$WORK/truth.tfm" }
JSON
run_as_slicer "$PHANTOM" "$WORK/phantom.json" || { fail "the phantom exited $?"; cat "$WORK/stderr"; }
tr '\n' ' ' <"$WORK/argv" | grep -q -- "--seed 11 " || fail "the seed is not passed"
tr '\n' ' ' <"$WORK/argv" | grep -q -- "--bones 3 " || fail "an integer's default is not passed"
grep -qx -- "--tissue" "$WORK/argv" || fail "a true boolean is not passed"
[ -s "$WORK/ct.nrrd" ] || fail "the phantom wrote no volume"

# The registration: the phantom as input volume, three markup points (RAS), and an ROI (RAS)
# about the frame's centre, turned 30 degrees about the scanner's S axis. Then the same with a
# tight ROI turned as the frame is, and with that ROI unturned (which cuts the tilted frame).
python3 - "$WORK" <<'PY' || fail "cannot write the registration's values"
import json, math, sys
work = sys.argv[1]
c = [math.radians(a) for a in (15, -10, 40)]  # the phantom's R = Rz Ry Rx, image_from_device
rx = [[1, 0, 0], [0, math.cos(c[0]), -math.sin(c[0])], [0, math.sin(c[0]), math.cos(c[0])]]
ry = [[math.cos(c[1]), 0, math.sin(c[1])], [0, 1, 0], [-math.sin(c[1]), 0, math.cos(c[1])]]
rz = [[math.cos(c[2]), -math.sin(c[2]), 0], [math.sin(c[2]), math.cos(c[2]), 0], [0, 0, 1]]
mul = lambda a, b: [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
R = mul(rz, mul(ry, rx))
ras = lambda v: [-v[0], -v[1], v[2]]
centre = ras([R[i][2] * 37.5 + (4, -6, 10)[i] for i in range(3)])  # the paper frame's centre, device (0, 0, 37.5)
t = math.radians(30)
common = {"inputVolume": work + "/ct.nrrd", "targets": [[-4, 6, 10], [10.5, -20.25, 40], [0, 0, -30]]}
def write(name, roi):
    values = dict(common, regionOfInterest=roi, outputTransform=work + "/" + name + ".tfm", outputReport=work + "/" + name + ".json")
    json.dump(values, open(work + "/" + name + "-values.json", "w"))
write("turned", {"center": centre, "size": [110, 110, 110],
                 "axes": [[math.cos(t), math.sin(t), 0], [-math.sin(t), math.cos(t), 0], [0, 0, 1]]})
tight = {"center": centre, "size": [60, 60, 85], "axes": [ras([R[i][k] for i in range(3)]) for k in range(3)]}
write("tight", tight)
write("unturned", {"center": centre, "size": tight["size"]})
PY
run_as_slicer "$REG" "$WORK/turned-values.json"
code=$?
[ $code -eq 0 ] || { fail "the registration exited $code"; cat "$WORK/stderr"; }
[ "$(grep -cx -- "--target" "$WORK/argv")" -eq 3 ] || fail "not one --target per point"
grep -qx -- "4,-6,10" "$WORK/argv" || fail "the first point is not in LPS"
grep -qE -- "^[-0-9.]+,[-0-9.]+,[-0-9.]+,55,55,55,-0.866025,0.5,0,-0.5,-0.866025,0,0,0,1$" "$WORK/argv" ||
  fail "the ROI is not Slicer's 15 numbers in LPS"
grep -qx -- "--algorithm" "$WORK/argv" || fail "an enumeration's default is not passed"
grep -qx -- "--seriesUID" "$WORK/argv" && fail "an empty string is passed"
"$COMPARE" "$WORK/truth.tfm" "$WORK/turned.tfm" 0.5 0.5 || fail "the transform is off the truth"

# What Slicer shows after Apply: the return parameters, as it reads them, are the report's.
python3 "$SLICER_CLI" returns "$WORK/returns.params" >"$WORK/returns" || fail "no return parameter file"
cat "$WORK/returns"
python3 - "$WORK/report.json" "$WORK/returns" "$WORK/turned.json" <<'PY' || fail "the return parameters are not the report's figures"
import json, math, sys
report = json.load(open(sys.argv[3]))
returned = dict(l.rstrip("\n").split("=", 1) for l in open(sys.argv[2]))
assert returned["status"] == "converged" == report["status"], returned
for name, key in (("pointsUsed", "points_used"), ("pointsFound", "points_found"), ("slicesUsed", "slices_used")):
    assert int(returned[name]) == report[key], (name, returned[name], report[key])
assert abs(float(returned["rmsResidual"]) - report["rms_residual_mm"]) < 1e-12
tre = [float(x) for x in returned["predictedTRE"].split(",")]
assert len(tre) == 3 and all(abs(a - b) < 1e-12 for a, b in zip(tre, report["predicted_tre_mm"])), tre
assert returned["message"] == report["message"]
assert report["scale_check"] and returned["scaleCheck"] == report["scale_check"]["message"], returned.get("scaleCheck")
targets = [t["image_mm"] for t in report["targets"]]
expected = [[4, -6, 10], [-10.5, 20.25, 40], [0, 0, -30]]
assert len(targets) == 3 and all(abs(a - b) < 1e-9 for t, e in zip(targets, expected) for a, b in zip(t, e)), targets
PY

# The rotation of the ROI is honoured: the tight box turned as the frame holds all of it; the
# same box unturned cuts its ends.
run_as_slicer "$REG" "$WORK/tight-values.json" || { fail "the tight rotated ROI exited $?"; cat "$WORK/stderr"; }
cp "$WORK/returns.params" "$WORK/tight.params"
run_as_slicer "$REG" "$WORK/unturned-values.json"
python3 - "$WORK/tight.params" "$WORK/returns.params" "$WORK/tight.json" <<'PY' || fail "the ROI's rotation is not honoured"
import json, sys
read = lambda f: dict(l.rstrip("\n").split(" = ", 1) for l in open(f))
tight, unturned = read(sys.argv[1]), read(sys.argv[2])
print("points found: turned ROI", tight["pointsFound"], "- unturned", unturned["pointsFound"] or "(none)")
assert tight["status"] == "converged"
assert int(tight["pointsFound"]) > int(unturned["pointsFound"] or 0)
axes = json.load(open(sys.argv[3]))["region_of_interest"]["axes"]
assert abs(axes[2][2]) < 0.99, axes  # the report keeps the box's rotation
PY
finish
