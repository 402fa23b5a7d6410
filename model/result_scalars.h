// The scalars of a case's result: one table (name, unit, label, definition) from which
// result.json's scalar keys, the API's DepositResult.scalars, `demctl results --csv`'s columns
// and demctl's text table are all produced, so that they cannot drift apart (issue 19: the CSV
// carried 8 of result.json's scalars). The worker fills a value for every row
// (worker/scenario/result_files.cc; tests/scenario/result_scalars_test.cc checks the names).
#ifndef DEMSVC_MODEL_RESULT_SCALARS_H_
#define DEMSVC_MODEL_RESULT_SCALARS_H_

#include <span>
#include <string_view>

namespace dem {

struct ResultScalar {
  const char* name;        // the key in result.json, DepositResult.scalars and the CSV header
  const char* unit;        // SI: "m", "m^2", "deg", "kg", "s", "N", "N s"; "1" for a count
  const char* label;       // a few words for tables
  const char* definition;  // what is measured (docs/flume.md gives the full rule)
  bool summary;            // shown in demctl's text table of one case
};

// Every scalar, in the order tables and CSV columns show them.
std::span<const ResultScalar> ResultScalars();

// The row named `name`, or nullptr.
const ResultScalar* FindResultScalar(std::string_view name);

}  // namespace dem

#endif  // DEMSVC_MODEL_RESULT_SCALARS_H_
