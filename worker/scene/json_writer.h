// JsonWriter: builds JSON text (pretty-printed, keys in insertion order). Non-finite numbers
// are written as null, since JSON has no NaN or infinity. Misuse (a value where a key is due)
// is a programming error and is not checked beyond what keeps the output well-formed.
#ifndef DEMSVC_WORKER_SCENE_JSON_WRITER_H_
#define DEMSVC_WORKER_SCENE_JSON_WRITER_H_

#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"

namespace dem::scene {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view k);
  JsonWriter& Number(double v);
  JsonWriter& Int(long long v);
  JsonWriter& String(std::string_view s);
  JsonWriter& Bool(bool b);
  JsonWriter& Null();
  // Shorthands for a key and its value.
  JsonWriter& Field(std::string_view k, double v) { return Key(k).Number(v); }
  JsonWriter& Field(std::string_view k, int v) { return Key(k).Int(v); }
  JsonWriter& Field(std::string_view k, long v) { return Key(k).Int(v); }
  JsonWriter& Field(std::string_view k, std::string_view v) { return Key(k).String(v); }
  JsonWriter& Field(std::string_view k, const char* v) { return Key(k).String(v); }
  JsonWriter& FieldBool(std::string_view k, bool v) { return Key(k).Bool(v); }

  const std::string& str() const { return out_; }

 private:
  void BeforeValue();
  void Newline();
  std::string out_;
  struct Level {
    bool array;
    int count;
  };
  std::vector<Level> stack_;
  bool after_key_ = false;
};

// "..." with JSON escapes.
std::string JsonQuote(std::string_view s);

// Writes `text` to `path` through a temporary file renamed into place (a reader never sees a
// half-written file).
Status WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_JSON_WRITER_H_
