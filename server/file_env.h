// The file operations of demd's two stores behind one interface that tests replace (in
// LevelDB's manner): the artifact store creates, syncs and renames its files through an Env,
// and the job store opens its SQLite database through the SQLite VFS the Env names. The
// default Env is POSIX and SQLite's own VFS; tests/server/fault_env.h injects a full disk, a
// failing fsync and a torn write under both.
#ifndef DEMSVC_SERVER_FILE_ENV_H_
#define DEMSVC_SERVER_FILE_ENV_H_

#include <memory>
#include <string>
#include <string_view>

#include "model/status.h"

namespace dem::server {

// A file being written: created empty (truncated), appended to, synced, closed.
class WritableFile {
 public:
  virtual ~WritableFile() = default;  // closes if Close was not called
  virtual Status Append(std::string_view data) = 0;
  virtual Status Sync() = 0;  // the data is on disk when it returns OK (fsync)
  virtual Status Close() = 0;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual Result<std::unique_ptr<WritableFile>> NewWritableFile(const std::string& path) = 0;
  virtual Status Rename(const std::string& from, const std::string& to) = 0;
  // Makes the folder's entries (a rename into it) durable.
  virtual Status SyncDir(const std::string& dir) = 0;
  virtual Status CreateDirs(const std::string& dir) = 0;
  // The name of the registered SQLite VFS the job store opens its database with; nullptr for
  // SQLite's default.
  virtual const char* SqliteVfs() const { return nullptr; }

  static Env* Default();
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_FILE_ENV_H_
