#include "client/watch.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "client/format.h"

namespace dem::cli {
namespace {

using Clock = std::chrono::steady_clock;

// Keeps the latest state of every case seen and draws it.
class Display {
 public:
  explicit Display(bool tty) : tty_(tty) {}

  void Update(const v1::WatchEvent& ev) {
    const v1::Case& c = ev.case_();
    auto it = cases_.find(c.id());
    const bool is_new = it == cases_.end();
    const v1::JobState before = is_new ? v1::JOB_STATE_UNSPECIFIED : it->second.state();
    const int decile_before = is_new ? -1 : static_cast<int>(it->second.progress().percent() / 10);
    cases_[c.id()] = c;
    if (ev.has_sweep()) sweep_ = ev.sweep();
    if (tty_) return;
    // Plain output: a line when the state changes or progress passes a tenth.
    const int decile = static_cast<int>(c.progress().percent() / 10);
    if (c.state() != before || (c.state() == v1::JOB_STATE_RUNNING && decile != decile_before)) {
      std::fprintf(stderr, "%s\n", CaseLine(c).c_str());
    }
  }

  void Draw(bool force) {
    if (!tty_) return;
    const auto now = Clock::now();
    if (!force && now - last_draw_ < std::chrono::milliseconds(250)) return;
    last_draw_ = now;
    std::string out;
    if (lines_ > 0) out += "\x1b[" + std::to_string(lines_) + "F\x1b[J";
    int n = 0;
    for (const auto& [id, c] : cases_) {
      // A sweep shows its running cases and those that ended badly; a case shows itself.
      if (sweep_.id().empty() || c.state() == v1::JOB_STATE_RUNNING ||
          c.state() == v1::JOB_STATE_FAILED) {
        out += CaseLine(c) + "\n";
        ++n;
      }
    }
    if (!sweep_.id().empty()) {
      out += SweepLine(sweep_) + "\n";
      ++n;
    }
    std::fputs(out.c_str(), stderr);
    std::fflush(stderr);
    lines_ = n;
  }

  void Summary() {
    if (tty_ || sweep_.id().empty()) return;
    std::fprintf(stderr, "%s\n", SweepLine(sweep_).c_str());
  }

  int Outcome(const std::string& id) const {
    if (!sweep_.id().empty())
      return sweep_.failed() + sweep_.cancelled() > 0 ? kJobFailed : kOk;
    auto it = cases_.find(id);
    return it != cases_.end() && it->second.state() == v1::JOB_STATE_SUCCEEDED ? kOk : kJobFailed;
  }

 private:
  bool tty_;
  std::map<std::string, v1::Case> cases_;
  v1::Sweep sweep_;
  int lines_ = 0;
  Clock::time_point last_draw_;
};

}  // namespace

int Follow(const Connection& c, const std::string& id, double reconnect_s) {
  Display display(isatty(STDERR_FILENO) != 0);
  auto down_since = Clock::time_point();
  double backoff = 0.5;
  while (true) {
    auto ctx = c.Context(0);
    v1::WatchRequest req;
    req.set_id(id);
    auto reader = c.jobs->Watch(ctx.get(), req);
    v1::WatchEvent ev;
    bool done = false, any = false;
    while (reader->Read(&ev)) {
      any = true;
      display.Update(ev);
      display.Draw(ev.done());
      if (ev.done()) done = true;
    }
    const grpc::Status s = reader->Finish();
    if (done) {
      display.Draw(true);
      display.Summary();
      return display.Outcome(id);
    }
    if (any) {
      down_since = Clock::time_point();
      backoff = 0.5;
    }
    if (s.ok()) continue;  // the server closed early (shutting down): watch again
    if (s.error_code() != grpc::StatusCode::UNAVAILABLE &&
        s.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED)
      return RpcError("watch " + id, s, c);
    if (down_since == Clock::time_point()) {
      down_since = Clock::now();
      std::fprintf(stderr, "demctl: lost demd at %s (%s); reconnecting ...\n", c.server.c_str(),
                   s.error_message().c_str());
    }
    if (std::chrono::duration<double>(Clock::now() - down_since).count() > reconnect_s)
      return RpcError("watch " + id, s, c);
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(backoff * 1000)));
    backoff = std::min(5.0, backoff * 2);
  }
}

}  // namespace dem::cli
