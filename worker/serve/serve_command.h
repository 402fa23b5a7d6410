// `dem-worker serve`: flag parsing and signal handling around RunAgent.
#ifndef DEMSVC_WORKER_SERVE_SERVE_COMMAND_H_
#define DEMSVC_WORKER_SERVE_SERVE_COMMAND_H_

#include <string>
#include <vector>

namespace dem::serve {

extern const char kServeUsage[];
int ServeCommand(const std::vector<std::string>& args);

}  // namespace dem::serve

#endif  // DEMSVC_WORKER_SERVE_SERVE_COMMAND_H_
