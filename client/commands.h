// demctl's commands: each takes its arguments (after the command name) and returns an exit
// code (cli.h). Usage texts are printed by --help.
#ifndef DEMSVC_CLIENT_COMMANDS_H_
#define DEMSVC_CLIENT_COMMANDS_H_

#include <string>
#include <vector>

namespace dem::cli {

struct Command {
  const char* name;
  const char* summary;
  const char* usage;
  int (*run)(const std::vector<std::string>& args);
};

// In table order: submit, sweep, submit-scene, list, status, watch, results, fetch, report, plot, cancel,
// health.
const std::vector<Command>& Commands();

int Submit(const std::vector<std::string>& args);
int SubmitSweep(const std::vector<std::string>& args);
int SubmitScene(const std::vector<std::string>& args);
int List(const std::vector<std::string>& args);
int Status(const std::vector<std::string>& args);
int Watch(const std::vector<std::string>& args);
int Results(const std::vector<std::string>& args);
int Fetch(const std::vector<std::string>& args);
int Cancel(const std::vector<std::string>& args);
int Health(const std::vector<std::string>& args);
int Report(const std::vector<std::string>& args);
int Plot(const std::vector<std::string>& args);

extern const char kSubmitUsage[], kSweepUsage[], kSubmitSceneUsage[], kListUsage[], kStatusUsage[], kWatchUsage[],
    kResultsUsage[], kFetchUsage[], kCancelUsage[], kHealthUsage[], kReportUsage[], kPlotUsage[];

// Prints a case's deposit table (or JSON) after it succeeded; the exit code.
int PrintCaseResult(const struct Connection& c, const std::string& id, bool json);

}  // namespace dem::cli

#endif  // DEMSVC_CLIENT_COMMANDS_H_
