#include "worker/engine/engine.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace dem {
namespace {

Vec3 ToVec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d ToEigen(Vec3 v) { return {v.x, v.y, v.z}; }

std::string Sci(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

}  // namespace

double RayleighTime(double radius, double density, double shear_modulus, double poisson) {
  return M_PI * radius * std::sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766);
}

void ContactAcc::Add(const ContactForce& cf, Vec3 nv, double ov) {
  ++n;
  fn_abs[0] += std::abs(cf.fn * nv.x);
  fn_abs[1] += std::abs(cf.fn * nv.y);
  fn_abs[2] += std::abs(cf.fn * nv.z);
  ft_abs[0] += std::abs(cf.ft.x);
  ft_abs[1] += std::abs(cf.ft.y);
  ft_abs[2] += std::abs(cf.ft.z);
  fn += std::abs(cf.fn);
  overlap += ov;
  max_overlap = std::max(max_overlap, ov);
}

void ContactAcc::Merge(const ContactAcc& o) {
  n += o.n;
  for (int k = 0; k < 3; ++k) {
    fn_abs[k] += o.fn_abs[k];
    ft_abs[k] += o.ft_abs[k];
  }
  fn += o.fn;
  overlap += o.overlap;
  max_overlap = std::max(max_overlap, o.max_overlap);
}

Result<int> Engine::AddBody(const BodyInit& b) {
  if (b.template_id < 0 || b.template_id >= static_cast<int>(templates.size()))
    return Status::InvalidArgument("template_id " + std::to_string(b.template_id) +
                                   " does not exist (have " + std::to_string(templates.size()) +
                                   ")");
  if (b.material < 0 || b.material >= materials.size())
    return Status::InvalidArgument("material " + std::to_string(b.material) + " does not exist");
  if (!b.position.allFinite() || !b.velocity.allFinite() || !b.angular_velocity.allFinite())
    return Status::InvalidArgument("body position and velocities must be finite");
  // (Checked before anything is added: a refused body leaves the simulation as it was.)
  if (initialized && (b.group < 0 || b.group > 1000))
    return Status::InvalidArgument("group must be in [0, 1000], got " + std::to_string(b.group));
  const PreparedClump& pc = templates[b.template_id];
  // Mass properties follow the body's own material density.
  const double rho = materials.material(b.material).density;
  const double scale = rho / materials.material(template_material[b.template_id]).density;
  const double mass = pc.props.mass * scale;
  const int body_index = static_cast<int>(bodies.size());
  BodyRef ref;
  ref.template_id = b.template_id;
  const Eigen::Quaterniond q = b.orientation.normalized();
  auto push_sphere = [&](Vec3 x, double r, Vec3 v, Vec3 w, double inv_m, double inv_i, int clump,
                         Vec3 off, Vec3 boff) {
    s.p.push_back({x, r});
    SphereKin kin;
    kin.v = v;
    kin.w = w;
    kin.species = -1;
    kin.pad_ = 0;
    kin.mat = b.material;
    kin.group = b.group;
    s.k.push_back(kin);
    s.load.push_back({});
    s.mass.push_back(mass);
    s.inv_mass.push_back(inv_m);
    s.inv_inertia.push_back(inv_i);
    s.clump.push_back(clump);
    s.body.push_back(body_index);
    s.offset.push_back(off);
    s.body_offset.push_back(boff);
    x_at_build.push_back(x);
  };
  // Mid-run, stored velocities lag half a kick behind; a new body (no force yet) is stored so
  // that it reports the velocity it was given.
  const Vec3 g_half = half_kick_pending ? (0.5 * dt) * Vec3{opt.gravity.x(), opt.gravity.y(),
                                                            opt.gravity.z()}
                                        : Vec3{};
  const Vec3 v = ToVec(b.velocity) - g_half, w = ToVec(b.angular_velocity);
  if (pc.radii.size() == 1) {
    const double inertia = 0.4 * mass * pc.radii[0] * pc.radii[0];
    ref.clump = false;
    ref.index = static_cast<int>(s.size());
    push_sphere(ToVec(b.position), pc.radii[0], v, w, 1.0 / mass, 1.0 / inertia, -1, {}, {});
  } else {
    const int ci = static_cast<int>(c.size());
    ref.clump = true;
    ref.index = ci;
    const Eigen::Matrix3d rot = q.toRotationMatrix();
    const Eigen::Vector3d inertia = pc.props.principal * scale;
    c.x.push_back(ToVec(b.position));
    c.v.push_back(v);
    c.w.push_back(w);
    // L = R I R^T w
    c.ang_mom.push_back(
        ToVec(rot * (inertia.asDiagonal() * (rot.transpose() * b.angular_velocity))));
    c.f.push_back({});
    c.t.push_back({});
    c.q.push_back(q);
    c.inertia.push_back(ToVec(inertia));
    c.mass.push_back(mass);
    c.first_sphere.push_back(static_cast<int>(s.size()));
    c.num_spheres.push_back(static_cast<int>(pc.radii.size()));
    c.body.push_back(body_index);
    for (size_t k = 0; k < pc.radii.size(); ++k) {
      const Eigen::Vector3d off = rot * pc.body_offsets[k];
      const Vec3 o = ToVec(off);
      push_sphere(ToVec(b.position + off), pc.radii[k], v + Cross(w, o), w, 0.0, 0.0, ci, o,
                  ToVec(pc.body_offsets[k]));
    }
  }
  bodies.push_back(ref);
  const int id = next_body_id++;
  body_id.push_back(id);
  if (initialized) {
    // Keep the lists consistent: a body added mid-run forces a rebuild on the next step, and
    // its spheres get empty rows until then (a sort or a sink's removal before that rebuild
    // walks the lists by sphere; the rebuild keeps every history of them).
    x_at_build.back() = {std::numeric_limits<double>::infinity(), 0, 0};
    for (NeighborList* l : {&pairs, &wall_pairs})
      while (!l->start.empty() && l->start.size() < s.size() + 1) l->start.push_back(l->start.back());
    // The last thread's range takes the new spheres (their rows empty until the rebuild, which
    // balances the threads again), so that a checkpoint taken before it is whole.
    if (!thread_begin.empty()) thread_begin.back() = static_cast<int>(s.size());
    AddGroup(b.group);
  }
  return id;
}

void Engine::AddGroup(int g) {
  if (static_cast<size_t>(g) < group_index.size() && group_index[g] >= 0) return;
  group_values.insert(std::lower_bound(group_values.begin(), group_values.end(), g), g);
  group_index.assign(group_values.back() + 1, -1);
  for (size_t k = 0; k < group_values.size(); ++k) group_index[group_values[k]] = static_cast<int>(k);
  stats_acc.assign(threads, std::vector<ContactAcc>(NumTypes()));
  last_stats.clear();
  stats_valid = false;
}

Status Engine::Initialize() {
  DEM_RETURN_IF_ERROR(opt.Validate().WithPrefix("options"));
  DEM_RETURN_IF_ERROR(materials.Validate());
  for (size_t w = 0; w < walls.size(); ++w) {
    if (walls[w].material < 0 || walls[w].material >= materials.size())
      return Status::InvalidArgument("wall " + walls[w].name + ": material does not exist");
  }
  // Without bodies the step must be given: it follows from the smallest sphere otherwise.
  // (A scene whose factories fill it later starts empty.)
  if (s.size() == 0 && !(opt.time_step > 0 && opt.skin > 0))
    return Status::FailedPrecondition(
        "no bodies: add at least one before Initialize, or give the time step and the skin");
  for (const SphereKin& kin : s.k)
    if (kin.group < 0 || kin.group > 1000)
      return Status::InvalidArgument("group must be in [0, 1000], got " +
                                     std::to_string(kin.group));
  if (!SimdAvailable(opt.simd))
    return Status::InvalidArgument(std::string("options: simd ") + SimdName(opt.simd) +
                                   " is not available on this CPU or in this build (best: " +
                                   SimdName(BestSimd()) + ")");
  simd = opt.simd == SimdLevel::kAuto ? BestSimd() : opt.simd;
  num_mat = materials.size();
  pair_table = materials.BuildPairTable(opt.calibrate_restitution, opt.allow_tensile_normal);
  with_rolling = false;
  for (const PairCoeffs& pc : pair_table) with_rolling |= pc.rolling == RollingModel::kEpsd;
  BuildSpeciesTable();
  const int mat0 = s.size() > 0 ? s.k[0].mat : 0;
  lane_rolling = pair_table[mat0 * num_mat + mat0].rolling;
  // Stable time step from the smallest Rayleigh time over all component spheres.
  t_rayleigh = std::numeric_limits<double>::infinity();
  double r_min = std::numeric_limits<double>::infinity(), r_limiting = 0;
  int limiting_mat = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const Material& m = materials.material(s.k[i].mat);
    const double tr = RayleighTime(s.p[i].r, m.density, m.shear_modulus, m.poisson_ratio);
    if (tr < t_rayleigh) {
      t_rayleigh = tr;
      r_limiting = s.p[i].r;
      limiting_mat = s.k[i].mat;
    }
    r_min = std::min(r_min, s.p[i].r);
  }
  // No body yet (a scene filled by its factories): the smallest sphere any template can add.
  if (s.size() == 0) {
    for (size_t t = 0; t < templates.size(); ++t) {
      const Material& m = materials.material(template_material[t]);
      for (double r : templates[t].radii) {
        const double tr = RayleighTime(r, m.density, m.shear_modulus, m.poisson_ratio);
        if (tr < t_rayleigh) t_rayleigh = tr, r_limiting = r, limiting_mat = template_material[t];
      }
    }
  }
  const double limit = opt.rayleigh_fraction * t_rayleigh;
  if (opt.time_step == 0.0) {
    dt = limit;
  } else if (opt.time_step > limit * (1.0 + 1e-12)) {
    return Status::InvalidArgument(
        "time_step " + Sci(opt.time_step) + " s exceeds the stable limit " + Sci(limit) +
        " s (rayleigh_fraction " + Sci(opt.rayleigh_fraction) + " x Rayleigh time " +
        Sci(t_rayleigh) + " s of the limiting sphere, radius " + Sci(r_limiting) + " m, " +
        materials.material(limiting_mat).name + ")");
  } else {
    dt = opt.time_step;
  }
  skin = opt.skin > 0 ? opt.skin : 0.5 * r_min;
  periodic = PeriodicBox{};
  if (opt.periodic[0].on || opt.periodic[1].on || opt.periodic[2].on) {
    double reach = 0;  // the largest bounding radius of any body that is or may be added
    for (const PreparedClump& t : templates) reach = std::max(reach, t.bounding_radius);
    const double need = 3 * (2 * reach + skin);
    for (int a = 0; a < 3; ++a) {
      const SimulationOptions::PeriodicAxis& p = opt.periodic[a];
      if (!p.on) continue;
      if (!(p.hi - p.lo >= need))
        return Status::InvalidArgument(
            std::string("periodic ") + "xyz"[a] + ": the period " + Sci(p.hi - p.lo) +
            " m is shorter than 3 x (2 x the largest bounding radius " + Sci(reach) +
            " m + skin " + Sci(skin) + " m) = " + Sci(need) + " m");
      periodic.Set(a, p.lo, p.hi);
    }
  }
  // Automatic: one thread per 4000 spheres up to the OpenMP default (below that the parallel
  // regions cost more than they save).
  threads = opt.threads > 0
                ? opt.threads
                : std::clamp(static_cast<int>(s.size() / 4000), 1, omp_get_max_threads());
  // Dense group indices for statistics.
  group_values.clear();
  for (const SphereKin& kin : s.k) group_values.push_back(kin.group);
  std::sort(group_values.begin(), group_values.end());
  group_values.erase(std::unique(group_values.begin(), group_values.end()), group_values.end());
  group_index.assign(group_values.empty() ? 0 : group_values.back() + 1, -1);
  for (size_t k = 0; k < group_values.size(); ++k) group_index[group_values[k]] = static_cast<int>(k);
  stats_acc.assign(threads, std::vector<ContactAcc>(NumTypes()));
  buf.assign(threads, {});
  buf_touched.assign(threads, {});
  buf_flag.assign(threads, {});
  initialized = true;
  UpdateWalls(time);
  UpdateClumpMembers();
  Rebuild();
  ZeroLoads();
  ComputeForces();
  times = StepTimes{};  // Step's parts only
  return Status::Ok();
}

void Engine::BuildSpeciesTable() {
  // Species: distinct (radius, body mass). A few of them (the usual case: one or two particle
  // shapes) make R* and m* a table look-up instead of two divisions per contact and step.
  constexpr int kMaxSpecies = 32;
  std::vector<std::pair<double, double>> keys;
  for (size_t i = 0; i < s.size(); ++i) {
    const std::pair<double, double> key{s.p[i].r, s.mass[i]};
    auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      if (static_cast<int>(keys.size()) == kMaxSpecies) {
        keys.clear();
        break;
      }
      keys.push_back(key);
      it = keys.end() - 1;
    }
    s.k[i].species = static_cast<int>(it - keys.begin());
  }
  num_species = static_cast<int>(keys.size());
  species_table.clear();
  if (num_species == 0) {
    // No table (no body yet, or more species than kMaxSpecies: size classes): every contact
    // computes R* and m* itself. The lane loop still reads entry 0 before it sees species -1,
    // so one entry stays; with none it read through a null pointer.
    for (SphereKin& kin : s.k) kin.species = -1;
    species_table.assign(1, SpeciesPair{});
    return;
  }
  species_table.resize(num_species * num_species);
  for (int a = 0; a < num_species; ++a)
    for (int b = 0; b < num_species; ++b) {
      const auto [ra, ma] = keys[a];
      const auto [rb, mb] = keys[b];
      species_table[a * num_species + b] = {ra * rb / (ra + rb), ma * mb / (ma + mb)};
    }
}

int Engine::NumTypes() const {
  const int g = static_cast<int>(group_values.size());
  return g * g + g;
}
int Engine::PairType(int ga, int gb) const {
  int a = group_index[ga], b = group_index[gb];
  if (a > b) std::swap(a, b);
  return a * static_cast<int>(group_values.size()) + b;
}
int Engine::WallType(int g) const {
  const int ng = static_cast<int>(group_values.size());
  return ng * ng + group_index[g];
}

StepStats Engine::Stats() const {
  StepStats st;
  st.time = time;
  st.step = step;
  std::map<int, GroupEnergy> energy;
  for (const BodyRef& b : bodies) {
    double m, et, er;
    Vec3 v;
    int g;
    if (!b.clump) {
      const int i = b.index;
      m = s.mass[i];
      v = SyncVelocity(i);
      et = 0.5 * m * Norm2(v);
      er = 0.5 * Norm2(SyncAngularVelocity(i)) / s.inv_inertia[i];
      g = s.k[i].group;
    } else {
      const int k = b.index;
      m = c.mass[k];
      v = SyncClumpVelocity(k);
      et = 0.5 * m * Norm2(v);
      const Vec3 l = SyncClumpAngularMomentum(k);
      er = 0.5 * Dot(ClumpOmega(c.q[k], c.inertia[k], l), l);
      g = s.k[c.first_sphere[k]].group;
    }
    GroupEnergy& ge = energy[g];
    ge.group = g;
    ++ge.bodies;
    ge.translational += et;
    ge.rotational += er;
    st.kinetic_energy += et + er;
    st.max_speed = std::max(st.max_speed, Norm(v));
  }
  for (auto& [g, e] : energy) st.energy.push_back(e);
  if (stats_valid) {
    const int ng = static_cast<int>(group_values.size());
    for (int t = 0; t < NumTypes(); ++t) {
      const ContactAcc& a = last_stats[t];
      if (a.n == 0) continue;
      PairTypeStats p;
      if (t < ng * ng) {
        p.group_a = group_values[t / ng];
        p.group_b = group_values[t % ng];
      } else {
        p.group_a = group_values[t - ng * ng];
        p.group_b = PairTypeStats::kWallGroup;
      }
      p.contacts = a.n;
      const double inv = 1.0 / a.n;
      p.mean_abs_normal = Eigen::Vector3d(a.fn_abs[0], a.fn_abs[1], a.fn_abs[2]) * inv;
      p.mean_abs_tangential = Eigen::Vector3d(a.ft_abs[0], a.ft_abs[1], a.ft_abs[2]) * inv;
      p.mean_normal = a.fn * inv;
      p.mean_overlap = a.overlap * inv;
      p.max_overlap = a.max_overlap;
      st.contacts.push_back(p);
    }
  }
  return st;
}

Vec3 Engine::SyncVelocity(int i) const {
  if (!half_kick_pending) return s.k[i].v;
  const Vec3 g{opt.gravity.x(), opt.gravity.y(), opt.gravity.z()};
  return s.k[i].v + (0.5 * dt) * (s.inv_mass[i] * s.load[i].f + g);
}

Vec3 Engine::SyncAngularVelocity(int i) const {
  if (!half_kick_pending) return s.k[i].w;
  return s.k[i].w + (0.5 * dt * s.inv_inertia[i]) * s.load[i].t;
}

Vec3 Engine::SyncClumpVelocity(int k) const {
  if (!half_kick_pending) return c.v[k];
  const Vec3 g{opt.gravity.x(), opt.gravity.y(), opt.gravity.z()};
  return c.v[k] + (0.5 * dt) * ((1.0 / c.mass[k]) * c.f[k] + g);
}

Vec3 Engine::SyncClumpAngularMomentum(int k) const {
  return half_kick_pending ? c.ang_mom[k] + (0.5 * dt) * c.t[k] : c.ang_mom[k];
}

Vec3 ClumpOmega(const Eigen::Quaterniond& q, Vec3 inertia, Vec3 l) {
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  const Eigen::Vector3d lb = rot.transpose() * ToEigen(l);
  return ToVec(rot * Eigen::Vector3d(lb.x() / inertia.x, lb.y() / inertia.y, lb.z() / inertia.z));
}

Snapshot Engine::TakeSnapshot() const {
  // Periodic axes: each body inside the box by its centre of mass, its spheres with it.
  std::vector<Vec3> shift(periodic.any() ? bodies.size() : 0);
  for (size_t id = 0; id < shift.size(); ++id)
    shift[id] = periodic.WrapShift(bodies[id].clump ? c.x[bodies[id].index]
                                                    : s.p[bodies[id].index].x);
  Snapshot snap;
  snap.time = time;
  snap.step = step;
  snap.bodies.reserve(bodies.size());
  for (size_t id = 0; id < bodies.size(); ++id) {
    const BodyRef& b = bodies[id];
    BodyState bs;
    bs.id = body_id[id];
    const PreparedClump& pc = templates[b.template_id];
    bs.template_id = pc.base_template >= 0 ? pc.base_template : b.template_id;
    bs.scale = pc.scale;
    if (!b.clump) {
      const int i = b.index;
      bs.group = s.k[i].group;
      bs.mass = s.mass[i];
      bs.position = ToEigen(shift.empty() ? s.p[i].x : s.p[i].x + shift[id]);
      bs.velocity = ToEigen(SyncVelocity(i));
      bs.angular_velocity = ToEigen(SyncAngularVelocity(i));
    } else {
      const int k = b.index;
      bs.group = s.k[c.first_sphere[k]].group;
      bs.mass = c.mass[k];
      bs.position = ToEigen(shift.empty() ? c.x[k] : c.x[k] + shift[id]);
      bs.orientation = c.q[k];
      bs.velocity = ToEigen(SyncClumpVelocity(k));
      bs.angular_velocity =
          ToEigen(ClumpOmega(c.q[k], c.inertia[k], SyncClumpAngularMomentum(k)));
    }
    snap.bodies.push_back(bs);
  }
  snap.spheres.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    SphereState ss;
    ss.body = body_id[s.body[i]];
    ss.radius = s.p[i].r;
    ss.position = ToEigen(shift.empty() ? s.p[i].x : s.p[i].x + shift[s.body[i]]);
    snap.spheres.push_back(ss);
  }
  return snap;
}

}  // namespace dem
