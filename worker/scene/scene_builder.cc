#include "worker/scene/scene_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "worker/engine/engine.h"
#include "model/limits.h"
#include "worker/engine/stl_reader.h"
#include "worker/scene/body_import.h"
#include "worker/scene/json_reader.h"

namespace dem::scene {
namespace {

// A terrain wall's grid and origin (the south-west node at the whole metre below the lowest
// elevation, unless the scene gives one).
Status ReadTerrain(const WallSpec& w, BuiltScene* built) {
  terrain::ReadOptions o;
  o.has_window = w.has_window;
  for (int k = 0; k < 4; ++k) o.window[k] = w.window[k];
  o.cell = w.terrain_cell;
  Result<terrain::Grid> g = terrain::ReadGrid(w.terrain_path, o, w.where);
  if (!g.ok()) return g.status();
  double zmin = INFINITY;
  for (double z : g->z)
    if (!std::isnan(z)) zmin = std::min(zmin, z);
  if (!std::isfinite(zmin))
    return Status::InvalidArgument(w.where + ": " + w.terrain_path + ": no node has data");
  built->terrain_origin = w.has_origin ? w.origin : Vec3{g->x0, g->y0, std::floor(zmin)};
  built->terrain = std::make_shared<const terrain::Grid>(std::move(*g));
  return Status::Ok();
}

// Adds the wall's geometry; returns its engine id.
Result<int> AddWallGeometry(const WallSpec& w, int material, Simulation* sim,
                            BuiltScene* built) {
  switch (w.type) {
    case WallType::kTerrain: {
      DEM_RETURN_IF_ERROR(ReadTerrain(w, built));
      const TriangleMesh mesh = terrain::GridMesh(*built->terrain, built->terrain_origin);
      if (mesh.triangles.empty())
        return Status::InvalidArgument(w.where + ": no cell of the grid has data at its four "
                                       "corners");
      return sim->AddMesh(w.name, mesh, material);
    }
    case WallType::kPlane:
      return sim->AddPlane(w.name, w.point, w.normal, material);
    case WallType::kRectangle:
      return sim->AddRectangle(w.name, w.center, w.half_u, w.half_v, material);
    case WallType::kBox:
      return sim->AddBox(w.name, w.lo, w.hi, material, w.open_top);
    case WallType::kMesh: {
      Result<TriangleMesh> mesh = ReadStl(w.stl_path, w.scale);
      if (!mesh.ok()) return mesh.status().WithPrefix(w.where);
      for (Vec3& v : mesh->vertices) v += w.translate;
      return sim->AddMesh(w.name, *mesh, material);
    }
  }
  return Status::Internal("unknown wall type");
}

// The default load point of wall `w`: the centre of the box around its primitives' corners (a
// plane: its point).
Vec3 DefaultLoadPoint(const Simulation& sim, int w) {
  const Wall& wall = sim.walls()[w];
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  auto take = [&](Vec3 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  };
  for (int k = wall.first_primitive; k < wall.first_primitive + wall.num_primitives; ++k) {
    const WallPrimitive& p = sim.primitives()[k];
    switch (p.kind) {
      case PrimitiveKind::kPlane:
        take(p.a);
        break;
      case PrimitiveKind::kRectangle:
        for (double su : {-1.0, 1.0})
          for (double sv : {-1.0, 1.0}) take(p.a + su * p.b + sv * p.c);
        break;
      case PrimitiveKind::kTriangle:
        take(p.a), take(p.b), take(p.c);
        break;
    }
  }
  if (!(lo.x <= hi.x)) return {};
  return 0.5 * (lo + hi);
}

// A wall that holds still at the schedule's t = 0 offset (used while settling).
WallMotion HeldAtStart(const WallMotion& m) {
  WallMotion held;
  if (!m.keyframes.empty()) held.keyframes.push_back({0.0, m.OffsetAt(0.0)});
  return held;
}

// Half size for drawing planes: the largest extent of the insertion regions and finite walls.
double PlaneHalfSize(const Scene& scene) {
  if (scene.outputs.plane_half_size > 0) return scene.outputs.plane_half_size;
  double size = 0;
  for (const InsertionBlock& b : scene.insertion) size = std::max(size, (b.hi - b.lo).maxCoeff());
  for (const WallSpec& w : scene.walls) {
    if (w.type == WallType::kBox)
      size = std::max({size, w.hi.x - w.lo.x, w.hi.y - w.lo.y, w.hi.z - w.lo.z});
    if (w.type == WallType::kRectangle)
      size = std::max({size, 2 * Norm(w.half_u), 2 * Norm(w.half_v)});
  }
  return size > 0 ? size : 1.0;
}

// A figure for a message, to three digits ("1.2e+07").
std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The engine's templates of the scene's: scene.templates[i] is engine template
// template_ids[i]; a scaled copy (a size class, an imported body's scale) is added once.
class TemplateTable {
 public:
  TemplateTable(Simulation& sim, std::vector<int> ids) : sim_(sim), ids_(std::move(ids)) {}
  Result<int> Of(int index, double scale) {
    if (scale == 1.0) return ids_[index];
    const auto key = std::make_pair(index, scale);
    if (auto it = scaled_.find(key); it != scaled_.end()) return it->second;
    Result<int> id = sim_.AddScaledTemplate(ids_[index], scale);
    if (id.ok()) scaled_[key] = *id;
    return id;
  }
  const std::vector<int>& ids() const { return ids_; }

 private:
  Simulation& sim_;
  std::vector<int> ids_;
  std::map<std::pair<int, double>, int> scaled_;
};


// What the scene implies, refused before a body is placed: the spheres its insertion blocks
// ask for (a block's count, or its mass over each template's) and the sphere-steps of its
// stages at the engine's step (the Rayleigh time of the smallest sphere, or the scene's own).
// A hostile or mistaken scene (a million 10,000-sphere clumps) ran the worker out of memory.
Status CheckSceneSize(const Scene& scene, const Simulation& sim,
                      const std::vector<int>& template_ids,
                      const std::vector<std::vector<BodyInit>>& imported) {
  double spheres = 0, t_min = std::numeric_limits<double>::infinity();
  // Imported bodies: each engine template they use (scaled ones included) and its material.
  std::set<std::pair<int, int>> used;
  for (const std::vector<BodyInit>& block : imported) {
    for (const BodyInit& body : block) {
      spheres += static_cast<double>(sim.prepared_template(body.template_id).radii.size());
      used.insert({body.template_id, body.material});
    }
  }
  for (const std::pair<int, int>& key : used) {
    const Material& m = scene.materials[key.second >= 0 ? key.second : 0];
    for (double r : sim.prepared_template(key.first).radii)
      t_min = std::min(t_min, RayleighTime(r, m.density, m.shear_modulus, m.poisson_ratio));
  }
  for (const InsertionBlock& b : scene.insertion) {
    for (const InsertionComponent& c : b.components) {
      const int ti = scene.FindTemplate(c.template_name);
      const PreparedClump& pc = sim.prepared_template(template_ids[ti]);
      // With a size distribution, as if every body were of its smallest size: the most bodies
      // a mass can ask for, and the smallest sphere's step.
      const double s = scene.templates[ti].size.MinScale(EquivalentDiameter(pc));
      const double n = b.count > 0 ? static_cast<double>(b.count)
                                   : c.mass_fraction * b.mass / (pc.props.mass * s * s * s);
      spheres += n * static_cast<double>(pc.radii.size());
      const int mi = scene.FindMaterial(scene.templates[ti].material);
      const Material& m = scene.materials[mi >= 0 ? mi : 0];
      for (double r : pc.radii)
        t_min = std::min(t_min, RayleighTime(s * r, m.density, m.shear_modulus, m.poisson_ratio));
    }
  }
  // Factories: all they can insert by the end of the run (or their own end), each body at
  // its smallest size.
  const double run_end = std::isfinite(scene.run.time) ? scene.run.time : scene.run.max_time;
  for (const Factory& f : scene.factories) {
    const double span = std::max(0.0, std::min(f.end, run_end) - f.start);
    for (const InsertionComponent& c : f.components) {
      const int ti = scene.FindTemplate(c.template_name);
      const PreparedClump& pc = sim.prepared_template(template_ids[ti]);
      const double s = scene.templates[ti].size.MinScale(EquivalentDiameter(pc));
      const double n = f.rate > 0 ? f.rate * (span + f.interval)
                                  : c.mass_fraction * f.mass_rate * (span + f.interval) /
                                        (pc.props.mass * s * s * s);
      spheres += n * static_cast<double>(pc.radii.size());
      const int mi = scene.FindMaterial(scene.templates[ti].material);
      const Material& m = scene.materials[mi >= 0 ? mi : 0];
      for (double r : pc.radii)
        t_min = std::min(t_min, RayleighTime(s * r, m.density, m.shear_modulus, m.poisson_ratio));
    }
  }
  if (!(spheres <= kMaxSpheres))
    return Status::InvalidArgument(
        scene.source + ": insertion: the blocks ask for " + Short(spheres) +
        " spheres (about " + Short(std::round(spheres * kBytesPerSphere / 1e9)) +
        " GB of memory); at most " + Short(kMaxSpheres));
  const double dt = scene.options.time_step > 0 ? scene.options.time_step
                                                : scene.options.rayleigh_fraction * t_min;
  const double run = std::isfinite(scene.run.time) ? scene.run.time : scene.run.max_time;
  const double total = (scene.settle.enabled ? scene.settle.max_time : 0.0) + run;
  const double sphere_steps = spheres * total / dt;
  if (dt > 0 && !(sphere_steps <= kMaxSphereSteps))
    return Status::InvalidArgument(
        scene.source + ": stages: " + Short(total) + " s at a step of " +
        Short(dt) + " s with " + Short(spheres) + " spheres need up to " +
        Short(sphere_steps) + " sphere-steps; at most " + Short(kMaxSphereSteps));
  return Status::Ok();
}

// "scene.json: insertion[1] (fill)", or without the name when it is the default one.
std::string BlockName(const Scene& scene, size_t i) {
  const InsertionBlock& b = scene.insertion[i];
  if (b.name == "insertion[" + std::to_string(i) + "]") return scene.source + ": " + b.name;
  return scene.source + ": insertion[" + std::to_string(i) + "] (" + b.name + ")";
}

// A release block's polygon (CRS) and insertion height over the terrain, m.
struct Release {
  terrain::Ring ring;
  double height = 0;
};

// A release block of `scene` resolved on the terrain: its mass (the solid volume over the
// blocks' mix of densities) and the box around its column (engine frame), into *b.
Status ResolveRelease(const Scene& scene, size_t i, const BuiltScene& built, InsertionBlock* b,
                      Release* rel) {
  const std::string where = scene.source + ": insertion[" + std::to_string(i) + "].release";
  const terrain::Grid& g = *built.terrain;
  Result<terrain::Ring> ring = terrain::ReadPolygon(b->release_polygon, g.crs_wkt, where + ".polygon");
  if (!ring.ok()) return ring.status();
  rel->ring = std::move(*ring);
  const double area = terrain::RingArea(rel->ring);
  const double bulk = b->release_volume > 0 ? b->release_volume : area * b->release_depth;
  const double depth = bulk / area;
  rel->height = b->release_insert_height > 0 ? b->release_insert_height : 3 * depth;
  double per_kg = 0;  // m^3 of solid per kg of the mix
  for (const InsertionComponent& c : b->components) {
    const int mi = scene.FindMaterial(scene.templates[scene.FindTemplate(c.template_name)].material);
    per_kg += c.mass_fraction / scene.materials[mi >= 0 ? mi : 0].density;
  }
  b->mass = b->release_solid_fraction * bulk / per_kg;
  b->count = 0;
  // The column's box: the polygon's, from the lowest terrain under it to the highest plus the
  // insertion height.
  const Vec3 o = built.terrain_origin;
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (const auto& p : rel->ring) {
    x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
  }
  double zlo = INFINITY, zhi = -INFINITY;
  const int n = 64;
  for (int a = 0; a <= n; ++a)
    for (int c = 0; c <= n; ++c) {
      const double x = x0 + (x1 - x0) * a / n, y = y0 + (y1 - y0) * c / n;
      if (!terrain::InsideRing(rel->ring, x, y) && a % n != 0 && c % n != 0) continue;
      const double h = g.Height(x, y);
      if (std::isnan(h)) continue;
      zlo = std::min(zlo, h), zhi = std::max(zhi, h);
    }
  for (int j = 0; j < g.ny; ++j)  // the nodes under the polygon (a sample can miss a peak)
    for (int k = 0; k < g.nx; ++k) {
      const double x = g.x0 + k * g.dx, y = g.y0 + j * g.dy;
      if (!terrain::InsideRing(rel->ring, x, y) || std::isnan(g.At(k, j))) continue;
      zlo = std::min(zlo, g.At(k, j)), zhi = std::max(zhi, g.At(k, j));
    }
  if (!(zlo <= zhi))
    return Status::InvalidArgument(where + ".polygon: the polygon does not lie on the terrain "
                                   "(no elevation under it)");
  b->lo = Eigen::Vector3d(x0 - o.x, y0 - o.y, zlo - o.z);
  b->hi = Eigen::Vector3d(x1 - o.x, y1 - o.y, zhi - o.z + rel->height);
  b->origin = Eigen::Vector3d::Zero();
  b->frame = Eigen::Quaterniond::Identity();
  return Status::Ok();
}

// Places the blocks in order: imported ones as read (obstacles to the blocks after them), the
// others at random or on a lattice clear of everything before them.
Status InsertBodies(const Scene& scene, TemplateTable& table,
                    std::vector<std::vector<BodyInit>> imported,
                    const std::vector<Release>& releases,
                    const std::function<bool()>& cancelled, BuiltScene* built) {
  const std::vector<int>& template_ids = table.ids();
  Simulation& sim = *built->sim;
  // Wall primitives where they stand at t = 0 of the run (and all through settling).
  std::vector<WallPrimitive> prims = sim.primitives();
  for (WallPrimitive& p : prims) {
    const Vec3 d = sim.walls()[p.wall].motion.OffsetAt(0.0);
    p.a += d;
    if (p.kind == PrimitiveKind::kTriangle) {
      p.b += d;
      p.c += d;
    }
  }
  double max_radius = 0;
  for (const std::vector<BodyInit>& block : imported)
    for (const BodyInit& body : block)
      max_radius = std::max(max_radius, sim.prepared_template(body.template_id).bounding_radius);
  // A size distribution's classes, per block and component, drawn before anything is placed
  // (the placer's cells must hold the largest body).
  std::vector<std::vector<std::vector<SizeClass>>> classes(scene.insertion.size());
  for (size_t i = 0; i < scene.insertion.size(); ++i) {
    const InsertionBlock& b = scene.insertion[i];
    classes[i].resize(b.components.size());
    for (size_t k = 0; k < b.components.size(); ++k) {
      const InsertionComponent& c = b.components[k];
      const int ti = scene.FindTemplate(c.template_name);
      const PreparedClump& pc = sim.prepared_template(template_ids[ti]);
      double largest = 1.0;
      if (scene.templates[ti].size.enabled()) {
        Result<std::vector<SizeClass>> drawn = DrawSizes(
            scene.templates[ti].size, pc.props.mass, EquivalentDiameter(pc), b.count,
            c.mass_fraction * b.mass, b.seed ^ (0x9E3779B97F4A7C15ull * (k + 1)), 1e8);
        if (!drawn.ok()) return drawn.status().WithPrefix(BlockName(scene, i));
        classes[i][k] = std::move(*drawn);
        if (!classes[i][k].empty()) largest = classes[i][k].back().scale;
      }
      max_radius = std::max(max_radius, largest * pc.bounding_radius + b.min_gap);
    }
  }
  BodyPlacer placer(std::move(prims), max_radius);
  placer.SetPeriodic(scene.options.periodic_box());
  std::vector<BodyInit> bodies;
  for (size_t i = 0; i < scene.insertion.size(); ++i) {
    const InsertionBlock& b = scene.insertion[i];
    if (b.imported()) {
      PlacementReport report;
      for (const BodyInit& body : imported[i]) {
        const PreparedClump& pc = sim.prepared_template(body.template_id);
        placer.AddObstacle(body.position, pc.bounding_radius);
        report.mass += pc.props.mass;
      }
      report.bodies = static_cast<long>(imported[i].size());
      bodies.insert(bodies.end(), imported[i].begin(), imported[i].end());
      imported[i] = {};
      built->insertion.push_back(report);
      continue;
    }
    PlacementRequest req;
    req.name = BlockName(scene, i);
    for (size_t k = 0; k < b.components.size(); ++k) {
      const InsertionComponent& c = b.components[k];
      const int ti = scene.FindTemplate(c.template_name);
      const int material = scene.FindMaterial(scene.templates[ti].material);
      if (!scene.templates[ti].size.enabled()) {
        const int t = template_ids[ti];
        req.shapes.push_back({&sim.prepared_template(t), t, material, c.group, c.mass_fraction});
        continue;
      }
      for (const SizeClass& sc : classes[i][k]) {
        Result<int> t = table.Of(ti, sc.scale);
        if (!t.ok()) return t.status().WithPrefix(BlockName(scene, i));
        req.shapes.push_back({nullptr, *t, material, c.group, 0.0, sc.count});
      }
    }
    // Pointers last: adding scaled templates may have moved the engine's template list.
    for (PlacementShape& sh : req.shapes) sh.clump = &sim.prepared_template(sh.template_id);
    req.count = b.count;
    req.mass = b.mass;
    req.lo = b.lo;
    req.hi = b.hi;
    req.origin = b.origin;
    req.frame = b.frame;
    req.seed = b.seed;
    req.velocity = b.velocity;
    req.min_gap = b.min_gap;
    req.max_attempts = b.max_attempts;
    req.random_orientation = b.random_orientation;
    req.lattice = b.lattice;
    req.cancelled = cancelled;
    if (b.release()) {
      // Over the polygon, from the terrain's surface up to the release's insertion height.
      const Release& rel = releases[i];
      const terrain::Grid* g = built->terrain.get();
      const Vec3 o = built->terrain_origin;
      req.inside = [&rel, g, o](const Eigen::Vector3d& x, double r) {
        const double cx = x.x() + o.x, cy = x.y() + o.y;
        if (!terrain::InsideRing(rel.ring, cx, cy)) return false;
        const double h = g->Height(cx, cy) - o.z;
        return x.z() - r >= h && x.z() + r <= h + rel.height;
      };
    }
    PlacementReport report;
    DEM_RETURN_IF_ERROR(placer.Place(req, &bodies, &report));
    built->insertion.push_back(report);
  }
  std::set<int> groups;
  for (const BodyInit& body : bodies) {
    Result<int> id = sim.AddBody(body);
    if (!id.ok()) return id.status().WithPrefix(scene.source + ": insertion");
    groups.insert(body.group);
  }
  built->groups.assign(groups.begin(), groups.end());
  return Status::Ok();
}

}  // namespace

Result<BuiltScene> BuildSimulation(const Scene& scene, const BuildOptions& options,
                                   const std::function<bool()>& cancelled) {
  SimulationOptions so = scene.options;
  if (options.threads >= 0) so.threads = options.threads;
  // With factories the step and the skin cannot wait for the bodies (there may be none at the
  // start): both follow from the smallest sphere any template can give, its smallest size
  // included (a volume-equivalent diameter's scale is taken from the spheres' own bound).
  if (!scene.factories.empty() && (so.time_step == 0 || so.skin == 0)) {
    double t_min = INFINITY, r_min = INFINITY;
    for (const TemplateSpec& t : scene.templates) {
      const int mi = scene.FindMaterial(t.material);
      const Material& m = scene.materials[mi >= 0 ? mi : 0];
      double smallest = INFINITY, volume = 0;
      for (const SphereSpec& sp : t.shape.spheres) {
        smallest = std::min(smallest, sp.radius);
        volume += 4.0 / 3.0 * 3.14159265358979323846 * sp.radius * sp.radius * sp.radius;
      }
      // The union's volume is at most the spheres' sum: its diameter bound gives the least scale.
      const double scale = t.size.MinScale(std::cbrt(6.0 * volume / 3.14159265358979323846));
      r_min = std::min(r_min, scale * smallest);
      t_min = std::min(t_min, RayleighTime(scale * smallest, m.density, m.shear_modulus,
                                           m.poisson_ratio));
    }
    if (so.time_step == 0) so.time_step = so.rayleigh_fraction * t_min;
    if (so.skin == 0) so.skin = 0.5 * r_min;
  }
  BuiltScene built;
  built.sim = std::make_unique<Simulation>(so);
  Simulation& sim = *built.sim;

  for (const Material& m : scene.materials) sim.AddMaterial(m);
  sim.SetDefaultInteraction(scene.default_interaction);
  for (const InteractionSpec& i : scene.interactions)
    sim.SetInteraction(scene.FindMaterial(i.material_a), scene.FindMaterial(i.material_b), i.props);

  std::vector<int> template_ids;
  for (size_t i = 0; i < scene.templates.size(); ++i) {
    const TemplateSpec& t = scene.templates[i];
    Result<int> id = sim.AddTemplate(t.shape, scene.FindMaterial(t.material));
    if (!id.ok()) {
      return id.status().WithPrefix(scene.source + ": templates[" + std::to_string(i) + "] (" +
                                    t.shape.name + ")");
    }
    template_ids.push_back(*id);
  }

  for (const WallSpec& w : scene.walls) {
    Result<int> id = AddWallGeometry(w, scene.FindMaterial(w.material), &sim, &built);
    if (!id.ok()) return id.status();
    const WallMotion motion = scene.settle.enabled ? HeldAtStart(w.motion) : w.motion;
    DEM_RETURN_IF_ERROR(sim.SetWallMotion(*id, motion).WithPrefix(w.where));
    built.wall_ids.push_back(*id);
    built.run_motions.push_back(w.motion);
  }

  if (scene.outputs.wall_loads && !scene.walls.empty()) {
    std::vector<Vec3> points(sim.walls().size());
    for (size_t i = 0; i < scene.walls.size(); ++i) {
      const int id = built.wall_ids[i];
      points[id] = scene.walls[i].has_load_point ? scene.walls[i].load_point
                                                 : DefaultLoadPoint(sim, id);
    }
    DEM_RETURN_IF_ERROR(sim.TrackWallLoads(points).WithPrefix(scene.source));
    built.load_points = points;
  }

  for (size_t i = 0; i < scene.sinks.size(); ++i) {
    Result<int> id = sim.AddSink(scene.sinks[i]);
    if (!id.ok()) return id.status().WithPrefix(scene.source + ": sinks[" + std::to_string(i) + "]");
  }
  for (size_t i = 0; i < scene.templates.size(); ++i) {
    const int mi = scene.FindMaterial(scene.templates[i].material);
    if (static_cast<int>(built.template_density.size()) <= template_ids[i])
      built.template_density.resize(template_ids[i] + 1, 0.0);
    built.template_density[template_ids[i]] = scene.materials[mi >= 0 ? mi : 0].density;
  }
  // Releases: their polygons read, their mass and region worked out (the size check counts them).
  Scene resolved_scene;
  std::vector<Release> releases(scene.insertion.size());
  const Scene* effective = &scene;
  for (size_t i = 0; i < scene.insertion.size(); ++i) {
    if (!scene.insertion[i].release()) continue;
    if (effective == &scene) {
      resolved_scene = scene;
      effective = &resolved_scene;
    }
    DEM_RETURN_IF_ERROR(ResolveRelease(scene, i, built, &resolved_scene.insertion[i],
                                       &releases[i]));
  }
  const Scene& sc = *effective;
  // Imported blocks are read before anything is placed: their bodies count in the size check.
  TemplateTable table(sim, template_ids);
  const TemplateOf template_of = [&](int index, double scale) { return table.Of(index, scale); };
  std::vector<std::vector<BodyInit>> imported(scene.insertion.size());
  for (size_t i = 0; i < scene.insertion.size(); ++i) {
    if (!scene.insertion[i].imported()) continue;
    Result<std::vector<BodyInit>> read =
        ImportBodies(scene, scene.insertion[i], BlockName(scene, i), template_of, sim);
    if (!read.ok()) return read.status();
    imported[i] = std::move(*read);
  }
  DEM_RETURN_IF_ERROR(CheckSceneSize(sc, sim, template_ids, imported));
  DEM_RETURN_IF_ERROR(InsertBodies(sc, table, std::move(imported), releases, cancelled, &built));
  // Groups the factories will insert have their columns from the start.
  std::set<int> groups(built.groups.begin(), built.groups.end());
  for (const Factory& f : scene.factories)
    for (const InsertionComponent& c : f.components) groups.insert(c.group);
  built.groups.assign(groups.begin(), groups.end());
  DEM_RETURN_IF_ERROR(sim.Initialize().WithPrefix(scene.source));
  built.plane_half_size = PlaneHalfSize(scene);
  return built;
}

}  // namespace dem::scene
