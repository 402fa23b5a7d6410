#include "server/artifact_store.h"

#include <fcntl.h>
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
    return Status::InvalidArgument("name \"" + name + "\" must be a relative path");
  for (const auto& part : fs::path(name)) {
    if (part == ".." || part == ".")
      return Status::InvalidArgument("name \"" + name + "\" must not contain . or ..");
  }
  for (char c : name) {
    if (static_cast<unsigned char>(c) < 0x20)
      return Status::InvalidArgument("name contains a control character");
  }
  return Status::Ok();
}

ArtifactWriter::~ArtifactWriter() {
  if (f_ != nullptr) {
    std::fclose(f_);
    std::remove(tmp_path_.c_str());
  }
}

Status ArtifactWriter::Append(const std::string& data) {
  if (std::fwrite(data.data(), 1, data.size(), f_) != data.size())
    return Status::IoError(tmp_path_ + ": write failed: " + std::strerror(errno));
  EVP_DigestUpdate(sha_->ctx, data.data(), data.size());
  size_ += static_cast<int64_t>(data.size());
  return Status::Ok();
}

Result<ArtifactRecord> ArtifactWriter::Finish() {
  if (std::fflush(f_) != 0 || fsync(fileno(f_)) != 0) {
    return Status::IoError(tmp_path_ + ": flush failed: " + std::strerror(errno));
  }
  std::fclose(f_);
  f_ = nullptr;
  std::error_code ec;
  fs::rename(tmp_path_, final_path_, ec);
  if (ec) return Status::IoError(final_path_ + ": rename failed: " + ec.message());
  // The rename is durable once the directory is synced.
  const int dir = open(fs::path(final_path_).parent_path().c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    fsync(dir);
    close(dir);
  }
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

Result<std::string> ArtifactStore::Path(int64_t case_id, const std::string& name) const {
  DEM_RETURN_IF_ERROR(ValidateArtifactName(name));
  const std::string p = root_ + "/c-" + std::to_string(case_id) + "/" + name;
  if (!fs::is_regular_file(p))
    return Status::NotFound("case c-" + std::to_string(case_id) + " has no artifact \"" + name +
                            "\"");
  return p;
}

}  // namespace dem::server
