#include "tests/bench/column_case.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <vector>

namespace dem::bench {
namespace {

constexpr double kRadius = 0.002;      // m (d = 4 mm)
constexpr double kColumnWidth = 0.12;  // m, column footprint 0.12 x 0.12 per 20k tile
constexpr double kBoxLength = 0.40;    // m, far end wall
constexpr double kGateX = 0.12;        // m
constexpr double kDt = 1.98e-5;        // s, 0.2 of the Rayleigh time (CASE.md)
constexpr int kBaseSpheres = 20000;

struct Placed {
  Eigen::Vector3d x, v, w;
  Eigen::Quaterniond q;
};

ClumpTemplate Tetra() {
  // Regular tetrahedron with edge 2 mm: vertices s(+-1,+-1,+-1), even parity, s = a/(2 sqrt 2).
  const double s = 0.002 / (2.0 * std::sqrt(2.0));
  ClumpTemplate t;
  t.name = "tetra4";
  t.spheres = {{{s, s, s}, kRadius}, {{s, -s, -s}, kRadius}, {{-s, s, -s}, kRadius},
               {{-s, -s, s}, kRadius}};
  return t;
}

std::unique_ptr<Simulation> MakeSim(int threads, bool clumps, double ly, int* tmpl,
                                    double skin = 0.001, SimdLevel simd = SimdLevel::kAuto,
                                    long sort_every = -1) {
  SimulationOptions so;
  so.simd = simd;
  if (sort_every >= 0) so.sort_every = sort_every;
  so.time_step = kDt;
  so.skin = skin;
  so.threads = threads;
  auto sim = std::make_unique<Simulation>(so);
  Material m;
  m.name = "glass-soft";
  m.density = 2100;
  m.poisson_ratio = 0.26;
  m.shear_modulus = 1e7;
  const int mat = sim->AddMaterial(m);
  InteractionProps p;
  p.restitution = 0.4;
  p.sliding_friction = 0.42;
  p.rolling_friction = 0.05;
  p.rolling_model = RollingModel::kCdtLiggghts;  // term by term as LIGGGHTS `rolling_friction cdt`
  sim->SetDefaultInteraction(p);
  ClumpTemplate sphere;
  sphere.name = "sphere";
  sphere.spheres = {{Eigen::Vector3d::Zero(), kRadius}};
  *tmpl = *sim->AddTemplate(clumps ? Tetra() : sphere, mat);
  sim->AddPlane("x0", {0, 0, 0}, {1, 0, 0}, mat);
  sim->AddPlane("x1", {kBoxLength, 0, 0}, {-1, 0, 0}, mat);
  sim->AddPlane("y0", {0, 0, 0}, {0, 1, 0}, mat);
  sim->AddPlane("y1", {0, ly, 0}, {0, -1, 0}, mat);
  sim->AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  sim->AddPlane("gate", {kGateX, 0, 0}, {-1, 0, 0}, mat);
  return sim;
}

// Lattice positions with jitter inside the insertion region (0.0021 .. 0.1179 m in x and y,
// 0.0021 .. 0.2379 m in z), filled from the bottom so that memory order follows space.
std::vector<Placed> InitialPacking(int count, double bounding) {
  const double lo = 0.0021 + bounding - kRadius, hi = 0.1179 - (bounding - kRadius);
  const double zlo = lo, zhi = 0.2379 - (bounding - kRadius);
  const double vol = (hi - lo) * (hi - lo) * (zhi - zlo);
  double a = std::cbrt(vol / count);
  int nx, nz;
  for (;;) {
    nx = static_cast<int>(std::floor((hi - lo - 2 * kRadius) / a)) + 1;
    nz = static_cast<int>(std::floor((zhi - zlo - 2 * kRadius) / a)) + 1;
    if (static_cast<long>(nx) * nx * nz >= count) break;
    a *= 0.99;
  }
  const double jitter = std::max(0.0, 0.5 * (a - 2 * bounding));
  std::mt19937_64 rng(15485863);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> gauss;
  std::vector<Placed> out;
  for (int k = 0; k < nz && static_cast<int>(out.size()) < count; ++k)
    for (int j = 0; j < nx && static_cast<int>(out.size()) < count; ++j)
      for (int i = 0; i < nx && static_cast<int>(out.size()) < count; ++i) {
        Placed p;
        p.x = {lo + kRadius + i * a + jitter * u(rng), lo + kRadius + j * a + jitter * u(rng),
               zlo + kRadius + k * a + jitter * u(rng)};
        p.v.setZero();
        p.w.setZero();
        p.q = Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized();
        out.push_back(p);
      }
  return out;
}

std::string CachePath(const ColumnOptions& o, int count) {
  if (o.cache_dir.empty()) return "";
  return o.cache_dir + "/column_" + (o.clumps ? "clumps_" : "spheres_") +
         std::to_string(count) + "_" + std::to_string(o.settle_steps) + ".bin";
}

bool LoadCache(const std::string& path, size_t count, std::vector<Placed>* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  if (n != count) return false;
  out->resize(n);
  for (Placed& p : *out) {
    double buf[13];
    in.read(reinterpret_cast<char*>(buf), sizeof buf);
    p.x = {buf[0], buf[1], buf[2]};
    p.v = {buf[3], buf[4], buf[5]};
    p.w = {buf[6], buf[7], buf[8]};
    p.q = Eigen::Quaterniond(buf[9], buf[10], buf[11], buf[12]);
  }
  return static_cast<bool>(in);
}

void SaveCache(const std::string& path, const std::vector<Placed>& v) {
  std::ofstream out(path + ".tmp", std::ios::binary);
  const uint64_t n = v.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  for (const Placed& p : v) {
    const double buf[13] = {p.x.x(), p.x.y(), p.x.z(), p.v.x(),   p.v.y(), p.v.z(), p.w.x(),
                            p.w.y(), p.w.z(), p.q.w(), p.q.x(),   p.q.y(), p.q.z()};
    out.write(reinterpret_cast<const char*>(buf), sizeof buf);
  }
  out.close();
  if (out) std::rename((path + ".tmp").c_str(), path.c_str());
}

}  // namespace

Result<Column> BuildSettledColumn(const ColumnOptions& o) {
  if (o.spheres < kBaseSpheres || o.spheres % kBaseSpheres != 0)
    return Status::InvalidArgument("--spheres must be a multiple of 20000 (the settled column is "
                                   "tiled along y, as in CASE.md), got " +
                                   std::to_string(o.spheres));
  const int tiles = o.spheres / kBaseSpheres;
  // Clumps: the same mass as the spheres, so count = spheres x V_sphere / V_union.
  int tmpl = 0;
  auto probe = MakeSim(1, o.clumps, kColumnWidth, &tmpl);
  const PreparedClump& pc = probe->prepared_template(tmpl);
  const double v_sphere = 4.0 / 3.0 * M_PI * kRadius * kRadius * kRadius;
  const int base_count =
      o.clumps ? static_cast<int>(std::lround(kBaseSpheres * v_sphere / pc.props.volume))
               : kBaseSpheres;
  std::vector<Placed> settled;
  Column col;
  const std::string cache = CachePath(o, base_count);
  if (cache.empty() || !LoadCache(cache, base_count, &settled)) {
    auto sim = MakeSim(0, o.clumps, kColumnWidth, &tmpl);
    for (const Placed& p : InitialPacking(base_count, pc.bounding_radius)) {
      BodyInit b;
      b.template_id = tmpl;
      b.position = p.x;
      b.orientation = p.q;
      auto id = sim->AddBody(b);
      if (!id.ok()) return id.status();
    }
    DEM_RETURN_IF_ERROR(sim->Initialize());
    if (o.verbose)
      std::fprintf(stderr, "# settling %d %s for %ld steps ...\n", base_count,
                   o.clumps ? "clumps" : "spheres", o.settle_steps);
    const auto t0 = std::chrono::steady_clock::now();
    sim->Run(o.settle_steps);
    col.settle_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Snapshot snap = sim->TakeSnapshot();
    settled.clear();
    for (const BodyState& b : snap.bodies)
      settled.push_back({b.position, b.velocity, b.angular_velocity, b.orientation});
    if (!cache.empty()) SaveCache(cache, settled);
  }
  col.sim = MakeSim(o.threads, o.clumps, kColumnWidth * tiles, &tmpl, o.skin, o.simd,
                    o.sort_every);
  for (int t = 0; t < tiles; ++t) {
    for (const Placed& p : settled) {
      BodyInit b;
      b.template_id = tmpl;
      b.position = p.x + Eigen::Vector3d(0, kColumnWidth * t, 0);
      b.orientation = p.q;
      b.velocity = p.v;
      b.angular_velocity = p.w;
      auto id = col.sim->AddBody(b);
      if (!id.ok()) return id.status();
    }
  }
  DEM_RETURN_IF_ERROR(col.sim->Initialize());
  col.gate_wall = col.sim->FindWall("gate");
  return col;
}

void RemoveGate(Column& c) {
  WallMotion m;
  m.remove_at = c.sim->time();
  (void)c.sim->SetWallMotion(c.gate_wall, m);
}

}  // namespace dem::bench
