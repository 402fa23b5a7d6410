#include "server/validate.h"

#include <cmath>

#include "model/case_proto.h"
#include "model/case_spec.h"
#include "server/convert.h"

namespace dem::server {
namespace {

Status OutOfRange(const std::string& field, double v, const std::string& range) {
  return Status::InvalidArgument(OutOfRangeMessage(field, ShortNumber(v), range));
}

}  // namespace

std::string PresetOrDefault(const v1::CaseSpec& c) {
  return c.preset().empty() ? scenario::kDefaultPreset : c.preset();
}

// The case's rules are the model's (scenario::CaseSpec::Validate), which the worker and
// `dem-worker run` apply too: demd only reads the message into it.
Status ValidateCase(const v1::CaseSpec& c, const std::string& path, bool check_coordinates) {
  if (c.has_scene()) return ValidateSceneCase(c, path);
  const std::string p = path.empty() ? "" : path + ".";
  const Result<scenario::CaseSpec> spec = CaseFromProto(c, p);
  if (!spec.ok()) return spec.status();
  return check_coordinates ? spec->Validate(p) : spec->ValidateBase(p);
}

namespace {

Status CheckNameAndLabels(const v1::SweepSpec& s, const std::string& p) {
  if (s.name().size() > 200)
    return Status::InvalidArgument(p + "name is " + std::to_string(s.name().size()) +
                                   " characters long; at most 200 allowed");
  if (s.labels_size() > 32)
    return Status::InvalidArgument(p + "labels has " + std::to_string(s.labels_size()) +
                                   " entries; at most 32 allowed");
  for (const auto& [k, v] : s.labels()) {
    if (k.empty() || k.size() > 100 || v.size() > 100)
      return Status::InvalidArgument(p + "labels[" + Shown(k) +
                                     "]: keys must be 1-100 characters, values at most 100");
  }
  return Status::Ok();
}

// The attached files' paths and sizes, as scene::ValidateSceneInput takes them.
std::vector<std::pair<std::string, int64_t>> FileList(const v1::SceneSpec& s) {
  std::vector<std::pair<std::string, int64_t>> out;
  for (const v1::SceneFile& f : s.files())
    out.emplace_back(f.path(), static_cast<int64_t>(f.data().size()));
  return out;
}

// A scene case's own fields: the flume's unset, the name's length; messages prefixed by `p`.
Status CheckSceneCaseFields(const v1::CaseSpec& c, const std::string& p, bool values_allowed) {
  auto flume_field = [&](const char* field) {
    return Status::InvalidArgument(p + field + " is a flume case's; a scene case (" + p +
                                   "scene set) leaves it unset");
  };
  if (c.slope_deg() != 0) return flume_field("slope_deg");
  if (c.stone_pct() != 0) return flume_field("stone_pct");
  if (c.has_seed()) return flume_field("seed");
  if (!c.preset().empty()) return flume_field("preset");
  if (c.has_overrides() && c.overrides().ByteSizeLong() > 0) return flume_field("overrides");
  if (!values_allowed && c.replicate() != 0) return flume_field("replicate");
  const v1::SceneSpec& s = c.scene();
  if (s.name().size() > 200)
    return Status::InvalidArgument(p + "scene.name is " + std::to_string(s.name().size()) +
                                   " characters long; at most 200 allowed");
  if (!values_allowed && !s.values().empty())
    return Status::InvalidArgument(p + "scene.values is set by demd for a scene sweep's "
                                       "cases; leave it empty");
  if (s.scene_json().empty())
    return Status::InvalidArgument(p + "scene.scene_json is empty: give the scene file's text");
  return Status::Ok();
}

// A scene's own messages name its fields ("walls[0].stl"), the attachment rules name
// "files[i].path": both under "<p>scene.".
Status Prefixed(const Status& st, const std::string& p) {
  if (st.ok()) return st;
  const std::string& m = st.message();
  // The parser's messages start with the source name, which is already the full path.
  if (m.rfind(p + "scene.scene_json", 0) == 0) return st;
  return Status::InvalidArgument(p + "scene." + m);
}

}  // namespace

Status ValidateSceneCase(const v1::CaseSpec& c, const std::string& path, bool values_allowed) {
  const std::string p = path.empty() ? "" : path + ".";
  DEM_RETURN_IF_ERROR(CheckSceneCaseFields(c, p, values_allowed));
  return Prefixed(
      scene::ValidateSceneInput(c.scene().scene_json(), p + "scene.scene_json",
                                FileList(c.scene()))
          .status(),
      p);
}

Result<std::vector<scene::SceneVariant>> ExpandSceneSweep(const v1::SweepSpec& s,
                                                          const std::string& path) {
  const std::string p = path.empty() ? "" : path + ".";
  DEM_RETURN_IF_ERROR(CheckNameAndLabels(s, p));
  auto flume_list = [&](const char* field) {
    return Status::InvalidArgument(p + field + " is a flume sweep's; a scene sweep (" + p +
                                   "base.scene set) gives its cases by " + p + "vary");
  };
  if (s.slopes_deg_size() > 0) return flume_list("slopes_deg");
  if (s.stone_pcts_size() > 0) return flume_list("stone_pcts");
  if (s.replicates() > 1)
    return Status::InvalidArgument(p + "replicates is a flume sweep's; a scene sweep's "
                                       "replicates are a vary entry with replicates = true");
  DEM_RETURN_IF_ERROR(CheckSceneCaseFields(s.base(), p + "base.", false));
  std::vector<scene::VaryField> vary;
  for (int i = 0; i < s.vary_size(); ++i) {
    scene::VaryField f;
    f.field = s.vary(i).field();
    f.values.assign(s.vary(i).values().begin(), s.vary(i).values().end());
    f.replicates = s.vary(i).replicates();
    vary.push_back(std::move(f));
  }
  Result<std::vector<scene::SceneVariant>> out = scene::ExpandSceneSweep(
      s.base().scene().scene_json(), p + "base.scene.scene_json", vary,
      FileList(s.base().scene()));
  if (!out.ok()) {
    const std::string& m = out.status().message();
    if (m.rfind("vary", 0) == 0) return Status::InvalidArgument(p + m);
    if (m.rfind("with ", 0) == 0) return Status::InvalidArgument(p + "vary: " + m);
    return Prefixed(out.status(), p + "base.");
  }
  return out;
}

Status ValidateSweep(const v1::SweepSpec& s, const std::string& path) {
  const std::string p = path.empty() ? "" : path + ".";
  if (s.vary_size() > 0)
    return Status::InvalidArgument(p + "vary is a scene sweep's; set " + p +
                                   "base.scene for one");
  DEM_RETURN_IF_ERROR(CheckNameAndLabels(s, p));
  auto check_list = [&](const auto& list, const std::string& field) -> Status {
    if (list.empty() || list.size() > kMaxListValues)
      return Status::InvalidArgument(p + field + " has " + std::to_string(list.size()) +
                                     " values; 1 to " + std::to_string(kMaxListValues) +
                                     " allowed");
    return Status::Ok();
  };
  DEM_RETURN_IF_ERROR(check_list(s.slopes_deg(), "slopes_deg"));
  DEM_RETURN_IF_ERROR(check_list(s.stone_pcts(), "stone_pcts"));
  for (int i = 0; i < s.slopes_deg_size(); ++i) {
    if (!scenario::SlopeInRange(s.slopes_deg(i)))
      return OutOfRange(p + "slopes_deg[" + std::to_string(i) + "]", s.slopes_deg(i),
                        scenario::kSlopeRange);
  }
  for (int i = 0; i < s.stone_pcts_size(); ++i) {
    if (!scenario::StoneInRange(s.stone_pcts(i)))
      return OutOfRange(p + "stone_pcts[" + std::to_string(i) + "]", s.stone_pcts(i),
                        scenario::kStoneRange);
  }
  if (s.replicates() < 0 || s.replicates() > kMaxReplicates)
    return OutOfRange(p + "replicates", s.replicates(),
                      "1 to " + std::to_string(kMaxReplicates) + " (0 means 1)");
  const long total = static_cast<long>(s.slopes_deg_size()) * s.stone_pcts_size() *
                     std::max(1, s.replicates());
  if (total > kMaxSweepCases)
    return Status::InvalidArgument(p + "slopes_deg x stone_pcts x replicates = " +
                                   std::to_string(total) + " cases; at most " +
                                   std::to_string(kMaxSweepCases) + " allowed");
  const Result<scenario::CaseSpec> base = CaseFromProto(s.base(), p + "base.");
  if (!base.ok()) return base.status();
  DEM_RETURN_IF_ERROR(base->ValidateBase(p + "base."));
  // Case r's seed is the base's + r (SubmitSweep): it must stay within the seeds' range.
  if (base->seed && *base->seed > scenario::kMaxSeed - std::max(1, s.replicates()) + 1)
    return Status::InvalidArgument(p + "base.seed = " + std::to_string(*base->seed) +
                                   " + replicates - 1 passes 2^53, the seeds' limit");
  // Each case of the sweep by the case's own rules (the size depends on the stone content).
  scenario::CaseSpec k = *base;
  k.slope_deg = s.slopes_deg(0);
  k.replicate = 0;
  for (double stone : s.stone_pcts()) {
    k.stone_pct = stone;
    DEM_RETURN_IF_ERROR(k.Validate(p + "base."));
  }
  return Status::Ok();
}

Status ValidateIdempotencyKey(const std::string& key) {
  if (key.size() > kMaxKeyLength)
    return Status::InvalidArgument("idempotency_key is " + std::to_string(key.size()) +
                                   " characters long; at most 128 allowed");
  return Status::Ok();
}

}  // namespace dem::server
