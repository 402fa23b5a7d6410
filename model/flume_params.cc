#include "model/flume_params.h"

#include <cmath>
#include <sstream>

namespace dem::scenario {
namespace {

// The fields in declaration order, by name: the one table that ParamList, ApplyOverride and
// DescribeChanges share.
struct Field {
  const char* name;
  double FlumeParams::*member;
};
constexpr Field kFields[] = {
    {"fine_diameter_m", &FlumeParams::fine_diameter_m},
    {"coarse_diameter_m", &FlumeParams::coarse_diameter_m},
    {"density_kg_m3", &FlumeParams::density_kg_m3},
    {"shear_modulus_pa", &FlumeParams::shear_modulus_pa},
    {"poisson_ratio", &FlumeParams::poisson_ratio},
    {"restitution", &FlumeParams::restitution},
    {"friction_particle", &FlumeParams::friction_particle},
    {"friction_wall", &FlumeParams::friction_wall},
    {"rolling_friction", &FlumeParams::rolling_friction},
    {"total_mass_kg", &FlumeParams::total_mass_kg},
    {"chute_length_m", &FlumeParams::chute_length_m},
    {"chute_width_m", &FlumeParams::chute_width_m},
    {"chute_wall_height_m", &FlumeParams::chute_wall_height_m},
    {"plate_length_m", &FlumeParams::plate_length_m},
    {"plate_width_m", &FlumeParams::plate_width_m},
    {"box_length_m", &FlumeParams::box_length_m},
    {"box_height_m", &FlumeParams::box_height_m},
    {"volume_ratio", &FlumeParams::volume_ratio},
    {"rayleigh_fraction", &FlumeParams::rayleigh_fraction},
    {"fill_length_factor", &FlumeParams::fill_length_factor},
    {"settle_max_time_s", &FlumeParams::settle_max_time_s},
    {"rest_speed_m_s", &FlumeParams::rest_speed_m_s},
    {"rest_sustain_s", &FlumeParams::rest_sustain_s},
    {"min_run_time_s", &FlumeParams::min_run_time_s},
    {"max_run_time_s", &FlumeParams::max_run_time_s},
    {"sample_interval_s", &FlumeParams::sample_interval_s},
    {"snapshot_interval_s", &FlumeParams::snapshot_interval_s},
    {"fill_lattice", &FlumeParams::fill_lattice},
    {"fill_speed_m_s", &FlumeParams::fill_speed_m_s},
    {"barrier_distance_m", &FlumeParams::barrier_distance_m},
    {"barrier_height_m", &FlumeParams::barrier_height_m},
    {"settle_damping", &FlumeParams::settle_damping},
    {"settle_damping_onset", &FlumeParams::settle_damping_onset},
};

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Status Range(const char* name, double v, double lo, double hi, bool lo_open, bool hi_open) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (ok) return Status::Ok();
  return Status::InvalidArgument(std::string(name) + " must be in " + (lo_open ? "(" : "[") +
                                 Num(lo) + ", " + Num(hi) + (hi_open ? ")" : "]") + ", got " +
                                 Num(v));
}

std::vector<Preset> MakePresets() {
  std::vector<Preset> v;
  FlumeParams paper;
  v.push_back({"paper", "Table 1 exactly (G = 1 GPa; the engine's stable step, not the paper's)",
               paper});
  FlumeParams standard = paper;
  standard.shear_modulus_pa = 1.0e7;
  v.push_back({"standard",
               "Table 1 with G = 10 MPa (time step 10x larger; overlaps about 20x larger, still "
               "under 1 % of a radius in a 30 kg pile)",
               standard});
  // Diameters x2: the middle step of the grain-size convergence study (standard, medium,
  // quick), everything else as standard's, so that only the grain size differs.
  FlumeParams medium = standard;
  medium.fine_diameter_m *= 2;
  medium.coarse_diameter_m *= 2;
  v.push_back({"medium",
               "standard with both base-sphere diameters x2 (8 and 28 mm): 8x fewer particles "
               "and a 2x larger step, about 16x cheaper; the grain-size convergence study's "
               "middle step",
               medium});
  // Diameters x3.3: slope 45 / stone 30 runs in about 2.5 min on the project's 2-core machine
  // (x3 took 3.2 min; the issue asks for at most 3).
  FlumeParams quick = standard;
  quick.fine_diameter_m *= 3.3;
  quick.coarse_diameter_m *= 3.3;
  quick.max_run_time_s = 6.0;
  quick.snapshot_interval_s = 0.2;
  // At rest when the RMS speed is below 0.02 m/s: a 13 mm grain's diameter in 0.7 s (the
  // default 0.01 m/s kept runs going for a second or more over a deposit that had stopped
  // but for single grains rolling on the plate).
  quick.rest_speed_m_s = 0.02;
  v.push_back({"quick",
               "standard with both base-sphere diameters x3.3 (13.2 and 46.2 mm): 36x fewer "
               "particles and a 3.3x larger step, about 120x cheaper; at rest below 0.02 m/s RMS; "
               "snapshots every 0.2 s; the run capped at 6 s",
               quick});
  // Not less mass: 3 kg spreads as a single layer of grains, whose runout is set by grains
  // bouncing off the plate and falls with slope, unlike a flow of 30 kg.
  FlumeParams tiny = standard;
  tiny.fine_diameter_m *= 6;
  tiny.coarse_diameter_m *= 6;
  tiny.max_run_time_s = 4.0;
  tiny.rest_speed_m_s = 0.03;
  tiny.snapshot_interval_s = 0;
  v.push_back({"tiny",
               "standard with both base-sphere diameters x6 (24 and 84 mm: 500-740 clumps), "
               "at rest below 0.03 m/s RMS, the run capped at 4 s, first and last snapshots "
               "only: for tests",
               tiny});
  return v;
}

}  // namespace

Status FlumeParams::Validate() const {
  struct Check {
    const char* name;
    double v, lo, hi;
    bool lo_open, hi_open;
  };
  const Check checks[] = {
      {"fine_diameter_m", fine_diameter_m, 0, 1, true, false},
      {"coarse_diameter_m", coarse_diameter_m, 0, 1, true, false},
      {"density_kg_m3", density_kg_m3, 0, 1e5, true, false},
      {"shear_modulus_pa", shear_modulus_pa, 0, 1e12, true, false},
      {"poisson_ratio", poisson_ratio, 0, 0.5, false, true},
      {"restitution", restitution, 0, 1, true, false},
      {"friction_particle", friction_particle, 0, 10, false, false},
      {"friction_wall", friction_wall, 0, 10, false, false},
      {"rolling_friction", rolling_friction, 0, 1, false, false},
      {"total_mass_kg", total_mass_kg, 0, 1e4, true, false},
      {"chute_length_m", chute_length_m, 0, 100, true, false},
      {"chute_width_m", chute_width_m, 0, 100, true, false},
      {"chute_wall_height_m", chute_wall_height_m, 0, 100, true, false},
      {"plate_length_m", plate_length_m, 0, 1000, true, false},
      {"plate_width_m", plate_width_m, 0, 1000, true, false},
      {"box_length_m", box_length_m, 0, 100, true, false},
      {"box_height_m", box_height_m, 0, 100, true, false},
      {"volume_ratio", volume_ratio, 1, 1e6, false, false},
      {"rayleigh_fraction", rayleigh_fraction, 0, 1, true, false},
      {"fill_length_factor", fill_length_factor, 1, 100, false, false},
      {"fill_lattice", fill_lattice, 0, 1, false, false},
      {"fill_speed_m_s", fill_speed_m_s, 0, 10, false, false},
      {"settle_max_time_s", settle_max_time_s, 0, 1e4, true, false},
      {"settle_damping", settle_damping, 0, 1, false, true},
      {"settle_damping_onset", settle_damping_onset, 1, 1e12, false, false},
      {"rest_speed_m_s", rest_speed_m_s, 0, 100, true, false},
      {"rest_sustain_s", rest_sustain_s, 0, 1e4, false, false},
      {"min_run_time_s", min_run_time_s, 0, 1e5, false, false},
      {"max_run_time_s", max_run_time_s, 0, 1e5, true, false},
      {"sample_interval_s", sample_interval_s, 0, 1e4, true, false},
      {"snapshot_interval_s", snapshot_interval_s, 0, 1e4, false, false},
      {"barrier_distance_m", barrier_distance_m, 0, 1000, false, false},
      {"barrier_height_m", barrier_height_m, 0, 100, true, false},
  };
  for (const Check& c : checks) DEM_RETURN_IF_ERROR(Range(c.name, c.v, c.lo, c.hi, c.lo_open, c.hi_open));
  if (fill_lattice != 0 && fill_lattice != 1)
    return Status::InvalidArgument("fill_lattice must be 0 (at random) or 1 (on a lattice), got " +
                                   Num(fill_lattice));
  if (barrier_distance_m >= plate_length_m)
    return Status::InvalidArgument("barrier_distance_m (" + Num(barrier_distance_m) +
                                   ") must be below plate_length_m (" + Num(plate_length_m) +
                                   "): the barrier stands on the plate");
  if (coarse_diameter_m < fine_diameter_m)
    return Status::InvalidArgument("coarse_diameter_m (" + Num(coarse_diameter_m) +
                                   ") must not be below fine_diameter_m (" +
                                   Num(fine_diameter_m) + ")");
  if (min_run_time_s > max_run_time_s)
    return Status::InvalidArgument("min_run_time_s (" + Num(min_run_time_s) +
                                   ") must not exceed max_run_time_s (" + Num(max_run_time_s) + ")");
  if (box_length_m >= chute_length_m)
    return Status::InvalidArgument("box_length_m (" + Num(box_length_m) +
                                   ") must be shorter than chute_length_m (" +
                                   Num(chute_length_m) + ")");
  if (box_height_m > chute_wall_height_m)
    return Status::InvalidArgument("box_height_m (" + Num(box_height_m) +
                                   ") must not exceed chute_wall_height_m (" +
                                   Num(chute_wall_height_m) + ")");
  return Status::Ok();
}

CaseSize EstimateSize(double stone_pct, const FlumeParams& p) {
  CaseSize s;
  const double sigma = stone_pct / 100.0;
  const double rf = 0.5 * p.fine_diameter_m;
  const double mf = kFineClumpUnitVolume * rf * rf * rf * p.density_kg_m3;
  const double mc = p.volume_ratio * mf;
  // Doubles throughout: a density of 1e-300 asks for more bodies than a long holds.
  const double coarse_n = sigma > 0 ? sigma * p.total_mass_kg / mc : 0;
  const double fine_n = sigma < 1 ? (1 - sigma) * p.total_mass_kg / mf : 0;
  s.bodies_unrounded = coarse_n + fine_n;
  s.coarse_bodies = std::round(coarse_n);
  s.fine_bodies = std::round(fine_n);
  s.spheres = 4 * (s.fine_bodies + s.coarse_bodies);
  // The Rayleigh time of the fine sphere, pi r sqrt(rho / G) / (0.1631 nu + 0.8766).
  const double pi = 3.14159265358979323846;
  s.time_step_s = p.rayleigh_fraction * pi * rf *
                  std::sqrt(p.density_kg_m3 / p.shear_modulus_pa) /
                  (0.1631 * p.poisson_ratio + 0.8766);
  s.steps = std::round((p.settle_max_time_s + p.max_run_time_s) / s.time_step_s);
  s.sphere_steps = s.spheres * s.steps;
  s.memory_bytes = kBytesPerSphere * s.spheres;
  s.seconds_per_thread = s.sphere_steps / kSphereStepsPerThread;
  // Snapshots and rows are taken in the run, at most once a step: the first and last
  // snapshots, one per snapshot_interval_s (0: none between), one row per sample_interval_s.
  const double run_steps = std::ceil(p.max_run_time_s / s.time_step_s);
  const double between =
      p.snapshot_interval_s > 0 ? std::min(run_steps, std::floor(p.max_run_time_s / p.snapshot_interval_s)) : 0;
  s.snapshots = between + 2;
  const double rows = std::min(run_steps, std::ceil(p.max_run_time_s / p.sample_interval_s)) + 1;
  s.output_bytes = s.snapshots * s.spheres * kSnapshotBytesPerSphere + rows * kRowBytes;
  return s;
}

Status CheckSize(double stone_pct, const FlumeParams& p) {
  // The coarse clump's volume ratio must be one a 4-sphere tetrahedral clump can have: between
  // one sphere (edge 0: 4/3 pi rc^3) and four just touching (16/3 pi rc^3), against the fine
  // clump's volume; 1e-4 inside, so that whatever passes here passes the worker's own solve.
  const double pi = 3.14159265358979323846;
  const double scale = std::pow(p.coarse_diameter_m / p.fine_diameter_m, 3) / kFineClumpUnitVolume;
  const double ratio_lo = 4.0 / 3.0 * pi * scale, ratio_hi = 16.0 / 3.0 * pi * scale;
  if (!(p.volume_ratio >= ratio_lo * (1 + 1e-4) && p.volume_ratio <= ratio_hi * (1 - 1e-4)))
    return Status::InvalidArgument(
        "volume_ratio " + Num(p.volume_ratio) + " cannot be reached with coarse_diameter_m " +
        Num(p.coarse_diameter_m) + " and fine_diameter_m " + Num(p.fine_diameter_m) +
        ": a 4-sphere tetrahedral coarse clump gives between " + Num(ratio_lo) +
        " (one sphere) and " + Num(ratio_hi) + " (spheres just touching)");
  const CaseSize s = EstimateSize(stone_pct, p);
  const std::string what = "total_mass_kg " + Num(p.total_mass_kg) + " at density_kg_m3 " +
                           Num(p.density_kg_m3) + " and fine_diameter_m " +
                           Num(p.fine_diameter_m);
  if (!(s.fine_bodies + s.coarse_bodies <= kMaxFillBodies))
    return Status::InvalidArgument(what + " needs " + Num(s.fine_bodies + s.coarse_bodies) +
                                   " particles; at most " + Num(kMaxFillBodies));
  // (Unrounded below 0.5 (1 + 1e-4): the worker rounds counts from the clumps' integrated
  // volumes, which differ from kFineClumpUnitVolume by about 1e-5, and must not find none.)
  if (s.fine_bodies + s.coarse_bodies == 0 || s.bodies_unrounded < 0.5 * (1 + 1e-4))
    return Status::InvalidArgument("total_mass_kg " + Num(p.total_mass_kg) +
                                   " is less than half of one particle");
  if (!(s.spheres <= kMaxSpheres))
    return Status::InvalidArgument(what + " needs " + Num(s.spheres) + " spheres (about " +
                                   Num(std::round(s.memory_bytes / 1e9)) +
                                   " GB of memory); at most " + Num(kMaxSpheres));
  if (!(s.sphere_steps <= kMaxSphereSteps))
    return Status::InvalidArgument(
        what + ", settle_max_time_s + max_run_time_s " +
        Num(p.settle_max_time_s + p.max_run_time_s) + " s at a step of " + Num(s.time_step_s) +
        " s need up to " + Num(s.sphere_steps) + " sphere-steps (about " +
        Num(std::round(s.seconds_per_thread / 86400)) + " days on one thread); at most " +
        Num(kMaxSphereSteps));
  if (!(s.snapshots <= kMaxSnapshots))
    return Status::InvalidArgument(
        "snapshot_interval_s " + Num(p.snapshot_interval_s) + " over max_run_time_s " +
        Num(p.max_run_time_s) + " s is up to " + Num(s.snapshots) + " particle snapshots; at most " +
        Num(kMaxSnapshots) + " (0 keeps the first and last only)");
  if (!(s.output_bytes <= kMaxOutputBytes))
    return Status::InvalidArgument(
        "snapshot_interval_s " + Num(p.snapshot_interval_s) + " and sample_interval_s " +
        Num(p.sample_interval_s) + " with " + Num(s.spheres) + " spheres are up to " +
        Num(std::round(s.output_bytes / 1e9)) + " GB of files; at most " +
        Num(kMaxOutputBytes / 1e9) + " GB");
  return CheckFill(stone_pct, p, s);
}

Status CheckFill(double stone_pct, const FlumeParams& p, const CaseSize& s) {
  // The fill region (flume.cc): chute_width across, box_length x fill_length_factor along the
  // chute, box_height normal to it; bodies keep 5 % of a fine diameter from each other and the
  // walls. Each clump's bounding radius is at least this (the fine one's exactly: a regular
  // tetrahedron of edge r has circumradius r sqrt(6) / 4; the coarse one's is solved later,
  // at least its sphere radius), so what fails here fails in the worker.
  const double gap = 0.05 * p.fine_diameter_m;
  const double dims[3] = {p.chute_width_m, p.box_length_m * p.fill_length_factor, p.box_height_m};
  const char* names[3] = {"chute_width_m", "box_length_m x fill_length_factor", "box_height_m"};
  struct Shape {
    const char* name;
    double count, r;
  };
  const double rf = 0.5 * p.fine_diameter_m;
  const Shape shapes[2] = {{"coarse", s.coarse_bodies, 0.5 * p.coarse_diameter_m},
                           {"fine", s.fine_bodies, rf * (1 + std::sqrt(6.0) / 4)}};
  const double pi = 3.14159265358979323846;
  double bounding_volume = 0;
  for (const Shape& sh : shapes) {
    if (sh.count == 0) continue;
    for (int i = 0; i < 3; ++i)
      if (dims[i] < 2 * (sh.r + gap))
        return Status::InvalidArgument(
            std::string("the fill region is too small along ") + names[i] + " (" +
            Num(dims[i]) + " m) for a " + sh.name + " clump (bounding diameter at least " +
            Num(2 * sh.r) + " m)");
    bounding_volume += sh.count * 4.0 / 3.0 * pi * sh.r * sh.r * sh.r;
    if (p.fill_lattice == 1) {
      // The lattice the insertion lays for this shape (pitch 2 r + gap); bigger bodies take
      // sites of it too, so this is an upper bound on what it can hold.
      double sites = 1;
      for (double d : dims) sites *= std::floor((d - 2 * (sh.r + gap)) / (2 * sh.r + gap)) + 1;
      if (sites < sh.count)
        return Status::InvalidArgument(
            "fill_lattice 1: the " + std::string(sh.name) + " clumps' lattice in the fill region has at most " +
            Num(sites) + " sites for " + Num(sh.count) + " clumps (total_mass_kg " +
            Num(p.total_mass_kg) + ", stone_pct " + Num(stone_pct) +
            "); enlarge the box or fill_length_factor, or fill at random (fill_lattice 0)");
    }
  }
  const double region = dims[0] * dims[1] * dims[2];
  if (bounding_volume > region)
    return Status::InvalidArgument(
        "total_mass_kg " + Num(p.total_mass_kg) + " is " + Num(s.fine_bodies + s.coarse_bodies) +
        " clumps whose bounding spheres alone (" + Num(bounding_volume) +
        " m^3) exceed the fill region (" + Num(region) + " m^3: chute_width_m x box_length_m x "
        "fill_length_factor x box_height_m)");
  return Status::Ok();
}

const std::vector<Preset>& Presets() {
  static const std::vector<Preset> presets = MakePresets();
  return presets;
}

std::string PresetNames() {
  std::string s;
  for (const Preset& p : Presets()) s += (s.empty() ? "" : ", ") + p.name;
  return s;
}

const Preset* FindPreset(std::string_view name) {
  for (const Preset& p : Presets())
    if (p.name == name) return &p;
  return nullptr;
}

std::vector<std::pair<std::string, double>> ParamList(const FlumeParams& p) {
  std::vector<std::pair<std::string, double>> v;
  for (const Field& f : kFields) v.emplace_back(f.name, p.*f.member);
  return v;
}

Status ApplyOverride(FlumeParams* p, std::string_view name, double value) {
  for (const Field& f : kFields) {
    if (name == f.name) {
      p->*f.member = value;
      return Status::Ok();
    }
  }
  std::string known;
  for (const Field& f : kFields) known += std::string(known.empty() ? "" : ", ") + f.name;
  return Status::InvalidArgument("unknown parameter \"" + std::string(name) + "\" (known: " +
                                 known + ")");
}

std::vector<std::string> DescribeChanges(const FlumeParams& p) {
  const FlumeParams table1;
  std::vector<std::string> out;
  for (const Field& f : kFields)
    if (p.*f.member != table1.*f.member)
      out.push_back(std::string(f.name) + ": " + Num(p.*f.member) + " (Table 1 / default: " +
                    Num(table1.*f.member) + ")");
  return out;
}

}  // namespace dem::scenario
