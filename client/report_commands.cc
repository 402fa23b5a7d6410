// demctl report and demctl plot.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "client/cli.h"
#include "client/commands.h"
#include "client/report/figures.h"
#include "client/report/report.h"

namespace dem::cli {

const char kReportUsage[] =
    "usage: demctl report SWEEP_ID --out DIR\n"
    "\n"
    "Writes DIR/report.html: one self-contained page (inline SVG, no network needed) with\n"
    "the deposit table (replicate mean +- std), runout, width, thickness and area against\n"
    "stone content and slope, the static angle with its quadratic fits and R^2, the trend\n"
    "table, plan views of the outlines, per case the mass arrival, bands with L_c, energies,\n"
    "contact forces and force PDFs, and the specification, seed and engine of every case.\n"
    "A scene sweep (demctl submit-scene --vary): every scalar's replicate mean +- std per\n"
    "group, each against the numeric varied fields, the cases and the scene.\n"
    "\n"
    "connection: --server, --token, --tls-ca (or DEMCTL_SERVER, DEMCTL_TOKEN, DEMCTL_TLS_CA)\n";

const char kPlotUsage[] =
    "usage: demctl plot CASE_ID --what outline|mass|energy|bands|forces|pdf --out FILE.svg\n"
    "\n"
    "One figure of a finished case as an SVG file: its outline on the base plate, the mass\n"
    "on the plate over time (fine/coarse, divergence time), the mean kinetic energies, the\n"
    "volume per band with L_c, the mean normal contact forces, or the normal-force PDFs.\n"
    "\n"
    "connection: --server, --token, --tls-ca (or DEMCTL_SERVER, DEMCTL_TOKEN, DEMCTL_TLS_CA)\n";

namespace {

int Prepare(const std::vector<std::string>& argv, const char* name, const char* usage,
            const std::vector<std::string>& known, Args* a, Connection* c) {
  *a = Args(argv, {});
  if (a->Has("help")) return std::fputs(usage, stdout), kOk;
  if (!a->error().empty()) return UsageError(name, a->error(), usage);
  if (std::string u = UnknownFlag(*a, known); !u.empty())
    return UsageError(name, "unknown option " + u, usage);
  if (a->positional().size() != 1) return UsageError(name, "expects one ID", usage);
  if (!a->Has("out")) return UsageError(name, "--out is required", usage);
  if (std::string e = Connect(*a, c); !e.empty()) return UsageError(name, e, usage);
  return -1;
}

// The artifact's bytes, or "" when the case has none of that name.
std::string Download(const Connection& c, const std::string& case_id, const std::string& name) {
  auto ctx = c.Context(120);
  v1::DownloadArtifactRequest req;
  req.set_case_id(case_id);
  req.set_name(name);
  auto reader = c.jobs->DownloadArtifact(ctx.get(), req);
  v1::ArtifactChunk chunk;
  std::string out;
  while (reader->Read(&chunk)) out += chunk.data();
  return reader->Finish().ok() ? out : std::string();
}

bool WriteFile(const std::string& path, const std::string& text) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  std::ofstream out(path, std::ios::binary);
  out << text;
  return static_cast<bool>(out);
}

std::string NowIso() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

}  // namespace

int Report(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Prepare(argv, "report", kReportUsage, {"out"}, &a, &c); rc >= 0) return rc;
  const std::string id = a.positional()[0];
  if (id.rfind("s-", 0) != 0)
    return UsageError("report", "expects a sweep id (s-N); for one case see demctl plot",
                      kReportUsage);
  report::SweepBundle b;
  b.server = c.server;
  b.generated_at = NowIso();
  v1::GetSweepRequest sreq;
  sreq.set_id(id);
  grpc::Status s = c.jobs->GetSweep(c.Context().get(), sreq, &b.sweep);
  if (!s.ok()) return RpcError("report " + id, s, c);
  v1::ListCasesRequest lreq;
  lreq.set_sweep_id(id);
  lreq.set_page_size(1000);
  while (true) {
    v1::ListCasesResponse resp;
    s = c.jobs->ListCases(c.Context().get(), lreq, &resp);
    if (!s.ok()) return RpcError("report " + id, s, c);
    for (const v1::Case& k : resp.cases()) {
      report::CaseBundle cb;
      *cb.result.mutable_case_() = k;
      if (k.state() == v1::JOB_STATE_SUCCEEDED) {
        v1::GetCaseResultRequest req;
        req.set_id(k.id());
        s = c.jobs->GetCaseResult(c.Context().get(), req, &cb.result);
        if (!s.ok()) return RpcError("report " + k.id(), s, c);
        if (k.spec().replicate() == 0 && !k.spec().has_scene())
          cb.force_pdf_csv = Download(c, k.id(), "force_pdf.csv");
      }
      b.cases.push_back(std::move(cb));
    }
    if (resp.next_page_token().empty()) break;
    lreq.set_page_token(resp.next_page_token());
  }
  v1::GetSweepStatsRequest streq;
  streq.set_id(id);
  s = c.jobs->GetSweepStats(c.Context().get(), streq, &b.stats);
  if (!s.ok()) return RpcError("report " + id, s, c);
  const std::string path = (std::filesystem::path(a.Get("out")) / "report.html").string();
  if (!WriteFile(path, report::SweepReportHtml(b))) {
    std::fprintf(stderr, "demctl: report: cannot write %s\n", path.c_str());
    return kError;
  }
  std::printf("wrote %s (%zu cases, %d with results)\n", path.c_str(), b.cases.size(),
              b.stats.cases_used());
  return kOk;
}

int Plot(const std::vector<std::string>& argv) {
  Args a({}, {});
  Connection c;
  if (int rc = Prepare(argv, "plot", kPlotUsage, {"out", "what"}, &a, &c); rc >= 0) return rc;
  const std::string id = a.positional()[0], what = a.Get("what");
  const std::vector<std::string> kinds = {"outline", "mass", "energy", "bands", "forces", "pdf"};
  if (std::find(kinds.begin(), kinds.end(), what) == kinds.end())
    return UsageError("plot", "--what must be outline, mass, energy, bands, forces or pdf",
                      kPlotUsage);
  v1::GetCaseResultRequest req;
  req.set_id(id);
  v1::CaseResult r;
  const grpc::Status s = c.jobs->GetCaseResult(c.Context().get(), req, &r);
  if (!s.ok()) return RpcError("plot " + id, s, c);
  if (r.case_().spec().has_scene()) {
    std::fprintf(stderr,
                 "demctl: plot: %s is a scene case; these figures are the flume's. Its files "
                 "(timeseries.csv, snapshots.pvd for ParaView, ...): demctl fetch %s --out DIR\n",
                 id.c_str(), id.c_str());
    return kUsage;
  }
  std::string svg;
  if (what == "outline") svg = report::OutlineFigure({&r}, "Deposit outline, " + id);
  if (what == "mass") svg = report::MassFigure(r);
  if (what == "energy") svg = report::EnergyFigure(r);
  if (what == "bands") svg = report::BandsFigure(r);
  if (what == "forces") svg = report::ContactForceFigure(r);
  if (what == "pdf")
    svg = report::ForcePdfFigure(Download(c, id, "force_pdf.csv"), "ff",
                                 "Normal-force PDFs, fine-fine, " + id);
  if (!WriteFile(a.Get("out"), "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + svg + "\n")) {
    std::fprintf(stderr, "demctl: plot: cannot write %s\n", a.Get("out").c_str());
    return kError;
  }
  std::printf("wrote %s\n", a.Get("out").c_str());
  return kOk;
}

}  // namespace dem::cli
