// Internal to the scene parser (scene.cc, scene_objects.cc): shared helpers and macros.
#ifndef DEMSVC_WORKER_SCENE_SCENE_PARSE_H_
#define DEMSVC_WORKER_SCENE_SCENE_PARSE_H_

#include <string>
#include <string_view>

#include "model/status.h"
#include "worker/scene/json_reader.h"
#include "worker/scene/scene.h"

// Opens `node` as an object with the allowed keys (the rest of the arguments) as `var`.
#define DEM_SCENE_OPEN(var, node, ...)                                        \
  auto var##_result_ = ::dem::scene::ObjectReader::Open((node), __VA_ARGS__); \
  if (!var##_result_.ok()) return var##_result_.status();                     \
  const ::dem::scene::ObjectReader& var = *var##_result_

#define DEM_SCENE_CONCAT_INNER_(a, b) a##b
#define DEM_SCENE_CONCAT_(a, b) DEM_SCENE_CONCAT_INNER_(a, b)
#define DEM_SCENE_ASSIGN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                           \
  if (!tmp.ok()) return tmp.status();          \
  lhs = std::move(*tmp)
// Evaluates a Result-returning expression; returns its error or assigns its value to lhs.
#define DEM_SCENE_ASSIGN(lhs, expr) \
  DEM_SCENE_ASSIGN_IMPL_(DEM_SCENE_CONCAT_(dem_scene_result_, __LINE__), lhs, expr)

namespace dem::scene {

// The string at `key`, if present, must not be empty.
Status CheckName(const ObjectReader& r, std::string_view key);
// `name` must be one of scene.materials; the error lists the defined ones.
Status CheckMaterialName(const Scene& scene, const JsonNode& node, const std::string& name);
// Optional "material": a material name; defaults to the first material.
Status ParseMaterialRef(const ObjectReader& r, const Scene& scene, std::string* out);

Status ParseWalls(const JsonNode& node, Scene* scene);
Status ParseInsertion(const JsonNode& node, Scene* scene, size_t min_blocks = 1);
Status ParseFactories(const JsonNode& node, Scene* scene);
Status ParseSinks(const JsonNode& node, Scene* scene);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_SCENE_PARSE_H_
