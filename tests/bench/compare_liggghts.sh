#!/usr/bin/env bash
# Runs LIGGGHTS (shared/bench/liggghts) and dem-bench on the same column-collapse cases, one
# right after the other, each wrapped in timed.py so that runs disturbed by other processes are
# flagged CONTENDED. Prints one line per run (also written to $OUT).
# usage: tests/bench/compare_liggghts.sh [BUILD_DIR]   (env: CASES="20000 100000", NPS="1 2",
#        CLUMPS=1 to add the clump variant, WORK=/tmp/liggghts_bench, SHARED=../shared,
#        SIMDS="auto sse2": dem-bench's contact kernel widths, each run after LIGGGHTS,
#        PIN_CPU=0: the CPU that 1-rank and 1-thread runs are bound to, "" = unbound)
# Why bind: on this project's 2-vCPU machine the two CPUs have differed in speed by 30 %
# (`taskset -c 0` vs `-c 1`, same binary, back to back), so an unbound 1-thread run lands on
# either and peers compared one after the other may not get the same CPU.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-$ROOT/build}
SHARED=${SHARED:-$ROOT/../shared}
WORK=${WORK:-/tmp/liggghts_bench}
CASES=${CASES:-"20000 100000"}
NPS=${NPS:-"1 2"}
SIMDS=${SIMDS:-"auto sse2"}
PIN_CPU=${PIN_CPU-0}
pin() {  # pin NP: the command prefix that binds a 1-process run to PIN_CPU
  if [ "$1" = 1 ] && [ -n "$PIN_CPU" ]; then echo "taskset -c $PIN_CPU"; fi
}
TIMED=$SHARED/bench/liggghts/timed.py
BENCH=$BUILD/tests/bench/dem-bench
OUT=${OUT:-$WORK/compare.txt}
mkdir -p "$WORK"
: > "$OUT"
for n in $CASES; do
  steps=20000; [ "$n" = 100000 ] && steps=10000
  for np in $NPS; do
    CASES=$n NPS=$np WORK=$WORK $(pin "$np") bash "$SHARED/bench/liggghts/run.sh" \
      > "$WORK/lig_${n}_$np.log" 2>&1
    lig=$(grep "LIGGGHTS N=$n ranks=$np" "$WORK/results/summary.txt" | tail -1)
    echo "$lig" | tee -a "$OUT"
    for simd in $SIMDS; do
      err=$WORK/ours_${n}_${np}_$simd.err
      ours=$($(pin "$np") "$TIMED" "dem-bench N=$n T=$np simd=$simd" "$np" "$BENCH" column-collapse \
               --spheres "$n" --steps "$steps" --threads "$np" --simd "$simd" 2> "$err" | tail -1)
      flag=$(tail -1 "$err")
      echo "dem-bench N=$n threads=$np simd=$simd steps=$steps $ours [${flag#\# }]" | tee -a "$OUT"
    done
  done
done
if [ "${CLUMPS:-0}" = 1 ]; then
  WORK=$WORK/clumps $(pin 1) bash "$SHARED/bench/liggghts-clumps/run.sh" > "$WORK/lig_clumps.log" 2>&1
  grep "LIGGGHTS-multisphere" "$WORK/clumps/results/summary.txt" | tail -1 | tee -a "$OUT"
  for simd in $SIMDS; do
    err=$WORK/ours_clumps_$simd.err
    ours=$($(pin 1) "$TIMED" "dem-bench clumps T=1 simd=$simd" 1 "$BENCH" column-collapse --spheres 20000 \
             --steps 10000 --threads 1 --clumps --simd "$simd" 2> "$err" | tail -2 | tr '\n' ' ')
    echo "dem-bench clumps threads=1 simd=$simd steps=10000 $ours [$(tail -1 "$err" | sed 's/^# //')]" | tee -a "$OUT"
  done
fi
