#include "worker/scene/runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "worker/scene/run_output.h"

namespace dem::scene {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Steps between kinetic-energy checks of the settle and at-rest criteria: Stats() walks every
// body, so it is not worth doing every step.
constexpr long kEnergyCheckEvery = 10;

// Prints a progress line about every `interval` seconds of wall time, and calls the progress
// callback about once a second.
class ProgressMeter {
 public:
  ProgressMeter(FILE* out, double interval, const Simulation& sim,
                std::function<void(const RunProgress&)> callback)
      : out_(out), interval_(interval), callback_(std::move(callback)) {
    line_ = call_ = {Clock::now(), sim.step(), sim.time()};
  }

  // `t` and `cap` are on the stage's clock; `cap_is_bound`: the stage may end before `cap`.
  void Maybe(const char* stage, double t, double cap, bool cap_is_bound, const Simulation& sim) {
    if (out_ == nullptr && !callback_) return;
    const Clock::time_point now = Clock::now();
    const bool line_due = out_ != nullptr && Seconds(now - line_.wall) >= interval_;
    const bool call_due = callback_ && Seconds(now - call_.wall) >= kCallbackInterval;
    if (!line_due && !call_due) return;
    const StepStats st = sim.Stats();
    if (call_due) {
      RunProgress p;
      p.stage = stage;
      p.step = sim.step();
      p.time = t;
      p.cap = cap;
      p.kinetic_energy = st.kinetic_energy;
      p.sim_per_wall = (sim.time() - call_.time) / Seconds(now - call_.wall);
      callback_(p);
      call_ = {now, sim.step(), sim.time()};
    }
    if (!line_due) return;
    const double dt_wall = Seconds(now - line_.wall);
    const double steps_per_s = (sim.step() - line_.step) / dt_wall;
    const double sim_per_s = (sim.time() - line_.time) / dt_wall;
    std::fprintf(out_, "[%s] t=%.4f s", stage, t);
    if (std::isfinite(cap)) {
      const double eta = sim_per_s > 0 ? (cap - t) / sim_per_s : INFINITY;
      std::fprintf(out_, " of %s%g s (%.1f%%) ETA %s%.0f s", cap_is_bound ? "<=" : "", cap,
                   100.0 * t / cap, cap_is_bound ? "<=" : "", eta);
    }
    std::fprintf(out_, "  KE=%.4g J (%.3g J/body)  %.0f steps/s\n", st.kinetic_energy,
                 st.kinetic_energy / std::max(1, sim.num_bodies()), steps_per_s);
    std::fflush(out_);
    line_ = {now, sim.step(), sim.time()};
  }

 private:
  static constexpr double kCallbackInterval = 1.0;  // s of wall time
  struct Mark {
    Clock::time_point wall;
    long step;
    double time;
  };
  FILE* out_;
  double interval_;
  std::function<void(const RunProgress&)> callback_;
  Mark line_, call_;
};

// Tracks "kinetic energy per body below a threshold for `sustain` seconds".
class RestDetector {
 public:
  RestDetector(double threshold, double sustain) : threshold_(threshold), sustain_(sustain) {}
  // Returns true once at rest; sets *bad when the energy is not finite.
  bool Update(double t, double ke_per_body, bool* bad) {
    *bad = !std::isfinite(ke_per_body);
    if (ke_per_body >= threshold_ || *bad) {
      since_ = -1;
      return false;
    }
    if (since_ < 0) since_ = t;
    return t - since_ >= sustain_;
  }

 private:
  double threshold_, sustain_;
  double since_ = -1;
};

Status Unstable(double t) {
  return Status::FailedPrecondition(
      "the simulation became unstable (non-finite kinetic energy at t = " + std::to_string(t) +
      " s); lower simulation.time_step or simulation.rayleigh_fraction");
}

// Runs the settle stage; returns "settled" or "max_time".
Result<std::string> Settle(const Scene& scene, Simulation& sim, ProgressMeter& meter,
                           const RunnerOptions& options) {
  const SettleStage& s = scene.settle;
  RestDetector rest(s.kinetic_energy_per_body, s.sustain);
  const double dt = sim.time_step();
  while (sim.time() < s.max_time - 0.5 * dt) {
    sim.Step();
    if (sim.step() % kEnergyCheckEvery == 0) {
      if (options.cancelled && options.cancelled()) return std::string("cancelled");
      bool bad = false;
      const double ke = sim.Stats().kinetic_energy / std::max(1, sim.num_bodies());
      const bool at_rest = rest.Update(sim.time(), ke, &bad);
      if (bad) return Unstable(sim.time());
      if (at_rest && sim.time() >= s.min_time) return std::string("settled");
    }
    meter.Maybe("settle", sim.time(), s.max_time, true, sim);
  }
  return std::string("max_time");
}

// Puts the walls' schedules on the engine's clock: run-stage time t is engine time t0 + t.
Status StartWallSchedules(const BuiltScene& built, double t0) {
  for (size_t i = 0; i < built.wall_ids.size(); ++i) {
    WallMotion m = built.run_motions[i];
    for (WallKeyframe& k : m.keyframes) k.time += t0;
    m.remove_at += t0;
    DEM_RETURN_IF_ERROR(built.sim->SetWallMotion(built.wall_ids[i], m));
  }
  return Status::Ok();
}

// Smallest multiple of `interval` strictly after t (with a tolerance for rounding).
double NextMultiple(double t, double interval) {
  return (std::floor(t / interval + 1e-9) + 1) * interval;
}

}  // namespace

Result<RunSummary> RunScene(const Scene& scene, BuiltScene* built, const RunnerOptions& options) {
  Simulation& sim = *built->sim;
  const Clock::time_point start = Clock::now();
  Result<std::unique_ptr<RunOutput>> opened =
      RunOutput::Open(scene, built->plane_half_size, options.out_dir);
  if (!opened.ok()) return opened.status();
  RunOutput& out = **opened;
  const OutputOptions& o = scene.outputs;

  RunSummary summary;
  summary.time_step = sim.time_step();
  summary.rayleigh_time = sim.rayleigh_time();
  summary.bodies = sim.num_bodies();
  summary.spheres = sim.num_spheres();
  const double dt = sim.time_step();
  ProgressMeter meter(options.progress, o.progress_interval, sim, options.on_progress);
  if (options.progress != nullptr) {
    std::fprintf(options.progress,
                 "%s: %d bodies, %d spheres, dt=%.4g s (%.3g x Rayleigh time %.4g s), "
                 "contact kernel %s (%d lanes)\n",
                 scene.source.c_str(), summary.bodies, summary.spheres, dt,
                 dt / summary.rayleigh_time, summary.rayleigh_time, SimdName(sim.simd_level()),
                 SimdLanes(sim.simd_level()));
  }

  if (scene.settle.enabled) {
    Result<std::string> reason = Settle(scene, sim, meter, options);
    if (!reason.ok()) return reason.status();
    summary.settle_reason = *reason;
    summary.settle_steps = sim.step();
    summary.settle_time = sim.time();
    if (options.progress != nullptr) {
      std::fprintf(options.progress, "[settle] %s at t=%.4f s after %ld steps\n", reason->c_str(),
                   sim.time(), sim.step());
    }
  }
  const double t0 = sim.time();
  if (scene.settle.enabled) DEM_RETURN_IF_ERROR(StartWallSchedules(*built, t0));

  const RunStage& run = scene.run;
  const double cap = std::isfinite(run.time) ? run.time : run.max_time;
  const char* cap_reason = std::isfinite(run.time) ? "end_time" : "max_time";
  const double rest_after = run.min_time >= 0 ? run.min_time : scene.LastWallEvent();
  RestDetector rest(run.kinetic_energy_per_body, run.sustain);
  double next_row = 0;
  double next_snapshot = o.snapshot_interval > 0 ? o.snapshot_interval : INFINITY;
  double next_checkpoint = o.checkpoint_interval > 0 ? o.checkpoint_interval : INFINITY;
  DEM_RETURN_IF_ERROR(out.WriteSnapshot(0.0, sim));
  const double eps = 1e-9 * dt;
  std::string reason;
  while (reason.empty()) {
    const double t_before = sim.time() - t0;
    if (t_before >= cap - 0.5 * dt) {
      reason = cap_reason;
      break;
    }
    const bool row = t_before + dt >= next_row - eps;
    if (row) sim.RequestContactStats();
    sim.Step();
    const double t = sim.time() - t0;
    if (row && t >= next_row - eps) {
      const StepStats st = sim.Stats();
      if (!std::isfinite(st.kinetic_energy)) return Unstable(t);
      DEM_RETURN_IF_ERROR(out.WriteTimeseriesRow(t, st));
      if (options.on_row) DEM_RETURN_IF_ERROR(options.on_row(t, sim, st));
      next_row = NextMultiple(t, o.timeseries_interval);
    }
    if (t >= next_snapshot - eps) {
      DEM_RETURN_IF_ERROR(out.WriteSnapshot(t, sim));
      next_snapshot = NextMultiple(t, o.snapshot_interval);
    }
    if (t >= next_checkpoint - eps) {
      DEM_RETURN_IF_ERROR(out.SaveCheckpoint(sim));
      next_checkpoint = NextMultiple(t, o.checkpoint_interval);
    }
    if (options.cancelled && sim.step() % kEnergyCheckEvery == 0 && options.cancelled()) {
      reason = "cancelled";
      break;
    }
    if (run.at_rest && sim.step() % kEnergyCheckEvery == 0) {
      bool bad = false;
      const double ke = sim.Stats().kinetic_energy / std::max(1, sim.num_bodies());
      const bool at_rest = rest.Update(t, ke, &bad);
      if (bad) return Unstable(t);
      if (at_rest && t >= rest_after) reason = "at_rest";
    }
    meter.Maybe("run", t, cap, run.at_rest, sim);
  }

  const double t_end = sim.time() - t0;
  if (out.last_snapshot_time() < t_end) DEM_RETURN_IF_ERROR(out.WriteSnapshot(t_end, sim));
  if (o.checkpoint_interval > 0) DEM_RETURN_IF_ERROR(out.SaveCheckpoint(sim));
  summary.stop_reason = reason;
  summary.steps = sim.step();
  summary.simulated_time = t_end;
  summary.final_kinetic_energy = sim.Stats().kinetic_energy;
  summary.snapshots = out.snapshots();
  summary.neighbor_builds = sim.neighbor_builds();
  summary.wall_time = Seconds(Clock::now() - start);
  DEM_RETURN_IF_ERROR(out.WriteSummary(scene, summary));
  if (options.progress != nullptr) {
    std::fprintf(options.progress,
                 "[run] done: %s at t=%.4f s, %ld steps, %d snapshots, %.1f s wall time\n",
                 reason.c_str(), t_end, summary.steps, summary.snapshots, summary.wall_time);
  }
  return summary;
}

}  // namespace dem::scene
