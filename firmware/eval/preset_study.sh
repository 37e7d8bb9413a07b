#!/usr/bin/env bash
# The quality presets' world sun error against the daemon's CPU (docs/daemon.md, "Quality presets"): the session
# replayed by facelightd once per preset (--preset eco, default, best; every frame as fast as possible, the drawn
# frames written as scene_policy_study.sh writes them, then removed), each replay measured by facelight-eval session.
#   ./run presets                                 (makes the default session, then calls this)
#   firmware/eval/preset_study.sh SESSION_DIR     (what ./run presets calls; needs build/, or BUILD=DIR)
# The result: build/presets/presets.csv (BUILD/presets/ with BUILD set; OUT=DIR writes into DIR; FACELIGHT_BUILD is
# BUILD, as facelight-report sets it), one row per preset:
#   setting               the preset's name
#   is_default            1 for default
#   world_sun_median_deg  facelight-eval session's `clear` median_deg: the unit's sun turned into the world by the
#   world_sun_p90_deg     true orientation, against the true sun, clear sky with the face in view; and its p90_deg
#   cpu_ms_per_frame      facelightd's whole CPU (user + system of the process, every thread, its start included:
#                         bash's `time` of the replay, RUN/cpu.txt) divided by the FRONT frames it processed (the
#                         front log lines) — facelight-eval scene-policy's "facelightd's whole CPU per front frame"
#   frames                those front frames
# Each run's log, report and session.json beside it (build/presets/PRESET/).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
[ $# -eq 1 ] || { sed -n 2,19p "$0" >&2; exit 2; }
session="$1"
[ -f "$session/session.flrec" ] || { echo "presets: $session: no session there" >&2; exit 2; }
build="${FACELIGHT_BUILD:-${BUILD:-build}}"
out="${OUT:-$build/presets}"
mkdir -p "$out"
rm -f "$out/presets.csv"
echo "setting,is_default,world_sun_median_deg,world_sun_p90_deg,cpu_ms_per_frame,frames" >"$out/presets.csv.part"
for preset in eco default best; do
  run="$out/$preset"
  rm -rf "$run"
  mkdir -p "$run"
  echo "presets: facelightd --preset $preset" >&2
  t0=$SECONDS
  TIMEFORMAT="%U %S"
  # LP_NUM_THREADS=0: Mesa's llvmpipe rasterises on the render thread, so the process's CPU holds the whole back step.
  { time LP_NUM_THREADS=0 "$build/firmware/daemon/facelightd" --replay "$session/session.flrec" --replay-pace fast \
      --preset "$preset" --output "surfaceless:$run/drawn" --log-json "$run/log.jsonl" --socket "$run/diag.sock" \
      --snapshot-dir "" 2>"$run/facelightd.log"; } 2>"$run/cpu.txt"
  "$build/firmware/eval/facelight-eval" session --session "$session" --log "$run/log.jsonl" --report "$run/report" \
    --json "$run/session.json" >"$run/eval.log"
  [ "${KEEP_DRAWN:-0}" = 1 ] || rm -rf "$run/drawn"  # 900 PNGs a preset need not stay (KEEP_DRAWN=1 keeps them)
  frames="$(jq -s '[.[] | select(.kind == "front")] | length' "$run/log.jsonl")"
  read -r user sys <"$run/cpu.txt"
  jq -r --arg p "$preset" --argjson frames "$frames" --arg user "$user" --arg sys "$sys" '
    def r2: if . == null then null else . * 100 | round / 100 end;
    [$p, (if $p == "default" then 1 else 0 end), (.clear.median_deg | r2), (.clear.p90_deg | r2),
     (if $frames > 0 then (($user | tonumber) + ($sys | tonumber)) * 1000 / $frames | r2 else null end), $frames]
    | map(if . == null then "" else tostring end) | join(",")' "$run/session.json" >>"$out/presets.csv.part"
  echo "presets: $preset: $((SECONDS - t0)) s" >&2
done
mv "$out/presets.csv.part" "$out/presets.csv"
cat "$out/presets.csv" >&2
echo "presets: $out/presets.csv" >&2
