// demctl's shared pieces: the argument reader, the connection to demd (address, token, TLS
// from flags or DEMCTL_SERVER / DEMCTL_TOKEN / DEMCTL_TLS_CA) and the exit codes.
#ifndef DEMSVC_CLIENT_CLI_H_
#define DEMSVC_CLIENT_CLI_H_

#include <grpcpp/grpcpp.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "dem/v1/job_service.grpc.pb.h"
#include "model/flags.h"

namespace dem::cli {

// Exit codes (documented in demctl --help).
enum Exit {
  kOk = 0,
  kJobFailed = 1,      // the case or sweep failed or was cancelled; health: not serving
  kUsage = 2,          // bad command line
  kUnavailable = 3,    // demd unreachable or shutting down
  kAuth = 4,           // missing, unknown or wrong-role token
  kNotFound = 5,       // no such case, sweep or artifact
  kInvalid = 6,        // demd rejected the request (the message names the field)
  kError = 7,          // anything else
};

struct Connection {
  std::string server;
  std::string token;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::JobService::Stub> jobs;
  // A context with the token and a deadline (seconds; <= 0: none).
  std::unique_ptr<grpc::ClientContext> Context(double timeout_s = 30) const;
};

// The connection flags every command accepts.
extern const std::vector<std::string> kConnectionFlags;
// A flag given that is neither in `known`, a boolean of `a`, nor a connection flag; "" if none.
std::string UnknownFlag(const Args& a, std::vector<std::string> known);
// Opens the channel from --server/--token/--tls-ca or the environment; "" or an error.
std::string Connect(const Args& a, Connection* c);

// Prints "demctl: <what>: <message>" and returns the exit code for a failed RPC.
int RpcError(const std::string& what, const grpc::Status& s, const Connection& c);
int UsageError(const std::string& command, const std::string& msg, const char* usage);

}  // namespace dem::cli

#endif  // DEMSVC_CLIENT_CLI_H_
