#!/usr/bin/env bash
# Fuzzes every target of tests/fuzz for a bounded time with libFuzzer (clang-14, ASan + UBSan),
# starting from the seed corpus in the repo, and prints how many inputs each ran.
# usage: tests/fuzz/run.sh [SECONDS_PER_TARGET]   (default 20; FUZZ_BUILD_DIR=build-fuzz)
# A crash stops it with the input's path: fix the defect, then keep the input in
# tests/fuzz/regressions/<target>/ (the ordinary ctest replays it through the target).
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS_PER_TARGET=${1:-20}
BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${JOBS:-2}
if ! command -v clang++-14 > /dev/null; then
  # deploy/install-deps.sh installs it: missing, the fuzzing did not run, and CI must say so.
  echo "fuzz: clang++-14 is not installed (deploy/install-deps.sh installs it)"
  [ "${FUZZ_OPTIONAL:-0}" = 1 ] && { echo "fuzz: SKIPPED (FUZZ_OPTIONAL=1)"; exit 0; }
  exit 1
fi
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEMSVC_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 > "$BUILD.cmake.log" 2>&1 ||
  { cat "$BUILD.cmake.log"; exit 1; }
cmake --build "$BUILD" -j "$JOBS" --target fuzz_targets > "$BUILD.build.log" 2>&1 ||
  { tail -50 "$BUILD.build.log"; exit 1; }
targets=$(cd tests/fuzz && ls fuzz_*.cc | sed 's/\.cc$//')
status=0
for t in $targets; do
  work="$BUILD/fuzz-corpus/$t"
  crashes="$BUILD/fuzz-crashes/$t"
  mkdir -p "$work" "$crashes"
  cp -n tests/fuzz/corpus/"$t"/* tests/fuzz/regressions/"$t"/* "$work"/ 2> /dev/null || true
  log="$BUILD/fuzz-$t.log"
  if "$BUILD/tests/fuzz/$t" -max_total_time="$SECONDS_PER_TARGET" -timeout=20 -rss_limit_mb=3072 \
      -print_final_stats=1 -artifact_prefix="$crashes/" "$work" > "$log" 2>&1; then
    runs=$(grep -o 'Done [0-9]* runs' "$log" | grep -o '[0-9]*' || echo "?")
    echo "fuzz $t: $runs inputs in ${SECONDS_PER_TARGET} s, no crash"
  else
    status=1
    echo "fuzz $t: FAILED; the input is in $crashes (log $log):"
    grep -E "ERROR|SUMMARY|==[0-9]+==" "$log" | head -5
  fi
done
exit $status
