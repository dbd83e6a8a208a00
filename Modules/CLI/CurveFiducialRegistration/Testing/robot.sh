#!/bin/bash
# The registration beyond its files: to a robot's OpenIGTLink server (a server of the same
# library on 127.0.0.1, cfrIGTLReceiver) and into a DICOM spatial registration object; each
# checked against the report. Environment also: RECEIVER (cfrIGTLReceiver), DCIODVFY, DCMDUMP.
. "$(dirname "$0")/common.sh"
SLICER_CLI="$(dirname "$0")/slicer_cli.py"

"$PHANTOM" --output "$WORK/ct" --size 64,64,40 --spacing 1.2,1.2,2 --rotation 20,-8,65 --translation -4,6,-10 \
  --truthTransform "$WORK/truth.tfm" >"$WORK/out" 2>&1 || { fail "phantom exited $?"; cat "$WORK/out"; }

# A free port of 127.0.0.1 that nobody listens on.
closed_port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')

# 1. Converged: the robot receives image_from_robot (image side in RAS) then the verdict.
rm -f "$WORK/port"
"$RECEIVER" "$WORK/port" "$WORK/received" 60 &
receiver=$!
for _ in $(seq 1 100); do [ -s "$WORK/port" ] && break; sleep 0.1; done
port=$(cat "$WORK/port" 2>/dev/null)
[ -n "$port" ] || fail "the receiver did not start"
"$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --outputTransform "$WORK/image_from_robot.tfm" \
  --report "$WORK/report.json" --outputRegistrationObject "$WORK/reg.dcm" --returnparameterfile "$WORK/returns.params" \
  --progress none >"$WORK/out" 2>"$WORK/err" || { fail "registration with --igtlServer exited $?"; cat "$WORK/err"; }
wait $receiver || fail "the receiver got no connection"
cat "$WORK/received"
python3 - "$WORK/report.json" "$WORK/received" <<'PY' || fail "the robot did not receive the report's image_from_robot in RAS"
import json, sys
report = json.load(open(sys.argv[1]))
lines = [l.split() for l in open(sys.argv[2])]
assert [l[0] for l in lines] == ["TRANSFORM", "STATUS"], lines
assert lines[0][1] == "image_from_robot" and lines[1][1] == "image_from_robot", lines
sent = [float(x) for x in lines[0][2:]]
m = report["image_from_robot"]
for r in range(3):
    for c in range(4):
        expected = (-1 if r < 2 else 1) * m[r][c]  # LPS to RAS on the image side
        assert abs(sent[4 * r + c] - expected) < 1e-5 * (1 + abs(expected)), (r, c, sent[4 * r + c], expected)
assert lines[1][2] == "1" and "converged" in " ".join(lines[1][3:]), lines[1]
PY
"$COMPARE" "$WORK/truth.tfm" "$WORK/image_from_robot.tfm" 0.5 0.5 || fail "the transform is off the truth"

# 2. The registration object and the phantom's CT and MR series as dicom3tools want them; the
# report's robot_from_image in the object, the series referenced.
[ -n "$DCIODVFY" ] || echo "SKIP: dciodvfy not found (dicom3tools): the registration object is not verified by it"
[ -n "$DCMDUMP" ] || echo "SKIP: dcmdump not found (dcmtk): the registration object's matrix is not read back"
# dcentvfy (dicom3tools, beside dciodvfy): one patient, study and series in every file, the
# object's patient and study the same as the series'. No warning is left to accept from either.
DCENTVFY="${DCIODVFY:+$(dirname "$DCIODVFY")/dcentvfy}"
iod_clean() { # iod_clean NAME FILE: neither error nor warning from dciodvfy
  "$DCIODVFY" "$2" >"$WORK/dciodvfy" 2>&1
  grep -q "^Error\|^Warning" "$WORK/dciodvfy" && { fail "dciodvfy reports on $1"; cat "$WORK/dciodvfy"; }
  return 0
}
entities_clean() { # entities_clean NAME FILE...: neither error nor warning from dcentvfy
  local name=$1
  shift
  [ -x "$DCENTVFY" ] || return 0
  "$DCENTVFY" "$@" >"$WORK/dcentvfy" 2>&1
  grep -q "^Error\|^Warning" "$WORK/dcentvfy" && { fail "dcentvfy reports on $name"; head -5 "$WORK/dcentvfy"; }
  return 0
}
if [ -n "$DCIODVFY" ]; then
  [ -x "$DCENTVFY" ] || echo "SKIP: dcentvfy not found beside dciodvfy: the files' entities are not compared"
  iod_clean "the registration object" "$WORK/reg.dcm"
  grep -q "SpatialRegistration" "$WORK/dciodvfy" || { fail "dciodvfy did not take it for a spatial registration"; cat "$WORK/dciodvfy"; }
  entities_clean "the registration object and its series" "$WORK/reg.dcm" "$WORK"/ct/*
  for slice in "$WORK"/ct/*; do iod_clean "the CT phantom's $slice" "$slice"; done
  "$PHANTOM" --output "$WORK/mr" --modality MR --size 48,48,6 --spacing 1.5,1.5,2 >/dev/null 2>&1 || fail "MR phantom exited $?"
  for slice in "$WORK"/mr/*; do iod_clean "the MR phantom's $slice" "$slice"; done
  grep -q "MRImage" "$WORK/dciodvfy" || { fail "dciodvfy did not take the MR phantom for an MR image"; cat "$WORK/dciodvfy"; }
  entities_clean "the MR phantom" "$WORK"/mr/*
fi
# 3. A given robot frame of reference is kept.
"$REG" --input "$WORK/ct" --outputRegistrationObject "$WORK/given.dcm" --robotFrameOfReferenceUID 1.2.826.0.1.3680043.9.7777.42 \
  --progress none >"$WORK/out" 2>"$WORK/err" || { fail "registration with --robotFrameOfReferenceUID exited $?"; cat "$WORK/err"; }
[ -z "$DCMDUMP" ] || "$DCMDUMP" +P 0020,0052 "$WORK/given.dcm" | grep -q "1.2.826.0.1.3680043.9.7777.42" || fail "the robot frame given is not in the object"

# 4. Nobody listening: exit 71, and the files asked for are written all the same.
expect_exit 71 "cannot reach the OpenIGTLink server 127.0.0.1:$closed_port" \
  "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$closed_port" --outputTransform "$WORK/unsent.tfm" --progress none
[ -s "$WORK/unsent.tfm" ] || fail "exit 71 lost the transform file"

# 5. No pose (two points of one slice: under-determined): exit 5, not 71: nothing was even tried.
printf 'slice,x,y,z,nx,ny,nz\n0,10,0,5,0,0,1\n0,-10,3,5,0,0,1\n' >"$WORK/two.csv"
expect_exit 5 "under-determined" "$REG" --points "$WORK/two.csv" --igtlServer "127.0.0.1:$closed_port" \
  --outputTransform "$WORK/unregistered.tfm" --progress none
[ ! -e "$WORK/unregistered.tfm" ] || fail "a failed registration wrote a transform"

# 6. What cannot work is refused before any work.
expect_exit 2 "is not host:port" "$REG" --input "$WORK/ct" --igtlServer robot.local
expect_exit 2 "20 printable" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$closed_port" --igtlDeviceName "a_name_far_too_long_for_it"
expect_exit 2 "give a DICOM directory or file" "$REG" --points "$WORK/two.csv" --outputRegistrationObject "$WORK/x.dcm"
expect_exit 2 "not a DICOM UID" "$REG" --input "$WORK/ct" --outputRegistrationObject "$WORK/x.dcm" --robotFrameOfReferenceUID 1.2.x
# The robot's frame given as the series' own (an object registering a frame to itself): refused
# from the series' headers, before the registration.
image_frame=$(python3 - "$(ls -d "$WORK"/ct/* | head -1)" <<'PY'
import sys
data = open(sys.argv[1], "rb").read()
at = data.index(b"\x20\x00\x52\x00")  # (0020,0052) in explicit or implicit little endian
explicit = data[at + 4:at + 6] == b"UI"
length = int.from_bytes(data[at + 6:at + 8], "little") if explicit else int.from_bytes(data[at + 4:at + 8], "little")
start = at + (8 if explicit else 8)
print(data[start:start + length].rstrip(b"\0 ").decode())
PY
)
expect_exit 2 "the input series' own Frame of Reference UID" \
  "$REG" --input "$WORK/ct" --outputRegistrationObject "$WORK/x.dcm" --robotFrameOfReferenceUID "$image_frame"
grep -q "filter-start" "$WORK/stdout" && fail "the equal frame of reference was refused after the work began"
expect_exit 2 "the input series' own Frame of Reference UID" "$REG" --input "$(ls -d "$WORK"/ct/* | head -1)" \
  --outputRegistrationObject "$WORK/x.dcm" --robotFrameOfReferenceUID "$image_frame"
grep -q "filter-start" "$WORK/stdout" && fail "the equal frame of reference of a file was refused after the work began"
[ ! -e "$WORK/x.dcm" ] || fail "a refused registration object was written"
finish
