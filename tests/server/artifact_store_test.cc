// The artifact store with the job store: an upload lands under its name only while its
// lease holds the case, and downloads serve only what was recorded (issue 18, items 2 and 9).
#include "server/artifact_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "dem/v1/job.pb.h"
#include "server/convert.h"
#include "server/sqlite_job_store.h"

namespace dem::server {
namespace {

namespace fs = std::filesystem;

class ArtifactTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dem-artifacts-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    auto s = SqliteJobStore::Open((dir_ / "demd.sqlite").string());
    ASSERT_TRUE(s.ok()) << s.status().message();
    store_ = std::move(*s);
    artifacts_ = std::make_unique<ArtifactStore>((dir_ / "artifacts").string());
    auto c = store_->AddCase({"spec", 45, 30, 0}, "", 0);
    ASSERT_TRUE(c.ok());
    id_ = c->id;
  }
  void TearDown() override {
    store_.reset();
    fs::remove_all(dir_);
  }
  // What an upload does: write, seal, record and place under the lease.
  Status Upload(const std::string& lease, const std::string& name, const std::string& data) {
    auto w = artifacts_->Create(id_, name);
    if (!w.ok()) return w.status();
    DEM_RETURN_IF_ERROR((*w)->Append(data));
    Result<ArtifactRecord> rec = (*w)->Seal();
    if (!rec.ok()) return rec.status();
    return store_->PutArtifact(id_, lease, *rec, [&] { return (*w)->Place(); });
  }
  std::string Download(const std::string& name, Status* st) {
    Result<ArtifactRecord> rec = store_->GetArtifact(id_, name);
    if (!rec.ok()) {
      *st = rec.status();
      return "";
    }
    Result<FILE*> f = artifacts_->Open(id_, *rec);
    if (!f.ok()) {
      *st = f.status();
      return "";
    }
    std::string out(static_cast<size_t>(rec->size_bytes), '\0');
    EXPECT_EQ(std::fread(out.data(), 1, out.size(), *f), out.size());
    std::fclose(*f);
    *st = Status::Ok();
    return out;
  }
  fs::path CaseFolder() const { return dir_ / "artifacts" / ("c-" + std::to_string(id_)); }

  fs::path dir_;
  std::unique_ptr<SqliteJobStore> store_;
  std::unique_ptr<ArtifactStore> artifacts_;
  int64_t id_ = 0;
};

// Worker A's lease expires while it streams; B leases, uploads and completes; A's upload then
// ends. Before the fix A got FAILED_PRECONDITION but its bytes had been renamed over B's file,
// while the record kept B's size and digest.
TEST_F(ArtifactTest, AStaleUploadNeverReplacesTheFileOfTheLeaseHolder) {
  auto la = store_->LeaseNext("a", 0, 100);
  ASSERT_TRUE(la.ok() && la->has_value());
  auto wa = artifacts_->Create(id_, "result.json");
  ASSERT_TRUE(wa.ok());
  ASSERT_TRUE((*wa)->Append("from A, stale").ok());

  ASSERT_EQ(store_->ExpireLeases(200, 3)->size(), 1u);
  auto lb = store_->LeaseNext("b", 200, 1000);
  ASSERT_TRUE(lb.ok() && lb->has_value());
  ASSERT_TRUE(Upload((*lb)->lease_id, "result.json", "from B").ok());
  ASSERT_TRUE(store_->Complete(id_, (*lb)->lease_id, "result", 300).ok());

  Result<ArtifactRecord> rec_a = (*wa)->Seal();
  ASSERT_TRUE(rec_a.ok());
  const Status st = store_->PutArtifact(id_, (*la)->lease_id, *rec_a, [&] {
    return (*wa)->Place();
  });
  EXPECT_EQ(st.code(), Status::Code::kFailedPrecondition) << st.message();
  wa->reset();  // A's writer goes away: its temporary file with it

  Status dl;
  EXPECT_EQ(Download("result.json", &dl), "from B");
  EXPECT_TRUE(dl.ok()) << dl.message();
  EXPECT_EQ(store_->GetArtifact(id_, "result.json")->size_bytes, 6);
  int files = 0;
  for (const auto& e : fs::directory_iterator(CaseFolder())) {
    ++files;
    EXPECT_EQ(e.path().filename(), "result.json");
  }
  EXPECT_EQ(files, 1);
}

// Worker A uploads two files and loses its lease; worker B's run writes one. Before the fix
// the case was served with A's second file beside B's (records of an earlier lease were
// never cleared).
TEST_F(ArtifactTest, AnEarlierAttemptsFilesAreNotServedWithTheNextOnes) {
  auto la = store_->LeaseNext("a", 0, 100);
  ASSERT_TRUE(la.ok() && la->has_value());
  ASSERT_TRUE(Upload((*la)->lease_id, "snap_000000.vtp", "A0").ok());
  ASSERT_TRUE(Upload((*la)->lease_id, "snap_000001.vtp", "A1").ok());
  ASSERT_EQ(store_->ListArtifacts(id_)->size(), 2u);
  ASSERT_EQ(store_->ExpireLeases(200, 3)->size(), 1u);
  auto lb = store_->LeaseNext("b", 200, 1000);
  ASSERT_TRUE(lb.ok() && lb->has_value());
  EXPECT_TRUE(store_->ListArtifacts(id_)->empty());
  ASSERT_TRUE(Upload((*lb)->lease_id, "snap_000000.vtp", "B0").ok());
  ASSERT_TRUE(store_->Complete(id_, (*lb)->lease_id, "result", 300).ok());
  auto listed = store_->ListArtifacts(id_);
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ((*listed)[0].name, "snap_000000.vtp");
  Status dl;
  EXPECT_EQ(Download("snap_000000.vtp", &dl), "B0");
  EXPECT_EQ(Download("snap_000001.vtp", &dl), "");
  EXPECT_EQ(dl.code(), Status::Code::kNotFound);
}

TEST_F(ArtifactTest, AFailingPlaceRecordsNothing) {
  auto l = store_->LeaseNext("a", 0, 1000);
  ASSERT_TRUE(l.ok() && l->has_value());
  const Status st = store_->PutArtifact(id_, (*l)->lease_id, {"x.csv", 3, "00"},
                                        [] { return Status::IoError("disk full"); });
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  EXPECT_EQ(store_->GetArtifact(id_, "x.csv").status().code(), Status::Code::kNotFound);
  EXPECT_TRUE(store_->ListArtifacts(id_)->empty());
}

// A file that cannot be put in place leaves the record it would have replaced.
TEST_F(ArtifactTest, AFailingPlaceKeepsTheRecordItWouldReplace) {
  auto l = store_->LeaseNext("a", 0, 1000);
  ASSERT_TRUE(l.ok() && l->has_value());
  ASSERT_TRUE(Upload((*l)->lease_id, "x.csv", "first").ok());
  const ArtifactRecord before = *store_->GetArtifact(id_, "x.csv");
  const Status st = store_->PutArtifact(id_, (*l)->lease_id, {"x.csv", 6, "11"},
                                        [] { return Status::IoError("rename failed"); });
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  const ArtifactRecord after = *store_->GetArtifact(id_, "x.csv");
  EXPECT_EQ(after.size_bytes, before.size_bytes);
  EXPECT_EQ(after.sha256, before.sha256);
  Status dl;
  EXPECT_EQ(Download("x.csv", &dl), "first");
}

// Files in the case folder that no upload recorded (a failed upload's leftover, a planted
// symlink) are not served; nor is a recorded file whose size on disk is not the recorded one.
TEST_F(ArtifactTest, OnlyRecordedRegularFilesOfTheRecordedSizeAreServed) {
  auto l = store_->LeaseNext("a", 0, 1000);
  ASSERT_TRUE(l.ok() && l->has_value());
  ASSERT_TRUE(Upload((*l)->lease_id, "result.json", "{}").ok());
  ASSERT_TRUE(Upload((*l)->lease_id, "snap/a.vtu", "vtu").ok());
  std::ofstream(CaseFolder() / "result.json.part1-0") << "half";
  fs::create_symlink("/etc/passwd", CaseFolder() / "passwd");

  Status st;
  EXPECT_EQ(Download("result.json", &st), "{}");
  EXPECT_EQ(Download("snap/a.vtu", &st), "vtu");
  Download("result.json.part1-0", &st);
  EXPECT_EQ(st.code(), Status::Code::kNotFound);
  Download("passwd", &st);
  EXPECT_EQ(st.code(), Status::Code::kNotFound);

  // A recorded name whose file was replaced by a symlink, or whose folder was.
  fs::remove(CaseFolder() / "result.json");
  fs::create_symlink("/etc/hostname", CaseFolder() / "result.json");
  Download("result.json", &st);
  EXPECT_EQ(st.code(), Status::Code::kNotFound) << st.message();
  fs::rename(CaseFolder() / "snap", CaseFolder() / "snap-real");
  fs::create_symlink(CaseFolder() / "snap-real", CaseFolder() / "snap");
  Download("snap/a.vtu", &st);
  EXPECT_EQ(st.code(), Status::Code::kNotFound) << st.message();

  // Another size than recorded (the file was changed under demd).
  ASSERT_TRUE(Upload((*l)->lease_id, "series.csv", "t,m\n").ok());
  std::ofstream(CaseFolder() / "series.csv", std::ios::app) << "0,1\n";
  Download("series.csv", &st);
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  EXPECT_NE(st.message().find("recorded as 4"), std::string::npos) << st.message();
}

// Issue 18.4: a reason cut at 2,000 bytes inside a character made GetCase and every listing
// holding the case fail to serialize.
TEST(Utf8CleanTest, CutsAtACharacterAndReplacesBadBytes) {
  const std::string two = "\xC3\xA9";  // é
  std::string reason(1999, 'x');
  reason += two + two;
  const std::string cut = Utf8Clean(reason, 2000);
  EXPECT_EQ(cut.size(), 1999u);
  EXPECT_EQ(Utf8Clean(reason, 2001), std::string(1999, 'x') + two);
  EXPECT_EQ(Utf8Clean("a\xC3"), "a\xEF\xBF\xBD");                  // cut character
  EXPECT_EQ(Utf8Clean("\xC0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD");     // overlong NUL
  EXPECT_EQ(Utf8Clean("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_EQ(Utf8Clean("\xF0\x9F\x98\x80 ok"), "\xF0\x9F\x98\x80 ok");  // 4 bytes, valid
  // A record of an older demd holding the cut character still converts and serializes.
  CaseRecord c;
  c.id = 1;
  c.error = reason.substr(0, 2000);
  std::string bytes;
  EXPECT_TRUE(ToProto(c).SerializeToString(&bytes));
}

}  // namespace
}  // namespace dem::server
