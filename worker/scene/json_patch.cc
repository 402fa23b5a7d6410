#include "worker/scene/json_patch.h"

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "worker/scene/json_writer.h"

namespace dem::scene {
namespace {

// One step of a path: a key, or an index into an array.
struct Step {
  bool index = false;
  std::string key;
  size_t at = 0;
};

bool KeyChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

Result<std::vector<Step>> ParsePath(std::string_view path) {
  auto bad = [&](const std::string& why) {
    return Status::InvalidArgument("field path \"" + std::string(path.substr(0, 200)) +
                                   "\": " + why);
  };
  if (path.empty()) return bad("is empty");
  if (path.size() > 500) return bad("is longer than 500 characters");
  if (path[0] == '[') return bad("must start with a key");
  std::vector<Step> steps;
  size_t i = 0;
  while (i < path.size()) {
    if (!steps.empty()) {
      if (path[i] == '.') {
        ++i;
      } else if (path[i] != '[') {
        return bad("expected '.' or '[' at character " + std::to_string(i + 1));
      }
    }
    if (i < path.size() && path[i] != '[') {
      Step s;
      while (i < path.size() && KeyChar(path[i])) s.key += path[i++];
      if (s.key.empty())
        return bad("expected a key (letters, digits, '_') at character " + std::to_string(i + 1));
      steps.push_back(s);
    }
    while (i < path.size() && path[i] == '[') {
      Step s;
      s.index = true;
      size_t j = i + 1, digits = 0;
      while (j < path.size() && path[j] >= '0' && path[j] <= '9' && digits < 9) {
        s.at = s.at * 10 + static_cast<size_t>(path[j] - '0');
        ++j;
        ++digits;
      }
      if (digits == 0 || j >= path.size() || path[j] != ']')
        return bad("expected an index [N] (N at most 9 digits) at character " +
                   std::to_string(i + 1));
      steps.push_back(s);
      i = j + 1;
    }
  }
  return steps;
}

std::string Shown(const std::vector<Step>& steps, size_t upto) {
  std::string out;
  for (size_t k = 0; k <= upto && k < steps.size(); ++k) {
    if (steps[k].index) {
      out += '[';
      out += std::to_string(steps[k].at);
      out += ']';
    } else {
      if (!out.empty()) out += '.';
      out += steps[k].key;
    }
  }
  return out;
}

void Write(const Json& v, int depth, std::string* out) {
  auto indent = [&](int d) { out->append(2 * static_cast<size_t>(d), ' '); };
  switch (v.type()) {
    case Json::Type::kNull: *out += "null"; return;
    case Json::Type::kBool: *out += v.boolean() ? "true" : "false"; return;
    case Json::Type::kNumber: {
      char buf[40];
      for (int digits : {15, 16, 17}) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, v.number());
        if (std::strtod(buf, nullptr) == v.number()) break;
      }
      *out += buf;
      return;
    }
    case Json::Type::kString: *out += JsonQuote(v.string()); return;
    case Json::Type::kArray: {
      if (v.items().empty()) {
        *out += "[]";
        return;
      }
      bool flat = v.items().size() <= 16;
      for (const Json& item : v.items()) flat &= !item.is_array() && !item.is_object();
      if (flat) {  // a vector: [0, 0, -9.81]
        *out += "[";
        for (size_t k = 0; k < v.items().size(); ++k) {
          if (k) *out += ", ";
          Write(v.items()[k], depth + 1, out);
        }
        *out += "]";
        return;
      }
      *out += "[\n";
      for (size_t k = 0; k < v.items().size(); ++k) {
        indent(depth + 1);
        Write(v.items()[k], depth + 1, out);
        *out += k + 1 < v.items().size() ? ",\n" : "\n";
      }
      indent(depth);
      *out += "]";
      return;
    }
    case Json::Type::kObject: {
      if (v.members().empty()) {
        *out += "{}";
        return;
      }
      *out += "{\n";
      for (size_t k = 0; k < v.members().size(); ++k) {
        indent(depth + 1);
        *out += JsonQuote(v.members()[k].first) + ": ";
        Write(v.members()[k].second, depth + 1, out);
        *out += k + 1 < v.members().size() ? ",\n" : "\n";
      }
      indent(depth);
      *out += "}";
      return;
    }
  }
}

}  // namespace

Status SetJsonPath(Json* root, std::string_view path, Json value) {
  Result<std::vector<Step>> steps = ParsePath(path);
  if (!steps.ok()) return steps.status();
  Json* at = root;
  for (size_t k = 0; k < steps->size(); ++k) {
    const Step& s = (*steps)[k];
    const bool last = k + 1 == steps->size();
    const std::string where = "field path \"" + std::string(path) + "\": ";
    if (s.index) {
      std::vector<Json>* items = at->mutable_items();
      if (items == nullptr)
        return Status::InvalidArgument(where + Shown(*steps, k - 1) + " is " +
                                       JsonTypeName(at->type()) + ", not an array");
      if (s.at >= items->size())
        return Status::InvalidArgument(where + Shown(*steps, k - 1) + " has " +
                                       std::to_string(items->size()) +
                                       (items->size() == 1 ? " item" : " items") + "; no [" +
                                       std::to_string(s.at) + "]");
      at = &(*items)[s.at];
    } else {
      std::vector<Json::Member>* members = at->mutable_members();
      if (members == nullptr)
        return Status::InvalidArgument(
            where + (k == 0 ? std::string("the scene") : Shown(*steps, k - 1)) + " is " +
            JsonTypeName(at->type()) + ", not an object");
      Json* found = nullptr;
      for (Json::Member& m : *members)
        if (m.first == s.key) found = &m.second;
      if (found == nullptr) {
        // A missing key is added (an object on the way to the last one): a misspelt one then
        // meets the scene parser, which refuses keys it does not know.
        if (last) {
          members->emplace_back(s.key, std::move(value));
          return Status::Ok();
        }
        members->emplace_back(s.key, Json::Object({}, 0, 0));
        found = &members->back().second;
      }
      at = found;
    }
    if (last) *at = std::move(value);
  }
  return Status::Ok();
}

std::string WriteJson(const Json& v) {
  std::string out;
  Write(v, 0, &out);
  out += "\n";
  return out;
}

}  // namespace dem::scene
