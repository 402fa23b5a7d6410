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

namespace dem::scene {

struct RunSummary;

class RunOutput {
 public:
  // Where the files stood at some moment: enough to carry on writing them from there.
  struct Position {
    long timeseries_bytes = 0;
    int snapshots = 0;
    double last_snapshot_time = -1;
    std::vector<PvdEntry> pvd;
  };

  // Creates `dir` if needed and opens timeseries.csv with its header; or, given `resume`,
  // cuts timeseries.csv back to the position's length and appends to it (the snapshots after
  // the position are overwritten as the run reaches them again).
  static Result<std::unique_ptr<RunOutput>> Open(const Scene& scene, double plane_half_size,
                                                 const std::string& dir,
                                                 const Position* resume = nullptr);
  ~RunOutput();
  RunOutput(const RunOutput&) = delete;
  RunOutput& operator=(const RunOutput&) = delete;

  Status WriteTimeseriesRow(double run_time, const StepStats& stats);
  // Particles (vtp and/or csv), walls and the updated snapshots.pvd.
  Status WriteSnapshot(double run_time, const Simulation& sim);
  // checkpoint.bin, replaced atomically.
  Status SaveCheckpoint(const Simulation& sim);
  Status WriteSummary(const Scene& scene, const RunSummary& summary);

  Position position() const;

  int snapshots() const { return snapshots_; }
  double last_snapshot_time() const { return last_snapshot_time_; }

 private:
  RunOutput(const Scene& scene, double plane_half_size, std::string dir);
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  std::string dir_;
  std::vector<int> groups_;
  bool vtp_, csv_, walls_move_, has_walls_;
  double plane_half_size_;
  FILE* timeseries_ = nullptr;
  std::vector<PvdEntry> pvd_;
  int snapshots_ = 0;
  double last_snapshot_time_ = -1;
};

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_RUN_OUTPUT_H_
