// dem-worker: the DEM worker process. Subcommands live in one table (kCommands); to add one,
// write `int RunFoo(const std::vector<std::string>& args)` and a usage string, and add a row.
//
// Exit codes: 0 success, 1 runtime failure, 2 bad input (usage, scene file, options).
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "model/flags.h"
#include "worker/analysis/repose.h"
#include "worker/scene/body_import.h"
#include "worker/scene/json_reader.h"
#include "worker/scenario/case_runner.h"
#include "worker/scenario/case_file.h"
#include "worker/scenario/flume.h"
#include "worker/scenario/result_files.h"
#include "worker/scenario/sweep_report.h"
#include "worker/scene/runner.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_result.h"
#include "worker/scene/scene_builder.h"
#include "worker/serve/serve_command.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

struct Command {
  const char* name;
  const char* summary;  // one line for the command list
  const char* usage;    // full help text
  int (*run)(const std::vector<std::string>& args);
};

constexpr char kRunUsage[] =
    "usage: dem-worker run CASE.json|SCENE.json --out DIR [--threads N] [--resume-every S]\n"
    "                      [--fresh]\n"
    "\n"
    "A case file runs the paper's flume, e.g.\n"
    "  {\"slope_deg\": 45, \"stone_pct\": 30, \"preset\": \"tiny\", \"replicate\": 0}\n"
    "and writes result.json (every deposit scalar), case_series.csv, outline.geojson and\n"
    "force_pdf.csv beside the scene outputs (docs/flume.md; presets: dem-worker presets).\n"
    "A scene file runs a generic scene (docs/scene-format.md): settles it if it has a settle\n"
    "stage, then runs it to its end time or until it is at rest, writing timeseries.csv,\n"
    "snapshots (snap_NNNNNN.vtp/.csv, snapshots.pvd, walls), checkpoints and summary.json\n"
    "into DIR. Progress goes to stderr.\n"
    "\n"
    "options:\n"
    "  --out DIR      output directory (created if missing; required)\n"
    "  --threads N    OpenMP threads, N >= 0 (0 = automatic: one per 4000 spheres, at\n"
    "                 most the OpenMP default); overrides\n"
    "                 simulation.threads in the scene\n"
    "  --resume-every S  make a resume point every S seconds of wall time (default 600;\n"
    "                 0 = never) and on Ctrl-C or SIGTERM: run the same command again and\n"
    "                 it carries on from there, giving the same results as an unbroken run\n"
    "  --fresh        start from the beginning even if DIR holds a resume point (it is\n"
    "                 discarded)\n"
    "  -h, --help     show this help\n"
    "\n"
    "exit status: 0 done, 1 runtime failure or interrupted (resume point kept), 2 bad input\n"
    "(usage or scene)\n";

constexpr char kPresetsUsage[] =
    "usage: dem-worker presets [--slope DEG] [--stone PCT]\n"
    "\n"
    "Lists the flume presets (paper, standard, medium, quick, tiny): what each changes from the\n"
    "paper's Table 1 and an upper bound of what a case costs (default slope 45, stone 30).\n";

std::string HumanSeconds(double s) {
  char buf[64];
  if (s < 120) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (s < 7200) {
    std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  } else if (s < 172800) {
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f days", s / 86400);
  }
  return buf;
}

int UsageError(const std::string& message, const char* usage) {
  std::fprintf(stderr, "dem-worker: %s\n\n%s", message.c_str(), usage);
  return kExitBadInput;
}

// Set by SIGINT/SIGTERM: the run stops at its next check and keeps a resume point.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnInterrupt(int) { g_interrupted = 1; }

struct RunFlags {
  std::string out_dir;
  int threads = -1;
  double resume_every = 600;  // s of wall time
  bool fresh = false;
};

// After a run the user stopped: where its resume point is and how to carry on.
int Interrupted(const RunFlags& f) {
  const dem::Result<dem::scene::ResumePointInfo> point = dem::scene::ReadResumePoint(f.out_dir);
  if (point.ok() && !point->exists) {
    // Stopped before the first resume point (while the bodies were placed, say).
    std::fprintf(stderr, "dem-worker: interrupted before any resume point was made; running the "
                         "same command again starts afresh\n");
  } else if (f.resume_every > 0) {
    std::fprintf(stderr,
                 "dem-worker: interrupted; a resume point is in %s: run the same command again "
                 "to carry on from it\n",
                 f.out_dir.c_str());
  } else {
    std::fprintf(stderr, "dem-worker: interrupted (no resume point: --resume-every 0)\n");
  }
  return kExitFailure;
}

// A flume case: {"slope_deg": .., "stone_pct": .., "preset": .., "replicate": ..}.
int RunCaseFile(const std::string& path, const std::string& text, const RunFlags& f) {
  dem::Result<dem::scenario::CaseSpec> spec = dem::scenario::ParseCase(text, path);
  if (!spec.ok()) {
    std::fprintf(stderr, "dem-worker: %s\n", spec.status().message().c_str());
    return kExitBadInput;
  }
  dem::scenario::CaseRunOptions o;
  o.out_dir = f.out_dir;
  o.threads = std::max(0, f.threads);
  o.cancelled = [] { return g_interrupted != 0; };
  o.resume_interval_s = f.resume_every;
  o.resume = !f.fresh;
  dem::Result<dem::scenario::CaseResult> r = dem::scenario::RunCase(*spec, o);
  if (!r.ok()) {
    std::fprintf(stderr, "dem-worker: %s\n", r.status().message().c_str());
    const auto code = r.status().code();
    return code == dem::Status::Code::kInvalidArgument ? kExitBadInput : kExitFailure;
  }
  if (r->stop_reason == dem::StopReason::kInterrupted) return Interrupted(f);
  std::printf("stop_reason: %s\n", dem::Name(r->stop_reason));
  for (const char* k : {"runout_m", "width_m", "max_thickness_m", "area_m2", "angle_pos_x_deg",
                        "angle_neg_x_deg", "critical_distance_m", "deposited_mass_kg",
                        "divergence_time_s"}) {
    const double v = r->scalars.at(k);
    if (std::isfinite(v)) {
      std::printf("%-22s %.4g\n", k, v);
    } else {
      std::printf("%-22s -\n", k);
    }
  }
  std::printf("results in %s/result.json\n", f.out_dir.c_str());
  return kExitOk;
}

int RunCommand(const std::vector<std::string>& args) {
  std::string scene_path;
  RunFlags f;
  const dem::Args a(args, {"fresh"});
  std::vector<std::string> pos = a.positional();
  if (a.Has("help") || std::find(pos.begin(), pos.end(), "-h") != pos.end()) {
    std::fputs(kRunUsage, stdout);
    return kExitOk;
  }
  if (!a.error().empty()) return UsageError(a.error(), kRunUsage);
  if (std::string u = a.Unknown({"out", "threads", "resume-every"}); !u.empty())
    return UsageError("unknown option '" + u + "'", kRunUsage);
  if (pos.size() > 1)
    return UsageError("unexpected argument '" + pos[1] + "' (one scene file only)", kRunUsage);
  if (!pos.empty()) scene_path = pos[0];
  f.out_dir = a.Get("out");
  f.fresh = a.Has("fresh");
  std::string err;
  long n = 0;
  if (a.Has("threads")) {
    if (!dem::ParseInt("--threads", a.Get("threads"), 0, 1024, &n, &err))
      return UsageError(err, kRunUsage);
    f.threads = static_cast<int>(n);
  }
  if (a.Has("resume-every") && !dem::ParseNumberIn("--resume-every", a.Get("resume-every"), 0,
                                                    1e9, &f.resume_every, &err))
    return UsageError(err, kRunUsage);
  const std::string& out_dir = f.out_dir;
  const int threads = f.threads;
  if (scene_path.empty()) return UsageError("missing SCENE.json", kRunUsage);
  if (out_dir.empty()) return UsageError("missing --out DIR", kRunUsage);

  std::ifstream in(scene_path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "dem-worker: %s: cannot open the file\n", scene_path.c_str());
    return kExitBadInput;
  }
  std::ostringstream text;
  text << in.rdbuf();
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
  if (dem::scenario::LooksLikeCase(text.str())) return RunCaseFile(scene_path, text.str(), f);

  dem::Result<dem::scene::Scene> scene = dem::scene::LoadScene(scene_path);
  if (!scene.ok()) {
    std::fprintf(stderr, "dem-worker: %s\n", scene.status().message().c_str());
    return kExitBadInput;
  }
  dem::Result<dem::scene::BuiltScene> built =
      dem::scene::BuildSimulation(*scene, {.threads = threads},
                                  [] { return g_interrupted != 0; });
  if (!built.ok()) {
    std::fprintf(stderr, "dem-worker: %s\n", built.status().message().c_str());
    const dem::Status::Code code = built.status().code();
    return code == dem::Status::Code::kInternal || code == dem::Status::Code::kCancelled
               ? kExitFailure
               : kExitBadInput;
  }
  dem::scene::RunnerOptions ro;
  ro.out_dir = out_dir;
  ro.progress = stderr;
  ro.cancelled = [] { return g_interrupted != 0; };
  ro.resume_interval_s = f.resume_every;
  ro.resume = !f.fresh;
  // The files the scene names are part of what the run is: another packing, another run.
  ro.resume_key = dem::scene::SceneResumeKey(text.str(), *scene, dem::scenario::EngineVersion());
  dem::Result<dem::scene::RunSummary> summary = dem::scene::RunScene(*scene, &*built, ro);
  if (!summary.ok()) {
    std::fprintf(stderr, "dem-worker: %s\n", summary.status().message().c_str());
    return kExitFailure;
  }
  if (summary->stop_reason == dem::StopReason::kInterrupted) return Interrupted(f);
  return kExitOk;
}

int PresetsCommand(const std::vector<std::string>& args) {
  dem::scenario::CaseSpec c;
  const dem::Args a(args, {});
  const std::vector<std::string>& pos = a.positional();
  if (a.Has("help") || std::find(pos.begin(), pos.end(), "-h") != pos.end()) {
    std::fputs(kPresetsUsage, stdout);
    return kExitOk;
  }
  if (!a.error().empty()) return UsageError(a.error(), kPresetsUsage);
  if (std::string u = a.Unknown({"slope", "stone"}); !u.empty())
    return UsageError("unknown option '" + u + "'", kPresetsUsage);
  if (!pos.empty()) return UsageError("unexpected argument '" + pos[0] + "'", kPresetsUsage);
  std::string err;
  if ((a.Has("slope") && !dem::ParseDouble("--slope", a.Get("slope"), &c.slope_deg, &err)) ||
      (a.Has("stone") && !dem::ParseDouble("--stone", a.Get("stone"), &c.stone_pct, &err)))
    return UsageError(err, kPresetsUsage);
  for (const dem::scenario::Preset& p : dem::scenario::Presets()) {
    c.preset = p.name;
    std::printf("%s: %s\n", p.name.c_str(), p.summary.c_str());
    for (const std::string& line : dem::scenario::DescribeChanges(p.params))
      std::printf("    %s\n", line.c_str());
    dem::Result<dem::scenario::CostEstimate> e = dem::scenario::EstimateCost(c, p.params);
    if (!e.ok()) {
      std::fprintf(stderr, "dem-worker: %s\n", e.status().message().c_str());
      return kExitBadInput;
    }
    std::printf("    cost at slope %g, stone %g %%: %ld spheres, dt %.3g s, at most %ld steps = "
                "%.3g sphere-steps, about %s per thread at most\n",
                c.slope_deg, c.stone_pct, e->spheres, e->time_step, e->steps, e->sphere_steps,
                HumanSeconds(e->seconds_per_thread).c_str());
  }
  return kExitOk;
}

constexpr char kSweepStatsUsage[] =
    "usage: dem-worker sweep-stats RESULT.json...\n"
    "\n"
    "Reads finished cases' result.json files and prints the sweep statistics: replicate\n"
    "mean and standard deviation per slope and stone content, the quadratic fits of the\n"
    "static accumulation angle (the paper's eqs. 20-21) and the trend table (its Table 4).\n";

int SweepStatsCommand(const std::vector<std::string>& args) {
  std::vector<dem::analysis::CaseScalars> cases;
  for (const std::string& a : args) {
    if (a == "-h" || a == "--help") {
      std::fputs(kSweepStatsUsage, stdout);
      return kExitOk;
    }
    dem::Result<dem::analysis::CaseScalars> c = dem::scenario::LoadCaseScalars(a);
    if (!c.ok()) {
      std::fprintf(stderr, "dem-worker: %s\n", c.status().message().c_str());
      return kExitBadInput;
    }
    cases.push_back(*c);
  }
  if (cases.empty()) return UsageError("no result files given", kSweepStatsUsage);
  std::fputs(dem::scenario::FormatSweepStats(dem::analysis::PaperSweepStats(cases)).c_str(),
             stdout);
  return kExitOk;
}

constexpr char kReposeUsage[] =
    "usage: dem-worker repose SCENE.json SNAP.csv [--center X,Y] [--bin M] [--flank LO,HI]\n"
    "                         [--profile FILE.csv]\n"
    "\n"
    "The angle of repose of a heap at rest, from a snapshot CSV of the scene's run\n"
    "(outputs.formats [\"csv\"]; the scene gives the templates' sizes). The heap's axis is\n"
    "vertical through --center (default: the bodies' centre of mass); each body's top, z plus\n"
    "its bounding radius, is binned by distance from the axis (--bin, default the mean body\n"
    "diameter); the profile is the highest top per bin above the lowest body's bottom; a\n"
    "least-squares line through the bins between LO and HI of the apex height (--flank,\n"
    "default 0.2,0.8) gives the angle (docs/scene-format.md, \"Angle of repose\").\n"
    "--profile writes the profile (rho_m,height_m,flank). The last line printed is\n"
    "  angle_of_repose_deg: A\n";

int ReposeCommand(const std::vector<std::string>& args) {
  const dem::Args a(args, {"help"});
  const std::vector<std::string>& pos = a.positional();
  if (a.Has("help") || std::find(pos.begin(), pos.end(), "-h") != pos.end()) {
    std::fputs(kReposeUsage, stdout);
    return kExitOk;
  }
  if (!a.error().empty()) return UsageError(a.error(), kReposeUsage);
  if (const std::string u = a.Unknown({"center", "bin", "flank", "profile"}); !u.empty())
    return UsageError("unknown option '" + u + "'", kReposeUsage);
  if (a.positional().size() != 2)
    return UsageError("give the scene file and the snapshot CSV", kReposeUsage);
  dem::analysis::ReposeOptions o;
  std::string err;
  std::vector<double> v;
  if (a.Has("center")) {
    if (!dem::ParseDoubles("--center", a.Get("center"), &v, &err) || v.size() != 2)
      return UsageError(err.empty() ? "--center takes X,Y (m)" : err, kReposeUsage);
    o.center_given = true, o.cx = v[0], o.cy = v[1];
  }
  if (a.Has("bin") && (!dem::ParseDouble("--bin", a.Get("bin"), &o.bin_width, &err) ||
                         !(o.bin_width > 0)))
    return UsageError(err.empty() ? "--bin must be > 0 m" : err, kReposeUsage);
  if (a.Has("flank")) {
    v.clear();
    if (!dem::ParseDoubles("--flank", a.Get("flank"), &v, &err) || v.size() != 2)
      return UsageError(err.empty() ? "--flank takes LO,HI (fractions of the apex height)" : err,
                        kReposeUsage);
    o.flank_lo = v[0], o.flank_hi = v[1];
  }
  const std::string& scene_path = a.positional()[0];
  dem::Result<std::string> text = dem::scene::ReadTextFile(scene_path, "scene file");
  if (!text.ok()) return std::fprintf(stderr, "dem-worker: %s\n", text.status().message().c_str()), kExitBadInput;
  const std::filesystem::path parent = std::filesystem::path(scene_path).parent_path();
  dem::Result<dem::scene::Scene> scene = dem::scene::ParseScene(
      *text, scene_path, parent.empty() ? "" : parent.string() + "/");
  if (!scene.ok()) return std::fprintf(stderr, "dem-worker: %s\n", scene.status().message().c_str()), kExitBadInput;
  dem::Simulation sim;
  dem::Result<std::vector<dem::BodyInit>> read =
      dem::scene::ReadBodiesFile(*scene, a.positional()[1], &sim);
  if (!read.ok()) return std::fprintf(stderr, "dem-worker: %s\n", read.status().message().c_str()), kExitBadInput;
  std::vector<dem::analysis::HeapBody> heap;
  for (const dem::BodyInit& b : *read) {
    const dem::PreparedClump& pc = sim.prepared_template(b.template_id);
    heap.push_back({b.position.x(), b.position.y(), b.position.z(), pc.bounding_radius, pc.props.mass});
  }
  const std::vector<dem::analysis::HeapBody>* bodies = &heap;
  dem::Result<dem::analysis::ReposeResult> r = dem::analysis::FitRepose(*bodies, o);
  if (!r.ok()) return std::fprintf(stderr, "dem-worker: %s: %s\n", a.positional()[1].c_str(), r.status().message().c_str()), kExitBadInput;
  if (a.Has("profile")) {
    FILE* f = std::fopen(a.Get("profile").c_str(), "w");
    if (f == nullptr) return std::fprintf(stderr, "dem-worker: %s: cannot write\n", a.Get("profile").c_str()), kExitFailure;
    std::fprintf(f, "rho_m,height_m,flank\n");
    for (size_t k = 0; k < r->rho.size(); ++k) {
      const bool flank = r->height[k] >= o.flank_lo * r->apex_height && r->height[k] <= o.flank_hi * r->apex_height;
      std::fprintf(f, "%.9g,%.9g,%d\n", r->rho[k], r->height[k], flank ? 1 : 0);
    }
    if (std::fclose(f) != 0) return std::fprintf(stderr, "dem-worker: %s: write failed\n", a.Get("profile").c_str()), kExitFailure;
  }
  std::printf("bodies: %zu\naxis_m: %.6g,%.6g\nfloor_z_m: %.6g\napex_height_m: %.6g\n", bodies->size(),
              r->cx, r->cy, r->floor_z, r->apex_height);
  std::printf("bin_m: %.6g\nflank_bins: %d\nflank_r2: %.4f\nangle_of_repose_deg: %.3f\n", r->bin_width,
              r->flank_bins, r->r2, r->angle_deg);
  return kExitOk;
}

const Command kCommands[] = {
    {"run", "run a flume case or a scene file offline and write its outputs", kRunUsage,
     RunCommand},
    {"presets", "list the flume presets, what they change and what a case costs",
     kPresetsUsage, PresetsCommand},
    {"sweep-stats", "statistics of finished cases (result.json files) as a sweep",
     kSweepStatsUsage, SweepStatsCommand},
    {"repose", "the angle of repose of a heap at rest, from a snapshot CSV", kReposeUsage,
     ReposeCommand},
    {"serve", "lease cases from demd, run them and upload the results (the service)",
     dem::serve::kServeUsage, dem::serve::ServeCommand},
};

void PrintMainUsage(FILE* f) {
  std::fprintf(f,
               "usage: dem-worker COMMAND [ARGS...]\n"
               "       dem-worker COMMAND --help\n"
               "       dem-worker --version   the engine's version (as result.json records it)\n"
               "\n"
               "commands:\n");
  for (const Command& c : kCommands) std::fprintf(f, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(f, "\nexit status: 0 done, 1 runtime failure, 2 bad input\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "dem-worker: missing COMMAND\n\n");
    PrintMainUsage(stderr);
    return kExitBadInput;
  }
  const std::string name = argv[1];
  if (name == "-h" || name == "--help" || name == "help") {
    PrintMainUsage(stdout);
    return kExitOk;
  }
  if (name == "--version") {
    std::printf("dem-worker %s\n", dem::scenario::EngineVersion());
    return kExitOk;
  }
  for (const Command& c : kCommands) {
    if (name == c.name) return c.run(std::vector<std::string>(argv + 2, argv + argc));
  }
  std::fprintf(stderr, "dem-worker: unknown command '%s'\n\n", name.c_str());
  PrintMainUsage(stderr);
  return kExitBadInput;
}
