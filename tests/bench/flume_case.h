// The paper's flume as a benchmark: a case's fill built and settled, the gate opened, the flow
// run to `after` seconds past the gate; the state there is what dem-bench flume times steps
// from. The settled fill and the state after the gate are engine checkpoints cached under
// `cache_dir`, named by the case and keyed by CaseResumeKey (case, preset, resolved
// parameters and engine build), so that the first run of a build pays for them once.
#ifndef DEMSVC_TESTS_BENCH_FLUME_CASE_H_
#define DEMSVC_TESTS_BENCH_FLUME_CASE_H_

#include <memory>
#include <string>

#include "worker/scenario/case_file.h"
#include "worker/scene/scene_builder.h"

namespace dem::bench {

struct FlumeBenchOptions {
  scenario::CaseSpec spec;
  int threads = 1;
  double after = 0.3;        // s after the gate opens
  double skin = 0;           // m, the Verlet skin (0: the scene's; the cache key holds it)
  std::string cache_dir;     // "" = no cache (build and settle every time)
  // A state file (written by an earlier run's cache, of any build) to start from instead:
  // the bench then builds the case's scene and loads it, whatever build made it.
  std::string state_file;
  bool verbose = true;
  bool settle_only = false;  // stop when the gate opens (the settled fill)
};

struct FlumeBench {
  scene::BuiltScene built;
  double t0 = 0;             // engine time at which the gate opened
  std::string state_file;    // the state the timed steps start from
  double prepare_seconds = 0;  // wall time spent settling and running to `after` (0: cached)
};

// The case's simulation at `after` s past the gate.
Result<FlumeBench> PrepareFlume(const FlumeBenchOptions& o);

}  // namespace dem::bench

#endif  // DEMSVC_TESTS_BENCH_FLUME_CASE_H_
