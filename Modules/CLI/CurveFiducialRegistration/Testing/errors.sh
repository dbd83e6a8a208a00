#!/bin/bash
# Each bad argument and bad input: its exit code (docs/slicer.md) and a message naming it;
# no output file left behind by a run that failed before the registration, and for a refusal only
# the report and the QC picture.
. "$(dirname "$0")/common.sh"
out="$WORK/outputs"
mkdir -p "$out"
outputs=(--outputTransform "$out/t.tfm" --report "$out/r.json" --qcPicture "$out/q.png")

# 2: bad arguments
expect_exit 2 'unknown option "--bogus"' "$REG" --bogus 1
expect_exit 2 'did you mean --algorithm' "$REG" --algorithms robust
expect_exit 2 '--algorithm = "fast" is not one of robust, paper1, paper2' "$REG" --points x.csv --algorithm fast
expect_exit 2 '--noise: "abc" is not a finite number' "$REG" --points x.csv --noise abc
expect_exit 2 '--noise = -1 is outside' "$REG" --points x.csv --noise -1
expect_exit 2 '--target expects a point x,y,z' "$REG" --points x.csv --target 1,2
expect_exit 2 '--roi needs positive half-widths' "$REG" --points x.csv --roi 0,0,0,10,-1,10
expect_exit 2 '--resampleRegion roi needs --roi' "$REG" --points x.csv --resampleRegion roi
expect_exit 2 'is not one of none, fast, small' "$REG" --points x.csv --volumeCompression zip
expect_exit 2 '--input needs a value' "$REG" --input
expect_exit 2 'not both' "$REG" --input a.nrrd --points b.csv
expect_exit 2 'unexpected argument "image.nrrd"' "$REG" image.nrrd
expect_exit 2 '--outputTransform '"$out"'/t.xyz: the file name must end in .tfm, .txt, .h5, .mat' "$REG" --points x.csv --outputTransform "$out/t.xyz"
expect_exit 2 'neither a built-in pattern' "$REG" --points x.csv --pattern nosuchpattern
expect_exit 2 '--seriesUID selects a series' "$REG" --points x.csv --seriesUID 1.2.3
expect_exit 2 '--outputTransform is given twice' "$REG" --points x.csv --outputTransform a.tfm --outputTransform b.tfm
expect_exit 2 '--output is required' "$PHANTOM" --seed 3
expect_exit 2 'the file name must end in .nrrd' "$PHANTOM" --outputVolume "$WORK/phantom.png"
expect_exit 2 '--size needs 3 numbers' "$PHANTOM" --output "$WORK/p.nrrd" --size 10,10
# Missing folders of the phantom's outputs are created; a file in their way is an output error.
"$PHANTOM" --output "$WORK/new/deeper/ct" --size 16,16,4 --spacing 4,4,4 --truthTransform "$WORK/new/truth/t.tfm" \
  >/dev/null 2>"$WORK/stderr" || { fail "phantom into missing folders exited $?"; cat "$WORK/stderr"; }
[ "$(ls "$WORK/new/deeper/ct" | wc -l)" = 4 ] && [ -s "$WORK/new/truth/t.tfm" ] || fail "the phantom is not in the folders made for it"
touch "$WORK/a-file"
expect_exit 7 "--output $WORK/a-file/ct: cannot create its folder $WORK/a-file" "$PHANTOM" --output "$WORK/a-file/ct" --size 16,16,4

# 3: unreadable input
expect_exit 3 "--input $WORK/missing does not exist" "$REG" --input "$WORK/missing" "${outputs[@]}"
echo "not an image" >"$WORK/garbage.nrrd"
expect_exit 3 "--input $WORK/garbage.nrrd" "$REG" --input "$WORK/garbage.nrrd" "${outputs[@]}"
printf 'slice,x,y\n1,2,3\n' >"$WORK/bad.csv"
expect_exit 3 "$WORK/bad.csv:1: the header has no \"z\" column" "$REG" --points "$WORK/bad.csv" "${outputs[@]}"
expect_exit 3 "cannot open the points file" "$REG" --points "$WORK/nosuch.csv" "${outputs[@]}"
echo '{"format": "curve-fiducial-pattern"}' >"$WORK/bad-pattern.json"
expect_exit 3 "--pattern: $WORK/bad-pattern.json" "$REG" --points "$WORK/bad.csv" --pattern "$WORK/bad-pattern.json"
printf 'slice,x,y,z\n0,25,0,0\n0,0,25,0\n0,-25,0,0\n' >"$WORK/three.csv"
expect_exit 3 "--robotFromDevice $WORK/nosuch.tfm" "$REG" --points "$WORK/three.csv" --robotFromDevice "$WORK/nosuch.tfm" "${outputs[@]}"
mkdir -p "$WORK/no-dicom"
expect_exit 3 "holds no DICOM series" "$REG" --input "$WORK/no-dicom" "${outputs[@]}"
# Two DICOM series in one directory and no --seriesUID: the message lists them.
"$PHANTOM" --output "$WORK/s1" --size 16,16,4 --spacing 4,4,4 --seed 1 >/dev/null 2>&1 || fail "phantom s1"
"$PHANTOM" --output "$WORK/s2" --size 16,16,4 --spacing 4,4,4 --seed 2 >/dev/null 2>&1 || fail "phantom s2"
mkdir -p "$WORK/two" && cp "$WORK/s1"/* "$WORK/two/" && for f in "$WORK/s2"/*; do cp "$f" "$WORK/two/s2-$(basename "$f")"; done
expect_exit 3 "--seriesUID" "$REG" --input "$WORK/two" "${outputs[@]}"

# 4: no fiducials: an empty volume, and points outside the region of interest
{ printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 32 32 8\nspacings: 1 1 2\nencoding: raw\nendian: little\n\n'; head -c $((32 * 32 * 8 * 4)) /dev/zero; } >"$WORK/empty.nrrd"
expect_exit 4 "no fiducial cross-sections found" "$REG" --input "$WORK/empty.nrrd" "${outputs[@]}"
expect_exit 4 "inside the region of interest" "$REG" --points "$WORK/three.csv" --roi 500,500,500,10,10,10 "${outputs[@]}"

# 4: no frame found: points that no placement of the pattern explains (a 5 mm pentagon, the frame is 25 mm)
printf 'slice,x,y,z\n0,5,0,0\n0,1.545,4.755,0\n0,-4.045,2.939,0\n0,-4.045,-2.939,0\n0,1.545,-4.755,0\n' >"$WORK/pentagon.csv"
expect_exit 4 "no frame found" "$REG" --points "$WORK/pentagon.csv" "${outputs[@]}"
expect_exit 4 "no frame found" "$REG" --points "$WORK/pentagon.csv" --algorithm paper2 "${outputs[@]}"

# A refusal (4) writes the report and the QC picture, which show why, and never the transform.
[ ! -e "$out/t.tfm" ] || fail "a refused run wrote the transform"
[ -s "$out/q.png" ] || fail "a refused run wrote no QC picture"
/usr/bin/python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); assert r["refusal"]["exit_code"] == 4, r["refusal"]' \
  "$out/r.json" || fail "the refused run's report"
rm -f "$out/r.json" "$out/q.png"

# 7: an output that cannot be written
expect_exit 7 "does not exist or is not writable" "$REG" --points "$WORK/three.csv" --outputTransform "$WORK/no/such/dir/t.tfm"

# Nothing was written by any run that failed before the registration (2, 3, 7).
leftovers=$(ls -A "$out")
[ -z "$leftovers" ] || fail "failed runs left files behind: $leftovers"
finish
