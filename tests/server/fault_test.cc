// The stores under injected faults (tests/server/fault_env.h, issue 18's fault seam): a full
// disk, failing fsyncs and a torn write followed by a power loss, under the artifact store and
// under the SQLite job store. What must hold: every error is returned, never a crash; nothing
// that was acknowledged is lost (reopened with the real file system afterwards); nothing
// half-written is served; a retried submission with its key adds no duplicate.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "server/artifact_store.h"
#include "server/sqlite_job_store.h"
#include "tests/server/fault_env.h"

namespace dem::server {
namespace {

namespace fs = std::filesystem;

class FaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dem-fault-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    env_ = std::make_unique<FaultEnv>();
    Reopen(env_.get());
    artifacts_ = std::make_unique<ArtifactStore>((dir_ / "artifacts").string(), env_.get());
  }
  void TearDown() override {
    store_.reset();
    env_.reset();
    fs::remove_all(dir_);
  }
  void Reopen(Env* env) {
    store_.reset();
    auto s = SqliteJobStore::Open((dir_ / "demd.sqlite").string(), env);
    ASSERT_TRUE(s.ok()) << s.status().message();
    store_ = std::move(*s);
  }
  // After the "power loss": the store closed as it can, the disk read back by a process with
  // the real file system (Open runs SQLite's recovery and its quick_check).
  void RestartOnTheRealDisk() {
    store_.reset();
    env_->DropUnsyncedData();
    env_.reset();
    Reopen(Env::Default());
    artifacts_ = std::make_unique<ArtifactStore>((dir_ / "artifacts").string(), Env::Default());
  }
  // An upload as demd's UploadArtifact makes it: write, seal, record and place under the lease.
  Status Upload(int64_t id, const std::string& lease, const std::string& name,
                const std::string& data) {
    auto w = artifacts_->Create(id, name);
    if (!w.ok()) return w.status();
    DEM_RETURN_IF_ERROR((*w)->Append(data));
    Result<ArtifactRecord> rec = (*w)->Seal();
    if (!rec.ok()) return rec.status();
    return store_->PutArtifact(id, lease, *rec, [&] { return (*w)->Place(); });
  }
  // The whole file through the checking reader, or the reader's error.
  std::string ReadAll(int64_t id, const std::string& name, Status* st) {
    Result<ArtifactRecord> rec = store_->GetArtifact(id, name);
    if (!rec.ok()) {
      *st = rec.status();
      return "";
    }
    auto r = artifacts_->OpenReader(id, *rec);
    if (!r.ok()) {
      *st = r.status();
      return "";
    }
    std::string out, buf(1 << 20, '\0');
    while (true) {
      Result<size_t> n = (*r)->Read(buf.data(), buf.size());
      if (!n.ok()) {
        *st = n.status();
        return out;
      }
      if (*n == 0) break;
      out.append(buf.data(), *n);
    }
    *st = Status::Ok();
    return out;
  }
  std::set<std::string> Specs() {
    std::set<std::string> out;
    auto cases = store_->ListCases({}, 0, 1000);
    EXPECT_TRUE(cases.ok()) << cases.status().message();
    for (const CaseRecord& c : *cases) out.insert(c.spec);
    return out;
  }
  NewCase Case(int k) { return {"spec-" + std::to_string(k), 45, 30, k}; }
  fs::path CaseFolder(int64_t id) const {
    return dir_ / "artifacts" / ("c-" + std::to_string(id));
  }
  int FilesIn(const fs::path& p) const {
    if (!fs::exists(p)) return 0;
    int n = 0;
    for (const auto& e : fs::recursive_directory_iterator(p)) n += e.is_regular_file();
    return n;
  }

  fs::path dir_;
  std::unique_ptr<FaultEnv> env_;
  std::unique_ptr<SqliteJobStore> store_;
  std::unique_ptr<ArtifactStore> artifacts_;
};

TEST_F(FaultTest, AFullDiskFailsASubmissionAndLosesNoEarlierOne) {
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(store_->AddCase(Case(k), "", k).ok());
  env_->SetSpace(2000);  // less than one commit's WAL frames
  int refused = 0;
  for (int k = 20; k < 30; ++k) refused += !store_->AddCase(Case(k), "", k).ok();
  EXPECT_EQ(refused, 10);
  env_->SetSpace(-1);  // space freed: the store carries on
  ASSERT_TRUE(store_->AddCase(Case(30), "", 30).ok());
  RestartOnTheRealDisk();
  const std::set<std::string> specs = Specs();
  EXPECT_EQ(specs.size(), 21u);
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(specs.count("spec-" + std::to_string(k)));
  EXPECT_TRUE(specs.count("spec-30"));
}

TEST_F(FaultTest, AFailedFsyncIsNotAnAcknowledgementAndItsRetryAddsNoDuplicate) {
  ASSERT_TRUE(store_->AddCase(Case(0), "key-0", 0).ok());
  env_->FailSyncs(true);
  auto failed = store_->AddCase(Case(1), "key-1", 1);
  EXPECT_FALSE(failed.ok());
  env_->FailSyncs(false);
  // The client retries with its key: one case, whether or not the failed commit's frames
  // made it into the journal.
  auto retry = store_->AddCase(Case(1), "key-1", 2);
  ASSERT_TRUE(retry.ok()) << retry.status().message();
  auto again = store_->AddCase(Case(1), "key-1", 3);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->existed);
  EXPECT_EQ(again->id, retry->id);
  RestartOnTheRealDisk();
  const std::set<std::string> specs = Specs();
  EXPECT_EQ(specs.size(), 2u);
  EXPECT_EQ(store_->ListCases({}, 0, 1000)->size(), 2u);
}

// The power goes in the middle of a write, at many points of the next commits: after the
// restart the database opens (SQLite's recovery drops the torn transaction; Open's
// quick_check passes), holds every submission acknowledged before the loss, and at most the
// one in flight.
TEST_F(FaultTest, ATornWriteAndPowerLossLoseNothingAcknowledged) {
  int trials = 0, in_flight_kept = 0;
  for (int64_t tear : {0, 1, 100, 4095, 4096, 4200, 9000, 20000, 50000}) {
    store_.reset();
    env_ = std::make_unique<FaultEnv>();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Reopen(env_.get());
    std::set<std::string> acknowledged;
    for (int k = 0; k < 10; ++k) {
      ASSERT_TRUE(store_->AddCase(Case(k), "", k).ok());
      acknowledged.insert("spec-" + std::to_string(k));
    }
    env_->TearAt(tear);
    std::string in_flight;
    for (int k = 10; k < 200 && !env_->crashed(); ++k) {
      in_flight = "spec-" + std::to_string(k);
      if (store_->AddCase(Case(k), "", k).ok() && !env_->crashed())
        acknowledged.insert(in_flight);
    }
    ASSERT_TRUE(env_->crashed()) << "tear at " << tear;
    EXPECT_FALSE(store_->AddCase(Case(999), "", 999).ok());  // the disk is gone
    RestartOnTheRealDisk();
    const std::set<std::string> specs = Specs();
    for (const std::string& s : acknowledged) EXPECT_TRUE(specs.count(s)) << s << " lost, tear " << tear;
    EXPECT_LE(specs.size(), acknowledged.size() + 1) << "tear " << tear;
    for (const std::string& s : specs)
      EXPECT_TRUE(acknowledged.count(s) || s == in_flight) << s << ", tear " << tear;
    in_flight_kept += specs.count(in_flight) && !acknowledged.count(in_flight);
    ++trials;
  }
  std::printf("  %d power losses mid-write: nothing acknowledged lost (%d kept the commit "
              "in flight)\n", trials, in_flight_kept);
}

TEST_F(FaultTest, AnUploadOnAFullDiskLeavesNoFile) {
  auto c = store_->AddCase(Case(0), "", 0);
  ASSERT_TRUE(c.ok());
  auto w = artifacts_->Create(c->id, "snap_000000.vtp");
  ASSERT_TRUE(w.ok()) << w.status().message();
  env_->SetSpace(1000);
  const Status st = (*w)->Append(std::string(4000, 'x'));
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  EXPECT_NE(st.message().find("No space left"), std::string::npos) << st.message();
  w->reset();
  EXPECT_EQ(FilesIn(CaseFolder(c->id)), 0);  // no .part left behind
}

TEST_F(FaultTest, AFailingFsyncOfTheFileOrItsFolderRecordsNothing) {
  auto c = store_->AddCase(Case(0), "", 0);
  ASSERT_TRUE(c.ok());
  auto lease = store_->LeaseNext("w", 0, 1000);
  ASSERT_TRUE(lease.ok() && lease->has_value());
  // The file's fsync fails: Seal says so, the writer removes its temporary file.
  {
    auto w = artifacts_->Create(c->id, "result.json");
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->Append("{}").ok());
    env_->FailSyncs(true);
    EXPECT_EQ((*w)->Seal().status().code(), Status::Code::kIoError);
    env_->FailSyncs(false);
  }
  EXPECT_EQ(FilesIn(CaseFolder(c->id)), 0);
  // The folder's fsync after the rename fails: the record's transaction rolls back, so the
  // file is not served (it is not durable).
  auto w = artifacts_->Create(c->id, "result.json");
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE((*w)->Append("{\"a\": 1}").ok());
  auto rec = (*w)->Seal();
  ASSERT_TRUE(rec.ok());
  const Status placed = store_->PutArtifact(c->id, (*lease)->lease_id, *rec, [&] {
    env_->FailSyncs(true);
    Status s = (*w)->Place();
    env_->FailSyncs(false);
    return s;
  });
  EXPECT_EQ(placed.code(), Status::Code::kIoError) << placed.message();
  EXPECT_EQ(store_->GetArtifact(c->id, "result.json").status().code(), Status::Code::kNotFound);
}

// The power goes while a second file is being uploaded: after the restart the first file,
// acknowledged, is there whole (what was synced survives), and nothing of the second is
// recorded or left under its name.
TEST_F(FaultTest, PowerLossDuringAnUploadKeepsTheFilesAcknowledgedBefore) {
  auto c = store_->AddCase(Case(0), "", 0);
  ASSERT_TRUE(c.ok());
  auto lease = store_->LeaseNext("w", 0, 1000);
  ASSERT_TRUE(lease.ok() && lease->has_value());
  const std::string first(5000, 'a'), second(8000, 'b');
  ASSERT_TRUE(Upload(c->id, (*lease)->lease_id, "result.json", first).ok());
  env_->TearAt(3000);  // inside the second file's bytes
  const Status st = Upload(c->id, (*lease)->lease_id, "timeseries.csv", second);
  EXPECT_FALSE(st.ok());
  EXPECT_TRUE(env_->crashed());
  RestartOnTheRealDisk();
  Status read;
  EXPECT_EQ(ReadAll(c->id, "result.json", &read), first);
  EXPECT_TRUE(read.ok()) << read.message();
  EXPECT_EQ(ReadAll(c->id, "timeseries.csv", &read), "");
  EXPECT_EQ(read.code(), Status::Code::kNotFound);
  EXPECT_FALSE(fs::exists(CaseFolder(c->id) / "timeseries.csv"));
}

// A recorded file damaged on disk afterwards (a lost or torn write of the same size): the
// reader refuses to hand out its last bytes, so no download of it ends with OK.
TEST_F(FaultTest, AFileDamagedOnDiskIsNotServedWhole) {
  auto c = store_->AddCase(Case(0), "", 0);
  ASSERT_TRUE(c.ok());
  auto lease = store_->LeaseNext("w", 0, 1000);
  ASSERT_TRUE(lease.ok() && lease->has_value());
  const std::string data(3 << 20, 'd');  // three chunks of 1 MiB
  auto w = artifacts_->Create(c->id, "timeseries.csv");
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE((*w)->Append(data).ok());
  auto rec = (*w)->Seal();
  ASSERT_TRUE(rec.ok());
  ASSERT_TRUE(store_->PutArtifact(c->id, (*lease)->lease_id, *rec, [&] {
    return (*w)->Place();
  }).ok());
  Status st;
  EXPECT_EQ(ReadAll(c->id, "timeseries.csv", &st), data);
  EXPECT_TRUE(st.ok()) << st.message();
  {  // a page of zeros where the data was: same size
    std::fstream f(CaseFolder(c->id) / "timeseries.csv", std::ios::in | std::ios::out |
                                                            std::ios::binary);
    f.seekp(1 << 20);
    f.write(std::string(4096, '\0').data(), 4096);
  }
  const std::string got = ReadAll(c->id, "timeseries.csv", &st);
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  EXPECT_NE(st.message().find("damaged on disk"), std::string::npos) << st.message();
  EXPECT_LT(got.size(), data.size());
}

}  // namespace
}  // namespace dem::server
