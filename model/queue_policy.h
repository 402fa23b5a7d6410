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

// A worker that stops on purpose does not use up an attempt. A hand-back after which the case
// had got further than at the one before (its reported step passed that hand-back's) is
// always free, and starts the count again: a long case stopped every night is not circling
// (a standard grid case handed back at every session's end had used 7 of 10 in two days).
// Hand-backs in a row that got no further are free the first kFreeHandbacks times, then
// count as attempts, so that a case handed back over and over by a faulty worker ends
// instead of circling for ever. (The step is the worker's word, as its results are: a worker
// token is trusted with both.)
inline constexpr int kFreeHandbacks = 10;

struct AttemptCounters {
  int attempts = 0;   // leases so far, this one included
  int handbacks = 0;  // free hand-backs since the case last got further
  bool cancel_requested = false;
  bool progressed = false;  // (a hand-back) the case got further than at the last hand-back
};

struct AttemptOutcome {
  CaseState next = CaseState::kQueued;  // queued (retry), failed or cancelled
  std::string error;                    // the case's error text from now on
  bool free_handback = false;  // give the attempt back (attempts - 1) and count a hand-back
  bool restart_count = false;  // (with free_handback) the count starts again at this one
};

// `reason`: the worker's words (kFailed, kPermanent, kHandedBack); `worker_id` names the worker
// whose lease expired (kExpired). A case whose cancel was asked for ends cancelled, whatever
// ended the attempt.
AttemptOutcome EndAttempt(const AttemptCounters& c, AttemptEnd how, const std::string& reason,
                          const std::string& worker_id, int max_attempts);

}  // namespace dem

#endif  // DEMSVC_MODEL_QUEUE_POLICY_H_
