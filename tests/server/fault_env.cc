#include "tests/server/fault_env.h"

#include <sqlite3.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <string_view>
#include <vector>

namespace dem::server {
namespace {

FaultEnv* g_active = nullptr;  // the FaultEnv the VFS consults

// What the writes since a file's last sync overwrote, by path: its size at that sync and,
// in order, each write's offset and the bytes it replaced (those that existed).
struct Undo {
  int64_t synced_size = -1;  // -1: the file did not exist at the first write we saw
  std::vector<std::pair<int64_t, std::string>> writes;
};
std::mutex g_undo_mu;
std::map<std::string, Undo> g_undo;

int64_t FileSize(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_size) : -1;
}

// Before a write of n bytes at `offset` into `path`: remember what it overwrites.
void RememberBeforeWrite(const std::string& path, int64_t offset, int64_t n) {
  std::lock_guard<std::mutex> lock(g_undo_mu);
  auto [it, fresh] = g_undo.try_emplace(path);
  if (fresh) it->second.synced_size = FileSize(path);
  std::string old;
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    old.resize(static_cast<size_t>(n));
    const ssize_t got = pread(fd, old.data(), old.size(), offset);
    old.resize(got > 0 ? static_cast<size_t>(got) : 0);
    close(fd);
  }
  it->second.writes.emplace_back(offset, std::move(old));
}

void RememberSync(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_undo_mu);
  Undo& u = g_undo[path];
  u.synced_size = FileSize(path);
  u.writes.clear();
}
sqlite3_vfs* g_real = nullptr;  // SQLite's default VFS
sqlite3_vfs g_vfs;
sqlite3_io_methods g_methods;

// A file of the fault VFS: SQLite's sqlite3_file header, then the real VFS's file.
struct FaultFile {
  sqlite3_file base;
  sqlite3_file* real;
  std::string* path;  // the file's full path, for the undo log
};
sqlite3_file* Real(sqlite3_file* f) { return reinterpret_cast<FaultFile*>(f)->real; }

int FClose(sqlite3_file* f) {
  FaultFile* ff = reinterpret_cast<FaultFile*>(f);
  delete ff->path;
  ff->path = nullptr;
  return Real(f)->pMethods->xClose(Real(f));
}
int FRead(sqlite3_file* f, void* p, int n, sqlite3_int64 off) {
  return Real(f)->pMethods->xRead(Real(f), p, n, off);
}
int FWrite(sqlite3_file* f, const void* p, int n, sqlite3_int64 off) {
  if (g_active == nullptr) return Real(f)->pMethods->xWrite(Real(f), p, n, off);
  int64_t store = 0;
  switch (g_active->OnWrite(n, &store)) {
    case FaultEnv::Write::kFull:
      return SQLITE_FULL;
    case FaultEnv::Write::kDead:
      return SQLITE_IOERR_WRITE;
    case FaultEnv::Write::kOk:
      break;
  }
  if (store == 0) return SQLITE_OK;  // torn: nothing of it reached the disk
  const std::string* path = reinterpret_cast<FaultFile*>(f)->path;
  if (path != nullptr) RememberBeforeWrite(*path, off, store);
  return Real(f)->pMethods->xWrite(Real(f), p, static_cast<int>(store), off);
}
int FTruncate(sqlite3_file* f, sqlite3_int64 size) {
  if (g_active != nullptr && g_active->crashed()) return SQLITE_IOERR_TRUNCATE;
  return Real(f)->pMethods->xTruncate(Real(f), size);
}
int FSync(sqlite3_file* f, int flags) {
  if (g_active != nullptr && !g_active->OnSync()) return SQLITE_IOERR_FSYNC;
  const int rc = Real(f)->pMethods->xSync(Real(f), flags);
  const std::string* path = reinterpret_cast<FaultFile*>(f)->path;
  if (rc == SQLITE_OK && path != nullptr) RememberSync(*path);
  return rc;
}
int FFileSize(sqlite3_file* f, sqlite3_int64* size) {
  return Real(f)->pMethods->xFileSize(Real(f), size);
}
int FLock(sqlite3_file* f, int l) { return Real(f)->pMethods->xLock(Real(f), l); }
int FUnlock(sqlite3_file* f, int l) { return Real(f)->pMethods->xUnlock(Real(f), l); }
int FCheckReservedLock(sqlite3_file* f, int* out) {
  return Real(f)->pMethods->xCheckReservedLock(Real(f), out);
}
int FFileControl(sqlite3_file* f, int op, void* arg) {
  return Real(f)->pMethods->xFileControl(Real(f), op, arg);
}
int FSectorSize(sqlite3_file* f) { return Real(f)->pMethods->xSectorSize(Real(f)); }
int FDeviceCharacteristics(sqlite3_file* f) {
  return Real(f)->pMethods->xDeviceCharacteristics(Real(f));
}
int FShmMap(sqlite3_file* f, int page, int size, int extend, void volatile** p) {
  return Real(f)->pMethods->xShmMap(Real(f), page, size, extend, p);
}
int FShmLock(sqlite3_file* f, int offset, int n, int flags) {
  return Real(f)->pMethods->xShmLock(Real(f), offset, n, flags);
}
void FShmBarrier(sqlite3_file* f) { Real(f)->pMethods->xShmBarrier(Real(f)); }
int FShmUnmap(sqlite3_file* f, int del) { return Real(f)->pMethods->xShmUnmap(Real(f), del); }
int FFetch(sqlite3_file* f, sqlite3_int64 off, int n, void** p) {
  return Real(f)->pMethods->xFetch(Real(f), off, n, p);
}
int FUnfetch(sqlite3_file* f, sqlite3_int64 off, void* p) {
  return Real(f)->pMethods->xUnfetch(Real(f), off, p);
}

int VOpen(sqlite3_vfs*, sqlite3_filename name, sqlite3_file* file, int flags, int* out) {
  FaultFile* f = reinterpret_cast<FaultFile*>(file);
  f->real = reinterpret_cast<sqlite3_file*>(f + 1);
  f->base.pMethods = nullptr;
  f->path = nullptr;
  const int rc = g_real->xOpen(g_real, name, f->real, flags, out);
  if (f->real->pMethods != nullptr) {
    f->base.pMethods = &g_methods;
    if (name != nullptr) f->path = new std::string(name);  // full path (xFullPathname's)
  }
  return rc;
}
int VDelete(sqlite3_vfs*, const char* name, int sync) {
  return g_real->xDelete(g_real, name, sync);
}
int VAccess(sqlite3_vfs*, const char* name, int flags, int* out) {
  return g_real->xAccess(g_real, name, flags, out);
}
int VFullPathname(sqlite3_vfs*, const char* name, int n, char* out) {
  return g_real->xFullPathname(g_real, name, n, out);
}
void* VDlOpen(sqlite3_vfs*, const char* name) { return g_real->xDlOpen(g_real, name); }
void VDlError(sqlite3_vfs*, int n, char* msg) { g_real->xDlError(g_real, n, msg); }
void (*VDlSym(sqlite3_vfs*, void* h, const char* sym))(void) {
  return g_real->xDlSym(g_real, h, sym);
}
void VDlClose(sqlite3_vfs*, void* h) { g_real->xDlClose(g_real, h); }
int VRandomness(sqlite3_vfs*, int n, char* out) { return g_real->xRandomness(g_real, n, out); }
int VSleep(sqlite3_vfs*, int us) { return g_real->xSleep(g_real, us); }
int VCurrentTime(sqlite3_vfs*, double* t) { return g_real->xCurrentTime(g_real, t); }
int VGetLastError(sqlite3_vfs*, int n, char* msg) { return g_real->xGetLastError(g_real, n, msg); }
int VCurrentTimeInt64(sqlite3_vfs*, sqlite3_int64* t) {
  return g_real->xCurrentTimeInt64(g_real, t);
}

void RegisterVfs() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_real = sqlite3_vfs_find(nullptr);
    g_methods = sqlite3_io_methods{3,
                                   FClose,
                                   FRead,
                                   FWrite,
                                   FTruncate,
                                   FSync,
                                   FFileSize,
                                   FLock,
                                   FUnlock,
                                   FCheckReservedLock,
                                   FFileControl,
                                   FSectorSize,
                                   FDeviceCharacteristics,
                                   FShmMap,
                                   FShmLock,
                                   FShmBarrier,
                                   FShmUnmap,
                                   FFetch,
                                   FUnfetch};
    g_vfs = *g_real;
    g_vfs.iVersion = 2;
    g_vfs.szOsFile = static_cast<int>(sizeof(FaultFile)) + g_real->szOsFile;
    g_vfs.zName = "demsvc-fault";
    g_vfs.pNext = nullptr;
    g_vfs.pAppData = nullptr;
    g_vfs.xOpen = VOpen;
    g_vfs.xDelete = VDelete;
    g_vfs.xAccess = VAccess;
    g_vfs.xFullPathname = VFullPathname;
    g_vfs.xDlOpen = VDlOpen;
    g_vfs.xDlError = VDlError;
    g_vfs.xDlSym = VDlSym;
    g_vfs.xDlClose = VDlClose;
    g_vfs.xRandomness = VRandomness;
    g_vfs.xSleep = VSleep;
    g_vfs.xCurrentTime = VCurrentTime;
    g_vfs.xGetLastError = VGetLastError;
    g_vfs.xCurrentTimeInt64 = VCurrentTimeInt64;
    sqlite3_vfs_register(&g_vfs, 0);
  });
}

class FaultWritableFile final : public WritableFile {
 public:
  FaultWritableFile(FaultEnv* env, std::string path, std::unique_ptr<WritableFile> real)
      : env_(env), path_(std::move(path)), real_(std::move(real)) {}
  Status Append(std::string_view data) override {
    int64_t store = 0;
    switch (env_->OnWrite(static_cast<int64_t>(data.size()), &store)) {
      case FaultEnv::Write::kFull:
        return Status::IoError(path_ + ": write failed: " + std::strerror(ENOSPC));
      case FaultEnv::Write::kDead:
        return Status::IoError(path_ + ": write failed: " + std::strerror(EIO));
      case FaultEnv::Write::kOk:
        break;
    }
    // (Appended through a buffer: the size at the last sync is what a power loss leaves.)
    {
      std::lock_guard<std::mutex> lock(g_undo_mu);
      g_undo.try_emplace(path_, Undo{0, {}});
    }
    return real_->Append(data.substr(0, static_cast<size_t>(store)));
  }
  Status Sync() override {
    if (!env_->OnSync()) return Status::IoError(path_ + ": flush failed: " + std::strerror(EIO));
    DEM_RETURN_IF_ERROR(real_->Sync());
    RememberSync(path_);
    return Status::Ok();
  }
  Status Close() override { return real_->Close(); }

 private:
  FaultEnv* env_;
  std::string path_;
  std::unique_ptr<WritableFile> real_;
};

}  // namespace

FaultEnv::FaultEnv() {
  RegisterVfs();
  g_active = this;
}

FaultEnv::~FaultEnv() {
  if (g_active == this) g_active = nullptr;
}

void FaultEnv::DropUnsyncedData() {
  std::lock_guard<std::mutex> lock(g_undo_mu);
  for (auto& [path, u] : g_undo) {
    const int fd = open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) continue;  // removed or renamed since (a rename is the folder's, not modelled)
    for (auto w = u.writes.rbegin(); w != u.writes.rend(); ++w)
      if (!w->second.empty() && pwrite(fd, w->second.data(), w->second.size(), w->first) < 0)
        std::perror("DropUnsyncedData: pwrite");
    if (ftruncate(fd, std::max<int64_t>(u.synced_size, 0)) != 0)
      std::perror("DropUnsyncedData: ftruncate");
    close(fd);
  }
  g_undo.clear();
}

FaultEnv::Write FaultEnv::OnWrite(int64_t n, int64_t* store) {
  *store = 0;
  if (crashed_) return Write::kDead;
  const int64_t space = space_;
  if (space >= 0) {
    if (n > space) return Write::kFull;
    space_ = space - n;
  }
  const int64_t tear = tear_;
  if (tear >= 0) {
    if (n >= tear) {  // the power goes inside (or at the end of) this write
      *store = tear;
      crashed_ = true;
      return Write::kOk;
    }
    tear_ = tear - n;
  }
  *store = n;
  return Write::kOk;
}

Result<std::unique_ptr<WritableFile>> FaultEnv::NewWritableFile(const std::string& path) {
  if (crashed_) return Status::IoError(path + ": cannot create: " + std::strerror(EIO));
  Result<std::unique_ptr<WritableFile>> real = Env::Default()->NewWritableFile(path);
  if (!real.ok()) return real.status();
  return std::unique_ptr<WritableFile>(new FaultWritableFile(this, path, std::move(*real)));
}

Status FaultEnv::Rename(const std::string& from, const std::string& to) {
  if (crashed_) return Status::IoError(to + ": rename failed: " + std::strerror(EIO));
  return Env::Default()->Rename(from, to);
}

Status FaultEnv::SyncDir(const std::string& dir) {
  if (!OnSync()) return Status::IoError(dir + ": fsync failed: " + std::strerror(EIO));
  return Env::Default()->SyncDir(dir);
}

Status FaultEnv::CreateDirs(const std::string& dir) {
  if (crashed_) return Status::IoError(dir + ": cannot create: " + std::strerror(EIO));
  return Env::Default()->CreateDirs(dir);
}

}  // namespace dem::server
