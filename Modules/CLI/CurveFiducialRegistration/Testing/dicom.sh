#!/bin/bash
# Phantom -> DICOM -> registration -> the .tfm read back with ITK and compared to the truth;
# with a calibration, Slicer progress lines and a resampled volume.
. "$(dirname "$0")/common.sh"
"$PHANTOM" --output "$WORK/ct" --rotation 8,-5,120 --translation 3,4,-6 --tilt 10 --tissue --seed 7 \
  --truthTransform "$WORK/truth.tfm" --truthJson "$WORK/truth.json" >"$WORK/out" 2>&1 || { fail "phantom exited $?"; cat "$WORK/out"; }
ls "$WORK/ct" | head -2
"$REG" --input "$WORK/ct" --outputTransform "$WORK/image_from_robot.tfm" --report "$WORK/report.json" \
  --qcPicture "$WORK/qc.png" --target 0,0,0 --progress slicer >"$WORK/out" 2>"$WORK/err" || { fail "registration exited $?"; cat "$WORK/err"; }
cat "$WORK/out"
grep -q "<filter-start>" "$WORK/out" && grep -q "<filter-progress>" "$WORK/out" && grep -q "<filter-end>" "$WORK/out" ||
  fail "no Slicer progress lines on stdout"
"$COMPARE" "$WORK/truth.tfm" "$WORK/image_from_robot.tfm" 0.5 0.5 || fail "the registered transform is off the truth"
# One DICOM file of the series: a single slice registers too (weakly out of plane).
one=$(ls "$WORK/ct" | sed -n 20p)
cp "$WORK/ct/$one" "$WORK/one-slice"
"$REG" --input "$WORK/one-slice" --report "$WORK/one.json" --progress none >"$WORK/out" 2>"$WORK/err" || { fail "one DICOM file: exit $?"; cat "$WORK/err"; }
grep -q '"kind": "dicom-file"' "$WORK/one.json" || fail "one DICOM file: not reported as a DICOM file"
# A calibration: robot_from_device = a shift of 100 mm along x; image_from_robot changes accordingly.
cat >"$WORK/robot_from_device.tfm" <<TFM
#Insight Transform File V1.0
#Transform 0
Transform: AffineTransform_double_3_3
Parameters: 1 0 0 0 1 0 0 0 1 100 0 0
FixedParameters: 0 0 0
TFM
"$REG" --input "$WORK/ct" --robotFromDevice "$WORK/robot_from_device.tfm" --outputTransform "$WORK/calibrated.h5" \
  --outputVolume "$WORK/robot.nrrd" --resampleSpacing 1.5 --resampleGrid robot --report "$WORK/calibrated.json" --progress none >"$WORK/out" 2>"$WORK/err" ||
  { fail "calibrated registration exited $?"; cat "$WORK/err"; }
[ -s "$WORK/robot.nrrd" ] || fail "no resampled volume"
# On the robot's axes, clipped to the frame and gzip-compressed: a smaller grid, inside the
# whole one, same spacing (resample.sh reads the default grid back).
"$REG" --input "$WORK/ct" --robotFromDevice "$WORK/robot_from_device.tfm" --outputVolume "$WORK/frame.nrrd" \
  --resampleSpacing 1.5 --resampleGrid robot --resampleRegion frame --volumeCompression fast --progress none >"$WORK/out" 2>"$WORK/err" ||
  { fail "registration with --resampleRegion frame exited $?"; cat "$WORK/err"; }
/usr/bin/python3 - "$WORK/robot.nrrd" "$WORK/frame.nrrd" <<'PY' || fail "the frame's volume is not a clipped, compressed grid"
import sys
def header(path):
    fields = {}
    with open(path, "rb") as f:
        for line in f:
            if line in (b"\n", b""):
                break
            if b": " in line:
                k, v = line.decode().rstrip("\n").split(": ", 1)
                fields[k] = v
    return fields
whole, frame = header(sys.argv[1]), header(sys.argv[2])
assert frame["encoding"] == "gzip" and whole["encoding"] == "raw", (frame["encoding"], whole["encoding"])
assert frame["space directions"] == whole["space directions"]
ws, fs = [int(v) for v in whole["sizes"].split()], [int(v) for v in frame["sizes"].split()]
assert all(f <= w for f, w in zip(fs, ws)) and fs[0] * fs[1] * fs[2] < ws[0] * ws[1] * ws[2] / 2, (fs, ws)
# The paper's frame: a 50 mm cylinder 75 mm long, tubes and 10 mm around: under 110 mm a side at 1.5 mm.
assert max(fs) * 1.5 < 130, fs
print("frame volume", fs, "of", ws)
PY
grep -q '"robot_from_device": \[' "$WORK/calibrated.json" || fail "the report lacks robot_from_device"
# image_from_robot(x) = image_from_device(x - (100,0,0)): the truth shifted, read from the .h5.
"$COMPARE" "$WORK/truth.tfm" "$WORK/calibrated.h5" 0.5 0.5 100,0,0 || fail "the calibrated transform is not image_from_device o device_from_robot"
/usr/bin/python3 - "$WORK/calibrated.json" <<'PY' || fail "the report's matrices disagree"
import json, sys
r = json.load(open(sys.argv[1]))
A, B, C = r["image_from_device"], r["robot_from_device"], r["image_from_robot"]
for i in range(3):
    # image_from_robot = image_from_device * inverse(robot_from_device), robot_from_device a pure shift
    t = A[i][3] - sum(A[i][k] * B[k][3] for k in range(3))
    assert abs(C[i][3] - t) < 1e-9 and all(abs(C[i][k] - A[i][k]) < 1e-12 for k in range(3)), (C, t)
assert r["status"] == "converged" and r["slices"][0]["plane_normal"] and r["algorithm"]["name"] == "robust"
print("report ok: rms", r["rms_residual_mm"], "mm,", r["slices_used"], "slices used")
PY
finish
