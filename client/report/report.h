// The sweep report: one self-contained HTML file (inline SVG and CSS, nothing fetched) with the
// deposit table, the paper's figures, plan views, the trend table and everything needed to
// reproduce each case.
#ifndef DEMSVC_CLIENT_REPORT_REPORT_H_
#define DEMSVC_CLIENT_REPORT_REPORT_H_

#include <string>
#include <vector>

#include "dem/v1/job.pb.h"
#include "dem/v1/job_service.pb.h"

namespace dem::report {

struct CaseBundle {
  v1::CaseResult result;      // case, result, artifacts (empty result if it did not succeed)
  std::string force_pdf_csv;  // the case's force_pdf.csv ("" if none)
};

struct SweepBundle {
  v1::Sweep sweep;
  std::vector<CaseBundle> cases;
  v1::SweepStats stats;
  std::string server;        // where it came from
  std::string generated_at;  // ISO 8601
};

// The paper's report for a flume sweep; for a scene sweep, SceneSweepReportHtml.
std::string SweepReportHtml(const SweepBundle& b);
// A scene sweep: every scalar's replicate mean ± std per group, each scalar that differs
// between groups against each numeric varied field (error bars), the cases with their values,
// the scene and its files' digests.
std::string SceneSweepReportHtml(const SweepBundle& b);

}  // namespace dem::report

#endif  // DEMSVC_CLIENT_REPORT_REPORT_H_
