// ArtifactStore: the files workers upload, under <data>/artifacts/c-<id>/<name>. A file is
// written to a temporary name, fsynced and renamed, so a crash never leaves half a file under
// its real name. Names are relative paths without "..", at most 200 characters.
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
  // Flushes, fsyncs and renames into place; returns the record (size, sha256).
  Result<ArtifactRecord> Finish();

 private:
  friend class ArtifactStore;
  ArtifactWriter() = default;
  struct Sha;
  std::string tmp_path_, final_path_, name_;
  FILE* f_ = nullptr;
  int64_t size_ = 0;
  std::unique_ptr<Sha> sha_;
};

class ArtifactStore {
 public:
  explicit ArtifactStore(std::string root) : root_(std::move(root)) {}
  Result<std::unique_ptr<ArtifactWriter>> Create(int64_t case_id, const std::string& name);
  // The file's path, or NotFound.
  Result<std::string> Path(int64_t case_id, const std::string& name) const;

 private:
  std::string root_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_ARTIFACT_STORE_H_
