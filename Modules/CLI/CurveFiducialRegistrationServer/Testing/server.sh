#!/bin/bash
# The DICOM node end to end, with dcmtk's storescu as the scanner over 127.0.0.1, a free port
# each run. SERVER_PART chooses the scenario: one (one series, its pose against the tool's on the
# same folder, sent to a robot and a PACS; a frameless series that sends nothing; a re-sent
# series; an unknown AE title), concurrent, abort, sigterm, writefail, slices400, config, and the
# BRP robot's session the node holds: robot, robot_down, robot_refused.
# Environment: SERVER, REG, PHANTOM, COMPARE, RECEIVER, BRPROBOT, STORESCU, STORESCP, DCMODIFY,
# DCMDUMP, WORK.
. "$(dirname "$0")/../../CurveFiducialRegistration/Testing/common.sh"
for tool in STORESCU STORESCP DCMODIFY DCMDUMP; do
  [ -x "${!tool:-}" ] || { fail "$tool not found: install dcmtk (scripts/setup.sh)"; finish; }
done
# The scanner side without Nagle's delay, as the node itself (docs/server.md).
export TCP_NODELAY=1
OUT="$WORK/out"
LOG="$OUT/server.log"
node=

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# wait_log PATTERN SECONDS [COUNT]: until the log has COUNT (1) lines matching PATTERN.
wait_log() {
  local pattern=$1 seconds=$2 count=${3:-1}
  for _ in $(seq 1 $((seconds * 10))); do
    local n
    n=$(grep -cE -- "$pattern" "$LOG" 2>/dev/null)
    [ "${n:-0}" -ge "$count" ] && return 0
    sleep 0.1
  done
  fail "no log line \"$pattern\" (x$count) within $seconds s"
  cat "$LOG" 2>/dev/null
  return 1
}

# start_node ARGS...: the node on a free port, its log awaited.
start_node() {
  PORT=$(free_port)
  "$SERVER" --outputDirectory "$OUT" --port "$PORT" --aeTitle CFRNODE --callingAE SCANNER --callingAE SCANNER2 "$@" \
    >"$WORK/node.out" 2>"$WORK/node.err" &
  node=$!
  wait_log "listening as CFRNODE on port $PORT" 10 || { cat "$WORK/node.err"; finish; }
}

# stop_node: SIGTERM, then the node must end by itself with exit 0.
stop_node() {
  kill -TERM "$node"
  local code=0
  for _ in $(seq 1 300); do kill -0 "$node" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$node" 2>/dev/null; then
    fail "the node did not stop within 30 s of SIGTERM"
    kill -KILL "$node"
  fi
  wait "$node" || code=$?
  [ "$code" = 0 ] || { fail "the node exited $code after SIGTERM"; cat "$WORK/node.err"; }
  grep -q " stopped$" "$LOG" || fail "no \"stopped\" line in the log"
}

send() { # send AE FILES...: one association
  local ae=$1
  shift
  "$STORESCU" -aet "$ae" -aec CFRNODE 127.0.0.1 "$PORT" "$@"
}

series_uid() {
  "$DCMDUMP" +P 0020,000e "$(ls -d "$1"/* | head -1)" | sed 's/.*\[\(.*\)\].*/\1/'
}

# The folder of a series' attempt and its log line.
attempt() { echo "$OUT/$(series_uid "$1")/$2"; }

phantom() { # phantom DIR TRUTH ARGS...
  local dir=$1 truth=$2
  shift 2
  "$PHANTOM" --output "$dir" --truthTransform "$truth" --progress none "$@" >"$WORK/phantom.out" 2>&1 ||
    { fail "phantom exited $?"; cat "$WORK/phantom.out"; finish; }
}

# declare DIR N: every instance declares N Images in Acquisition.
declare_count() {
  "$DCMODIFY" -nb -i "(0020,1002)=$2" "$1"/* >/dev/null 2>&1 || fail "dcmodify failed on $1"
}

part_one() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  phantom "$WORK/noframe" "$WORK/noframe.tfm" --noFiducials --seed 3
  rm -f "$WORK/igtl.port"
  "$RECEIVER" "$WORK/igtl.port" "$WORK/received" 60 &
  local receiver=$!
  for _ in $(seq 1 100); do [ -s "$WORK/igtl.port" ] && break; sleep 0.1; done
  # A PACS for the registration object: dcmtk's storescp.
  local pacs_port
  pacs_port=$(free_port)
  mkdir -p "$WORK/pacs"
  "$STORESCP" -od "$WORK/pacs" -aet PACS "$pacs_port" >"$WORK/pacs.out" 2>&1 &
  local pacs=$!
  start_node --quietTime 1 --target 0,0,0 --igtlServer "127.0.0.1:$(cat "$WORK/igtl.port")" --pacs "PACS@127.0.0.1:$pacs_port"
  # A series without the frame: reported as such, nothing sent to the robot.
  send SCANNER "$WORK"/noframe/* || fail "storescu of the frameless series exited $?"
  wait_log "outcome=no-frame \(exit 4\).* nothing sent" 60
  local nf
  nf=$(attempt "$WORK/noframe" 1)
  grep -q '"outcome": "no-frame"' "$nf/outcome.json" || fail "the frameless series' outcome.json does not say no-frame"
  grep -q "no frame found" "$nf/outcome.json" || fail "the frameless series' outcome.json lacks the tool's message"
  [ ! -e "$nf/registration/image_from_robot.tfm" ] || fail "a transform was written for a frameless series"
  kill -0 "$receiver" 2>/dev/null && [ ! -s "$WORK/received" ] || fail "the robot received something for a frameless series"
  [ -z "$(ls -A "$WORK/pacs")" ] || fail "the PACS received something for a frameless series"
  # The series with the frame: registered, sent, and the pose the tool finds on the same folder.
  send SCANNER "$WORK"/ct/* || fail "storescu exited $?"
  wait_log "outcome=registered \(exit 0\)" 60
  local a1
  a1=$(attempt "$WORK/ct" 1)
  grep -q "instances=48 .*outcome=released" "$LOG" || fail "the association's line lacks its 48 instances"
  "$COMPARE" "$WORK/truth.tfm" "$a1/registration/image_from_robot.tfm" 0.5 0.5 || fail "the node's transform is off the truth"
  "$REG" --input "$a1/instances" --outputTransform "$WORK/tool.tfm" --target 0,0,0 --progress none >"$WORK/tool.out" 2>&1 ||
    { fail "the tool on the node's folder exited $?"; cat "$WORK/tool.out"; }
  "$COMPARE" "$WORK/tool.tfm" "$a1/registration/image_from_robot.tfm" 1e-9 1e-9 || fail "the node's pose is not the tool's"
  for f in report.json qc.png registration.dcm; do
    [ -s "$a1/registration/$f" ] || fail "no $f for the registered series"
  done
  wait "$receiver" || fail "the receiver got no connection"
  grep -q "^TRANSFORM image_from_robot" "$WORK/received" || fail "the robot did not receive the transform"
  local archived
  archived=$(ls -d "$WORK"/pacs/* 2>/dev/null)
  [ "$(echo "$archived" | wc -w)" = 1 ] && "$DCMDUMP" +P 0008,0060 "$archived" | grep -q "\[REG\]" ||
    fail "the PACS did not receive the registration object"
  cmp -s <("$DCMDUMP" +P 0008,0018 "$archived") <("$DCMDUMP" +P 0008,0018 "$a1/registration/registration.dcm") ||
    fail "the PACS' object is not the one written"
  kill "$pacs"
  # Re-sent: registered again into folder 2, and the log says so (the robot is gone: exit 71, logged).
  send SCANNER2 "$WORK"/ct/* || fail "storescu of the re-sent series exited $?"
  wait_log "re-sent by SCANNER2: registered again into $(attempt "$WORK/ct" 2)" 30
  wait_log "from SCANNER2 instances=48 attempt=2 outcome=robot-unreachable" 60
  [ -s "$(attempt "$WORK/ct" 2)/registration/image_from_robot.tfm" ] || fail "the re-sent series has no transform"
  # An unknown calling AE title: refused at association, nothing stored.
  if send INTRUDER "$WORK"/ct/* >"$WORK/intruder.out" 2>&1; then fail "an unknown AE title was accepted"; fi
  grep -q "Calling AE Title Not Recognized" "$WORK/intruder.out" || fail "storescu was not told the AE title is unknown"
  wait_log "association from INTRUDER .*outcome=refused" 5
  [ ! -e "$(attempt "$WORK/ct" 3)" ] || fail "the refused association stored something"
  stop_node
}

part_concurrent() {
  phantom "$WORK/a" "$WORK/a.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  phantom "$WORK/b" "$WORK/b.tfm" --rotation -6,4,30 --translation -5,2,8 --seed 9
  start_node --quietTime 1
  send SCANNER "$WORK"/a/* >"$WORK/a.out" 2>&1 &
  local first=$!
  send SCANNER2 "$WORK"/b/* >"$WORK/b.out" 2>&1 || fail "the second association failed"
  wait "$first" || fail "the first association failed"
  wait_log "outcome=registered \(exit 0\)" 60 2
  [ "$(grep -c "association from SCANNER2\? .*instances=48 .*outcome=released" "$LOG")" = 2 ] || fail "not two associations of 48"
  "$COMPARE" "$WORK/a.tfm" "$(attempt "$WORK/a" 1)/registration/image_from_robot.tfm" 0.5 0.5 || fail "series a is off"
  "$COMPARE" "$WORK/b.tfm" "$(attempt "$WORK/b" 1)/registration/image_from_robot.tfm" 0.5 0.5 || fail "series b is off"
  stop_node
}

part_abort() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  declare_count "$WORK/ct" 48
  start_node --quietTime 1
  local folder
  folder=$(attempt "$WORK/ct" 1)
  # Nagle's delay kept on this side: about 40 ms an instance, time to kill it half way.
  (unset TCP_NODELAY && exec "$STORESCU" -aet SCANNER -aec CFRNODE 127.0.0.1 "$PORT" "$WORK"/ct/*) >"$WORK/send.out" 2>&1 &
  local scanner=$!
  for _ in $(seq 1 200); do [ "$(ls "$folder/instances" 2>/dev/null | wc -l)" -ge 10 ] && break; sleep 0.02; done
  kill -KILL "$scanner"
  wait "$scanner" 2>/dev/null
  wait_log "association from SCANNER .*outcome=(broken|aborted)" 40
  local got
  got=$(ls "$folder/instances" | wc -l)
  [ "$got" -ge 10 ] && [ "$got" -lt 48 ] || fail "$got instances stored before the kill, expected 10-47"
  wait_log "outcome=waiting" 10
  sleep 1
  grep -q "outcome=registered" "$LOG" && fail "an incomplete series was registered"
  [ ! -e "$folder/registration" ] || fail "an incomplete series has a registration folder"
  # The rest on a new association (all of it, as a scanner re-sends): complete, registered once.
  send SCANNER "$WORK"/ct/* >"$WORK/send.out" 2>&1 || fail "the second association failed"
  wait_log "instances=48 of 48 attempt=1 outcome=registered" 60
  "$COMPARE" "$WORK/truth.tfm" "$folder/registration/image_from_robot.tfm" 0.5 0.5 || fail "the completed series is off"
  stop_node
}

part_sigterm() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  phantom "$WORK/b" "$WORK/b.tfm" --rotation -6,4,30 --translation -5,2,8 --seed 9
  declare_count "$WORK/ct" 48
  declare_count "$WORK/b" 48
  start_node --quietTime 30
  # One series complete (its registration under way at the signal), one half sent.
  send SCANNER "$WORK"/b/* || fail "storescu exited $?"
  send SCANNER $(ls -d "$WORK"/ct/* | head -20) || fail "storescu of the first half exited $?"
  stop_node
  local done half
  done=$(attempt "$WORK/b" 1)
  half=$(attempt "$WORK/ct" 1)
  grep -q "stopping on SIGTERM" "$LOG" || fail "the log does not say why the node stopped"
  "$COMPARE" "$WORK/b.tfm" "$done/registration/image_from_robot.tfm" 0.5 0.5 || fail "the series in flight was not registered"
  grep -q "instances=20 of 48 attempt=1 outcome=left-unregistered" "$LOG" || fail "the half series is not logged as left"
  grep -q "20 of 48 instances" "$half/NOT-REGISTERED.txt" || fail "no note beside the half series"
  [ "$(ls "$half/instances" | wc -l)" = 20 ] || fail "the half series' instances are not on disk"
  [ -z "$(ls -A "$half/.incoming" 2>/dev/null)" ] || fail "a partial instance was left"
  [ ! -e "$half/registration" ] || fail "the half series was registered"
}

part_writefail() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  phantom "$WORK/b" "$WORK/b.tfm" --rotation -6,4,30 --translation -5,2,8 --seed 9
  mkdir -p "$OUT"
  # The series' folder cannot be made: a file stands where it would be.
  echo "not a folder" >"$OUT/$(series_uid "$WORK/ct")"
  start_node --quietTime 1
  # storescu stops at the first failed C-STORE and exits with the status' high byte (0xA7).
  send SCANNER "$WORK"/ct/* >"$WORK/send.out" 2>&1
  local code=$?
  [ "$code" = 167 ] || { fail "storescu exited $code, not 167 (0xA700, out of resources)"; cat "$WORK/send.out"; }
  wait_log "instances=0 .* failed=1 \(first: cannot create .*answered 0xA700\)" 10
  "$STORESCU" --no-halt -aet SCANNER -aec CFRNODE 127.0.0.1 "$PORT" "$WORK"/ct/* >"$WORK/send.out" 2>&1
  wait_log "instances=0 .* failed=48 \(first: cannot create" 10
  # Still serving: the next series is stored and registered.
  send SCANNER "$WORK"/b/* >"$WORK/send.out" 2>&1 || fail "storescu after the failure exited $?"
  wait_log "outcome=registered \(exit 0\)" 60
  stop_node
}

part_slices400() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --size 64,64,400 --spacing 1.2,1.2,0.5 --rotation 5,3,40 --translation 1,2,-3
  start_node --quietTime 1
  send SCANNER "$WORK"/ct/* || fail "storescu exited $?"
  wait_log "instances=400 attempt=1 outcome=registered" 120
  "$COMPARE" "$WORK/truth.tfm" "$(attempt "$WORK/ct" 1)/registration/image_from_robot.tfm" 0.5 0.5 || fail "the 400-slice series is off"
  stop_node
}

part_config() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  # The settings from a file, the port from the command line.
  cat >"$WORK/node.json" <<JSON
{ "aeTitle": "CFRNODE", "callingAE": ["SCANNER"], "outputDirectory": "$OUT", "quietTime": 1,
  "pattern": "paper", "target": [[0, 0, 0], [10, 0, 0]], "frameAxis": "none", "port": 1 }
JSON
  PORT=$(free_port)
  "$SERVER" --config "$WORK/node.json" --port "$PORT" >"$WORK/node.out" 2>"$WORK/node.err" &
  node=$!
  wait_log "listening as CFRNODE on port $PORT" 10 || { cat "$WORK/node.err"; finish; }
  send SCANNER "$WORK"/ct/* || fail "storescu exited $?"
  wait_log "outcome=registered \(exit 0\)" 60
  local folder
  folder=$(attempt "$WORK/ct" 1)
  grep -q -- "--target=0,0,0 --target=10,0,0" "$folder/registration.log" || fail "the config's targets did not reach the tool"
  python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert len(r['targets']) == 2, r['targets']" \
    "$folder/registration/report.json" || fail "the report lacks the config's two targets"
  if send OTHER "$WORK"/ct/* >/dev/null 2>&1; then fail "the config's callingAE list was not applied"; fi
  stop_node
  # Refusals at start: each its exit code and a message naming the input.
  echo '{ "port": 11112, "colour": "red" }' >"$WORK/unknown.json"
  expect_exit 2 'unknown key "colour"' "$SERVER" --config "$WORK/unknown.json" --outputDirectory "$OUT"
  echo '{ "port": ' >"$WORK/broken.json"
  expect_exit 3 "is not JSON" "$SERVER" --config "$WORK/broken.json" --outputDirectory "$OUT"
  expect_exit 3 "cannot be read" "$SERVER" --config "$WORK/missing.json" --outputDirectory "$OUT"
  expect_exit 2 "no --outputDirectory" "$SERVER" --port "$(free_port)"
  echo "a file" >"$WORK/afile"
  expect_exit 7 "cannot be created or written" "$SERVER" --outputDirectory "$WORK/afile/sub" --port "$(free_port)"
  expect_exit 2 "--pattern: nope" "$SERVER" --outputDirectory "$OUT" --pattern nope --port "$(free_port)"
  expect_exit 2 'give AE@host:port' "$SERVER" --outputDirectory "$OUT" --pacs PACS-at-host --port "$(free_port)"
  expect_exit 2 "an AE title has 1 to 16 characters" "$SERVER" --outputDirectory "$OUT" --aeTitle ABCDEFGHIJKLMNOPQ
  # A port already taken: the node says so and stops (exit 2).
  python3 -c 'import socket, sys, time
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen(1); print(s.getsockname()[1], flush=True); time.sleep(20)' >"$WORK/taken" &
  local holder=$!
  for _ in $(seq 1 50); do [ -s "$WORK/taken" ] && break; sleep 0.1; done
  expect_exit 2 "cannot be opened" "$SERVER" --outputDirectory "$OUT" --port "$(cat "$WORK/taken")"
  kill "$holder"
  "$SERVER" --xml >"$WORK/node.xml" || fail "--xml exited $?"
  python3 -c "import sys, xml.dom.minidom as m; d = m.parse(sys.argv[1]); assert d.getElementsByTagName('executable')" \
    "$WORK/node.xml" || fail "--xml is not the SlicerExecutionModel XML"
}

# start_robot LOG [MAXOFFSET [PORT]]: the BRP robot simulator; ROBOT its pid, BPORT its port.
start_robot() {
  rm -f "$WORK/bport"
  "$BRPROBOT" "$WORK/bport" "$1" 60 accept "${2:-1000}" "${3:-0}" &
  ROBOT=$!
  for _ in $(seq 1 100); do [ -s "$WORK/bport" ] && break; sleep 0.1; done
  BPORT=$(cat "$WORK/bport")
}

# robot_log_is LOG WORDS...: the simulator's events, their values left out, are WORDS. An opening
# the node gave up and retried before its first calibration (a reply later than --igtlTimeout on a
# loaded machine: CONNECT, its phases, RESET) is passed over; the node's log says why.
robot_log_is() {
  local log=$1
  shift
  local got
  got=$(cut -d' ' -f1,2 "$log" | sed 's/^CALIBRATED.*/CALIBRATED/' | tr '\n' ' ' |
    sed -E ':a; s/^CONNECT (PHASE [A-Z_]+ )*RESET //; ta')
  [ "$got" = "$* " ] || {
    fail "the robot's events are \"$got\", expected \"$* \""
    cat "$log" "$WORK/node.out"
  }
}

# calibrated_is LOG N REPORT: the robot's Nth CALIBRATED matrix is REPORT's image_from_robot, image side in RAS.
calibrated_is() {
  python3 - "$@" <<'PY' || fail "calibration $2 held by the robot is not the image_from_frame of $3 (RAS)"
import json, sys
rows = [l.split()[1:] for l in open(sys.argv[1]) if l.startswith("CALIBRATED")]
got = [float(v) for v in rows[int(sys.argv[2]) - 1]]
m = json.load(open(sys.argv[3]))["image_from_robot"]
want = [(-1 if r < 2 else 1) * m[r][c] for r in range(3) for c in range(4)]
assert all(abs(g - w) <= 1e-4 * (1 + abs(w)) for g, w in zip(got, want)), (got, want)
PY
}

# The node holds the BRP robot's session: calibrations on one connection, re-sent after a drop.
part_robot() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  phantom "$WORK/b" "$WORK/b.tfm" --rotation -6,4,30 --translation -5,2,8 --seed 9
  start_robot "$WORK/brp.log"
  start_node --quietTime 1 --igtlServer "127.0.0.1:$BPORT" --igtlProtocol brp --igtlTimeout 10
  wait_log "robot session open with the OpenIGTLink server 127.0.0.1:$BPORT \(START_UP, CALIBRATION\)$" 10
  send SCANNER "$WORK"/ct/* || fail "storescu exited $?"
  wait_log "outcome=registered \(exit 0\) .* robot=accepted" 60
  local a1 b1
  a1=$(attempt "$WORK/ct" 1)
  robot_log_is "$WORK/brp.log" CONNECT "PHASE START_UP" "PHASE CALIBRATION" CALIBRATED
  calibrated_is "$WORK/brp.log" 1 "$a1/registration/report.json"
  grep -q -- "--igtl" "$a1/registration.log" && fail "the tool was given the OpenIGTLink flags: it would open its own session"
  grep -q '"robot": "accepted"' "$a1/outcome.json" || fail "outcome.json does not say the robot accepted"
  # The robot drops the node (as when it restarts): seen, reconnected, the same calibration held again.
  kill -USR1 "$ROBOT"
  wait_log "robot connection lost: the OpenIGTLink server 127.0.0.1:$BPORT: " 5
  wait_log "reconnected, calibration re-sent: accepted$" 10
  robot_log_is "$WORK/brp.log" CONNECT "PHASE START_UP" "PHASE CALIBRATION" CALIBRATED DROPPED RESET \
    CONNECT "PHASE START_UP" "PHASE CALIBRATION" CALIBRATED
  calibrated_is "$WORK/brp.log" 2 "$a1/registration/report.json"
  # A second series: its calibration on the same connection.
  send SCANNER "$WORK"/b/* || fail "storescu of the second series exited $?"
  wait_log "outcome=registered \(exit 0\) .* robot=accepted" 60 2
  b1=$(attempt "$WORK/b" 1)
  robot_log_is "$WORK/brp.log" CONNECT "PHASE START_UP" "PHASE CALIBRATION" CALIBRATED DROPPED RESET \
    CONNECT "PHASE START_UP" "PHASE CALIBRATION" CALIBRATED CALIBRATED
  calibrated_is "$WORK/brp.log" 3 "$b1/registration/report.json"
  "$COMPARE" "$WORK/b.tfm" "$b1/registration/image_from_robot.tfm" 0.5 0.5 || fail "the second series is off"
  # Shutdown closes the session: the robot resets.
  stop_node
  grep -q "robot session closed: the robot resets its calibration" "$LOG" || fail "no \"robot session closed\" line"
  for _ in $(seq 1 50); do [ "$(tail -1 "$WORK/brp.log")" = RESET ] && break; sleep 0.1; done
  [ "$(tail -1 "$WORK/brp.log")" = RESET ] || fail "the robot's session was not closed at shutdown"
  # The one-shot tool's brp on the same folder: the same matrix as the node sent.
  "$REG" --input "$a1/instances" --igtlServer "127.0.0.1:$BPORT" --igtlProtocol brp --igtlTimeout 10 --progress none \
    >"$WORK/tool.out" 2>&1 || { fail "the tool's brp session exited $?"; cat "$WORK/tool.out"; }
  python3 - "$WORK/brp.log" <<'PY' || fail "the node's calibration is not the one the tool sends for the same series"
import sys
rows = [[float(v) for v in l.split()[1:]] for l in open(sys.argv[1]) if l.startswith("CALIBRATED")]
assert len(rows) == 4 and all(abs(a - b) <= 1e-5 for a, b in zip(rows[0], rows[3])), rows
PY
  kill "$ROBOT"
}

# The robot down when the node starts: the series is registered, its calibration sent once the robot is up.
part_robot_down() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  local port
  port=$(free_port)
  start_node --quietTime 1 --igtlServer "127.0.0.1:$port" --igtlProtocol brp --igtlTimeout 10
  wait_log "robot unreachable: cannot reach the OpenIGTLink server 127.0.0.1:$port: Connection refused" 10
  send SCANNER "$WORK"/ct/* || fail "storescu exited $?"
  wait_log "outcome=registered \(exit 0\) .* robot=pending \(the robot is not connected: sent when it is\)" 60
  local a1
  a1=$(attempt "$WORK/ct" 1)
  [ -s "$a1/registration/image_from_robot.tfm" ] || fail "the series was not registered while the robot was down"
  start_robot "$WORK/brp.log" 1000 "$port"
  [ "$BPORT" = "$port" ] || fail "the robot simulator did not take port $port"
  wait_log "robot session open with .*127.0.0.1:$port \(START_UP, CALIBRATION\), calibration of series $(series_uid "$WORK/ct") sent: accepted$" 15
  robot_log_is "$WORK/brp.log" CONNECT "PHASE START_UP" "PHASE CALIBRATION" CALIBRATED
  calibrated_is "$WORK/brp.log" 1 "$a1/registration/report.json"
  [ "$(grep -c "robot unreachable" "$LOG")" = 1 ] || fail "the robot's absence was logged more than once"
  stop_node
  kill "$ROBOT"
}

# The robot refuses the calibration: the series' outcome says so, with the robot's code and
# message; --robotFromDevice with brp refused at start.
part_robot_refused() {
  phantom "$WORK/ct" "$WORK/truth.tfm" --rotation 8,-5,120 --translation 3,4,-6 --seed 7
  start_robot "$WORK/brp.log" 1
  start_node --quietTime 1 --igtlServer "127.0.0.1:$BPORT" --igtlProtocol brp --igtlTimeout 10
  wait_log "robot session open with" 10
  send SCANNER "$WORK"/ct/* || fail "storescu exited $?"
  wait_log "outcome=robot-refused \(exit 72\) .* robot=refused: .*STATUS CALIBRATION code 10 Rejected: the Z-frame is .* mm from the robot's origin" 60
  local a1
  a1=$(attempt "$WORK/ct" 1)
  grep -q '"outcome": "robot-refused"' "$a1/outcome.json" || fail "outcome.json does not say the robot refused"
  robot_log_is "$WORK/brp.log" CONNECT "PHASE START_UP" "PHASE CALIBRATION" "REJECTED the"
  stop_node
  kill "$ROBOT"
  # The robot's kinematics hold the frame's pose: a robot_from_device with brp is refused at start.
  expect_exit 2 "leave out --robotFromDevice" "$SERVER" --outputDirectory "$OUT" --port "$(free_port)" \
    --igtlServer "127.0.0.1:$BPORT" --igtlProtocol brp --robotFromDevice "$WORK/truth.tfm"
}

case "${SERVER_PART:-}" in
  one | concurrent | abort | sigterm | writefail | slices400 | config | robot | robot_down | robot_refused) "part_$SERVER_PART" ;;
  *) fail "SERVER_PART must be one of: one concurrent abort sigterm writefail slices400 config robot robot_down robot_refused" ;;
esac
[ -z "$node" ] || ! kill -0 "$node" 2>/dev/null || { kill -KILL "$node"; fail "the node was left running"; }
finish
