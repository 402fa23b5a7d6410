// ArtifactStore: the files workers upload, under <data>/artifacts/c-<id>/<name>. A file is
// written to a temporary name and fsynced (Seal), and renamed into place (Place) only while
// the store records it under the uploader's lease (JobStore::PutArtifact runs Place inside
// its transaction), so a crash never leaves half a file under its real name and a worker
// whose lease ended meanwhile never replaces the file of the worker that holds the case.
// Names are relative paths without "..", at most 200 characters. Downloads (Open) serve only
// recorded files, opened without following symlinks and of the recorded size.
#ifndef DEMSVC_SERVER_ARTIFACT_STORE_H_
#define DEMSVC_SERVER_ARTIFACT_STORE_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "server/job_store.h"
#include "worker/engine/status.h"

namespace dem::server {

Status ValidateArtifactName(const std::string& name);

class ArtifactWriter {
 public:
  ~ArtifactWriter();
  Status Append(const std::string& data);
  int64_t size() const { return size_; }
  // Flushes, fsyncs and closes the temporary file; returns the record (size, sha256).
  Result<ArtifactRecord> Seal();
  // After Seal: renames the file into place and syncs its folder.
  Status Place();

 private:
  friend class ArtifactStore;
  ArtifactWriter() = default;
  struct Sha;
  std::string tmp_path_, final_path_, name_;
  FILE* f_ = nullptr;
  bool sealed_ = false;  // sealed and not yet placed: the destructor removes the file
  int64_t size_ = 0;
  std::unique_ptr<Sha> sha_;
};

class ArtifactStore {
 public:
  explicit ArtifactStore(std::string root) : root_(std::move(root)) {}
  Result<std::unique_ptr<ArtifactWriter>> Create(int64_t case_id, const std::string& name);
  // Opens the recorded file for reading: NotFound unless it is a regular file reached through
  // no symlink, DataLoss-like IoError unless its size is the recorded one. The caller closes.
  Result<FILE*> Open(int64_t case_id, const ArtifactRecord& record) const;

 private:
  std::string root_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_ARTIFACT_STORE_H_
