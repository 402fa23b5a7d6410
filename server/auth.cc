#include "server/auth.h"

#include <sstream>

namespace dem::server {
namespace {

// Compares without an early exit, so the time taken says nothing about the token's content
// (only whether its length matches).
bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || b.empty()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

const char* RoleName(Role r) {
  switch (r) {
    case Role::kClient: return "client";
    case Role::kWorker: return "worker";
    case Role::kAdmin: return "admin";
  }
  return "?";
}

}  // namespace

Result<TokenTable> TokenTable::Parse(const std::string& text, const std::string& source) {
  TokenTable t;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\r' || line.back() == '\t'))
      line.pop_back();
    size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos) continue;
    line.erase(0, start);
    const size_t colon = line.find(':');
    const std::string where = source + ":" + std::to_string(n);
    if (colon == std::string::npos)
      return Status::InvalidArgument(where + ": expected role:token, e.g. client:s3cret");
    const std::string role = line.substr(0, colon), token = line.substr(colon + 1);
    if (token.size() < 8)
      return Status::InvalidArgument(where + ": token is shorter than 8 characters");
    if (role == "client") {
      t.Add(Role::kClient, token);
    } else if (role == "worker") {
      t.Add(Role::kWorker, token);
    } else if (role == "admin") {
      t.Add(Role::kAdmin, token);
    } else {
      return Status::InvalidArgument(where + ": unknown role \"" + role +
                                     "\"; allowed client, worker, admin");
    }
  }
  // An empty table lets every call through, so a file that names none (empty, comments only:
  // a deployment mistake) must stop demd rather than open it.
  if (t.entries_.empty())
    return Status::InvalidArgument(source + ": holds no tokens; give at least one role:token "
                                   "line (or leave tokens out to serve without them)");
  return t;
}

Status TokenTable::Authorize(const grpc::ServerContext& ctx, Role needed) const {
  if (entries_.empty()) return Status::Ok();
  const auto& md = ctx.client_metadata();
  auto it = md.find("authorization");
  if (it == md.end())
    return Status::Unauthenticated(
        "missing token: send \"authorization: Bearer <token>\" (demctl: --token or "
        "DEMCTL_TOKEN)");
  const std::string value(it->second.data(), it->second.size());
  const std::string prefix = "Bearer ";
  if (value.compare(0, prefix.size(), prefix) != 0)
    return Status::Unauthenticated("authorization must be \"Bearer <token>\"");
  const std::string token = value.substr(prefix.size());
  bool known = false, allowed = false;
  for (const auto& [role, t] : entries_) {
    if (SameToken(token, t)) {
      known = true;
      allowed = allowed || role == needed || role == Role::kAdmin;
    }
  }
  if (!known) return Status::Unauthenticated("unknown token");
  if (!allowed)
    return Status::PermissionDenied(std::string("this call needs a ") + RoleName(needed) +
                                    " or admin token");
  return Status::Ok();
}

}  // namespace dem::server
