#include "model/case_spec.h"

#include <cmath>

#include "model/text.h"

namespace dem::scenario {
namespace {

Status OutOfRange(std::string_view path, const char* field, const std::string& value,
                  const std::string& range) {
  return Status::InvalidArgument(OutOfRangeMessage(std::string(path) + field, value, range));
}

}  // namespace

bool SlopeInRange(double slope_deg) { return slope_deg > 0 && slope_deg < 90; }
bool StoneInRange(double stone_pct) { return stone_pct >= 0 && stone_pct <= 100; }

Status CaseSpec::ValidateBase(std::string_view path) const {
  if (seed && (*seed < 0 || *seed > kMaxSeed))
    return OutOfRange(path, "seed", std::to_string(*seed), "[0, 2^53]");
  const Preset* p = FindPreset(preset);
  if (p == nullptr)
    return Status::InvalidArgument(std::string(path) + "preset = " + Shown(preset) +
                                   " is unknown; allowed " + PresetNames());
  FlumeParams params = p->params;
  for (const auto& [name, value] : overrides) {
    const std::string field = std::string(path) + "overrides." + name;
    if (!std::isfinite(value)) return Status::InvalidArgument(field + " must be a finite number");
    DEM_RETURN_IF_ERROR(ApplyOverride(&params, name, value).WithPrefix(field));
  }
  // FlumeParams::Validate starts its message with the field's name.
  const Status st = params.Validate();
  if (!st.ok())
    return Status::InvalidArgument(std::string(path) + "overrides." + st.message() +
                                   " (preset " + preset +
                                   (overrides.empty() ? ")" : " with these overrides)"));
  return Status::Ok();
}

Status CaseSpec::Validate(std::string_view path) const {
  if (!SlopeInRange(slope_deg))
    return OutOfRange(path, "slope_deg", ShortNumber(slope_deg), kSlopeRange);
  if (!StoneInRange(stone_pct))
    return OutOfRange(path, "stone_pct", ShortNumber(stone_pct), kStoneRange);
  if (replicate < 0 || replicate > kMaxReplicate)
    return OutOfRange(path, "replicate", std::to_string(replicate),
                      "[0, " + std::to_string(kMaxReplicate) + "]");
  DEM_RETURN_IF_ERROR(ValidateBase(path));
  FlumeParams params = FindPreset(preset)->params;
  for (const auto& [name, value] : overrides) (void)ApplyOverride(&params, name, value);
  const Status size = CheckSize(stone_pct, params);
  if (!size.ok())
    return Status::InvalidArgument(std::string(path) + "overrides: " + size.message() +
                                   " (preset " + preset + ", stone_pct " +
                                   ShortNumber(stone_pct) + ")");
  return Status::Ok();
}

Result<FlumeParams> CaseSpec::Params(std::string_view path) const {
  DEM_RETURN_IF_ERROR(Validate(path));
  FlumeParams p = FindPreset(preset)->params;
  for (const auto& [name, value] : overrides) (void)ApplyOverride(&p, name, value);
  return p;
}

}  // namespace dem::scenario
