// Least-squares fits used by the deposit analysis (flank lines, eq. 19) and the sweep
// statistics (quadratic trends, eqs. 20-21).
#ifndef DEMSVC_WORKER_ANALYSIS_FIT_H_
#define DEMSVC_WORKER_ANALYSIS_FIT_H_

#include <vector>

namespace dem::analysis {

// y = c0 + c1 x (+ c2 x^2). r2 = 1 - SS_res / SS_tot (1 when the data are exact, NaN when
// fewer points than coefficients or all y equal). ok is false when the fit is undetermined.
struct PolyFit {
  bool ok = false;
  std::vector<double> coeffs;  // c0, c1[, c2]
  double r2 = 0;
  int points = 0;
  double operator()(double x) const;
};

// Fits a polynomial of degree 1 or 2 (normal equations solved in double with the x values
// centred, which is ample for a handful of points).
PolyFit FitPolynomial(const std::vector<double>& x, const std::vector<double>& y, int degree);

// Mean and sample standard deviation (n - 1; 0 for one value, NaN for none).
struct MeanStd {
  double mean = 0, std = 0;
  int n = 0;
};
MeanStd MeanAndStd(const std::vector<double>& v);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_FIT_H_
