#!/usr/bin/env bash
# The scene policy's savings and costs (docs/scene-policy.md): each scenario's 30-s field session replayed by
# facelightd with --scene-policy on and off (every frame as fast as possible, the drawn frames kept), each replay
# measured by facelight-eval session, the two compared per kind of scene by facelight-eval scene-policy.
#   ./run scene-policy [SCENARIO...]          (default: clear passing-cloud shade low-sun lamp night; makes the sessions)
#   firmware/eval/scene_policy_study.sh SCENARIO=SESSION_DIR...     (what ./run scene-policy calls; needs build/)
# The result: build/scene-policy/rows.csv, rows.md and summary.txt; each run's log and report beside them.
# OUT=DIR writes there instead; FACELIGHT_BUILD=DIR takes the programs from that build tree (facelight-report).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
[ $# -gt 0 ] || { sed -n 2,7p "$0" >&2; exit 2; }
out="${OUT:-$here/build/scene-policy}"
bin="${FACELIGHT_BUILD:-$here/build}"
mkdir -p "$out"
rm -f "$out/rows.csv" "$out/rows.md" "$out/summary.txt"
for pair in "$@"; do
  sc="${pair%%=*}" session="${pair#*=}"
  [ -f "$session/session.flrec" ] || { echo "scene-policy: $pair: no session there" >&2; exit 2; }
  for mode in on off; do
    run="$out/$sc-$mode"
    rm -rf "$run"
    mkdir -p "$run"
    echo "scene-policy: $sc: facelightd --scene-policy $mode" >&2
    t0=$SECONDS
    TIMEFORMAT="%U %S"
    # LP_NUM_THREADS=0: Mesa's llvmpipe rasterises on the render thread, so its CPU clock holds the whole back step.
    { time LP_NUM_THREADS=0 "$bin"/firmware/daemon/facelightd --replay "$session/session.flrec" --replay-pace fast \
        --scene-policy "$mode" --output "surfaceless:$run/drawn" --log-json "$run/log.jsonl" \
        --socket "$run/diag.sock" --snapshot-dir "" 2>"$run/facelightd.log"; } 2>"$run/cpu.txt"
    "$bin"/firmware/eval/facelight-eval session --session "$session" --log "$run/log.jsonl" --report "$run/report" \
      --json "$run/session.json" >"$run/eval.log"
    echo "scene-policy: $sc: $mode: $((SECONDS - t0)) s" >&2
  done
  "$bin"/firmware/eval/facelight-eval scene-policy --scenario "$sc" --on "$out/$sc-on" --off "$out/$sc-off" \
    --csv "$out/rows.csv" --append --md "$out/$sc.md" --summary "$out/summary.txt"
  rm -rf "$out/$sc-on/drawn" "$out/$sc-off/drawn"  # compared: 2 x 900 PNGs a scenario need not stay
  if [ -f "$out/rows.md" ]; then tail -n +3 "$out/$sc.md" >>"$out/rows.md"; else cp "$out/$sc.md" "$out/rows.md"; fi
done
cat "$out/summary.txt" >&2
echo "scene-policy: $out/rows.csv, $out/rows.md, $out/summary.txt" >&2
