// demctl: the command-line client of the DEM service. It talks to demd only through the API
// in proto/dem/v1. Commands live in one table (Commands()).
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "client/cli.h"
#include "client/commands.h"

namespace dem::cli {

const std::vector<Command>& Commands() {
  static const std::vector<Command> table = {
      {"submit", "queue one flume case (--slope DEG --stone PCT)", kSubmitUsage, Submit},
      {"sweep", "queue slopes x stone contents x replicates", kSweepUsage, SubmitSweep},
      {"submit-scene", "queue your own scene (and its files), or a sweep of it (--vary)",
       kSubmitSceneUsage, SubmitScene},
      {"list", "list cases or sweeps", kListUsage, List},
      {"status", "show a case or a sweep", kStatusUsage, Status},
      {"watch", "follow a case or sweep live until it ends", kWatchUsage, Watch},
      {"results", "deposit characteristics of a case, or a sweep's table and statistics",
       kResultsUsage, Results},
      {"fetch", "download a case's (or sweep's) files", kFetchUsage, Fetch},
      {"report", "a sweep's self-contained HTML report (figures, tables, specs)", kReportUsage,
       Report},
      {"plot", "one figure of a case as SVG (outline, mass, energy, bands, ...)", kPlotUsage,
       Plot},
      {"cancel", "cancel a case or a sweep", kCancelUsage, Cancel},
      {"health", "is demd serving?", kHealthUsage, Health},
  };
  return table;
}

}  // namespace dem::cli

namespace {

void PrintUsage(FILE* f) {
  std::fprintf(f,
               "usage: demctl COMMAND [ARGS...]\n"
               "       demctl COMMAND --help\n"
               "\n"
               "The client of demd, the DEM flume service (docs/service.md).\n"
               "\n"
               "commands:\n");
  for (const dem::cli::Command& c : dem::cli::Commands())
    std::fprintf(f, "  %-8s %s\n", c.name, c.summary);
  std::fprintf(f,
               "\n"
               "connection (every command, before or after it): --server HOST:PORT or\n"
               "$DEMCTL_SERVER (default 127.0.0.1:50051), --token T or $DEMCTL_TOKEN, --tls-ca\n"
               "FILE or $DEMCTL_TLS_CA.\n"
               "\n"
               "exit status: 0 ok; 1 the case or sweep failed or was cancelled (health: not\n"
               "serving); 2 bad command line; 3 demd unreachable; 4 token missing, unknown or\n"
               "of the wrong role; 5 not found; 6 request rejected (the message names the\n"
               "field); 7 other errors\n");
}

}  // namespace

int main(int argc, char** argv) {
  // Connection flags may come before the command too (`demctl --server H:P list`): they are
  // handed to the command as if written after it.
  std::vector<std::string> leading;
  int first = 1;
  while (first < argc) {
    const std::string a = argv[first];
    const bool takes_value = a == "--server" || a == "--token" || a == "--tls-ca";
    const bool with_value = a.rfind("--server=", 0) == 0 || a.rfind("--token=", 0) == 0 ||
                            a.rfind("--tls-ca=", 0) == 0;
    if (!takes_value && !with_value) break;
    if (takes_value) {
      // `demctl --server list` took "list" for the address and then said "missing COMMAND".
      const bool is_command = first + 1 < argc && std::any_of(
          dem::cli::Commands().begin(), dem::cli::Commands().end(),
          [&](const dem::cli::Command& c) { return argv[first + 1] == std::string(c.name); });
      if (first + 1 >= argc || is_command) {
        const char* what = a == "--server" ? "HOST:PORT" : a == "--token" ? "a token" : "a file";
        std::fprintf(stderr, "demctl: %s needs %s before the command%s%s%s\n", a.c_str(), what,
                     is_command ? " ('" : "", is_command ? argv[first + 1] : "",
                     is_command ? "' is a command)" : "");
        if (a == "--server")
          std::fprintf(stderr, "  e.g. demctl --server 127.0.0.1:50051 list\n");
        return dem::cli::kUsage;
      }
    }
    leading.push_back(a);
    if (takes_value) leading.push_back(argv[++first]);
    ++first;
  }
  if (first >= argc) {
    std::fprintf(stderr, "demctl: missing COMMAND\n\n");
    PrintUsage(stderr);
    return dem::cli::kUsage;
  }
  const std::string name = argv[first];
  if (name == "-h" || name == "--help" || name == "help") {
    PrintUsage(stdout);
    return dem::cli::kOk;
  }
  for (const dem::cli::Command& c : dem::cli::Commands()) {
    if (name == c.name) {
      std::vector<std::string> args(argv + first + 1, argv + argc);
      args.insert(args.end(), leading.begin(), leading.end());
      for (std::string& a : args)
        if (a == "-h") a = "--help";
      return c.run(args);
    }
  }
  std::fprintf(stderr, "demctl: unknown command '%s'\n\n", name.c_str());
  PrintUsage(stderr);
  return dem::cli::kUsage;
}
