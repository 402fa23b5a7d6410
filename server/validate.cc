#include "server/validate.h"

#include <google/protobuf/unknown_field_set.h>

#include <cmath>
#include <sstream>

#include "server/convert.h"
#include "worker/scenario/flume_params.h"

namespace dem::server {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Status OutOfRange(const std::string& field, double v, const std::string& range) {
  return Status::InvalidArgument(field + " = " + Num(v) + " is out of range; allowed " + range);
}

// The case's flume parameters: its preset with its overrides, each checked by the flume's own
// table and ranges.
Result<scenario::FlumeParams> ParamsOf(const v1::CaseSpec& c, const std::string& p) {
  const scenario::Preset* preset = scenario::FindPreset(PresetOrDefault(c));
  if (preset == nullptr) {
    return Status::InvalidArgument(p + "preset = " + Shown(c.preset()) + " is unknown; allowed " +
                                   scenario::PresetNames());
  }
  scenario::FlumeParams params = preset->params;
  const google::protobuf::Message& o = c.overrides();
  // An override this demd does not know (a newer client's) is refused, not dropped: the case
  // would run with the preset's value instead of the one asked for.
  const google::protobuf::UnknownFieldSet& unknown = o.GetReflection()->GetUnknownFields(o);
  if (!unknown.empty())
    return Status::InvalidArgument(p + "overrides holds field number " +
                                   std::to_string(unknown.field(0).number()) +
                                   ", unknown to this demd (an override of a newer release?); "
                                   "upgrade demd or leave it out");
  const google::protobuf::Reflection* r = o.GetReflection();
  const google::protobuf::Descriptor* d = o.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const google::protobuf::FieldDescriptor* f = d->field(i);
    if (!r->HasField(o, f)) continue;
    const double v = r->GetDouble(o, f);
    const std::string field = p + "overrides." + f->name();
    if (!std::isfinite(v)) return Status::InvalidArgument(field + " must be a finite number");
    DEM_RETURN_IF_ERROR(scenario::ApplyOverride(&params, f->name(), v).WithPrefix(field));
  }
  // Validate() starts its message with the field's name: make that the field's full path.
  const Status st = params.Validate();
  if (!st.ok())
    return Status::InvalidArgument(p + "overrides." + st.message() + " (preset " +
                                   preset->name + " with these overrides)");
  return params;
}

// What the case implies (particles, memory, steps), refused as the worker refuses it before
// allocating (scenario::CheckSize, the same function).
Status CheckSizeOf(const v1::CaseSpec& c, const scenario::FlumeParams& params, double stone_pct,
                   const std::string& p) {
  const Status st = scenario::CheckSize(stone_pct, params);
  if (st.ok()) return st;
  return Status::InvalidArgument(p + "overrides: " + st.message() + " (preset " +
                                 PresetOrDefault(c) + ", stone_pct " + Num(stone_pct) + ")");
}

}  // namespace

std::string PresetOrDefault(const v1::CaseSpec& c) {
  return c.preset().empty() ? scenario::kDefaultPreset : c.preset();
}

Status ValidateCase(const v1::CaseSpec& c, const std::string& path, bool check_coordinates) {
  const std::string p = path.empty() ? "" : path + ".";
  if (check_coordinates) {
    if (!std::isfinite(c.slope_deg()) || c.slope_deg() <= 0 || c.slope_deg() >= 90)
      return OutOfRange(p + "slope_deg", c.slope_deg(), "(0, 90) degrees");
    if (!std::isfinite(c.stone_pct()) || c.stone_pct() < 0 || c.stone_pct() > 100)
      return OutOfRange(p + "stone_pct", c.stone_pct(), "[0, 100] %");
    if (c.replicate() < 0 || c.replicate() > scenario::kMaxReplicate)
      return OutOfRange(p + "replicate", c.replicate(),
                        "[0, " + std::to_string(scenario::kMaxReplicate) + "]");
  }
  if (c.has_seed() && (c.seed() < 0 || c.seed() > scenario::kMaxSeed))
    return OutOfRange(p + "seed", static_cast<double>(c.seed()), "[0, 2^53]");
  const Result<scenario::FlumeParams> params = ParamsOf(c, p);
  if (!params.ok()) return params.status();
  // A sweep's base has no stone content of its own: ValidateSweep checks each of its own.
  if (check_coordinates) return CheckSizeOf(c, *params, c.stone_pct(), p);
  return Status::Ok();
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
    const double v = s.slopes_deg(i);
    if (!std::isfinite(v) || v <= 0 || v >= 90)
      return OutOfRange(p + "slopes_deg[" + std::to_string(i) + "]", v, "(0, 90) degrees");
  }
  for (int i = 0; i < s.stone_pcts_size(); ++i) {
    const double v = s.stone_pcts(i);
    if (!std::isfinite(v) || v < 0 || v > 100)
      return OutOfRange(p + "stone_pcts[" + std::to_string(i) + "]", v, "[0, 100] %");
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
  DEM_RETURN_IF_ERROR(ValidateCase(s.base(), p + "base", /*check_coordinates=*/false));
  // Case r's seed is the base's + r (SubmitSweep): it must stay within the seeds' range.
  if (s.base().has_seed() && s.base().seed() > scenario::kMaxSeed - std::max(1, s.replicates()) + 1)
    return Status::InvalidArgument(p + "base.seed = " + std::to_string(s.base().seed()) +
                                   " + replicates - 1 passes 2^53, the seeds' limit");
  const Result<scenario::FlumeParams> params = ParamsOf(s.base(), p + "base.");
  if (!params.ok()) return params.status();
  for (double stone : s.stone_pcts())
    DEM_RETURN_IF_ERROR(CheckSizeOf(s.base(), *params, stone, p + "base."));
  return Status::Ok();
}

Status ValidateIdempotencyKey(const std::string& key) {
  if (key.size() > kMaxKeyLength)
    return Status::InvalidArgument("idempotency_key is " + std::to_string(key.size()) +
                                   " characters long; at most 128 allowed");
  return Status::Ok();
}

}  // namespace dem::server
