#include "server/local_workers.h"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

namespace dem::server {

namespace fs = std::filesystem;

std::string DefaultWorkerBinary() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& p : {self.parent_path() / "dem-worker",
                              self.parent_path().parent_path() / "worker" / "dem-worker"}) {
      if (fs::exists(p, ec)) return p.string();
    }
  }
  return "dem-worker";
}

pid_t LocalWorkers::Spawn(int index) {
  std::vector<std::string> args = {o_.binary};
  for (std::string a : o_.args) {
    const size_t at = a.find("{i}");
    if (at != std::string::npos) a.replace(at, 3, std::to_string(index));
    args.push_back(a);
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);  // demd died before the line above
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);  // demd blocks SIGTERM for its signal thread
    if (!o_.token.empty()) setenv("DEM_WORKER_TOKEN", o_.token.c_str(), 1);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::fprintf(stderr, "demd: cannot start %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  if (pid < 0) {
    spdlog::error("local worker {}: fork failed: {}", index, std::strerror(errno));
    return -1;
  }
  spdlog::info("local worker {} started: pid {} ({})", index, pid, o_.binary);
  return pid;
}

void LocalWorkers::Start() {
  if (o_.count <= 0) return;
  thread_ = std::thread([this] { Loop(); });
}

void LocalWorkers::Loop() {
  using Clock = std::chrono::steady_clock;
  std::map<int, Clock::time_point> started, restart_at;
  std::map<int, std::chrono::seconds> backoff;
  for (int i = 0; i < o_.count; ++i) restart_at[i] = Clock::now();
  while (!stop_) {
    const auto now = Clock::now();
    for (auto it = restart_at.begin(); it != restart_at.end();) {
      if (it->second > now) {
        ++it;
        continue;
      }
      const pid_t pid = Spawn(it->first);
      if (pid > 0) {
        children_[pid] = it->first;
        started[it->first] = now;
      }
      it = pid > 0 ? restart_at.erase(it) : std::next(it);
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && children_.count(pid)) {
      const int i = children_[pid];
      children_.erase(pid);
      // A worker that ran for a minute restarts at once; one that keeps dying waits longer.
      auto& b = backoff[i];
      b = Clock::now() - started[i] > std::chrono::seconds(60)
              ? std::chrono::seconds(0)
              : std::min(std::chrono::seconds(30), std::max(std::chrono::seconds(1), b * 2));
      const std::string how = WIFSIGNALED(status)
                                  ? "was killed by signal " + std::to_string(WTERMSIG(status))
                                  : "exited with status " + std::to_string(WEXITSTATUS(status));
      spdlog::warn("local worker {} (pid {}) {}; restarting in {} s", i, pid, how, b.count());
      restart_at[i] = Clock::now() + b;
      continue;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

void LocalWorkers::Stop(std::chrono::seconds grace) {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
  for (const auto& [pid, i] : children_) kill(pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  while (!children_.empty() && std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      spdlog::info("local worker {} (pid {}) stopped", children_[pid], pid);
      children_.erase(pid);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  for (const auto& [pid, i] : children_) {
    spdlog::warn("local worker {} (pid {}) did not stop in time; killing it", i, pid);
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
  }
  children_.clear();
}

}  // namespace dem::server
