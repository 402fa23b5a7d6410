#include "server/sqlite_job_store.h"

#include <sqlite3.h>

#include <optional>
#include <random>

#include "model/queue_policy.h"

namespace dem::server {
namespace {

// The state column's numbers in SQL text: CaseState's values (model/states.h), which never
// change (the API's JobState has the same).
#define kSqlQueued "1"
#define kSqlRunning "2"
#define kSqlSucceeded "3"
#define kSqlCancelled "5"
static_assert(static_cast<int>(CaseState::kQueued) == 1 &&
              static_cast<int>(CaseState::kRunning) == 2 &&
              static_cast<int>(CaseState::kSucceeded) == 3 &&
              static_cast<int>(CaseState::kCancelled) == 5);

// Each entry moves the schema one version up; never edit one that has shipped, add another.
const char* const kMigrations[] = {
    // 1: sweeps, cases, results, artifacts, progress history.
    R"sql(
CREATE TABLE sweeps (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  spec BLOB NOT NULL,
  created_ms INTEGER NOT NULL,
  idem_key TEXT UNIQUE
);
CREATE TABLE cases (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  sweep_id INTEGER REFERENCES sweeps(id),
  spec BLOB NOT NULL,
  slope_deg REAL NOT NULL,
  stone_pct REAL NOT NULL,
  replicate INTEGER NOT NULL,
  state INTEGER NOT NULL,
  attempts INTEGER NOT NULL DEFAULT 0,
  worker_id TEXT NOT NULL DEFAULT '',
  lease_id TEXT NOT NULL DEFAULT '',
  error TEXT NOT NULL DEFAULT '',
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  created_ms INTEGER NOT NULL,
  started_ms INTEGER NOT NULL DEFAULT 0,
  finished_ms INTEGER NOT NULL DEFAULT 0,
  deadline_ms INTEGER NOT NULL DEFAULT 0,
  progress BLOB NOT NULL DEFAULT x'',
  idem_key TEXT UNIQUE
);
CREATE INDEX cases_by_state ON cases(state, id);
CREATE INDEX cases_by_sweep ON cases(sweep_id, id);
CREATE TABLE results (
  case_id INTEGER PRIMARY KEY REFERENCES cases(id),
  result BLOB NOT NULL,
  stored_ms INTEGER NOT NULL
);
CREATE TABLE artifacts (
  case_id INTEGER NOT NULL REFERENCES cases(id),
  name TEXT NOT NULL,
  size_bytes INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  PRIMARY KEY (case_id, name)
);
CREATE TABLE progress_history (
  case_id INTEGER NOT NULL REFERENCES cases(id),
  at_ms INTEGER NOT NULL,
  progress BLOB NOT NULL
);
CREATE INDEX progress_by_case ON progress_history(case_id, at_ms);
)sql",
    // 2: hand-backs counted, so that a case handed back over and over uses up its attempts.
    R"sql(
ALTER TABLE cases ADD COLUMN handbacks INTEGER NOT NULL DEFAULT 0;
)sql",
    // 3: the step of the last hand-back, so that one after progress is always free.
    R"sql(
ALTER TABLE cases ADD COLUMN handback_step INTEGER NOT NULL DEFAULT -1;
)sql",
};

constexpr char kCaseColumns[] =
    "id, IFNULL(sweep_id, 0), spec, slope_deg, stone_pct, replicate, state, attempts, worker_id,"
    " lease_id, error, cancel_requested, created_ms, started_ms, finished_ms, deadline_ms,"
    " progress";

// A prepared statement; errors surface from Step() as a Status naming the SQL's failure.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr);
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Int(int i, int64_t v) { sqlite3_bind_int64(s_, i, v); return *this; }
  Stmt& Real(int i, double v) { sqlite3_bind_double(s_, i, v); return *this; }
  Stmt& Text(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Blob(int i, const std::string& v) {
    sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& NullableText(int i, const std::string& v) {
    if (v.empty()) {
      sqlite3_bind_null(s_, i);
      return *this;
    }
    return Text(i, v);
  }

  // True while a row is available; false when done. Sets *st on an error.
  bool Next(Status* st) {
    if (rc_ != SQLITE_OK) {
      *st = Status::Internal(std::string("sqlite: ") + sqlite3_errmsg(db_));
      return false;
    }
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc != SQLITE_DONE) *st = Status::Internal(std::string("sqlite: ") + sqlite3_errmsg(db_));
    return false;
  }
  Status Run() {
    Status st;
    while (Next(&st)) {
    }
    return st;
  }

  int64_t ColInt(int i) const { return sqlite3_column_int64(s_, i); }
  double ColReal(int i) const { return sqlite3_column_double(s_, i); }
  std::string ColText(int i) const {
    const void* p = sqlite3_column_blob(s_, i);
    const int n = sqlite3_column_bytes(s_, i);
    return p == nullptr ? std::string() : std::string(static_cast<const char*>(p), n);
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  int rc_;
};

CaseRecord ReadCase(const Stmt& s) {
  CaseRecord c;
  c.id = s.ColInt(0);
  c.sweep_id = s.ColInt(1);
  c.spec = s.ColText(2);
  c.slope_deg = s.ColReal(3);
  c.stone_pct = s.ColReal(4);
  c.replicate = static_cast<int>(s.ColInt(5));
  c.state = static_cast<CaseState>(s.ColInt(6));
  c.attempts = static_cast<int>(s.ColInt(7));
  c.worker_id = s.ColText(8);
  c.lease_id = s.ColText(9);
  c.error = s.ColText(10);
  c.cancel_requested = s.ColInt(11) != 0;
  c.created_ms = s.ColInt(12);
  c.started_ms = s.ColInt(13);
  c.finished_ms = s.ColInt(14);
  c.deadline_ms = s.ColInt(15);
  c.progress = s.ColText(16);
  return c;
}

std::string NewLeaseId() {
  static thread_local std::mt19937_64 rng(std::random_device{}());
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

Status LeaseLost(int64_t case_id) {
  return Status::FailedPrecondition("lease lost: case c-" + std::to_string(case_id) +
                                    " is no longer leased with this lease id");
}

}  // namespace

// BEGIN IMMEDIATE ... COMMIT; rolls back unless committed.
class SqliteJobStore::Txn {
 public:
  explicit Txn(SqliteJobStore* s) : s_(s) { begin_ = s_->Exec("BEGIN IMMEDIATE"); }
  ~Txn() {
    if (begin_.ok() && !done_) s_->Exec("ROLLBACK");
  }
  const Status& begin() const { return begin_; }
  Status Commit() {
    done_ = true;
    return s_->Exec("COMMIT");
  }

 private:
  SqliteJobStore* s_;
  Status begin_;
  bool done_ = false;
};

int SqliteJobStore::SchemaVersion() {
  return static_cast<int>(sizeof kMigrations / sizeof kMigrations[0]);
}

Result<std::unique_ptr<SqliteJobStore>> SqliteJobStore::Open(const std::string& path,
                                                              Env* env) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                                 env->SqliteVfs());
  if (rc != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return Status::IoError(path + ": cannot open the database: " + msg);
  }
  std::unique_ptr<SqliteJobStore> store(new SqliteJobStore(db));
  sqlite3_busy_timeout(db, 5000);
  for (const char* pragma : {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=FULL",
                             "PRAGMA foreign_keys=ON"}) {
    Status st = store->Exec(pragma);
    if (!st.ok()) return Status::IoError(path + ": " + st.message());
  }
  // A damaged file is not served: what it answers could be wrong or lost at the next write.
  // quick_check reads every page (about a second per 100 MB) but skips the index-content
  // comparison of integrity_check.
  {
    Stmt check(db, "PRAGMA quick_check(5)");
    Status cst;
    std::string problems;
    while (check.Next(&cst)) {
      const std::string row = check.ColText(0);
      if (row == "ok") break;
      problems += (problems.empty() ? "" : "; ") + row;
    }
    // Only the check's rows say the file is damaged; the check failing to run (busy, I/O, out
    // of memory) is an error of its own, not a reason to advise a recovery.
    if (!cst.ok() && problems.empty())
      return Status::IoError(path + ": the integrity check could not run: " + cst.message());
    if (!problems.empty())
      return Status::FailedPrecondition(
          path + " fails SQLite's integrity check (" + problems +
          "); demd will not serve it. Restore a backup, or salvage it with `sqlite3 " + path +
          " .recover | sqlite3 NEW.sqlite` and move NEW.sqlite in its place");
  }
  Status st = store->Migrate();
  if (!st.ok()) return Status::IoError(path + ": " + st.message());
  return store;
}

SqliteJobStore::~SqliteJobStore() { sqlite3_close(db_); }

Status SqliteJobStore::Exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) == SQLITE_OK) return Status::Ok();
  std::string msg = err ? err : sqlite3_errmsg(db_);
  sqlite3_free(err);
  return Status::Internal("sqlite: " + msg);
}

Status SqliteJobStore::Migrate() {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Stmt v(db_, "PRAGMA user_version");
  Status st;
  int version = v.Next(&st) ? static_cast<int>(v.ColInt(0)) : 0;
  DEM_RETURN_IF_ERROR(st);
  if (version > SchemaVersion()) {
    return Status::FailedPrecondition("database schema version " + std::to_string(version) +
                                      " is newer than this demd's (" +
                                      std::to_string(SchemaVersion()) + "); upgrade demd");
  }
  for (; version < SchemaVersion(); ++version) {
    DEM_RETURN_IF_ERROR(Exec(kMigrations[version]));
    DEM_RETURN_IF_ERROR(Exec(("PRAGMA user_version=" + std::to_string(version + 1)).c_str()));
  }
  return txn.Commit();
}

Result<SubmitOutcome> SqliteJobStore::AddCase(const NewCase& c, const std::string& key,
                                              int64_t now) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Status st;
  if (!key.empty()) {
    Stmt q(db_, "SELECT id, spec FROM cases WHERE idem_key = ?");
    q.Text(1, key);
    if (q.Next(&st)) return SubmitOutcome{q.ColInt(0), true, {q.ColInt(0)}, q.ColText(1)};
    DEM_RETURN_IF_ERROR(st);
  }
  Stmt ins(db_,
           "INSERT INTO cases (spec, slope_deg, stone_pct, replicate, state, created_ms, idem_key)"
           " VALUES (?, ?, ?, ?, 1, ?, ?)");
  ins.Blob(1, c.spec).Real(2, c.slope_deg).Real(3, c.stone_pct).Int(4, c.replicate);
  ins.Int(5, now).NullableText(6, key);
  DEM_RETURN_IF_ERROR(ins.Run());
  const int64_t id = sqlite3_last_insert_rowid(db_);
  DEM_RETURN_IF_ERROR(txn.Commit());
  return SubmitOutcome{id, false, {id}, ""};
}

Result<SubmitOutcome> SqliteJobStore::AddSweep(const std::string& spec,
                                               const std::vector<NewCase>& cases,
                                               const std::string& key, int64_t now) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Status st;
  SubmitOutcome out;
  if (!key.empty()) {
    Stmt q(db_, "SELECT id, spec FROM sweeps WHERE idem_key = ?");
    q.Text(1, key);
    if (q.Next(&st)) {
      out.id = q.ColInt(0);
      out.existed = true;
      out.spec = q.ColText(1);
      Stmt ids(db_, "SELECT id FROM cases WHERE sweep_id = ? ORDER BY id");
      ids.Int(1, out.id);
      while (ids.Next(&st)) out.case_ids.push_back(ids.ColInt(0));
      DEM_RETURN_IF_ERROR(st);
      return out;
    }
    DEM_RETURN_IF_ERROR(st);
  }
  Stmt ins(db_, "INSERT INTO sweeps (spec, created_ms, idem_key) VALUES (?, ?, ?)");
  ins.Blob(1, spec).Int(2, now).NullableText(3, key);
  DEM_RETURN_IF_ERROR(ins.Run());
  out.id = sqlite3_last_insert_rowid(db_);
  for (const NewCase& c : cases) {
    Stmt ic(db_,
            "INSERT INTO cases (sweep_id, spec, slope_deg, stone_pct, replicate, state, created_ms)"
            " VALUES (?, ?, ?, ?, ?, 1, ?)");
    ic.Int(1, out.id).Blob(2, c.spec).Real(3, c.slope_deg).Real(4, c.stone_pct);
    ic.Int(5, c.replicate).Int(6, now);
    DEM_RETURN_IF_ERROR(ic.Run());
    out.case_ids.push_back(sqlite3_last_insert_rowid(db_));
  }
  DEM_RETURN_IF_ERROR(txn.Commit());
  return out;
}

Result<CaseRecord> SqliteJobStore::GetCaseLocked(int64_t id) {
  Stmt q(db_, (std::string("SELECT ") + kCaseColumns + " FROM cases WHERE id = ?").c_str());
  q.Int(1, id);
  Status st;
  if (q.Next(&st)) return ReadCase(q);
  DEM_RETURN_IF_ERROR(st);
  return Status::NotFound("no case c-" + std::to_string(id));
}

Result<CaseRecord> SqliteJobStore::GetCase(int64_t id) {
  std::lock_guard<std::mutex> lock(mu_);
  return GetCaseLocked(id);
}

Result<SweepRecord> SqliteJobStore::SweepCounts(SweepRecord s) {
  Stmt q(db_, "SELECT state, COUNT(*) FROM cases WHERE sweep_id = ? GROUP BY state");
  q.Int(1, s.id);
  Status st;
  while (q.Next(&st)) {
    const int state = static_cast<int>(q.ColInt(0));
    const int n = static_cast<int>(q.ColInt(1));
    if (state >= static_cast<int>(CaseState::kQueued) &&
        state <= static_cast<int>(CaseState::kCancelled))
      s.counts[state] += n;
    s.counts[0] += n;
  }
  DEM_RETURN_IF_ERROR(st);
  return s;
}

Result<SweepRecord> SqliteJobStore::GetSweep(int64_t id) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT id, spec, created_ms FROM sweeps WHERE id = ?");
  q.Int(1, id);
  Status st;
  if (!q.Next(&st)) {
    DEM_RETURN_IF_ERROR(st);
    return Status::NotFound("no sweep s-" + std::to_string(id));
  }
  SweepRecord s;
  s.id = q.ColInt(0);
  s.spec = q.ColText(1);
  s.created_ms = q.ColInt(2);
  return SweepCounts(s);
}

Result<std::vector<CaseRecord>> SqliteJobStore::CasesWhere(const std::string& where, int64_t a,
                                                           int64_t b, int limit) {
  const std::string sql = std::string("SELECT ") + kCaseColumns + " FROM cases WHERE " + where +
                          " ORDER BY id LIMIT ?";
  Stmt q(db_, sql.c_str());
  q.Int(1, a).Int(2, b).Int(3, limit);
  std::vector<CaseRecord> out;
  Status st;
  while (q.Next(&st)) out.push_back(ReadCase(q));
  DEM_RETURN_IF_ERROR(st);
  return out;
}

Result<std::vector<CaseRecord>> SqliteJobStore::ListCases(const CaseFilter& f, int64_t after_id,
                                                          int limit) {
  std::lock_guard<std::mutex> lock(mu_);
  std::string where = "id > ?1 AND (?2 = 0 OR state = ?2)";
  const int64_t state = f.state ? static_cast<int64_t>(*f.state) : 0;
  if (f.sweep_id != 0) {
    where += " AND sweep_id = " + std::to_string(f.sweep_id);
  }
  return CasesWhere(where, after_id, state, limit);
}

Result<std::vector<SweepRecord>> SqliteJobStore::ListSweeps(int64_t after_id, int limit) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT id, spec, created_ms FROM sweeps WHERE id > ? ORDER BY id LIMIT ?");
  q.Int(1, after_id).Int(2, limit);
  std::vector<SweepRecord> out;
  Status st;
  while (q.Next(&st)) {
    SweepRecord s;
    s.id = q.ColInt(0);
    s.spec = q.ColText(1);
    s.created_ms = q.ColInt(2);
    out.push_back(s);
  }
  DEM_RETURN_IF_ERROR(st);
  for (SweepRecord& s : out) {
    Result<SweepRecord> counted = SweepCounts(s);
    if (!counted.ok()) return counted.status();
    s = *counted;
  }
  return out;
}

Result<std::optional<CaseRecord>> SqliteJobStore::LeaseNext(const std::string& worker_id,
                                                            int64_t now, int64_t duration_ms,
                                                            const std::vector<int64_t>& preferred) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  int64_t id = -1;
  Status st;
  if (!preferred.empty()) {
    std::string sql = "SELECT id FROM cases WHERE state = " kSqlQueued " AND id IN (";
    for (size_t k = 0; k < preferred.size(); ++k) sql += k ? ",?" : "?";
    sql += ") ORDER BY id LIMIT 1";
    Stmt p(db_, sql.c_str());
    for (size_t k = 0; k < preferred.size(); ++k) p.Int(static_cast<int>(k) + 1, preferred[k]);
    if (p.Next(&st)) id = p.ColInt(0);
    DEM_RETURN_IF_ERROR(st);
  }
  if (id < 0) {
    Stmt q(db_, "SELECT id FROM cases WHERE state = " kSqlQueued " ORDER BY id LIMIT 1");
    if (!q.Next(&st)) {
      DEM_RETURN_IF_ERROR(st);
      return std::optional<CaseRecord>();
    }
    id = q.ColInt(0);
  }
  Stmt u(db_,
         "UPDATE cases SET state = " kSqlRunning ", attempts = attempts + 1, worker_id = ?, lease_id = ?,"
         " started_ms = ?, deadline_ms = ?, progress = x'' WHERE id = ?");
  u.Text(1, worker_id).Text(2, NewLeaseId()).Int(3, now).Int(4, now + duration_ms).Int(5, id);
  DEM_RETURN_IF_ERROR(u.Run());
  // An earlier attempt's files are not this one's: a run that writes fewer (fewer snapshots)
  // would otherwise be served with the earlier attempt's extra files beside its own.
  Stmt d(db_, "DELETE FROM artifacts WHERE case_id = ?");
  d.Int(1, id);
  DEM_RETURN_IF_ERROR(d.Run());
  Result<CaseRecord> c = GetCaseLocked(id);
  if (!c.ok()) return c.status();
  DEM_RETURN_IF_ERROR(txn.Commit());
  return std::optional<CaseRecord>(*c);
}

Result<RenewOutcome> SqliteJobStore::Renew(int64_t case_id, const std::string& lease_id,
                                           const std::string& progress, bool keep_in_history,
                                           int64_t now, int64_t duration_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Stmt u(db_,
         "UPDATE cases SET deadline_ms = ?, progress = ? WHERE id = ? AND state = " kSqlRunning " AND"
         " lease_id = ?");
  u.Int(1, now + duration_ms).Blob(2, progress).Int(3, case_id).Text(4, lease_id);
  DEM_RETURN_IF_ERROR(u.Run());
  RenewOutcome out;
  if (sqlite3_changes(db_) == 0) {
    out.lost = true;
    return out;
  }
  if (keep_in_history) {
    Stmt h(db_, "INSERT INTO progress_history (case_id, at_ms, progress) VALUES (?, ?, ?)");
    h.Int(1, case_id).Int(2, now).Blob(3, progress);
    DEM_RETURN_IF_ERROR(h.Run());
  }
  Stmt c(db_, "SELECT cancel_requested, IFNULL(sweep_id, 0) FROM cases WHERE id = ?");
  c.Int(1, case_id);
  Status st;
  if (c.Next(&st)) {
    out.cancel_requested = c.ColInt(0) != 0;
    out.sweep_id = c.ColInt(1);
  }
  DEM_RETURN_IF_ERROR(st);
  out.deadline_ms = now + duration_ms;
  DEM_RETURN_IF_ERROR(txn.Commit());
  return out;
}

Status SqliteJobStore::CheckLease(int64_t case_id, const std::string& lease_id) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT 1 FROM cases WHERE id = ? AND state = " kSqlRunning " AND lease_id = ?");
  q.Int(1, case_id).Text(2, lease_id);
  Status st;
  if (q.Next(&st)) return Status::Ok();
  DEM_RETURN_IF_ERROR(st);
  return LeaseLost(case_id);
}

Status SqliteJobStore::PutArtifact(int64_t case_id, const std::string& lease_id,
                                   const ArtifactRecord& a,
                                   const std::function<Status()>& place) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Stmt q(db_, "SELECT 1 FROM cases WHERE id = ? AND state = " kSqlRunning " AND lease_id = ?");
  q.Int(1, case_id).Text(2, lease_id);
  Status st;
  if (!q.Next(&st)) {
    DEM_RETURN_IF_ERROR(st);
    return LeaseLost(case_id);
  }
  // The record it replaces, to put back if the file cannot be placed.
  std::optional<ArtifactRecord> before;
  {
    Stmt q2(db_, "SELECT size_bytes, sha256 FROM artifacts WHERE case_id = ? AND name = ?");
    q2.Int(1, case_id).Text(2, a.name);
    if (q2.Next(&st)) before = ArtifactRecord{a.name, q2.ColInt(0), q2.ColText(1)};
    DEM_RETURN_IF_ERROR(st);
  }
  Stmt u(db_,
         "INSERT OR REPLACE INTO artifacts (case_id, name, size_bytes, sha256) VALUES (?, ?, ?, ?)");
  u.Int(1, case_id).Text(2, a.name).Int(3, a.size_bytes).Text(4, a.sha256);
  DEM_RETURN_IF_ERROR(u.Run());
  DEM_RETURN_IF_ERROR(txn.Commit());
  // The file goes into place once its record is durable, still under the lock that every
  // lease change takes; if it cannot, the record it replaced comes back (a commit that failed
  // after the rename would have left the new bytes under the old record).
  if (!place) return Status::Ok();
  const Status placed = place();
  if (placed.ok()) return placed;
  Txn undo(this);
  DEM_RETURN_IF_ERROR(undo.begin());
  if (before) {
    Stmt r(db_, "INSERT OR REPLACE INTO artifacts (case_id, name, size_bytes, sha256) VALUES (?, ?, ?, ?)");
    r.Int(1, case_id).Text(2, a.name).Int(3, before->size_bytes).Text(4, before->sha256);
    DEM_RETURN_IF_ERROR(r.Run());
  } else {
    Stmt r(db_, "DELETE FROM artifacts WHERE case_id = ? AND name = ?");
    r.Int(1, case_id).Text(2, a.name);
    DEM_RETURN_IF_ERROR(r.Run());
  }
  DEM_RETURN_IF_ERROR(undo.Commit());
  return placed;
}

Result<ArtifactRecord> SqliteJobStore::GetArtifact(int64_t case_id, const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT name, size_bytes, sha256 FROM artifacts WHERE case_id = ? AND name = ?");
  q.Int(1, case_id).Text(2, name);
  Status st;
  if (q.Next(&st)) return ArtifactRecord{q.ColText(0), q.ColInt(1), q.ColText(2)};
  DEM_RETURN_IF_ERROR(st);
  return Status::NotFound("case c-" + std::to_string(case_id) + " has no artifact \"" + name +
                          "\"");
}

Result<std::vector<ArtifactRecord>> SqliteJobStore::ListArtifacts(int64_t case_id) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT name, size_bytes, sha256 FROM artifacts WHERE case_id = ? ORDER BY name");
  q.Int(1, case_id);
  std::vector<ArtifactRecord> out;
  Status st;
  while (q.Next(&st)) out.push_back({q.ColText(0), q.ColInt(1), q.ColText(2)});
  DEM_RETURN_IF_ERROR(st);
  return out;
}

Status SqliteJobStore::Complete(int64_t case_id, const std::string& lease_id,
                                const std::string& result, int64_t now) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Stmt u(db_,
         "UPDATE cases SET state = " kSqlSucceeded ", finished_ms = ?, deadline_ms = 0, error = '' WHERE id = ?"
         " AND state = " kSqlRunning " AND lease_id = ?");
  u.Int(1, now).Int(2, case_id).Text(3, lease_id);
  DEM_RETURN_IF_ERROR(u.Run());
  if (sqlite3_changes(db_) == 0) return LeaseLost(case_id);
  Stmt r(db_, "INSERT OR REPLACE INTO results (case_id, result, stored_ms) VALUES (?, ?, ?)");
  r.Int(1, case_id).Blob(2, result).Int(3, now);
  DEM_RETURN_IF_ERROR(r.Run());
  return txn.Commit();
}

Result<std::string> SqliteJobStore::GetResult(int64_t case_id) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT result FROM results WHERE case_id = ?");
  q.Int(1, case_id);
  Status st;
  if (q.Next(&st)) return q.ColText(0);
  DEM_RETURN_IF_ERROR(st);
  return Status::NotFound("case c-" + std::to_string(case_id) + " has no result (yet)");
}

Result<CaseRecord> SqliteJobStore::EndLease(int64_t id, CaseState next, const std::string& error,
                                            int64_t now) {
  Stmt u(db_,
         "UPDATE cases SET state = ?, error = ?, lease_id = '', deadline_ms = 0,"
         " finished_ms = ? WHERE id = ?");
  u.Int(1, static_cast<int>(next)).Text(2, error).Int(3, IsFinal(next) ? now : 0).Int(4, id);
  DEM_RETURN_IF_ERROR(u.Run());
  return GetCaseLocked(id);
}

Result<SqliteJobStore::Handbacks> SqliteJobStore::HandbacksOf(int64_t case_id) {
  Stmt q(db_, "SELECT handbacks, handback_step FROM cases WHERE id = ?");
  q.Int(1, case_id);
  Status st;
  if (!q.Next(&st)) {
    DEM_RETURN_IF_ERROR(st);
    return Status::NotFound("case c-" + std::to_string(case_id) + " not found");
  }
  Handbacks h;
  h.count = static_cast<int>(q.ColInt(0));
  h.step = q.ColInt(1);
  return h;
}

Result<CaseRecord> SqliteJobStore::Fail(int64_t case_id, const std::string& lease_id,
                                        const std::string& reason, FailKind kind,
                                        int max_attempts, int64_t now, int64_t step) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Result<CaseRecord> c = GetCaseLocked(case_id);
  if (!c.ok()) return c.status();
  if (c->state != CaseState::kRunning || c->lease_id != lease_id) return LeaseLost(case_id);
  const AttemptEnd how = kind == FailKind::kPermanent  ? AttemptEnd::kPermanent
                        : kind == FailKind::kHandback ? AttemptEnd::kHandedBack
                                                      : AttemptEnd::kFailed;
  const Result<Handbacks> h = HandbacksOf(case_id);
  if (!h.ok()) return h.status();
  const AttemptOutcome o = EndAttempt(
      {c->attempts, h->count, c->cancel_requested, step > h->step}, how, reason, c->worker_id,
      max_attempts);
  if (o.free_handback) {
    Stmt u(db_,
           "UPDATE cases SET attempts = MAX(attempts - 1, 0),"
           " handbacks = CASE WHEN ?1 THEN 0 ELSE handbacks + 1 END,"
           " handback_step = MAX(handback_step, ?2) WHERE id = ?3");
    u.Int(1, o.restart_count ? 1 : 0).Int(2, step).Int(3, case_id);
    DEM_RETURN_IF_ERROR(u.Run());
  }
  c = EndLease(case_id, o.next, o.error, now);
  if (!c.ok()) return c.status();
  DEM_RETURN_IF_ERROR(txn.Commit());
  return c;
}

Result<std::vector<CaseRecord>> SqliteJobStore::ExpireLeases(int64_t now, int max_attempts) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Result<std::vector<CaseRecord>> expired =
      CasesWhere("state = " kSqlRunning " AND deadline_ms < ?1 AND ?2 = ?2", now, 0, 1 << 30);
  if (!expired.ok() || expired->empty()) return expired;
  std::vector<CaseRecord> out;
  for (const CaseRecord& c : *expired) {
    // Hand-back counters do not matter to an expiry.
    const AttemptOutcome o = EndAttempt({c.attempts, 0, c.cancel_requested},
                                        AttemptEnd::kExpired, "", c.worker_id, max_attempts);
    Result<CaseRecord> updated = EndLease(c.id, o.next, o.error, now);
    if (!updated.ok()) return updated.status();
    out.push_back(*updated);
  }
  DEM_RETURN_IF_ERROR(txn.Commit());
  return out;
}

Result<std::vector<CaseRecord>> SqliteJobStore::CancelWhere(const char* where, int64_t id,
                                                            int64_t now) {
  std::lock_guard<std::mutex> lock(mu_);
  Txn txn(this);
  DEM_RETURN_IF_ERROR(txn.begin());
  Result<std::vector<CaseRecord>> touched =
      CasesWhere(std::string(where) + " AND state IN (" kSqlQueued ", " kSqlRunning ") AND ?2 = ?2", id, 0, 1 << 30);
  if (!touched.ok()) return touched;
  std::vector<CaseRecord> out;
  for (const CaseRecord& c : *touched) {
    Stmt u(db_, c.state == CaseState::kQueued
                    ? "UPDATE cases SET state = " kSqlCancelled ", error = 'cancelled', finished_ms = ?1,"
                      " cancel_requested = 1 WHERE id = ?2"
                    : "UPDATE cases SET cancel_requested = 1 WHERE id = ?2 AND ?1 = ?1");
    u.Int(1, now).Int(2, c.id);
    DEM_RETURN_IF_ERROR(u.Run());
    Result<CaseRecord> updated = GetCaseLocked(c.id);
    if (!updated.ok()) return updated.status();
    out.push_back(*updated);
  }
  DEM_RETURN_IF_ERROR(txn.Commit());
  return out;
}

Result<std::vector<CaseRecord>> SqliteJobStore::CancelCase(int64_t case_id, int64_t now) {
  return CancelWhere("id = ?1", case_id, now);
}

Result<std::vector<CaseRecord>> SqliteJobStore::CancelSweep(int64_t sweep_id, int64_t now) {
  return CancelWhere("sweep_id = ?1", sweep_id, now);
}

Result<std::vector<ProgressPoint>> SqliteJobStore::ProgressHistory(int64_t case_id) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT at_ms, progress FROM progress_history WHERE case_id = ? ORDER BY at_ms");
  q.Int(1, case_id);
  std::vector<ProgressPoint> out;
  Status st;
  while (q.Next(&st)) out.push_back({q.ColInt(0), q.ColText(1)});
  DEM_RETURN_IF_ERROR(st);
  return out;
}

}  // namespace dem::server
