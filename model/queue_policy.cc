#include "model/queue_policy.h"

namespace dem {

AttemptOutcome EndAttempt(const AttemptCounters& c, AttemptEnd how, const std::string& reason,
                          const std::string& worker_id, int max_attempts) {
  AttemptOutcome o;
  const std::string of = std::to_string(c.attempts) + " of " + std::to_string(max_attempts);
  o.error = how == AttemptEnd::kExpired
                ? "lease of worker " + worker_id + " expired (attempt " + of + ")"
                : reason;
  if (c.cancel_requested) {
    o.next = CaseState::kCancelled;
    o.error = "cancelled";
  } else if (how == AttemptEnd::kPermanent) {
    o.next = CaseState::kFailed;
  } else if (how == AttemptEnd::kHandedBack && (c.progressed || c.handbacks < kFreeHandbacks)) {
    o.free_handback = true;
    o.restart_count = c.progressed;
  } else if (c.attempts >= max_attempts) {
    o.next = CaseState::kFailed;
    o.error = how == AttemptEnd::kExpired ? o.error + "; no retry left"
                                          : reason + " (attempt " + of + ", no retry left)";
  }
  return o;
}

}  // namespace dem
