#!/usr/bin/env bash
# Fuzzes every loader for SECONDS each (default 1800, the issue's 30 minutes), two at a time,
# under ASan + UBSan, from the seed corpora and regression files, and prints a Markdown table of
# executions and results (also written to build-fuzz/fuzz/table.md). A crash, leak, hang or
# memory blow-up leaves its input in build-fuzz/fuzz/<target>/ (copy it to tests/data/fuzz/).
#   scripts/fuzz.sh            # 30 min each
#   scripts/fuzz.sh 60         # a minute each
#   RUNS=1000000 scripts/fuzz.sh 1800   # stop each at 10^6 executions or 30 min
#   JOBS=1 TARGETS="meta_json mesh_obj" OUT=build-fuzz/long scripts/fuzz.sh 1800
# JOBS: targets run at once (2); TARGETS: which (all); OUT: where their work goes
# (build-fuzz/fuzz, which `ctest --preset fuzz` also uses: give a long run its own).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-1800}
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
out=${OUT:-build-fuzz/fuzz}
mkdir -p "$out"
targets=${TARGETS:-$(ctest --test-dir build-fuzz -N | sed -n 's/.*Test *#[0-9]*: fuzz_\(.*\)$/\1/p')}
run_one() {
  local t=$1
  local args
  args=$(ctest --test-dir build-fuzz -N -V -R "^fuzz_${t}\$" | sed -n 's/.*Test command: //p')
  eval set -- "$args"  # ctest quotes each argument
  local script=$1 fuzzer=$2 work=$out/$t dict=$4
  shift 5
  local extra=()
  [ -n "${RUNS:-}" ] && extra=(-runs="$RUNS")
  FUZZ_EXTRA="${extra[*]:-}" "$script" "$fuzzer" "$work" "$dict" "$seconds" "$@" \
    >"$out/$t.log" 2>&1 && echo ok >"$out/$t.result" || echo failed >"$out/$t.result"
}
export -f run_one
export out seconds
printf '%s\n' $targets | xargs -P "${JOBS:-2}" -I{} bash -c 'run_one {}'
{
  echo "| target | executions | seconds | exec/s | corpus | result |"
  echo "|---|---|---|---|---|---|"
  for t in $targets; do
    log="$out/$t.log"
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    time=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
    corpus=$(ls "$out/$t/corpus" 2>/dev/null | wc -l)
    rate=$([ -n "$execs" ] && [ -n "$time" ] && [ "$time" -gt 0 ] && echo $((execs / time)) || echo "")
    echo "| \`$t\` | ${execs:-?} | ${time:-?} | ${rate} | $corpus | $(cat "$out/$t.result") |"
  done
} | tee "$out/table.md"
! (for t in $targets; do cat "$out/$t.result"; done) | grep -q failed
