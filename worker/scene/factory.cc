#include "worker/scene/factory.h"

#include <algorithm>
#include <cmath>

#include "model/text.h"
#include "worker/engine/byte_io.h"
#include "worker/scene/insertion.h"
#include "worker/scene/size_distribution.h"

namespace dem::scene {
namespace {

// The region as the placer takes it: a box in a frame, with a filter for round ones. `reach`:
// the largest bounding radius plus the gap, the half thickness of a face.
void SetRegion(const FactoryRegion& g, double reach, PlacementRequest* req) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  switch (g.kind) {
    case FactoryRegion::Kind::kBox:
      req->lo = g.lo;
      req->hi = g.hi;
      return;
    case FactoryRegion::Kind::kCylinder:
    case FactoryRegion::Kind::kDisc: {
      const bool cyl = g.kind == FactoryRegion::Kind::kCylinder;
      req->origin = g.center;
      req->frame = Eigen::Quaterniond::FromTwoVectors(z, g.axis);
      req->lo = Eigen::Vector3d(-g.radius, -g.radius, cyl ? 0.0 : -reach);
      req->hi = Eigen::Vector3d(g.radius, g.radius, cyl ? g.height : reach);
      const double radius = g.radius;
      req->inside = [radius](const Eigen::Vector3d& x, double r) {
        const double room = radius - r;
        return room >= 0 && x.x() * x.x() + x.y() * x.y() <= room * room;
      };
      return;
    }
    case FactoryRegion::Kind::kRectangle: {
      const Eigen::Vector3d u = g.half_u.normalized(), v = g.half_v.normalized();
      Eigen::Matrix3d m;
      m.col(0) = u;
      m.col(1) = v;
      m.col(2) = u.cross(v);
      req->origin = g.center;
      req->frame = Eigen::Quaterniond(m);
      req->lo = Eigen::Vector3d(-g.half_u.norm(), -g.half_v.norm(), -reach);
      req->hi = Eigen::Vector3d(g.half_u.norm(), g.half_v.norm(), reach);
      return;
    }
  }
}

// Whether a body of bounding radius r (gap included) fits the region at all.
bool Fits(const FactoryRegion& g, double r) {
  switch (g.kind) {
    case FactoryRegion::Kind::kBox:
      return ((g.hi - g.lo).array() >= 2 * r).all();
    case FactoryRegion::Kind::kCylinder:
      return g.radius >= r && g.height >= 2 * r;
    case FactoryRegion::Kind::kDisc:
      return g.radius >= r;
    case FactoryRegion::Kind::kRectangle:
      return g.half_u.norm() >= r && g.half_v.norm() >= r;
  }
  return false;
}

// Insertion times k = 0 .. count - 1 lie before the factory's end.
long InsertionTimes(const Factory& f) {
  const double n = std::ceil((f.end - f.start) / f.interval - 1e-9);
  return n > 1e15 ? static_cast<long>(1e15) : static_cast<long>(std::max(1.0, n));
}

uint64_t Mix(uint64_t seed, uint64_t k, uint64_t salt) {
  uint64_t x = seed ^ ((k + 1) * 0x9E3779B97F4A7C15ull) ^ (salt * 0xBF58476D1CE4E5B9ull);
  x ^= x >> 31;
  x *= 0x94D049BB133111EBull;
  return x ^ (x >> 29);
}

}  // namespace

Result<std::unique_ptr<Factories>> Factories::Make(const Scene& scene, Simulation* sim) {
  std::unique_ptr<Factories> out(new Factories);
  out->scene_ = &scene;
  for (size_t i = 0; i < scene.factories.size(); ++i) {
    const Factory& f = scene.factories[i];
    const std::string where = scene.source + ": factories[" + std::to_string(i) + "] (" + f.name + ")";
    // Insertion times up to the run's cap: each looks at every body near the region.
    const double run_end = std::isfinite(scene.run.time) ? scene.run.time : scene.run.max_time;
    const double times = (std::min(f.end, run_end) - f.start) / f.interval;
    if (times > 1e6)
      return Status::InvalidArgument(where + ": " + ShortNumber(times) +
                                     " insertion times by the run's end; at most 1e6 (raise interval)");
    State st;
    st.spec = &f;
    st.report.name = f.name;
    for (const InsertionComponent& c : f.components) {
      Component comp;
      comp.scene_template = scene.FindTemplate(c.template_name);
      comp.material = scene.FindMaterial(scene.templates[comp.scene_template].material);
      comp.group = c.group;
      comp.mass_fraction = c.mass_fraction;
      const PreparedClump& pc = sim->prepared_template(comp.scene_template);
      comp.unit_mass = pc.props.mass;
      comp.unit_diameter = EquivalentDiameter(pc);
      const double bounding = pc.bounding_radius;
      const SizeDistribution& size = scene.templates[comp.scene_template].size;
      if (size.enabled()) {
        constexpr long kDraws = 100000;
        Result<std::vector<SizeClass>> mean =
            DrawSizes(size, comp.unit_mass, comp.unit_diameter, kDraws, 0, 0x5EEDull, 1e8);
        if (!mean.ok()) return mean.status().WithPrefix(where);
        for (const SizeClass& sc : *mean)
          comp.mean_mass += sc.count * comp.unit_mass * sc.scale * sc.scale * sc.scale;
        comp.mean_mass /= kDraws;
      }
      for (double scale : AllClassScales(size, comp.unit_diameter)) {
        if (!Fits(f.region, scale * bounding + f.min_gap))
          return Status::InvalidArgument(
              where + ": the region is too small for template \"" + c.template_name +
              "\" (bounding diameter " + ShortNumber(2 * scale * bounding) + " m)");
        if (scale == 1.0) {
          comp.class_template[1.0] = comp.scene_template;
          continue;
        }
        Result<int> id = sim->AddScaledTemplate(comp.scene_template, scale);
        if (!id.ok()) return id.status().WithPrefix(where);
        comp.class_template[scale] = *id;
      }
      st.comps.push_back(std::move(comp));
    }
    out->f_.push_back(std::move(st));
  }
  return out;
}

Status Factories::Update(double t, Simulation& sim, FILE* progress) {
  const double eps = 1e-9 * sim.time_step();
  for (State& f : f_) {
    const Factory& spec = *f.spec;
    if (t + eps < spec.start) continue;
    // Every insertion time reached within this step is one insertion: the cumulative target
    // of the last of them covers the others (an interval below the step cost one call each).
    const double reached = std::floor((t + eps - spec.start) / spec.interval);
    const long last = static_cast<long>(std::min(reached, static_cast<double>(InsertionTimes(spec) - 1)));
    if (last < f.next) continue;
    f.report.insertions += last - f.next;  // Insert counts the last
    DEM_RETURN_IF_ERROR(Insert(f, last, t, sim, progress));
    f.next = last + 1;
  }
  return Status::Ok();
}

Status Factories::Insert(State& f, long k, double t, Simulation& sim, FILE* progress) {
  const Factory& spec = *f.spec;
  const Scene& scene = *scene_;
  const double h = std::min(static_cast<double>(k + 1) * spec.interval, spec.end - spec.start);
  ++f.report.insertions;
  // What is due: the cumulative target by the end of this insertion's interval, less what is in.
  PlacementRequest req;
  req.name = scene.source + ": " + spec.name;
  std::vector<int> comp_of_shape;
  long due_bodies = 0;
  double reach = spec.min_gap;
  for (size_t c = 0; c < f.comps.size(); ++c) {
    Component& comp = f.comps[c];
    const SizeDistribution& size = scene.templates[comp.scene_template].size;
    long count = 0;
    double mass = 0;
    if (spec.rate > 0) {
      f.report.asked_bodies = std::llround(spec.rate * h);
      count = f.report.asked_bodies - comp.inserted;
      if (count <= 0) continue;
    } else {
      const double target = comp.mass_fraction * spec.mass_rate * h;
      f.report.asked_mass = spec.mass_rate * h;
      if (size.enabled()) {
        count = std::llround(target / comp.mean_mass) - comp.inserted;
        if (count <= 0) continue;
      } else {
        mass = target - comp.inserted_mass;
        if (!(mass > 0)) continue;
      }
    }
    std::vector<SizeClass> classes;
    if (size.enabled()) {
      Result<std::vector<SizeClass>> drawn = DrawSizes(size, comp.unit_mass, comp.unit_diameter,
                                                       count, mass, Mix(spec.seed, k, c + 1), 1e8);
      if (!drawn.ok()) return drawn.status().WithPrefix(req.name);
      classes = std::move(*drawn);
    } else {
      const long n = count > 0 ? count : std::lround(mass / comp.unit_mass);
      if (n > 0) classes.push_back({1.0, n});
    }
    for (const SizeClass& sc : classes) {
      const auto it = comp.class_template.find(sc.scale);
      if (it == comp.class_template.end())
        return Status::Internal(req.name + ": no template for scale " + ShortNumber(sc.scale));
      req.shapes.push_back({nullptr, it->second, comp.material, comp.group, 0.0, sc.count});
      comp_of_shape.push_back(static_cast<int>(c));
      due_bodies += sc.count;
    }
  }
  if (due_bodies == 0) return Status::Ok();
  double max_radius = 0;
  for (PlacementShape& sh : req.shapes) {
    sh.clump = &sim.prepared_template(sh.template_id);
    max_radius = std::max(max_radius, sh.clump->bounding_radius);
  }
  reach += max_radius * (1 + 1e-9);
  SetRegion(spec.region, reach, &req);
  req.seed = Mix(spec.seed, k, 0);
  req.velocity = spec.velocity;
  req.velocity_spread = spec.velocity_spread;
  req.min_gap = spec.min_gap;
  req.max_attempts = spec.max_attempts;
  req.random_orientation = spec.random_orientation;
  req.pass_over = true;

  // The walls where they stand now, and every body near the region as an obstacle.
  std::vector<WallPrimitive> prims;
  for (WallPrimitive p : sim.primitives()) {
    if (!sim.wall_active(p.wall)) continue;
    const Vec3 d = sim.walls()[p.wall].motion.OffsetAt(sim.time());
    p.a += d;
    if (p.kind == PrimitiveKind::kTriangle) p.b += d, p.c += d;
    prims.push_back(p);
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d local((corner & 1) ? req.hi.x() : req.lo.x(),
                                (corner & 2) ? req.hi.y() : req.lo.y(),
                                (corner & 4) ? req.hi.z() : req.lo.z());
    const Eigen::Vector3d w = req.origin + req.frame * local;
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
  }
  const Snapshot snap = sim.TakeSnapshot();
  std::vector<std::pair<Eigen::Vector3d, double>> near;
  double obstacle_radius = 0;
  // Periodic axes: a body near the far face may touch the region through the near one (the
  // placer tests the images).
  const PeriodicBox periodic = sim.options().periodic_box();
  for (const BodyState& b : snap.bodies) {
    const double r = sim.prepared_template(b.template_id).bounding_radius * b.scale;
    const double pad = r + reach;
    const bool close = !periodic.ForEachShift([&](double dx, double dy, double dz) {
      const Eigen::Vector3d x = b.position + Eigen::Vector3d(dx, dy, dz);
      return !((x.array() >= lo.array() - pad) && (x.array() <= hi.array() + pad)).all();
    });
    if (close) {
      near.emplace_back(b.position, r);
      obstacle_radius = std::max(obstacle_radius, r);
    }
  }
  BodyPlacer placer(std::move(prims), std::max(max_radius + spec.min_gap, obstacle_radius));
  placer.SetPeriodic(periodic);
  for (const auto& [x, r] : near) placer.AddObstacle(x, r);
  std::vector<BodyInit> placed;
  PlacementReport report;
  DEM_RETURN_IF_ERROR(placer.Place(req, &placed, &report));

  // Tally by (template, group): the component each body came from.
  std::map<std::pair<int, int>, int> comp_of;
  for (size_t s = 0; s < req.shapes.size(); ++s)
    comp_of.emplace(std::make_pair(req.shapes[s].template_id, req.shapes[s].group), comp_of_shape[s]);
  for (const BodyInit& b : placed) {
    Result<int> id = sim.AddBody(b);
    if (!id.ok()) return id.status().WithPrefix(req.name);
    Component& comp = f.comps[comp_of.at({b.template_id, b.group})];
    const double m = sim.prepared_template(b.template_id).props.mass;
    ++comp.inserted;
    comp.inserted_mass += m;
    ++f.report.bodies;
    f.report.mass += m;
  }
  if (static_cast<long>(placed.size()) < due_bodies) {
    ++f.report.short_insertions;
    if (progress != nullptr &&
        (f.report.short_insertions <= 3 || f.report.short_insertions % 100 == 0)) {
      std::fprintf(progress,
                   "[run] %s: inserted %zu of the %ld bodies due at t=%.4f s (the region is "
                   "too full); the rest are due again at the next insertion (%ld such so far)\n",
                   req.name.c_str(), placed.size(), due_bodies, t, f.report.short_insertions);
    }
  }
  return Status::Ok();
}

bool Factories::active() const {
  for (const State& f : f_)
    if (f.next < InsertionTimes(*f.spec)) return true;
  return false;
}

std::vector<FactoryReport> Factories::reports() const {
  std::vector<FactoryReport> out;
  for (const State& f : f_) out.push_back(f.report);
  return out;
}

std::string Factories::Encode() const {
  ByteWriter b;
  b.Put(static_cast<uint64_t>(f_.size()));
  for (const State& f : f_) {
    b.Put(static_cast<int64_t>(f.next));
    const FactoryReport& r = f.report;
    for (long v : {r.insertions, r.short_insertions, r.bodies, r.asked_bodies})
      b.Put(static_cast<int64_t>(v));
    b.Put(r.mass);
    b.Put(r.asked_mass);
    b.Put(static_cast<uint64_t>(f.comps.size()));
    for (const Component& c : f.comps) {
      b.Put(static_cast<int64_t>(c.inserted));
      b.Put(c.inserted_mass);
    }
  }
  return b.bytes();
}

Status Factories::Decode(std::string_view bytes) {
  ByteReader r(bytes);
  uint64_t n = 0;
  r.Get(n);
  const Status bad = Status::InvalidArgument("resume point: the factories' state does not match the scene's factories");
  if (!r.ok() || n != f_.size()) return bad;
  for (State& f : f_) {
    int64_t next = 0, v[4] = {0, 0, 0, 0};
    r.Get(next);
    for (int64_t& x : v) r.Get(x);
    r.Get(f.report.mass);
    r.Get(f.report.asked_mass);
    if (next < 0 || next > InsertionTimes(*f.spec)) return bad;
    for (int64_t x : v)
      if (x < 0) return bad;
    if (!(f.report.mass >= 0) || !(f.report.asked_mass >= 0) || !std::isfinite(f.report.mass) ||
        !std::isfinite(f.report.asked_mass))
      return bad;
    f.next = static_cast<long>(next);
    f.report.insertions = static_cast<long>(v[0]);
    f.report.short_insertions = static_cast<long>(v[1]);
    f.report.bodies = static_cast<long>(v[2]);
    f.report.asked_bodies = static_cast<long>(v[3]);
    uint64_t nc = 0;
    r.Get(nc);
    if (!r.ok() || nc != f.comps.size()) return bad;
    for (Component& c : f.comps) {
      int64_t inserted = 0;
      r.Get(inserted);
      r.Get(c.inserted_mass);
      if (inserted < 0 || !(c.inserted_mass >= 0) || !std::isfinite(c.inserted_mass)) return bad;
      c.inserted = static_cast<long>(inserted);
    }
  }
  if (!r.ok() || !r.at_end()) return bad;
  return Status::Ok();
}

}  // namespace dem::scene
