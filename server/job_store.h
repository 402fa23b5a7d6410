// JobStore: demd's durable state (sweeps, cases, leases, progress history, results, artifact
// records) behind one interface, so the RPC layer never sees SQL.
//
// Specs, progress and results are kept as opaque serialized messages (the proto's bytes): the
// store indexes the few fields it needs (state, sweep, coordinates) and never parses the rest.
// Times are Unix milliseconds, passed in by the caller (an injected clock). Every method is
// thread-safe; every write is one transaction, durable when the method returns.
#ifndef DEMSVC_SERVER_JOB_STORE_H_
#define DEMSVC_SERVER_JOB_STORE_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "model/states.h"
#include "model/status.h"

namespace dem::server {

// Numbering matches dem.v1.JobState.

struct NewCase {
  std::string spec;  // serialized dem.v1.CaseSpec
  double slope_deg = 0, stone_pct = 0;
  int replicate = 0;
};

struct CaseRecord {
  int64_t id = 0;
  int64_t sweep_id = 0;  // 0: submitted alone
  std::string spec;
  double slope_deg = 0, stone_pct = 0;
  int replicate = 0;
  CaseState state = CaseState::kQueued;
  int attempts = 0;
  std::string worker_id, lease_id, error;
  bool cancel_requested = false;
  int64_t created_ms = 0, started_ms = 0, finished_ms = 0, deadline_ms = 0;
  std::string progress;  // serialized dem.v1.Progress, the latest ("" before the first)
};

struct SweepRecord {
  int64_t id = 0;
  std::string spec;  // serialized dem.v1.SweepSpec
  int64_t created_ms = 0;
  int counts[6] = {0, 0, 0, 0, 0, 0};  // by CaseState value; [0] = total
};

struct SubmitOutcome {
  int64_t id = 0;
  bool existed = false;  // the idempotency key was used before: nothing was added
  std::vector<int64_t> case_ids;
  std::string spec;      // when existed: the spec submitted with the key then (serialized)
};

struct CaseFilter {
  int64_t sweep_id = 0;                 // 0: any
  std::optional<CaseState> state;       // unset: any
};

struct ArtifactRecord {
  std::string name;
  int64_t size_bytes = 0;
  std::string sha256;
};

struct ProgressPoint {
  int64_t at_ms = 0;
  std::string progress;  // serialized dem.v1.Progress
};

// What a renewal found.
struct RenewOutcome {
  bool lost = false;             // the lease is not (or no longer) this one
  bool cancel_requested = false;
  int64_t deadline_ms = 0;
  int64_t sweep_id = 0;          // the case's sweep (0: none), for notifying watchers
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Adds a case (or a sweep with its cases) in one transaction. A non-empty idempotency key
  // that was seen before returns the earlier submission with existed = true and its spec (the
  // caller refuses a key reused for another spec).
  virtual Result<SubmitOutcome> AddCase(const NewCase& c, const std::string& key, int64_t now) = 0;
  virtual Result<SubmitOutcome> AddSweep(const std::string& spec, const std::vector<NewCase>& cases,
                                         const std::string& key, int64_t now) = 0;

  virtual Result<CaseRecord> GetCase(int64_t id) = 0;      // NotFound naming the id
  virtual Result<SweepRecord> GetSweep(int64_t id) = 0;
  // Cases with id > after_id in id order, at most `limit`.
  virtual Result<std::vector<CaseRecord>> ListCases(const CaseFilter& f, int64_t after_id,
                                                    int limit) = 0;
  virtual Result<std::vector<SweepRecord>> ListSweeps(int64_t after_id, int limit) = 0;

  // Leases to `worker_id` until now + duration (attempts + 1) the oldest queued case among
  // `preferred` (cases whose resume point that worker holds), else the oldest queued case;
  // nullopt when the queue is empty.
  virtual Result<std::optional<CaseRecord>> LeaseNext(
      const std::string& worker_id, int64_t now, int64_t duration_ms,
      const std::vector<int64_t>& preferred = {}) = 0;
  // Stores the latest progress and extends the lease; appends to the history when
  // `keep_in_history`.
  virtual Result<RenewOutcome> Renew(int64_t case_id, const std::string& lease_id,
                                     const std::string& progress, bool keep_in_history,
                                     int64_t now, int64_t duration_ms) = 0;
  // FailedPrecondition "lease lost" unless `lease_id` holds the case.
  virtual Status CheckLease(int64_t case_id, const std::string& lease_id) = 0;
  // Records an artifact if `lease_id` still holds the case, then runs `place` (which puts the
  // file under its name) under the same lock, once the record is committed: no lease can
  // change between the check and the file's arrival, so a stale uploader never replaces the
  // holder's file. A failing `place` puts the previous record back (or none).
  virtual Status PutArtifact(int64_t case_id, const std::string& lease_id,
                             const ArtifactRecord& a,
                             const std::function<Status()>& place) = 0;
  virtual Result<std::vector<ArtifactRecord>> ListArtifacts(int64_t case_id) = 0;
  // The record of one artifact; NotFound naming it when none was recorded.
  virtual Result<ArtifactRecord> GetArtifact(int64_t case_id, const std::string& name) = 0;
  // Stores the result and marks the case succeeded, if the lease still holds it.
  virtual Status Complete(int64_t case_id, const std::string& lease_id, const std::string& result,
                          int64_t now) = 0;
  virtual Result<std::string> GetResult(int64_t case_id) = 0;  // NotFound before success
  // How a lease ends when its case did not succeed.
  enum class FailKind {
    kRetry,      // the worker's trouble: queued again unless attempts >= max_attempts
    kPermanent,  // the case itself is bad: it fails
    kHandback,   // the worker stopped on purpose: queued again, the attempt not counted
  };
  // Ends a lease without a result; a case whose cancel was requested ends cancelled. `step`:
  // the case's latest reported step (dem.v1.Progress.step; -1 when none), which tells a
  // hand-back after progress from one that got no further (queue_policy.h).
  virtual Result<CaseRecord> Fail(int64_t case_id, const std::string& lease_id,
                                  const std::string& reason, FailKind kind, int max_attempts,
                                  int64_t now, int64_t step) = 0;
  // Returns every running case whose deadline has passed to the queue (or fails it after
  // max_attempts); returns the cases it changed, as they are now.
  virtual Result<std::vector<CaseRecord>> ExpireLeases(int64_t now, int max_attempts) = 0;
  // Cancels a case or each unfinished case of a sweep: queued ones at once, running ones by
  // setting cancel_requested. Returns the cases it touched.
  virtual Result<std::vector<CaseRecord>> CancelCase(int64_t case_id, int64_t now) = 0;
  virtual Result<std::vector<CaseRecord>> CancelSweep(int64_t sweep_id, int64_t now) = 0;
  virtual Result<std::vector<ProgressPoint>> ProgressHistory(int64_t case_id) = 0;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_JOB_STORE_H_
