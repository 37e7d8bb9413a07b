#!/usr/bin/env bash
# Fuzzes the recording reader for a bounded time (default 45 s, at most 60). Builds its own clang tree.
#   tests/fuzz/run.sh [SECONDS]        exit 0 = no crash found; a crash leaves crash-* files in build-fuzz/
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
secs="${1:-45}"
[ "$secs" -gt 60 ] && secs=60
dir="$here/build-fuzz"
if [ ! -f "$dir/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DFACELIGHT_SANITIZE=ON \
    -DFACELIGHT_UNIT_TESTS_ONLY=ON -DFACELIGHT_BENCHMARKS=OFF -DFACELIGHT_FUZZ=ON >/dev/null
fi
cmake --build "$dir" --target fuzz_recording_reader fuzz_make_seeds -j "$(nproc 2>/dev/null || echo 2)"
corpus="$dir/fuzz-corpus"
"$dir/tests/fuzz/fuzz_make_seeds" "$corpus"
cd "$dir"
echo "fuzz: recording reader for ${secs} s" >&2
ASAN_OPTIONS=detect_leaks=1 "$dir/tests/fuzz/fuzz_recording_reader" -max_total_time="$secs" -max_len=65536 \
  -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "$corpus"
