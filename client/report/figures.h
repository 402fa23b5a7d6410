// The report's figures, each an inline <svg> built from what the API returns (DESIGN §4; the
// paper's Figs. 9-25 in spirit). Quantities and units on every axis.
#ifndef DEMSVC_CLIENT_REPORT_FIGURES_H_
#define DEMSVC_CLIENT_REPORT_FIGURES_H_

#include <string>
#include <vector>

#include "dem/v1/job.pb.h"
#include "dem/v1/job_service.pb.h"

namespace dem::report {

// Cumulative mass on the base plate against time, fine and coarse, with the divergence time.
std::string MassFigure(const v1::CaseResult& c);
// Mean kinetic energy per particle against time (fine/coarse, translational/rotational).
std::string EnergyFigure(const v1::CaseResult& c);
// Mean |normal force| per contact against time, per pair type.
std::string ContactForceFigure(const v1::CaseResult& c);
// Volume per band from the toe, fine and coarse, with L_c.
std::string BandsFigure(const v1::CaseResult& c);
// Plan view: the outlines of the given cases on the base plate, the toe line and the chute.
std::string OutlineFigure(const std::vector<const v1::CaseResult*>& cases, const std::string& title);
// PDFs of the normal-force components from a case's force_pdf.csv (pair type `pair`); "" when
// the file has no contacts of that type.
std::string ForcePdfFigure(const std::string& force_pdf_csv, const std::string& pair,
                           const std::string& title);
// A scalar's group means against stone content (one series per slope) or against slope, each
// point with an error bar of the replicates' standard deviation (none for one replicate), and
// the paper's values beside them as hollow markers where it gives any (PaperValue).
std::string ScalarFigure(const v1::SweepStats& st, const std::string& scalar,
                         const std::string& label, bool against_stone);
// The static accumulation angle against stone content per slope with the fitted quadratics,
// error bars as above and the paper's Table 2 (mean of its two flanks) as hollow markers.
std::string AngleFitFigure(const v1::SweepStats& st);
// The paper's value of a scalar at (slope, stone content): Table 2's angles
// (angle_pos_x_deg, angle_neg_x_deg, angle_mean_deg as the mean of the flanks); NaN otherwise.
double PaperValue(const std::string& scalar, double slope_deg, double stone_pct);

}  // namespace dem::report

#endif  // DEMSVC_CLIENT_REPORT_FIGURES_H_
