// The worker's service loop (`dem-worker serve`): lease a case from demd, run it (a flume case
// with the flume's case runner; a scene case, its scene and files written under
// <work>/inputs/c-N/, with the scene runner), stream progress about once a second (each
// report renews the lease; a reply can ask it to stop), upload the case's files and complete
// it; then lease the next. When demd is unreachable it retries with backoff (0.5 s doubling
// to 10 s) and keeps a running case going.
//
// Stop (SIGTERM): a running case is stopped and handed back (Fail, not permanent) so that
// another worker takes it; then the loop returns.
//
// Case folders left by a crash or a hand-back stay for that case to carry on from. At start and
// every 10 minutes between cases the worker asks demd (FinishedCases) which of them belong to
// cases that finished meanwhile (run by another worker, or cancelled) and deletes those.
#ifndef DEMSVC_WORKER_SERVE_AGENT_H_
#define DEMSVC_WORKER_SERVE_AGENT_H_

#include <atomic>
#include <string>

namespace dem::serve {

struct AgentOptions {
  std::string server = "127.0.0.1:50051";  // demd's address
  std::string token;                       // worker or admin token ("" without tokens)
  std::string tls_ca;                      // PEM roots; "" = plaintext
  std::string worker_id;                   // "" = host:pid-XXXX (XXXX random)
  std::string work_dir = "dem-worker-work";  // per-case output folders (removed when done)
  // A resume point every this many seconds of wall time and when stopped (0: never): a case
  // handed back or cut off by a crash carries on from it when this worker (same work_dir)
  // leases it again.
  double resume_every_s = 600;
  int threads = 1;                         // OpenMP threads per case (0 = automatic)
  int max_cases = 0;                       // return after this many cases (0 = no limit)
  const std::atomic<bool>* stop = nullptr; // set asynchronously (a signal): wind down
};

// Returns the process exit code: 0 after a stop or max_cases, 2 for a configuration error
// (bad token, unreadable CA), 1 otherwise.
int RunAgent(const AgentOptions& o);

}  // namespace dem::serve

#endif  // DEMSVC_WORKER_SERVE_AGENT_H_
