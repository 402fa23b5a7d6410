// demd: the DEM service's server. Queues cases and sweeps durably in SQLite, leases them to
// workers, fans out their progress and keeps their results and artifacts (DESIGN §2, §5).
//
// Exit codes: 0 clean shutdown, 1 runtime failure, 2 bad flags or configuration.
#include <fcntl.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <optional>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "model/flags.h"
#include "server/backend.h"
#include "server/convert.h"
#include "server/job_service.h"
#include "server/lease_reaper.h"
#include "server/local_workers.h"
#include "server/sqlite_job_store.h"
#include "server/worker_service.h"

namespace {

constexpr char kUsage[] =
    "usage: demd [options]\n"
    "\n"
    "The DEM service: clients submit flume cases and sweeps (demctl), workers lease and run\n"
    "them (dem-worker serve), demd keeps everything in an SQLite database under --data.\n"
    "\n"
    "options:\n"
    "  --listen HOST:PORT     address to serve on (default 127.0.0.1:50051; loopback only\n"
    "                         unless told otherwise, e.g. 0.0.0.0:50051)\n"
    "  --data DIR             database and artifacts (default ./demd-data; created)\n"
    "  --local-workers N      start and supervise N dem-worker processes (default 0)\n"
    "  --worker-threads T     OpenMP threads of each local worker (default 1)\n"
    "  --worker-binary PATH   dem-worker to start (default: beside demd, or on PATH)\n"
    "  --tokens FILE          bearer tokens, one role:token a line (roles client, worker,\n"
    "                         admin); or the same lines in $DEMD_TOKENS. Without tokens\n"
    "                         every call is allowed (fine on loopback, not on a network)\n"
    "  --tls-cert FILE        serve TLS with this certificate chain (PEM) ...\n"
    "  --tls-key FILE         ... and this private key (PEM)\n"
    "  --lease-seconds S      a lease lasts S seconds unless renewed (default 30)\n"
    "  --max-attempts N       leases a case gets before it fails (default 3)\n"
    "  --log-level LEVEL      trace, debug, info (default), warn, error\n"
    "  -h, --help             show this help\n"
    "\n"
    "SIGTERM or SIGINT: stop leasing, stop local workers (they hand their cases back), let\n"
    "calls finish, close the database.\n";

struct Flags {
  std::string listen = "127.0.0.1:50051";
  std::string data = "demd-data";
  int local_workers = 0;
  int worker_threads = 1;
  std::string worker_binary;
  std::string tokens_file;
  std::string tls_cert, tls_key;
  double lease_seconds = 30;
  int max_attempts = 3;
  std::string log_level = "info";
};

int Die(const std::string& msg, int code) {
  std::fprintf(stderr, "demd: %s\n", msg.c_str());
  return code;
}

bool ReadFile(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *out = s.str();
  return true;
}

// Returns "" or an error message.
std::string ParseFlags(int argc, char** argv, Flags* f, bool* help) {
  const dem::Args a(std::vector<std::string>(argv + 1, argv + argc), {});
  const std::vector<std::string>& pos = a.positional();
  if (a.Has("help") || std::find(pos.begin(), pos.end(), "-h") != pos.end()) {
    *help = true;
    return "";
  }
  if (!a.error().empty()) return a.error();
  if (std::string u = a.Unknown({"listen", "data", "local-workers", "worker-threads",
                                 "worker-binary", "tokens", "tls-cert", "tls-key",
                                 "lease-seconds", "max-attempts", "log-level"});
      !u.empty())
    return "unknown option " + u;
  if (!pos.empty()) return "unexpected argument " + pos[0];
  f->listen = a.Get("listen", f->listen);
  f->data = a.Get("data", f->data);
  f->worker_binary = a.Get("worker-binary", f->worker_binary);
  f->tokens_file = a.Get("tokens", f->tokens_file);
  f->tls_cert = a.Get("tls-cert", f->tls_cert);
  f->tls_key = a.Get("tls-key", f->tls_key);
  f->log_level = a.Get("log-level", f->log_level);
  std::string err;
  auto count = [&](const char* name, long lo, int* out) {
    long n = *out;
    const std::string flag = std::string("--") + name;
    if (a.Has(name) && !dem::ParseInt(flag, a.Get(name), lo, 1000000, &n, &err)) return false;
    *out = static_cast<int>(n);
    return true;
  };
  if (!count("local-workers", 0, &f->local_workers) ||
      !count("worker-threads", 0, &f->worker_threads) ||
      !count("max-attempts", 1, &f->max_attempts))
    return err;
  if (a.Has("lease-seconds") &&
      !dem::ParseNumberIn("--lease-seconds", a.Get("lease-seconds"), 1, 3600, &f->lease_seconds,
                          &err))
    return err;
  if (f->tls_cert.empty() != f->tls_key.empty()) return "--tls-cert and --tls-key go together";
  return "";
}

// One demd per data folder: a second one would hand out the same leases. Holds the locks
// (their descriptors stay open) until the process ends; "" or why it cannot.
std::string LockDataFolder(const std::string& data) {
  namespace fs = std::filesystem;
  const std::string lock_path = (fs::path(data) / "demd.lock").string();
  // Close-on-exec: local workers must not inherit the lock, or a demd restarted right after
  // a SIGKILL finds it held by workers still handing back their cases.
  const int lock_fd = open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd < 0 || flock(lock_fd, LOCK_EX | LOCK_NB) != 0)
    return data + " is in use by another demd (" + lock_path + " is locked)";
  // The folder itself is locked too: a deleted demd.lock let a second demd lock a new file of
  // that name and serve the same data (demd.lock stays for demds of earlier releases).
  const int dir_fd = open(data.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0 || flock(dir_fd, LOCK_EX | LOCK_NB) != 0)
    return data + " is in use by another demd (the folder is locked)";
  return "";
}

// The token table from --tokens FILE or $DEMD_TOKENS (commas for newlines); an empty table
// without either.
dem::Result<dem::server::TokenTable> LoadTokens(const Flags& flags) {
  std::string text, source;
  if (!flags.tokens_file.empty()) {
    if (!ReadFile(flags.tokens_file, &text))
      return dem::Status::InvalidArgument("--tokens " + flags.tokens_file + ": cannot read");
    source = flags.tokens_file;
  } else if (const char* env = std::getenv("DEMD_TOKENS")) {
    text = env;
    for (char& c : text)
      if (c == ',') c = '\n';
    source = "DEMD_TOKENS";
  }
  if (source.empty()) return dem::server::TokenTable();
  return dem::server::TokenTable::Parse(text, source);
}

// TLS from --tls-cert and --tls-key, or plaintext.
dem::Result<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const Flags& flags) {
  if (flags.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions ssl;
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  if (!ReadFile(flags.tls_key, &pair.private_key))
    return dem::Status::InvalidArgument("--tls-key " + flags.tls_key + ": cannot read");
  if (!ReadFile(flags.tls_cert, &pair.cert_chain))
    return dem::Status::InvalidArgument("--tls-cert " + flags.tls_cert + ": cannot read");
  ssl.pem_key_cert_pairs.push_back(pair);
  return grpc::SslServerCredentials(ssl);
}

// A worker token for the local workers when tokens are on: 24 random hex digits.
std::string RandomToken() {
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  unsigned char raw[24];
  urandom.read(reinterpret_cast<char*>(raw), sizeof raw);
  std::string token;
  for (unsigned char c : raw) token += "0123456789abcdef"[c & 15];
  return token;
}

std::string Hostname() {
  char buf[256] = {0};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace dem::server;
  Flags flags;
  bool help = false;
  if (std::string err = ParseFlags(argc, argv, &flags, &help); !err.empty())
    return Die(err + "\n\n" + kUsage, 2);
  if (help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  spdlog::set_level(spdlog::level::from_str(flags.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ demd: %v");

  // Signals go to one thread, which starts the shutdown. The no-op handlers matter when demd
  // is a container's first process: PID 1 gets no signal whose action is the default.
  signal(SIGTERM, [](int) {});
  signal(SIGINT, [](int) {});
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(flags.data) / "artifacts", ec);
  if (ec) return Die(flags.data + ": cannot create: " + ec.message(), 2);
  if (std::string err = LockDataFolder(flags.data); !err.empty()) return Die(err, 2);

  dem::Result<TokenTable> loaded = LoadTokens(flags);
  if (!loaded.ok()) return Die(loaded.status().message(), 2);
  TokenTable tokens = std::move(*loaded);

  const std::string db_path = (fs::path(flags.data) / "demd.sqlite").string();
  dem::Result<std::unique_ptr<SqliteJobStore>> store = SqliteJobStore::Open(db_path);
  if (!store.ok()) return Die(store.status().message(), 1);
  ArtifactStore artifacts((fs::path(flags.data) / "artifacts").string());
  ProgressHub hub;
  Backend backend;
  backend.store = store->get();
  backend.artifacts = &artifacts;
  backend.hub = &hub;
  backend.tokens = &tokens;
  backend.now_ms = SystemNowMs;
  backend.options.lease_ms = static_cast<int64_t>(flags.lease_seconds * 1000);
  backend.options.max_attempts = flags.max_attempts;

  // Local workers need a worker token when tokens are on: make one for them.
  std::string local_token;
  if (!tokens.empty() && flags.local_workers > 0) {
    local_token = RandomToken();
    tokens.Add(Role::kWorker, local_token);
  }

  JobServiceImpl jobs(&backend);
  WorkerServiceImpl workers(&backend);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  dem::Result<std::shared_ptr<grpc::ServerCredentials>> creds = ServerCredentials(flags);
  if (!creds.ok()) return Die(creds.status().message(), 2);
  int port = 0;
  builder.AddListeningPort(flags.listen, *creds, &port);
  // A scene case carries up to 32 MiB of files and 1 MiB of text (worker/scene/scene_input.h).
  builder.SetMaxReceiveMessageSize(48 << 20);
  builder.RegisterService(&jobs);
  builder.RegisterService(&workers);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0)
    return Die("cannot listen on " + flags.listen + " (in use, or not an address of this host)",
               1);
  const std::string host = flags.listen.substr(0, flags.listen.rfind(':'));
  spdlog::info("listening on {}:{} ({}), data in {}, schema v{}, {}", host, port,
               flags.tls_cert.empty() ? "plaintext" : "TLS", flags.data,
               SqliteJobStore::SchemaVersion(),
               tokens.empty() ? "no tokens: every call allowed" : "tokens required");

  // Expired leases go back to the queue.
  std::optional<LeaseReaper> reaper(std::in_place, &backend);

  LocalWorkerOptions lw;
  lw.binary = flags.worker_binary.empty() ? DefaultWorkerBinary() : flags.worker_binary;
  const std::string connect_host = (host == "0.0.0.0" || host == "[::]") ? "127.0.0.1" : host;
  lw.args = {"serve", "--server", connect_host + ":" + std::to_string(port), "--threads",
             std::to_string(flags.worker_threads), "--id",
             "local-{i}@" + Hostname(), "--work",
             (fs::path(flags.data) / "work" / "local-{i}").string()};
  if (!flags.tls_cert.empty()) {
    lw.args.push_back("--tls-ca");
    lw.args.push_back(flags.tls_cert);
  }
  lw.token = local_token;
  lw.count = flags.local_workers;
  LocalWorkers local(lw);
  local.Start();

  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("received {}: shutting down", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  backend.draining = true;
  server->GetHealthCheckService()->SetServingStatus(false);
  local.Stop(std::chrono::seconds(15));  // they hand their cases back first
  hub.Shutdown();
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
  reaper.reset();
  spdlog::info("stopped");
  return 0;
}
