// demd's request validation: the first byte picks a case or a sweep, the rest is parsed as
// its protobuf message and checked as SubmitCase and SubmitSweep check it; what demd shows of
// the values (Shown) must be valid UTF-8 of bounded size.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "server/convert.h"
#include "server/validate.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) {
    dem::v1::SweepSpec s;
    if (!s.ParseFromString(bytes)) return 0;
    const dem::Status st = dem::server::ValidateSweep(s, "spec");
    if (!st.ok() && st.message().size() > 4096) std::abort();  // errors are a line, not a dump
  } else {
    dem::v1::CaseSpec c;
    if (!c.ParseFromString(bytes)) return 0;
    const dem::Status st = dem::server::ValidateCase(c, "spec", true);
    if (!st.ok() && st.message().size() > 4096) std::abort();
    const std::string shown = dem::Shown(c.preset());
    if (shown.size() > 64 + 40 || dem::Utf8Clean(shown) != shown) std::abort();
  }
  return 0;
}
