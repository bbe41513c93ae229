#!/usr/bin/env bash
# run_fuzzer.sh FUZZER WORKDIR DICT SECONDS INPUT_DIR...
# One libFuzzer run: new inputs go to WORKDIR/corpus (the inputs' folders are only read), a crash,
# leak, hang (10 s) or memory blow-up (2 GB) is written to WORKDIR/crash-* and fails the run.
set -euo pipefail
fuzzer=$1 work=$2 dict=$3 seconds=$4
shift 4
mkdir -p "$work/corpus"
export LSAN_OPTIONS="suppressions=$(dirname "$0")/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-/usr/lib/llvm-16/bin/llvm-symbolizer}
args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048
      -print_final_stats=1 -artifact_prefix="$work/")
[ -n "$dict" ] && args+=(-dict="$dict")
# scripts/fuzz.sh passes -runs=N here to stop at N executions.
[ -n "${FUZZ_EXTRA:-}" ] && args+=($FUZZ_EXTRA)
exec "$fuzzer" "${args[@]}" "$work/corpus" "$@"
