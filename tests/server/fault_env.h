// FaultEnv: demd's file Env (server/file_env.h) with faults injected, for tests: a disk that
// fills up, fsyncs that fail, and a torn write followed by a power loss. It covers both
// stores: the artifact store's files directly, and the job store's SQLite database through a
// VFS ("demsvc-fault") that forwards to SQLite's default one and asks the active FaultEnv
// before each write and sync. It remembers what each write since its file's last sync
// overwrote, so that a simulated power loss can take it back. One FaultEnv may be active at a
// time.
#ifndef DEMSVC_TESTS_SERVER_FAULT_ENV_H_
#define DEMSVC_TESTS_SERVER_FAULT_ENV_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "server/file_env.h"

namespace dem::server {

class FaultEnv final : public Env {
 public:
  FaultEnv();
  ~FaultEnv() override;

  // The disk takes `bytes` more bytes, then every write fails with "no space" (ENOSPC,
  // SQLITE_FULL); -1: no limit.
  void SetSpace(int64_t bytes) { space_ = bytes; }
  // Every fsync fails (EIO, SQLITE_IOERR_FSYNC) while on.
  void FailSyncs(bool on) { fail_sync_ = on; }
  // After `bytes` more bytes the power goes: the write in progress stores only its part before
  // that point yet reports success, and every later write, sync and rename fails; nothing
  // more reaches the disk.
  void TearAt(int64_t bytes) { tear_ = bytes; }
  bool crashed() const { return crashed_; }
  // What a power loss does to the disk, applied after the stores are closed: every write since
  // its file's last successful sync is undone (the bytes it overwrote put back, the file cut
  // to its size at that sync), for the database's files and the artifact files alike. The
  // page cache does not survive a power loss; only what was synced does.
  void DropUnsyncedData();

  // What a write of n bytes does: how many to store (*store) and whether to report success.
  enum class Write { kOk, kFull, kDead };
  Write OnWrite(int64_t n, int64_t* store);
  bool OnSync() const { return !fail_sync_ && !crashed_; }

  Result<std::unique_ptr<WritableFile>> NewWritableFile(const std::string& path) override;
  Status Rename(const std::string& from, const std::string& to) override;
  Status SyncDir(const std::string& dir) override;
  Status CreateDirs(const std::string& dir) override;
  const char* SqliteVfs() const override { return "demsvc-fault"; }

 private:
  std::atomic<int64_t> space_{-1}, tear_{-1};
  std::atomic<bool> fail_sync_{false}, crashed_{false};
};

}  // namespace dem::server

#endif  // DEMSVC_TESTS_SERVER_FAULT_ENV_H_
