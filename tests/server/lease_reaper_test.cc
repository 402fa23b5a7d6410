// The lease reaper on a real store and a test clock: an expired lease is requeued (then failed
// at the attempt limit), its watchers and the waiting workers are woken, and the reaper's own
// thread does it without being asked.
#include "server/lease_reaper.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>

#include "server/sqlite_job_store.h"

namespace dem::server {
namespace {

class ReaperTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("dem-reaper-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    auto s = SqliteJobStore::Open((dir_ / "demd.sqlite").string());
    ASSERT_TRUE(s.ok()) << s.status().message();
    store_ = std::move(*s);
    b_.store = store_.get();
    b_.hub = &hub_;
    b_.now_ms = [this] { return now_.load(); };
    b_.options.max_attempts = 2;
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }

  std::filesystem::path dir_;
  std::unique_ptr<SqliteJobStore> store_;
  ProgressHub hub_;
  Backend b_;
  std::atomic<int64_t> now_{1000};
};

TEST_F(ReaperTest, AnExpiredLeaseIsRequeuedAndItsWatchersAndWorkersWoken) {
  auto a = store_->AddCase({"spec", 45, 30, 0}, "", 0);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(store_->LeaseNext("w1", 1000, 500)->has_value());
  const uint64_t hub_before = hub_.version(), work_before = b_.work.generation();
  now_ = 1400;  // within the lease
  Result<std::vector<CaseRecord>> r = LeaseReaper::ReapOnce(b_);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->empty());
  EXPECT_EQ(b_.work.generation(), work_before);
  now_ = 1501;
  r = LeaseReaper::ReapOnce(b_);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ((*r)[0].state, CaseState::kQueued);
  EXPECT_EQ((*r)[0].error, "lease of worker w1 expired (attempt 1 of 2)");
  EXPECT_GT(hub_.version(), hub_before);
  EXPECT_GT(b_.work.generation(), work_before);
  // The second attempt's lease expires too: no retry left.
  ASSERT_TRUE(store_->LeaseNext("w2", 2000, 500)->has_value());
  now_ = 2600;
  r = LeaseReaper::ReapOnce(b_);
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ((*r)[0].state, CaseState::kFailed);
  EXPECT_EQ((*r)[0].error, "lease of worker w2 expired (attempt 2 of 2); no retry left");
}

TEST_F(ReaperTest, ItsThreadReapsWithoutBeingAskedAndStopsWhenDestroyed) {
  auto a = store_->AddCase({"spec", 45, 30, 0}, "", 0);
  ASSERT_TRUE(store_->LeaseNext("w1", 1000, 500)->has_value());
  now_ = 5000;
  {
    LeaseReaper reaper(&b_, std::chrono::milliseconds(10));
    uint64_t seen = 0;
    for (int i = 0; i < 200 && store_->GetCase(a->id)->state != CaseState::kQueued; ++i)
      b_.work.Wait(&seen, std::chrono::milliseconds(10));
  }
  EXPECT_EQ(store_->GetCase(a->id)->state, CaseState::kQueued);
}

}  // namespace
}  // namespace dem::server
