// LeaseReaper: puts cases whose lease expired back in the queue (or ends them, by the queue's
// policy, model/queue_policy.h), wakes their watchers and the workers waiting for work. One
// pass every `period` on its own thread, from construction to destruction (it was a lambda
// inside demd's main()).
#ifndef DEMSVC_SERVER_LEASE_REAPER_H_
#define DEMSVC_SERVER_LEASE_REAPER_H_

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "server/backend.h"

namespace dem::server {

class LeaseReaper {
 public:
  explicit LeaseReaper(Backend* b, std::chrono::milliseconds period = std::chrono::seconds(1));
  ~LeaseReaper();  // stops the thread (a pass under way finishes first)
  LeaseReaper(const LeaseReaper&) = delete;
  LeaseReaper& operator=(const LeaseReaper&) = delete;

  // One pass at the backend's clock: the expired leases' cases as they are now (logged and
  // notified), or the store's error (logged too).
  static Result<std::vector<CaseRecord>> ReapOnce(Backend& b);

 private:
  Backend* b_;
  std::chrono::milliseconds period_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_LEASE_REAPER_H_
