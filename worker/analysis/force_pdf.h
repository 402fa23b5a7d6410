// Probability density of contact-force magnitudes (the paper's Fig. 25: PDFs of the normal
// force components). Linear bins from 0 to the largest value; the density integrates to 1.
#ifndef DEMSVC_WORKER_ANALYSIS_FORCE_PDF_H_
#define DEMSVC_WORKER_ANALYSIS_FORCE_PDF_H_

#include <vector>

namespace dem::analysis {

struct Pdf {
  double bin_width = 0;          // N
  std::vector<double> centers;   // N
  std::vector<double> density;   // 1/N
  long samples = 0;
  double mean = 0;               // N
};

// Absolute values of `values` binned into `bins` equal bins over [0, max |v|].
Pdf MakePdf(const std::vector<double>& values, int bins);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_FORCE_PDF_H_
