#include "worker/serve/serve_command.h"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "model/flags.h"
#include "worker/serve/agent.h"

namespace dem::serve {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

const char kServeUsage[] =
    "usage: dem-worker serve [--server HOST:PORT] [--threads N] [options]\n"
    "\n"
    "Connects to demd, leases cases, runs them, streams progress about once a second and\n"
    "uploads the results and files; then leases the next. Keeps trying (with backoff) while\n"
    "demd is unreachable. SIGTERM or SIGINT stops the running case, hands it back to the\n"
    "queue and exits.\n"
    "\n"
    "options:\n"
    "  --server HOST:PORT   demd's address (default $DEM_SERVER, else 127.0.0.1:50051)\n"
    "  --threads N          OpenMP threads per case, N >= 0 (default 1; 0 = automatic)\n"
    "  --id NAME            this worker's name in demd's records (default host:pid-XXXX,\n"
    "                       XXXX random)\n"
    "  --work DIR           where cases run (default ./dem-worker-work; each case's folder\n"
    "                       is removed once demd has its files, or once demd says the\n"
    "                       case finished elsewhere; one --work per demd)\n"
    "  --resume-every S     a resume point every S seconds of wall time and on stopping\n"
    "                       (default 600; 0 = never): a case this worker handed back, or\n"
    "                       was running when it crashed, carries on from there when it\n"
    "                       leases that case again (same --work)\n"
    "  --tls-ca FILE        connect with TLS, trusting these PEM roots\n"
    "  --token-file FILE    read the worker token from FILE (first line; a \"worker:TOKEN\"\n"
    "                       line of demd's tokens file works too); or $DEM_WORKER_TOKEN_FILE\n"
    "  --max-cases N        exit after N cases (default 0: no limit)\n"
    "  -h, --help           show this help\n"
    "\n"
    "environment: DEM_WORKER_TOKEN, a worker token when demd requires tokens.\n"
    "exit status: 0 stopped, 1 runtime failure, 2 bad flags or refused token\n";

int ServeCommand(const std::vector<std::string>& args) {
  AgentOptions o;
  if (const char* s = std::getenv("DEM_SERVER")) o.server = s;
  if (const char* t = std::getenv("DEM_WORKER_TOKEN")) o.token = t;
  std::string token_file;
  if (const char* f = std::getenv("DEM_WORKER_TOKEN_FILE")) token_file = f;
  auto bad = [](const std::string& msg) {
    std::fprintf(stderr, "dem-worker serve: %s\n\n%s", msg.c_str(), kServeUsage);
    return 2;
  };
  const Args a(args, {});
  const std::vector<std::string>& pos = a.positional();
  if (a.Has("help") || std::find(pos.begin(), pos.end(), "-h") != pos.end()) {
    std::fputs(kServeUsage, stdout);
    return 0;
  }
  if (!a.error().empty()) return bad(a.error());
  if (std::string u = a.Unknown({"server", "threads", "max-cases", "id", "work", "resume-every",
                                 "tls-ca", "token-file"});
      !u.empty())
    return bad("unknown option " + u);
  if (!pos.empty()) return bad("unexpected argument " + pos[0]);
  o.server = a.Get("server", o.server);
  o.worker_id = a.Get("id", o.worker_id);
  o.work_dir = a.Get("work", o.work_dir);
  o.tls_ca = a.Get("tls-ca", o.tls_ca);
  token_file = a.Get("token-file", token_file);
  std::string err;
  long n = 0;
  if (a.Has("threads")) {
    if (!ParseInt("--threads", a.Get("threads"), 0, 1024, &n, &err)) return bad(err);
    o.threads = static_cast<int>(n);
  }
  if (a.Has("max-cases")) {
    if (!ParseInt("--max-cases", a.Get("max-cases"), 0, 1000000000, &n, &err)) return bad(err);
    o.max_cases = static_cast<int>(n);
  }
  if (a.Has("resume-every") && !ParseNumberIn("--resume-every", a.Get("resume-every"), 0, 1e9,
                                               &o.resume_every_s, &err))
    return bad(err);
  if (!token_file.empty()) {
    std::ifstream in(token_file);
    if (!in || !std::getline(in, o.token) || o.token.empty())
      return bad("--token-file " + token_file + ": cannot read a token from it");
    // A "worker:TOKEN" line (the tokens file's format) works too.
    if (o.token.rfind("worker:", 0) == 0 || o.token.rfind("admin:", 0) == 0)
      o.token = o.token.substr(o.token.find(':') + 1);
  }
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ dem-worker: %v");
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  o.stop = &g_stop;
  return RunAgent(o);
}

}  // namespace dem::serve
