// Command-line flags, parsed one way for demctl, demd and dem-worker (issue 19: each had its
// own parser): "--name value", "--name=value", boolean "--name", positionals, "--" ending the
// flags; and the typed readers of a value, whose errors name the flag and the range.
#ifndef DEMSVC_MODEL_FLAGS_H_
#define DEMSVC_MODEL_FLAGS_H_

#include <map>
#include <string>
#include <vector>

namespace dem {

// Flags of one command: "--name value", "--name=value", boolean "--name", and positionals
// (everything after "--" is a positional).
class Args {
 public:
  // `booleans`: flags that take no value.
  Args(const std::vector<std::string>& argv, const std::vector<std::string>& booleans);
  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  std::vector<std::string> GetAll(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }
  // Flags given that are not in `known` (with the booleans); "" when all are known.
  std::string Unknown(const std::vector<std::string>& known) const;
  const std::string& error() const { return error_; }

 private:
  std::multimap<std::string, std::string> values_;
  std::vector<std::string> positional_;
  std::vector<std::string> booleans_;
  std::string error_;
};

// Parsers that name the flag in their error.
bool ParseDouble(const std::string& flag, const std::string& v, double* out, std::string* err);
bool ParseDoubles(const std::string& flag, const std::string& v, std::vector<double>* out,
                  std::string* err);
bool ParseInt(const std::string& flag, const std::string& v, long lo, long hi, long* out,
              std::string* err);

// A number in [lo, hi] (finite): "--lease-seconds expects a number in [1, 3600], got 'x'".
bool ParseNumberIn(const std::string& flag, const std::string& v, double lo, double hi,
                   double* out, std::string* err);

}  // namespace dem

#endif  // DEMSVC_MODEL_FLAGS_H_
