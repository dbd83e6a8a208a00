#!/bin/bash
# The real Z-frame MR image (ZFRAME: its path): the symmetric frame is ambiguous (exit 6) until
# --frameAxis says which way it faces; then it registers with sub-millimetre residuals.
. "$(dirname "$0")/common.sh"
expect_exit 6 "--frameAxis" "$REG" --input "$ZFRAME" --pattern zframe-z001 --outputTransform "$WORK/never.tfm" \
  --report "$WORK/ambiguous.json" --qcPicture "$WORK/ambiguous.png" --target 0,0,-100 --progress none
[ ! -e "$WORK/never.tfm" ] || fail "an ambiguous run wrote its transform"
[ -s "$WORK/ambiguous.png" ] || fail "an ambiguous run must still write its QC picture"
/usr/bin/python3 - "$WORK/ambiguous.json" <<'PY' || fail "the ambiguous report"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["status"] == "ambiguous", r["status"]
alternatives = r["alternatives"]
assert len(alternatives) == 2, len(alternatives)
for a in alternatives:  # every pose with its fit and predicted TRE, each judged
    assert a["points_used"] == 49 and a["rms_residual_mm"] < 1.0 and a["verdict_passed"], a
    assert a["predicted_tre_mm"][0] is not None and a["predicted_tre_mm"][0] < 1.0, a
assert "transform" not in r["outputs"] or r["outputs"]["transform"] is None, r["outputs"]
PY
# 5: the paper's pattern does not fit the Z-frame: said so, with the residual and the blobs
# explained, never a transform (main once answered "converged", 21 of 48 points at 5.0 mm).
expect_exit 5 "the pattern does not fit: rms residual" "$REG" --input "$ZFRAME" --pattern paper \
  --outputTransform "$WORK/paper.tfm" --progress none
grep -qF "is the pattern right?" "$WORK/stderr" && grep -qF "blobs explained" "$WORK/stderr" && grep -qF -- "--pattern" "$WORK/stderr" ||
  fail "the wrong pattern's message"
[ ! -e "$WORK/paper.tfm" ] || fail "the wrong pattern wrote a transform"
"$REG" --input "$ZFRAME" --pattern zframe-z001 --frameAxis superior --outputTransform "$WORK/zframe.tfm" \
  --report "$WORK/zframe.json" --qcPicture "$WORK/zframe.png" --target 0,0,-100 --progress none >"$WORK/out" 2>"$WORK/err" ||
  { fail "--frameAxis superior exited $?"; cat "$WORK/err"; }
cat "$WORK/out"
/usr/bin/python3 - "$WORK/zframe.json" <<'PY' || fail "the Z-frame report"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["status"] == "converged", r["status"]
assert r["slices_used"] == 7, r["slices_used"]          # slices 5-11 hold data
assert r["rms_residual_mm"] < 1.0, r["rms_residual_mm"]
assert r["image_from_device"][2][2] > 0.9               # the frame's +z toward superior
assert all(s["rms_residual_mm"] < 1.5 for s in r["slices"] if s["used"])
assert r["predicted_tre_mm"][0] is not None and r["predicted_tre_mm"][0] < 1.0
print("zframe ok: rms", round(r["rms_residual_mm"], 3), "mm, TRE", round(r["predicted_tre_mm"][0], 3), "mm")
PY
finish
