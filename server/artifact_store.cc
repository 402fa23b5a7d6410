#include "server/artifact_store.h"

#include "server/convert.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace dem::server {

namespace fs = std::filesystem;

std::string HexDigest(const unsigned char* digest, unsigned int n) {
  static const char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) { EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr); }
Sha256::~Sha256() { EVP_MD_CTX_free(ctx_); }
void Sha256::Update(const void* data, size_t n) { EVP_DigestUpdate(ctx_, data, n); }
std::string Sha256::Hex() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(ctx_, digest, &n);
  return HexDigest(digest, n);
}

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
  f_.reset();
  if (written) std::remove(tmp_path_.c_str());
}

Status ArtifactWriter::Append(const std::string& data) {
  if (f_ == nullptr) return Status::FailedPrecondition(tmp_path_ + ": already sealed");
  DEM_RETURN_IF_ERROR(f_->Append(data));
  sha_->Update(data.data(), data.size());
  size_ += static_cast<int64_t>(data.size());
  return Status::Ok();
}

Result<ArtifactRecord> ArtifactWriter::Seal() {
  if (f_ == nullptr) return Status::FailedPrecondition(tmp_path_ + ": already sealed");
  DEM_RETURN_IF_ERROR(f_->Sync());
  DEM_RETURN_IF_ERROR(f_->Close());
  f_.reset();
  sealed_ = true;
  return ArtifactRecord{name_, size_, sha_->Hex()};
}

Status ArtifactWriter::Place() {
  if (!sealed_) return Status::FailedPrecondition(tmp_path_ + ": not sealed");
  DEM_RETURN_IF_ERROR(env_->Rename(tmp_path_, final_path_));
  sealed_ = false;  // nothing left to remove
  // The rename is durable once the folder is synced; until then a crash may lose it, so a
  // failed sync is an error (the caller records nothing).
  return env_->SyncDir(fs::path(final_path_).parent_path().string());
}

Result<std::unique_ptr<ArtifactWriter>> ArtifactStore::Create(int64_t case_id,
                                                              const std::string& name) {
  DEM_RETURN_IF_ERROR(ValidateArtifactName(name));
  static std::atomic<uint64_t> counter{0};
  std::unique_ptr<ArtifactWriter> w(new ArtifactWriter());
  w->env_ = env_;
  w->name_ = name;
  w->final_path_ = root_ + "/c-" + std::to_string(case_id) + "/" + name;
  w->tmp_path_ = w->final_path_ + ".part" + std::to_string(getpid()) + "-" +
                 std::to_string(counter++);
  DEM_RETURN_IF_ERROR(env_->CreateDirs(fs::path(w->final_path_).parent_path().string()));
  Result<std::unique_ptr<WritableFile>> f = env_->NewWritableFile(w->tmp_path_);
  if (!f.ok()) return f.status();
  w->f_ = std::move(*f);
  w->sha_ = std::make_unique<Sha256>();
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

Result<std::unique_ptr<ArtifactReader>> ArtifactStore::OpenReader(
    int64_t case_id, const ArtifactRecord& record) const {
  Result<FILE*> f = Open(case_id, record);
  if (!f.ok()) return f.status();
  std::unique_ptr<ArtifactReader> r(new ArtifactReader());
  r->f_ = *f;
  r->case_id_ = case_id;
  r->record_ = record;
  return r;
}

ArtifactReader::~ArtifactReader() {
  if (f_ != nullptr) std::fclose(f_);
}

Result<size_t> ArtifactReader::Read(char* buf, size_t n) {
  const int64_t total = record_.size_bytes;
  if (offset_ >= total) return size_t{0};
  const size_t want = static_cast<size_t>(std::min<int64_t>(static_cast<int64_t>(n), total - offset_));
  const size_t got = std::fread(buf, 1, want, f_);
  if (got == 0)
    return Status::IoError("artifact \"" + record_.name + "\" could be read to " +
                           std::to_string(offset_) + " of " + std::to_string(total) +
                           " bytes only");
  sha_.Update(buf, got);
  if (offset_ + static_cast<int64_t>(got) >= total && !record_.sha256.empty()) {
    const std::string hex = sha_.Hex();
    if (hex != record_.sha256)
      return Status::IoError("artifact \"" + record_.name + "\" of case c-" +
                             std::to_string(case_id_) + " is damaged on disk (SHA-256 " + hex +
                             ", recorded " + record_.sha256 +
                             "); not served. Run the case again to regenerate it");
  }
  offset_ += static_cast<int64_t>(got);
  return got;
}

}  // namespace dem::server
