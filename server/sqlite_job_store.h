// SqliteJobStore: the JobStore on one SQLite database file (or ":memory:" for tests).
//
// WAL journal, synchronous=FULL (a commit is on disk when it returns, so a submission survives
// a crash of demd or of the machine), writes in BEGIN IMMEDIATE transactions, foreign keys on.
// One connection serialised by a mutex: demd's writes are small and few per second, and a
// single writer is what SQLite does best. The schema is created and migrated on Open
// (PRAGMA user_version counts the migrations applied).
#ifndef DEMSVC_SERVER_SQLITE_JOB_STORE_H_
#define DEMSVC_SERVER_SQLITE_JOB_STORE_H_

#include <memory>
#include <mutex>
#include <string>

#include "server/file_env.h"
#include "server/job_store.h"

struct sqlite3;

namespace dem::server {

class SqliteJobStore final : public JobStore {
 public:
  // Opens (creating) the database at `path` through env's SQLite VFS.
  static Result<std::unique_ptr<SqliteJobStore>> Open(const std::string& path,
                                                      Env* env = Env::Default());
  ~SqliteJobStore() override;

  // The schema version this build writes (the number of migrations).
  static int SchemaVersion();

  Result<SubmitOutcome> AddCase(const NewCase& c, const std::string& key, int64_t now) override;
  Result<SubmitOutcome> AddSweep(const std::string& spec, const std::vector<NewCase>& cases,
                                 const std::string& key, int64_t now) override;
  Result<CaseRecord> GetCase(int64_t id) override;
  Result<SweepRecord> GetSweep(int64_t id) override;
  Result<std::vector<CaseRecord>> ListCases(const CaseFilter& f, int64_t after_id,
                                            int limit) override;
  Result<std::vector<SweepRecord>> ListSweeps(int64_t after_id, int limit) override;
  Result<std::optional<CaseRecord>> LeaseNext(const std::string& worker_id, int64_t now,
                                              int64_t duration_ms,
                                              const std::vector<int64_t>& preferred = {}) override;
  Result<RenewOutcome> Renew(int64_t case_id, const std::string& lease_id,
                             const std::string& progress, bool keep_in_history, int64_t now,
                             int64_t duration_ms) override;
  Status CheckLease(int64_t case_id, const std::string& lease_id) override;
  Status PutArtifact(int64_t case_id, const std::string& lease_id, const ArtifactRecord& a,
                     const std::function<Status()>& place) override;
  Result<std::vector<ArtifactRecord>> ListArtifacts(int64_t case_id) override;
  Result<ArtifactRecord> GetArtifact(int64_t case_id, const std::string& name) override;
  Status Complete(int64_t case_id, const std::string& lease_id, const std::string& result,
                  int64_t now) override;
  Result<std::string> GetResult(int64_t case_id) override;
  Result<CaseRecord> Fail(int64_t case_id, const std::string& lease_id, const std::string& reason,
                          FailKind kind, int max_attempts, int64_t now, int64_t step) override;
  Result<std::vector<CaseRecord>> ExpireLeases(int64_t now, int max_attempts) override;
  Result<std::vector<CaseRecord>> CancelCase(int64_t case_id, int64_t now) override;
  Result<std::vector<CaseRecord>> CancelSweep(int64_t sweep_id, int64_t now) override;
  Result<std::vector<ProgressPoint>> ProgressHistory(int64_t case_id) override;

 private:
  explicit SqliteJobStore(sqlite3* db) : db_(db) {}
  class Txn;
  Status Exec(const char* sql);
  Status Migrate();
  Result<CaseRecord> GetCaseLocked(int64_t id);
  // The case's free hand-backs since it last got further, and the step of the last hand-back
  // (-1: none).
  struct Handbacks {
    int count = 0;
    int64_t step = -1;
  };
  Result<Handbacks> HandbacksOf(int64_t case_id);
  // Sets a leased case's next state and error, clears the lease; returns the case as it is.
  Result<CaseRecord> EndLease(int64_t id, CaseState next, const std::string& error, int64_t now);
  Result<std::vector<CaseRecord>> CasesWhere(const std::string& where, int64_t a, int64_t b,
                                             int limit);
  Result<std::vector<CaseRecord>> CancelWhere(const char* where, int64_t id, int64_t now);
  Result<SweepRecord> SweepCounts(SweepRecord s);

  std::mutex mu_;
  sqlite3* db_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_SQLITE_JOB_STORE_H_
