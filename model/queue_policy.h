// The queue's policy: what becomes of a case when its attempt ends without a result (the
// worker failed it, handed it back, or its lease expired), in one place above the store's SQL
// (issue 19: the retry rule was written twice inside the SQLite class). The store reads the
// case's counters, asks EndAttempt and writes what it says, in one transaction.
#ifndef DEMSVC_MODEL_QUEUE_POLICY_H_
#define DEMSVC_MODEL_QUEUE_POLICY_H_

#include <string>

#include "model/states.h"

namespace dem {

// How an attempt ended.
enum class AttemptEnd {
  kFailed,     // the worker's trouble (a crash it caught, an I/O error): retried if attempts remain
  kPermanent,  // the case itself is bad (a worker found it invalid): it fails
  kHandedBack, // the worker stopped on purpose (SIGTERM): queued again, the attempt not counted
  kExpired,    // no heartbeat before the lease's deadline: retried if attempts remain
};

// A worker that stops on purpose does not use up an attempt the first kFreeHandbacks times;
// later hand-backs count as attempts, so that a case handed back over and over by a faulty or
// hostile worker ends instead of circling for ever.
inline constexpr int kFreeHandbacks = 10;

struct AttemptCounters {
  int attempts = 0;   // leases so far, this one included
  int handbacks = 0;  // free hand-backs so far
  bool cancel_requested = false;
};

struct AttemptOutcome {
  CaseState next = CaseState::kQueued;  // queued (retry), failed or cancelled
  std::string error;                    // the case's error text from now on
  bool free_handback = false;  // give the attempt back (attempts - 1) and count a hand-back
};

// `reason`: the worker's words (kFailed, kPermanent, kHandedBack); `worker_id` names the worker
// whose lease expired (kExpired). A case whose cancel was asked for ends cancelled, whatever
// ended the attempt.
AttemptOutcome EndAttempt(const AttemptCounters& c, AttemptEnd how, const std::string& reason,
                          const std::string& worker_id, int max_attempts);

}  // namespace dem

#endif  // DEMSVC_MODEL_QUEUE_POLICY_H_
