// Typed, path-aware reading of a parsed Json document.
//
// A JsonNode is a value together with its path from the root ("materials[1].density") and the
// name of its source, so every error says which field, what is allowed and where it is:
//   scene.json: materials[1].density: must be > 0 kg/m^3, got -5 (line 7, column 18)
// An ObjectReader opens an object with the list of keys it understands; any other key is an
// error naming it and listing the allowed ones, which catches typos in hand-written files.
// Nodes point into the Json they were made from, which must outlive them.
#ifndef DEMSVC_WORKER_SCENE_JSON_READER_H_
#define DEMSVC_WORKER_SCENE_JSON_READER_H_

#include <Eigen/Dense>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"
#include "worker/scene/json.h"

namespace dem::scene {

// An allowed interval of a number, with its unit, for validation and messages.
struct NumberRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_inclusive = true;
  bool hi_inclusive = true;
  std::string unit;  // e.g. "kg/m^3"; empty for dimensionless

  static NumberRange Any(std::string unit = "") { return {.unit = std::move(unit)}; }
  static NumberRange Positive(std::string unit = "") {
    return {.lo = 0, .lo_inclusive = false, .unit = std::move(unit)};
  }
  static NumberRange NonNegative(std::string unit = "") {
    return {.lo = 0, .unit = std::move(unit)};
  }
  static NumberRange Interval(double lo, bool lo_inclusive, double hi, bool hi_inclusive,
                              std::string unit = "") {
    return {lo, hi, lo_inclusive, hi_inclusive, std::move(unit)};
  }

  bool Contains(double v) const;
  // "must be > 0 kg/m^3", "must be in (0, 1]", "must be a finite number".
  std::string Describe() const;
};

// The whole file at `path`; IoError "<path>: cannot open the <what>" or "<path>: read failed".
Result<std::string> ReadTextFile(const std::string& path, const std::string& what);

// Shortest decimal text that reads back as v (e.g. "-5", "0.25", "1e-07").
std::string FormatNumber(double v);

class JsonNode {
 public:
  JsonNode(const Json* value, const std::string* source, std::string path)
      : value_(value), source_(source), path_(std::move(path)) {}

  const Json& value() const { return *value_; }
  const std::string& path() const { return path_; }
  const std::string& source() const { return *source_; }

  // InvalidArgument "<source>: <path>: <what> (line L, column C)".
  Status Error(const std::string& what) const;

  JsonNode Element(size_t i) const;
  JsonNode Member(const Json& value, const std::string& key) const;

  Result<double> Number(const NumberRange& range) const;
  // An integral number in [lo, hi].
  Result<long> Integer(long lo, long hi) const;
  Result<bool> Bool() const;
  Result<std::string> String() const;  // any string, including empty
  Result<Eigen::Vector3d> Vector3(const NumberRange& range = NumberRange::Any("m")) const;
  // The elements of an array with at least min_size of them.
  Result<std::vector<JsonNode>> Array(size_t min_size = 0) const;

 private:
  const Json* value_;
  const std::string* source_;
  std::string path_;
};

class ObjectReader {
 public:
  // Fails unless node is an object whose keys are all in `allowed`.
  static Result<ObjectReader> Open(const JsonNode& node, std::vector<std::string_view> allowed);

  const JsonNode& node() const { return node_; }
  bool Has(std::string_view key) const { return node_.value().Find(key) != nullptr; }
  std::optional<JsonNode> Get(std::string_view key) const;
  // The member, or an error "<path>.<key>: required field is missing".
  Result<JsonNode> Require(std::string_view key) const;

  // Optional fields: an absent key leaves *out unchanged (the default).
  Status Number(std::string_view key, const NumberRange& range, double* out) const;
  Status Integer(std::string_view key, long lo, long hi, int* out) const;
  Status Bool(std::string_view key, bool* out) const;
  Status String(std::string_view key, std::string* out) const;
  Status Vector3(std::string_view key, Eigen::Vector3d* out,
                 const NumberRange& range = NumberRange::Any("m")) const;

  // Required fields.
  Status RequiredNumber(std::string_view key, const NumberRange& range, double* out) const;
  Status RequiredString(std::string_view key, std::string* out) const;
  Status RequiredVector3(std::string_view key, Eigen::Vector3d* out,
                         const NumberRange& range = NumberRange::Any("m")) const;

 private:
  explicit ObjectReader(JsonNode node) : node_(std::move(node)) {}
  JsonNode node_;
};

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_JSON_READER_H_
