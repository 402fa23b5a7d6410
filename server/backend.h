// Backend: what the RPC handlers share: the store, the artifact files, the progress hub, the
// token table, the clock and the service's settings. Owned by demd's main; handlers hold a
// pointer. The work signal wakes Lease calls waiting for a queued case.
#ifndef DEMSVC_SERVER_BACKEND_H_
#define DEMSVC_SERVER_BACKEND_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>

#include "server/artifact_store.h"
#include "server/auth.h"
#include "server/job_store.h"
#include "server/progress_hub.h"

namespace dem::server {

struct ServiceOptions {
  int64_t lease_ms = 30000;            // a lease lasts this long unless renewed
  int max_attempts = 3;                // leases a case gets before it fails
  int64_t history_interval_ms = 5000;  // progress history keeps one point per this interval
};

// Wakes waiters when work may be available (a submission, a requeue).
class WorkSignal {
 public:
  void Notify() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++generation_;
    }
    cv_.notify_all();
  }
  // Waits for a Notify after `*seen` or until `timeout`.
  void Wait(uint64_t* seen, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait_for(lock, timeout, [&] { return generation_ != *seen; });
    *seen = generation_;
  }
  uint64_t generation() {
    std::lock_guard<std::mutex> lock(mu_);
    return generation_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  uint64_t generation_ = 0;
};

struct Backend {
  JobStore* store = nullptr;
  ArtifactStore* artifacts = nullptr;
  ProgressHub* hub = nullptr;
  const TokenTable* tokens = nullptr;
  std::function<int64_t()> now_ms;  // Unix ms
  ServiceOptions options;
  WorkSignal work;
  std::atomic<bool> draining{false};  // shutting down: no new leases
};

// The system clock in Unix milliseconds.
int64_t SystemNowMs();

}  // namespace dem::server

#endif  // DEMSVC_SERVER_BACKEND_H_
