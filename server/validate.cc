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
  const std::string p = path.empty() ? "" : path + ".";
  const Result<scenario::CaseSpec> spec = CaseFromProto(c, p);
  if (!spec.ok()) return spec.status();
  return check_coordinates ? spec->Validate(p) : spec->ValidateBase(p);
}

Status ValidateSweep(const v1::SweepSpec& s, const std::string& path) {
  const std::string p = path.empty() ? "" : path + ".";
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
