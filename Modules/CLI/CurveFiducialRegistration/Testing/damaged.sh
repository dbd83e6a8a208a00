#!/bin/bash
# Damaged and odd inputs through the tool (docs/dicom-input.md): each refused one exits 3 (2 for
# arguments), names the file and the field, leaves no output and the input intact; each usable
# one registers to the truth, its warnings on stderr and in the report. Environment as common.sh,
# and DCMODIFY (dcmtk's dcmodify).
. "$(dirname "$0")/common.sh"
[ -x "${DCMODIFY:-}" ] || { echo "FAIL: dcmodify (dcmtk) not found"; exit 1; }
"$PHANTOM" --output "$WORK/ct" --rotation 10,0,30 --translation 2,-3,4 --seed 3 \
  --truthTransform "$WORK/truth.tfm" --progress none >/dev/null || { fail "phantom"; finish; }
out="$WORK/out"
mid=IMG_1_0024.dcm # a slice in the middle of the 48

# A fresh copy of the phantom series.
series() {
  rm -rf "${WORK:?}/$1"
  cp -r "$WORK/ct" "$WORK/$1"
}
modify() {
  "$DCMODIFY" -nb "$@" >"$WORK/dcmodify.log" 2>&1 || { fail "dcmodify $*"; cat "$WORK/dcmodify.log"; }
}
checksum() {
  if [ -d "$1" ]; then (cd "$1" && find . -type f -exec md5sum {} + | sort | md5sum); else md5sum <"$1"; fi
}

# refused CODE MESSAGE INPUT [ARGS]: the exit code and message, no output file, the input intact.
refused() {
  refused_as --input "$@" --qcPicture "$out/q.png"
}
# refused_as FLAG CODE MESSAGE INPUT [ARGS]: the same for the input given as FLAG.
refused_as() {
  local flag=$1 code=$2 message=$3 input=$4
  shift 4
  local before
  before=$(checksum "$input")
  rm -rf "$out" && mkdir -p "$out"
  expect_exit "$code" "$message" "$REG" "$flag" "$input" --outputTransform "$out/t.tfm" --report "$out/r.json" \
    --progress none "$@"
  [ -z "$(ls -A "$out")" ] || fail "outputs left after a refusal of $input: $(ls -A "$out")"
  [ "$before" = "$(checksum "$input")" ] || fail "the input changed: $input"
}

# registered DIR WARNING...: exit 0, the transform on the truth, every warning on stderr and in the report.
registered() {
  local dir=$1
  shift
  rm -rf "$out" && mkdir -p "$out"
  if ! "$REG" --input "$dir" --outputTransform "$out/t.tfm" --report "$out/r.json" --progress none >"$WORK/stdout" 2>"$WORK/stderr"; then
    fail "exit $? for $dir"
    sed 's/^/    /' "$WORK/stderr"
    return
  fi
  # A tenth of a millimetre: spreading the slices evenly over a gap moved them 0.5 mm.
  "$COMPARE" "$WORK/truth.tfm" "$out/t.tfm" 0.1 0.1 >"$WORK/compare" || fail "$dir: off the truth: $(cat "$WORK/compare")"
  for w in "$@"; do
    grep -qF -- "warning: $dir/$w" "$WORK/stderr" || { fail "$dir: no warning \"$w\" on stderr"; sed 's/^/    /' "$WORK/stderr"; }
    python3 - "$out/r.json" "$dir/$w" <<'PY' || fail "$dir: the report lacks the warning \"$w\""
import json, sys
warnings = json.load(open(sys.argv[1]))["input"]["warnings"]
sys.exit(0 if any(w.startswith(sys.argv[2]) for w in warnings) else 1)
PY
  done
  echo "ok   registered $(basename "$dir"): $(cat "$WORK/compare"); $# warning(s) named"
}

# ---- Series that are refused: exit 3, the file and the field named ----
series spacing0
for f in "$WORK/spacing0"/*; do modify -m "(0028,0030)=0\\0" "$f"; done
refused 3 "$WORK/spacing0/IMG_1_0000.dcm: Pixel Spacing (0028,0030)" "$WORK/spacing0"
series noipp
for f in "$WORK/noipp"/*; do modify -e "(0020,0032)" "$f"; done
refused 3 "$WORK/noipp/IMG_1_0000.dcm: Image Position Patient (0020,0032): missing" "$WORK/noipp"
series onepos
for f in "$WORK/onepos"/*; do modify -m "(0020,0032)=0\\0\\0" "$f"; done
refused 3 "two slices at one position" "$WORK/onepos"
series huge
for f in "$WORK/huge"/*; do modify -m "(0028,0010)=65535" -m "(0028,0011)=65535" "$f"; done
refused 3 "$WORK/huge/IMG_1_0000.dcm: Pixel Data (7FE0,0010): holds 25088 bytes, but Rows × Columns × Bits Allocated / 8 = 65535 × 65535 × 2 declare 8589672450" "$WORK/huge"
series orientation
modify -m "(0020,0037)=1\\0\\0\\0\\0.98480775\\0.17364818" "$WORK/orientation/$mid"
refused 3 "$WORK/orientation/$mid: Image Orientation Patient (0020,0037): 1\\0\\0\\0\\0.984808\\0.173648, where 47 of the 48 slices have" "$WORK/orientation"
series spacing
modify -m "(0028,0030)=0.8\\0.8" "$WORK/spacing/$mid"
refused 3 "$WORK/spacing/$mid: Pixel Spacing (0028,0030): 0.8\\0.8, where 47 of the 48 slices have 0.7\\0.7" "$WORK/spacing"
# An RT Dose object aborted the process inside GDCM: alone, as a directory or as the file given.
mkdir -p "$WORK/rtdose-only"
cp "$WORK/ct/$mid" "$WORK/rtdose-only/dose.dcm"
modify -m "(0008,0016)=1.2.840.10008.5.1.4.1.1.481.2" -m "(0008,0060)=RTDOSE" "$WORK/rtdose-only/dose.dcm"
refused 3 "holds no DICOM series of images" "$WORK/rtdose-only"
refused 3 "$WORK/rtdose-only/dose.dcm: SOP Class UID (0008,0016): 1.2.840.10008.5.1.4.1.1.481.2 (RT Dose Storage) is not a CT, MR or PET image" "$WORK/rtdose-only/dose.dcm"

# ---- Series that are read: the odd files left out with a warning, each slice at its own place ----
series rtdose
modify -m "(0008,0016)=1.2.840.10008.5.1.4.1.1.481.2" -m "(0008,0060)=RTDOSE" "$WORK/rtdose/$mid"
registered "$WORK/rtdose" "$mid: left out, in no image series: SOP Class UID (0008,0016)"
series bits32 # Bits Allocated 32 over 16-bit pixels: GDCM asserted in its overlay cleanup
modify -m "(0028,0100)=32" "$WORK/bits32/$mid"
registered "$WORK/bits32" "$mid: left out: Bits Stored (0028,0101): 16 with Bits Allocated 32"
series huge1
modify -m "(0028,0010)=65535" -m "(0028,0011)=65535" "$WORK/huge1/$mid"
registered "$WORK/huge1" "$mid: left out: Pixel Data (7FE0,0010)"
series missing
rm "$WORK/missing/IMG_1_0010.dcm" "$WORK/missing/IMG_1_0030.dcm" "$WORK/missing/IMG_1_0031.dcm"
registered "$WORK/missing" "IMG_1_0011.dcm: Image Position Patient (0020,0032): a step of 3.000 mm" \
  "IMG_1_0032.dcm: Image Position Patient (0020,0032): a step of 4.500 mm"
series zerobyte
: >"$WORK/zerobyte/IMG_1_0010.dcm"
registered "$WORK/zerobyte" "IMG_1_0010.dcm: left out, in no image series: is empty (0 bytes)" "IMG_1_0011.dcm: Image Position Patient (0020,0032): a step"
series unreadable
rm "$WORK/unreadable/IMG_1_0010.dcm"
ln -s "$WORK/nowhere.dcm" "$WORK/unreadable/IMG_1_0010.dcm"
registered "$WORK/unreadable" "IMG_1_0010.dcm: left out, in no image series: cannot be read: No such file or directory"
series truncated
head -c 20000 "$WORK/ct/IMG_1_0010.dcm" >"$WORK/truncated/IMG_1_0010.dcm"
registered "$WORK/truncated" "IMG_1_0010.dcm: left out: Pixel Data (7FE0,0010): the file ends"
series garbage # a file meta element of VR UI and length 0xFFFF: GDCM's parser asserted on it
{ head -c 128 /dev/zero && printf 'DICM\x02\x00\x10\x00UI\xff\xff'; } >"$WORK/garbage/IMG_1_0010.dcm"
registered "$WORK/garbage" "IMG_1_0010.dcm: left out, in no image series: is not a well-formed DICOM file: the file ends inside the file meta group"
# The registration object opened every file of the directory again, the broken one too (abort).
"$REG" --input "$WORK/garbage" --outputRegistrationObject "$out/reg.dcm" --progress none >"$WORK/stdout" 2>"$WORK/stderr" ||
  { fail "the registration object beside a broken file: exit $?"; tail -n 3 "$WORK/stderr"; }
[ -s "$out/reg.dcm" ] && echo "ok   the registration object references the slices read, not the broken file" || fail "no registration object"
series duplicate
cp "$WORK/duplicate/IMG_1_0010.dcm" "$WORK/duplicate/copy-of-10.dcm" # of two copies, the first by name is kept
registered "$WORK/duplicate" "copy-of-10.dcm: SOP Instance UID (0008,0018): a copy of $WORK/duplicate/IMG_1_0010.dcm"
python3 - "$out/r.json" <<'PY' || fail "the report does not list each slice's file and position"
import json, sys
r = json.load(open(sys.argv[1]))
slices = r["slices"]
assert len(slices) == 48, len(slices)
assert all(s["id"] == "IMG_1_%04d.dcm" % k for k, s in enumerate(slices)), [s["id"] for s in slices]
steps = [b["position_mm"] - a["position_mm"] for a, b in zip(slices, slices[1:])]
assert all(abs(abs(s) - 1.5) < 1e-3 for s in steps), steps
PY

# ---- Outputs that are inputs, arguments that cannot work: exit 2 before any work ----
"$PHANTOM" --output "$WORK/vol.nrrd" --seed 3 --truthPoints "$WORK/points.json" --progress none >/dev/null || fail "phantom volume"
ln -sf "$WORK/vol.nrrd" "$WORK/link.nrrd"
ln -f "$WORK/vol.nrrd" "$WORK/hard.nrrd"
before=$(md5sum "$WORK/vol.nrrd" "$WORK/points.json")
expect_exit 2 "--outputVolume $WORK/vol.nrrd is the input --input $WORK/vol.nrrd: writing it would destroy the input" \
  "$REG" --input "$WORK/vol.nrrd" --outputVolume "$WORK/vol.nrrd" --progress none
expect_exit 2 "--outputVolume $WORK/link.nrrd is the input --input $WORK/vol.nrrd (a link to it" \
  "$REG" --input "$WORK/vol.nrrd" --outputVolume "$WORK/link.nrrd" --progress none
expect_exit 2 "--outputVolume $WORK/hard.nrrd is the input --input $WORK/vol.nrrd (a link to it" \
  "$REG" --input "$WORK/vol.nrrd" --outputVolume "$WORK/hard.nrrd" --progress none
expect_exit 2 "--report $WORK/points.json is the input --points $WORK/points.json" \
  "$REG" --points "$WORK/points.json" --report "$WORK/points.json" --progress none
expect_exit 2 "--outputRegistrationObject $WORK/ct/$mid is the input --input $WORK/ct/$mid" \
  "$REG" --input "$WORK/ct" --outputRegistrationObject "$WORK/ct/$mid" --progress none
[ "$before" = "$(md5sum "$WORK/vol.nrrd" "$WORK/points.json")" ] || fail "an input changed"
[ -L "$WORK/link.nrrd" ] || fail "the link was replaced"
# The resampled grid is judged before the registration (exit 2), not after it.
# The default grid (the input's axes) and the robot's.
expect_exit 2 "--resampleSpacing 0.0001 mm: the volume resampled into robot coordinates (--resampleGrid input, --resampleRegion input) could need" \
  "$REG" --input "$WORK/vol.nrrd" --outputVolume "$WORK/resampled.nrrd" --resampleSpacing 0.0001 --progress slicer
grep -q "Registering\|Solving" "$WORK/stdout" && fail "--resampleSpacing 0.0001: refused only after the registration"
for spacing in 0.0001 1e-300; do
  expect_exit 2 "--resampleSpacing $spacing mm: the volume resampled into robot coordinates (--resampleGrid robot, --resampleRegion input) could need" \
    "$REG" --input "$WORK/vol.nrrd" --outputVolume "$WORK/resampled.nrrd" --resampleSpacing "$spacing" --resampleGrid robot --progress slicer
  grep -q "Registering\|Solving" "$WORK/stdout" && fail "--resampleSpacing $spacing: refused only after the registration"
done
# Clipped to the frame's box, the grid is bounded by that box: a finer spacing fits than for the
# whole input (the smallest spacing named is smaller), still judged before the registration.
input_min=$(sed -n 's/.*give --resampleSpacing \([0-9.e+-]*\) or more.*/\1/p' "$WORK/stderr")
expect_exit 2 "(--resampleGrid robot, --resampleRegion frame) could need" \
  "$REG" --input "$WORK/vol.nrrd" --outputVolume "$WORK/resampled.nrrd" --resampleSpacing 0.0001 --resampleGrid robot --resampleRegion frame --progress slicer
grep -q "Registering\|Solving" "$WORK/stdout" && fail "--resampleRegion frame: refused only after the registration"
frame_min=$(sed -n 's/.*give --resampleSpacing \([0-9.e+-]*\) or more.*/\1/p' "$WORK/stderr")
awk -v a="$frame_min" -v b="$input_min" 'BEGIN { exit !(a > 0 && a < b) }' ||
  fail "the frame's box should allow a finer spacing ($frame_min mm) than the whole input ($input_min mm)"
echo "ok   smallest spacing that fits: $input_min mm for the input, $frame_min mm for the frame's box"
expect_exit 2 "--outputVolume needs an image input" "$REG" --points "$WORK/points.json" --outputVolume "$WORK/resampled.nrrd" --progress none
[ ! -e "$WORK/resampled.nrrd" ] || fail "a resampled volume was written"

# ---- Text inputs through the tool: a BOM read, NUL bytes and out-of-range numbers refused ----
"$PHANTOM" --output "$WORK/text.nrrd" --size 40,40,40 --spacing 2,2,2 --rotation 12,-4,200 --translation 2,-3,5 \
  --truthTransform "$WORK/text-truth.tfm" --truthPoints "$WORK/text.csv" --progress none >/dev/null || fail "phantom text.csv"
# registered_points WHAT POINTS [ARGS]: exit 0 and the transform on text.csv's truth.
registered_points() {
  local what=$1 points=$2
  shift 2
  rm -rf "$out" && mkdir -p "$out"
  if "$REG" --points "$points" --outputTransform "$out/t.tfm" --progress none "$@" >"$WORK/stdout" 2>"$WORK/stderr" &&
    "$COMPARE" "$WORK/text-truth.tfm" "$out/t.tfm" 0.1 0.1 >"$WORK/compare"; then
    echo "ok   $what registered: $(cat "$WORK/compare")"
  else
    fail "$what: $(cat "$WORK/stderr" "$WORK/compare" 2>/dev/null)"
  fi
}
{ printf '\xef\xbb\xbf' && cat "$WORK/text.csv"; } >"$WORK/bom.csv"
registered_points "a points file with a UTF-8 BOM" "$WORK/bom.csv"
# Line 2's first coordinate (the second field of the first data row) damaged three ways.
damage_x() {
  python3 - "$WORK/text.csv" "$1" "$2" <<'PY'
import sys
lines = open(sys.argv[1], "rb").read().split(b"\n")
row = lines[1].split(b",")
x = 1 + [c.strip() for c in lines[0].split(b",")][1:].index(b"x")
row[x] = sys.argv[3].encode().replace(b"NUL", b"\0")
lines[1] = b",".join(row)
open(sys.argv[2], "wb").write(b"\n".join(lines))
PY
}
damage_x "$WORK/nul.csv" "1NUL5"
refused_as --points 3 "$WORK/nul.csv: holds a NUL byte on line 2" "$WORK/nul.csv"
damage_x "$WORK/far.csv" "1e308"
refused_as --points 3 "$WORK/far.csv:2: x = \"1e308\" is out of range" "$WORK/far.csv"
damage_x "$WORK/overflow.csv" "1e309"
refused_as --points 3 "$WORK/overflow.csv:2: x = \"1e309\" is out of range: it overflows a double" "$WORK/overflow.csv"
PATTERNS=$(cd "$(dirname "$0")/../../../../Examples/Patterns" && pwd)
# Normals of any size are directions (the axial 0,0,1 scaled by a huge and a subnormal factor).
for scale in 1.7e308 1e-320; do
  awk -F, -v OFS=, -v s="$scale" 'NR == 1 { print; next } { $8 = s; print }' \
    "$WORK/text.csv" >"$WORK/normals.csv"
  registered_points "normals 0,0,$scale" "$WORK/normals.csv"
done
# A pattern file: a BOM read (the same pose as the built-in), a far point named by its field.
{ printf '\xef\xbb\xbf' && cat "$PATTERNS/paper.json"; } >"$WORK/bom-pattern.json"
registered_points "a pattern file with a UTF-8 BOM" "$WORK/text.csv" --pattern "$WORK/bom-pattern.json"
python3 - "$PATTERNS/paper.json" "$WORK/far-pattern.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["fiducials"][0]["point"] = [1e308, 0, 0]
json.dump(p, open(sys.argv[2], "w"))
PY
refused_as --points 3 "far-pattern.json" "$WORK/text.csv" --pattern "$WORK/far-pattern.json"
grep -qF "fiducials[0].point" "$WORK/stderr" && grep -qF "out of range" "$WORK/stderr" ||
  { fail "the far pattern point is not named as out of range"; sed 's/^/    /' "$WORK/stderr"; }

# ---- Every output flushed before its rename into place, its directory flushed after ----
if command -v strace >/dev/null; then
  rm -rf "$out" && mkdir -p "$out"
  # (LeakSanitizer cannot run under ptrace: off for this one run of a sanitizer build.)
  ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0" \
    strace -f -e trace=openat,fsync,rename,renameat,renameat2 -o "$WORK/strace" "$REG" --points "$WORK/text.csv" \
    --outputTransform "$out/t.tfm" --report "$out/r.json" --progress none >/dev/null 2>"$WORK/stderr" || fail "the traced run: exit $?"
  python3 - "$WORK/strace" "$out" t.tfm r.json <<'PY' && echo "ok   each output flushed, renamed into place, its directory flushed" || fail "outputs not flushed"
import re, sys
lines, out = open(sys.argv[1]).read().splitlines(), sys.argv[2]
fds, synced, events = {}, set(), []  # fd -> path; paths fsync'ed; (kind, path) in order
for l in lines:
    m = re.search(r'openat\(AT_FDCWD, "([^"]*)", [^)]*\) = (\d+)', l)
    if m:
        fds[m.group(2)] = m.group(1)
    m = re.search(r'fsync\((\d+)\) += 0', l)
    if m and m.group(1) in fds:
        events.append(("fsync", fds[m.group(1)]))
    m = re.search(r'rename\("([^"]*)", "([^"]*)"\) = 0', l)
    if m:
        events.append(("rename", m.group(1), m.group(2)))
for name in sys.argv[3:]:
    final = out + "/" + name
    at = [i for i, e in enumerate(events) if e[0] == "rename" and e[2] == final]
    assert at, (name, "never renamed into place")
    i = at[-1]
    assert ("fsync", events[i][1]) in events[:i], (name, "not flushed before its rename")
    assert ("fsync", out) in events[i + 1:], (name, "its directory not flushed after the rename")
PY
else
  fail "strace is missing (scripts/setup.sh installs it)"
fi

# ---- A run killed at any moment leaves no temporary file ----
for delay in 0.1 0.3 0.6 1.0; do
  rm -rf "$out" && mkdir -p "$out"
  "$REG" --input "$WORK/ct" --outputTransform "$out/t.tfm" --report "$out/r.json" --qcPicture "$out/q.png" \
    --outputVolume "$out/v.nrrd" --progress none >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -TERM "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  left=$(ls -A "$out" | grep -v -x -e t.tfm -e r.json -e q.png -e v.nrrd)
  [ -z "$left" ] || fail "killed after ${delay} s, left: $left"
done
echo "ok   killed runs leave no temporaries"
finish
