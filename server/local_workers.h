// LocalWorkers: `demd --local-workers N` starts N dem-worker processes on this machine,
// restarts one that exits (after a growing pause when it keeps dying quickly) and stops them
// all on shutdown (SIGTERM, then SIGKILL after a grace period). Each child gets SIGTERM if
// demd itself dies (PR_SET_PDEATHSIG), so no orphan keeps computing.
#ifndef DEMSVC_SERVER_LOCAL_WORKERS_H_
#define DEMSVC_SERVER_LOCAL_WORKERS_H_

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace dem::server {

struct LocalWorkerOptions {
  std::string binary;               // path of dem-worker
  std::vector<std::string> args;    // after the binary; "{i}" is replaced by the worker's index
  std::string token;                // passed as DEM_WORKER_TOKEN ("" = none)
  int count = 0;
};

class LocalWorkers {
 public:
  explicit LocalWorkers(LocalWorkerOptions o) : o_(std::move(o)) {}
  ~LocalWorkers() { Stop(std::chrono::seconds(10)); }
  void Start();
  // SIGTERM to every child, SIGKILL to those still alive after `grace`; then joins.
  void Stop(std::chrono::seconds grace);

 private:
  void Loop();
  pid_t Spawn(int index);

  LocalWorkerOptions o_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::map<pid_t, int> children_;  // pid -> index; touched by the loop thread only
};

// dem-worker next to the running executable, then in ../worker (the build tree), else
// "dem-worker" (searched on PATH).
std::string DefaultWorkerBinary();

}  // namespace dem::server

#endif  // DEMSVC_SERVER_LOCAL_WORKERS_H_
