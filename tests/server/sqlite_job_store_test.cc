#include "server/sqlite_job_store.h"
#include "model/queue_policy.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

namespace dem::server {
namespace {

NewCase Case(double slope, double stone, int replicate = 0) {
  std::string spec = "spec-";
  spec += std::to_string(slope);  // (not "spec-" + ...: GCC 12 -O3 warns falsely, -Wrestrict)
  return {spec, slope, stone, replicate};
}

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("dem-store-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "demd.sqlite").string();
    Reopen();
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  void Reopen() {
    store_.reset();
    auto s = SqliteJobStore::Open(path_);
    ASSERT_TRUE(s.ok()) << s.status().message();
    store_ = std::move(*s);
  }

  std::filesystem::path dir_;
  std::string path_;
  std::unique_ptr<SqliteJobStore> store_;
};

TEST_F(StoreTest, SubmissionsSurviveReopeningAndKeysAreIdempotent) {
  auto a = store_->AddCase(Case(45, 30), "key-1", 1000);
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE(a->existed);
  auto again = store_->AddCase(Case(60, 0), "key-1", 2000);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->existed);
  EXPECT_EQ(again->id, a->id);
  EXPECT_EQ(again->spec, "spec-45.000000");  // the first submission's, for the caller to compare
  auto sweep = store_->AddSweep("sweep-spec", {Case(30, 0), Case(30, 50), Case(65, 0)}, "", 3000);
  ASSERT_TRUE(sweep.ok());
  EXPECT_EQ(sweep->case_ids.size(), 3u);

  Reopen();
  auto c = store_->GetCase(a->id);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->spec, "spec-45.000000");
  EXPECT_EQ(c->state, CaseState::kQueued);
  EXPECT_EQ(c->created_ms, 1000);
  auto s = store_->GetSweep(sweep->id);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->counts[0], 3);
  EXPECT_EQ(s->counts[static_cast<int>(CaseState::kQueued)], 3);
  CaseFilter of_sweep;
  of_sweep.sweep_id = sweep->id;
  auto listed = store_->ListCases(of_sweep, 0, 100);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 3u);
  EXPECT_DOUBLE_EQ((*listed)[1].stone_pct, 50);
  EXPECT_EQ(store_->GetCase(999).status().code(), Status::Code::kNotFound);
}

TEST_F(StoreTest, EachCaseIsLeasedToOneWorkerAtATime) {
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(store_->AddCase(Case(10 + i % 70, 0, i), "", 1).ok());
  std::atomic<int> leased{0};
  std::vector<std::set<int64_t>> got(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      while (true) {
        auto l = store_->LeaseNext("w" + std::to_string(t), 10, 30000);
        ASSERT_TRUE(l.ok());
        if (!l->has_value()) return;
        got[t].insert((*l)->id);
        ++leased;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(leased.load(), 200);
  std::set<int64_t> all;
  for (const auto& g : got) all.insert(g.begin(), g.end());
  EXPECT_EQ(all.size(), 200u);  // no case went to two workers
}

TEST_F(StoreTest, LeaseGivesAWorkerTheCaseItCanResumeFirst) {
  auto a = store_->AddCase(Case(30, 0), "", 0);
  auto b = store_->AddCase(Case(45, 30), "", 0);
  auto c = store_->AddCase(Case(65, 50), "", 0);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  // Ids that are not queued (unknown, or leased already) are passed over.
  auto l = store_->LeaseNext("w1", 10, 1000, {999, c->id, b->id});
  ASSERT_TRUE(l.ok() && l->has_value());
  EXPECT_EQ((*l)->id, b->id);  // the oldest of the preferred
  l = store_->LeaseNext("w2", 10, 1000, {b->id});
  ASSERT_TRUE(l.ok() && l->has_value());
  EXPECT_EQ((*l)->id, a->id);  // b is leased: the oldest queued
  l = store_->LeaseNext("w3", 10, 1000);
  ASSERT_TRUE(l.ok() && l->has_value());
  EXPECT_EQ((*l)->id, c->id);
}

TEST_F(StoreTest, ExpiredLeaseRequeuesThenFailsAfterTheLimit) {
  auto a = store_->AddCase(Case(45, 30), "", 0);
  ASSERT_TRUE(a.ok());
  auto l1 = store_->LeaseNext("w1", 1000, 500);
  ASSERT_TRUE(l1.ok() && l1->has_value());
  EXPECT_EQ((*l1)->attempts, 1);
  // Renewed in time: still leased.
  auto r = store_->Renew(a->id, (*l1)->lease_id, "p1", true, 1400, 500);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->lost);
  EXPECT_EQ(r->deadline_ms, 1900);
  EXPECT_TRUE(store_->ExpireLeases(1800, 2)->empty());
  // Not renewed: back in the queue with its attempt counted.
  auto e = store_->ExpireLeases(1901, 2);
  ASSERT_TRUE(e.ok());
  ASSERT_EQ(e->size(), 1u);
  EXPECT_EQ((*e)[0].state, CaseState::kQueued);
  EXPECT_NE((*e)[0].error.find("w1"), std::string::npos);
  // The old lease is lost for every call.
  EXPECT_TRUE(store_->Renew(a->id, (*l1)->lease_id, "p", false, 1950, 500)->lost);
  EXPECT_EQ(store_->Complete(a->id, (*l1)->lease_id, "r", 1960).code(),
            Status::Code::kFailedPrecondition);
  auto l2 = store_->LeaseNext("w2", 2000, 500);
  ASSERT_TRUE(l2.ok() && l2->has_value());
  EXPECT_EQ((*l2)->attempts, 2);
  EXPECT_NE((*l2)->lease_id, (*l1)->lease_id);
  e = store_->ExpireLeases(3000, 2);
  ASSERT_EQ(e->size(), 1u);
  EXPECT_EQ((*e)[0].state, CaseState::kFailed);
  EXPECT_NE((*e)[0].error.find("no retry left"), std::string::npos);
  EXPECT_EQ(store_->ProgressHistory(a->id)->size(), 1u);
}

TEST_F(StoreTest, CompleteStoresTheResultOnceAndFailDecidesRetry) {
  auto a = store_->AddCase(Case(45, 30), "", 0);
  auto b = store_->AddCase(Case(65, 0), "", 0);
  auto la = store_->LeaseNext("w", 10, 1000);
  auto lb = store_->LeaseNext("w", 10, 1000);
  ASSERT_TRUE(la.ok() && la->has_value() && lb.ok() && lb->has_value());
  ASSERT_TRUE(store_->PutArtifact(a->id, (*la)->lease_id, {"result.json", 12, "ab"}, nullptr).ok());
  EXPECT_FALSE(store_->PutArtifact(a->id, "stale", {"x", 1, "cd"}, nullptr).ok());
  ASSERT_TRUE(store_->Complete(a->id, (*la)->lease_id, "result-bytes", 20).ok());
  EXPECT_FALSE(store_->Complete(a->id, (*la)->lease_id, "again", 30).ok());
  EXPECT_EQ(*store_->GetResult(a->id), "result-bytes");
  EXPECT_EQ(store_->ListArtifacts(a->id)->size(), 1u);
  EXPECT_EQ(store_->GetCase(a->id)->state, CaseState::kSucceeded);
  // A worker's own trouble requeues; a bad case fails for good.
  auto f = store_->Fail(b->id, (*lb)->lease_id, "out of memory", JobStore::FailKind::kRetry, 3, 40, -1);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->state, CaseState::kQueued);
  EXPECT_EQ(f->attempts, 1);
  // A worker that stops on purpose hands the case back without using up an attempt.
  auto lb2 = store_->LeaseNext("w", 45, 1000);
  EXPECT_EQ((*lb2)->attempts, 2);
  f = store_->Fail(b->id, (*lb2)->lease_id, "handed back", JobStore::FailKind::kHandback, 3, 46, -1);
  EXPECT_EQ(f->state, CaseState::kQueued);
  EXPECT_EQ(f->attempts, 1);
  lb2 = store_->LeaseNext("w", 50, 1000);
  f = store_->Fail(b->id, (*lb2)->lease_id, "bad parameters", JobStore::FailKind::kPermanent, 3,
                   60, -1);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->state, CaseState::kFailed);
  EXPECT_EQ(f->error, "bad parameters");
  EXPECT_EQ(store_->GetResult(b->id).status().code(), Status::Code::kNotFound);
}

// 18.10: a hand-back did not use up an attempt, so a worker handing a case back over and over
// kept it circling for ever. The first kFreeHandbacks are free; each later one is an attempt.
TEST_F(StoreTest, ACaseHandedBackOverAndOverUsesUpItsAttempts) {
  auto a = store_->AddCase(Case(45, 30), "", 0);
  int64_t now = 10;
  for (int i = 0; i < kFreeHandbacks; ++i) {
    auto l = store_->LeaseNext("w", now, 1000);
    ASSERT_TRUE(l.ok() && l->has_value());
    auto f = store_->Fail(a->id, (*l)->lease_id, "handed back", JobStore::FailKind::kHandback,
                          3, ++now, -1);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->state, CaseState::kQueued) << i;
    EXPECT_EQ(f->attempts, 0) << i;
  }
  for (int attempt = 1; attempt <= 3; ++attempt) {
    auto l = store_->LeaseNext("w", now, 1000);
    ASSERT_TRUE(l.ok() && l->has_value());
    EXPECT_EQ((*l)->attempts, attempt);
    auto f = store_->Fail(a->id, (*l)->lease_id, "handed back", JobStore::FailKind::kHandback,
                          3, ++now, -1);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->state, attempt < 3 ? CaseState::kQueued : CaseState::kFailed) << attempt;
  }
  EXPECT_NE(store_->GetCase(a->id)->error.find("no retry left"), std::string::npos)
      << store_->GetCase(a->id)->error;
}

// A long case stopped again and again (a standard grid case handed back at the end of every
// session) is not circling: each hand-back after the case got further is free and starts the
// count again, however many there were; hand-backs that get no further still use it up.
TEST_F(StoreTest, HandBacksAfterProgressAreAlwaysFree) {
  auto a = store_->AddCase(Case(30, 0), "", 0);
  int64_t now = 10;
  auto hand_back = [&](int64_t step) {
    auto l = store_->LeaseNext("w", now, 1000);
    if (!l.ok() || !l->has_value()) {
      ADD_FAILURE() << "nothing to lease";
      return CaseRecord{};
    }
    auto f = store_->Fail(a->id, (*l)->lease_id, "handed back", JobStore::FailKind::kHandback,
                          3, ++now, step);
    if (!f.ok()) {
      ADD_FAILURE() << f.status().message();
      return CaseRecord{};
    }
    return *f;
  };
  for (int i = 0; i < 3 * kFreeHandbacks; ++i) {
    const CaseRecord f = hand_back(1000 * (i + 1));
    EXPECT_EQ(f.state, CaseState::kQueued) << i;
    EXPECT_EQ(f.attempts, 0) << i;
  }
  // Stuck at the last step (or below it): free kFreeHandbacks times, then attempts.
  for (int i = 0; i < kFreeHandbacks; ++i) {
    const CaseRecord f = hand_back(i % 2 == 0 ? 30000 : 29000);
    EXPECT_EQ(f.state, CaseState::kQueued) << i;
    EXPECT_EQ(f.attempts, 0) << i;
  }
  EXPECT_EQ(hand_back(30000).attempts, 1);
  EXPECT_EQ(hand_back(30000).attempts, 2);
  EXPECT_EQ(hand_back(30000).state, CaseState::kFailed);
}

TEST_F(StoreTest, CancelEndsQueuedCasesAndFlagsRunningOnes) {
  auto sweep = store_->AddSweep("s", {Case(30, 0), Case(45, 0), Case(65, 0)}, "", 0);
  auto running = store_->LeaseNext("w", 10, 1000);
  ASSERT_TRUE(running.ok() && running->has_value());
  auto touched = store_->CancelSweep(sweep->id, 20);
  ASSERT_TRUE(touched.ok());
  EXPECT_EQ(touched->size(), 3u);
  auto s = store_->GetSweep(sweep->id);
  EXPECT_EQ(s->counts[static_cast<int>(CaseState::kCancelled)], 2);
  EXPECT_EQ(s->counts[static_cast<int>(CaseState::kRunning)], 1);
  auto r = store_->Renew((*running)->id, (*running)->lease_id, "", false, 30, 1000);
  EXPECT_TRUE(r->cancel_requested);
  EXPECT_EQ(r->sweep_id, sweep->id);
  auto f = store_->Fail((*running)->id, (*running)->lease_id, "stopped",
                        JobStore::FailKind::kRetry, 3, 40, -1);
  EXPECT_EQ(f->state, CaseState::kCancelled);
  EXPECT_FALSE(store_->LeaseNext("w", 50, 1000)->has_value());
}

TEST_F(StoreTest, RefusesADatabaseFromANewerDemd) {
  store_.reset();
  {
    auto s = SqliteJobStore::Open(path_);
    ASSERT_TRUE(s.ok());
  }
  // Pretend a later version migrated the file.
  ASSERT_EQ(std::system(("sqlite3 " + path_ + " 'PRAGMA user_version=99'").c_str()), 0);
  auto s = SqliteJobStore::Open(path_);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("newer"), std::string::npos) << s.status().message();
  ASSERT_EQ(std::system(("sqlite3 " + path_ + " 'PRAGMA user_version=" +
                          std::to_string(SqliteJobStore::SchemaVersion()) + "'")
                             .c_str()),
            0);
  Reopen();
}

// A database of schema 1 (before hand-backs were counted) gains the column, its cases kept.
TEST_F(StoreTest, ASchemaOneDatabaseIsMigrated) {
  auto a = store_->AddCase(Case(45, 30), "", 0);
  store_.reset();
  ASSERT_EQ(std::system(("sqlite3 " + path_ +
                         " 'ALTER TABLE cases DROP COLUMN handbacks;"
                         " ALTER TABLE cases DROP COLUMN handback_step; PRAGMA user_version=1'")
                            .c_str()),
            0);
  Reopen();
  EXPECT_EQ(store_->GetCase(a->id)->slope_deg, 45);
  auto l = store_->LeaseNext("w", 10, 1000);
  ASSERT_TRUE(l.ok() && l->has_value());
  EXPECT_TRUE(store_->Fail(a->id, (*l)->lease_id, "handed back", JobStore::FailKind::kHandback, 3,
                           20, -1)
                  .ok());
}

// A database of schema 2 (before the hand-back step) gains the column: its first hand-back
// after progress is free whatever its count.
TEST_F(StoreTest, ASchemaTwoDatabaseIsMigrated) {
  auto a = store_->AddCase(Case(45, 30), "", 0);
  store_.reset();
  ASSERT_EQ(std::system(("sqlite3 " + path_ +
                         " 'ALTER TABLE cases DROP COLUMN handback_step; UPDATE cases SET"
                         " handbacks = " + std::to_string(kFreeHandbacks + 3) +
                         "; PRAGMA user_version=2'")
                            .c_str()),
            0);
  Reopen();
  auto l = store_->LeaseNext("w", 10, 1000);
  ASSERT_TRUE(l.ok() && l->has_value());
  auto f = store_->Fail(a->id, (*l)->lease_id, "handed back", JobStore::FailKind::kHandback, 3,
                        20, 5000);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->state, CaseState::kQueued);
  EXPECT_EQ(f->attempts, 0);
}

// 18.10: a database that fails SQLite's integrity check was served without a word.
TEST_F(StoreTest, ADamagedDatabaseIsRefusedWithWhatToDo) {
  for (int i = 0; i < 400; ++i) ASSERT_TRUE(store_->AddCase(Case(45, i % 100), "", i).ok());
  store_.reset();
  ASSERT_EQ(std::system(("sqlite3 " + path_ + " 'PRAGMA wal_checkpoint(TRUNCATE)'").c_str()), 0);
  const auto size = std::filesystem::file_size(path_);
  ASSERT_GT(size, 16 * 4096u);
  {
    // Garbage over the cell pointers of every page after the schema's: the b-trees of the
    // cases table and its indexes.
    std::fstream f(path_, std::ios::in | std::ios::out | std::ios::binary);
    const std::string junk(1000, '\xA5');
    for (size_t page = 2; page < size / 4096; ++page) {
      f.seekp(static_cast<std::streamoff>(page * 4096 + 8));
      f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
    }
  }
  auto s = SqliteJobStore::Open(path_);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("fails SQLite's integrity check"), std::string::npos)
      << s.status().message();
  EXPECT_NE(s.status().message().find(".recover"), std::string::npos) << s.status().message();
}

}  // namespace
}  // namespace dem::server
