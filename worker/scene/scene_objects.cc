// Scene parsing: walls (with their motion) and insertion blocks.
#include <cmath>
#include <string>
#include <vector>

#include "worker/scene/json_reader.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_parse.h"

namespace dem::scene {
namespace {

Vec3 ToVec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Status ReadVec3(const ObjectReader& r, std::string_view key, bool required, Vec3* out,
                const NumberRange& range = NumberRange::Any("m")) {
  Eigen::Vector3d v(out->x, out->y, out->z);
  DEM_RETURN_IF_ERROR(required ? r.RequiredVector3(key, &v, range) : r.Vector3(key, &v, range));
  *out = ToVec3(v);
  return Status::Ok();
}

Status NonZero(const ObjectReader& r, std::string_view key, Vec3 v) {
  if (Norm2(v) > 0) return Status::Ok();
  return r.Get(key)->Error("must be a non-zero vector");
}

Status ParseMotion(const JsonNode& node, WallMotion* m) {
  DEM_SCENE_OPEN(r, node, {"keyframes", "remove_at"});
  DEM_RETURN_IF_ERROR(r.Number("remove_at", NumberRange::NonNegative("s"), &m->remove_at));
  if (std::optional<JsonNode> n = r.Get("keyframes")) {
    DEM_SCENE_ASSIGN(std::vector<JsonNode> items, n->Array(1));
    for (const JsonNode& item : items) {
      DEM_SCENE_OPEN(k, item, {"time", "offset"});
      WallKeyframe kf;
      DEM_RETURN_IF_ERROR(k.RequiredNumber("time", NumberRange::NonNegative("s"), &kf.time));
      DEM_RETURN_IF_ERROR(ReadVec3(k, "offset", true, &kf.offset));
      if (!m->keyframes.empty() && !(kf.time > m->keyframes.back().time)) {
        return k.Get("time")->Error("keyframe times must increase: " + FormatNumber(kf.time) +
                                    " s follows " + FormatNumber(m->keyframes.back().time) + " s");
      }
      m->keyframes.push_back(kf);
    }
  }
  return Status::Ok();
}

Status ParseWall(const JsonNode& node, const Scene& scene, int index, WallSpec* w) {
  if (!node.value().is_object()) return ObjectReader::Open(node, {}).status();
  const Json* type = node.value().Find("type");
  if (type == nullptr || !type->is_string()) {
    return node.Error("\"type\" is required: one of \"plane\", \"rectangle\", \"box\", \"mesh\", "
                      "\"terrain\"");
  }
  std::vector<std::string_view> keys = {"name", "type", "material", "motion", "load_point"};
  const std::string& t = type->string();
  if (t == "plane") {
    w->type = WallType::kPlane;
    keys.insert(keys.end(), {"point", "normal"});
  } else if (t == "rectangle") {
    w->type = WallType::kRectangle;
    keys.insert(keys.end(), {"center", "half_u", "half_v"});
  } else if (t == "box") {
    w->type = WallType::kBox;
    keys.insert(keys.end(), {"lo", "hi", "open_top"});
  } else if (t == "mesh") {
    w->type = WallType::kMesh;
    keys.insert(keys.end(), {"stl", "scale", "translate"});
  } else if (t == "terrain") {
    w->type = WallType::kTerrain;
    keys = {"name", "type", "material", "load_point", "file", "window", "cell", "origin"};
  } else {
    return node.Member(*type, "type")
        .Error("unknown wall type \"" + t + "\" (allowed: plane, rectangle, box, mesh, terrain)");
  }
  DEM_SCENE_OPEN(r, node, keys);
  w->name = "wall_" + std::to_string(index);
  DEM_RETURN_IF_ERROR(r.String("name", &w->name));
  DEM_RETURN_IF_ERROR(CheckName(r, "name"));
  DEM_RETURN_IF_ERROR(ParseMaterialRef(r, scene, &w->material));
  w->where = node.source() + ": " + node.path();
  switch (w->type) {
    case WallType::kPlane: {
      DEM_RETURN_IF_ERROR(ReadVec3(r, "point", false, &w->point));
      DEM_RETURN_IF_ERROR(ReadVec3(r, "normal", true, &w->normal, NumberRange::Any()));
      DEM_RETURN_IF_ERROR(NonZero(r, "normal", w->normal));
      w->normal = (1.0 / Norm(w->normal)) * w->normal;
      break;
    }
    case WallType::kRectangle: {
      DEM_RETURN_IF_ERROR(ReadVec3(r, "center", true, &w->center));
      DEM_RETURN_IF_ERROR(ReadVec3(r, "half_u", true, &w->half_u));
      DEM_RETURN_IF_ERROR(NonZero(r, "half_u", w->half_u));
      DEM_RETURN_IF_ERROR(ReadVec3(r, "half_v", true, &w->half_v));
      DEM_RETURN_IF_ERROR(NonZero(r, "half_v", w->half_v));
      if (std::abs(Dot(w->half_u, w->half_v)) > 1e-9 * Norm(w->half_u) * Norm(w->half_v))
        return r.Get("half_v")->Error("must be perpendicular to half_u");
      break;
    }
    case WallType::kBox: {
      DEM_RETURN_IF_ERROR(ReadVec3(r, "lo", true, &w->lo));
      DEM_RETURN_IF_ERROR(ReadVec3(r, "hi", true, &w->hi));
      DEM_RETURN_IF_ERROR(r.Bool("open_top", &w->open_top));
      const double lo[3] = {w->lo.x, w->lo.y, w->lo.z}, hi[3] = {w->hi.x, w->hi.y, w->hi.z};
      for (int i = 0; i < 3; ++i) {
        if (!(hi[i] > lo[i])) {
          return r.Get("hi")->Element(i).Error("must be > lo[" + std::to_string(i) + "] (" +
                                               FormatNumber(lo[i]) + " m), got " +
                                               FormatNumber(hi[i]));
        }
      }
      break;
    }
    case WallType::kMesh: {
      DEM_RETURN_IF_ERROR(r.RequiredString("stl", &w->stl_path));
      DEM_RETURN_IF_ERROR(CheckName(r, "stl"));
      if (w->stl_path.front() != '/') w->stl_path = scene.base_dir + w->stl_path;
      w->where += ".stl";
      DEM_RETURN_IF_ERROR(r.Number("scale", NumberRange::Positive(), &w->scale));
      DEM_RETURN_IF_ERROR(ReadVec3(r, "translate", false, &w->translate));
      break;
    }
    case WallType::kTerrain: {
      for (const WallSpec& other : scene.walls)
        if (other.type == WallType::kTerrain)
          return node.Error("a scene has one terrain wall; \"" + other.name + "\" is one");
      DEM_RETURN_IF_ERROR(r.RequiredString("file", &w->terrain_path));
      DEM_RETURN_IF_ERROR(CheckName(r, "file"));
      if (w->terrain_path.front() != '/') w->terrain_path = scene.base_dir + w->terrain_path;
      w->where += ".file";
      if (std::optional<JsonNode> n = r.Get("window")) {
        DEM_SCENE_ASSIGN(std::vector<JsonNode> v, n->Array(4));
        if (v.size() != 4) return n->Error("must be [xmin, ymin, xmax, ymax] (4 numbers, m)");
        for (int k = 0; k < 4; ++k) {
          DEM_SCENE_ASSIGN(w->window[k], v[k].Number(NumberRange::Any("m")));
        }
        if (!(w->window[2] > w->window[0]) || !(w->window[3] > w->window[1]))
          return n->Error("[xmin, ymin, xmax, ymax] needs xmax > xmin and ymax > ymin");
        w->has_window = true;
      }
      DEM_RETURN_IF_ERROR(r.Number("cell", NumberRange::Positive("m"), &w->terrain_cell));
      w->has_origin = r.Has("origin");
      DEM_RETURN_IF_ERROR(ReadVec3(r, "origin", false, &w->origin));
      break;
    }
  }
  if (std::optional<JsonNode> n = r.Get("motion")) DEM_RETURN_IF_ERROR(ParseMotion(*n, &w->motion));
  w->has_load_point = r.Has("load_point");
  DEM_RETURN_IF_ERROR(ReadVec3(r, "load_point", false, &w->load_point));
  return Status::Ok();
}

Status ParseComponents(const ObjectReader& r, const Scene& scene, int group, InsertionBlock* b) {
  if (r.Has("template") == r.Has("templates")) {
    return r.node().Error(
        "give exactly one of \"template\": \"name\" or \"templates\": "
        "[{\"template\": \"name\", \"mass_fraction\": f}, ...]");
  }
  auto check_template = [&](const JsonNode& n, const std::string& name) -> Status {
    if (scene.FindTemplate(name) >= 0) return Status::Ok();
    std::string list;
    for (const TemplateSpec& t : scene.templates) list += (list.empty() ? "" : ", ") + t.shape.name;
    return n.Error("unknown template \"" + name + "\" (defined: " + list + ")");
  };
  if (std::optional<JsonNode> n = r.Get("template")) {
    InsertionComponent c;
    c.group = group;
    DEM_SCENE_ASSIGN(c.template_name, n->String());
    DEM_RETURN_IF_ERROR(check_template(*n, c.template_name));
    b->components.push_back(c);
    return Status::Ok();
  }
  const JsonNode list = *r.Get("templates");
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, list.Array(1));
  double sum = 0;
  for (const JsonNode& item : items) {
    DEM_SCENE_OPEN(c, item, {"template", "mass_fraction", "group"});
    InsertionComponent comp;
    comp.group = group;
    DEM_SCENE_ASSIGN(JsonNode name, c.Require("template"));
    DEM_SCENE_ASSIGN(comp.template_name, name.String());
    DEM_RETURN_IF_ERROR(check_template(name, comp.template_name));
    DEM_RETURN_IF_ERROR(c.RequiredNumber("mass_fraction", NumberRange::Interval(0, false, 1, true),
                                         &comp.mass_fraction));
    DEM_RETURN_IF_ERROR(c.Integer("group", 0, 1000, &comp.group));
    sum += comp.mass_fraction;
    b->components.push_back(comp);
  }
  if (std::abs(sum - 1.0) > 1e-6)
    return list.Error("mass_fraction values must sum to 1, got " + FormatNumber(sum));
  return Status::Ok();
}

// A block of bodies read from a CSV file (docs/scene-format.md, "Imported bodies").
Status ParseImportedBlock(const JsonNode& node, const Scene& scene, int index,
                          InsertionBlock* b) {
  DEM_SCENE_OPEN(r, node, {"name", "file", "translate", "group", "keep_velocities"});
  b->name = "insertion[" + std::to_string(index) + "]";
  DEM_RETURN_IF_ERROR(r.String("name", &b->name));
  DEM_RETURN_IF_ERROR(CheckName(r, "name"));
  DEM_RETURN_IF_ERROR(r.RequiredString("file", &b->file));
  DEM_RETURN_IF_ERROR(CheckName(r, "file"));
  if (b->file.front() != '/') b->file = scene.base_dir + b->file;
  DEM_RETURN_IF_ERROR(r.Vector3("translate", &b->translate, NumberRange::Any("m")));
  b->group_set = r.Has("group");
  DEM_RETURN_IF_ERROR(r.Integer("group", 0, 1000, &b->group));
  return r.Bool("keep_velocities", &b->keep_velocities);
}

// A block's "release": a polygon on the terrain filled to a depth or a volume.
Status ParseRelease(const JsonNode& node, const Scene& scene, InsertionBlock* b) {
  if (scene.FindTerrain() < 0)
    return node.Error("a release lies on the terrain: the scene needs a \"terrain\" wall "
                      "(given before the insertion blocks)");
  DEM_SCENE_OPEN(r, node, {"polygon", "depth", "volume", "solid_fraction", "insert_height"});
  DEM_RETURN_IF_ERROR(r.RequiredString("polygon", &b->release_polygon));
  DEM_RETURN_IF_ERROR(CheckName(r, "polygon"));
  if (b->release_polygon.front() != '/') b->release_polygon = scene.base_dir + b->release_polygon;
  if (r.Has("depth") == r.Has("volume"))
    return node.Error("give exactly one of \"depth\" (m, the settled release's thickness) or "
                      "\"volume\" (m^3, its bulk volume)");
  DEM_RETURN_IF_ERROR(r.Number("depth", NumberRange::Positive("m"), &b->release_depth));
  DEM_RETURN_IF_ERROR(r.Number("volume", NumberRange::Positive("m^3"), &b->release_volume));
  DEM_RETURN_IF_ERROR(r.Number("solid_fraction", NumberRange::Interval(0, false, 1, false),
                               &b->release_solid_fraction));
  return r.Number("insert_height", NumberRange::Positive("m"), &b->release_insert_height);
}

Status ParseBlock(const JsonNode& node, const Scene& scene, int index, InsertionBlock* b) {
  if (node.value().is_object() && node.value().Find("file") != nullptr)
    return ParseImportedBlock(node, scene, index, b);
  DEM_SCENE_OPEN(r, node,
                 {"name", "template", "templates", "count", "mass", "region", "seed", "group",
                  "velocity", "min_gap", "max_attempts", "random_orientation", "packing",
                  "release"});
  b->name = "insertion[" + std::to_string(index) + "]";
  DEM_RETURN_IF_ERROR(r.String("name", &b->name));
  DEM_RETURN_IF_ERROR(CheckName(r, "name"));
  int group = 0;
  DEM_RETURN_IF_ERROR(r.Integer("group", 0, 1000, &group));
  DEM_RETURN_IF_ERROR(ParseComponents(r, scene, group, b));
  if (std::optional<JsonNode> rel = r.Get("release")) {
    for (const char* k : {"count", "mass", "region"})
      if (r.Has(k))
        return r.Get(k)->Error(std::string("a release gives its mass by its depth or volume and "
                                           "its region by its polygon: no \"") + k + "\"");
    DEM_RETURN_IF_ERROR(ParseRelease(*rel, scene, b));
  } else if (r.Has("count") == r.Has("mass"))
    return node.Error("give exactly one of \"count\" (bodies) or \"mass\" (kg)");
  if (std::optional<JsonNode> n = r.Get("count")) {
    if (b->components.size() != 1)
      return n->Error("a mix of templates is inserted by \"mass\" (kg), not by count");
    DEM_SCENE_ASSIGN(b->count, n->Integer(1, 100000000));
  }
  DEM_RETURN_IF_ERROR(r.Number("mass", NumberRange::Positive("kg"), &b->mass));
  if (!b->release()) {
    DEM_SCENE_ASSIGN(JsonNode region, r.Require("region"));
    DEM_SCENE_OPEN(reg, region, {"lo", "hi"});
    DEM_RETURN_IF_ERROR(reg.RequiredVector3("lo", &b->lo));
    DEM_RETURN_IF_ERROR(reg.RequiredVector3("hi", &b->hi));
    for (int i = 0; i < 3; ++i) {
      if (!(b->hi[i] > b->lo[i])) {
        return reg.Get("hi")->Element(i).Error("must be > lo[" + std::to_string(i) + "] (" +
                                               FormatNumber(b->lo[i]) + " m), got " +
                                               FormatNumber(b->hi[i]));
      }
    }
  }
  if (std::optional<JsonNode> n = r.Get("seed")) {
    DEM_SCENE_ASSIGN(long seed, n->Integer(0, 1L << 53));
    b->seed = static_cast<uint64_t>(seed);
  }
  DEM_RETURN_IF_ERROR(r.Vector3("velocity", &b->velocity, NumberRange::Any("m/s")));
  DEM_RETURN_IF_ERROR(r.Number("min_gap", NumberRange::NonNegative("m"), &b->min_gap));
  if (std::optional<JsonNode> n = r.Get("max_attempts")) {
    DEM_SCENE_ASSIGN(b->max_attempts, n->Integer(1, 100000000));
  }
  DEM_RETURN_IF_ERROR(r.Bool("random_orientation", &b->random_orientation));
  if (std::optional<JsonNode> n = r.Get("packing")) {
    DEM_SCENE_ASSIGN(std::string packing, n->String());
    if (packing != "random" && packing != "lattice")
      return n->Error("unknown packing \"" + packing + "\" (allowed: random, lattice)");
    b->lattice = packing == "lattice";
    for (const InsertionComponent& c : b->components) {
      if (b->lattice && scene.templates[scene.FindTemplate(c.template_name)].size.enabled())
        return n->Error("template \"" + c.template_name +
                        "\" has a size distribution: a lattice has one pitch per template; use "
                        "\"random\" packing");
    }
  }
  return Status::Ok();
}

Status ParseRegion(const JsonNode& node, FactoryRegion* g) {
  if (!node.value().is_object()) return ObjectReader::Open(node, {}).status();
  const Json* type = node.value().Find("type");
  const char* kinds = "one of \"box\", \"cylinder\", \"rectangle\", \"disc\"";
  if (type == nullptr || !type->is_string())
    return node.Error(std::string("\"type\" is required: ") + kinds);
  const std::string& t = type->string();
  const NumberRange length = NumberRange::Positive("m");
  if (t == "box") {
    g->kind = FactoryRegion::Kind::kBox;
    DEM_SCENE_OPEN(r, node, {"type", "lo", "hi"});
    DEM_RETURN_IF_ERROR(r.RequiredVector3("lo", &g->lo));
    DEM_RETURN_IF_ERROR(r.RequiredVector3("hi", &g->hi));
    for (int i = 0; i < 3; ++i)
      if (!(g->hi[i] > g->lo[i]))
        return r.Get("hi")->Element(i).Error("must be > lo[" + std::to_string(i) + "] (" +
                                             FormatNumber(g->lo[i]) + " m), got " +
                                             FormatNumber(g->hi[i]));
    return Status::Ok();
  }
  if (t == "cylinder" || t == "disc") {
    const bool cyl = t == "cylinder";
    g->kind = cyl ? FactoryRegion::Kind::kCylinder : FactoryRegion::Kind::kDisc;
    std::vector<std::string_view> keys = {"type", "center", "radius"};
    keys.push_back(cyl ? "axis" : "normal");
    if (cyl) keys.push_back("height");
    DEM_SCENE_OPEN(r, node, keys);
    DEM_RETURN_IF_ERROR(r.RequiredVector3("center", &g->center));
    const char* dir = cyl ? "axis" : "normal";
    g->axis = Eigen::Vector3d::UnitZ();
    DEM_RETURN_IF_ERROR(r.Vector3(dir, &g->axis, NumberRange::Any()));
    if (!(g->axis.norm() > 0)) return r.Get(dir)->Error("must be a non-zero vector");
    g->axis.normalize();
    DEM_RETURN_IF_ERROR(r.RequiredNumber("radius", length, &g->radius));
    if (cyl) DEM_RETURN_IF_ERROR(r.RequiredNumber("height", length, &g->height));
    return Status::Ok();
  }
  if (t == "rectangle") {
    g->kind = FactoryRegion::Kind::kRectangle;
    DEM_SCENE_OPEN(r, node, {"type", "center", "half_u", "half_v"});
    DEM_RETURN_IF_ERROR(r.RequiredVector3("center", &g->center));
    DEM_RETURN_IF_ERROR(r.RequiredVector3("half_u", &g->half_u));
    DEM_RETURN_IF_ERROR(r.RequiredVector3("half_v", &g->half_v));
    if (!(g->half_u.norm() > 0)) return r.Get("half_u")->Error("must be a non-zero vector");
    if (!(g->half_v.norm() > 0)) return r.Get("half_v")->Error("must be a non-zero vector");
    if (std::abs(g->half_u.dot(g->half_v)) > 1e-9 * g->half_u.norm() * g->half_v.norm())
      return r.Get("half_v")->Error("must be perpendicular to half_u");
    return Status::Ok();
  }
  return node.Member(*type, "type").Error("unknown region type \"" + t + "\" (allowed: box, cylinder, rectangle, disc)");
}

Status ParseFactory(const JsonNode& node, const Scene& scene, int index, Factory* f) {
  DEM_SCENE_OPEN(r, node,
                 {"name", "template", "templates", "rate", "mass_rate", "start", "end",
                  "interval", "region", "seed", "group", "velocity", "velocity_spread", "min_gap",
                  "max_attempts", "random_orientation"});
  f->name = "factories[" + std::to_string(index) + "]";
  DEM_RETURN_IF_ERROR(r.String("name", &f->name));
  DEM_RETURN_IF_ERROR(CheckName(r, "name"));
  int group = 0;
  DEM_RETURN_IF_ERROR(r.Integer("group", 0, 1000, &group));
  InsertionBlock components;
  DEM_RETURN_IF_ERROR(ParseComponents(r, scene, group, &components));
  f->components = std::move(components.components);
  if (r.Has("rate") == r.Has("mass_rate"))
    return node.Error("give exactly one of \"rate\" (bodies/s) or \"mass_rate\" (kg/s)");
  if (std::optional<JsonNode> n = r.Get("rate")) {
    if (f->components.size() != 1)
      return n->Error("a mix of templates is inserted by \"mass_rate\" (kg/s), not by rate");
    DEM_SCENE_ASSIGN(f->rate, n->Number(NumberRange::Interval(0, false, 1e9, true, "bodies/s")));
  }
  DEM_RETURN_IF_ERROR(r.Number("mass_rate", NumberRange::Positive("kg/s"), &f->mass_rate));
  DEM_RETURN_IF_ERROR(r.Number("start", NumberRange::NonNegative("s"), &f->start));
  DEM_RETURN_IF_ERROR(r.Number("end", NumberRange::NonNegative("s"), &f->end));
  if (!(f->end > f->start))
    return r.Get("end")->Error("must be > start (" + FormatNumber(f->start) + " s), got " +
                               FormatNumber(f->end));
  DEM_RETURN_IF_ERROR(r.Number("interval", NumberRange::Positive("s"), &f->interval));
  DEM_SCENE_ASSIGN(JsonNode region, r.Require("region"));
  DEM_RETURN_IF_ERROR(ParseRegion(region, &f->region));
  if (std::optional<JsonNode> n = r.Get("seed")) {
    DEM_SCENE_ASSIGN(long seed, n->Integer(0, 1L << 53));
    f->seed = static_cast<uint64_t>(seed);
  }
  DEM_RETURN_IF_ERROR(r.Vector3("velocity", &f->velocity, NumberRange::Any("m/s")));
  DEM_RETURN_IF_ERROR(
      r.Number("velocity_spread", NumberRange::NonNegative("m/s"), &f->velocity_spread));
  DEM_RETURN_IF_ERROR(r.Number("min_gap", NumberRange::NonNegative("m"), &f->min_gap));
  if (std::optional<JsonNode> n = r.Get("max_attempts")) {
    DEM_SCENE_ASSIGN(f->max_attempts, n->Integer(1, 1000000));
  }
  return r.Bool("random_orientation", &f->random_orientation);
}

}  // namespace

Status ParseFactories(const JsonNode& node, Scene* scene) {
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, node.Array());
  for (size_t i = 0; i < items.size(); ++i) {
    Factory f;
    DEM_RETURN_IF_ERROR(ParseFactory(items[i], *scene, static_cast<int>(i), &f));
    scene->factories.push_back(std::move(f));
  }
  return Status::Ok();
}

Status ParseWalls(const JsonNode& node, Scene* scene) {
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, node.Array());
  for (size_t i = 0; i < items.size(); ++i) {
    WallSpec w;
    DEM_RETURN_IF_ERROR(ParseWall(items[i], *scene, static_cast<int>(i), &w));
    for (const WallSpec& other : scene->walls)
      if (other.name == w.name) return items[i].Error("duplicate wall name \"" + w.name + "\"");
    scene->walls.push_back(std::move(w));
  }
  return Status::Ok();
}

Status ParseSinks(const JsonNode& node, Scene* scene) {
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, node.Array());
  for (size_t i = 0; i < items.size(); ++i) {
    const JsonNode& item = items[i];
    Sink sk;
    if (!item.value().is_object()) return ObjectReader::Open(item, {}).status();
    const Json* type = item.value().Find("type");
    if (type == nullptr || !type->is_string())
      return item.Error("\"type\" is required: one of \"half_space\", \"box\"");
    std::vector<std::string_view> keys = {"name", "type"};
    const std::string& t = type->string();
    if (t == "half_space") {
      sk.kind = Sink::Kind::kHalfSpace;
      keys.insert(keys.end(), {"point", "normal"});
    } else if (t == "box") {
      sk.kind = Sink::Kind::kBox;
      keys.insert(keys.end(), {"lo", "hi"});
    } else {
      return item.Member(*type, "type")
          .Error("unknown sink type \"" + t + "\" (allowed: half_space, box)");
    }
    DEM_SCENE_OPEN(r, item, keys);
    sk.name = "sink_" + std::to_string(i);
    DEM_RETURN_IF_ERROR(r.String("name", &sk.name));
    DEM_RETURN_IF_ERROR(CheckName(r, "name"));
    for (const Sink& other : scene->sinks)
      if (other.name == sk.name) return item.Error("duplicate sink name \"" + sk.name + "\"");
    if (sk.kind == Sink::Kind::kHalfSpace) {
      DEM_RETURN_IF_ERROR(r.RequiredVector3("point", &sk.point));
      DEM_RETURN_IF_ERROR(r.RequiredVector3("normal", &sk.normal, NumberRange::Any()));
      if (!(sk.normal.norm() > 0)) return r.Get("normal")->Error("must not be zero");
    } else {
      DEM_RETURN_IF_ERROR(r.RequiredVector3("lo", &sk.lo));
      DEM_RETURN_IF_ERROR(r.RequiredVector3("hi", &sk.hi));
      for (int k = 0; k < 3; ++k) {
        if (!(sk.hi[k] > sk.lo[k])) {
          return r.Get("hi")->Element(k).Error("must be > lo[" + std::to_string(k) + "] (" +
                                               FormatNumber(sk.lo[k]) + " m), got " +
                                               FormatNumber(sk.hi[k]));
        }
      }
    }
    scene->sinks.push_back(std::move(sk));
  }
  return Status::Ok();
}

Status ParseInsertion(const JsonNode& node, Scene* scene, size_t min_blocks) {
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, node.Array(min_blocks));
  for (size_t i = 0; i < items.size(); ++i) {
    InsertionBlock b;
    DEM_RETURN_IF_ERROR(ParseBlock(items[i], *scene, static_cast<int>(i), &b));
    scene->insertion.push_back(std::move(b));
  }
  return Status::Ok();
}

}  // namespace dem::scene
