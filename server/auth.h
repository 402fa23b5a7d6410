// Bearer-token authentication with roles. A token table holds "role:token" lines (roles:
// client, worker, admin; '#' starts a comment). Clients send "authorization: Bearer <token>".
// client: JobService; worker: WorkerService; admin: both. An empty table turns checks off
// (demd then warns and should listen on loopback only).
#ifndef DEMSVC_SERVER_AUTH_H_
#define DEMSVC_SERVER_AUTH_H_

#include <grpcpp/server_context.h>

#include <string>
#include <utility>
#include <vector>

#include "model/status.h"

namespace dem::server {

enum class Role { kClient, kWorker, kAdmin };

class TokenTable {
 public:
  // `source` names the text in messages (a file name, or "DEMD_TOKENS").
  static Result<TokenTable> Parse(const std::string& text, const std::string& source);
  void Add(Role role, std::string token) { entries_.emplace_back(role, std::move(token)); }
  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }
  // UNAUTHENTICATED without a known token, PERMISSION_DENIED with the wrong role.
  Status Authorize(const grpc::ServerContext& ctx, Role needed) const;

 private:
  std::vector<std::pair<Role, std::string>> entries_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_AUTH_H_
