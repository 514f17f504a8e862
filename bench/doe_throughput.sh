#!/usr/bin/env bash
# DOE throughput: runs per second with 1 and 2 worker threads, the speed-up, and peak memory.
# A benchmark, not a test: it reports rates and ratios.
#   bench/doe_throughput.sh [STUDY] (default data/studies/stiffness_x_angle.json, 605 runs)
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-data/studies/stiffness_x_angle.json}
sprawl=build/apps/sprawl
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
measure() {  # jobs -> "seconds peak_kB runs"
  /usr/bin/time -f "%e %M" -o "$tmp/time_$1" "$sprawl" doe "$study" --out "$tmp/out_$1" --jobs "$1" --quiet
  runs=$(grep -c '"run_index"' "$tmp/out_$1/runs.jsonl")
  echo "$(cat "$tmp/time_$1") $runs"
}
read -r t1 m1 n1 < <(measure 1)
read -r t2 m2 n2 < <(measure 2)
cmp -s "$tmp/out_1/results.json" "$tmp/out_2/results.json" && same=yes || same=NO
awk -v t1="$t1" -v t2="$t2" -v n="$n1" -v m1="$m1" -v m2="$m2" -v same="$same" -v s="$study" 'BEGIN {
  printf "study              %s (%d runs)\n", s, n
  printf "1 thread           %.1f s, %.1f runs/s, peak %.0f MB\n", t1, n / t1, m1 / 1024
  printf "2 threads          %.1f s, %.1f runs/s, peak %.0f MB\n", t2, n / t2, m2 / 1024
  printf "speed-up           %.2fx\n", t1 / t2
  printf "tables identical   %s (results.json of --jobs 1 and --jobs 2)\n", same
}'
