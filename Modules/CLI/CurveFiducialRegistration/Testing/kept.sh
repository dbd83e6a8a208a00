#!/bin/bash
# With --outputVolume or --qcPicture a DICOM series is detected slice by slice as it is decoded
# while the slices are kept in the volume (itk::DicomSeriesVolumeKeeper): the volume written is
# the series' own voxels (each file's stored values + its intercept); a series whose later slice
# widens to float is read whole after all and still writes the right (float) volume; the
# resampled grid is still refused before the registration. Environment as common.sh, and
# DCMODIFY (dcmtk's dcmodify).
. "$(dirname "$0")/common.sh"
[ -x "${DCMODIFY:-}" ] || { echo "FAIL: dcmodify (dcmtk) not found"; exit 1; }
"$PHANTOM" --output "$WORK/ct" --rotation 8,-5,120 --translation 3,4,-6 --tissue --seed 7 --truthTransform "$WORK/truth.tfm" \
  --progress none >"$WORK/out" 2>&1 || { fail "phantom exited $?"; cat "$WORK/out"; }
"$REG" --input "$WORK/ct" --outputTransform "$WORK/kept.tfm" --outputVolume "$WORK/kept.nrrd" --qcPicture "$WORK/kept.png" \
  --report "$WORK/kept.json" --progress none >"$WORK/out" 2>"$WORK/err" || { fail "registration (kept) exited $?"; cat "$WORK/err"; }
"$COMPARE" "$WORK/truth.tfm" "$WORK/kept.tfm" 0.5 0.5 || fail "the registered transform is off the truth"
# The QC picture alone keeps the volume too: the same picture.
"$REG" --input "$WORK/ct" --qcPicture "$WORK/qc-only.png" --progress none >"$WORK/out" 2>"$WORK/err" ||
  { fail "registration (--qcPicture only) exited $?"; cat "$WORK/err"; }
cmp -s "$WORK/kept.png" "$WORK/qc-only.png" || fail "the QC picture differs with and without --outputVolume"

# Slice 30 with an intercept that takes its values past short: the stream gives up there, the
# series is read whole as float.
cp -r "$WORK/ct" "$WORK/widened"
"$DCMODIFY" -nb -m "(0028,1052)=32000" "$WORK/widened/IMG_1_0030.dcm" >"$WORK/out" 2>&1 || { fail "dcmodify"; cat "$WORK/out"; }
"$REG" --input "$WORK/widened" --outputVolume "$WORK/widened.nrrd" --qcPicture "$WORK/widened.png" --progress none \
  >"$WORK/out" 2>"$WORK/err" || { fail "registration (widened) exited $?"; cat "$WORK/err"; }
[ -s "$WORK/widened.png" ] || fail "no QC picture of the widened series"

# Each written volume's slices are the files' stored values + intercept, one file each, in order.
/usr/bin/python3 - "$WORK/ct" "$WORK/kept.nrrd" "$WORK/widened.nrrd" <<'PY' || fail "a written volume is not the series' voxels"
import array, os, struct, sys
series, kept, widened = sys.argv[1:4]
def nrrd(path):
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
    assert fields["encoding"] == "raw" and fields.get("endian", "little") == "little", fields
    return fields, [int(v) for v in fields["sizes"].split()], data
def stored(path, n):  # the pixel data: the file's last element, signed 16 bits
    data = open(path, "rb").read()[-2 * n:]
    return array.array("h", data)
files = sorted(os.listdir(series))
def check(path, kind, intercepts):
    fields, (nx, ny, nz), data = nrrd(path)
    assert fields["type"] == kind, (path, fields["type"])
    assert nz == len(files), (nz, len(files))
    code = "h" if kind == "short" else "f"
    values = array.array(code, data)
    n = nx * ny
    expected = {}
    for f in files:
        b = intercepts.get(f, -1024)
        expected[f] = array.array(code, [v + b for v in stored(os.path.join(series, f), n)])
    order = []
    for k in range(nz):
        got = values[k * n:(k + 1) * n]
        match = [f for f in files if expected[f] == got]
        assert len(match) == 1, (path, "slice", k, "matches", match)
        order.append(match[0])
    assert order in (files, files[::-1]), (path, order)
    print(path, kind, nx, ny, nz, "= the files' voxels")
check(kept, "short", {})
check(widened, "float", {"IMG_1_0030.dcm": 32000})
PY

# The resampled grid is still judged before the registration, with its own message and exit code.
expect_exit 2 "give --resampleSpacing" "$REG" --input "$WORK/ct" --outputVolume "$WORK/x.nrrd" --resampleSpacing 0.0001 --progress none
[ ! -e "$WORK/x.nrrd" ] || fail "a refused grid left an output"
finish
