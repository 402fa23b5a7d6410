// Following a case or sweep live (demctl watch, and submit/sweep --wait).
#ifndef DEMSVC_CLIENT_WATCH_H_
#define DEMSVC_CLIENT_WATCH_H_

#include <string>

#include "client/cli.h"

namespace dem::cli {

// Streams the progress of `id` ("c-.." or "s-..") to stderr until it has ended: progress bars
// redrawn in place on a terminal, otherwise a line per change of state and per 10 % of
// progress. Reconnects when demd restarts (for up to `reconnect_s` of trying). Returns kOk when
// it succeeded, kJobFailed when it failed or was cancelled, or the RPC's exit code.
int Follow(const Connection& c, const std::string& id, double reconnect_s = 300);

}  // namespace dem::cli

#endif  // DEMSVC_CLIENT_WATCH_H_
