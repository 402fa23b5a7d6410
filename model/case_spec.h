// CaseSpec: one flume case, the one model of it that demd, the worker, `dem-worker run` and
// the case files share (issue 19), with the one set of rules for a valid case (Validate).
//   {"slope_deg": 45, "stone_pct": 30, "preset": "tiny", "replicate": 0,
//    "seed": 17, "overrides": {"shear_modulus_pa": 2e7}}
// slope_deg in (0, 90) degrees, stone_pct in [0, 100] % (the coarse share of the total mass),
// replicate in [0, 1e6]; preset one of paper, standard, medium, quick, tiny (default quick);
// seed, if given, in [0, 2^53] and replaces the packing seed the replicate implies
// (1 + replicate); overrides set FlumeParams fields by name on top of the preset.
// How it is read: a case file (worker/scenario/case_file.h), the API's dem.v1.CaseSpec
// (model/case_proto.h).
#ifndef DEMSVC_MODEL_CASE_SPEC_H_
#define DEMSVC_MODEL_CASE_SPEC_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/flume_params.h"
#include "model/status.h"

namespace dem::scenario {

struct CaseSpec {
  double slope_deg = 45;
  double stone_pct = 30;
  int replicate = 0;
  std::string preset = kDefaultPreset;
  std::optional<long long> seed;  // none: derived from the replicate
  std::vector<std::pair<std::string, double>> overrides;

  uint64_t PackingSeed() const {
    return seed ? static_cast<uint64_t>(*seed) : 1u + static_cast<uint64_t>(replicate);
  }
  // Every rule of a valid case: the coordinates' ranges, the seed's, the preset's name, each
  // override by the flume's parameter table and the parameters it gives (FlumeParams::
  // Validate), and what the case implies (CheckSize: particles, memory, steps, files).
  // InvalidArgument naming the field as `path` + its name ("spec." gives "spec.slope_deg").
  Status Validate(std::string_view path = "") const;
  // The same rules without the coordinates (slope, stone content, replicate) and the size:
  // a sweep's base, whose coordinates are the sweep's lists.
  Status ValidateBase(std::string_view path = "") const;
  // The preset's parameters with the overrides applied, after Validate.
  Result<FlumeParams> Params(std::string_view path = "") const;
};

// The ranges Validate applies, for messages and tests: "(0, 90) degrees" and so on.
inline constexpr const char* kSlopeRange = "(0, 90) degrees";
inline constexpr const char* kStoneRange = "[0, 100] %";
bool SlopeInRange(double slope_deg);
bool StoneInRange(double stone_pct);

}  // namespace dem::scenario

#endif  // DEMSVC_MODEL_CASE_SPEC_H_
