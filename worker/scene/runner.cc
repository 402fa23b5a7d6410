#include "worker/scene/runner.h"

#include "worker/terrain/gis_recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>

#include "worker/engine/byte_io.h"
#include "worker/scene/json_reader.h"
#include "worker/scene/json_writer.h"
#include "worker/scene/run_output.h"

namespace dem::scene {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Steps between kinetic-energy checks of the settle and at-rest criteria: Stats() walks every
// body, so it is not worth doing every step.
constexpr long kEnergyCheckEvery = 10;

// A stage's key in the scene file ("settle", "run"), as the progress lines name it.
const char* StageKey(Phase p) { return p == Phase::kSettling ? "settle" : "run"; }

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
  void Maybe(Phase stage, double t, double cap, bool cap_is_bound, const Simulation& sim) {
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
      // Smoothed over about a minute: the rate of one second swings with the neighbour
      // rebuilds and the samples' analysis (at full scale a second holds ~20 steps), and an
      // ETA from it read 14 h and 370 h for two like cases side by side.
      const double dt = Seconds(now - call_.wall);
      const double rate = (sim.time() - call_.time) / dt;
      rate_ = rate_ > 0 ? rate_ + std::min(1.0, dt / kRateTau) * (rate - rate_) : rate;
      p.sim_per_wall = rate_;
      callback_(p);
      call_ = {now, sim.step(), sim.time()};
    }
    if (!line_due) return;
    const double dt_wall = Seconds(now - line_.wall);
    const double steps_per_s = (sim.step() - line_.step) / dt_wall;
    const double sim_per_s = (sim.time() - line_.time) / dt_wall;
    std::fprintf(out_, "[%s] t=%.4f s", StageKey(stage), t);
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
  static constexpr double kRateTau = 60.0;          // s of wall time, the rate's smoothing
  struct Mark {
    Clock::time_point wall;
    long step;
    double time;
  };
  FILE* out_;
  double interval_;
  std::function<void(const RunProgress&)> callback_;
  Mark line_, call_;
  double rate_ = 0;  // simulated s per wall s, smoothed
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

  // When the energy went (and stayed) below the threshold, or -1: a resume point keeps it.
  double since() const { return since_; }
  void set_since(double t) { since_ = t; }

 private:
  double threshold_, sustain_;
  double since_ = -1;
};

Status Unstable(double t) {
  return Status::FailedPrecondition(
      "the simulation became unstable (non-finite kinetic energy at t = " + std::to_string(t) +
      " s); lower simulation.time_step or simulation.rayleigh_fraction");
}

// Everything the runner needs, beside the engine's checkpoint, to carry on from a step.
struct ResumeState {
  std::string key;
  int64_t step = 0;
  int32_t stage = 0;  // 0: settling, 1: running
  double settle_rest_since = -1;
  bool settle_damping_on = false;  // the settle stage's damping has started
  std::string settle_reason;
  int64_t settle_steps = 0;
  double settle_time = 0;
  double t0 = 0, next_row = 0, next_snapshot = 0, next_checkpoint = 0, run_rest_since = -1;
  double wall_time = 0;  // s, both stages, up to the point
  RunOutput::Position out;
  std::string caller;      // RunnerOptions::save_state's
  std::string checkpoint;  // the engine checkpoint's file name, beside the state
  std::string factories;   // Factories::Encode's
  std::string gis;         // terrain::GisRecorder::Encode's (a run on terrain)
};

// 2: the walls' load tallies joined the output position; 3: the factories' state; 4: whether
// the settle stage's damping has started; 5: the terrain outputs' maxima and path.
constexpr char kResumeMagic[] = "demsvc-resume-5\n";

void PutVec3(ByteWriter& b, Vec3 v) {
  b.Put(v.x);
  b.Put(v.y);
  b.Put(v.z);
}
void GetVec3(ByteReader& r, Vec3* v) {
  r.Get(v->x);
  r.Get(v->y);
  r.Get(v->z);
}
constexpr const char* kResumeStateFile = "resume_state.bin";

std::string Encode(const ResumeState& st) {
  ByteWriter b;
  b.PutString(std::string(kResumeMagic));
  b.PutString(st.key);
  b.Put(st.step);
  b.Put(st.stage);
  b.Put(st.settle_rest_since);
  b.Put(static_cast<int32_t>(st.settle_damping_on));
  b.PutString(st.settle_reason);
  b.Put(st.settle_steps);
  b.Put(st.settle_time);
  for (double v : {st.t0, st.next_row, st.next_snapshot, st.next_checkpoint, st.run_rest_since,
                   st.wall_time})
    b.Put(v);
  b.Put(static_cast<int64_t>(st.out.timeseries_bytes));
  b.Put(static_cast<int32_t>(st.out.snapshots));
  b.Put(st.out.last_snapshot_time);
  b.Put(static_cast<uint64_t>(st.out.pvd.size()));
  for (const PvdEntry& e : st.out.pvd) {
    b.Put(e.time);
    b.PutString(e.file);
    b.Put(static_cast<int32_t>(e.part));
  }
  b.Put(static_cast<uint64_t>(st.out.loads.size()));
  for (const WallLoadTally& w : st.out.loads) {
    for (Vec3 v : {w.impulse, w.angular_impulse, w.total_impulse, w.total_angular_impulse,
                   w.peak_force_vector, w.peak_torque_vector})
      PutVec3(b, v);
    for (double v : {w.span, w.peak_force, w.peak_force_time, w.peak_torque, w.peak_torque_time})
      b.Put(v);
  }
  b.PutString(st.caller);
  b.PutString(st.checkpoint);
  b.PutString(st.factories);
  b.PutString(st.gis);
  return b.bytes();
}

Result<ResumeState> Decode(std::string_view bytes, const std::string& path) {
  ByteReader r(bytes);
  ResumeState st;
  std::string magic;
  r.GetString(magic);
  if (magic != kResumeMagic)
    return Status::InvalidArgument(path + ": not a resume point of this runner version");
  r.GetString(st.key);
  r.Get(st.step);
  r.Get(st.stage);
  r.Get(st.settle_rest_since);
  int32_t damping_on = 0;
  r.Get(damping_on);
  st.settle_damping_on = damping_on == 1;
  r.GetString(st.settle_reason);
  r.Get(st.settle_steps);
  r.Get(st.settle_time);
  for (double* v : {&st.t0, &st.next_row, &st.next_snapshot, &st.next_checkpoint,
                    &st.run_rest_since, &st.wall_time})
    r.Get(*v);
  int64_t ts = 0;
  int32_t snaps = 0;
  uint64_t np = 0;
  r.Get(ts);
  r.Get(snaps);
  r.Get(st.out.last_snapshot_time);
  r.Get(np);
  st.out.timeseries_bytes = static_cast<long>(ts);
  st.out.snapshots = snaps;
  for (uint64_t k = 0; r.ok() && k < np; ++k) {
    PvdEntry e;
    int32_t part = 0;
    r.Get(e.time);
    r.GetString(e.file);
    r.Get(part);
    e.part = part;
    st.out.pvd.push_back(e);
  }
  uint64_t nl = 0;
  r.Get(nl);
  for (uint64_t k = 0; r.ok() && k < nl && k < 1000000; ++k) {
    WallLoadTally w;
    for (Vec3* v : {&w.impulse, &w.angular_impulse, &w.total_impulse, &w.total_angular_impulse,
                    &w.peak_force_vector, &w.peak_torque_vector})
      GetVec3(r, v);
    for (double* v : {&w.span, &w.peak_force, &w.peak_force_time, &w.peak_torque,
                      &w.peak_torque_time})
      r.Get(*v);
    st.out.loads.push_back(w);
  }
  r.GetString(st.caller);
  r.GetString(st.checkpoint);
  r.GetString(st.factories);
  r.GetString(st.gis);
  if (!r.ok() || !r.at_end() || nl != st.out.loads.size() || (st.stage != 0 && st.stage != 1) ||
      (damping_on != 0 && damping_on != 1) ||
      st.checkpoint.find('/') != std::string::npos)
    return Status::InvalidArgument(path + ": resume point is truncated or corrupt");
  return st;
}

// Makes resume points (see RunnerOptions::resume_interval_s) and removes them at the end.
class ResumePoints {
 public:
  ResumePoints(const RunnerOptions& o, const Simulation& sim, double wall_before)
      : o_(o), sim_(sim), start_(Clock::now()), last_(start_), wall_before_(wall_before) {}

  bool enabled() const { return o_.resume_interval_s > 0; }
  bool Due() const { return enabled() && Seconds(Clock::now() - last_) >= o_.resume_interval_s; }
  double wall_time() const { return wall_before_ + Seconds(Clock::now() - start_); }
  void set_current(std::string checkpoint) { current_ = std::move(checkpoint); }

  // Saves a point from `st` (the runner's position; step, key, caller state and checkpoint
  // are filled in here): the engine checkpoint under a name of its own, then the state file
  // that names it, each through a rename; then the previous checkpoint goes.
  Status Save(ResumeState st) {
    st.key = o_.resume_key;
    st.step = sim_.step();
    st.wall_time = wall_time();
    if (o_.save_state) st.caller = o_.save_state();
    st.checkpoint = "resume_" + std::to_string(st.step) + ".bin";
    const std::string ckpt = Path(st.checkpoint);
    DEM_RETURN_IF_ERROR(sim_.SaveCheckpoint(ckpt + ".partial"));
    DEM_RETURN_IF_ERROR(Rename(ckpt + ".partial", ckpt));
    DEM_RETURN_IF_ERROR(WriteFileAtomically(Path(kResumeStateFile), Encode(st)));
    if (!current_.empty() && current_ != st.checkpoint) Remove(Path(current_));
    current_ = st.checkpoint;
    last_ = Clock::now();
    return Status::Ok();
  }

  // The run is over: its resume point is of no more use.
  void RemoveAll() {
    Remove(Path(kResumeStateFile));
    if (!current_.empty()) Remove(Path(current_));
    current_.clear();
  }

 private:
  std::string Path(const std::string& name) const { return o_.out_dir + "/" + name; }
  static Status Rename(const std::string& from, const std::string& to) {
    std::error_code ec;
    std::filesystem::rename(from, to, ec);
    if (ec) return Status::IoError(to + ": cannot rename into place: " + ec.message());
    return Status::Ok();
  }
  static void Remove(const std::string& path) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  const RunnerOptions& o_;
  const Simulation& sim_;
  Clock::time_point start_, last_;
  double wall_before_;
  std::string current_;
};

Result<std::optional<ResumeState>> LoadResumeState(const std::string& dir) {
  const std::string path = dir + "/" + kResumeStateFile;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::optional<ResumeState>();
  Result<std::string> text = ReadTextFile(path, "resume point");
  if (!text.ok()) return text.status();
  Result<ResumeState> st = Decode(*text, path);
  if (!st.ok()) return st.status();
  return std::optional<ResumeState>(std::move(*st));
}

// Runs the settle stage to rest, its time cap or an interruption. `point(rest)` is called
// after every step (it makes a resume point when one is due). `*damping_on`: whether the
// stage's damping has started (carried by resume points); the engine's damping is off again
// when this returns.
Result<SettleReason> Settle(const Scene& scene, Simulation& sim, ProgressMeter& meter,
                           const RunnerOptions& options, RestDetector& rest, bool* damping_on,
                           const std::function<Status(const RestDetector&)>& point) {
  const SettleStage& s = scene.settle;
  const double dt = sim.time_step();
  struct DampingOff {
    Simulation& sim;
    ~DampingOff() { (void)sim.SetLocalDamping(0); }
  } off{sim};
  if (s.damping > 0 && std::isinf(s.damping_below) && !*damping_on) {
    *damping_on = true;
    if (options.progress != nullptr)
      std::fprintf(options.progress, "[settle] damping %g from the start\n", s.damping);
  }
  DEM_RETURN_IF_ERROR(sim.SetLocalDamping(*damping_on ? s.damping : 0));
  while (sim.time() < s.max_time - 0.5 * dt) {
    sim.Step();
    if (sim.step() % kEnergyCheckEvery == 0) {
      bool bad = false;
      const double ke = sim.Stats().kinetic_energy / std::max(1, sim.num_bodies());
      const bool at_rest = rest.Update(sim.time(), ke, &bad);
      if (bad) return Unstable(sim.time());
      if (!*damping_on && s.damping > 0 && ke <= s.damping_below && sim.time() >= s.min_time) {
        *damping_on = true;
        DEM_RETURN_IF_ERROR(sim.SetLocalDamping(s.damping));
        if (options.progress != nullptr)
          std::fprintf(options.progress, "[settle] damping %g from t=%.4f s (KE %.3g J/body)\n",
                       s.damping, sim.time(), ke);
      }
      if (at_rest && sim.time() >= s.min_time) return SettleReason::kSettled;
    }
    meter.Maybe(Phase::kSettling, sim.time(), s.max_time, true, sim);
    DEM_RETURN_IF_ERROR(point(rest));
    // Last in the step, so that a resume point made on cancelling is one the loop can carry
    // on from exactly.
    if (sim.step() % kEnergyCheckEvery == 0 && options.cancelled && options.cancelled())
      return SettleReason::kInterrupted;
  }
  return SettleReason::kMaxTime;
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

Result<ResumePointInfo> ReadResumePoint(const std::string& dir) {
  Result<std::optional<ResumeState>> st = LoadResumeState(dir);
  if (!st.ok()) return st.status();
  ResumePointInfo info;
  if (!st->has_value()) return info;
  const ResumeState& s = **st;
  info.exists = true;
  info.key = s.key;
  info.step = s.step;
  info.stage = s.stage == 0 ? Phase::kSettling : Phase::kRunning;
  return info;
}

namespace {

// The resume point in options.out_dir to carry on from: none when resuming is off, when
// there is none, or when it is another run's (FailedPrecondition then if it must match).
Result<std::optional<ResumeState>> FindResumePoint(const RunnerOptions& options) {
  if (!options.resume) return std::optional<ResumeState>();
  Result<std::optional<ResumeState>> st = LoadResumeState(options.out_dir);
  if (!st.ok()) return st.status();
  if (st->has_value() && (*st)->key != options.resume_key) {
    if (options.resume_key_must_match) {
      return Status::FailedPrecondition(
          options.out_dir + " holds a resume point of another run (made for \"" + (*st)->key +
          "\", this run is \"" + options.resume_key +
          "\"); start afresh (dem-worker run --fresh) or use another output directory");
    }
    if (options.on_point_ignored) options.on_point_ignored((*st)->step);
    st->reset();
  }
  return st;
}

// Puts the simulation where the resume point `rs` left it: the walls' schedules, the engine's
// checkpoint, the caller's state.
Status Restore(const ResumeState& rs, const RunnerOptions& options, BuiltScene* built,
               Factories& factories) {
  Simulation& sim = *built->sim;
  if (rs.stage == 1) DEM_RETURN_IF_ERROR(StartWallSchedules(*built, rs.t0));
  DEM_RETURN_IF_ERROR(
      sim.LoadCheckpoint(options.out_dir + "/" + rs.checkpoint, !factories.empty()));
  DEM_RETURN_IF_ERROR(factories.Decode(rs.factories).WithPrefix(options.out_dir));
  if (sim.step() != rs.step)
    return Status::FailedPrecondition(options.out_dir + "/" + rs.checkpoint + " is at step " +
                                      std::to_string(sim.step()) + ", its resume point at " +
                                      std::to_string(rs.step) +
                                      "; start afresh (dem-worker run --fresh)");
  if (options.load_state) DEM_RETURN_IF_ERROR(options.load_state(rs.caller));
  return Status::Ok();
}

// What the run's end leaves in the summary, whether it finished or was interrupted.
void EndOfRun(const Simulation& sim, double wall_time, const Factories& factories,
              RunSummary* summary) {
  summary->factories = factories.reports();
  summary->steps = sim.step();
  summary->neighbor_builds = sim.neighbor_builds();
  summary->final_kinetic_energy = sim.Stats().kinetic_energy;
  summary->bodies_at_end = sim.num_bodies();
  summary->removed = sim.removed();
  summary->wall_time = wall_time;
}

// The progress stream's first lines: the scene's size, step and kernel, and where a resumed
// run carries on from.
void PrintStart(FILE* f, const Scene& scene, const Simulation& sim, const RunSummary& summary,
                const std::optional<ResumeState>& resumed) {
  const double dt = sim.time_step();
  std::fprintf(f,
               "%s: %d bodies, %d spheres, dt=%.4g s (%.3g x Rayleigh time %.4g s), "
               "contact kernel %s (%d lanes)\n",
               scene.source.c_str(), summary.bodies, summary.spheres, dt,
               dt / summary.rayleigh_time, summary.rayleigh_time, SimdName(sim.simd_level()),
               SimdLanes(sim.simd_level()));
  if (resumed) {
    std::fprintf(f, "resumed from the point at step %ld (%s, t=%.4f s)\n",
                 static_cast<long>(resumed->step), resumed->stage == 0 ? "settling" : "running",
                 resumed->stage == 0 ? sim.time() : sim.time() - resumed->t0);
  }
}

// The progress stream's last lines: how the run ended and where its step time went.
void PrintDone(FILE* f, const Simulation& sim, const RunSummary& summary) {
  std::fprintf(f, "[run] done: %s at t=%.4f s, %ld steps, %d snapshots, %.1f s wall time\n",
               Name(summary.stop_reason), summary.simulated_time, summary.steps,
               summary.snapshots, summary.wall_time);
  const StepTimes st = sim.step_times();
  if (st.total() > 0)
    std::fprintf(f,
                 "[run] step time (this process): integrate %.0f %%, neighbour rebuilds %.0f %%, "
                 "sphere contacts %.0f %%, wall contacts %.0f %%, other %.0f %%\n",
                 100 * st.integrate / st.total(), 100 * st.rebuild / st.total(),
                 100 * st.pair_forces / st.total(), 100 * st.wall_forces / st.total(),
                 100 * st.other / st.total());
}

// Where the run stage's outputs are due next, on its clock (engine time t0 + t).
struct RunSchedule {
  double t0 = 0, next_row = 0, next_snapshot = INFINITY, next_checkpoint = INFINITY;
};

// Steps the run stage to its end time or time cap, to rest, or until the caller interrupts it,
// writing its rows, snapshots and checkpoints when due; `point()` makes a resume point.
Result<StopReason> RunLoop(const Scene& scene, Simulation& sim, RunOutput& out,
                           ProgressMeter& meter, const RunnerOptions& options, RestDetector& rest,
                           RunSchedule* at, ResumePoints& points, Factories& factories,
                           terrain::GisRecorder* gis, const std::function<Status()>& point) {
  const OutputOptions& o = scene.outputs;
  const RunStage& run = scene.run;
  const double dt = sim.time_step();
  const double cap = std::isfinite(run.time) ? run.time : run.max_time;
  const StopReason cap_reason =
      std::isfinite(run.time) ? StopReason::kEndTime : StopReason::kMaxTime;
  const double rest_after = run.min_time >= 0 ? run.min_time : scene.LastWallEvent();
  const double eps = 1e-9 * dt;
  std::optional<StopReason> reason;
  while (!reason) {
    const double t_before = sim.time() - at->t0;
    if (t_before >= cap - 0.5 * dt) {
      reason = cap_reason;
      break;
    }
    const bool row = t_before + dt >= at->next_row - eps;
    if (row) sim.RequestContactStats();
    sim.Step();
    const double t = sim.time() - at->t0;
    if (out.tracks_wall_loads()) out.AddWallLoads(t, dt, sim.wall_loads());
    if (row && t >= at->next_row - eps) {
      const StepStats st = sim.Stats();
      if (!std::isfinite(st.kinetic_energy)) return Unstable(t);
      DEM_RETURN_IF_ERROR(out.WriteTimeseriesRow(t, st, sim));
      if (options.on_row) DEM_RETURN_IF_ERROR(options.on_row(t, sim, st));
      if (gis != nullptr) gis->Sample(t, sim.TakeSnapshot());
      at->next_row = NextMultiple(t, o.timeseries_interval);
    }
    if (t >= at->next_snapshot - eps) {
      DEM_RETURN_IF_ERROR(out.WriteSnapshot(t, sim));
      at->next_snapshot = NextMultiple(t, o.snapshot_interval);
    }
    if (t >= at->next_checkpoint - eps) {
      DEM_RETURN_IF_ERROR(out.SaveCheckpoint(sim));
      at->next_checkpoint = NextMultiple(t, o.checkpoint_interval);
    }
    if (run.at_rest && sim.step() % kEnergyCheckEvery == 0) {
      bool bad = false;
      const double ke = sim.Stats().kinetic_energy / std::max(1, sim.num_bodies());
      const bool at_rest = rest.Update(t, ke, &bad);
      if (bad) return Unstable(t);
      if (at_rest && t >= rest_after && !factories.active()) reason = StopReason::kAtRest;
    }
    // Last of the step's outputs: a body of a new group resets the step's contact statistics.
    if (!factories.empty()) DEM_RETURN_IF_ERROR(factories.Update(t, sim, options.progress));
    meter.Maybe(Phase::kRunning, t, cap, run.at_rest, sim);
    if (reason) break;
    if (points.Due()) DEM_RETURN_IF_ERROR(point());
    // Last in the step (see Settle).
    if (options.cancelled && sim.step() % kEnergyCheckEvery == 0 && options.cancelled()) {
      reason = StopReason::kInterrupted;
      if (points.enabled()) DEM_RETURN_IF_ERROR(point());
    }
  }
  return *reason;
}

}  // namespace

Result<RunSummary> RunScene(const Scene& scene, BuiltScene* built, const RunnerOptions& options) {
  Simulation& sim = *built->sim;
  const OutputOptions& o = scene.outputs;

  // A resume point to carry on from?
  Result<std::optional<ResumeState>> found = FindResumePoint(options);
  if (!found.ok()) return found.status();
  const std::optional<ResumeState> resumed = std::move(*found);
  RunSummary summary;
  // As the scene built them: a resumed run's checkpoint may hold fewer (sinks).
  summary.bodies = sim.num_bodies();
  summary.spheres = sim.num_spheres();
  // The factories' templates exist before a checkpoint that holds their bodies is loaded.
  Result<std::unique_ptr<Factories>> made = Factories::Make(scene, &sim);
  if (!made.ok()) return made.status();
  const std::unique_ptr<Factories> factories = std::move(*made);
  ResumeState rs;  // where the run stands, for resume points
  if (resumed) {
    rs = *resumed;
    DEM_RETURN_IF_ERROR(Restore(rs, options, built, *factories));
    summary.resumed_at_step = rs.step;
  }
  ResumePoints points(options, sim, resumed ? rs.wall_time : 0.0);
  if (resumed) {
    points.set_current(rs.checkpoint);
  } else if (Result<std::optional<ResumeState>> old = LoadResumeState(options.out_dir);
             old.ok() && old->has_value()) {
    // Starting afresh over an old point: it would no longer match the files.
    points.set_current((*old)->checkpoint);
    points.RemoveAll();
  }

  Result<std::unique_ptr<RunOutput>> opened =
      RunOutput::Open(scene, *built, options.out_dir,
                      resumed && rs.stage == 1 ? &rs.out : nullptr);
  if (!opened.ok()) return opened.status();
  RunOutput& out = **opened;

  summary.time_step = sim.time_step();
  summary.rayleigh_time = sim.rayleigh_time();
  ProgressMeter meter(options.progress, o.progress_interval, sim, options.on_progress);
  if (options.progress != nullptr) PrintStart(options.progress, scene, sim, summary, resumed);
  // Makes a resume point of the current position. Before the run stage starts, `out` holds
  // nothing that a resumed settle would keep (the run stage opens it afresh then).
  // On terrain, what the GIS outputs gather over the run stage.
  std::unique_ptr<terrain::GisRecorder> gis;
  if (built->terrain) {
    gis = std::make_unique<terrain::GisRecorder>(built->terrain, built->terrain_origin,
                                                 built->template_density);
    if (resumed && rs.stage == 1 && !rs.gis.empty()) DEM_RETURN_IF_ERROR(gis->Decode(rs.gis));
  }
  auto save_point = [&]() -> Status {
    if (rs.stage == 1) rs.out = out.position();
    if (rs.stage == 1 && gis) rs.gis = gis->Encode();
    rs.factories = factories->Encode();
    return points.Save(rs);
  };

  if (scene.settle.enabled && (!resumed || rs.stage == 0)) {
    RestDetector rest(scene.settle.kinetic_energy_per_body, scene.settle.sustain);
    if (resumed) rest.set_since(rs.settle_rest_since);
    bool damping_on = resumed && rs.settle_damping_on;
    Result<SettleReason> reason = Settle(
        scene, sim, meter, options, rest, &damping_on, [&](const RestDetector& r) -> Status {
          if (!points.Due()) return Status::Ok();
          rs.stage = 0;
          rs.settle_rest_since = r.since();
          rs.settle_damping_on = damping_on;
          return save_point();
        });
    if (!reason.ok()) return reason.status();
    if (*reason == SettleReason::kInterrupted) {
      if (points.enabled()) {
        rs.stage = 0;
        rs.settle_rest_since = rest.since();
        rs.settle_damping_on = damping_on;
        DEM_RETURN_IF_ERROR(save_point());
      }
      summary.settle_reason = SettleReason::kInterrupted;
      summary.stop_reason = StopReason::kInterrupted;
      EndOfRun(sim, points.wall_time(), *factories, &summary);
      DEM_RETURN_IF_ERROR(out.WriteSummary(scene, summary));
      return summary;
    }
    summary.settle_reason = *reason;
    summary.settle_steps = sim.step();
    summary.settle_time = sim.time();
    if (options.progress != nullptr) {
      std::fprintf(options.progress, "[settle] %s at t=%.4f s after %ld steps\n", Name(*reason),
                   sim.time(), sim.step());
    }
  } else if (resumed) {
    if (!ParseSettleReason(rs.settle_reason, &summary.settle_reason))
      return Status::InvalidArgument(options.out_dir + ": the resume point's settle reason \"" +
                                     rs.settle_reason + "\" is not one of this build's");
    summary.settle_steps = rs.settle_steps;
    summary.settle_time = rs.settle_time;
  }

  RestDetector rest(scene.run.kinetic_energy_per_body, scene.run.sustain);
  RunSchedule at;
  at.next_snapshot = o.snapshot_interval > 0 ? o.snapshot_interval : INFINITY;
  at.next_checkpoint = o.checkpoint_interval > 0 ? o.checkpoint_interval : INFINITY;
  if (resumed && rs.stage == 1) {
    at = {rs.t0, rs.next_row, rs.next_snapshot, rs.next_checkpoint};
    rest.set_since(rs.run_rest_since);
  } else {
    at.t0 = sim.time();
    if (scene.settle.enabled) DEM_RETURN_IF_ERROR(StartWallSchedules(*built, at.t0));
    DEM_RETURN_IF_ERROR(out.WriteSnapshot(0.0, sim));
    if (gis) gis->Sample(0.0, sim.TakeSnapshot());
  }
  rs.stage = 1;
  rs.settle_reason = Name(summary.settle_reason);
  rs.settle_steps = summary.settle_steps;
  rs.settle_time = summary.settle_time;
  rs.t0 = at.t0;
  auto run_point = [&]() -> Status {
    rs.next_row = at.next_row;
    rs.next_snapshot = at.next_snapshot;
    rs.next_checkpoint = at.next_checkpoint;
    rs.run_rest_since = rest.since();
    return save_point();
  };
  const Result<StopReason> reason =
      RunLoop(scene, sim, out, meter, options, rest, &at, points, *factories, gis.get(),
              run_point);
  if (!reason.ok()) return reason.status();

  // (Cancelled, the files are finished as they stand too: a resumed run overwrites them.)
  const double t_end = sim.time() - at.t0;
  summary.stop_reason = *reason;
  summary.steps = sim.step();
  summary.simulated_time = t_end;
  if (out.last_snapshot_time() < t_end) DEM_RETURN_IF_ERROR(out.WriteSnapshot(t_end, sim));
  if (o.checkpoint_interval > 0) DEM_RETURN_IF_ERROR(out.SaveCheckpoint(sim));
  EndOfRun(sim, points.wall_time(), *factories, &summary);
  summary.snapshots = out.snapshots();
  if (out.tracks_wall_loads()) {
    summary.wall_names = out.wall_names();
    summary.wall_loads = out.wall_loads();
  }
  if (gis) {
    const Snapshot last = sim.TakeSnapshot();
    gis->Sample(t_end, last);  // the final state is one of the maxima's samples
    DEM_RETURN_IF_ERROR(
        gis->Write(options.out_dir, last, &summary.terrain_definitions, &summary.terrain));
  }
  DEM_RETURN_IF_ERROR(out.WriteSummary(scene, summary));
  if (*reason != StopReason::kInterrupted) points.RemoveAll();
  if (options.progress != nullptr) PrintDone(options.progress, sim, summary);
  return summary;
}

}  // namespace dem::scene
