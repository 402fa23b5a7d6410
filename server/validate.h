// Request validation for demd: every field a client sends is checked here before anything is
// stored. Messages name the field by its path in the request (e.g. "spec.overrides.
// restitution") and the allowed range. A case's rules are the model's own
// (scenario::CaseSpec::Validate, model/case_spec.h), which the worker applies too, so demd and
// the worker agree on what is valid by construction; a sweep's lists are checked here.
#ifndef DEMSVC_SERVER_VALIDATE_H_
#define DEMSVC_SERVER_VALIDATE_H_

#include <string>
#include <vector>

#include "dem/v1/case.pb.h"
#include "model/status.h"
#include "worker/scene/scene_input.h"

namespace dem::server {

inline constexpr int kMaxSweepCases = 10000;
inline constexpr int kMaxListValues = 64;
inline constexpr int kMaxReplicates = 100;
inline constexpr size_t kMaxKeyLength = 128;

// `path` prefixes field names in messages ("spec", "spec.base"). A case with a scene is
// checked by the scene's rules (ValidateSceneCase).
Status ValidateCase(const v1::CaseSpec& c, const std::string& path, bool check_coordinates);
// A sweep of flume cases (a scene sweep: ExpandSceneSweep).
Status ValidateSweep(const v1::SweepSpec& s, const std::string& path);

// A scene case (c.scene set): the flume's fields unset, the name's length, and the scene with
// its files by the worker's own parser and the service's rules (scene::ValidateSceneInput).
// `values_allowed`: a sweep's case, whose scene.values demd set.
Status ValidateSceneCase(const v1::CaseSpec& c, const std::string& path,
                         bool values_allowed = false);
// A scene sweep (s.base.scene set): the flume's lists empty, each vary entry, and every
// combination's scene (scene::ExpandSceneSweep), which it returns.
Result<std::vector<scene::SceneVariant>> ExpandSceneSweep(const v1::SweepSpec& s,
                                                          const std::string& path);
Status ValidateIdempotencyKey(const std::string& key);

// The preset's name with the default applied ("" -> scenario::kDefaultPreset).
std::string PresetOrDefault(const v1::CaseSpec& c);

}  // namespace dem::server

#endif  // DEMSVC_SERVER_VALIDATE_H_
