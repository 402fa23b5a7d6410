#include "client/cli.h"

#include "proto/client_credentials.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace dem::cli {

const std::vector<std::string> kConnectionFlags = {"server", "token", "tls-ca"};

std::string UnknownFlag(const Args& a, std::vector<std::string> known) {
  known.insert(known.end(), kConnectionFlags.begin(), kConnectionFlags.end());
  return a.Unknown(known);
}

std::unique_ptr<grpc::ClientContext> Connection::Context(double timeout_s) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  if (timeout_s > 0)
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
  return ctx;
}

std::string Connect(const Args& a, Connection* c) {
  const char* env_server = std::getenv("DEMCTL_SERVER");
  const char* env_token = std::getenv("DEMCTL_TOKEN");
  const char* env_ca = std::getenv("DEMCTL_TLS_CA");
  c->server = a.Get("server", env_server ? env_server : "127.0.0.1:50051");
  c->token = a.Get("token", env_token ? env_token : "");
  const std::string ca = a.Get("tls-ca", env_ca ? env_ca : "");
  std::string error;
  std::shared_ptr<grpc::ChannelCredentials> creds = v1::ClientCredentials(ca, &error);
  if (creds == nullptr) return error;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  c->channel = grpc::CreateCustomChannel(c->server, creds, args);
  c->jobs = v1::JobService::NewStub(c->channel);
  return "";
}

int RpcError(const std::string& what, const grpc::Status& s, const Connection& c) {
  std::string msg = s.error_message();
  int code = kError;
  switch (s.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      msg = "cannot reach demd at " + c.server + " (" + msg +
            "); is it running? (--server or DEMCTL_SERVER)";
      code = kUnavailable;
      break;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED: code = kAuth; break;
    case grpc::StatusCode::NOT_FOUND: code = kNotFound; break;
    case grpc::StatusCode::INVALID_ARGUMENT: code = kInvalid; break;
    default: break;
  }
  std::fprintf(stderr, "demctl: %s: %s\n", what.c_str(), msg.c_str());
  return code;
}

int UsageError(const std::string& command, const std::string& msg, const char* usage) {
  std::fprintf(stderr, "demctl %s: %s\n\n%s", command.c_str(), msg.c_str(), usage);
  return kUsage;
}

}  // namespace dem::cli
