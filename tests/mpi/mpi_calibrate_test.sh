#!/usr/bin/env bash
# The MPI build's calibrate and explain test (ctest: mpi_calibrate, only with -DSPRAWL_WITH_MPI=ON):
#   1. mpirun -np 2 sprawl calibrate and a single-process `sprawl calibrate --jobs 1` of the tiny
#      spec tests/data/mpi_calibrate.json write byte-identical result.json and best_design.json;
#      rank 0 alone journals (each run once in runs.jsonl) and prints;
#   2. a worker rank that dies holding a run (SPRAWL_MPI_TEST_DIE_AFTER=1) ends the job; resumed
#      under mpirun, result.json is byte-identical again;
#   3. --score under mpirun writes the same score.json as in one process;
#   4. sprawl explain (one candidate, small budgets) under mpirun -np 2 writes the same report as
#      in one process, but for its wall time (elapsed_s).
# Usage: mpi_calibrate_test.sh SPRAWL SOURCE_DIR [MPIRUN]
set -euo pipefail
sprawl=$1
src=$2
mpirun=${3:-mpirun}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mpi=("$mpirun" --allow-run-as-root --oversubscribe -np 2)
source "$(dirname "$0")/mpi_test_lib.sh"
spec="$src/tests/data/mpi_calibrate.json"
runs_in() { tail -n +2 "$1/runs.jsonl" | grep -c '"key"'; }

echo "== single process (--jobs 1)"
"$sprawl" calibrate "$spec" --out "$tmp/single" --jobs 1 --quiet > "$tmp/single.out"
echo "== mpirun -np 2 (--jobs 1 per rank)"
"${mpi[@]}" "$sprawl" calibrate "$spec" --out "$tmp/mpi" --jobs 1 > "$tmp/mpi.out" 2> "$tmp/mpi.err" ||
  { cat "$tmp/mpi.err" >&2; fail "mpirun calibrate exited $?"; }
cat "$tmp/mpi.err"
cmp "$tmp/single/result.json" "$tmp/mpi/result.json" || fail "result.json differs from the single-process run"
cmp "$tmp/single/best_design.json" "$tmp/mpi/best_design.json" || fail "best_design.json differs"
runs=$(runs_in "$tmp/single")
[ "$(runs_in "$tmp/mpi")" -eq "$runs" ] || fail "runs.jsonl holds $(runs_in "$tmp/mpi") runs, one process $runs"
[ "$(tail -n +2 "$tmp/mpi/runs.jsonl" | sort | uniq -d | wc -l)" -eq 0 ] || fail "a run is journaled twice"
[ "$(grep -c '"best_design"' "$tmp/mpi.out")" -eq 1 ] || fail "not exactly one rank printed the summary"
grep -q '2 ranks x 1 thread each' "$tmp/mpi.err" || fail "no rank count in the opening line"
[ "$(grep -c 'sprawl calibrate: best J' "$tmp/mpi.err")" -eq 1 ] || fail "more than one rank reported"

echo "== mpirun -np 2 with rank 1 dying when handed its second run, then resumed"
run_with_dying_rank "$tmp/died.out" "$sprawl" calibrate "$spec" --out "$tmp/died" --jobs 1 --quiet
[ ! -e "$tmp/died/result.json" ] || fail "a job that lost a rank wrote result.json"
journaled=$(runs_in "$tmp/died")
echo "   job ended (mpirun exit $rc) with $journaled of $runs runs journaled"
[ "$journaled" -lt "$runs" ] || fail "all runs journaled although a rank died holding one"
"${mpi[@]}" "$sprawl" calibrate "$spec" --out "$tmp/died" --jobs 1 > "$tmp/resume.out" 2> "$tmp/resume.err" ||
  { cat "$tmp/resume.err" >&2; fail "resume exited $?"; }
if [ "$journaled" -gt 0 ]; then
  grep -q "resuming: $journaled runs read from the journal" "$tmp/resume.err" ||
    { cat "$tmp/resume.err" >&2; fail "no resume note for $journaled runs"; }
fi
cmp "$tmp/single/result.json" "$tmp/died/result.json" || fail "resumed result.json differs"
[ "$(runs_in "$tmp/died")" -eq "$runs" ] || fail "the resumed journal does not hold each run once"

echo "== --score under mpirun -np 2"
"$sprawl" calibrate "$spec" --score "$src/data/designs/sprawlita.json" --out "$tmp/score1" --jobs 1 --quiet > /dev/null
"${mpi[@]}" "$sprawl" calibrate "$spec" --score "$src/data/designs/sprawlita.json" --out "$tmp/scoreN" --jobs 1 \
  --quiet > "$tmp/scoreN.out" || fail "mpirun calibrate --score exited $?"
cmp "$tmp/score1/score.json" "$tmp/scoreN/score.json" || fail "score.json differs from one process"
[ "$(grep -c '"J"' "$tmp/scoreN.out")" -eq 1 ] || fail "not exactly one rank printed the score"

echo "== explain under mpirun -np 2"
cat > "$tmp/experiments.json" <<JSON
{"name": "mpi_explain", "experiments": [{"id": "T100", "conditions": {"gait.stride_period": 0.10}},
                                        {"id": "T130", "conditions": {"gait.stride_period": 0.13}}],
 "observables": ["speed", "delta_pitch", "mean_pitch"], "simulation": {"duration": 1.0, "transient": 0.3}}
JSON
design="$src/data/designs/sprawlita.json"
"$sprawl" synth "$design" --set extensions.hip_tubing_drag.enabled=true \
  --set extensions.hip_tubing_drag.damping=0.001 --experiments "$tmp/experiments.json" --noise 0.02 --seed 3 \
  --out "$tmp/measured.json" > /dev/null 2>&1 || fail "synth exited $?"
ex_args=(--set simulation.duration=1.0 --set simulation.transient=0.3 --measured "$tmp/measured.json"
         --candidates hip_tubing_drag --no-calibrate --scan 2 --max-evaluations 3 --fold-evaluations 2 --jobs 1)
"$sprawl" explain "$design" "${ex_args[@]}" --out "$tmp/ex1.json" --figure "$tmp/ex1.png" > /dev/null 2>&1 ||
  fail "explain exited $?"
"${mpi[@]}" "$sprawl" explain "$design" "${ex_args[@]}" --out "$tmp/exN.json" --figure "$tmp/exN.png" \
  > "$tmp/exN.out" 2> "$tmp/exN.err" || { cat "$tmp/exN.err" >&2; fail "mpirun explain exited $?"; }
# the wall times alone differ: elapsed_s and the seconds per phase (the runs per phase do not)
strip() { python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); [r.pop(k, None) for k in ("elapsed_s", "run_seconds_by_phase")]; print(json.dumps(r, indent=1))' "$1"; }
cmp <(strip "$tmp/ex1.json") <(strip "$tmp/exN.json") || fail "the explain report differs from one process"
[ "$(grep -c '^cause:' "$tmp/exN.out")" -eq 1 ] || { cat "$tmp/exN.out"; fail "not exactly one rank printed"; }

echo "PASS"
