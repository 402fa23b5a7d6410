// Json: a strict RFC 8259 parser and the value it produces.
//
// Every value remembers where it began (1-based line and column, columns counted in Unicode
// characters), so the code that reads a scene can say exactly where a bad field is. The parser
// accepts exactly RFC 8259: no comments, no trailing commas, no NaN/Infinity, no leading '+'
// or zeros, no control characters inside strings, valid UTF-8 only; \u escapes (surrogate
// pairs included) are decoded to UTF-8. Duplicate keys in one object are an error (the RFC
// leaves them undefined; for a scene file they are always a mistake). Nesting is limited to
// kMaxDepth levels so a hostile file cannot exhaust the stack.
#ifndef DEMSVC_WORKER_SCENE_JSON_H_
#define DEMSVC_WORKER_SCENE_JSON_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/status.h"

namespace dem::scene {

class Json {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  using Member = std::pair<std::string, Json>;

  Json() = default;
  static Json Null(int line, int column) { return Json(Type::kNull, line, column); }
  static Json Bool(bool b, int line, int column);
  static Json Number(double v, int line, int column);
  static Json String(std::string s, int line, int column);
  static Json Array(std::vector<Json> items, int line, int column);
  static Json Object(std::vector<Member> members, int line, int column);

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  bool is_bool() const { return type_ == Type::kBool; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_string() const { return type_ == Type::kString; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_object() const { return type_ == Type::kObject; }

  // The accessors below return a neutral value (false, 0, empty) for the wrong type.
  bool boolean() const { return type_ == Type::kBool && bool_; }
  double number() const { return type_ == Type::kNumber ? number_ : 0.0; }
  const std::string& string() const { return string_; }
  const std::vector<Json>& items() const { return items_; }
  const std::vector<Member>& members() const { return members_; }  // in document order
  const Json* Find(std::string_view key) const;  // nullptr if absent or not an object
  // For editing a parsed tree (json_patch.h): nullptr for the wrong type.
  std::vector<Json>* mutable_items() { return type_ == Type::kArray ? &items_ : nullptr; }
  std::vector<Member>* mutable_members() { return type_ == Type::kObject ? &members_ : nullptr; }

  int line() const { return line_; }
  int column() const { return column_; }

 private:
  Json(Type type, int line, int column) : type_(type), line_(line), column_(column) {}

  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<Json> items_;
  std::vector<Member> members_;
  int line_ = 0;
  int column_ = 0;
};

// "null", "boolean", "number", "string", "array" or "object".
const char* JsonTypeName(Json::Type t);

inline constexpr int kMaxJsonDepth = 200;

// Parses one JSON text (surrounding whitespace allowed). On failure the InvalidArgument
// message reads "<source_name>: <what is wrong> (line L, column C)".
Result<Json> ParseJson(std::string_view text, const std::string& source_name);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_JSON_H_
