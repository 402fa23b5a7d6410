// Text from outside in messages and records: valid UTF-8, and a value shown cut.
#ifndef DEMSVC_MODEL_TEXT_H_
#define DEMSVC_MODEL_TEXT_H_

#include <string>
#include <string_view>

namespace dem {

// `s` as valid UTF-8 (what a proto string must hold): each byte that does not begin a
// well-formed sequence becomes U+FFFD. Cut to at most `max_bytes` at a character boundary.
// A reason cut inside a character made every listing that held its case fail to serialize.
std::string Utf8Clean(std::string_view s, size_t max_bytes = std::string::npos);

// A value from a request as an error message shows it: quoted, cut to 64 bytes (at a character
// boundary) with its full length after, so that a megabyte sent comes back as a line and the
// reply stays within gRPC's size limits, e.g. "xxxx..." (1048576 bytes).
std::string Shown(std::string_view s);

// A number as a message shows it: the shortest of %g's forms ("45", "1e-300", "nan").
std::string ShortNumber(double v);

// "FIELD = VALUE is out of range; allowed RANGE": how every range check of the service words it.
std::string OutOfRangeMessage(std::string_view field, std::string_view value,
                              std::string_view range);

}  // namespace dem

#endif  // DEMSVC_MODEL_TEXT_H_
