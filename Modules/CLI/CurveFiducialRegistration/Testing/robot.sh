#!/bin/bash
# The registration beyond its files: to a robot's OpenIGTLink server (a server of the same
# library on 127.0.0.1, cfrIGTLReceiver), to the BRP robot's calibration phase (cfrBRPRobotSimulator)
# and into a DICOM spatial registration object; each checked against the report. Both servers
# read the wire from the specification. Environment also: RECEIVER, BRPROBOT, DCIODVFY, DCMDUMP.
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

# start_server PORTFILE program args...: a test server in the background ($server), its port ($port).
start_server() {
  local portfile=$1
  shift
  rm -f "$portfile"
  "$@" &
  server=$!
  for _ in $(seq 1 100); do [ -s "$portfile" ] && break; sleep 0.1; done
  port=$(cat "$portfile" 2>/dev/null)
  [ -n "$port" ] || fail "$1 did not start"
}

# 6. Header version 2: extended header, the content, the metadata MRMLNodeName and TransformStatus.
start_server "$WORK/port" "$RECEIVER" "$WORK/port" "$WORK/received2" 30
"$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --igtlHeaderVersion 2 --igtlDeviceName RobotToImage \
  --report "$WORK/report2.json" --progress none >"$WORK/out" 2>"$WORK/err" || { fail "header version 2 exited $?"; cat "$WORK/err"; }
wait $server || fail "the receiver got no connection (version 2)"
python3 - "$WORK/report2.json" "$WORK/received2" <<'PY' || { fail "the version-2 messages are not as sent"; cat "$WORK/received2"; }
import json, sys
report = json.load(open(sys.argv[1]))
lines = [l.split() for l in open(sys.argv[2])]
assert [l[0] for l in lines] == ["TRANSFORM", "META", "STATUS", "META"], lines
assert lines[1][1:] == ["TRANSFORM", "MRMLNodeName=RobotToImage", "TransformStatus=OK"], lines[1]
assert lines[3][1:] == ["STATUS", "MRMLNodeName=RobotToImage"], lines[3]
sent, m = [float(x) for x in lines[0][2:]], report["image_from_robot"]
assert all(abs(sent[4 * r + c] - (-1 if r < 2 else 1) * m[r][c]) < 1e-4 for r in range(3) for c in range(4)), sent
PY

# 7. A peer that closes or resets at once has not taken the registration: exit 72 (or 71 when
# the reset comes before the first byte), never converged, the summary printed all the same.
for mode in close reset close reset; do
  start_server "$WORK/port" "$RECEIVER" "$WORK/port" "$WORK/dropped" 30 $mode
  "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --returnparameterfile "$WORK/dropped.params" \
    --progress none >"$WORK/stdout" 2>"$WORK/stderr"
  code=$?
  wait $server
  echo "a peer that ${mode}s at once: exit $code: $(head -c 200 "$WORK/stderr")"
  [ $code = 72 ] || [ $code = 71 ] || fail "a peer that ${mode}s at once: exit $code, expected 72 or 71"
  grep -q "127.0.0.1:$port" "$WORK/stderr" || fail "the message does not name the server"
  grep -q "converged" "$WORK/dropped.params" && fail "a peer that ${mode}s at once got 'converged'"
  grep -q "rms" "$WORK/stdout" || fail "exit $code printed no summary"
done

# 8. The BRP robot's calibration session: accepted, the robot's matrix the one sent, reset on disconnect.
start_server "$WORK/bport" "$BRPROBOT" "$WORK/bport" "$WORK/brp.log" 3
"$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --igtlProtocol brp --igtlTimeout 3 --report "$WORK/brp.json" \
  --progress none >"$WORK/out" 2>"$WORK/err" || { fail "brp accepted exited $?"; cat "$WORK/err"; }
"$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --igtlProtocol brp --igtlHeaderVersion 2 --igtlTimeout 3 \
  --progress none >"$WORK/out" 2>"$WORK/err" || { fail "brp with header version 2 exited $?"; cat "$WORK/err"; }
# The plain protocol's TRANSFORM is not a calibration to that robot: discarded.
"$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --progress none >"$WORK/out" 2>"$WORK/err" ||
  { fail "plain to the BRP robot exited $?"; cat "$WORK/err"; }
wait $server
python3 - "$WORK/brp.json" "$WORK/brp.log" <<'PY' || { fail "the robot's session is not as the protocol says"; cat "$WORK/brp.log"; }
import json, sys
m = json.load(open(sys.argv[1]))["image_from_robot"]
log = [l.split() for l in open(sys.argv[2])]
events = [l[0] for l in log]
assert events == ["CONNECT", "PHASE", "PHASE", "CALIBRATED", "RESET"] * 2 + ["CONNECT", "DISCARDED", "RESET"], events
assert log[-2] == ["DISCARDED", "image_from_robot"], log
assert [l[1] for l in log if l[0] == "PHASE"] == ["START_UP", "CALIBRATION"] * 2, log
got = [float(x) for x in log[3][1:]]
assert all(abs(got[4 * r + c] - (-1 if r < 2 else 1) * m[r][c]) < 1e-4 for r in range(3) for c in range(4)), got
PY

# 9. A matrix the robot rejects: exit 72 with its code and message; an unanswered command: exit 72.
start_server "$WORK/bport" "$BRPROBOT" "$WORK/bport" "$WORK/brp_reject.log" 3 accept 1
expect_exit 72 "code 10 Rejected: the Z-frame is" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" \
  --igtlProtocol brp --igtlTimeout 3 --returnparameterfile "$WORK/rejected.params" --progress none
wait $server
grep -q "converged" "$WORK/rejected.params" && fail "a rejected calibration got 'converged'"
start_server "$WORK/bport" "$BRPROBOT" "$WORK/bport" "$WORK/brp_silent.log" 5 silent
SECONDS=0
expect_exit 72 "sent no STRING ACK_" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --igtlProtocol brp \
  --igtlTimeout 1 --progress none
[ $SECONDS -lt 30 ] || fail "the unanswered session took $SECONDS s"
wait $server
grep -q "PHASE\|CALIBRATED" "$WORK/brp_silent.log" && fail "the silent robot changed phase"
# One client at a time: while another holds the robot, the tool's connection is closed: exit 72.
start_server "$WORK/bport" "$BRPROBOT" "$WORK/bport" "$WORK/brp_busy.log" 2
python3 -c 'import socket, sys, time; s = socket.create_connection(("127.0.0.1", int(sys.argv[1]))); time.sleep(4)' "$port" &
holder=$!
sleep 0.5
expect_exit 72 "serves one client at a time" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$port" --igtlProtocol brp \
  --igtlTimeout 2 --progress none
wait $holder
wait $server
[ "$(tr '\n' ' ' <"$WORK/brp_busy.log")" = "CONNECT SECOND-CLIENT-CLOSED RESET " ] || { fail "the busy robot's log"; cat "$WORK/brp_busy.log"; }

# 10. What cannot work is refused before any work.
SECONDS=0
expect_exit 2 "--igtlServer no-such-robot.invalid:18944: unknown host" "$REG" --input "$WORK/ct" \
  --igtlServer no-such-robot.invalid:18944 --outputTransform "$WORK/typo.tfm"
grep -q "<filter-start>\|rms" "$WORK/stdout" && fail "a bad host was found after the work"
[ ! -e "$WORK/typo.tfm" ] || fail "a bad host left a transform"
[ $SECONDS -lt 20 ] || fail "the bad host took $SECONDS s to be refused"
expect_exit 2 "is not host:port" "$REG" --input "$WORK/ct" --igtlServer 127.0.0.1:0
expect_exit 2 "igtlProtocol" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$closed_port" --igtlProtocol kuka
expect_exit 2 "igtlHeaderVersion" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$closed_port" --igtlHeaderVersion 3
printf '#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\nParameters: 1 0 0 0 1 0 0 0 1 0 0 5\nFixedParameters: 0 0 0\n' >"$WORK/robot_from_device.tfm"
expect_exit 2 "leave out --robotFromDevice" "$REG" --input "$WORK/ct" --igtlServer "127.0.0.1:$closed_port" \
  --igtlProtocol brp --robotFromDevice "$WORK/robot_from_device.tfm"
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
