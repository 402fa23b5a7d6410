// Case files (the JSON of `dem-worker run CASE.json`): parse, then the flume parameters and
// their size check, as the worker does before building anything.
#include <cstdint>
#include <string_view>

#include "worker/scenario/case_file.h"
#include "model/flume_params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  dem::Result<dem::scenario::CaseSpec> c = dem::scenario::ParseCase(text, "fuzz.json");
  if (!c.ok()) return 0;
  dem::Result<dem::scenario::FlumeParams> p = c->Params();
  if (p.ok()) (void)dem::scenario::CheckSize(c->stone_pct, *p);
  return 0;
}
