#include "worker/scenario/case_spec.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "worker/scene/json.h"
#include "worker/scene/json_reader.h"

namespace dem::scenario {
Status CaseSpec::Validate() const {
  using scene::FormatNumber;
  if (!(slope_deg > 0 && slope_deg < 90))
    return Status::InvalidArgument("slope_deg must be in (0, 90) degrees, got " +
                                   FormatNumber(slope_deg));
  if (!(stone_pct >= 0 && stone_pct <= 100))
    return Status::InvalidArgument("stone_pct must be in [0, 100] %, got " +
                                   FormatNumber(stone_pct));
  if (replicate < 0 || replicate > kMaxReplicate)
    return Status::InvalidArgument("replicate must be in [0, " + std::to_string(kMaxReplicate) +
                                   "], got " +
                                   std::to_string(replicate));
  if (seed > kMaxSeed)
    return Status::InvalidArgument("seed must be in [0, 2^53], got " + std::to_string(seed));
  if (FindPreset(preset) == nullptr)
    return Status::InvalidArgument("preset must be one of " + PresetNames() + ", got \"" +
                                   preset + "\"");
  return Status::Ok();
}

Result<FlumeParams> CaseSpec::Params() const {
  DEM_RETURN_IF_ERROR(Validate());
  FlumeParams p = FindPreset(preset)->params;
  for (const auto& [name, value] : overrides)
    DEM_RETURN_IF_ERROR(ApplyOverride(&p, name, value).WithPrefix("overrides"));
  DEM_RETURN_IF_ERROR(p.Validate().WithPrefix(overrides.empty() ? "preset " + preset
                                                                : "overrides"));
  return p;
}

Result<CaseSpec> ParseCase(std::string_view text, const std::string& source) {
  using scene::NumberRange;
  Result<scene::Json> json = scene::ParseJson(text, source);
  if (!json.ok()) return json.status();
  const scene::JsonNode root(&*json, &source, "");
  Result<scene::ObjectReader> r = scene::ObjectReader::Open(
      root, {"slope_deg", "stone_pct", "replicate", "preset", "seed", "overrides"});
  if (!r.ok()) return r.status();
  CaseSpec c;
  DEM_RETURN_IF_ERROR(r->RequiredNumber(
      "slope_deg", NumberRange::Interval(0, false, 90, false, "degrees"), &c.slope_deg));
  DEM_RETURN_IF_ERROR(r->RequiredNumber(
      "stone_pct", NumberRange::Interval(0, true, 100, true, "%"), &c.stone_pct));
  DEM_RETURN_IF_ERROR(r->Integer("replicate", 0, kMaxReplicate, &c.replicate));
  DEM_RETURN_IF_ERROR(r->String("preset", &c.preset));
  if (auto seed = r->Get("seed")) {
    Result<long> v = seed->Integer(0, kMaxSeed);
    if (!v.ok()) return v.status();
    c.seed = *v;
  }
  if (FindPreset(c.preset) == nullptr) {
    return r->Require("preset")->Error("must be one of " + PresetNames() + ", got \"" +
                                       c.preset + "\"");
  }
  if (auto ov = r->Get("overrides")) {
    if (!ov->value().is_object()) return ov->Error("must be an object of parameter: number");
    FlumeParams probe = FindPreset(c.preset)->params;
    for (const auto& [key, value] : ov->value().members()) {
      const scene::JsonNode field = ov->Member(value, key);
      Result<double> v = field.Number(NumberRange::Any());
      if (!v.ok()) return v.status();
      const Status known = ApplyOverride(&probe, key, *v);
      if (!known.ok()) return field.Error(known.message());
      c.overrides.emplace_back(key, *v);
    }
    const Status valid = probe.Validate();
    if (!valid.ok()) return ov->Error(valid.message());
  }
  return c;
}

Result<CaseSpec> LoadCase(const std::string& path) {
  Result<std::string> text = scene::ReadTextFile(path, "case file");
  if (!text.ok()) return text.status();
  return ParseCase(*text, path);
}

bool LooksLikeCase(std::string_view text) {
  Result<scene::Json> json = scene::ParseJson(text, "");
  if (!json.ok() || !json->is_object()) return false;
  return json->Find("slope_deg") != nullptr || json->Find("stone_pct") != nullptr;
}

}  // namespace dem::scenario
