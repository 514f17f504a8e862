#!/usr/bin/env bash
# MPI throughput: runs per second of one study under `mpirun -np N` (N = 1..4, --jobs 1 thread
# per rank), the speed-up over N = 1, and whether every table is byte-identical to the
# single-process run's. A benchmark, not a test. Needs build-mpi/ (scripts/build_mpi.sh).
#   bench/mpi_scaling.sh [REPEATS (default 2)] [RANKS (default "1 2 3 4")] [DURATION_S (default 8.0)]
# The study: 40 runs of Sprawlita (stride period x leg intersection height, 8 x 5), written to a
# temp dir. On a shared machine, repeat and read the best (min) time as well as the mean.
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-2}
ranks=${2:-"1 2 3 4"}
duration=${3:-8.0}
sprawl=build-mpi/apps/sprawl
[ -x "$sprawl" ] || { echo "build the MPI variant first: scripts/build_mpi.sh" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/study.json" <<JSON
{
  "name": "mpi_scaling",
  "base": {"design": "$PWD/data/designs/sprawlita_tubing_drag.json"},
  "factors": [{"path": "gait.stride_period", "unit": "s", "range": [0.08, 0.2], "count": 8},
              {"path": "legs.intersection.z", "unit": "m", "range": [0.0, 0.2], "count": 5}],
  "design": {"type": "full_factorial"},
  "replicates": 1,
  "seed": 1,
  "responses": ["speed", "period1", "mean_pitch"],
  "simulation": {"duration": $duration}
}
JSON
now() { date +%s.%N; }
t0=$(now)
"$sprawl" doe "$tmp/study.json" --out "$tmp/ref" --jobs 1 --quiet  # the reference table (one process)
tref=$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
t0=$(now)
"$sprawl" doe "$tmp/study.json" --out "$tmp/ref2" --jobs 2 --quiet
tref2=$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
echo "no mpirun: --jobs 1 ${tref} s, --jobs 2 ${tref2} s (std::thread executor)"
awk -F'"status": ?"' 'NF > 1 { split($2, a, "\""); n[a[1]]++ } END { for (s in n) printf "%s %d  ", s, n[s]; print "" }' \
  "$tmp/ref/runs.jsonl" | sed 's/^/statuses: /'
awk -F'"wall_time_s":' 'NF > 1 { v = $2 + 0; s += v; if (v > mx) mx = v; if (mn == "" || v < mn) mn = v; n++ }
  END { printf "run cost: %d runs, mean %.3f s, min %.3f s, max %.3f s (one thread)\n", n, s / n, mn, mx }' "$tmp/ref/runs.jsonl"
# Rank counts interleaved within each repeat, so that a burst of load from someone else's work
# spreads over all of them rather than hitting one.
declare -A best sum same startup
for np in $ranks; do best[$np]=""; sum[$np]=0; same[$np]=yes
  t0=$(now)
  mpirun --allow-run-as-root --oversubscribe -np "$np" "$sprawl" --version > /dev/null
  startup[$np]=$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
done
for r in $(seq 1 "$repeats"); do
  for np in $ranks; do
    rm -rf "$tmp/out"
    t0=$(now)
    mpirun --allow-run-as-root --oversubscribe -np "$np" "$sprawl" doe "$tmp/study.json" --out "$tmp/out" --jobs 1 --quiet
    t=$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.3f", b - a }')
    cmp -s "$tmp/ref/results.json" "$tmp/out/results.json" || same[$np]=NO
    sum[$np]=$(awk -v s="${sum[$np]}" -v t="$t" 'BEGIN { print s + t }')
    best[$np]=$(awk -v b="${best[$np]}" -v t="$t" 'BEGIN { print (b == "" || t < b) ? t : b }')
    echo "  repeat $r, $np ranks: $t s (load $(cut -d' ' -f1 /proc/loadavg))"
  done
done
printf "%-6s %-8s %-10s %-10s %-10s %-9s %-10s %s\n" ranks threads best_s mean_s runs/s speedup startup_s tables
base=""
for np in $ranks; do
  [ -n "$base" ] || base=${best[$np]}
  awk -v np="$np" -v b="${best[$np]}" -v s="${sum[$np]}" -v n="$repeats" -v base="$base" -v same="${same[$np]}" \
      -v st="${startup[$np]}" 'BEGIN {
    printf "%-6d %-8d %-10.2f %-10.2f %-10.2f %-9.2f %-10s %s\n", np, np, b, s / n, 40 / b, base / b, st, same }'
done
echo "(best_s: fastest of $repeats repeats; runs/s and speed-up from best_s; speed-up over the first rank count; startup_s: mpirun of sprawl --version; load: $(cut -d' ' -f1-3 /proc/loadavg))"
