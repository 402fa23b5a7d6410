// demctl list, status, watch, results, fetch, cancel, health.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <algorithm>

#include "client/cli.h"
#include "client/commands.h"
#include "client/format.h"
#include "client/watch.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace dem::cli {

#define CONNECTION_HELP                                                                      \
  "connection: --server HOST:PORT ($DEMCTL_SERVER, default 127.0.0.1:50051), --token T\n"   \
  "            ($DEMCTL_TOKEN), --tls-ca FILE ($DEMCTL_TLS_CA: connect with TLS)\n"

const char kListUsage[] =
    "usage: demctl list [--sweeps] [--sweep ID] [--state STATE] [--limit N] [--json]\n"
    "\n"
    "Lists cases (or sweeps with --sweeps), oldest first; --json prints {\"cases\": [...]}\n"
    "(or {\"sweeps\": [...]}).\n"
    "  --sweep ID     only this sweep's cases\n"
    "  --state STATE  only cases in this state: queued, running, succeeded, failed, cancelled\n"
    "  --limit N      at most N (default 1000)\n"
    "\n" CONNECTION_HELP;
const char kStatusUsage[] =
    "usage: demctl status ID [--json]\n"
    "\n"
    "Shows a case (c-N: state, attempts, worker, progress) or a sweep (s-N: counts per state).\n"
    "\n" CONNECTION_HELP;
const char kWatchUsage[] =
    "usage: demctl watch ID\n"
    "\n"
    "Follows a case or sweep live, a progress bar per running case with its ETA, until it has\n"
    "ended. Exit status 0 when it succeeded, 1 when it (or any case of the sweep) failed or was\n"
    "cancelled. Reconnects if demd restarts.\n"
    "\n" CONNECTION_HELP;
const char kResultsUsage[] =
    "usage: demctl results ID [--json | --csv]\n"
    "\n"
    "A case's deposit characteristics (runout, width, thickness, area, angles, L_c, ...), or a\n"
    "sweep's table of cases, its replicate means +- std per slope and stone content, the\n"
    "angle fits (the paper's eqs. 20-21) and the trend table (its Table 4).\n"
    "  --json   everything as JSON (snake_case names with SI units as suffixes)\n"
    "  --csv    one row per case, every scalar a column\n"
    "\n" CONNECTION_HELP;
const char kFetchUsage[] =
    "usage: demctl fetch ID --out DIR [--name FILE]...\n"
    "\n"
    "Downloads a case's files (result.json, case_series.csv, outline.geojson, force_pdf.csv,\n"
    "snapshots ...) into DIR, or each case of a sweep into DIR/c-N/. --name picks files.\n"
    "\n" CONNECTION_HELP;
const char kCancelUsage[] =
    "usage: demctl cancel ID\n"
    "\n"
    "Cancels a case, or every unfinished case of a sweep. A running case stops at its\n"
    "worker's next progress report (about a second).\n"
    "\n" CONNECTION_HELP;
const char kHealthUsage[] =
    "usage: demctl health\n"
    "\n"
    "Asks demd's standard gRPC health service. Prints SERVING and exits 0, or exits 1 when\n"
    "demd is not serving (shutting down) and 3 when it cannot be reached.\n"
    "\n" CONNECTION_HELP;

namespace {

// Common start of a command: parse, check flags, connect. Returns -1 to go on.
int Begin(const std::vector<std::string>& argv, const char* name, const char* usage,
          const std::vector<std::string>& booleans, const std::vector<std::string>& known,
          size_t positionals, Args* a, Connection* c) {
  *a = Args(argv, booleans);
  if (a->Has("help")) return std::fputs(usage, stdout), kOk;
  if (!a->error().empty()) return UsageError(name, a->error(), usage);
  if (std::string u = UnknownFlag(*a, known); !u.empty())
    return UsageError(name, "unknown option " + u, usage);
  if (a->positional().size() != positionals)
    return UsageError(name, positionals == 1 ? "expects one ID (c-N or s-N)" : "expects no arguments",
                      usage);
  if (std::string e = Connect(*a, c); !e.empty()) return UsageError(name, e, usage);
  return -1;
}

bool IsSweep(const std::string& id) { return id.rfind("s-", 0) == 0; }

std::string CsvEscape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

// Every case of a sweep (paging through ListCases).
grpc::Status SweepCases(const Connection& c, const std::string& id, std::vector<v1::Case>* out) {
  v1::ListCasesRequest req;
  req.set_sweep_id(id);
  req.set_page_size(1000);
  while (true) {
    v1::ListCasesResponse resp;
    grpc::Status s = c.jobs->ListCases(c.Context().get(), req, &resp);
    if (!s.ok()) return s;
    for (const v1::Case& k : resp.cases()) out->push_back(k);
    if (resp.next_page_token().empty()) return grpc::Status::OK;
    req.set_page_token(resp.next_page_token());
  }
}

std::string MeanStd(const v1::GroupStats& g, const std::string& k) {
  auto m = g.mean().find(k), s = g.std().find(k);
  if (m == g.mean().end() || !std::isfinite(m->second)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g +- %.2g", m->second, s == g.std().end() ? 0.0 : s->second);
  return buf;
}

int DownloadOne(const Connection& c, const std::string& case_id, const v1::Artifact& art,
                const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / art.name();
  std::filesystem::create_directories(path.parent_path());
  const std::string part = path.string() + ".part";
  std::ofstream out(part, std::ios::binary);
  if (!out) {
    std::fprintf(stderr, "demctl: %s: cannot write\n", part.c_str());
    return kError;
  }
  auto ctx = c.Context(600);
  v1::DownloadArtifactRequest req;
  req.set_case_id(case_id);
  req.set_name(art.name());
  auto reader = c.jobs->DownloadArtifact(ctx.get(), req);
  v1::ArtifactChunk chunk;
  int64_t got = 0;
  while (reader->Read(&chunk)) {
    out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    got += static_cast<int64_t>(chunk.data().size());
  }
  const grpc::Status s = reader->Finish();
  out.close();
  // Nothing half-received is left behind (demd refuses to finish a download whose bytes do
  // not match the recorded SHA-256, after sending all but the last chunk).
  std::error_code ec;
  if (!s.ok()) {
    std::filesystem::remove(part, ec);
    return RpcError("fetch " + case_id + " " + art.name(), s, c);
  }
  if (got != art.size_bytes()) {
    std::filesystem::remove(part, ec);
    std::fprintf(stderr, "demctl: %s: got %lld bytes of %lld\n", art.name().c_str(),
                 static_cast<long long>(got), static_cast<long long>(art.size_bytes()));
    return kError;
  }
  std::filesystem::rename(part, path);
  return kOk;
}

}  // namespace

int PrintCaseResult(const Connection& c, const std::string& id, bool json) {
  v1::GetCaseResultRequest req;
  req.set_id(id);
  v1::CaseResult r;
  const grpc::Status s = c.jobs->GetCaseResult(c.Context().get(), req, &r);
  if (!s.ok()) return RpcError("results " + id, s, c);
  if (json) {
    std::printf("%s\n", ToJsonWithId(r, id).c_str());
    return kOk;
  }
  std::printf("%s: %s\n%s", id.c_str(), Describe(r.case_().spec()).c_str(),
              r.case_().spec().has_scene() ? SceneTable(r.result()).c_str()
                                           : DepositTable(r.result()).c_str());
  std::printf("  files: %d (demctl fetch %s --out DIR)\n", r.artifacts_size(), id.c_str());
  return kOk;
}

int List(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "list", kListUsage, {"sweeps", "json"}, {"sweep", "state", "limit"}, 0,
                     &a, &c);
      rc >= 0)
    return rc;
  long limit = 1000;
  std::string err;
  if (!ParseInt("--limit", a.Get("limit", "1000"), 1, 1000000, &limit, &err))
    return UsageError("list", err, kListUsage);
  if (a.Has("sweeps")) {
    v1::ListSweepsRequest req;
    req.set_page_size(static_cast<int>(std::min<long>(limit, 1000)));
    v1::ListSweepsResponse all;
    while (all.sweeps_size() < limit) {
      v1::ListSweepsResponse resp;
      const grpc::Status s = c.jobs->ListSweeps(c.Context().get(), req, &resp);
      if (!s.ok()) return RpcError("list", s, c);
      for (const v1::Sweep& sw : resp.sweeps())
        if (all.sweeps_size() < limit) *all.add_sweeps() = sw;
      if (resp.next_page_token().empty()) break;
      req.set_page_token(resp.next_page_token());
    }
    if (a.Has("json")) {
      std::printf("%s\n", ToJson(all).c_str());
    } else {
      for (const v1::Sweep& sw : all.sweeps()) std::printf("%s\n", SweepLine(sw).c_str());
    }
    return kOk;
  }
  v1::ListCasesRequest req;
  req.set_sweep_id(a.Get("sweep"));
  if (a.Has("state")) {
    v1::JobState st;
    if (!StateFromName(a.Get("state"), &st))
      return UsageError("list", "--state must be queued, running, succeeded, failed or cancelled",
                        kListUsage);
    req.set_state(st);
  }
  req.set_page_size(static_cast<int>(std::min<long>(limit, 1000)));
  v1::ListCasesResponse all;
  while (all.cases_size() < limit) {
    v1::ListCasesResponse resp;
    const grpc::Status s = c.jobs->ListCases(c.Context().get(), req, &resp);
    if (!s.ok()) return RpcError("list", s, c);
    for (const v1::Case& k : resp.cases())
      if (all.cases_size() < limit) *all.add_cases() = k;
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  if (a.Has("json")) {
    std::printf("%s\n", ToJson(all).c_str());
  } else {
    for (const v1::Case& k : all.cases()) std::printf("%s\n", CaseLine(k).c_str());
  }
  return kOk;
}

int Status(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "status", kStatusUsage, {"json"}, {}, 1, &a, &c); rc >= 0) return rc;
  const std::string id = a.positional()[0];
  if (IsSweep(id)) {
    v1::GetSweepRequest req;
    req.set_id(id);
    v1::Sweep sw;
    const grpc::Status s = c.jobs->GetSweep(c.Context().get(), req, &sw);
    if (!s.ok()) return RpcError("status " + id, s, c);
    std::printf("%s\n", a.Has("json") ? ToJson(sw).c_str() : SweepLine(sw).c_str());
    return kOk;
  }
  v1::GetCaseRequest req;
  req.set_id(id);
  v1::Case k;
  const grpc::Status s = c.jobs->GetCase(c.Context().get(), req, &k);
  if (!s.ok()) return RpcError("status " + id, s, c);
  if (a.Has("json")) {
    std::printf("%s\n", ToJson(k).c_str());
  } else {
    std::printf("%s\n  %s\n  attempts %d%s%s\n", CaseLine(k).c_str(), Describe(k.spec()).c_str(),
                k.attempts(), k.worker_id().empty() ? "" : ", worker ",
                k.worker_id().c_str());
  }
  return kOk;
}

int Watch(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "watch", kWatchUsage, {}, {}, 1, &a, &c); rc >= 0) return rc;
  return Follow(c, a.positional()[0]);
}

namespace {

// One row per case of `cases`, with its result when it succeeded.
grpc::Status FetchResults(const Connection& c, const std::vector<v1::Case>& cases,
                          std::vector<v1::CaseResult>* out) {
  for (const v1::Case& k : cases) {
    v1::CaseResult r;
    *r.mutable_case_() = k;
    if (k.state() == v1::JOB_STATE_SUCCEEDED) {
      v1::GetCaseResultRequest req;
      req.set_id(k.id());
      const grpc::Status s = c.jobs->GetCaseResult(c.Context().get(), req, &r);
      if (!s.ok()) return s;
    }
    out->push_back(r);
  }
  return grpc::Status::OK;
}

// --csv: the case's coordinates, then the result table's columns (ScalarColumns).
void PrintResultsCsv(const std::vector<v1::CaseResult>& results) {
  const std::vector<std::string> cols = ScalarColumns();
  std::printf("id,slope_deg,stone_pct,replicate,preset,state");
  for (const std::string& k : cols) std::printf(",%s", k.c_str());
  std::printf("\n");
  for (const v1::CaseResult& r : results) {
    const v1::Case& k = r.case_();
    std::printf("%s,%g,%g,%d,%s,%s", k.id().c_str(), k.spec().slope_deg(), k.spec().stone_pct(),
                k.spec().replicate(), k.spec().preset().c_str(), StateName(k.state()).c_str());
    for (const std::string& col : cols)
      std::printf(",%s", r.has_result() ? CsvEscape(ScalarValue(r.result(), col)).c_str() : "");
    std::printf("\n");
  }
}

// A scene sweep's --csv: the case, its varied fields, then every scalar any case has.
void PrintSceneCsv(const std::vector<v1::CaseResult>& results) {
  std::set<std::string> fields, names;
  for (const v1::CaseResult& r : results) {
    for (const auto& [f, v] : r.case_().spec().scene().values()) fields.insert(f);
    for (const auto& [n, v] : r.result().scalars()) names.insert(n);
  }
  std::printf("id,replicate,state,stop_reason,settle_reason");
  for (const std::string& f : fields) std::printf(",%s", CsvEscape(f).c_str());
  for (const std::string& n : names) std::printf(",%s", n.c_str());
  std::printf("\n");
  for (const v1::CaseResult& r : results) {
    const v1::Case& k = r.case_();
    std::printf("%s,%d,%s,%s,%s", k.id().c_str(), k.spec().replicate(),
                StateName(k.state()).c_str(), r.result().stop_reason().c_str(),
                r.result().settle_reason().c_str());
    const auto& values = k.spec().scene().values();
    for (const std::string& f : fields) {
      auto it = values.find(f);
      std::printf(",%s", it == values.end() ? "" : CsvEscape(it->second).c_str());
    }
    for (const std::string& n : names) {
      auto it = r.result().scalars().find(n);
      std::printf(",%s", it == r.result().scalars().end() || !std::isfinite(it->second)
                             ? ""
                             : CsvEscape(ScalarValue(r.result(), n)).c_str());
    }
    std::printf("\n");
  }
}

// A scene sweep's cases and the replicate statistics of each group (its fields' values).
void PrintSceneSweepTables(const std::vector<v1::CaseResult>& results,
                           const v1::SweepStats& stats) {
  for (const v1::CaseResult& r : results) {
    const v1::Case& k = r.case_();
    std::printf("%-8s %-9s rep %-3d %s", k.id().c_str(), StateName(k.state()).c_str(),
                k.spec().replicate(), SceneValues(k.spec()).c_str());
    if (r.has_result()) std::printf("  (%s)", r.result().stop_reason().c_str());
    std::printf("\n");
  }
  if (stats.groups_size() == 0) return;
  std::printf("\nreplicate mean +- std by group (%d succeeded cases)\n", stats.cases_used());
  for (const v1::GroupStats& g : stats.groups()) {
    std::vector<std::pair<std::string, std::string>> labels(g.values().begin(), g.values().end());
    std::sort(labels.begin(), labels.end());
    std::string head;
    for (const auto& [f, v] : labels) head += (head.empty() ? "" : ", ") + f + " = " + v;
    std::printf("%s (%d replicates)\n", head.empty() ? "all cases" : head.c_str(), g.replicates());
    std::vector<std::string> names;
    for (const auto& [n, m] : g.mean()) names.push_back(n);
    std::sort(names.begin(), names.end());
    for (const std::string& n : names) std::printf("  %-42s %s\n", n.c_str(), MeanStd(g, n).c_str());
  }
}

// The sweep's cases and its statistics as text tables.
void PrintSweepTables(const std::vector<v1::CaseResult>& results, const v1::SweepStats& stats) {
  std::printf("%-8s %5s %5s %3s %-9s %9s %8s %10s %8s %8s %8s\n", "case", "slope", "stone", "rep",
              "state", "runout_m", "width_m", "thick_m", "area_m2", "ang+x", "ang-x");
  for (const v1::CaseResult& r : results) {
    const v1::Case& k = r.case_();
    std::printf("%-8s %5g %5g %3d %-9s", k.id().c_str(), k.spec().slope_deg(), k.spec().stone_pct(),
                k.spec().replicate(), StateName(k.state()).c_str());
    if (r.has_result()) {
      const v1::DepositResult& d = r.result();
      std::printf(" %9.3f %8.3f %10.4f %8.3f %8.1f %8.1f", d.runout_m(), d.width_m(),
                  d.max_thickness_m(), d.area_m2(), d.angle_pos_x_deg(), d.angle_neg_x_deg());
    }
    std::printf("\n");
  }
  if (stats.groups_size() > 0) {
    std::printf("\nreplicate mean +- std (%d succeeded cases)\n", stats.cases_used());
    std::printf("%5s %5s %3s  %-18s %-18s %-18s %-18s %-18s\n", "slope", "stone", "n", "runout_m",
                "width_m", "max_thickness_m", "area_m2", "angle_mean_deg");
    for (const v1::GroupStats& g : stats.groups()) {
      std::printf("%5g %5g %3d  %-18s %-18s %-18s %-18s %-18s\n", g.slope_deg(), g.stone_pct(),
                  g.replicates(), MeanStd(g, "runout_m").c_str(), MeanStd(g, "width_m").c_str(),
                  MeanStd(g, "max_thickness_m").c_str(), MeanStd(g, "area_m2").c_str(),
                  MeanStd(g, "angle_mean_deg").c_str());
    }
  }
  if (stats.quadratic_size() > 0) {
    std::printf("\nquadratic fits c0 + c1 x + c2 x^2 (the paper's eqs. 20-21)\n");
    for (const v1::QuadraticFit& q : stats.quadratic()) {
      if (q.coefficients_size() < 3) continue;
      std::printf("  %-16s vs %-9s at %-4g: %.4g %+.4g x %+.4g x^2  R^2 = %.3f\n",
                  q.scalar().c_str(), q.against().c_str(), q.fixed(), q.coefficients(0),
                  q.coefficients(1), q.coefficients(2), q.r2());
    }
  }
  if (stats.trends_size() > 0) {
    std::printf("\ntrends (the paper's Table 4: as the variable grows, the other averaged out)\n");
    for (const v1::TrendRow& t : stats.trends())
      std::printf("  %-16s as %-9s grows: %s\n", t.scalar().c_str(), t.against().c_str(),
                  t.direction().c_str());
  }
}
}  // namespace

int Results(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "results", kResultsUsage, {"json", "csv"}, {}, 1, &a, &c); rc >= 0)
    return rc;
  const std::string id = a.positional()[0];
  const bool json = a.Has("json"), csv = a.Has("csv");
  if (json && csv) return UsageError("results", "--json and --csv exclude each other", kResultsUsage);
  std::vector<std::string> ids;
  std::vector<v1::Case> cases;
  if (IsSweep(id)) {
    v1::GetSweepRequest sreq;
    sreq.set_id(id);
    v1::Sweep sw;
    grpc::Status s = c.jobs->GetSweep(c.Context().get(), sreq, &sw);
    if (!s.ok()) return RpcError("results " + id, s, c);
    s = SweepCases(c, id, &cases);
    if (!s.ok()) return RpcError("results " + id, s, c);
  } else {
    v1::GetCaseRequest creq;
    creq.set_id(id);
    v1::Case k;
    const grpc::Status s = c.jobs->GetCase(c.Context().get(), creq, &k);
    if (!s.ok()) return RpcError("results " + id, s, c);
    if (k.state() != v1::JOB_STATE_SUCCEEDED && !csv) {
      std::fprintf(stderr, "demctl: results %s: the case is %s%s\n", id.c_str(),
                   StateName(k.state()).c_str(), k.error().empty() ? "" : (": " + k.error()).c_str());
      return k.state() == v1::JOB_STATE_FAILED || k.state() == v1::JOB_STATE_CANCELLED
                 ? kJobFailed
                 : kNotFound;
    }
    if (!csv) return PrintCaseResult(c, id, json);
    cases.push_back(k);
  }
  std::vector<v1::CaseResult> results;
  if (grpc::Status s = FetchResults(c, cases, &results); !s.ok())
    return RpcError("results " + id, s, c);
  const bool scene = !cases.empty() && cases.front().spec().has_scene();
  if (csv) {
    if (scene) {
      PrintSceneCsv(results);
    } else {
      PrintResultsCsv(results);
    }
    return kOk;
  }
  v1::GetSweepStatsRequest streq;
  streq.set_id(id);
  v1::SweepStats stats;
  const grpc::Status s = c.jobs->GetSweepStats(c.Context().get(), streq, &stats);
  if (!s.ok()) return RpcError("results " + id, s, c);
  if (json) {
    std::printf("{\"id\": \"%s\", \"cases\": [", id.c_str());
    for (size_t i = 0; i < results.size(); ++i)
      std::printf("%s%s", i ? ",\n" : "\n", ToJson(results[i]).c_str());
    std::printf("],\n\"stats\": %s}\n", ToJson(stats).c_str());
    return kOk;
  }
  if (scene) {
    PrintSceneSweepTables(results, stats);
  } else {
    PrintSweepTables(results, stats);
  }
  return kOk;
}

int Fetch(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "fetch", kFetchUsage, {}, {"out", "name"}, 1, &a, &c); rc >= 0)
    return rc;
  if (!a.Has("out")) return UsageError("fetch", "--out DIR is required", kFetchUsage);
  const std::string id = a.positional()[0];
  const std::vector<std::string> names = a.GetAll("name");
  std::vector<std::string> case_ids;
  if (IsSweep(id)) {
    std::vector<v1::Case> cases;
    const grpc::Status s = SweepCases(c, id, &cases);
    if (!s.ok()) return RpcError("fetch " + id, s, c);
    for (const v1::Case& k : cases)
      if (k.state() == v1::JOB_STATE_SUCCEEDED) case_ids.push_back(k.id());
  } else {
    case_ids.push_back(id);
  }
  int files = 0;
  int64_t bytes = 0;
  for (const std::string& cid : case_ids) {
    v1::GetCaseResultRequest req;
    req.set_id(cid);
    v1::CaseResult r;
    const grpc::Status s = c.jobs->GetCaseResult(c.Context().get(), req, &r);
    if (!s.ok()) return RpcError("fetch " + cid, s, c);
    const std::filesystem::path dir =
        IsSweep(id) ? std::filesystem::path(a.Get("out")) / cid : std::filesystem::path(a.Get("out"));
    for (const v1::Artifact& art : r.artifacts()) {
      if (!names.empty() && std::find(names.begin(), names.end(), art.name()) == names.end())
        continue;
      if (int rc = DownloadOne(c, cid, art, dir); rc != kOk) return rc;
      ++files;
      bytes += art.size_bytes();
    }
  }
  std::printf("fetched %d files (%.1f MB) of %zu cases into %s\n", files, bytes / 1e6,
              case_ids.size(), a.Get("out").c_str());
  return kOk;
}

int Cancel(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "cancel", kCancelUsage, {}, {}, 1, &a, &c); rc >= 0) return rc;
  v1::CancelRequest req;
  req.set_id(a.positional()[0]);
  v1::CancelResponse resp;
  const grpc::Status s = c.jobs->Cancel(c.Context().get(), req, &resp);
  if (!s.ok()) return RpcError("cancel " + req.id(), s, c);
  std::printf("%s: %d cases cancelled or stopping\n", req.id().c_str(), resp.cancelled());
  return kOk;
}

int Health(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Begin(argv, "health", kHealthUsage, {}, {}, 0, &a, &c); rc >= 0) return rc;
  auto stub = grpc::health::v1::Health::NewStub(c.channel);
  grpc::health::v1::HealthCheckRequest req;
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status s = stub->Check(c.Context(5).get(), req, &resp);
  if (!s.ok()) return RpcError("health", s, c);
  std::printf("%s\n", grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status()).c_str());
  return resp.status() == grpc::health::v1::HealthCheckResponse::SERVING ? kOk : kJobFailed;
}

}  // namespace dem::cli
