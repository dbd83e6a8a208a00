#!/bin/bash
# The node's benchmark (not a test: it asserts nothing): on the 512 x 512 x 200 CT phantom
# series over 127.0.0.1, storescu's send time into the node against dcmtk's own storescp in the
# same run (alternating, each into a fresh folder of the same filesystem), and the node's
# latency from the last instance's arrival to the transform written (its log's latency=).
#   bash Modules/CLI/CurveFiducialRegistrationServer/serverBenchmark.sh [runs] [work directory] [node flags]
# e.g. node flags "--skipQCPicture"; the tool alone is given the same outputs as the node.
# Builds nothing: the tools are taken from $CFR_BUILD_DIR (build/).
set -euo pipefail
here=$(cd "$(dirname "$0")/../../.." && pwd)
build=${CFR_BUILD_DIR:-$here/build}
runs=${1:-5}
work=${2:-$(mktemp -d)}
node_flags=${3:-}
server=$build/cli-modules/CurveFiducialRegistrationServer
phantom=$build/cli-modules/CurveFiducialPhantom
export TCP_NODELAY=1 # both SCPs and the SCU without Nagle's delay (the node sets it for itself)

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
calc() { python3 -c "print($1)"; }

if [ ! -d "$work/dicom" ]; then
  "$phantom" --output "$work/dicom" --size 512,512,200 --spacing 0.5,0.5,1 --tissue --rotation 17,-9,115 \
    --translation 3,-4,5 --progress none >/dev/null
  # The count declared, as scanners do: the series is complete at its last instance.
  dcmodify -nb -i "(0020,1002)=200" "$work"/dicom/* >/dev/null
fi
bytes=$(du -sb "$work/dicom" | cut -f1)
echo "series: $(ls "$work/dicom" | wc -l) instances, $((bytes / 1048576)) MiB; $runs runs; node flags: ${node_flags:-none}; load $(cut -d' ' -f1 /proc/loadavg)"

send_time() { # send_time PORT AE: seconds for storescu to send the series
  local start=$EPOCHREALTIME
  storescu -aec "$2" 127.0.0.1 "$1" "$work"/dicom/* >/dev/null
  calc "$EPOCHREALTIME - $start"
}

for run in $(seq 1 "$runs"); do
  rm -rf "$work/scp" "$work/node" && mkdir -p "$work/scp"
  port=$(free_port)
  storescp -od "$work/scp" "$port" &
  scp=$!
  sleep 0.5
  t_scp=$(send_time "$port" STORESCP)
  kill "$scp" && wait "$scp" 2>/dev/null || true

  port=$(free_port)
  rm -f "$work/node.out"
  # shellcheck disable=SC2086 # the flags split as on a command line
  "$server" --outputDirectory "$work/node" --port "$port" --quietTime 30 $node_flags >"$work/node.out" 2>&1 &
  node=$!
  until grep -q listening "$work/node.out" 2>/dev/null; do sleep 0.1; done
  t_node=$(send_time "$port" CFR)
  until grep -q "attempt=1 outcome=" "$work/node.out"; do sleep 0.1; done
  latency=$(grep -o "outcome=[a-z-]* (exit [0-9]*) latency=[0-9.]* s (registration [0-9.]* s)" "$work/node.out")
  kill -TERM "$node" && wait "$node"
  # The tool alone on the folder the node registered: what of the latency is the registration's.
  start=$EPOCHREALTIME
  qc=(--qcPicture "$work/tool.png")
  [[ "$node_flags" == *--skipQCPicture* ]] && qc=()
  "$build/cli-modules/CurveFiducialRegistration" --input "$work"/node/*/1/instances --outputTransform "$work/tool.tfm" \
    --report "$work/tool.json" --outputRegistrationObject "$work/tool.dcm" "${qc[@]}" --progress none >/dev/null
  t_tool=$(calc "$EPOCHREALTIME - $start")
  printf "run %d: storescp %.3f s (%.0f MiB/s), node %.3f s (%.0f MiB/s), node/storescp throughput %.2f; %s; the tool alone %.3f s\n" \
    "$run" "$t_scp" "$(calc "$bytes / 1048576 / $t_scp")" "$t_node" "$(calc "$bytes / 1048576 / $t_node")" \
    "$(calc "$t_scp / $t_node")" "$latency" "$t_tool"
done
