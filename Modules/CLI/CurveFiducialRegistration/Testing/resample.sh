#!/bin/bash
# --outputVolume's grids read back: by default the input's own voxels, bit for bit, on its own
# axes moved into robot coordinates (an oblique grid); --resampleGrid robot the robot's axes.
. "$(dirname "$0")/common.sh"
"$PHANTOM" --rotation 15,-10,40 --translation 4,-6,10 --size 64,64,100 --spacing 1.2,1.1,2 --tissue --seed 11 \
  --outputVolume "$WORK/ct.nrrd" >"$WORK/out" 2>&1 || { fail "phantom exited $?"; cat "$WORK/out"; }
"$REG" --input "$WORK/ct.nrrd" --outputVolume "$WORK/input-grid.nrrd" --report "$WORK/report.json" --progress none \
  >"$WORK/out" 2>"$WORK/err" || { fail "registration (default grid) exited $?"; cat "$WORK/err"; }
"$REG" --input "$WORK/ct.nrrd" --outputVolume "$WORK/robot-grid.nrrd" --resampleGrid robot --progress none \
  >"$WORK/out" 2>"$WORK/err" || { fail "registration (--resampleGrid robot) exited $?"; cat "$WORK/err"; }
# With a clip box the input's grid is a sub-block of its voxels (the volume, 200 mm long, is
# longer than the frame's box along z).
"$REG" --input "$WORK/ct.nrrd" --outputVolume "$WORK/frame-grid.nrrd" --resampleRegion frame --progress none \
  >"$WORK/out" 2>"$WORK/err" || { fail "registration (default grid, frame) exited $?"; cat "$WORK/err"; }
/usr/bin/python3 - "$WORK/ct.nrrd" "$WORK/input-grid.nrrd" "$WORK/robot-grid.nrrd" "$WORK/frame-grid.nrrd" "$WORK/report.json" <<'PY' ||
import gzip, json, sys
def read(path):
    fields = {}
    with open(path, "rb") as f:
        while True:
            line = f.readline()
            if line in (b"\n", b""):
                break
            if b": " in line:
                k, v = line.decode().rstrip("\n").split(": ", 1)
                fields[k] = v
        data = f.read()
    if fields["encoding"] == "gzip":
        data = gzip.decompress(data)
    sizes = [int(v) for v in fields["sizes"].split()]
    dirs = [[float(x) for x in v.strip("()").split(",")] for v in fields["space directions"].split()]
    origin = [float(x) for x in fields["space origin"].strip("()").split(",")]
    return fields, sizes, dirs, origin, data
ct, inp, rob, frm = (read(p) for p in sys.argv[1:5])
C = json.load(open(sys.argv[5]))["image_from_robot"]
apply = lambda x: [sum(C[i][k] * x[k] for k in range(3)) + C[i][3] for i in range(3)]
rotate = lambda x: [sum(C[i][k] * x[k] for k in range(3)) for i in range(3)]
near = lambda a, b, tol: all(abs(p - q) < tol for p, q in zip(a, b))
assert inp[0]["space"] == ct[0]["space"] and inp[0]["type"] == ct[0]["type"], (inp[0], ct[0])
# The default grid: the input's size, voxels bit for bit, its axes and origin moved by robot_from_image.
assert inp[1] == ct[1], (inp[1], ct[1])
assert inp[4] == ct[4], "the default grid's voxels are not the input's"
assert near(apply(inp[3]), ct[3], 1e-4), (apply(inp[3]), ct[3])
for j in range(3):
    assert near(rotate(inp[2][j]), ct[2][j], 1e-6), (j, rotate(inp[2][j]), ct[2][j])
# Oblique: the phantom's frame is turned, so the grid's axes are not the robot's.
assert max(abs(inp[2][j][i]) for j in range(3) for i in range(3) if i != j) > 0.1, inp[2]
# The robot's axes: diagonal directions, a larger grid of interpolated voxels.
assert all(abs(rob[2][j][i]) < 1e-12 for j in range(3) for i in range(3) if i != j), rob[2]
assert rob[1][0] * rob[1][1] * rob[1][2] > 1.5 * ct[1][0] * ct[1][1] * ct[1][2], (rob[1], ct[1])
# Clipped to the frame: fewer voxels, the same axes, a sub-block of the input's voxels.
assert frm[2] == inp[2] and all(f <= c for f, c in zip(frm[1], ct[1])) and frm[1] != ct[1], (frm[1], ct[1])
bpp = len(ct[4]) // (ct[1][0] * ct[1][1] * ct[1][2])
# The sub-block's first voxel: its origin in the input's index frame (directions are orthogonal).
d = [a - b for a, b in zip(apply(frm[3]), ct[3])]
start = [round(sum(d[i] * ct[2][j][i] for i in range(3)) / sum(v * v for v in ct[2][j])) for j in range(3)]
nx, ny = ct[1][0], ct[1][1]
fx, fy, fz = frm[1]
for z in range(fz):
    for y in range(fy):
        a = (((start[2] + z) * ny + start[1] + y) * nx + start[0]) * bpp
        b = ((z * fy + y) * fx) * bpp
        assert frm[4][b:b + fx * bpp] == ct[4][a:a + fx * bpp], ("row", y, z, start)
print("default grid", inp[1], "= input; robot grid", rob[1], "; frame block", frm[1], "from", start)
PY
  fail "the written grids are not the input's voxels / the robot's axes"
# A grid that is not one of the two.
expect_exit 2 "resampleGrid" "$REG" --input "$WORK/ct.nrrd" --outputVolume "$WORK/x.nrrd" --resampleGrid diagonal --progress none
finish
