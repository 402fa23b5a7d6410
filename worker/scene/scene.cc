// Scene parsing: the top level, simulation options, materials, interactions, templates, stages
// and outputs. Walls and insertion blocks are in scene_objects.cc.
#include "worker/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "model/text.h"
#include "worker/scene/json.h"
#include "worker/scene/json_reader.h"
#include "worker/scene/scene_parse.h"

namespace dem::scene {

int Scene::FindMaterial(std::string_view name) const {
  for (size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == name) return static_cast<int>(i);
  return -1;
}

int Scene::FindTerrain() const {
  for (size_t i = 0; i < walls.size(); ++i)
    if (walls[i].type == WallType::kTerrain) return static_cast<int>(i);
  return -1;
}

int Scene::FindTemplate(std::string_view name) const {
  for (size_t i = 0; i < templates.size(); ++i)
    if (templates[i].shape.name == name) return static_cast<int>(i);
  return -1;
}

std::vector<int> Scene::Groups() const {
  std::set<int> groups;
  for (const InsertionBlock& b : insertion)
    for (const InsertionComponent& c : b.components) groups.insert(c.group);
  for (const Factory& f : factories)
    for (const InsertionComponent& c : f.components) groups.insert(c.group);
  return {groups.begin(), groups.end()};
}

double Scene::LastWallEvent() const {
  double last = 0;
  for (const Factory& f : factories)
    if (std::isfinite(f.end)) last = std::max(last, f.end);
  for (const WallSpec& w : walls) {
    if (!w.motion.keyframes.empty()) last = std::max(last, w.motion.keyframes.back().time);
    if (std::isfinite(w.motion.remove_at)) last = std::max(last, w.motion.remove_at);
  }
  return last;
}

bool Scene::WallsMove() const {
  for (const WallSpec& w : walls) {
    if (std::isfinite(w.motion.remove_at)) return true;
    for (const WallKeyframe& k : w.motion.keyframes) {
      const Vec3 d = k.offset - w.motion.keyframes.front().offset;
      if (Norm2(d) > 0) return true;
    }
  }
  return false;
}

namespace {

// "periodic": {"x": [lo, hi], ...}: at least one axis, each a pair of finite numbers lo < hi.
Status ParsePeriodic(const JsonNode& node, SimulationOptions* o) {
  DEM_SCENE_OPEN(r, node, {"x", "y", "z"});
  if (!r.Has("x") && !r.Has("y") && !r.Has("z"))
    return node.Error("give at least one periodic axis: \"x\", \"y\" or \"z\": [lo, hi] in m");
  for (int a = 0; a < 3; ++a) {
    const char key[2] = {"xyz"[a], 0};
    if (!r.Has(key)) continue;
    DEM_SCENE_ASSIGN(JsonNode axis, r.Require(key));
    DEM_SCENE_ASSIGN(std::vector<JsonNode> ends, axis.Array());
    if (ends.size() != 2) return axis.Error("must be [lo, hi] in m");
    DEM_SCENE_ASSIGN(double lo, ends[0].Number(NumberRange::Any("m")));
    DEM_SCENE_ASSIGN(double hi, ends[1].Number(NumberRange::Any("m")));
    if (!(hi > lo))
      return axis.Error("hi must exceed lo, got [" + FormatNumber(lo) + ", " + FormatNumber(hi) +
                        "]");
    o->periodic[a] = {true, lo, hi};
  }
  return Status::Ok();
}

Status ParseSimulation(const JsonNode& node, SimulationOptions* o) {
  DEM_SCENE_OPEN(r, node,
                 {"gravity", "time_step", "rayleigh_fraction", "skin", "threads",
                  "allow_tensile_normal", "calibrate_restitution", "sort_every", "periodic"});
  if (r.Has("periodic")) {
    DEM_SCENE_ASSIGN(JsonNode periodic, r.Require("periodic"));
    DEM_RETURN_IF_ERROR(ParsePeriodic(periodic, o));
  }
  DEM_RETURN_IF_ERROR(r.Vector3("gravity", &o->gravity, NumberRange::Any("m/s^2")));
  DEM_RETURN_IF_ERROR(r.Number("time_step", NumberRange::NonNegative("s"), &o->time_step));
  DEM_RETURN_IF_ERROR(r.Number("rayleigh_fraction", NumberRange::Interval(0, false, 1, true),
                               &o->rayleigh_fraction));
  DEM_RETURN_IF_ERROR(r.Number("skin", NumberRange::NonNegative("m"), &o->skin));
  DEM_RETURN_IF_ERROR(r.Integer("threads", 0, 1024, &o->threads));
  DEM_RETURN_IF_ERROR(r.Bool("allow_tensile_normal", &o->allow_tensile_normal));
  DEM_RETURN_IF_ERROR(r.Bool("calibrate_restitution", &o->calibrate_restitution));
  DEM_RETURN_IF_ERROR(r.Integer("sort_every", 0, 1000000000, &o->sort_every));
  return Status::Ok();
}

Status ParseMaterial(const JsonNode& node, Material* m) {
  DEM_SCENE_OPEN(r, node, {"name", "density", "shear_modulus", "youngs_modulus", "poisson_ratio"});
  DEM_RETURN_IF_ERROR(r.RequiredString("name", &m->name));
  DEM_RETURN_IF_ERROR(CheckName(r, "name"));
  DEM_RETURN_IF_ERROR(r.Number("density", NumberRange::Positive("kg/m^3"), &m->density));
  DEM_RETURN_IF_ERROR(
      r.Number("poisson_ratio", NumberRange::Interval(0, true, 0.5, false), &m->poisson_ratio));
  if (r.Has("shear_modulus") && r.Has("youngs_modulus")) {
    return r.Get("youngs_modulus")->Error("give shear_modulus or youngs_modulus, not both");
  }
  DEM_RETURN_IF_ERROR(r.Number("shear_modulus", NumberRange::Positive("Pa"), &m->shear_modulus));
  if (r.Has("youngs_modulus")) {
    double e = 0;
    DEM_RETURN_IF_ERROR(r.Number("youngs_modulus", NumberRange::Positive("Pa"), &e));
    m->SetYoungsModulus(e);
  }
  return Status::Ok();
}

// Reads the interaction fields present in `r` over the values already in *p.
Status ParseInteractionFields(const ObjectReader& r, InteractionProps* p) {
  DEM_RETURN_IF_ERROR(
      r.Number("restitution", NumberRange::Interval(0, false, 1, true), &p->restitution));
  DEM_RETURN_IF_ERROR(
      r.Number("sliding_friction", NumberRange::NonNegative(), &p->sliding_friction));
  DEM_RETURN_IF_ERROR(
      r.Number("rolling_friction", NumberRange::NonNegative(), &p->rolling_friction));
  DEM_RETURN_IF_ERROR(
      r.Number("rolling_damping", NumberRange::Interval(0, true, 1, true), &p->rolling_damping));
  if (std::optional<JsonNode> n = r.Get("rolling_model")) {
    DEM_SCENE_ASSIGN(std::string name, n->String());
    if (!ParseRollingModel(name, &p->rolling_model))
      return n->Error("unknown rolling model \"" + name +
                      "\" (allowed: none, cdt, cdt_liggghts, epsd)");
  }
  return Status::Ok();
}

std::vector<std::string_view> InteractionKeys() {
  return {"restitution", "sliding_friction", "rolling_friction", "rolling_model",
          "rolling_damping"};
}

Status ParseInteraction(const JsonNode& node, const Scene& scene, InteractionSpec* spec) {
  std::vector<std::string_view> keys = InteractionKeys();
  keys.insert(keys.begin(), "materials");
  DEM_SCENE_OPEN(r, node, keys);
  DEM_SCENE_ASSIGN(JsonNode names, r.Require("materials"));
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, names.Array());
  if (items.size() != 2) {
    return names.Error("must name exactly 2 materials [\"a\", \"b\"], got " +
                       std::to_string(items.size()));
  }
  std::string* out[2] = {&spec->material_a, &spec->material_b};
  for (int i = 0; i < 2; ++i) {
    DEM_SCENE_ASSIGN(*out[i], items[i].String());
    DEM_RETURN_IF_ERROR(CheckMaterialName(scene, items[i], *out[i]));
  }
  spec->props = scene.default_interaction;
  return ParseInteractionFields(r, &spec->props);
}

// Probability that a standard normal draw lies in [a, b].
double NormalWindow(double a, double b) {
  return 0.5 * (std::erfc(-b / std::sqrt(2.0)) - std::erfc(-a / std::sqrt(2.0)));
}

Status ParseSize(const JsonNode& node, SizeDistribution* d) {
  if (!node.value().is_object()) return ObjectReader::Open(node, {}).status();
  const Json* kind = node.value().Find("distribution");
  const char* kinds = "one of \"uniform\", \"normal\", \"lognormal\", \"sieve\"";
  if (kind == nullptr || !kind->is_string())
    return node.Error(std::string("\"distribution\" is required: ") + kinds);
  const std::string& k = kind->string();
  const NumberRange scale = NumberRange::Positive();
  if (k == "uniform" || k == "normal" || k == "lognormal") {
    std::vector<std::string_view> keys = {"distribution", "min", "max"};
    if (k == "normal") keys.insert(keys.end(), {"mean", "std"});
    if (k == "lognormal") keys.insert(keys.end(), {"median", "sigma"});
    DEM_SCENE_OPEN(r, node, keys);
    DEM_RETURN_IF_ERROR(r.RequiredNumber("min", scale, &d->min));
    DEM_RETURN_IF_ERROR(r.RequiredNumber("max", scale, &d->max));
    if (!(d->max >= d->min))
      return r.Get("max")->Error("must be >= min (" + FormatNumber(d->min) + "), got " +
                                 FormatNumber(d->max));
    // Each 0.5 % class is a template of its own: a range of 1000 is about 1400 of them.
    if (d->max > 1000 * d->min)
      return r.Get("max")->Error("must be at most 1000 times min (" + FormatNumber(d->min) +
                                 "), got " + FormatNumber(d->max));
    if (k == "uniform") {
      d->kind = SizeDistribution::Kind::kUniform;
      return Status::Ok();
    }
    double window = 0;
    if (k == "normal") {
      d->kind = SizeDistribution::Kind::kNormal;
      DEM_RETURN_IF_ERROR(r.RequiredNumber("mean", scale, &d->mean));
      DEM_RETURN_IF_ERROR(r.RequiredNumber("std", NumberRange::Positive(), &d->std));
      window = NormalWindow((d->min - d->mean) / d->std, (d->max - d->mean) / d->std);
    } else {
      d->kind = SizeDistribution::Kind::kLogNormal;
      DEM_RETURN_IF_ERROR(r.RequiredNumber("median", scale, &d->median));
      DEM_RETURN_IF_ERROR(r.RequiredNumber("sigma", NumberRange::Positive(), &d->sigma));
      window = NormalWindow(std::log(d->min / d->median) / d->sigma,
                            std::log(d->max / d->median) / d->sigma);
    }
    if (!(window >= 1e-3))
      return r.Get("max")->Error("[min, max] holds " + ShortNumber(window) +
                                 " of the distribution; at least 1e-3 is needed");
    return Status::Ok();
  }
  if (k != "sieve")
    return node.Member(*kind, "distribution")
        .Error("unknown distribution \"" + k + "\" (allowed: uniform, normal, lognormal, sieve)");
  d->kind = SizeDistribution::Kind::kSieve;
  DEM_SCENE_OPEN(r, node, {"distribution", "diameters", "passing"});
  DEM_SCENE_ASSIGN(JsonNode dn, r.Require("diameters"));
  DEM_SCENE_ASSIGN(JsonNode pn, r.Require("passing"));
  DEM_SCENE_ASSIGN(std::vector<JsonNode> ds, dn.Array(2));
  DEM_SCENE_ASSIGN(std::vector<JsonNode> ps, pn.Array(2));
  if (ds.size() > 1000) return dn.Error("must have at most 1000 sieves");
  if (ps.size() != ds.size())
    return pn.Error("must have one value per diameter (" + std::to_string(ds.size()) +
                    "), got " + std::to_string(ps.size()));
  for (size_t i = 0; i < ds.size(); ++i) {
    DEM_SCENE_ASSIGN(double v, ds[i].Number(NumberRange::Positive("m")));
    if (i > 0 && !(v > d->diameters.back()))
      return ds[i].Error("diameters must increase: " + FormatNumber(v) + " m follows " +
                         FormatNumber(d->diameters.back()) + " m");
    d->diameters.push_back(v);
    DEM_SCENE_ASSIGN(double p, ps[i].Number(NumberRange::Interval(0, true, 1, true)));
    if (i > 0 && p < d->passing.back())
      return ps[i].Error("passing fractions must not decrease: " + FormatNumber(p) + " follows " +
                         FormatNumber(d->passing.back()));
    d->passing.push_back(p);
  }
  if (d->diameters.back() > 1000 * d->diameters.front())
    return ds.back().Error("must be at most 1000 times the first diameter (" +
                           FormatNumber(d->diameters.front()) + " m)");
  if (d->passing.front() != 0) return ps.front().Error("the first sieve must pass 0");
  if (d->passing.back() != 1) return ps.back().Error("the last sieve must pass 1");
  return Status::Ok();
}

Status ParseTemplateShape(const JsonNode& node, const Scene& scene, TemplateSpec* t);

// A template, then what its size classes would hold: each class is a scaled copy of all its
// spheres (a 10,000-sphere clump in 1,400 classes was about 1 GB of templates).
Status ParseTemplate(const JsonNode& node, const Scene& scene, TemplateSpec* t) {
  DEM_RETURN_IF_ERROR(ParseTemplateShape(node, scene, t));
  if (!t->size.enabled()) return Status::Ok();
  const double records = static_cast<double>(AllClassScales(t->size, 1.0).size()) *
                         static_cast<double>(t->shape.spheres.size());
  if (records > 1e6) {
    const JsonNode size = node.Member(*node.value().Find("size"), "size");
    return size.Error(ShortNumber(static_cast<double>(AllClassScales(t->size, 1.0).size())) +
                      " size classes of " + std::to_string(t->shape.spheres.size()) +
                      " spheres each are " + ShortNumber(records) +
                      " sphere records; at most 1e6 (narrow the distribution or use fewer spheres)");
  }
  return Status::Ok();
}

Status ParseTemplateShape(const JsonNode& node, const Scene& scene, TemplateSpec* t) {
  DEM_SCENE_OPEN(r, node, {"name", "material", "sphere", "spheres", "size"});
  if (std::optional<JsonNode> n = r.Get("size")) DEM_RETURN_IF_ERROR(ParseSize(*n, &t->size));
  DEM_RETURN_IF_ERROR(r.RequiredString("name", &t->shape.name));
  DEM_RETURN_IF_ERROR(CheckName(r, "name"));
  DEM_RETURN_IF_ERROR(ParseMaterialRef(r, scene, &t->material));
  const NumberRange radius_range = NumberRange::Positive("m");
  if (r.Has("sphere") == r.Has("spheres")) {
    return node.Error(
        "give exactly one of \"sphere\": {\"radius\": r} or \"spheres\": "
        "[{\"center\": [x, y, z], \"radius\": r}, ...]");
  }
  if (std::optional<JsonNode> n = r.Get("sphere")) {
    DEM_SCENE_OPEN(s, *n, {"radius"});
    SphereSpec sphere;
    DEM_RETURN_IF_ERROR(s.RequiredNumber("radius", radius_range, &sphere.radius));
    t->shape.spheres.push_back(sphere);
    return Status::Ok();
  }
  DEM_SCENE_ASSIGN(JsonNode list, r.Require("spheres"));
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, list.Array(1));
  if (items.size() > 10000) return list.Error("must have at most 10000 spheres");
  for (const JsonNode& item : items) {
    DEM_SCENE_OPEN(s, item, {"center", "radius"});
    SphereSpec sphere;
    DEM_RETURN_IF_ERROR(s.Vector3("center", &sphere.center));
    DEM_RETURN_IF_ERROR(s.RequiredNumber("radius", radius_range, &sphere.radius));
    t->shape.spheres.push_back(sphere);
  }
  return Status::Ok();
}

Status ParseSettle(const JsonNode& node, SettleStage* s) {
  DEM_SCENE_OPEN(r, node,
                 {"kinetic_energy_per_body", "sustain", "min_time", "max_time", "damping",
                  "damping_below"});
  s->enabled = true;
  DEM_RETURN_IF_ERROR(
      r.Number("damping", NumberRange::Interval(0, true, 1, false), &s->damping));
  DEM_RETURN_IF_ERROR(
      r.Number("damping_below", NumberRange::Positive("J"), &s->damping_below));
  DEM_RETURN_IF_ERROR(r.RequiredNumber("kinetic_energy_per_body", NumberRange::Positive("J"),
                                       &s->kinetic_energy_per_body));
  DEM_RETURN_IF_ERROR(r.Number("sustain", NumberRange::NonNegative("s"), &s->sustain));
  DEM_RETURN_IF_ERROR(r.Number("min_time", NumberRange::NonNegative("s"), &s->min_time));
  DEM_RETURN_IF_ERROR(r.Number("max_time", NumberRange::Positive("s"), &s->max_time));
  if (s->max_time < s->min_time) {
    return r.Get("max_time")
        ->Error("must be >= min_time (" + FormatNumber(s->min_time) + " s), got " +
                FormatNumber(s->max_time));
  }
  return Status::Ok();
}

Status ParseRun(const JsonNode& node, RunStage* s) {
  DEM_SCENE_OPEN(r, node, {"time", "at_rest"});
  if (!r.Has("time") && !r.Has("at_rest"))
    return node.Error("give an end \"time\" (s), an \"at_rest\" criterion, or both");
  DEM_RETURN_IF_ERROR(r.Number("time", NumberRange::Positive("s"), &s->time));
  if (std::optional<JsonNode> n = r.Get("at_rest")) {
    DEM_SCENE_OPEN(a, *n, {"kinetic_energy_per_body", "sustain", "min_time", "max_time"});
    s->at_rest = true;
    DEM_RETURN_IF_ERROR(a.RequiredNumber("kinetic_energy_per_body", NumberRange::Positive("J"),
                                         &s->kinetic_energy_per_body));
    DEM_RETURN_IF_ERROR(a.Number("sustain", NumberRange::NonNegative("s"), &s->sustain));
    DEM_RETURN_IF_ERROR(a.Number("min_time", NumberRange::NonNegative("s"), &s->min_time));
    DEM_RETURN_IF_ERROR(a.Number("max_time", NumberRange::Positive("s"), &s->max_time));
  }
  return Status::Ok();
}

Status ParseStages(const JsonNode& node, Scene* scene) {
  DEM_SCENE_OPEN(r, node, {"settle", "run"});
  if (std::optional<JsonNode> n = r.Get("settle"))
    DEM_RETURN_IF_ERROR(ParseSettle(*n, &scene->settle));
  DEM_SCENE_ASSIGN(JsonNode run, r.Require("run"));
  return ParseRun(run, &scene->run);
}

Status ParseOutputs(const JsonNode& node, OutputOptions* o) {
  DEM_SCENE_OPEN(r, node,
                 {"timeseries_interval", "snapshot_interval", "formats", "checkpoint_interval",
                  "plane_half_size", "progress_interval", "wall_loads"});
  DEM_RETURN_IF_ERROR(
      r.Number("timeseries_interval", NumberRange::Positive("s"), &o->timeseries_interval));
  DEM_RETURN_IF_ERROR(
      r.Number("snapshot_interval", NumberRange::NonNegative("s"), &o->snapshot_interval));
  DEM_RETURN_IF_ERROR(
      r.Number("checkpoint_interval", NumberRange::NonNegative("s"), &o->checkpoint_interval));
  DEM_RETURN_IF_ERROR(
      r.Number("plane_half_size", NumberRange::NonNegative("m"), &o->plane_half_size));
  DEM_RETURN_IF_ERROR(
      r.Number("progress_interval", NumberRange::Positive("s"), &o->progress_interval));
  DEM_RETURN_IF_ERROR(r.Bool("wall_loads", &o->wall_loads));
  if (std::optional<JsonNode> n = r.Get("formats")) {
    DEM_SCENE_ASSIGN(std::vector<JsonNode> items, n->Array());
    o->vtp = o->csv = false;
    for (const JsonNode& item : items) {
      DEM_SCENE_ASSIGN(std::string f, item.String());
      if (f == "vtp") {
        o->vtp = true;
      } else if (f == "csv") {
        o->csv = true;
      } else {
        return item.Error("unknown format \"" + f + "\" (allowed: vtp, csv)");
      }
    }
  }
  return Status::Ok();
}

Status ParseRoot(const JsonNode& root, Scene* scene) {
  DEM_SCENE_OPEN(r, root,
                 {"description", "simulation", "materials", "default_interaction", "interactions",
                  "templates", "walls", "sinks", "insertion", "factories", "stages",
                  "outputs"});
  if (std::optional<JsonNode> n = r.Get("description")) DEM_RETURN_IF_ERROR(n->String().status());
  if (std::optional<JsonNode> n = r.Get("simulation"))
    DEM_RETURN_IF_ERROR(ParseSimulation(*n, &scene->options));

  DEM_SCENE_ASSIGN(JsonNode materials, r.Require("materials"));
  DEM_SCENE_ASSIGN(std::vector<JsonNode> items, materials.Array(1));
  for (const JsonNode& item : items) {
    Material m;
    DEM_RETURN_IF_ERROR(ParseMaterial(item, &m));
    if (scene->FindMaterial(m.name) >= 0)
      return item.Error("duplicate material name \"" + m.name + "\"");
    scene->materials.push_back(m);
  }
  if (std::optional<JsonNode> n = r.Get("default_interaction")) {
    DEM_SCENE_OPEN(d, *n, InteractionKeys());
    DEM_RETURN_IF_ERROR(ParseInteractionFields(d, &scene->default_interaction));
  }
  if (std::optional<JsonNode> n = r.Get("interactions")) {
    DEM_SCENE_ASSIGN(std::vector<JsonNode> list, n->Array());
    for (const JsonNode& item : list) {
      InteractionSpec spec;
      DEM_RETURN_IF_ERROR(ParseInteraction(item, *scene, &spec));
      scene->interactions.push_back(spec);
    }
  }
  DEM_SCENE_ASSIGN(JsonNode templates, r.Require("templates"));
  DEM_SCENE_ASSIGN(std::vector<JsonNode> tlist, templates.Array(1));
  for (const JsonNode& item : tlist) {
    TemplateSpec t;
    DEM_RETURN_IF_ERROR(ParseTemplate(item, *scene, &t));
    if (scene->FindTemplate(t.shape.name) >= 0)
      return item.Error("duplicate template name \"" + t.shape.name + "\"");
    scene->templates.push_back(t);
  }
  if (std::optional<JsonNode> n = r.Get("walls")) DEM_RETURN_IF_ERROR(ParseWalls(*n, scene));
  if (std::optional<JsonNode> n = r.Get("sinks")) DEM_RETURN_IF_ERROR(ParseSinks(*n, scene));
  if (std::optional<JsonNode> n = r.Get("factories"))
    DEM_RETURN_IF_ERROR(ParseFactories(*n, scene));
  // Without factories, something must be inserted at the start.
  if (scene->factories.empty() || r.Has("insertion")) {
    DEM_SCENE_ASSIGN(JsonNode insertion, r.Require("insertion"));
    DEM_RETURN_IF_ERROR(ParseInsertion(insertion, scene, scene->factories.empty() ? 1 : 0));
  }
  DEM_SCENE_ASSIGN(JsonNode stages, r.Require("stages"));
  DEM_RETURN_IF_ERROR(ParseStages(stages, scene));
  if (std::optional<JsonNode> n = r.Get("outputs"))
    DEM_RETURN_IF_ERROR(ParseOutputs(*n, &scene->outputs));
  return Status::Ok();
}

}  // namespace

Status CheckName(const ObjectReader& r, std::string_view key) {
  std::optional<JsonNode> n = r.Get(key);
  if (n && n->value().string().empty()) return n->Error("must be a non-empty string");
  return Status::Ok();
}

Status CheckMaterialName(const Scene& scene, const JsonNode& node, const std::string& name) {
  if (scene.FindMaterial(name) >= 0) return Status::Ok();
  std::string list;
  for (const Material& m : scene.materials) list += (list.empty() ? "" : ", ") + m.name;
  return node.Error("unknown material \"" + name + "\" (defined: " + list + ")");
}

Status ParseMaterialRef(const ObjectReader& r, const Scene& scene, std::string* out) {
  *out = scene.materials.front().name;
  std::optional<JsonNode> n = r.Get("material");
  if (!n) return Status::Ok();
  DEM_SCENE_ASSIGN(*out, n->String());
  return CheckMaterialName(scene, *n, *out);
}

Result<Scene> ParseScene(std::string_view text, const std::string& source,
                         const std::string& base_dir) {
  Result<Json> json = ParseJson(text, source);
  if (!json.ok()) return json.status();
  Scene scene;
  scene.source = source;
  scene.base_dir = base_dir;
  const JsonNode root(&*json, &source, "");
  DEM_RETURN_IF_ERROR(ParseRoot(root, &scene));
  return scene;
}

Result<Scene> LoadScene(const std::string& path) {
  Result<std::string> text = ReadTextFile(path, "scene file");
  if (!text.ok()) return text.status();
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  return ParseScene(*text, path, dir);
}

}  // namespace dem::scene
