#include "server/progress_hub.h"

#include <algorithm>

namespace dem::server {

void ProgressHub::Notify(int64_t case_id, int64_t sweep_id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    log_.push_back({++version_, case_id, sweep_id});
    if (log_.size() > kLogSize) log_.pop_front();
  }
  cv_.notify_all();
}

uint64_t ProgressHub::version() {
  std::lock_guard<std::mutex> lock(mu_);
  return version_;
}

ProgressHub::Changes ProgressHub::Wait(uint64_t* version, int64_t case_id, int64_t sweep_id,
                                       std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock<std::mutex> lock(mu_);
  Changes out;
  while (true) {
    if (shutdown_) {
      out.shutdown = true;
      return out;
    }
    if (!log_.empty() && log_.front().version > *version + 1) out.resync = true;
    for (auto it = std::lower_bound(log_.begin(), log_.end(), *version + 1,
                                    [](const Entry& e, uint64_t v) { return e.version < v; });
         it != log_.end(); ++it) {
      const bool mine = (case_id != 0 && it->case_id == case_id) ||
                        (sweep_id != 0 && it->sweep_id == sweep_id);
      if (mine && std::find(out.case_ids.begin(), out.case_ids.end(), it->case_id) ==
                      out.case_ids.end()) {
        out.case_ids.push_back(it->case_id);
      }
    }
    *version = version_;
    if (!out.case_ids.empty() || out.resync) return out;
    if (cv_.wait_until(lock, deadline) == std::cv_status::timeout) return out;
  }
}

void ProgressHub::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    shutdown_ = true;
  }
  cv_.notify_all();
}

}  // namespace dem::server
