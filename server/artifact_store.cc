#include "server/artifact_store.h"

#include "server/convert.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace dem::server {

namespace fs = std::filesystem;

struct ArtifactWriter::Sha {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  ~Sha() { EVP_MD_CTX_free(ctx); }
};

Status ValidateArtifactName(const std::string& name) {
  if (name.empty() || name.size() > 200)
    return Status::InvalidArgument("name must be 1-200 characters, got " +
                                   std::to_string(name.size()));
  if (name.front() == '/' || name.find('\\') != std::string::npos)
    return Status::InvalidArgument("name " + Shown(name) + " must be a relative path");
  for (const auto& part : fs::path(name)) {
    if (part == ".." || part == ".")
      return Status::InvalidArgument("name " + Shown(name) + " must not contain . or ..");
  }
  for (char c : name) {
    if (static_cast<unsigned char>(c) < 0x20)
      return Status::InvalidArgument("name contains a control character");
  }
  return Status::Ok();
}

ArtifactWriter::~ArtifactWriter() {
  const bool written = f_ != nullptr || sealed_;  // a temporary file is left
  if (f_ != nullptr) std::fclose(f_);
  if (written) std::remove(tmp_path_.c_str());
}

Status ArtifactWriter::Append(const std::string& data) {
  if (std::fwrite(data.data(), 1, data.size(), f_) != data.size())
    return Status::IoError(tmp_path_ + ": write failed: " + std::strerror(errno));
  EVP_DigestUpdate(sha_->ctx, data.data(), data.size());
  size_ += static_cast<int64_t>(data.size());
  return Status::Ok();
}

Result<ArtifactRecord> ArtifactWriter::Seal() {
  if (std::fflush(f_) != 0 || fsync(fileno(f_)) != 0) {
    return Status::IoError(tmp_path_ + ": flush failed: " + std::strerror(errno));
  }
  std::fclose(f_);
  f_ = nullptr;
  sealed_ = true;
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(sha_->ctx, digest, &n);
  std::string hex;
  char buf[3];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%02x", digest[i]);
    hex += buf;
  }
  return ArtifactRecord{name_, size_, hex};
}

Status ArtifactWriter::Place() {
  std::error_code ec;
  fs::rename(tmp_path_, final_path_, ec);
  if (ec) return Status::IoError(final_path_ + ": rename failed: " + ec.message());
  sealed_ = false;  // nothing left to remove
  // The rename is durable once the directory is synced.
  const int dir = open(fs::path(final_path_).parent_path().c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    fsync(dir);
    close(dir);
  }
  return Status::Ok();
}

Result<std::unique_ptr<ArtifactWriter>> ArtifactStore::Create(int64_t case_id,
                                                              const std::string& name) {
  DEM_RETURN_IF_ERROR(ValidateArtifactName(name));
  static std::atomic<uint64_t> counter{0};
  std::unique_ptr<ArtifactWriter> w(new ArtifactWriter());
  w->name_ = name;
  w->final_path_ = root_ + "/c-" + std::to_string(case_id) + "/" + name;
  w->tmp_path_ = w->final_path_ + ".part" + std::to_string(getpid()) + "-" +
                 std::to_string(counter++);
  std::error_code ec;
  fs::create_directories(fs::path(w->final_path_).parent_path(), ec);
  if (ec) return Status::IoError(w->final_path_ + ": cannot create its folder: " + ec.message());
  w->f_ = std::fopen(w->tmp_path_.c_str(), "wb");
  if (w->f_ == nullptr)
    return Status::IoError(w->tmp_path_ + ": cannot create: " + std::strerror(errno));
  w->sha_ = std::make_unique<ArtifactWriter::Sha>();
  EVP_DigestInit_ex(w->sha_->ctx, EVP_sha256(), nullptr);
  return w;
}

Result<FILE*> ArtifactStore::Open(int64_t case_id, const ArtifactRecord& record) const {
  DEM_RETURN_IF_ERROR(ValidateArtifactName(record.name));
  const std::string folder = root_ + "/c-" + std::to_string(case_id);
  auto missing = [&] {
    return Status::NotFound("case c-" + std::to_string(case_id) + " has no artifact \"" +
                            record.name + "\"");
  };
  // No component of the name may be a symlink (one planted in the case folder could point
  // anywhere on the host); the last is opened with O_NOFOLLOW, the folders checked here.
  fs::path p = folder;
  const fs::path rel(record.name);
  for (auto it = rel.begin(); it != rel.end(); ++it) {
    p /= *it;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || fs::is_symlink(st)) return missing();
  }
  const int fd = open(p.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return missing();
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    close(fd);
    return missing();
  }
  if (st.st_size != record.size_bytes) {
    close(fd);
    return Status::IoError("artifact \"" + record.name + "\" of case c-" +
                           std::to_string(case_id) + " is " + std::to_string(st.st_size) +
                           " bytes on disk but was recorded as " +
                           std::to_string(record.size_bytes) + "; not served");
  }
  FILE* f = fdopen(fd, "rb");
  if (f == nullptr) {
    close(fd);
    return Status::IoError(p.string() + ": cannot open: " + std::strerror(errno));
  }
  return f;
}

}  // namespace dem::server
