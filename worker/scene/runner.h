// Runner: runs a built scene's stages (settle, then run) and writes its outputs.
//
// Files in RunnerOptions::out_dir (created if missing; existing files of the same names are
// replaced):
//   timeseries.csv    one row per outputs.timeseries_interval of the run stage (after the first
//                     step reaching each multiple of it): time_s (run-stage clock), step,
//                     ke_trans_g<G>_J and ke_rot_g<G>_J per group, contacts_<A>_<B> and
//                     fn_mean_<A>_<B>_N per pair type (g<G> or wall), ke_total_J, max_speed_m_s
//   snap_NNNNNN.vtp / .csv   snapshots at t = 0, every outputs.snapshot_interval and at the end
//   walls_NNNNNN.vtp  the walls at each snapshot (walls.vtp once if no wall ever moves)
//   snapshots.pvd     ParaView collection of the above (part 0 particles, part 1 walls)
//   checkpoint.bin    Simulation::SaveCheckpoint every outputs.checkpoint_interval and at the end
//   summary.json      steps, times, stop reason, dt, Rayleigh time, bodies, spheres
//   on terrain: deposit_thickness.tif, max_flow_height.tif, max_speed.tif,
//                     deposit_outline.geojson, runout_path.geojson (terrain/gis_recorder.h)
//   resume_state.bin, resume_<step>.bin   the latest resume point (RunnerOptions::
//                     resume_interval_s), while the run is unfinished; removed when it ends
// Progress lines go to RunnerOptions::progress about every outputs.progress_interval seconds.
#ifndef DEMSVC_WORKER_SCENE_RUNNER_H_
#define DEMSVC_WORKER_SCENE_RUNNER_H_

#include <array>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "model/states.h"
#include "model/status.h"
#include "worker/scene/factory.h"
#include "worker/scene/run_output.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"

namespace dem::scene {

// Where a run stands, for callers that report progress elsewhere (the service's worker).
struct RunProgress {
  Phase stage = Phase::kSettling;  // kSettling or kRunning
  long step = 0;               // engine steps so far, both stages
  double time = 0;             // s on the stage's clock
  double cap = 0;              // s, the stage's time limit (it may end sooner at rest)
  double kinetic_energy = 0;   // J, all bodies
  double sim_per_wall = 0;     // simulated seconds per wall second, over the last minute or so
};

struct RunnerOptions {
  std::string out_dir = "out";  // output directory
  FILE* progress = stderr;      // progress lines; nullptr = silent
  // Called after each timeseries.csv row of the run stage with the run-stage time and that
  // step's statistics (contacts included); a non-OK status ends the run with it.
  std::function<Status(double t, const Simulation& sim, const StepStats& stats)> on_row;
  // Called about once a second of wall time during both stages.
  std::function<void(const RunProgress&)> on_progress;
  // Polled every few steps of both stages; true ends the run with StopReason::kInterrupted.
  std::function<bool()> cancelled;

  // Resume points, so that a long run stopped by a crash, a restart or a cancel loses at most
  // resume_interval_s of work: every resume_interval_s seconds of wall time (0: never) and
  // when cancelled, the runner saves into out_dir everything it needs to carry on (an engine
  // checkpoint, its own position in both stages and in the output files, and the caller's
  // state from save_state), the state file last, atomically, so a crash at any moment leaves
  // the previous point or the new one. They are removed when the run ends other than
  // cancelled. A resumed run writes the same files, bit for bit, as one never stopped.
  double resume_interval_s = 0;
  // Carry on from the resume point in out_dir, if there is one (else start afresh; RunSummary
  // says which). A point made under another resume_key (the caller's fingerprint of the scene
  // and of the engine build) is an error if resume_key_must_match, else ignored.
  bool resume = false;
  bool resume_key_must_match = true;
  std::string resume_key;
  // Called with the point's step when a point of another resume_key is ignored (the run
  // then starts afresh), so that the caller can say so.
  std::function<void(long step)> on_point_ignored;
  std::function<std::string()> save_state;                // the caller's state at a point
  std::function<Status(const std::string&)> load_state;  // ... given back on resuming
};

struct RunSummary {
  StopReason stop_reason = StopReason::kMaxTime;
  SettleReason settle_reason = SettleReason::kNone;  // kNone without a settle stage
  long steps = 0;             // all steps, settling included
  long settle_steps = 0;
  double settle_time = 0;     // s of simulated time spent settling
  double simulated_time = 0;  // s, run stage
  double wall_time = 0;       // s, both stages
  double time_step = 0;       // s
  double rayleigh_time = 0;   // s
  int bodies = 0;             // bodies the scene inserted
  int spheres = 0;            // their spheres
  int snapshots = 0;
  long neighbor_builds = 0;   // neighbour-list rebuilds, both stages
  double final_kinetic_energy = 0;  // J
  int bodies_at_end = 0;             // bodies left (sinks remove some)
  std::vector<SinkCount> removed;    // what the sinks removed, by sink and group
  std::vector<FactoryReport> factories;  // what each factory inserted
  // Each wall's loads over the run stage (as summary.json's wall_loads), when reported.
  std::vector<std::string> wall_names;
  std::vector<WallLoadTally> wall_loads;
  long resumed_at_step = -1;  // the engine step this run carried on from, or -1
  // On terrain: the GIS outputs' figures (terrain/gis_recorder.h), name -> value, and each
  // one's definition.
  std::vector<std::pair<std::string, double>> terrain;
  std::vector<std::array<std::string, 2>> terrain_definitions;
};

// Runs the stages of `scene` on built.sim (from BuildSimulation(scene)). Errors are I/O failures
// (naming the file) or FailedPrecondition when the state stops being finite.
Result<RunSummary> RunScene(const Scene& scene, BuiltScene* built, const RunnerOptions& options);

// What a resume point in `dir` says, for callers that want to tell the user before running.
struct ResumePointInfo {
  bool exists = false;
  std::string key;
  long step = 0;
  Phase stage = Phase::kSettling;  // kSettling or kRunning
};
Result<ResumePointInfo> ReadResumePoint(const std::string& dir);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_RUNNER_H_
