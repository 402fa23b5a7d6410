// What the paper (Cheng, Han and Su 2020, Acta Phys. Sin. 69) gives as numbers, for the sweep
// report to set beside ours: Table 2's static accumulation angles.
#ifndef DEMSVC_CLIENT_REPORT_PAPER_H_
#define DEMSVC_CLIENT_REPORT_PAPER_H_

#include <span>

namespace dem::report {

struct PaperAngle {
  double slope_deg, stone_pct;
  double pos_x_deg, neg_x_deg;  // Table 2's +X and -X columns
  // The mean of the two flanks. Table 2's own mean column is not used: at 65° it is about
  // half the flanks' (2.23 beside 4.17 and 4.28) and at 30°/30 % above both (13.40).
  double mean_deg() const { return 0.5 * (pos_x_deg + neg_x_deg); }
};

// Table 2: slopes 30, 45, 65° x stone contents 0, 30, 50, 70 %.
std::span<const PaperAngle> PaperTable2();
// The row at (slope, stone content), or nullptr.
const PaperAngle* FindPaperAngle(double slope_deg, double stone_pct);

}  // namespace dem::report

#endif  // DEMSVC_CLIENT_REPORT_PAPER_H_
