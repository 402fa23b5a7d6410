#include "worker/analysis/force_pdf.h"

#include <algorithm>
#include <cmath>

namespace dem::analysis {

Pdf MakePdf(const std::vector<double>& values, int bins) {
  Pdf p;
  p.samples = static_cast<long>(values.size());
  if (values.empty() || bins < 1) return p;
  double vmax = 0, sum = 0;
  for (double v : values) {
    vmax = std::max(vmax, std::abs(v));
    sum += std::abs(v);
  }
  p.mean = sum / values.size();
  if (vmax == 0) vmax = 1e-300;
  p.bin_width = vmax / bins;
  p.centers.resize(bins);
  p.density.assign(bins, 0.0);
  for (int k = 0; k < bins; ++k) p.centers[k] = (k + 0.5) * p.bin_width;
  for (double v : values) {
    const int k = std::min(bins - 1, static_cast<int>(std::abs(v) / p.bin_width));
    p.density[k] += 1.0;
  }
  for (double& d : p.density) d /= p.samples * p.bin_width;
  return p;
}

}  // namespace dem::analysis
