// demd's UploadArtifact handler, as a worker (or an attacker holding a worker token) drives it:
// the input is a flags byte, then chunks, each a 2-byte little-endian length and that many
// bytes parsed as a dem.v1.UploadChunk. A chunk that does not parse ends the reading, as gRPC
// ends it. Flags: bit 0 puts the case's real case_id and lease_id into the first chunk, bit 1
// announces the true size and SHA-256 of the data that follows, bit 2 first stores a file of
// the same name, which a failed upload must leave as it was.
//
// Whatever the chunks, after the call:
// - OK means the reply, the record and the file served all hold exactly the bytes received;
// - an error leaves the case's records as they were (the earlier file still served whole);
// - the case's folder holds only recorded files (no temporary file left behind), none of
//   them outside it.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dem/v1/worker_service.pb.h"
#include "server/artifact_store.h"
#include "server/auth.h"
#include "server/backend.h"
#include "server/progress_hub.h"
#include "server/sqlite_job_store.h"
#include "server/worker_service.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

namespace fs = std::filesystem;
using dem::server::ArtifactRecord;

class ChunkReader final : public grpc::ServerReaderInterface<dem::v1::UploadChunk> {
 public:
  explicit ChunkReader(std::vector<dem::v1::UploadChunk> chunks) : chunks_(std::move(chunks)) {}
  void SendInitialMetadata() override {}
  bool NextMessageSize(uint32_t* sz) override {
    if (next_ >= chunks_.size()) return false;
    *sz = static_cast<uint32_t>(chunks_[next_].ByteSizeLong());
    return true;
  }
  bool Read(dem::v1::UploadChunk* msg) override {
    if (next_ >= chunks_.size()) return false;
    *msg = chunks_[next_++];
    return true;
  }
  size_t read() const { return next_; }

 private:
  std::vector<dem::v1::UploadChunk> chunks_;
  size_t next_ = 0;
};

struct World {
  fs::path root;
  std::unique_ptr<dem::server::SqliteJobStore> store;
  std::unique_ptr<dem::server::ArtifactStore> artifacts;
  dem::server::ProgressHub hub;
  dem::server::TokenTable tokens;  // empty: no authentication, as on loopback
  dem::server::Backend backend;
  std::unique_ptr<dem::server::WorkerServiceImpl> service;
};

World& TheWorld() {
  static World* w = [] {
    auto* w = new World;
    w->root = fs::path(dem::fuzz::ScratchDir()) / "upload";
    std::error_code ec;
    fs::remove_all(w->root, ec);
    fs::create_directories(w->root);
    auto s = dem::server::SqliteJobStore::Open((w->root / "demd.sqlite").string());
    if (!s.ok()) std::abort();
    w->store = std::move(*s);
    w->artifacts = std::make_unique<dem::server::ArtifactStore>((w->root / "artifacts").string());
    w->backend.store = w->store.get();
    w->backend.artifacts = w->artifacts.get();
    w->backend.hub = &w->hub;
    w->backend.tokens = &w->tokens;
    w->backend.now_ms = [] { return int64_t{1}; };
    w->service = std::make_unique<dem::server::WorkerServiceImpl>(&w->backend);
    return w;
  }();
  return *w;
}

std::string Sha256Hex(const std::string& bytes) {
  dem::server::Sha256 sha;
  sha.Update(bytes.data(), bytes.size());
  return sha.Hex();
}

// The recorded file through the checking reader; aborts unless it is served whole.
std::string Served(World& w, int64_t id, const ArtifactRecord& rec) {
  auto r = w.artifacts->OpenReader(id, rec);
  if (!r.ok()) std::abort();
  std::string out, buf(1 << 16, '\0');
  while (true) {
    dem::Result<size_t> n = (*r)->Read(buf.data(), buf.size());
    if (!n.ok()) std::abort();
    if (*n == 0) break;
    out.append(buf.data(), *n);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> Records(World& w, int64_t id) {
  auto list = w.store->ListArtifacts(id);
  if (!list.ok()) std::abort();
  std::vector<std::pair<std::string, std::string>> out;
  for (const ArtifactRecord& a : *list) out.emplace_back(a.name, a.sha256);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t flags = data[0];
  std::vector<dem::v1::UploadChunk> chunks;
  for (size_t at = 1; at + 2 <= size && chunks.size() < 64;) {
    const size_t n = data[at] | (size_t{data[at + 1]} << 8);
    at += 2;
    dem::v1::UploadChunk c;
    const bool parsed = at + n <= size && c.ParseFromArray(data + at, static_cast<int>(n));
    if (!parsed) break;  // gRPC ends the reading on a message that does not parse
    chunks.push_back(std::move(c));
    at += n;
  }
  World& w = TheWorld();
  // A fresh case, leased: its id and lease are what a worker would quote.
  auto added = w.store->AddCase({"spec", 45, 30, 0}, "", 1);
  if (!added.ok()) std::abort();
  auto leased = w.store->LeaseNext("fuzz", 1, int64_t{1} << 40);
  if (!leased.ok() || !leased->has_value()) std::abort();
  const int64_t id = (*leased)->id;
  const std::string case_id = "c-" + std::to_string(id), lease_id = (*leased)->lease_id;
  if (chunks.empty()) chunks.emplace_back();
  if (flags & 1) {
    chunks[0].set_case_id(case_id);
    chunks[0].set_lease_id(lease_id);
  }
  std::string sent;
  for (const auto& c : chunks) sent += c.data();
  if (flags & 2) {
    chunks[0].set_total_bytes(static_cast<int64_t>(sent.size()));
    chunks[0].set_sha256(Sha256Hex(sent));
  }
  grpc::ServerContext ctx;
  const std::string name = chunks[0].name();
  const std::string earlier = "an earlier upload of the same name";
  if ((flags & 4) && dem::server::ValidateArtifactName(name).ok()) {
    dem::v1::UploadChunk first;
    first.set_case_id(case_id);
    first.set_lease_id(lease_id);
    first.set_name(name);
    first.set_data(earlier);
    first.set_total_bytes(static_cast<int64_t>(earlier.size()));
    first.set_sha256(Sha256Hex(earlier));
    ChunkReader r({first});
    dem::v1::UploadReply reply;
    // (may fail: a name whose folder is an earlier file's name, for one)
    (void)w.service->Upload(ctx, &r, &reply);
  }
  const auto before = Records(w, id);

  ChunkReader reader(chunks);
  dem::v1::UploadReply reply;
  const grpc::Status st = w.service->Upload(ctx, &reader, &reply);
  const auto after = Records(w, id);
  if (st.ok()) {
    // Everything sent was read, and exactly it was stored and is served.
    if (reader.read() != chunks.size()) std::abort();
    if (reply.size_bytes() != static_cast<int64_t>(sent.size())) std::abort();
    if (reply.sha256() != Sha256Hex(sent)) std::abort();
    if (chunks[0].total_bytes() != reply.size_bytes() || chunks[0].sha256() != reply.sha256())
      std::abort();  // only what was announced is stored
    auto rec = w.store->GetArtifact(id, name);
    if (!rec.ok() || rec->sha256 != reply.sha256()) std::abort();
    if (Served(w, id, *rec) != sent) std::abort();
  } else if (after != before) {
    std::abort();  // a refused upload changed the case's records
  }
  // Every record is served whole, and the case's folder holds nothing else.
  size_t files = 0;
  for (const auto& [rec_name, sha] : after) {
    auto rec = w.store->GetArtifact(id, rec_name);
    if (!rec.ok()) std::abort();
    (void)Served(w, id, *rec);
  }
  const fs::path folder = w.root / "artifacts" / case_id;
  std::error_code ec;
  if (fs::exists(folder, ec)) {
    const std::string inside = fs::weakly_canonical(folder).string() + "/";
    for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end;
         it.increment(ec)) {
      if (!it->is_regular_file(ec)) continue;
      ++files;
      if (fs::weakly_canonical(it->path()).string().rfind(inside, 0) != 0) std::abort();
    }
  }
  if (files != after.size()) std::abort();  // a temporary or unrecorded file was left
  // Keep the database small over a long run.
  (void)w.store->CancelCase(id, 1);
  fs::remove_all(folder, ec);
  return 0;
}
