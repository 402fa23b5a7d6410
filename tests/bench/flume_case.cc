#include "tests/bench/flume_case.h"

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "worker/scenario/case_runner.h"
#include "worker/scenario/flume.h"
#include "worker/scene/runner.h"

namespace dem::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Puts the scene's wall schedules on the engine clock with the gate opening at t0 (as the
// runner does when settling ends).
Status StartRun(const scene::BuiltScene& b, double t0) {
  for (size_t i = 0; i < b.wall_ids.size(); ++i) {
    WallMotion m = b.run_motions[i];
    for (WallKeyframe& k : m.keyframes) k.time += t0;
    m.remove_at += t0;
    DEM_RETURN_IF_ERROR(b.sim->SetWallMotion(b.wall_ids[i], m));
  }
  return Status::Ok();
}

// A checkpoint with the gate's opening time beside it (PATH.t0: the key, then t0).
Status SaveState(const Simulation& sim, const std::string& path, const std::string& key,
                 double t0) {
  DEM_RETURN_IF_ERROR(sim.SaveCheckpoint(path + ".partial"));
  std::ofstream meta(path + ".t0");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", t0);
  meta << key << "\n" << buf << "\n";
  meta.close();
  if (!meta) return Status::IoError(path + ".t0: cannot write");
  std::error_code ec;
  fs::rename(path + ".partial", path, ec);
  if (ec) return Status::IoError(path + ": cannot rename into place: " + ec.message());
  return Status::Ok();
}

Result<double> ReadT0(const std::string& path) {
  std::ifstream in(path + ".t0");
  std::string key, t0;
  if (!std::getline(in, key) || !std::getline(in, t0))
    return Status::NotFound(path + ".t0: missing or unreadable (the gate's opening time)");
  char* end = nullptr;
  const double v = std::strtod(t0.c_str(), &end);
  if (*end != '\0') return Status::InvalidArgument(path + ".t0: bad time \"" + t0 + "\"");
  return v;
}

Status LoadState(FlumeBench* b, const std::string& path) {
  Result<double> t0 = ReadT0(path);
  if (!t0.ok()) return t0.status();
  DEM_RETURN_IF_ERROR(StartRun(b->built, *t0));
  DEM_RETURN_IF_ERROR(b->built.sim->LoadCheckpoint(path));
  b->t0 = *t0;
  return Status::Ok();
}

}  // namespace

Result<FlumeBench> PrepareFlume(const FlumeBenchOptions& o) {
  Result<scenario::FlumeParams> params = o.spec.Params();
  if (!params.ok()) return params.status();
  Result<scenario::FlumeScene> fsc = scenario::BuildFlumeScene(o.spec, *params);
  if (!fsc.ok()) return fsc.status();
  scene::Scene sc = fsc->scene;
  if (o.skin > 0) sc.options.skin = o.skin;
  sc.outputs.snapshot_interval = 0;
  sc.outputs.vtp = false;
  sc.outputs.csv = false;
  FlumeBench b;
  Result<scene::BuiltScene> built = scene::BuildSimulation(sc, {.threads = o.threads});
  if (!built.ok()) return built.status();
  b.built = std::move(*built);
  Simulation& sim = *b.built.sim;
  if (!o.state_file.empty()) {
    DEM_RETURN_IF_ERROR(LoadState(&b, o.state_file));
    b.state_file = o.state_file;
    return b;
  }

  std::string key = scenario::CaseResumeKey(o.spec);
  if (o.skin > 0) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " skin %.17g", o.skin);
    key += buf;
  }
  char name[160];
  std::snprintf(name, sizeof name, "flume-%s-s%g-c%g-r%d-%016" PRIx64, o.spec.preset.c_str(),
                o.spec.slope_deg, o.spec.stone_pct, o.spec.replicate, scenario::Fnv1a64(key));
  const bool cache = !o.cache_dir.empty();
  const std::string base = cache ? o.cache_dir + "/" + name : std::string();
  char after_ms[32];
  std::snprintf(after_ms, sizeof after_ms, ".after%.0fms", 1000 * o.after);
  const std::string settled = base + ".settled", after = base + after_ms;
  std::error_code ec;
  if (cache && !o.settle_only && fs::exists(after, ec)) {
    DEM_RETURN_IF_ERROR(LoadState(&b, after));
    b.state_file = after;
    return b;
  }
  const Clock::time_point start = Clock::now();
  if (cache && fs::exists(settled, ec)) {
    DEM_RETURN_IF_ERROR(LoadState(&b, settled));
  } else {
    // The case's own settle stage through the runner (resume points every 5 minutes, so an
    // interrupted preparation carries on), with a run stage of no time: it ends as the gate
    // opens, wall schedules on the engine clock.
    sc.run.time = 0;
    sc.run.at_rest = false;
    scene::RunnerOptions ro;
    ro.out_dir = cache ? base + ".work" : (fs::temp_directory_path() / name).string();
    ro.progress = o.verbose ? stderr : nullptr;
    ro.resume_interval_s = 300;
    ro.resume = true;
    ro.resume_key_must_match = false;
    ro.resume_key = key;
    Result<scene::RunSummary> s = scene::RunScene(sc, &b.built, ro);
    if (!s.ok()) return s.status();
    b.t0 = sim.time();
    fs::remove_all(ro.out_dir, ec);
    if (cache) DEM_RETURN_IF_ERROR(SaveState(sim, settled, key, b.t0));
  }
  if (o.settle_only) {
    b.prepare_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    b.state_file = cache ? settled : std::string();
    return b;
  }
  if (o.verbose)
    std::fprintf(stderr, "# settled at engine t = %.4f s (step %ld); running to %.3g s after the gate\n",
                 b.t0, sim.step(), o.after);
  Clock::time_point last = Clock::now();
  while (sim.time() - b.t0 < o.after - 0.5 * sim.time_step()) {
    sim.Step();
    if (o.verbose && std::chrono::duration<double>(Clock::now() - last).count() > 30) {
      last = Clock::now();
      std::fprintf(stderr, "# run t = %.4f s, step %ld\n", sim.time() - b.t0, sim.step());
    }
  }
  b.prepare_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (cache) {
    DEM_RETURN_IF_ERROR(SaveState(sim, after, key, b.t0));
    b.state_file = after;
  }
  return b;
}

}  // namespace dem::bench
