// ProgressHub: wakes watchers when a case changes (state or progress), live, without polling
// the database. Each change gets a version number; a watcher remembers the last version it saw
// and asks which cases changed since. Thread-safe.
#ifndef DEMSVC_SERVER_PROGRESS_HUB_H_
#define DEMSVC_SERVER_PROGRESS_HUB_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <vector>

namespace dem::server {

class ProgressHub {
 public:
  struct Changes {
    std::vector<int64_t> case_ids;  // each once, in order of first change
    bool resync = false;            // changes were dropped from the log: re-read everything
    bool shutdown = false;
  };

  void Notify(int64_t case_id, int64_t sweep_id);
  uint64_t version();
  // Waits until a change after *version that concerns `case_id` (or any case of `sweep_id`)
  // arrives, or `timeout` passes; advances *version.
  Changes Wait(uint64_t* version, int64_t case_id, int64_t sweep_id,
               std::chrono::milliseconds timeout);
  void Shutdown();

 private:
  struct Entry {
    uint64_t version;
    int64_t case_id, sweep_id;
  };
  static constexpr size_t kLogSize = 100000;
  std::mutex mu_;
  std::condition_variable cv_;
  uint64_t version_ = 0;
  std::deque<Entry> log_;
  bool shutdown_ = false;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_PROGRESS_HUB_H_
