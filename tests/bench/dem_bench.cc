// dem-bench: times the granular column collapse of shared/bench/liggghts/CASE.md, or steps of
// the paper's flume in full flow.
//   dem-bench column-collapse --spheres N --steps S --threads T [--clumps] [--settle-steps K]
//                             [--cache DIR]
//   dem-bench flume --preset P --slope S --stone C [--replicate R] [--threads T] [--steps N]
// Settles (or loads a cached settled) column or fill, removes the gate, times S steps and
// prints as its last line `sphere-steps/s: X`.
#include <omp.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>

#include "tests/bench/column_case.h"
#include "tests/bench/flume_case.h"
#include "worker/scenario/flume.h"

namespace {

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "dem-bench: %s\n", why);
  std::fprintf(stderr,
               "usage: dem-bench column-collapse --spheres N --steps S --threads T [--clumps]\n"
               "       dem-bench flume --preset P --slope S --stone C ... (dem-bench flume --help)\n"
               "                 [--settle-steps K] [--cache DIR] [--skin M] [--simd W]\n"
               "                 [--sort-every N]\n"
               "  --spheres N       spheres, a multiple of 20000 (default 20000)\n"
               "  --steps S         timed collapse steps (default 20000)\n"
               "  --threads T       OpenMP threads for the timed run (default 1)\n"
               "  --clumps          the same mass as 4-sphere tetrahedral clumps (d 4 mm)\n"
               "  --skin M          Verlet skin of the timed run in metres (default 0.001, as the\n"
               "                    LIGGGHTS case)\n"
               "  --simd W          contact kernel width: auto (default: the widest this CPU\n"
               "                    has), sse2, avx2 or avx512; all give the same bits\n"
               "  --sort-every N    steps between spatial sorts of the spheres in the timed run\n"
               "                    (default 1000, the engine's; 0 never sorts)\n"
               "  --settle-steps K  settling steps before the gate opens (default 30000)\n"
               "  --cache DIR       where settled columns are kept (default $XDG_CACHE_HOME or\n"
               "                    ~/.cache/demsvc; 'none' disables)\n");
  return 2;
}

int FlumeUsage(const char* why) {
  if (why) std::fprintf(stderr, "dem-bench flume: %s\n", why);
  std::fprintf(stderr,
               "usage: dem-bench flume [--preset P] [--slope S] [--stone C] [--replicate R]\n"
               "                 [--threads T] [--steps N] [--after S] [--cache DIR] [--state FILE]\n"
               "  Builds the case's fill, settles it, opens the gate, runs to --after seconds past\n"
               "  the gate and times N steps of the flow from there. The settled fill and the state\n"
               "  after the gate are cached (keyed by the case and the engine build: a new build\n"
               "  pays for them once; standard 45/30 takes about an hour on 2 threads).\n"
               "  --preset P     paper, standard, medium, quick or tiny (default quick)\n"
               "  --slope S      chute slope, degrees (default 45)\n"
               "  --stone C      stone content, %% (default 30)\n"
               "  --replicate R  replicate (packing seed 1 + R; default 0)\n"
               "  --threads T    OpenMP threads (default 1), for the preparation too\n"
               "  --steps N      timed steps (default 1000)\n"
               "  --after S      seconds after the gate opens where timing starts (default 0.3)\n"
               "  --skin M       Verlet skin in metres for the whole run, preparation included\n"
               "                 (default the scene's: half the smallest radius)\n"
               "  --cache DIR    where states are kept (default $XDG_CACHE_HOME or\n"
               "                 ~/.cache/demsvc; 'none' disables)\n"
               "  --set N=V      a flume parameter on top of the preset (dem-worker presets)\n"
               "  --settle-only  stop at the settled fill: print its settling steps, time, mass\n"
               "                 in the box, height and bulk density (no timing)\n"
               "  --state FILE   time from this state file (a cached *.after*ms file of any build:\n"
               "                 two builds timed on the same state) instead of the cache\n");
  return 2;
}

// A whole decimal number in [min, INT_MAX]: digits only (no sign, no spaces).
bool ParseLong(const char* s, long min, long* out) {
  if (!std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (errno == ERANGE || *end || v < min || v > INT_MAX) return false;
  *out = v;
  return true;
}

// A number: digits, an optional point and exponent, nothing else (no sign, no inf or nan).
bool ParseDouble(const char* s, double* out) {
  if (!(std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '.')) return false;
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (*end || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::string DefaultCache() {
  const char* home = std::getenv("HOME");
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  return xdg ? std::string(xdg) + "/demsvc" : std::string(home ? home : "/tmp") + "/.cache/demsvc";
}

void MakeDirs(const std::string& dir) {
  for (size_t p = 0; p <= dir.size(); ++p)
    if (p == dir.size() || dir[p] == '/') {
      const std::string partial = dir.substr(0, p);
      if (!partial.empty()) mkdir(partial.c_str(), 0755);
    }
}

int Flume(int argc, char** argv) {
  dem::bench::FlumeBenchOptions o;
  long steps = 1000, threads = 1, replicate = 0;
  std::string cache = DefaultCache();
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    const char* v = k + 1 < argc ? argv[k + 1] : "";
    auto integer = [&](long* out, long min) {
      if (!ParseLong(v, min, out)) return false;
      ++k;
      return true;
    };
    auto number = [&](double* out) {
      if (!ParseDouble(v, out)) return false;
      ++k;
      return true;
    };
    if (a == "--preset") {
      if (k + 1 >= argc) return FlumeUsage("--preset needs a name");
      o.spec.preset = argv[++k];
    } else if (a == "--slope") {
      if (!number(&o.spec.slope_deg)) return FlumeUsage("--slope needs degrees");
    } else if (a == "--stone") {
      if (!number(&o.spec.stone_pct)) return FlumeUsage("--stone needs a percentage");
    } else if (a == "--replicate") {
      if (!integer(&replicate, 0)) return FlumeUsage("--replicate needs an integer >= 0");
    } else if (a == "--threads") {
      if (!integer(&threads, 1)) return FlumeUsage("--threads needs a positive integer");
    } else if (a == "--steps") {
      if (!integer(&steps, 1)) return FlumeUsage("--steps needs a positive integer");
    } else if (a == "--after") {
      if (!number(&o.after)) return FlumeUsage("--after needs seconds >= 0");
    } else if (a == "--skin") {
      if (!number(&o.skin) || !(o.skin > 0)) return FlumeUsage("--skin needs a length > 0 in metres");
    } else if (a == "--cache") {
      if (k + 1 >= argc) return FlumeUsage("--cache needs a folder");
      cache = argv[++k];
    } else if (a == "--set") {
      const std::string kv = v;
      const size_t eq = kv.find('=');
      double value = 0;
      if (eq == std::string::npos || eq == 0 || !ParseDouble(kv.c_str() + eq + 1, &value))
        return FlumeUsage("--set needs NAME=VALUE, e.g. fill_length_factor=2.5");
      o.spec.overrides.emplace_back(kv.substr(0, eq), value);
      ++k;
    } else if (a == "--settle-only") {
      o.settle_only = true;
    } else if (a == "--state") {
      if (k + 1 >= argc) return FlumeUsage("--state needs a file");
      o.state_file = argv[++k];
    } else if (a == "--help" || a == "-h") {
      return FlumeUsage(nullptr);
    } else {
      return FlumeUsage(("unknown option '" + a + "'").c_str());
    }
  }
  o.spec.replicate = static_cast<int>(replicate);
  o.threads = static_cast<int>(threads);
  if (dem::Status st = o.spec.Validate(); !st.ok()) return FlumeUsage(st.message().c_str());
  if (cache != "none") {
    MakeDirs(cache);
    o.cache_dir = cache;
  }
  dem::Result<dem::bench::FlumeBench> b = dem::bench::PrepareFlume(o);
  if (!b.ok()) {
    std::fprintf(stderr, "dem-bench flume: %s\n", b.status().message().c_str());
    return 2;
  }
  dem::Simulation& sim = *b->built.sim;
  if (o.settle_only) {
    dem::Result<dem::scenario::FlumeParams> p = o.spec.Params();
    const dem::scenario::FillPacking f =
        dem::scenario::MeasureFill(sim.TakeSnapshot(), o.spec, *p);
    std::printf("# settled fill: %s\n", b->state_file.empty() ? "(not cached)" : b->state_file.c_str());
    std::printf("settle_steps %ld settle_time_s %.4f mass_in_box_kg %.3f height_m %.4f "
                "bulk_density_kg_m3 %.1f upslope_end_m %.4f\n",
                sim.step(), b->t0, f.mass_kg, f.height_m, f.bulk_density_kg_m3, f.upslope_end_m);
    return 0;
  }
  std::printf("# case: flume preset=%s slope=%g stone=%g replicate=%d bodies=%d spheres=%d "
              "threads=%ld simd=%s (%d lanes) dt=%.4g s\n",
              o.spec.preset.c_str(), o.spec.slope_deg, o.spec.stone_pct, o.spec.replicate,
              sim.num_bodies(), sim.num_spheres(), threads, dem::SimdName(sim.simd_level()),
              dem::SimdLanes(sim.simd_level()), sim.time_step());
  std::printf("# state: %s (gate opened at engine t = %.6f s; now %.4f s after it, step %ld)\n",
              b->state_file.empty() ? "(not cached)" : b->state_file.c_str(), b->t0,
              sim.time() - b->t0, sim.step());
  if (b->prepare_seconds > 0) std::printf("# prepared in %.1f s\n", b->prepare_seconds);
  const long builds0 = sim.neighbor_builds();
  const dem::StepTimes times0 = sim.step_times();
  double sphere_steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    sim.Step();
    sphere_steps += sim.num_spheres();  // (bodies may leave during the timed steps)
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const dem::StepTimes t1 = sim.step_times();
  std::printf("# timed steps=%ld wall_s=%.3f ms_per_step=%.3f neighbour_builds=%ld "
              "(pairs %ld, walls %ld, sinks %ld) spheres_at_end=%d\n",
              steps, wall, 1000 * wall / steps, sim.neighbor_builds() - builds0,
              t1.builds_for_pairs - times0.builds_for_pairs,
              t1.builds_for_walls - times0.builds_for_walls,
              t1.builds_for_sinks - times0.builds_for_sinks, sim.num_spheres());
  std::printf("# time per part (s): integrate %.3f, rebuild %.3f, pair forces %.3f, "
              "wall forces %.3f, other %.3f\n",
              t1.integrate - times0.integrate, t1.rebuild - times0.rebuild,
              t1.pair_forces - times0.pair_forces, t1.wall_forces - times0.wall_forces,
              t1.other - times0.other);
  std::printf("sphere-steps/s: %.6g\n", sphere_steps / wall);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)
    return Usage(argc < 2 ? "missing the case name" : nullptr);
  if (std::strcmp(argv[1], "flume") == 0) return Flume(argc, argv);
  if (std::strcmp(argv[1], "column-collapse") != 0)
    return Usage(("unknown case '" + std::string(argv[1]) +
                  "' (known: column-collapse, flume)").c_str());
  dem::bench::ColumnOptions o;
  long steps = 20000, spheres = 20000, threads = 1, settle = 30000;
  std::string cache = DefaultCache();
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    auto value = [&](long* out, long min = 1) {
      if (k + 1 >= argc || !ParseLong(argv[k + 1], min, out)) return false;
      ++k;
      return true;
    };
    if (a == "--spheres") {
      if (!value(&spheres)) return Usage("--spheres needs a positive integer");
    } else if (a == "--steps") {
      if (!value(&steps)) return Usage("--steps needs a positive integer");
    } else if (a == "--threads") {
      if (!value(&threads)) return Usage("--threads needs a positive integer");
    } else if (a == "--settle-steps") {
      if (!value(&settle)) return Usage("--settle-steps needs a positive integer");
    } else if (a == "--skin") {
      char* end = nullptr;
      const char* t = k + 1 < argc ? argv[k + 1] : "";
      const double v = std::strtod(t, &end);
      if (!(std::isdigit(static_cast<unsigned char>(t[0])) || t[0] == '.') || *end ||
          !(v > 0) || !std::isfinite(v))
        return Usage("--skin needs a length > 0 in metres");
      o.skin = v;
      ++k;
    } else if (a == "--sort-every") {
      long v = 0;
      if (!value(&v, 0))
        return Usage("--sort-every needs a number of steps >= 0 (0: never sort)");
      o.sort_every = v;
    } else if (a == "--simd") {
      const std::string w = k + 1 < argc ? argv[k + 1] : "";
      bool known = false;
      for (dem::SimdLevel l : {dem::SimdLevel::kAuto, dem::SimdLevel::kSse2, dem::SimdLevel::kAvx2,
                               dem::SimdLevel::kAvx512})
        if (w == dem::SimdName(l)) {
          o.simd = l;
          known = true;
        }
      if (!known) return Usage("--simd needs one of auto, sse2, avx2, avx512");
      ++k;
    } else if (a == "--clumps") {
      o.clumps = true;
    } else if (a == "--cache") {
      if (k + 1 >= argc) return Usage("--cache needs a folder");
      cache = argv[++k];
    } else if (a == "--help" || a == "-h") {
      return Usage(nullptr);
    } else {
      return Usage(("unknown option '" + a + "'").c_str());
    }
  }
  if (cache != "none") {
    MakeDirs(cache);
    o.cache_dir = cache;
  }
  o.spheres = static_cast<int>(spheres);
  o.threads = static_cast<int>(threads);
  o.settle_steps = settle;
  auto col = dem::bench::BuildSettledColumn(o);
  if (!col.ok()) {
    std::fprintf(stderr, "dem-bench: %s\n", col.status().message().c_str());
    return 2;
  }
  dem::Simulation& sim = *col->sim;
  dem::bench::RemoveGate(*col);
  std::printf(
      "# case: column-collapse %s bodies=%d spheres=%d threads=%ld simd=%s (%d lanes) dt=%.4g s "
      "skin=%.4g m\n",
      o.clumps ? "clumps" : "spheres", sim.num_bodies(), sim.num_spheres(), threads,
      dem::SimdName(sim.simd_level()), dem::SimdLanes(sim.simd_level()), sim.time_step(),
      sim.options().skin);
  if (col->settle_seconds > 0) std::printf("# settled in %.1f s\n", col->settle_seconds);
  const long builds0 = sim.neighbor_builds();
  const dem::StepTimes times0 = sim.step_times();
  double contact_sum = 0;
  long samples = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    sim.Step();
    if ((k + 1) % 1000 == 0) {
      contact_sum += 2.0 * sim.num_contacts() / sim.num_spheres();
      ++samples;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rate = static_cast<double>(sim.num_spheres()) * steps / wall;
  std::printf("# timed steps=%ld wall_s=%.3f neighbour_builds=%ld mean_contacts_per_sphere=%.3f\n",
              steps, wall, sim.neighbor_builds() - builds0,
              samples ? contact_sum / samples : 2.0 * sim.num_contacts() / sim.num_spheres());
  const dem::StepTimes t1 = sim.step_times();
  const double parts[] = {t1.integrate - times0.integrate, t1.rebuild - times0.rebuild,
                          t1.pair_forces - times0.pair_forces,
                          t1.wall_forces - times0.wall_forces, t1.other - times0.other};
  std::printf("# time per part (s): integrate %.3f, rebuild %.3f, pair forces %.3f, "
              "wall forces %.3f, other %.3f\n",
              parts[0], parts[1], parts[2], parts[3], parts[4]);
  if (o.clumps)
    std::printf("# clump-steps/s: %.6g\n", static_cast<double>(sim.num_bodies()) * steps / wall);
  std::printf("sphere-steps/s: %.6g\n", rate);
  return 0;
}
