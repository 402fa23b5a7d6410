#!/usr/bin/env bash
# Runs the paper's grid (slopes 30, 45, 65 x stone contents 0, 30, 50, 70, one replicate) with
# a preset, two cases at a time on one thread each, into OUT/<slope>_<stone>/, then prints the
# sweep statistics. usage: tests/validation/paper_grid.sh [BUILD_DIR] [OUT] [PRESET]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-$ROOT/build}
OUT=${2:-/tmp/paper_grid}
PRESET=${3:-quick}
WORKER=$BUILD/worker/dem-worker
mkdir -p "$OUT"
run_case() {
  local slope=$1 stone=$2 dir=$OUT/$1_$2
  [ -f "$dir/result.json" ] && return 0  # done before
  mkdir -p "$dir"
  printf '{"slope_deg": %s, "stone_pct": %s, "preset": "%s", "replicate": 0}\n' \
    "$slope" "$stone" "$PRESET" > "$dir/case.json"
  local t0=$(date +%s)
  "$WORKER" run "$dir/case.json" --out "$dir" --threads 1 > "$dir/stdout.txt" 2> "$dir/stderr.txt"
  echo "$slope deg, $stone %: $(( $(date +%s) - t0 )) s, $(grep stop_reason "$dir/stdout.txt")"
}
cases=()
for slope in 30 45 65; do for stone in 0 30 50 70; do cases+=("$slope $stone"); done; done
for ((i = 0; i < ${#cases[@]}; i += 2)); do
  run_case ${cases[i]} &
  if (( i + 1 < ${#cases[@]} )); then run_case ${cases[i+1]} & fi
  wait
done
"$WORKER" sweep-stats "$OUT"/*/result.json
