#!/usr/bin/env bash
# vdb_photon — run each libFuzzer target for a bounded time (what `make fuzz` does after building).
#
# Usage: tests/fuzz/run.sh BUILD_DIR [SECONDS] [TARGET...]
#   BUILD_DIR  a build configured with VDB_PHOTON_BUILD_FUZZERS=ON (e.g. build-san)
#   SECONDS    time per target, default 30 (FUZZ_SECONDS in the Makefile)
#   TARGET     scene, vdb (default: both)
# Each target starts from the committed seeds (tests/fuzz/corpus/TARGET, never written) plus
# what earlier runs found (BUILD_DIR/fuzz-work/TARGET/corpus). Exits non-zero when any target
# crashes, leaks, times out on one input, exceeds its memory, or hits a sanitizer report; the
# input that did it is in BUILD_DIR/fuzz-work/TARGET/artifacts/ (replay: BINARY FILE).
set -euo pipefail

build=${1:?usage: run.sh BUILD_DIR [SECONDS] [TARGET...]}
seconds=${2:-30}
shift $(( $# >= 2 ? 2 : 1 ))
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(scene vdb)
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

# halt_on_error: the first report fails the run. The malloc limit is lifted because libFuzzer's
# malloc hook also runs in the read sandbox's children, whose memory the sandbox bounds itself;
# the fuzzing process is still bounded by -rss_limit_mb.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/fuzz/lsan.supp}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1:suppressions=$root/tests/fuzz/ubsan.supp}

failed=0
for target in "${targets[@]}"; do
  binary="$build/tests/fuzz/fuzz_$target"
  work="$build/fuzz-work/$target"
  mkdir -p "$work/corpus" "$work/artifacts"
  echo "fuzz: $target for ${seconds}s"
  if "$binary" -max_total_time="$seconds" -timeout=60 -rss_limit_mb=3072 -malloc_limit_mb=1000000 \
       -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
       "$work/corpus" "$root/tests/fuzz/corpus/$target" > "$work/log" 2>&1; then
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb" "$work/log" | tr '\n' ' ' || true
    echo "fuzz: $target ok ($(ls "$work/corpus" | wc -l) corpus files)"
  else
    echo "fuzz: $target FAILED; the end of its log ($work/log):"
    tail -n 60 "$work/log"
    ls -l "$work/artifacts/"
    failed=1
  fi
done
exit $failed
