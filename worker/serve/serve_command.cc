#include "worker/serve/serve_command.h"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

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
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kServeUsage, stdout);
      return 0;
    }
    if (i + 1 >= args.size()) return bad(a.rfind("--", 0) == 0 ? a + " needs a value"
                                                             : "unexpected argument " + a);
    const std::string v = args[++i];
    auto number = [&](int* out) -> bool {
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n < 0 || n > 1024) return false;
      *out = static_cast<int>(n);
      return true;
    };
    if (a == "--server") {
      o.server = v;
    } else if (a == "--threads") {
      if (!number(&o.threads)) return bad("--threads must be an integer in [0, 1024], got '" + v + "'");
    } else if (a == "--max-cases") {
      if (!number(&o.max_cases)) return bad("--max-cases must be an integer in [0, 1024], got '" + v + "'");
    } else if (a == "--id") {
      o.worker_id = v;
    } else if (a == "--work") {
      o.work_dir = v;
    } else if (a == "--resume-every") {
      char* end = nullptr;
      const double s = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(s >= 0) || !std::isfinite(s))
        return bad("--resume-every must be seconds >= 0, got '" + v + "'");
      o.resume_every_s = s;
    } else if (a == "--tls-ca") {
      o.tls_ca = v;
    } else if (a == "--token-file") {
      token_file = v;
    } else {
      return bad("unknown option " + a);
    }
  }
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
