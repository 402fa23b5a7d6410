#include "worker/scenario/flume.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "worker/engine/engine.h"
#include "worker/scene/json_reader.h"

namespace dem::scenario {
namespace {

using scene::FormatNumber;

// Tetrahedron of four spheres of radius r with edge a, centred on the origin.
ClumpTemplate Tetrahedron(const std::string& name, double r, double a) {
  ClumpTemplate t;
  t.name = name;
  const double c = a / (2.0 * std::sqrt(2.0));
  for (const auto& v : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                        Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)})
    t.spheres.push_back({c * v, r});
  return t;
}

// Union volume of the unit-radius tetrahedron with edge k (in sphere radii), m^3 per m^3.
// Memoised: the mass-property integration takes a good fraction of a second.
Result<double> UnitVolume(double k) {
  static std::mutex mu;
  static std::map<double, double> cache;
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = cache.find(k);
    if (it != cache.end()) return it->second;
  }
  Result<PreparedClump> pc = PrepareClump(Tetrahedron("probe", 1.0, k), 1.0, 1e-5);
  if (!pc.ok()) return pc.status();
  std::lock_guard<std::mutex> lock(mu);
  cache[k] = pc->props.volume;
  return pc->props.volume;
}

// Where a chute coordinate (s down the chute from its top end, x lateral, n above the floor)
// lies in the world frame.
struct ChuteFrame {
  Vec3 top, down, normal;
  Vec3 At(double s, double x, double n) const {
    return {x, top.y + s * down.y + n * normal.y, top.z + s * down.z + n * normal.z};
  }
};

scene::WallSpec Rect(const std::string& name, Vec3 center, Vec3 half_u, Vec3 half_v) {
  scene::WallSpec w;
  w.name = name;
  w.type = scene::WallType::kRectangle;
  w.material = "wall";
  w.center = center;
  w.half_u = half_u;
  w.half_v = half_v;
  w.where = "flume: " + name;
  return w;
}

}  // namespace

Result<ParticleShapes> MakeParticleShapes(const FlumeParams& p) {
  ParticleShapes s;
  const double rf = 0.5 * p.fine_diameter_m, rc = 0.5 * p.coarse_diameter_m;
  Result<double> uf = UnitVolume(1.0);
  if (!uf.ok()) return uf.status();
  // Coarse union volume in units of rc^3 that gives the ratio.
  const double target = p.volume_ratio * (*uf) * std::pow(rf / rc, 3);
  double lo = 0.0, hi = 2.0;
  Result<double> ulo = UnitVolume(lo), uhi = UnitVolume(hi);
  if (!ulo.ok()) return ulo.status();
  if (!uhi.ok()) return uhi.status();
  if (target < *ulo * (1 - 1e-9) || target > *uhi * (1 + 1e-9)) {
    const double scale = std::pow(rc / rf, 3) / *uf;
    return Status::InvalidArgument(
        "volume_ratio " + FormatNumber(p.volume_ratio) + " cannot be reached with these "
        "diameters: a 4-sphere tetrahedral coarse clump gives between " +
        FormatNumber(*ulo * scale) + " (one sphere) and " + FormatNumber(*uhi * scale) +
        " (spheres just touching)");
  }
  // Regula falsi (Illinois) on U(k) - target: U is smooth and increasing in k.
  double flo = *ulo - target, fhi = *uhi - target, k = lo;
  int side = 0;
  for (int it = 0; it < 30; ++it) {
    k = (lo * fhi - hi * flo) / (fhi - flo);
    Result<double> u = UnitVolume(k);
    if (!u.ok()) return u.status();
    const double fk = *u - target;
    if (std::abs(fk) < 1e-5 * target) break;
    if (fk < 0) {
      lo = k;
      flo = fk;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = k;
      fhi = fk;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  s.coarse_edge_ratio = k;
  s.fine = Tetrahedron("fine", rf, rf);
  s.coarse = Tetrahedron("coarse", rc, s.coarse_edge_ratio * rc);
  // Union volumes scale with the radius cubed.
  Result<double> uc = UnitVolume(s.coarse_edge_ratio);
  if (!uc.ok()) return uc.status();
  s.fine_volume = *uf * rf * rf * rf;
  s.coarse_volume = *uc * rc * rc * rc;
  return s;
}

Result<FlumeScene> BuildFlumeScene(const CaseSpec& c, const FlumeParams& p) {
  DEM_RETURN_IF_ERROR(c.Validate());
  DEM_RETURN_IF_ERROR(p.Validate());
  // demd's check at submission, before anything is allocated: counts, memory and steps.
  DEM_RETURN_IF_ERROR(CheckSize(c.stone_pct, p));
  FlumeScene fs;
  Result<ParticleShapes> shapes = MakeParticleShapes(p);
  if (!shapes.ok()) return shapes.status();
  fs.shapes = *shapes;
  scene::Scene& sc = fs.scene;
  char name[96];
  std::snprintf(name, sizeof name, "flume slope %g deg, stone %g %%, replicate %d", c.slope_deg,
                c.stone_pct, c.replicate);
  sc.source = name;

  sc.options.rayleigh_fraction = p.rayleigh_fraction;
  Material particle;
  particle.name = "particle";
  particle.density = p.density_kg_m3;
  particle.shear_modulus = p.shear_modulus_pa;
  particle.poisson_ratio = p.poisson_ratio;
  Material wall = particle;
  wall.name = "wall";
  sc.materials = {particle, wall};
  InteractionProps pp;
  pp.restitution = p.restitution;
  pp.sliding_friction = p.friction_particle;
  pp.rolling_friction = p.rolling_friction;
  pp.rolling_model = RollingModel::kCdt;
  InteractionProps pw = pp;
  pw.sliding_friction = p.friction_wall;
  sc.default_interaction = pp;
  sc.interactions = {{"particle", "particle", pp}, {"particle", "wall", pw}, {"wall", "wall", pw}};
  sc.templates = {{fs.shapes.fine, "particle", {}}, {fs.shapes.coarse, "particle", {}}};

  // Walls.
  const double th = c.slope_deg * M_PI / 180.0;
  const double L = p.chute_length_m, W = p.chute_width_m, H = p.chute_wall_height_m;
  const double l = p.box_length_m, h = p.box_height_m;
  const double s_back = -(p.fill_length_factor - 1.0) * l;
  ChuteFrame f;
  f.down = {0, std::cos(th), -std::sin(th)};
  f.normal = {0, std::sin(th), std::cos(th)};
  f.top = {0, -L * std::cos(th), L * std::sin(th)};
  const Vec3 ex{1, 0, 0};
  const auto along = [&](double s0, double s1) { return (0.5 * (s1 - s0)) * f.down; };
  sc.walls.push_back(Rect("chute_floor", f.At(0.5 * L, 0, 0), along(0, L), (0.5 * W) * ex));
  for (int side : {-1, 1}) {
    const char* tag = side > 0 ? "+x" : "-x";
    sc.walls.push_back(Rect(std::string("chute_side_") + tag, f.At(0.5 * L, side * 0.5 * W, 0.5 * H),
                            along(0, L), (0.5 * H) * f.normal));
  }
  if (s_back < 0) {  // the fill channel above the chute's top end
    sc.walls.push_back(Rect("fill_floor", f.At(0.5 * s_back, 0, 0), along(s_back, 0),
                            (0.5 * W) * ex));
    for (int side : {-1, 1}) {
      const char* tag = side > 0 ? "+x" : "-x";
      sc.walls.push_back(Rect(std::string("fill_side_") + tag,
                              f.At(0.5 * s_back, side * 0.5 * W, 0.5 * h), along(s_back, 0),
                              (0.5 * h) * f.normal));
    }
  }
  sc.walls.push_back(Rect("box_back", f.At(s_back, 0, 0.5 * h), (0.5 * W) * ex, (0.5 * h) * f.normal));
  sc.walls.push_back(Rect("box_lid", f.At(0.5 * (s_back + l), 0, h), along(s_back, l), (0.5 * W) * ex));
  scene::WallSpec gate = Rect("gate", f.At(l, 0, 0.5 * h), (0.5 * W) * ex, (0.5 * h) * f.normal);
  gate.motion.remove_at = 0.0;  // opens when the run starts
  sc.walls.push_back(gate);
  sc.walls.push_back(Rect("base_plate", {0, 0.5 * p.plate_length_m, 0},
                          {0, 0.5 * p.plate_length_m, 0}, {0.5 * p.plate_width_m, 0, 0}));
  if (p.barrier_distance_m > 0) {
    const double bh = p.barrier_height_m;
    scene::WallSpec barrier = Rect("barrier", {0, p.barrier_distance_m, 0.5 * bh},
                                   {0.5 * p.plate_width_m, 0, 0}, {0, 0, 0.5 * bh});
    barrier.has_load_point = true;
    barrier.load_point = {0, p.barrier_distance_m, 0};  // its foot: the overturning moment
    sc.walls.push_back(barrier);
  }
  scene::WallSpec floor;
  floor.name = "catch_floor";
  floor.type = scene::WallType::kPlane;
  floor.material = "wall";
  floor.point = {0, 0, kCatchFloorZ};
  floor.normal = {0, 0, 1};
  floor.where = "flume: catch_floor";
  sc.walls.push_back(floor);
  // What leaves the plate (over its edges, or off the chute's sides) is removed once its centre
  // is a coarse diameter below the plate's top, beyond reach of the plate (a clump's spheres lie
  // within 0.85 coarse diameters of its centre): it stops costing steps, and rest is judged over
  // what remains. result.json counts it per group (mass_lost_*).
  Sink off_plate;
  off_plate.name = "off_plate";
  off_plate.kind = Sink::Kind::kHalfSpace;
  off_plate.point = {0, 0, -p.coarse_diameter_m};
  off_plate.normal = {0, 0, 1};
  sc.sinks.push_back(off_plate);

  // The fill: coarse share sigma of the mass, in the lengthened box.
  const double sigma = c.stone_pct / 100.0;
  scene::InsertionBlock fill;
  fill.name = "fill";
  if (sigma > 0) fill.components.push_back({"coarse", sigma, kCoarseGroup});
  if (sigma < 1) fill.components.push_back({"fine", 1.0 - sigma, kFineGroup});
  fill.mass = p.total_mass_kg;
  // The region is a box in the chute frame: local x lateral, y down the chute from its top
  // end, z normal to the floor (a rotation by -theta about x), placed at the top end.
  fill.frame = Eigen::Quaterniond(Eigen::AngleAxisd(-th, Eigen::Vector3d::UnitX()));
  fill.origin = Eigen::Vector3d(f.top.x, f.top.y, f.top.z);
  fill.lo = Eigen::Vector3d(-0.5 * W, s_back, 0);
  fill.hi = Eigen::Vector3d(0.5 * W, l, h);
  fill.seed = c.PackingSeed();
  fill.min_gap = 0.05 * p.fine_diameter_m;
  fill.max_attempts = 20000;
  fill.lattice = p.fill_lattice == 1;
  fill.velocity = p.fill_speed_m_s * Eigen::Vector3d(f.down.x, f.down.y, f.down.z);
  sc.insertion.push_back(fill);
  const double mf = fs.shapes.fine_volume * p.density_kg_m3;
  const double mc = fs.shapes.coarse_volume * p.density_kg_m3;
  // CheckSize bounded the counts (a density of 1e-300 overflowed lround to a negative count).
  const double coarse_n = sigma > 0 ? sigma * p.total_mass_kg / mc : 0;
  const double fine_n = sigma < 1 ? (1 - sigma) * p.total_mass_kg / mf : 0;
  fs.coarse_bodies = std::lround(coarse_n);
  fs.fine_bodies = std::lround(fine_n);
  fs.coarse_mass = fs.coarse_bodies * mc;
  fs.fine_mass = fs.fine_bodies * mf;
  const long bodies = fs.coarse_bodies + fs.fine_bodies;
  if (bodies == 0)
    return Status::InvalidArgument("total_mass_kg " + FormatNumber(p.total_mass_kg) +
                                   " is less than half of one particle");

  // At rest: RMS body speed below rest_speed, i.e. KE per body below 1/2 (M/N) v^2.
  const double ke_rest =
      0.5 * (fs.coarse_mass + fs.fine_mass) / bodies * p.rest_speed_m_s * p.rest_speed_m_s;
  sc.settle.enabled = true;
  sc.settle.kinetic_energy_per_body = ke_rest;
  sc.settle.sustain = p.rest_sustain_s;
  sc.settle.min_time = std::min(0.2, p.settle_max_time_s);
  sc.settle.max_time = p.settle_max_time_s;
  sc.settle.damping = p.settle_damping;
  sc.settle.damping_below = p.settle_damping_onset * ke_rest;
  sc.run.at_rest = true;
  sc.run.kinetic_energy_per_body = ke_rest;
  sc.run.sustain = p.rest_sustain_s;
  sc.run.min_time = p.min_run_time_s;
  sc.run.max_time = p.max_run_time_s;
  sc.outputs.timeseries_interval = p.sample_interval_s;
  sc.outputs.snapshot_interval = p.snapshot_interval_s;
  sc.outputs.plane_half_size = 1.0;
  return fs;
}

FillPacking MeasureFill(const Snapshot& snap, const CaseSpec& c, const FlumeParams& p) {
  const double th = c.slope_deg * M_PI / 180.0;
  const Eigen::Vector3d top(0, -p.chute_length_m * std::cos(th), p.chute_length_m * std::sin(th));
  const Eigen::Vector3d down(0, std::cos(th), -std::sin(th)), normal(0, std::sin(th), std::cos(th));
  const double cell = 2 * p.coarse_diameter_m, W = p.chute_width_m, l = p.box_length_m;
  FillPacking f;
  f.upslope_end_m = std::numeric_limits<double>::infinity();
  for (const SphereState& sp : snap.spheres)
    f.upslope_end_m = std::min(f.upslope_end_m, (sp.position - top).dot(down) - sp.radius);
  if (!std::isfinite(f.upslope_end_m)) return f;
  // Cells along s from the gate up past the fill's upslope end, across the whole width.
  const int nx = std::max(1, static_cast<int>(std::round(W / cell)));
  const int ns = std::max(1, static_cast<int>(std::ceil((l - std::min(0.0, f.upslope_end_m)) / cell)));
  const int ns_box = std::max(1, static_cast<int>(std::round(l / cell)));
  const double ds_box = l / ns_box;  // the box's cells, from the gate up
  std::vector<double> height(static_cast<size_t>(ns) * nx, 0.0);
  auto row_of = [&](double s) { return static_cast<int>(std::floor((l - s) / ds_box)); };
  for (const SphereState& sp : snap.spheres) {
    const Eigen::Vector3d d = sp.position - top;
    const double s = d.dot(down), n = d.dot(normal), x = sp.position.x();
    if (s >= l || std::abs(x) > 0.5 * W) continue;
    const int is = std::min(ns - 1, row_of(s));
    const int ix = std::clamp(static_cast<int>((x + 0.5 * W) / W * nx), 0, nx - 1);
    double& h = height[static_cast<size_t>(is) * nx + ix];
    h = std::max(h, n + sp.radius);
  }
  double in_fill = 0;
  for (const BodyState& b : snap.bodies) {
    const double s = (b.position - top).dot(down);
    if (s < l) in_fill += b.mass;
    if (s >= 0 && s < l) f.mass_kg += b.mass;
  }
  double box_sum = 0, all_sum = 0;
  for (int is = 0; is < ns; ++is)
    for (int ix = 0; ix < nx; ++ix) {
      const double h = height[static_cast<size_t>(is) * nx + ix];
      all_sum += h;
      if (is < ns_box) box_sum += h;
    }
  f.height_m = box_sum / (static_cast<double>(ns_box) * nx);
  const double volume = all_sum * ds_box * (W / nx);
  f.bulk_density_kg_m3 = volume > 0 ? in_fill / volume : 0;
  return f;
}

Result<CostEstimate> EstimateCost(const CaseSpec& c, const FlumeParams& p) {
  Result<FlumeScene> fs = BuildFlumeScene(c, p);
  if (!fs.ok()) return fs.status();
  // The step and the step count as demd estimates them; the spheres as built.
  const CaseSize size = EstimateSize(c.stone_pct, p);
  CostEstimate e;
  e.spheres = 4 * (fs->fine_bodies + fs->coarse_bodies);
  e.time_step = size.time_step_s;
  e.steps = std::lround(size.steps);
  e.sphere_steps = static_cast<double>(e.spheres) * e.steps;
  e.seconds_per_thread = e.sphere_steps / kSphereStepsPerThread;
  return e;
}

}  // namespace dem::scenario
