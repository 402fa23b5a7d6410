#include "server/lease_reaper.h"

#include <spdlog/spdlog.h>

#include "server/convert.h"

namespace dem::server {

Result<std::vector<CaseRecord>> LeaseReaper::ReapOnce(Backend& b) {
  Result<std::vector<CaseRecord>> expired =
      b.store->ExpireLeases(b.now_ms(), b.options.max_attempts);
  if (!expired.ok()) {
    spdlog::error("expiring leases: {}", expired.status().message());
    return expired;
  }
  for (const CaseRecord& c : *expired) {
    spdlog::warn("case {} {}: {}", CaseId(c.id), Name(c.state), c.error);
    if (b.hub != nullptr) b.hub->Notify(c.id, c.sweep_id);
  }
  if (!expired->empty()) b.work.Notify();
  return expired;
}

LeaseReaper::LeaseReaper(Backend* b, std::chrono::milliseconds period)
    : b_(b), period_(period), thread_([this] {
        std::unique_lock<std::mutex> lock(mu_);
        while (!stop_) {
          lock.unlock();
          (void)ReapOnce(*b_);
          lock.lock();
          cv_.wait_for(lock, period_, [this] { return stop_; });
        }
      }) {}

LeaseReaper::~LeaseReaper() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

}  // namespace dem::server
