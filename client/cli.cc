#include "client/cli.h"

#include "proto/client_credentials.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace dem::cli {

const std::vector<std::string> kConnectionFlags = {"server", "token", "tls-ca"};

Args::Args(const std::vector<std::string>& argv, const std::vector<std::string>& booleans)
    : booleans_(booleans) {
  bool flags_end = false;  // after "--" every argument is a positional, as POSIX has it
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (flags_end || a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    if (a == "--") {
      flags_end = true;
      continue;
    }
    std::string name = a.substr(2), value;
    const size_t eq = name.find('=');
    const bool is_bool =
        std::find(booleans.begin(), booleans.end(), name) != booleans.end() || name == "help";
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (!is_bool) {
      if (i + 1 >= argv.size()) {
        error_ = a + " needs a value";
        return;
      }
      value = argv[++i];
    }
    values_.emplace(name, value);
  }
}

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::vector<std::string> Args::GetAll(const std::string& name) const {
  std::vector<std::string> out;
  for (auto [it, end] = values_.equal_range(name); it != end; ++it) out.push_back(it->second);
  return out;
}

std::string Args::Unknown(const std::vector<std::string>& known) const {
  for (const auto& [name, value] : values_) {
    if (name == "help") continue;
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    if (std::find(booleans_.begin(), booleans_.end(), name) != booleans_.end()) continue;
    if (std::find(kConnectionFlags.begin(), kConnectionFlags.end(), name) !=
        kConnectionFlags.end())
      continue;
    return "--" + name;
  }
  return "";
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

bool ParseDouble(const std::string& flag, const std::string& v, double* out, std::string* err) {
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || errno != 0 || !std::isfinite(d)) {
    *err = flag + " expects a number, got '" + v + "'";
    return false;
  }
  *out = d;
  return true;
}

bool ParseDoubles(const std::string& flag, const std::string& v, std::vector<double>* out,
                  std::string* err) {
  std::stringstream s(v);
  std::string item;
  out->clear();
  while (std::getline(s, item, ',')) {
    double d = 0;
    if (!ParseDouble(flag, item, &d, err)) {
      *err = flag + " expects comma-separated numbers (e.g. 30,45,65), got '" + v + "'";
      return false;
    }
    out->push_back(d);
  }
  if (out->empty()) {
    *err = flag + " expects comma-separated numbers (e.g. 30,45,65)";
    return false;
  }
  return true;
}

bool ParseInt(const std::string& flag, const std::string& v, long lo, long hi, long* out,
              std::string* err) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || n < lo || n > hi) {
    *err = flag + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got '" + v + "'";
    return false;
  }
  *out = n;
  return true;
}

}  // namespace dem::cli
