// One spelling per state, phase and reason, read back by its parser; the queue's policy
// (model/queue_policy.h) without a store or a server.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "model/queue_policy.h"
#include "model/states.h"

namespace dem {
namespace {

template <typename E, typename Parse>
void RoundTrips(std::initializer_list<E> all, Parse parse) {
  std::set<std::string> names;
  for (E e : all) {
    E back{};
    ASSERT_TRUE(parse(Name(e), &back)) << Name(e);
    EXPECT_EQ(back, e) << Name(e);
    names.insert(Name(e));
  }
  EXPECT_EQ(names.size(), all.size()) << "two values share a spelling";
  E x{};
  EXPECT_FALSE(parse("cancelled-ish", &x));
}

TEST(StatesTest, EveryValueHasOneSpellingThatReadsBack) {
  RoundTrips({CaseState::kQueued, CaseState::kRunning, CaseState::kSucceeded, CaseState::kFailed,
              CaseState::kCancelled},
             ParseCaseState);
  RoundTrips({Phase::kStarting, Phase::kSettling, Phase::kRunning, Phase::kUploading}, ParsePhase);
  RoundTrips({StopReason::kAtRest, StopReason::kMaxTime, StopReason::kEndTime,
              StopReason::kInterrupted},
             ParseStopReason);
  RoundTrips({SettleReason::kNone, SettleReason::kSettled, SettleReason::kMaxTime,
              SettleReason::kInterrupted},
             ParseSettleReason);
  // The spellings files and the API have always used.
  EXPECT_STREQ(Name(StopReason::kAtRest), "at_rest");
  EXPECT_STREQ(Name(SettleReason::kSettled), "settled");
  EXPECT_STREQ(Name(Phase::kSettling), "settling");
  EXPECT_STREQ(Name(CaseState::kSucceeded), "succeeded");
  // The store's column and the API's JobState hold these numbers.
  EXPECT_EQ(static_cast<int>(CaseState::kQueued), 1);
  EXPECT_EQ(static_cast<int>(CaseState::kCancelled), 5);
  EXPECT_FALSE(IsFinal(CaseState::kQueued));
  EXPECT_FALSE(IsFinal(CaseState::kRunning));
  EXPECT_TRUE(IsFinal(CaseState::kSucceeded));
  EXPECT_TRUE(IsFinal(CaseState::kFailed));
  EXPECT_TRUE(IsFinal(CaseState::kCancelled));
}

constexpr int kMax = 3;

TEST(QueuePolicyTest, AFailureIsRetriedUntilTheAttemptsAreUsedUp) {
  AttemptOutcome o = EndAttempt({1, 0, false}, AttemptEnd::kFailed, "disk full", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kQueued);
  EXPECT_EQ(o.error, "disk full");
  EXPECT_FALSE(o.free_handback);
  o = EndAttempt({3, 0, false}, AttemptEnd::kFailed, "disk full", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kFailed);
  EXPECT_EQ(o.error, "disk full (attempt 3 of 3, no retry left)");
}

TEST(QueuePolicyTest, AnExpiredLeaseIsRetriedAndNamesItsWorker) {
  AttemptOutcome o = EndAttempt({2, 0, false}, AttemptEnd::kExpired, "", "w7", kMax);
  EXPECT_EQ(o.next, CaseState::kQueued);
  EXPECT_EQ(o.error, "lease of worker w7 expired (attempt 2 of 3)");
  o = EndAttempt({3, 5, false}, AttemptEnd::kExpired, "", "w7", kMax);
  EXPECT_EQ(o.next, CaseState::kFailed);
  EXPECT_EQ(o.error, "lease of worker w7 expired (attempt 3 of 3); no retry left");
}

TEST(QueuePolicyTest, ABadCaseFailsAtOnce) {
  const AttemptOutcome o =
      EndAttempt({1, 0, false}, AttemptEnd::kPermanent, "slope_deg = 95 ...", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kFailed);
  EXPECT_EQ(o.error, "slope_deg = 95 ...");
}

TEST(QueuePolicyTest, HandBacksAreFreeUpToTheirLimitThenCountAsAttempts) {
  // On its last attempt, a hand-back is free: the case is queued and the attempt given back.
  AttemptOutcome o = EndAttempt({3, kFreeHandbacks - 1, false}, AttemptEnd::kHandedBack,
                                "worker w1 stopped; handed back", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kQueued);
  EXPECT_TRUE(o.free_handback);
  // Past the free ones it is an attempt like any other.
  o = EndAttempt({2, kFreeHandbacks, false}, AttemptEnd::kHandedBack, "handed back", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kQueued);
  EXPECT_FALSE(o.free_handback);
  o = EndAttempt({3, kFreeHandbacks, false}, AttemptEnd::kHandedBack, "handed back", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kFailed);
  EXPECT_FALSE(o.free_handback);
}

TEST(QueuePolicyTest, AHandBackAfterProgressIsFreeAndStartsTheCountAgain) {
  AttemptOutcome o = EndAttempt({3, kFreeHandbacks + 4, false, /*progressed=*/true},
                                AttemptEnd::kHandedBack, "handed back", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kQueued);
  EXPECT_TRUE(o.free_handback);
  EXPECT_TRUE(o.restart_count);
  o = EndAttempt({1, 2, false, /*progressed=*/false}, AttemptEnd::kHandedBack, "handed back",
                 "w1", kMax);
  EXPECT_TRUE(o.free_handback);
  EXPECT_FALSE(o.restart_count);
  // Progress does not make a failure free.
  o = EndAttempt({3, 0, false, true}, AttemptEnd::kFailed, "disk full", "w1", kMax);
  EXPECT_EQ(o.next, CaseState::kFailed);
  EXPECT_FALSE(o.free_handback);
}

TEST(QueuePolicyTest, ACancelAskedForEndsCancelledWhateverEndedTheAttempt) {
  for (AttemptEnd how : {AttemptEnd::kFailed, AttemptEnd::kPermanent, AttemptEnd::kHandedBack,
                         AttemptEnd::kExpired}) {
    const AttemptOutcome o = EndAttempt({1, 0, true}, how, "x", "w1", kMax);
    EXPECT_EQ(o.next, CaseState::kCancelled);
    EXPECT_EQ(o.error, "cancelled");
    EXPECT_FALSE(o.free_handback);
  }
}

}  // namespace
}  // namespace dem
