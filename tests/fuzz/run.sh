#!/usr/bin/env bash
# Runs the libFuzzer targets for a bounded total time (default 60 s), in their own clang tree (ASan+UBSan):
#   recording (structure-aware, 40 %), recording-raw (raw bytes, 10 %), diagnostics (25 %), board (25 %).
#   tests/fuzz/run.sh [SECONDS]      exit 0 = no crash found; tests/fuzz/README.md says more
# Each target's final stats are printed; a crash, leak or UB report leaves its input in build-fuzz/fuzz-crashes/ and
# the command that reproduces it is printed. The corpora grow in build-fuzz/fuzz-corpus/ (the checked-in seeds in
# tests/fuzz/corpus/ are read, never written). FUZZ_JOBS sets the build's parallelism (default: all cores).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
secs="${1:-60}"
case "$secs" in '' | *[!0-9]*) echo "usage: $0 [SECONDS]" >&2; exit 2 ;; esac
[ "$secs" -lt 8 ] && secs=8
dir="${FUZZ_BUILD_DIR:-$here/build-fuzz}"
fuzz="$here/tests/fuzz"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
if [ ! -f "$dir/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DFACELIGHT_SANITIZE=ON \
    -DFACELIGHT_UNIT_TESTS_ONLY=ON -DFACELIGHT_BENCHMARKS=OFF -DFACELIGHT_FUZZ=ON "${launcher[@]}" >/dev/null
fi
cmake --build "$dir" --target fuzz_recording_structured fuzz_recording_reader fuzz_diagnostics fuzz_board \
  fuzz_make_seeds -j "${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}"
bin="$dir/tests/fuzz"
seeds="$dir/fuzz-seeds" corpora="$dir/fuzz-corpus" crashes="$dir/fuzz-crashes" logs="$dir/fuzz-logs"
rm -rf "$seeds" "$logs"
mkdir -p "$seeds/board" "$corpora" "$crashes" "$logs"
cp "$here"/board/*.toml "$seeds/board/"
# The checked-in seeds are the generator's: say so when they are not (the format or the generator changed).
for kind in recording diagnostics; do
  "$bin/fuzz_make_seeds" "$kind" "$seeds/$kind"
  for f in "$seeds/$kind"/*; do
    cmp -s "$f" "$fuzz/corpus/$kind/$(basename "$f")" ||
      echo "fuzz: note: tests/fuzz/corpus/$kind/$(basename "$f") is not what fuzz_make_seeds writes now;" \
        "regenerate it (tests/fuzz/README.md)" >&2
  done
done

failed=0
# run NAME TARGET SECONDS MAX_LEN SEED_DIR... [-- EXTRA FLAGS]
run() {
  local name="$1" target="$2" t="$3" maxlen="$4"
  shift 4
  local dirs=() extra=()
  while [ $# -gt 0 ] && [ "$1" != -- ]; do dirs+=("$1"); shift; done
  [ $# -gt 0 ] && shift && extra=("$@")
  mkdir -p "$corpora/$name"
  echo "fuzz: $name ($target) for $t s" >&2
  local log="$logs/$name.log" rc=0
  ASAN_OPTIONS=detect_leaks=1 "$bin/$target" -max_total_time="$t" -max_len="$maxlen" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$crashes/$name-" "${extra[@]}" \
    "$corpora/$name" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  local done execs rate
  done="$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 | sed -E 's/^#[0-9]+[[:space:]]+DONE[[:space:]]+//' || true)"
  execs="$(sed -nE 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)"
  rate="$(sed -nE 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1 || true)"
  if [ "$rc" -eq 0 ]; then
    echo "fuzz: $name: ${done:-?}; ${execs:-?} inputs (${rate:-?}/s); no crash" >&2
    return
  fi
  failed=1
  local art
  art="$(sed -nE 's/.*Test unit written to (.*)$/\1/p' "$log" | tail -1 || true)"
  echo "fuzz: $name FAILED (exit $rc); the report:" >&2
  grep -E 'ERROR|SUMMARY|runtime error|^[[:space:]]+#[0-9]+ 0x' "$log" | head -40 >&2 || true
  echo "fuzz: $name: the input is ${art:-in $crashes/}; the full log $log" >&2
  echo "fuzz: reproduce: ASAN_OPTIONS=detect_leaks=1 $bin/$target ${extra[*]} ${art:-$crashes/$name-...}" >&2
}

rec=$((secs * 4 / 10)) raw=$((secs / 10)) diag=$((secs / 4))
board=$((secs - rec - raw - diag))
run recording fuzz_recording_structured "$rec" 16384 "$fuzz/corpus/recording"
run recording-raw fuzz_recording_reader "$raw" 16384 "$fuzz/corpus/recording"
run diagnostics fuzz_diagnostics "$diag" 4096 "$fuzz/corpus/diagnostics"
run board fuzz_board "$board" 16384 "$seeds/board" -- -dict="$fuzz/board.dict"
exit "$failed"
