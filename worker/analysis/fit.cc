#include "worker/analysis/fit.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace dem::analysis {

double PolyFit::operator()(double x) const {
  double y = 0, p = 1;
  for (double c : coeffs) {
    y += c * p;
    p *= x;
  }
  return y;
}

PolyFit FitPolynomial(const std::vector<double>& x, const std::vector<double>& y, int degree) {
  PolyFit f;
  const int n = static_cast<int>(std::min(x.size(), y.size()));
  const int m = degree + 1;
  f.points = n;
  f.r2 = std::numeric_limits<double>::quiet_NaN();
  if (degree < 1 || degree > 2 || n < m) return f;
  double xm = 0;
  for (int i = 0; i < n; ++i) xm += x[i];
  xm /= n;
  // Solve in the centred variable u = x - xm, then expand back to powers of x.
  Eigen::MatrixXd a(n, m);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double u = x[i] - xm;
    a(i, 0) = 1;
    a(i, 1) = u;
    if (m == 3) a(i, 2) = u * u;
    b(i) = y[i];
  }
  const Eigen::MatrixXd ata = a.transpose() * a;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(ata);
  if (lu.rank() < m) return f;
  const Eigen::VectorXd cu = lu.solve(a.transpose() * b);
  f.coeffs.assign(m, 0.0);
  if (m == 2) {
    f.coeffs[0] = cu(0) - cu(1) * xm;
    f.coeffs[1] = cu(1);
  } else {
    f.coeffs[0] = cu(0) - cu(1) * xm + cu(2) * xm * xm;
    f.coeffs[1] = cu(1) - 2 * cu(2) * xm;
    f.coeffs[2] = cu(2);
  }
  double ym = 0;
  for (int i = 0; i < n; ++i) ym += y[i];
  ym /= n;
  double ss_tot = 0, ss_res = 0;
  for (int i = 0; i < n; ++i) {
    const double r = y[i] - (a.row(i) * cu)(0);
    ss_res += r * r;
    ss_tot += (y[i] - ym) * (y[i] - ym);
  }
  f.ok = true;
  f.r2 = ss_tot > 0 ? 1.0 - ss_res / ss_tot : std::numeric_limits<double>::quiet_NaN();
  return f;
}

MeanStd MeanAndStd(const std::vector<double>& v) {
  MeanStd r;
  r.n = 0;
  double sum = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      sum += x;
      ++r.n;
    }
  if (r.n == 0) {
    r.mean = r.std = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  r.mean = sum / r.n;
  double ss = 0;
  for (double x : v)
    if (std::isfinite(x)) ss += (x - r.mean) * (x - r.mean);
  r.std = r.n > 1 ? std::sqrt(ss / (r.n - 1)) : 0.0;
  return r;
}

}  // namespace dem::analysis
