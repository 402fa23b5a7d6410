// dem-bench: times the granular column collapse of shared/bench/liggghts/CASE.md.
//   dem-bench column-collapse --spheres N --steps S --threads T [--clumps] [--settle-steps K]
//                             [--cache DIR]
// Settles (or loads a cached settled) column, removes the gate, times S steps of the collapse
// and prints as its last line `sphere-steps/s: X`.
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

namespace {

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "dem-bench: %s\n", why);
  std::fprintf(stderr,
               "usage: dem-bench column-collapse --spheres N --steps S --threads T [--clumps]\n"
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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)
    return Usage(argc < 2 ? "missing the case name" : nullptr);
  if (std::strcmp(argv[1], "column-collapse") != 0)
    return Usage(("unknown case '" + std::string(argv[1]) + "' (known: column-collapse)").c_str());
  dem::bench::ColumnOptions o;
  long steps = 20000, spheres = 20000, threads = 1, settle = 30000;
  const char* home = std::getenv("HOME");
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  std::string cache = xdg ? std::string(xdg) + "/demsvc"
                          : std::string(home ? home : "/tmp") + "/.cache/demsvc";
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
    std::string partial;
    for (size_t p = 0; p <= cache.size(); ++p)
      if (p == cache.size() || cache[p] == '/') {
        partial = cache.substr(0, p);
        if (!partial.empty()) mkdir(partial.c_str(), 0755);
      }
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
