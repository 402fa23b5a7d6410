#include "worker/scene/scene_input.h"

#include <cctype>
#include <set>

#include "worker/scene/json.h"
#include "worker/scene/json_patch.h"

namespace dem::scene {
namespace {

// Scene text over all the cases of one sweep (stored with them): 10,000 cases of a 6.7 kB
// scene.
constexpr double kMaxSweepTextBytes = 64.0 * (1 << 20);

bool PathChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
         c == '.' || c == '_' || c == '-' || c == '/';
}

std::string Quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s.substr(0, 80)) out += (c >= 32 && c < 127) ? c : '?';
  return out + (s.size() > 80 ? "...\"" : "\"");
}

}  // namespace

std::vector<NamedFile> NamedFiles(const Scene& scene) {
  std::vector<NamedFile> out;
  auto add = [&](std::string field, const std::string& path) {
    for (const NamedFile& f : out)
      if (f.path == path) return;  // one file named twice is attached once
    out.push_back({std::move(field), path});
  };
  for (size_t i = 0; i < scene.walls.size(); ++i) {
    if (scene.walls[i].type == WallType::kMesh)
      add("walls[" + std::to_string(i) + "].stl", scene.walls[i].stl_path);
    if (scene.walls[i].type == WallType::kTerrain)
      add("walls[" + std::to_string(i) + "].file", scene.walls[i].terrain_path);
  }
  for (size_t i = 0; i < scene.insertion.size(); ++i) {
    if (scene.insertion[i].imported())
      add("insertion[" + std::to_string(i) + "].file", scene.insertion[i].file);
    if (scene.insertion[i].release())
      add("insertion[" + std::to_string(i) + "].release.polygon",
          scene.insertion[i].release_polygon);
  }
  return out;
}

std::vector<std::string> SidecarFiles(const std::string& path) {
  const size_t dot = path.rfind('.');
  if (dot == std::string::npos || path.find('/', dot) != std::string::npos) return {};
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::string stem = path.substr(0, dot + 1);
  if (ext == "asc") return {stem + "prj"};
  if (ext == "shp") return {stem + "shx", stem + "dbf", stem + "prj", stem + "cpg"};
  return {};
}

Status CheckAttachmentPath(std::string_view path, const std::string& field) {
  const std::string shown = field + " = " + Quoted(path);
  if (path.empty()) return Status::InvalidArgument(field + " is empty");
  if (path.size() > 200)
    return Status::InvalidArgument(shown + " is " + std::to_string(path.size()) +
                                   " characters long; at most 200 allowed");
  if (path.front() == '/')
    return Status::InvalidArgument(shown + " is absolute; the service takes paths relative to "
                                           "the scene file (a copy of the file beside it)");
  for (char c : path)
    if (!PathChar(c))
      return Status::InvalidArgument(shown + " has a character other than letters, digits "
                                             "and . _ - /");
  size_t start = 0;
  while (start <= path.size()) {
    size_t end = path.find('/', start);
    if (end == std::string_view::npos) end = path.size();
    const std::string_view part = path.substr(start, end - start);
    if (part.empty() || part == "." || part == "..")
      return Status::InvalidArgument(
          shown + (part == ".." ? " leaves the scene's folder (\"..\"); the service takes "
                                  "files within it (copy the file beside the scene)"
                                : " has an empty or \".\" part"));
    start = end + 1;
  }
  return Status::Ok();
}

Result<Scene> ValidateSceneInput(std::string_view text, const std::string& source,
                                 const std::vector<std::pair<std::string, int64_t>>& files) {
  if (text.size() > kMaxSceneTextBytes)
    return Status::InvalidArgument("scene_json is " + std::to_string(text.size()) +
                                   " bytes; at most " + std::to_string(kMaxSceneTextBytes) +
                                   " (1 MiB) allowed");
  if (files.size() > static_cast<size_t>(kMaxSceneFiles))
    return Status::InvalidArgument("files has " + std::to_string(files.size()) +
                                   " entries; at most " + std::to_string(kMaxSceneFiles) +
                                   " allowed");
  int64_t total = 0;
  std::set<std::string> attached;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string field = "files[" + std::to_string(i) + "].path";
    DEM_RETURN_IF_ERROR(CheckAttachmentPath(files[i].first, field));
    if (!attached.insert(files[i].first).second)
      return Status::InvalidArgument(field + " = " + Quoted(files[i].first) +
                                     " is attached twice");
    total += files[i].second;
  }
  if (total > kMaxSceneFilesBytes)
    return Status::InvalidArgument("files hold " + std::to_string(total) + " bytes; at most " +
                                   std::to_string(kMaxSceneFilesBytes) + " (32 MiB) allowed");
  Result<Scene> scene = ParseScene(text, source, "");
  if (!scene.ok()) return scene.status();
  std::set<std::string> named;
  for (const NamedFile& f : NamedFiles(*scene)) {
    DEM_RETURN_IF_ERROR(CheckAttachmentPath(f.path, source + ": " + f.field));
    if (attached.count(f.path) == 0)
      return Status::InvalidArgument(source + ": " + f.field + " names " + Quoted(f.path) +
                                     ", which is not attached (files)");
    named.insert(f.path);
    for (const std::string& side : SidecarFiles(f.path)) named.insert(side);
  }
  for (size_t i = 0; i < files.size(); ++i)
    if (named.count(files[i].first) == 0)
      return Status::InvalidArgument("files[" + std::to_string(i) + "].path = " +
                                     Quoted(files[i].first) + " is not named by the scene "
                                     "(walls' \"stl\" and \"file\", insertion blocks' \"file\" "
                                     "and \"release.polygon\")");
  return scene;
}

Result<std::string> SetSceneField(std::string_view text, const std::string& source,
                                  const std::string& field, const std::string& value) {
  Result<Json> root = ParseJson(text, source);
  if (!root.ok()) return root.status();
  Result<Json> v = ParseJson(value, field + " value");
  if (!v.ok()) return v.status();
  DEM_RETURN_IF_ERROR(SetJsonPath(&*root, field, std::move(*v)));
  return WriteJson(*root);
}

Result<std::vector<SceneVariant>> ExpandSceneSweep(
    std::string_view text, const std::string& source, const std::vector<VaryField>& vary,
    const std::vector<std::pair<std::string, int64_t>>& files) {
  DEM_RETURN_IF_ERROR(ValidateSceneInput(text, source, files).status());
  if (vary.empty()) return Status::InvalidArgument("vary is empty: give at least one field");
  if (vary.size() > static_cast<size_t>(kMaxVaryFields))
    return Status::InvalidArgument("vary has " + std::to_string(vary.size()) +
                                   " fields; at most " + std::to_string(kMaxVaryFields));
  Result<Json> root = ParseJson(text, source);
  if (!root.ok()) return root.status();
  // Every value parsed once, and every field's path checked against the base scene.
  std::vector<std::vector<Json>> values(vary.size());
  double cases = 1;
  std::set<std::string> fields;
  for (size_t f = 0; f < vary.size(); ++f) {
    const std::string at = "vary[" + std::to_string(f) + "]";
    if (!fields.insert(vary[f].field).second)
      return Status::InvalidArgument(at + ".field = " + Quoted(vary[f].field) +
                                     " is varied twice");
    if (vary[f].values.empty() || vary[f].values.size() > static_cast<size_t>(kMaxVaryValues))
      return Status::InvalidArgument(at + ".values has " + std::to_string(vary[f].values.size()) +
                                     " values; 1 to " + std::to_string(kMaxVaryValues) +
                                     " allowed");
    for (size_t k = 0; k < vary[f].values.size(); ++k) {
      Result<Json> v = ParseJson(vary[f].values[k],
                                 at + ".values[" + std::to_string(k) + "]");
      if (!v.ok()) return v.status();
      values[f].push_back(std::move(*v));
    }
    Json probe = *root;
    const Status st = SetJsonPath(&probe, vary[f].field, values[f][0]);
    if (!st.ok()) return Status::InvalidArgument(at + ".field: " + st.message());
    cases *= static_cast<double>(vary[f].values.size());
  }
  if (cases > kMaxSceneSweepCases)
    return Status::InvalidArgument("vary gives " + std::to_string(static_cast<long>(cases)) +
                                   " combinations; at most " +
                                   std::to_string(kMaxSceneSweepCases) + " allowed");
  if (cases * static_cast<double>(text.size()) > kMaxSweepTextBytes)
    return Status::InvalidArgument(
        "vary gives " + std::to_string(static_cast<long>(cases)) + " cases of a " +
        std::to_string(text.size()) + "-byte scene; at most 64 MiB of scene text in all");
  std::vector<SceneVariant> out;
  std::vector<size_t> at(vary.size(), 0);
  for (long n = 0; n < static_cast<long>(cases); ++n) {
    Json tree = *root;
    SceneVariant v;
    int replicate = 0;
    for (size_t f = 0; f < vary.size(); ++f) {
      DEM_RETURN_IF_ERROR(SetJsonPath(&tree, vary[f].field, values[f][at[f]]));
      v.values.emplace_back(vary[f].field, vary[f].values[at[f]]);
      if (vary[f].replicates)
        replicate = replicate * static_cast<int>(vary[f].values.size()) + static_cast<int>(at[f]);
    }
    v.replicate = replicate;
    v.text = WriteJson(tree);
    const Result<Scene> parsed = ValidateSceneInput(v.text, source, files);
    if (!parsed.ok()) {
      std::string combo;
      for (const auto& [field, value] : v.values)
        combo += (combo.empty() ? "" : ", ") + field + " = " + value.substr(0, 80);
      // The position is in the rewritten text, not the user's file: left out.
      std::string why = parsed.status().message();
      if (const size_t at = why.rfind(" (line "); at != std::string::npos && why.back() == ')')
        why.erase(at);
      return Status::InvalidArgument("with " + combo + ": " + why);
    }
    out.push_back(std::move(v));
    // The next combination: the last field fastest.
    for (size_t f = vary.size(); f-- > 0;) {
      if (++at[f] < vary[f].values.size()) break;
      at[f] = 0;
    }
  }
  return out;
}

}  // namespace dem::scene
