#!/bin/bash
# The example on a phantom: a CT volume and a DICOM series of the paper's frame, each
# registered and resampled into robot coordinates by the example's one pipeline.
# Arguments: the phantom tool, the example, a scratch directory.
set -u
phantom=$1 example=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
failures=0
"$phantom" --output "$work/ct.nrrd" --rotation 8,-5,120 --translation 3,4,-6 --tissue --seed 5 --progress none >"$work/phantom.log" 2>&1 ||
  { echo "FAIL: phantom"; cat "$work/phantom.log"; exit 1; }
"$phantom" --output "$work/dicom" --rotation 8,-5,120 --translation 3,4,-6 --seed 5 --progress none >"$work/phantom.log" 2>&1 ||
  { echo "FAIL: phantom"; cat "$work/phantom.log"; exit 1; }
for input in ct.nrrd dicom; do
  if "$example" "$work/$input" "$work/robot-$input.nrrd" >"$work/out" 2>&1 && grep -q "status: converged" "$work/out" &&
    [ -s "$work/robot-$input.nrrd" ]; then
    echo "ok   $input: $(head -1 "$work/out")"
  else
    echo "FAIL: $input"; cat "$work/out"; failures=$((failures + 1))
  fi
done
# A volume without a frame: the example fails and leaves no output.
{ printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 32 32 8\nspacings: 1 1 2\nencoding: raw\nendian: little\n\n'; head -c $((32 * 32 * 8 * 4)) /dev/zero; } >"$work/empty.nrrd"
if "$example" "$work/empty.nrrd" "$work/robot-empty.nrrd" >"$work/out" 2>&1 || [ -e "$work/robot-empty.nrrd" ]; then
  echo "FAIL: an image without a frame gave an output or exit 0"; cat "$work/out"; failures=$((failures + 1))
else
  echo "ok   empty: $(tail -1 "$work/out")"
fi
[ "$failures" -eq 0 ] && echo "all checks passed"
exit "$failures"
