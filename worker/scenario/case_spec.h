// CaseSpec: one flume case, as a case file, the API and demctl name it:
//   {"slope_deg": 45, "stone_pct": 30, "preset": "tiny", "replicate": 0,
//    "seed": 17, "overrides": {"shear_modulus_pa": 2e7}}
// slope_deg in (0, 90), stone_pct in [0, 100] (the coarse share of the total mass), replicate
// >= 0; preset one of paper, standard, medium, quick, tiny (default quick); seed, if given, replaces
// the packing seed the replicate implies (1 + replicate); overrides set FlumeParams fields by
// name on top of the preset.
#ifndef DEMSVC_WORKER_SCENARIO_CASE_SPEC_H_
#define DEMSVC_WORKER_SCENARIO_CASE_SPEC_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/status.h"
#include "worker/scenario/flume_params.h"

namespace dem::scenario {

struct CaseSpec {
  double slope_deg = 45;
  double stone_pct = 30;
  int replicate = 0;
  std::string preset = kDefaultPreset;
  long long seed = -1;  // < 0: derived from the replicate
  std::vector<std::pair<std::string, double>> overrides;

  uint64_t PackingSeed() const {
    return seed >= 0 ? static_cast<uint64_t>(seed) : 1u + static_cast<uint64_t>(replicate);
  }
  // Checks the ranges and the preset name; the message names the field.
  Status Validate() const;
  // The preset's parameters with the overrides applied, validated.
  Result<FlumeParams> Params() const;
};

// Parses a case from JSON text; `source` names it in messages.
Result<CaseSpec> ParseCase(std::string_view text, const std::string& source);
// Reads and parses a case file.
Result<CaseSpec> LoadCase(const std::string& path);
// True when a JSON document looks like a case (has slope_deg or stone_pct), not a scene.
bool LooksLikeCase(std::string_view text);

}  // namespace dem::scenario

#endif  // DEMSVC_WORKER_SCENARIO_CASE_SPEC_H_
