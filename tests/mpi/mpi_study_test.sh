#!/usr/bin/env bash
# The MPI build's study test (ctest: mpi_study, only with -DSPRAWL_WITH_MPI=ON):
#   1. mpirun -np 3 sprawl doe and a single-process `sprawl doe --jobs 1` of the same 9-run
#      study write byte-identical results.json and results.csv;
#   2. a worker rank that dies holding a run (SPRAWL_MPI_TEST_DIE_AFTER=1: rank 1 SIGKILLs itself
#      when handed its second run) ends the job with runs missing; resumed under mpirun, the study
#      does exactly the missing runs and its tables are byte-identical again;
#   3. a journal of another study is refused (exit 2) under mpirun too, and the job ends;
#   4. a MULTISTART optimization under mpirun -np 3 writes the same history.json and best.json
#      as in one process.
# Usage: mpi_study_test.sh SPRAWL SOURCE_DIR [MPIRUN]
set -euo pipefail
sprawl=$1
src=$2
mpirun=${3:-mpirun}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mpi=("$mpirun" --allow-run-as-root --oversubscribe -np 3)
source "$(dirname "$0")/mpi_test_lib.sh"
runs_in() { grep -c '"run_index"' "$1/runs.jsonl"; }

cat > "$tmp/study.json" <<JSON
{
  "name": "mpi_test",
  "base": {"design": "$src/data/designs/sprawlita.json"},
  "factors": [{"path": "gait.stride_period", "unit": "s", "range": [0.1, 0.18], "count": 3},
              {"path": "legs.intersection.z", "unit": "m", "range": [0.02, 0.2], "count": 3}],
  "design": {"type": "full_factorial"},
  "replicates": 1,
  "seed": 3,
  "responses": ["speed", "speed_min", "speed_max", "period1", "mean_pitch"],
  "simulation": {"duration": 0.6, "transient": 0.2}
}
JSON

echo "== single process (--jobs 1)"
"$sprawl" doe "$tmp/study.json" --out "$tmp/single" --jobs 1 --quiet
echo "== mpirun -np 3 (--jobs 1 per rank)"
"${mpi[@]}" "$sprawl" doe "$tmp/study.json" --out "$tmp/mpi" --jobs 1 > "$tmp/mpi.out" 2> "$tmp/mpi.err" ||
  { cat "$tmp/mpi.err" >&2; fail "mpirun exited $?"; }
cat "$tmp/mpi.err"
cmp "$tmp/single/results.json" "$tmp/mpi/results.json" || fail "results.json differs from the single-process run"
cmp "$tmp/single/results.csv" "$tmp/mpi/results.csv" || fail "results.csv differs from the single-process run"
[ "$(runs_in "$tmp/mpi")" -eq 9 ] || fail "runs.jsonl does not hold 9 runs"
[ ! -s "$tmp/mpi.out" ] || fail "sprawl doe printed on stdout"
[ "$(grep -c 'sprawl doe: wrote' "$tmp/mpi.err")" -eq 1 ] || fail "more than one rank reported"
grep -q '3 ranks x 1 thread each' "$tmp/mpi.err" || fail "no rank count in the opening line"

echo "== mpirun -np 3 with rank 1 dying when handed its second run"
run_with_dying_rank "$tmp/died.out" "$sprawl" doe "$tmp/study.json" --out "$tmp/died" --jobs 1 --quiet
[ ! -e "$tmp/died/results.json" ] || fail "a job that lost a rank wrote tables"
journaled=$(runs_in "$tmp/died")
echo "   job ended (mpirun exit $rc) with $journaled of 9 runs journaled"
[ "$journaled" -lt 9 ] || fail "all runs journaled although a rank died holding one"

echo "== resumed under mpirun -np 3"
"${mpi[@]}" "$sprawl" doe "$tmp/study.json" --out "$tmp/died" --jobs 1 > "$tmp/resume.out" 2> "$tmp/resume.err" ||
  { cat "$tmp/resume.err" >&2; fail "resume exited $?"; }
if [ "$journaled" -gt 0 ]; then
  grep -q "resuming 'mpi_test': $journaled of 9 runs already in the journal" "$tmp/resume.err" ||
    { cat "$tmp/resume.err" >&2; fail "no resume note for $journaled runs"; }
fi
[ "$(runs_in "$tmp/died")" -eq 9 ] || fail "the resumed journal does not hold each run once"
cmp "$tmp/single/results.json" "$tmp/died/results.json" || fail "resumed results.json differs"
cmp "$tmp/single/results.csv" "$tmp/died/results.csv" || fail "resumed results.csv differs"

echo "== another study's journal is refused under mpirun"
sed 's/"seed": 3/"seed": 4/' "$tmp/study.json" > "$tmp/other.json"
set +e
timeout 120 "${mpi[@]}" "$sprawl" doe "$tmp/other.json" --out "$tmp/mpi" --jobs 1 > "$tmp/other.out" 2>&1
rc=$?
set -e
[ "$rc" -ne 124 ] || fail "the job hung after rank 0 refused the journal"
[ "$rc" -ne 0 ] || fail "another study's journal was accepted"
grep -q "sprawl: error" "$tmp/other.out" || { cat "$tmp/other.out"; fail "no error message"; }
echo "== MULTISTART optimization under mpirun -np 3"
cat > "$tmp/opt.json" <<JSON
{
  "name": "mpi_opt",
  "base": {"design": "$src/data/designs/sprawlita.json"},
  "variables": [{"path": "gait.stride_period", "bounds": [0.10, 0.18]}],
  "objective": {"maximize": "speed"},
  "algorithm": "MULTISTART:LN_COBYLA", "starts": 3, "max_evaluations": 6,
  "simulation": {"duration": 0.6, "transient": 0.2}
}
JSON
"$sprawl" optimize "$tmp/opt.json" --out "$tmp/opt1" --jobs 1 --quiet > "$tmp/opt1.out"
"${mpi[@]}" "$sprawl" optimize "$tmp/opt.json" --out "$tmp/optN" --jobs 1 --quiet > "$tmp/optN.out" 2> "$tmp/optN.err" ||
  { cat "$tmp/optN.err" >&2; fail "mpirun optimize exited $?"; }
cmp "$tmp/opt1/history.json" "$tmp/optN/history.json" || fail "optimize history.json differs from one process"
if [ -e "$tmp/opt1/best.json" ]; then cmp "$tmp/opt1/best.json" "$tmp/optN/best.json" || fail "best.json differs"; fi
[ "$(grep -c '"found"' "$tmp/optN.out")" -eq 1 ] || fail "not exactly one rank printed the result"

echo "PASS"
