#include "model/flags.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace dem {

Args::Args(const std::vector<std::string>& argv, const std::vector<std::string>& booleans)
    : booleans_(booleans) {
  bool flags_end = false;  // after "--" every argument is a positional, as POSIX has it
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (flags_end || a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    if (a == "--") {
      flags_end = true;
      continue;
    }
    std::string name = a.substr(2), value;
    const size_t eq = name.find('=');
    const bool is_bool =
        std::find(booleans.begin(), booleans.end(), name) != booleans.end() || name == "help";
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (!is_bool) {
      if (i + 1 >= argv.size()) {
        error_ = a + " needs a value";
        return;
      }
      value = argv[++i];
    }
    values_.emplace(name, value);
  }
}

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::vector<std::string> Args::GetAll(const std::string& name) const {
  std::vector<std::string> out;
  for (auto [it, end] = values_.equal_range(name); it != end; ++it) out.push_back(it->second);
  return out;
}

std::string Args::Unknown(const std::vector<std::string>& known) const {
  for (const auto& [name, value] : values_) {
    if (name == "help") continue;
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    if (std::find(booleans_.begin(), booleans_.end(), name) != booleans_.end()) continue;
    return "--" + name;
  }
  return "";
}

bool ParseDouble(const std::string& flag, const std::string& v, double* out, std::string* err) {
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || errno != 0 || !std::isfinite(d)) {
    *err = flag + " expects a number, got '" + v + "'";
    return false;
  }
  *out = d;
  return true;
}

bool ParseDoubles(const std::string& flag, const std::string& v, std::vector<double>* out,
                  std::string* err) {
  std::stringstream s(v);
  std::string item;
  out->clear();
  while (std::getline(s, item, ',')) {
    double d = 0;
    if (!ParseDouble(flag, item, &d, err)) {
      *err = flag + " expects comma-separated numbers (e.g. 30,45,65), got '" + v + "'";
      return false;
    }
    out->push_back(d);
  }
  if (out->empty()) {
    *err = flag + " expects comma-separated numbers (e.g. 30,45,65)";
    return false;
  }
  return true;
}

bool ParseInt(const std::string& flag, const std::string& v, long lo, long hi, long* out,
              std::string* err) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || n < lo || n > hi) {
    *err = flag + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got '" + v + "'";
    return false;
  }
  *out = n;
  return true;
}

bool ParseNumberIn(const std::string& flag, const std::string& v, double lo, double hi,
                   double* out, std::string* err) {
  double d = 0;
  std::ostringstream range;
  range << "[" << lo << ", " << hi << "]";
  if (!ParseDouble(flag, v, &d, err) || d < lo || d > hi) {
    *err = flag + " expects a number in " + range.str() + ", got '" + v + "'";
    return false;
  }
  *out = d;
  return true;
}

}  // namespace dem
