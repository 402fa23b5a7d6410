#include "worker/analysis/repose.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "model/text.h"
#include "worker/analysis/fit.h"

namespace dem::analysis {

Result<ReposeResult> FitRepose(const std::vector<HeapBody>& bodies, const ReposeOptions& o) {
  if (bodies.size() < 10)
    return Status::InvalidArgument("a heap of " + std::to_string(bodies.size()) +
                                   " bodies: at least 10 are needed");
  if (!(o.flank_lo >= 0 && o.flank_lo < o.flank_hi && o.flank_hi <= 1))
    return Status::InvalidArgument("the flank's bounds must satisfy 0 <= lo < hi <= 1");
  ReposeResult r;
  double m = 0, mx = 0, my = 0, d = 0;
  r.floor_z = INFINITY;
  for (const HeapBody& b : bodies) {
    m += b.mass;
    mx += b.mass * b.x;
    my += b.mass * b.y;
    d += 2 * b.radius;
    r.floor_z = std::min(r.floor_z, b.z - b.radius);
  }
  r.cx = o.center_given ? o.cx : mx / m;
  r.cy = o.center_given ? o.cy : my / m;
  r.bin_width = o.bin_width > 0 ? o.bin_width : d / static_cast<double>(bodies.size());
  double rho_max = 0;
  for (const HeapBody& b : bodies) rho_max = std::max(rho_max, std::hypot(b.x - r.cx, b.y - r.cy));
  // In double first: a body 1e20 m away made the cast undefined (and the bins too few).
  if (!(rho_max / r.bin_width < 1e6) || !std::isfinite(r.floor_z))
    return Status::InvalidArgument("more than 1e6 radial bins of " + ShortNumber(r.bin_width) +
                                   " m out to " + ShortNumber(rho_max) +
                                   " m (a body far from the heap, or a bin too narrow)");
  const size_t nbins = static_cast<size_t>(rho_max / r.bin_width) + 1;
  std::vector<double> top(nbins, -INFINITY);
  for (const HeapBody& b : bodies) {
    const size_t k = std::min(
        nbins - 1, static_cast<size_t>(std::hypot(b.x - r.cx, b.y - r.cy) / r.bin_width));
    top[k] = std::max(top[k], b.z + b.radius - r.floor_z);
  }
  r.apex_height = top[0];
  std::vector<double> x, y;
  for (size_t k = 0; k < nbins; ++k) {
    if (!std::isfinite(top[k])) continue;
    const double rho = (static_cast<double>(k) + 0.5) * r.bin_width;
    r.rho.push_back(rho);
    r.height.push_back(top[k]);
    if (top[k] >= o.flank_lo * r.apex_height && top[k] <= o.flank_hi * r.apex_height) {
      x.push_back(rho);
      y.push_back(top[k]);
    }
  }
  r.flank_bins = static_cast<int>(x.size());
  if (x.size() < 3)
    return Status::InvalidArgument(
        "the flank (heights between " + ShortNumber(o.flank_lo) + " and " +
        ShortNumber(o.flank_hi) + " of the apex's " + ShortNumber(r.apex_height) + " m) has " +
        std::to_string(x.size()) + " bins of " + ShortNumber(r.bin_width) +
        " m; at least 3 are needed (a narrower bin or a bigger heap)");
  const PolyFit fit = FitPolynomial(x, y, 1);
  if (!fit.ok) return Status::InvalidArgument("the flank's line is undetermined");
  r.c0 = fit.coeffs[0];
  r.c1 = fit.coeffs[1];
  r.r2 = fit.r2;
  r.angle_deg = std::atan(-r.c1) * 180.0 / 3.14159265358979323846;
  return r;
}

}  // namespace dem::analysis
