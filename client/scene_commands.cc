// demctl submit-scene: the user's own scene (docs/scene-format.md) with the files it names, as
// one case or, with --vary / --replicate, as a scene sweep (docs/scenes-service.md).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "client/cli.h"
#include "client/commands.h"
#include "client/format.h"
#include "client/watch.h"
#include "worker/scene/scene_input.h"

namespace dem::cli {

const char kSubmitSceneUsage[] =
    "usage: demctl submit-scene SCENE.json [options]\n"
    "\n"
    "Queues a scene of your own (docs/scene-format.md) with every file it names (walls'\n"
    "\"stl\" meshes, insertion blocks' \"file\" packings; paths relative to the scene file and\n"
    "within its folder). demd checks it with the worker's own parser. Prints the case's id\n"
    "(c-N); with --vary or --replicate, the sweep's (s-N): one case per combination.\n"
    "\n"
    "options:\n"
    "  --name TEXT              a name for listings (default: the file's name)\n"
    "  --vary FIELD=V1,V2,...   one case per value of FIELD, a path into the scene, e.g.\n"
    "                           --vary default_interaction.sliding_friction=0.3,0.4,0.5\n"
    "                           (values are JSON: 0.3, \"text\", true, [1,2]; a value that is not\n"
    "                           JSON is taken as a string); repeatable: every combination\n"
    "  --replicate FIELD=V1,... as --vary, but replicates (e.g. insertion[0].seed=1,2,3): the\n"
    "                           sweep's statistics pool over them\n"
    "  --key KEY                idempotency key: submitting again with it returns the first one\n"
    "  --wait                   follow the progress, then print the results\n"
    "  --json                   print the submitted object as JSON (with its id)\n"
    "\n"
    "connection: --server HOST:PORT ($DEMCTL_SERVER, default 127.0.0.1:50051), --token T\n"
    "            ($DEMCTL_TOKEN), --tls-ca FILE ($DEMCTL_TLS_CA: connect with TLS)\n";

namespace {

namespace fs = std::filesystem;

bool ReadFile(const fs::path& path, std::string* out, std::string* err) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    *err = path.string() + ": not a readable file";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in && !in.eof()) {
    *err = path.string() + ": cannot read";
    return false;
  }
  *out = s.str();
  return true;
}

// "FIELD=V1,V2,..." split at the commas outside brackets, braces and strings; each value as
// JSON if it parses, else as a JSON string.
bool ParseVary(const std::string& flag, const std::string& text, v1::SceneVary* out,
               std::string* err) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    *err = flag + " expects FIELD=V1,V2,..., got '" + text + "'";
    return false;
  }
  out->set_field(text.substr(0, eq));
  std::vector<std::string> values;
  std::string cur;
  int depth = 0;
  bool in_string = false, escaped = false;
  for (char c : text.substr(eq + 1)) {
    if (in_string) {
      cur += c;
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == ',' && depth == 0) {
      values.push_back(cur);
      cur.clear();
      continue;
    }
    cur += c;
  }
  values.push_back(cur);
  for (const std::string& v : values) {
    if (v.empty()) {
      *err = flag + " " + out->field() + ": an empty value (two commas, or one at the end)";
      return false;
    }
    // JSON as it is, else a string ("--vary templates[0].material=rock,sand").
    std::string quoted = "\"";
    for (char c : v) {
      if (c == '"' || c == '\\') quoted += '\\';
      quoted += c;
    }
    quoted += "\"";
    Result<std::string> probe = scene::SetSceneField("{}", "probe", "x", v);
    out->add_values(probe.ok() ? v : quoted);
  }
  return true;
}

}  // namespace

int SubmitScene(const std::vector<std::string>& argv) {
  Args a(argv, {"wait", "json"});
  if (a.Has("help")) return std::fputs(kSubmitSceneUsage, stdout), kOk;
  std::string err = a.error();
  if (err.empty()) {
    const std::string unknown = UnknownFlag(a, {"name", "vary", "replicate", "key"});
    if (!unknown.empty()) err = "unknown option " + unknown;
  }
  if (err.empty() && a.positional().size() != 1) err = "expects one SCENE.json";
  std::vector<v1::SceneVary> vary;
  for (const char* flag : {"vary", "replicate"}) {
    for (const std::string& kv : a.GetAll(flag)) {
      if (!err.empty()) break;
      v1::SceneVary v;
      if (ParseVary(std::string("--") + flag, kv, &v, &err)) {
        v.set_replicates(std::string(flag) == "replicate");
        vary.push_back(v);
      }
    }
  }
  if (!err.empty()) return UsageError("submit-scene", err, kSubmitSceneUsage);
  // Problems with the files: the message alone (the command line was fine).
  const fs::path path = a.positional()[0];
  v1::SceneSpec spec;
  {
    std::string text;
    if (ReadFile(path, &text, &err)) spec.set_scene_json(text);
  }
  if (err.empty()) {
    spec.set_name(a.Has("name") ? a.Get("name") : path.filename().string());
    // Which files the scene names: the parser's own reading of it (with no base directory,
    // as demd reads it). A scene that does not parse is sent anyway: demd says what is wrong.
    Result<scene::Scene> parsed = scene::ParseScene(spec.scene_json(), path.string(), "");
    if (parsed.ok()) {
      for (const scene::NamedFile& f : scene::NamedFiles(*parsed)) {
        bool seen = false;
        for (const v1::SceneFile& g : spec.files()) seen |= g.path() == f.path;
        if (seen) continue;
        if (const dem::Status st = scene::CheckAttachmentPath(f.path, path.string() + ": " + f.field);
            !st.ok()) {
          err = st.message();
          break;
        }
        std::string bytes;
        if (!ReadFile(path.parent_path() / f.path, &bytes, &err)) {
          err = f.field + ": " + err;
          break;
        }
        v1::SceneFile* out = spec.add_files();
        out->set_path(f.path);
        out->set_data(std::move(bytes));
        // The files its format reads beside it (a grid's .prj, ...), when they are there.
        for (const std::string& side : scene::SidecarFiles(f.path)) {
          std::error_code ec;
          if (!fs::is_regular_file(path.parent_path() / side, ec)) continue;
          std::string side_bytes;
          if (!ReadFile(path.parent_path() / side, &side_bytes, &err)) break;
          v1::SceneFile* s = spec.add_files();
          s->set_path(side);
          s->set_data(std::move(side_bytes));
        }
        if (!err.empty()) break;
      }
    }
  }
  if (!err.empty()) {
    std::fprintf(stderr, "demctl submit-scene: %s\n", err.c_str());
    return kUsage;
  }

  Connection c;
  if (std::string e = Connect(a, &c); !e.empty())
    return UsageError("submit-scene", e, kSubmitSceneUsage);
  std::string id;
  if (vary.empty()) {
    v1::SubmitCaseRequest req;
    *req.mutable_spec()->mutable_scene() = spec;
    req.set_idempotency_key(a.Get("key"));
    v1::SubmitCaseResponse resp;
    const grpc::Status s = c.jobs->SubmitCase(c.Context().get(), req, &resp);
    if (!s.ok()) return RpcError("submit-scene", s, c);
    id = resp.case_().id();
    if (a.Has("json")) {
      std::printf("%s\n", ToJson(resp.case_()).c_str());
    } else {
      std::printf("%s %s: %s\n", id.c_str(),
                  resp.existed() ? "already submitted (same --key)" : "queued",
                  Describe(resp.case_().spec()).c_str());
    }
  } else {
    v1::SubmitSweepRequest req;
    req.mutable_spec()->set_name(spec.name());
    *req.mutable_spec()->mutable_base()->mutable_scene() = spec;
    for (const v1::SceneVary& v : vary) *req.mutable_spec()->add_vary() = v;
    req.set_idempotency_key(a.Get("key"));
    v1::SubmitSweepResponse resp;
    const grpc::Status s = c.jobs->SubmitSweep(c.Context().get(), req, &resp);
    if (!s.ok()) return RpcError("submit-scene", s, c);
    id = resp.sweep().id();
    if (a.Has("json")) {
      std::printf("%s\n", ToJsonWithId(resp, id).c_str());
    } else {
      std::printf("%s %s: %d scene cases (%s .. %s)\n", id.c_str(),
                  resp.existed() ? "already submitted (same --key)" : "queued",
                  resp.case_ids_size(), resp.case_ids(0).c_str(),
                  resp.case_ids(resp.case_ids_size() - 1).c_str());
    }
  }
  std::fflush(stdout);
  if (!a.Has("wait")) return kOk;
  const int outcome = Follow(c, id);
  std::vector<std::string> results_args = {id};
  if (a.Has("json")) results_args.push_back("--json");
  results_args.push_back("--server=" + c.server);
  if (!c.token.empty()) results_args.push_back("--token=" + c.token);
  if (a.Has("tls-ca")) results_args.push_back("--tls-ca=" + a.Get("tls-ca"));
  if (vary.empty() && outcome != kOk) return outcome;
  const int printed = Results(results_args);
  return outcome != kOk ? outcome : printed;
}

}  // namespace dem::cli
