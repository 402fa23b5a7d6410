#include "worker/scene/json_reader.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace dem::scene {

Result<std::string> ReadTextFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(path + ": cannot open the " + what);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::IoError(path + ": read failed");
  return text.str();
}

bool NumberRange::Contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_inclusive ? v < lo : v <= lo) return false;
  if (hi_inclusive ? v > hi : v >= hi) return false;
  return true;
}

std::string FormatNumber(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : std::string("?");
}

std::string NumberRange::Describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  const std::string u = unit.empty() ? "" : " " + unit;
  if (has_lo && has_hi) {
    return "must be in " + std::string(lo_inclusive ? "[" : "(") + FormatNumber(lo) + ", " +
           FormatNumber(hi) + (hi_inclusive ? "]" : ")") + u;
  }
  if (has_lo) return std::string("must be ") + (lo_inclusive ? ">= " : "> ") + FormatNumber(lo) + u;
  if (has_hi) return std::string("must be ") + (hi_inclusive ? "<= " : "< ") + FormatNumber(hi) + u;
  return "must be a finite number" + (unit.empty() ? "" : " (" + unit + ")");
}

Status JsonNode::Error(const std::string& what) const {
  std::string msg = *source_ + ": ";
  if (!path_.empty()) msg += path_ + ": ";
  msg += what + " (line " + std::to_string(value_->line()) + ", column " +
         std::to_string(value_->column()) + ")";
  return Status::InvalidArgument(msg);
}

JsonNode JsonNode::Element(size_t i) const {
  return JsonNode(&value_->items()[i], source_, path_ + "[" + std::to_string(i) + "]");
}

JsonNode JsonNode::Member(const Json& value, const std::string& key) const {
  return JsonNode(&value, source_, path_.empty() ? key : path_ + "." + key);
}

namespace {

std::string Got(const Json& v) {
  switch (v.type()) {
    case Json::Type::kNumber:
      return FormatNumber(v.number());
    case Json::Type::kString:
      return "the string \"" + v.string() + "\"";
    case Json::Type::kBool:
      return v.boolean() ? "true" : "false";
    default:
      return std::string("a") + (v.is_array() || v.is_object() ? "n " : " ") +
             JsonTypeName(v.type());
  }
}

}  // namespace

Result<double> JsonNode::Number(const NumberRange& range) const {
  if (!value_->is_number()) {
    const std::string d = range.Describe();
    const std::string want = d.rfind("must be a finite", 0) == 0 ? "" : " (" + d.substr(8) + ")";
    return Error("must be a number" + want + ", got " + Got(*value_));
  }
  const double v = value_->number();
  if (!range.Contains(v)) return Error(range.Describe() + ", got " + FormatNumber(v));
  return v;
}

Result<long> JsonNode::Integer(long lo, long hi) const {
  const std::string want = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!value_->is_number()) return Error("must be " + want + ", got " + Got(*value_));
  const double v = value_->number();
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    return Error("must be " + want + ", got " + FormatNumber(v));
  return static_cast<long>(v);
}

Result<bool> JsonNode::Bool() const {
  if (!value_->is_bool()) return Error("must be true or false, got " + Got(*value_));
  return value_->boolean();
}

Result<std::string> JsonNode::String() const {
  if (!value_->is_string()) return Error("must be a string, got " + Got(*value_));
  return value_->string();
}

Result<Eigen::Vector3d> JsonNode::Vector3(const NumberRange& range) const {
  if (!value_->is_array() || value_->items().size() != 3) {
    return Error(
        "must be an array of 3 numbers [x, y, z]" +
        (range.unit.empty() ? "" : " in " + range.unit) + ", got " +
        (value_->is_array() ? std::to_string(value_->items().size()) + " elements" : Got(*value_)));
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    Result<double> c = Element(i).Number(range);
    if (!c.ok()) return c.status();
    v[i] = *c;
  }
  return v;
}

Result<std::vector<JsonNode>> JsonNode::Array(size_t min_size) const {
  if (!value_->is_array()) return Error("must be an array, got " + Got(*value_));
  if (value_->items().size() < min_size) {
    return Error("must have at least " + std::to_string(min_size) + " element" +
                 (min_size == 1 ? "" : "s") + ", got " + std::to_string(value_->items().size()));
  }
  std::vector<JsonNode> out;
  out.reserve(value_->items().size());
  for (size_t i = 0; i < value_->items().size(); ++i) out.push_back(Element(i));
  return out;
}

Result<ObjectReader> ObjectReader::Open(const JsonNode& node,
                                        std::vector<std::string_view> allowed) {
  if (!node.value().is_object())
    return node.Error("must be an object {...}, got " + Got(node.value()));
  for (const Json::Member& m : node.value().members()) {
    bool known = false;
    for (std::string_view a : allowed) known = known || a == m.first;
    if (known) continue;
    std::string list;
    for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    // The path is the object's; the position is the unknown member's value.
    return JsonNode(&m.second, &node.source(), node.path())
        .Error("unknown key \"" + m.first + "\" (allowed: " + list + ")");
  }
  return ObjectReader(node);
}

std::optional<JsonNode> ObjectReader::Get(std::string_view key) const {
  const Json* v = node_.value().Find(key);
  if (v == nullptr) return std::nullopt;
  return node_.Member(*v, std::string(key));
}

Result<JsonNode> ObjectReader::Require(std::string_view key) const {
  std::optional<JsonNode> n = Get(key);
  if (n) return *n;
  const std::string path =
      node_.path().empty() ? std::string(key) : node_.path() + "." + std::string(key);
  return Status::InvalidArgument(node_.source() + ": " + path +
                                 ": required field is missing (in the object at line " +
                                 std::to_string(node_.value().line()) + ", column " +
                                 std::to_string(node_.value().column()) + ")");
}

// One template for every typed getter: read the node if present, else keep the default.
#define DEM_SCENE_OPTIONAL_GETTER(call) \
  std::optional<JsonNode> n = Get(key); \
  if (!n) return Status::Ok();          \
  auto r = n->call;                     \
  if (!r.ok()) return r.status();       \
  *out = *r;                            \
  return Status::Ok()

Status ObjectReader::Number(std::string_view key, const NumberRange& range, double* out) const {
  DEM_SCENE_OPTIONAL_GETTER(Number(range));
}

Status ObjectReader::Integer(std::string_view key, long lo, long hi, int* out) const {
  DEM_SCENE_OPTIONAL_GETTER(Integer(lo, hi));
}

Status ObjectReader::Bool(std::string_view key, bool* out) const {
  DEM_SCENE_OPTIONAL_GETTER(Bool());
}

Status ObjectReader::String(std::string_view key, std::string* out) const {
  DEM_SCENE_OPTIONAL_GETTER(String());
}

Status ObjectReader::Vector3(std::string_view key, Eigen::Vector3d* out,
                             const NumberRange& range) const {
  DEM_SCENE_OPTIONAL_GETTER(Vector3(range));
}

#undef DEM_SCENE_OPTIONAL_GETTER

Status ObjectReader::RequiredNumber(std::string_view key, const NumberRange& range,
                                    double* out) const {
  if (!Has(key)) return Require(key).status();
  return Number(key, range, out);
}

Status ObjectReader::RequiredString(std::string_view key, std::string* out) const {
  if (!Has(key)) return Require(key).status();
  return String(key, out);
}

Status ObjectReader::RequiredVector3(std::string_view key, Eigen::Vector3d* out,
                                     const NumberRange& range) const {
  if (!Has(key)) return Require(key).status();
  return Vector3(key, out, range);
}

}  // namespace dem::scene
