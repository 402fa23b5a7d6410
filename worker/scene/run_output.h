// RunOutput: the files a scene run writes into its output directory (see runner.h for the list).
// Times passed in are on the run-stage clock (t = 0 when settling ends); snapshots carry that
// time too, so the frames line up with the wall schedule and timeseries.csv.
#ifndef DEMSVC_WORKER_SCENE_RUN_OUTPUT_H_
#define DEMSVC_WORKER_SCENE_RUN_OUTPUT_H_

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "worker/engine/simulation.h"
#include "worker/engine/snapshot_writer.h"
#include "model/status.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"

namespace dem::scene {

struct RunSummary;

// One wall's load over the run stage, from the engine's per-step WallLoad: what timeseries.csv
// (the mean over each row's interval) and summary.json (the peaks, the impulses) report.
struct WallLoadTally {
  Vec3 impulse, angular_impulse;  // since the last row, N s and N m s
  double span = 0;                // s since the last row
  Vec3 total_impulse, total_angular_impulse;  // over the run stage
  double peak_force = 0, peak_force_time = -1;  // largest |F| of any step, N, and when (s)
  Vec3 peak_force_vector;
  double peak_torque = 0, peak_torque_time = -1;  // largest |T|, N m, and when (s)
  Vec3 peak_torque_vector;

  void Add(double t, double dt, const WallLoad& load);
};

class RunOutput {
 public:
  // Where the files stood at some moment: enough to carry on writing them from there.
  struct Position {
    long timeseries_bytes = 0;
    int snapshots = 0;
    double last_snapshot_time = -1;
    std::vector<PvdEntry> pvd;
    std::vector<WallLoadTally> loads;  // one per wall when the scene reports wall loads
  };

  // Creates `dir` if needed and opens timeseries.csv with its header; or, given `resume`,
  // cuts timeseries.csv back to the position's length and appends to it (the snapshots after
  // the position are overwritten as the run reaches them again). From `built`: the bodies'
  // groups, the walls' load points and the planes' drawing size.
  static Result<std::unique_ptr<RunOutput>> Open(const Scene& scene, const BuiltScene& built,
                                                 const std::string& dir,
                                                 const Position* resume = nullptr);
  ~RunOutput();
  RunOutput(const RunOutput&) = delete;
  RunOutput& operator=(const RunOutput&) = delete;

  // Adds the last step's wall loads (of duration dt, ending at run time t) to the tallies.
  void AddWallLoads(double run_time, double dt, const std::vector<WallLoad>& loads);
  bool tracks_wall_loads() const { return !load_points_.empty(); }
  // A row: energies and contacts from `stats`, the walls' mean loads since the last row, and
  // (with sinks) what they have removed so far, from `sim`.
  Status WriteTimeseriesRow(double run_time, const StepStats& stats, const Simulation& sim);
  // Particles (vtp and/or csv), walls and the updated snapshots.pvd.
  Status WriteSnapshot(double run_time, const Simulation& sim);
  // checkpoint.bin, replaced atomically.
  Status SaveCheckpoint(const Simulation& sim);
  Status WriteSummary(const Scene& scene, const RunSummary& summary);

  Position position() const;

  int snapshots() const { return snapshots_; }
  // The walls' names and their tallies (empty when no wall loads are reported).
  const std::vector<std::string>& wall_names() const { return wall_names_; }
  const std::vector<WallLoadTally>& wall_loads() const { return loads_; }
  double last_snapshot_time() const { return last_snapshot_time_; }

 private:
  RunOutput(const Scene& scene, const BuiltScene& built, std::string dir);
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  std::string dir_;
  std::vector<int> groups_;
  bool vtp_, csv_, walls_move_, has_walls_, has_sinks_;
  double plane_half_size_;
  std::vector<std::string> wall_names_;
  std::vector<Vec3> load_points_;  // empty: no wall loads reported
  std::vector<WallLoadTally> loads_;
  FILE* timeseries_ = nullptr;
  std::vector<PvdEntry> pvd_;
  int snapshots_ = 0;
  double last_snapshot_time_ = -1;
};

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_RUN_OUTPUT_H_
