// The granular column collapse of shared/bench/liggghts/CASE.md, built on the engine's API so
// that dem-bench and the micro-benchmarks run exactly LIGGGHTS's case.
#ifndef DEMSVC_TESTS_BENCH_COLUMN_CASE_H_
#define DEMSVC_TESTS_BENCH_COLUMN_CASE_H_

#include <memory>
#include <string>

#include "worker/engine/simulation.h"

namespace dem::bench {

struct ColumnOptions {
  int spheres = 20000;       // spheres of the settled 20k column (tiled along y for more)
  bool clumps = false;       // same mass as 4-sphere tetrahedral clumps (edge = r = 2 mm)
  int threads = 1;
  double skin = 0.001;       // m, Verlet skin of the timed run (LIGGGHTS's case: 1 mm)
  long sort_every = -1;      // steps between spatial sorts of the timed run (-1: the engine's)
  SimdLevel simd = SimdLevel::kAuto;  // contact kernel width of the timed run
  long settle_steps = 30000;
  std::string cache_dir;     // settled columns are cached here ("" = no cache)
  bool verbose = true;
};

struct Column {
  std::unique_ptr<Simulation> sim;
  int gate_wall = -1;
  double settle_seconds = 0;  // wall time spent settling (0 when loaded from the cache)
};

// Builds the settled column with the gate still in place. The collapse starts when the caller
// removes the gate (RemoveGate) and steps.
Result<Column> BuildSettledColumn(const ColumnOptions& o);
void RemoveGate(Column& c);

}  // namespace dem::bench

#endif  // DEMSVC_TESTS_BENCH_COLUMN_CASE_H_
