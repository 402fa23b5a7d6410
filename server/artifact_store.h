// ArtifactStore: the files workers upload, under <data>/artifacts/c-<id>/<name>. A file is
// written to a temporary name and fsynced (Seal), and renamed into place (Place) only while
// the store records it under the uploader's lease (JobStore::PutArtifact runs Place under its
// lock right after committing the record, and puts the old record back if Place fails), so a
// crash never leaves half a file under its real name and a worker whose lease ended
// meanwhile never replaces the file of the worker that holds the case.
// Names are relative paths without "..", at most 200 characters. Downloads (Open) serve only
// recorded files, opened without following symlinks and of the recorded size.
#ifndef DEMSVC_SERVER_ARTIFACT_STORE_H_
#define DEMSVC_SERVER_ARTIFACT_STORE_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "server/file_env.h"
#include "server/job_store.h"
#include "model/status.h"

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX

namespace dem::server {

Status ValidateArtifactName(const std::string& name);

// Lower-case hex of a digest.
std::string HexDigest(const unsigned char* digest, unsigned int n);

// SHA-256 of a stream of bytes (a download checks what it serves against the record).
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(const void* data, size_t n);
  std::string Hex();  // once, at the end

 private:
  ::evp_md_ctx_st* ctx_;
};

class ArtifactWriter {
 public:
  ~ArtifactWriter();
  Status Append(const std::string& data);
  int64_t size() const { return size_; }
  // Flushes, fsyncs and closes the temporary file; returns the record (size, sha256).
  Result<ArtifactRecord> Seal();
  // After Seal: renames the file into place and syncs its folder (an error if the sync fails:
  // the caller's transaction then records nothing, and downloads serve only what is recorded).
  Status Place();

 private:
  friend class ArtifactStore;
  ArtifactWriter() = default;
  Env* env_ = nullptr;
  std::string tmp_path_, final_path_, name_;
  std::unique_ptr<WritableFile> f_;
  bool sealed_ = false;  // sealed and not yet placed: the destructor removes the file
  int64_t size_ = 0;
  std::unique_ptr<Sha256> sha_;
};

// A recorded file, read in order. The read that reaches the end first checks the SHA-256 of
// everything read against the record's and, on a mismatch, returns an error instead of the
// last bytes: a file damaged on disk (a torn or lost write of the same size) is never served
// whole.
class ArtifactReader {
 public:
  ~ArtifactReader();
  // Up to n bytes into buf; 0 once everything was read.
  Result<size_t> Read(char* buf, size_t n);
  int64_t offset() const { return offset_; }
  int64_t size() const { return record_.size_bytes; }

 private:
  friend class ArtifactStore;
  ArtifactReader() = default;
  FILE* f_ = nullptr;
  int64_t case_id_ = 0;
  ArtifactRecord record_;
  int64_t offset_ = 0;
  Sha256 sha_;
};

class ArtifactStore {
 public:
  // Files under `root`, written through `env` (tests inject faults through theirs).
  explicit ArtifactStore(std::string root, Env* env = Env::Default())
      : root_(std::move(root)), env_(env) {}
  Result<std::unique_ptr<ArtifactWriter>> Create(int64_t case_id, const std::string& name);
  // Opens the recorded file for reading: NotFound unless it is a regular file reached through
  // no symlink, DataLoss-like IoError unless its size is the recorded one. The caller closes.
  Result<FILE*> Open(int64_t case_id, const ArtifactRecord& record) const;
  // Open, in a reader that checks the recorded SHA-256.
  Result<std::unique_ptr<ArtifactReader>> OpenReader(int64_t case_id,
                                                     const ArtifactRecord& record) const;

 private:
  std::string root_;
  Env* env_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_ARTIFACT_STORE_H_
