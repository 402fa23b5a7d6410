#include "worker/scenario/case_file.h"

#include "worker/scene/json.h"
#include "worker/scene/json_reader.h"

namespace dem::scenario {

Result<CaseSpec> ParseCase(std::string_view text, const std::string& source) {
  using scene::NumberRange;
  Result<scene::Json> json = scene::ParseJson(text, source);
  if (!json.ok()) return json.status();
  const scene::JsonNode root(&*json, &source, "");
  Result<scene::ObjectReader> r = scene::ObjectReader::Open(
      root, {"slope_deg", "stone_pct", "replicate", "preset", "seed", "overrides"});
  if (!r.ok()) return r.status();
  // The file's types are read here; the rules (ranges, preset, overrides, size) are
  // CaseSpec::Validate's, the same as demd's and the worker's.
  CaseSpec c;
  DEM_RETURN_IF_ERROR(r->RequiredNumber("slope_deg", NumberRange::Any(), &c.slope_deg));
  DEM_RETURN_IF_ERROR(r->RequiredNumber("stone_pct", NumberRange::Any(), &c.stone_pct));
  // Whole numbers are read within the rule's own bounds (the same constants), so that a
  // fraction is told the range that applies.
  DEM_RETURN_IF_ERROR(r->Integer("replicate", 0, kMaxReplicate, &c.replicate));
  DEM_RETURN_IF_ERROR(r->String("preset", &c.preset));
  if (auto seed = r->Get("seed")) {
    Result<long> v = seed->Integer(0, kMaxSeed);
    if (!v.ok()) return v.status();
    c.seed = *v;
  }
  if (auto ov = r->Get("overrides")) {
    if (!ov->value().is_object()) return ov->Error("must be an object of parameter: number");
    for (const auto& [key, value] : ov->value().members()) {
      Result<double> v = ov->Member(value, key).Number(NumberRange::Any());
      if (!v.ok()) return v.status();
      c.overrides.emplace_back(key, *v);
    }
  }
  DEM_RETURN_IF_ERROR(c.Validate().WithPrefix(source));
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
