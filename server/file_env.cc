#include "server/file_env.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace dem::server {
namespace {

namespace fs = std::filesystem;

class PosixWritableFile final : public WritableFile {
 public:
  PosixWritableFile(std::string path, FILE* f) : path_(std::move(path)), f_(f) {}
  ~PosixWritableFile() override {
    if (f_ != nullptr) std::fclose(f_);
  }
  Status Append(std::string_view data) override {
    if (std::fwrite(data.data(), 1, data.size(), f_) != data.size())
      return Status::IoError(path_ + ": write failed: " + std::strerror(errno));
    return Status::Ok();
  }
  Status Sync() override {
    if (std::fflush(f_) != 0 || fsync(fileno(f_)) != 0)
      return Status::IoError(path_ + ": flush failed: " + std::strerror(errno));
    return Status::Ok();
  }
  Status Close() override {
    FILE* f = f_;
    f_ = nullptr;
    if (f != nullptr && std::fclose(f) != 0)
      return Status::IoError(path_ + ": close failed: " + std::strerror(errno));
    return Status::Ok();
  }

 private:
  std::string path_;
  FILE* f_;
};

class PosixEnv final : public Env {
 public:
  Result<std::unique_ptr<WritableFile>> NewWritableFile(const std::string& path) override {
    const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    FILE* f = fd >= 0 ? fdopen(fd, "wb") : nullptr;
    if (f == nullptr) {
      const int e = errno;
      if (fd >= 0) close(fd);
      return Status::IoError(path + ": cannot create: " + std::strerror(e));
    }
    return std::unique_ptr<WritableFile>(new PosixWritableFile(path, f));
  }
  Status Rename(const std::string& from, const std::string& to) override {
    std::error_code ec;
    fs::rename(from, to, ec);
    if (ec) return Status::IoError(to + ": rename failed: " + ec.message());
    return Status::Ok();
  }
  Status SyncDir(const std::string& dir) override {
    const int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return Status::IoError(dir + ": cannot open: " + std::strerror(errno));
    const int rc = fsync(fd);
    const int e = errno;
    close(fd);
    if (rc != 0) return Status::IoError(dir + ": fsync failed: " + std::strerror(e));
    return Status::Ok();
  }
  Status CreateDirs(const std::string& dir) override {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Status::IoError(dir + ": cannot create: " + ec.message());
    return Status::Ok();
  }
};

}  // namespace

Env* Env::Default() {
  static PosixEnv env;
  return &env;
}

}  // namespace dem::server
