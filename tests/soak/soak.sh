#!/usr/bin/env bash
# The soak: facelightd on a recording replayed at its recorded pace again and again (--replay-loop: time runs on
# across laps), both paths on, for MINUTES; every minute one line of what would show a leak or a stall: resident
# memory, its high-water mark, open fds, threads, frames delivered on each path and of them dropped (not processed), estimates, health. At the
# end the same as a verdict: growth of RSS/fds/threads between the first and the last minute, drop rates, and
# facelightd's exit status after SIGTERM. Not part of `./run test` (it takes its MINUTES); `./run soak` runs it.
#   tests/soak/soak.sh RECORDING MINUTES [OUTDIR] [facelightd args...]     (build/ must hold facelightd)
# Exit 0 when the daemon stayed healthy to the end and stopped cleanly, 1 otherwise.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
[ $# -ge 2 ] || { sed -n 2,8p "$0" >&2; exit 2; }
rec="$1" minutes="$2" out="${3:-$here/build/soak}"
shift 2
[ $# -gt 0 ] && shift
[[ "$minutes" =~ ^[0-9]+$ ]] && [ "$minutes" -ge 1 ] || { echo "soak: MINUTES must be a whole number >= 1" >&2; exit 2; }
[ -f "$rec" ] || { echo "soak: no recording $rec" >&2; exit 2; }
command -v jq >/dev/null || { echo "soak: needs jq (./run deps installs it)" >&2; exit 2; }
daemon="$here/build/firmware/daemon/facelightd" ctl="$here/build/firmware/daemon/facelightctl"
mkdir -p "$out"
sock="$out/diag.sock" table="$out/soak.tsv"
rm -f "$sock"
"$daemon" --replay "$rec" --replay-pace recorded --replay-loop --output surfaceless --socket "$sock" \
  --snapshot-dir "" "$@" 2>"$out/facelightd.log" &
pid=$!
trap 'kill -TERM $pid 2>/dev/null || true' EXIT INT TERM

status() { "$ctl" --socket "$sock" --timeout 5 status 2>/dev/null; }
for _ in $(seq 100); do [ -S "$sock" ] && status >/dev/null && break; sleep 0.2; done
kib() { awk -v k="$1" '$1 == k":" {print $2}' "/proc/$pid/status"; }

printf 'min\trss_mib\thwm_mib\tfds\tthreads\tfront\tfront_dropped\tback\tback_dropped\testimates\thealthy\n' |
  tee "$table"
start=$SECONDS
for m in $(seq 1 "$minutes"); do
  sleep $((start + 60 * m - SECONDS))
  kill -0 $pid 2>/dev/null || { echo "soak: facelightd died after $((m - 1)) min (see $out/facelightd.log)" >&2; exit 1; }
  s="$(status)" || s='{}'
  rss=$(kib VmRSS) hwm=$(kib VmHWM) thr=$(kib Threads)
  fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l)
  jq -r --arg m "$m" --arg rss "$rss" --arg hwm "$hwm" --arg fds "$fds" --arg thr "$thr" '[$m,
      (($rss | tonumber) / 1024 | floor), (($hwm | tonumber) / 1024 | floor), $fds, $thr,
      (.front.stats.frames // "?"), ((.front.mailbox_dropped // 0) + (.front.stats.dropped // 0)),
      (.back.stats.frames // "?"), ((.back.mailbox_dropped // 0) + (.back.stats.dropped // 0)),
      (.estimates // "?"), (.healthy // "no answer")] | @tsv' <<<"$s" | tee -a "$table"
done

kill -TERM $pid
rc=0
wait $pid || rc=$?
trap - EXIT INT TERM
# The verdict from the table: growth between minute 1 and the last, drops over all frames.
awk -F'\t' -v rc="$rc" 'NR == 2 {r0 = $2; f0 = $4; t0 = $5}
  NR > 1 {r = $2; h = $3; f = $4; t = $5; fr = $6; fd = $7; br = $8; bd = $9; ok = ok + ($11 == "true"); n++}
  END {
    printf "soak: %d min; RSS %d -> %d MiB (high-water %d), fds %d -> %d, threads %d -> %d\n", n, r0, r, h, f0, f, t0, t
    fp = fr > 0 ? 100 * fd / fr : 0; bp = br > 0 ? 100 * bd / br : 0
    printf "soak: front %d frames, %d dropped (%.2f %%); back %d frames, %d dropped (%.2f %%)\n", fr, fd, fp, br, bd, bp
    printf "soak: healthy in %d of %d minutes; facelightd exit %d after SIGTERM\n", ok, n, rc
    exit !(ok == n && rc == 0)
  }' "$table"
