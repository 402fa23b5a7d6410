// Case files: a flume case (model/case_spec.h) as JSON, read with the scene format's reader, so
// that a bad field is named by its place in the file; the rules are CaseSpec::Validate's.
#ifndef DEMSVC_WORKER_SCENARIO_CASE_FILE_H_
#define DEMSVC_WORKER_SCENARIO_CASE_FILE_H_

#include <string>
#include <string_view>

#include "model/case_spec.h"
#include "model/status.h"

namespace dem::scenario {

// Parses a case from JSON text and validates it; `source` names it in messages.
Result<CaseSpec> ParseCase(std::string_view text, const std::string& source);
// Reads and parses a case file.
Result<CaseSpec> LoadCase(const std::string& path);
// True when a JSON document looks like a case (has slope_deg or stone_pct), not a scene.
bool LooksLikeCase(std::string_view text);

}  // namespace dem::scenario

#endif  // DEMSVC_WORKER_SCENARIO_CASE_FILE_H_
