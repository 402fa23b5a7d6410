#include "model/text.h"

#include <sstream>

namespace dem {

namespace {

// The length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlong forms, no
// surrogates, at most U+10FFFF), or 0.
size_t Utf8Length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  size_t n;
  unsigned char lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

}  // namespace

std::string Utf8Clean(std::string_view s, size_t max_bytes) {
  static constexpr std::string_view kReplacement = "\xEF\xBF\xBD";
  std::string out;
  for (size_t i = 0; i < s.size();) {
    const size_t n = Utf8Length(s, i);
    const std::string_view piece = n > 0 ? s.substr(i, n) : kReplacement;
    if (out.size() + piece.size() > max_bytes) break;
    out += piece;
    i += n > 0 ? n : 1;
  }
  return out;
}

std::string Shown(std::string_view s) {
  constexpr size_t kShown = 64;
  std::string out(1, '"');
  out += Utf8Clean(s, kShown);
  if (s.size() > kShown) out += "...";
  out += '"';
  if (s.size() > kShown) out += " (" + std::to_string(s.size()) + " bytes)";
  return out;
}

std::string ShortNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string OutOfRangeMessage(std::string_view field, std::string_view value,
                              std::string_view range) {
  return std::string(field) + " = " + std::string(value) + " is out of range; allowed " +
         std::string(range);
}

}  // namespace dem
