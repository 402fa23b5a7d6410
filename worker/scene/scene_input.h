// A scene as the service takes it (issue 21): the scene file's text and the files it names,
// and a scene sweep's table of values. The rules here are the one model demd (at submission),
// demctl (before sending) and the worker (on lease) apply; they need the scene parser only,
// not the engine (this is part of dem_scene_format, which demd links).
//
// Limits: the text at most 1 MiB; at most 64 files, 32 MiB together; a file's path relative,
// '/'-separated, at most 200 characters of letters, digits and . _ - /, with no empty, "." or
// ".." part; every file the scene names (walls' "stl", insertion blocks' "file") attached,
// and nothing attached that it does not name. A sweep: at most 8 fields of at most 1000 values,
// at most 10,000 combinations and 64 MiB of scene text over all its cases.
#ifndef DEMSVC_WORKER_SCENE_SCENE_INPUT_H_
#define DEMSVC_WORKER_SCENE_SCENE_INPUT_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/status.h"
#include "worker/scene/scene.h"

namespace dem::scene {

inline constexpr size_t kMaxSceneTextBytes = 1 << 20;
inline constexpr int kMaxSceneFiles = 64;
inline constexpr int64_t kMaxSceneFilesBytes = int64_t{32} << 20;
inline constexpr int kMaxVaryFields = 8;
inline constexpr int kMaxVaryValues = 1000;
inline constexpr long kMaxSceneSweepCases = 10000;

// A file the scene names: the field that names it ("walls[2].stl") and the path as written.
struct NamedFile {
  std::string field;
  std::string path;
};
// The files `scene` (parsed with no base directory) names, in the order of the file.
std::vector<NamedFile> NamedFiles(const Scene& scene);

// The files beside `path` its format reads too (an ESRI ASCII grid's or a shapefile's .prj,
// a shapefile's .shx, .dbf and .cpg): attached when they exist, and allowed without the scene
// naming them. The same stem with each extension.
std::vector<std::string> SidecarFiles(const std::string& path);

// Whether `path` may name an attached file (the rules above); InvalidArgument naming `field`.
Status CheckAttachmentPath(std::string_view path, const std::string& field);

// Parses `text` as the scene `source` (no base directory: the files it names are the attached
// ones, by their paths) and checks the rules above against the attached paths (`files` with
// their sizes). Messages name the field: "files[1].path", or the scene's own field.
Result<Scene> ValidateSceneInput(std::string_view text, const std::string& source,
                                 const std::vector<std::pair<std::string, int64_t>>& files);

// One varied field of a scene sweep: its path (json_patch.h) and values as JSON text. The
// values of a `replicates` field are replicates (seeds, say): the sweep's statistics pool over
// them instead of grouping by them.
struct VaryField {
  std::string field;
  std::vector<std::string> values;
  bool replicates = false;
};

// One case of a scene sweep: its scene text and the value of each varied field.
struct SceneVariant {
  std::string text;
  std::vector<std::pair<std::string, std::string>> values;  // field -> value, in vary order
  int replicate = 0;  // index over the replicate fields' combinations (0 without any)
};

// Every combination of the fields' values (the first field varies slowest), each the base
// scene with those fields set and checked by ValidateSceneInput. Messages name the vary entry
// ("vary[1].values[2]") and, for a scene that no longer parses, the combination.
Result<std::vector<SceneVariant>> ExpandSceneSweep(
    std::string_view text, const std::string& source, const std::vector<VaryField>& vary,
    const std::vector<std::pair<std::string, int64_t>>& files);

// The scene's text with `field` set to `value` (JSON text); what ExpandSceneSweep does per
// field.
Result<std::string> SetSceneField(std::string_view text, const std::string& source,
                                  const std::string& field, const std::string& value);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_SCENE_INPUT_H_
