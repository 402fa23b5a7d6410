#include "worker/engine/simulation.h"

#include <cmath>
#include <sstream>

#include "worker/engine/engine.h"
#include "worker/engine/triangle_mesh.h"

namespace dem {

Status SimulationOptions::Validate() const {
  std::ostringstream m;
  if (!gravity.allFinite()) return Status::InvalidArgument("gravity must be finite");
  if (!(time_step >= 0) || !std::isfinite(time_step))
    return Status::InvalidArgument("time_step must be >= 0 s (0 = automatic)");
  if (!(rayleigh_fraction > 0 && rayleigh_fraction <= 1))
    return Status::InvalidArgument("rayleigh_fraction must be in (0, 1], got " +
                                   std::to_string(rayleigh_fraction));
  if (!(skin >= 0) || !std::isfinite(skin))
    return Status::InvalidArgument("skin must be >= 0 m (0 = automatic)");
  if (threads < 0) return Status::InvalidArgument("threads must be >= 0 (0 = OpenMP default)");
  if (sort_every < 0) return Status::InvalidArgument("sort_every must be >= 0 steps (0 = never)");
  for (int a = 0; a < 3; ++a) {
    const PeriodicAxis& p = periodic[a];
    if (p.on && !(std::isfinite(p.lo) && std::isfinite(p.hi) && p.hi > p.lo &&
                  std::isfinite(p.hi - p.lo)))
      return Status::InvalidArgument(std::string("periodic ") + "xyz"[a] +
                                     ": hi must exceed lo, both finite (and their difference)");
  }
  return Status::Ok();
}

Status Sink::Validate() const {
  const std::string where = "sink " + name + ": ";
  if (kind == Kind::kHalfSpace) {
    if (!point.allFinite() || !normal.allFinite())
      return Status::InvalidArgument(where + "point and normal must be finite");
    if (!(normal.norm() > 0)) return Status::InvalidArgument(where + "normal must not be zero");
  } else {
    if (!lo.allFinite() || !hi.allFinite())
      return Status::InvalidArgument(where + "lo and hi must be finite");
    for (int i = 0; i < 3; ++i)
      if (!(hi[i] > lo[i]))
        return Status::InvalidArgument(where + "hi must exceed lo along " +
                                       std::string(1, "xyz"[i]));
  }
  return Status::Ok();
}

Simulation::Simulation(const SimulationOptions& options)
    : engine_(std::make_unique<Engine>(options)) {}
Simulation::~Simulation() = default;

int Simulation::AddMaterial(const Material& m) { return engine_->materials.Add(m); }
void Simulation::SetInteraction(int a, int b, const InteractionProps& p) {
  engine_->materials.SetInteraction(a, b, p);
}
void Simulation::SetDefaultInteraction(const InteractionProps& p) {
  engine_->materials.SetDefaultInteraction(p);
}

Result<int> Simulation::AddTemplate(const ClumpTemplate& t, int material) {
  if (material < 0 || material >= engine_->materials.size())
    return Status::InvalidArgument("template " + t.name + ": material " +
                                   std::to_string(material) + " does not exist");
  const Material& m = engine_->materials.material(material);
  DEM_RETURN_IF_ERROR(m.Validate().WithPrefix("material " + m.name));
  auto prepared = PrepareClump(t, m.density);
  if (!prepared.ok()) return prepared.status();
  engine_->templates.push_back(std::move(*prepared));
  engine_->template_material.push_back(material);
  return static_cast<int>(engine_->templates.size()) - 1;
}

const PreparedClump& Simulation::prepared_template(int id) const {
  return engine_->templates[id];
}

Result<int> Simulation::AddScaledTemplate(int base, double scale) {
  Engine& e = *engine_;
  if (base < 0 || base >= static_cast<int>(e.templates.size()))
    return Status::InvalidArgument("AddScaledTemplate: template " + std::to_string(base) +
                                   " does not exist");
  if (!(scale > 0) || !std::isfinite(scale))
    return Status::InvalidArgument("AddScaledTemplate: scale must be finite and > 0");
  const PreparedClump& b = e.templates[base];
  const int root = b.base_template >= 0 ? b.base_template : base;
  PreparedClump p = ScalePreparedClump(b, scale);
  p.base_template = root;
  e.templates.push_back(std::move(p));
  e.template_material.push_back(e.template_material[base]);
  return static_cast<int>(e.templates.size()) - 1;
}

int Simulation::num_templates() const { return static_cast<int>(engine_->templates.size()); }

Result<int> Simulation::AddBody(const BodyInit& b) { return engine_->AddBody(b); }

namespace {

int AddWallWith(Engine& e, const std::string& name, int material,
                std::vector<WallPrimitive> prims) {
  Wall w;
  w.name = name;
  w.material = material;
  w.first_primitive = static_cast<int>(e.prims.size());
  w.num_primitives = static_cast<int>(prims.size());
  const int id = static_cast<int>(e.walls.size());
  for (auto& p : prims) {
    p.wall = id;
    for (int& nb : p.neighbor)
      if (nb >= 0) nb += w.first_primitive;
    e.prims.push_back(p);
  }
  e.walls.push_back(w);
  e.wall_offset.push_back({});
  e.wall_velocity.push_back({});
  e.wall_active.push_back(1);
  return id;
}

WallPrimitive Rect(Vec3 c, Vec3 hu, Vec3 hv) {
  WallPrimitive p;
  p.kind = PrimitiveKind::kRectangle;
  p.a = c;
  p.b = hu;
  p.c = hv;
  const Vec3 n = Cross(hu, hv);
  p.n = (1.0 / Norm(n)) * n;
  return p;
}

}  // namespace

int Simulation::AddPlane(const std::string& name, Vec3 point, Vec3 normal, int material) {
  WallPrimitive p;
  p.kind = PrimitiveKind::kPlane;
  p.a = point;
  p.n = (1.0 / Norm(normal)) * normal;
  return AddWallWith(*engine_, name, material, {p});
}

int Simulation::AddRectangle(const std::string& name, Vec3 center, Vec3 half_u, Vec3 half_v,
                             int material) {
  return AddWallWith(*engine_, name, material, {Rect(center, half_u, half_v)});
}

int Simulation::AddBox(const std::string& name, Vec3 lo, Vec3 hi, int material, bool open_top) {
  const Vec3 c = 0.5 * (lo + hi);
  const Vec3 h = 0.5 * (hi - lo);
  const Vec3 ex{h.x, 0, 0}, ey{0, h.y, 0}, ez{0, 0, h.z};
  std::vector<WallPrimitive> p = {
      Rect({lo.x, c.y, c.z}, ey, ez), Rect({hi.x, c.y, c.z}, ey, ez),
      Rect({c.x, lo.y, c.z}, ex, ez), Rect({c.x, hi.y, c.z}, ex, ez),
      Rect({c.x, c.y, lo.z}, ex, ey)};
  if (!open_top) p.push_back(Rect({c.x, c.y, hi.z}, ex, ey));
  return AddWallWith(*engine_, name, material, std::move(p));
}

int Simulation::AddMesh(const std::string& name, const TriangleMesh& mesh, int material) {
  return AddWallWith(*engine_, name, material, MeshToPrimitives(mesh, 0));
}

Status Simulation::SetWallMotion(int wall, const WallMotion& motion) {
  if (wall < 0 || wall >= static_cast<int>(engine_->walls.size()))
    return Status::InvalidArgument("wall " + std::to_string(wall) + " does not exist");
  DEM_RETURN_IF_ERROR(motion.Validate().WithPrefix("wall " + engine_->walls[wall].name));
  engine_->walls[wall].motion = motion;
  // Mid-run, the lists are rebuilt at the next step: a wall the new schedule brings back (a
  // later remove_at) is in no row and in no sphere's wall gap.
  if (engine_->initialized && !engine_->x_at_build.empty())
    engine_->x_at_build[0] = {std::numeric_limits<double>::infinity(), 0, 0};
  return Status::Ok();
}

Result<int> Simulation::AddSink(const Sink& sink) {
  DEM_RETURN_IF_ERROR(sink.Validate());
  engine_->sinks.push_back(sink);
  return static_cast<int>(engine_->sinks.size()) - 1;
}

int Simulation::FindWall(const std::string& name) const {
  for (size_t i = 0; i < engine_->walls.size(); ++i)
    if (engine_->walls[i].name == name) return static_cast<int>(i);
  return -1;
}

Status Simulation::TrackWallLoads(const std::vector<Vec3>& points) {
  Engine& e = *engine_;
  if (points.size() != e.walls.size())
    return Status::InvalidArgument("TrackWallLoads: " + std::to_string(points.size()) +
                                   " load points for " + std::to_string(e.walls.size()) +
                                   " walls");
  for (size_t w = 0; w < points.size(); ++w) {
    const Vec3 p = points[w];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return Status::InvalidArgument("wall " + e.walls[w].name + ": load point is not finite");
  }
  e.track_wall_loads = true;
  e.wall_load_point = points;
  e.wall_loads.assign(points.size(), WallLoad{});
  return Status::Ok();
}

const std::vector<WallLoad>& Simulation::wall_loads() const { return engine_->wall_loads; }

Status Simulation::SetLocalDamping(double alpha) {
  if (!(alpha >= 0 && alpha < 1))
    return Status::InvalidArgument("local damping " + std::to_string(alpha) +
                                   " is out of range [0, 1)");
  engine_->local_damping = alpha;
  return Status::Ok();
}

double Simulation::local_damping() const { return engine_->local_damping; }

Status Simulation::Initialize() { return engine_->Initialize(); }
void Simulation::Step() { engine_->Step(); }
void Simulation::Run(long steps) {
  for (long k = 0; k < steps; ++k) engine_->Step();
}
void Simulation::RequestContactStats(bool with_records) {
  engine_->stats_requested = true;
  engine_->records_requested = with_records;
}

std::vector<ContactRecord> Simulation::ContactRecords() const {
  std::vector<ContactRecord> all;
  if (!engine_->records_valid) return all;
  for (const auto& v : engine_->records) all.insert(all.end(), v.begin(), v.end());
  return all;
}
StepStats Simulation::Stats() const { return engine_->Stats(); }
double Simulation::time() const { return engine_->time; }
long Simulation::step() const { return engine_->step; }
double Simulation::time_step() const { return engine_->dt; }
double Simulation::rayleigh_time() const { return engine_->t_rayleigh; }
int Simulation::num_bodies() const { return static_cast<int>(engine_->bodies.size()); }
int Simulation::bodies_added() const { return engine_->next_body_id; }
int Simulation::num_spheres() const { return static_cast<int>(engine_->s.size()); }
int Simulation::num_contacts() const { return engine_->last_contacts; }
SimdLevel Simulation::simd_level() const { return engine_->simd; }
long Simulation::neighbor_builds() const { return engine_->builds; }
StepTimes Simulation::step_times() const { return engine_->times; }
Snapshot Simulation::TakeSnapshot() const { return engine_->TakeSnapshot(); }
const SimulationOptions& Simulation::options() const { return engine_->opt; }
const MaterialTable& Simulation::materials() const { return engine_->materials; }
const std::vector<Wall>& Simulation::walls() const { return engine_->walls; }
const std::vector<WallPrimitive>& Simulation::primitives() const { return engine_->prims; }
bool Simulation::wall_active(int wall) const { return engine_->wall_active[wall] != 0; }
const std::vector<Sink>& Simulation::sinks() const { return engine_->sinks; }
const std::vector<SinkCount>& Simulation::removed() const { return engine_->removed; }
Status Simulation::SaveCheckpoint(const std::string& path) const {
  return engine_->SaveCheckpoint(path);
}
Status Simulation::LoadCheckpoint(const std::string& path, bool bodies_added) {
  return engine_->LoadCheckpoint(path, bodies_added);
}

}  // namespace dem
