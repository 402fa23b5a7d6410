#include "worker/analysis/footprint.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

namespace dem::analysis {

Footprint::Footprint(double x0, double y0, double x1, double y1, double cell)
    : x0_(x0), y0_(y0), cell_(cell) {
  nx_ = std::max(1, static_cast<int>(std::ceil((x1 - x0) / cell)));
  ny_ = std::max(1, static_cast<int>(std::ceil((y1 - y0) / cell)));
  occupied_.assign(static_cast<size_t>(nx_) * ny_, 0);
  covered_.assign(occupied_.size(), 0);
}

void Footprint::Add(const Disk& d) {
  disks_.push_back(d);
  const auto clampi = [](int v, int n) { return std::clamp(v, 0, n - 1); };
  const int ci = static_cast<int>(std::floor((d.x - x0_) / cell_));
  const int cj = static_cast<int>(std::floor((d.y - y0_) / cell_));
  if (ci < 0 || ci >= nx_ || cj < 0 || cj >= ny_) return;  // outside the grid: ignored
  occupied_[Index(ci, cj)] = 1;
  const int i0 = clampi(static_cast<int>(std::floor((d.x - d.r - x0_) / cell_)), nx_);
  const int i1 = clampi(static_cast<int>(std::floor((d.x + d.r - x0_) / cell_)), nx_);
  const int j0 = clampi(static_cast<int>(std::floor((d.y - d.r - y0_) / cell_)), ny_);
  const int j1 = clampi(static_cast<int>(std::floor((d.y + d.r - y0_) / cell_)), ny_);
  for (int j = j0; j <= j1; ++j) {
    const double sy0 = y0_ + j * cell_, sy1 = sy0 + cell_;
    const double dy = std::max({sy0 - d.y, 0.0, d.y - sy1});
    for (int i = i0; i <= i1; ++i) {
      const double sx0 = x0_ + i * cell_, sx1 = sx0 + cell_;
      const double dx = std::max({sx0 - d.x, 0.0, d.x - sx1});
      if (dx * dx + dy * dy < d.r * d.r) occupied_[Index(i, j)] = 1;
      const double cx = sx0 + 0.5 * cell_ - d.x, cy = sy0 + 0.5 * cell_ - d.y;
      if (cx * cx + cy * cy < d.r * d.r) covered_[Index(i, j)] = 1;
    }
  }
}

int Footprint::Label() {
  label_.assign(occupied_.size(), 0);
  cell_count_.assign(1, 0);
  int n = 0;
  std::vector<int> stack;
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      if (!occupied_[Index(i, j)] || label_[Index(i, j)]) continue;
      ++n;
      int count = 0;
      stack.assign(1, Index(i, j));
      label_[Index(i, j)] = n;
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        ++count;
        const int ci = c % nx_, cj = c / nx_;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int ni = ci + di, nj = cj + dj;
            if (ni < 0 || ni >= nx_ || nj < 0 || nj >= ny_) continue;
            const int q = Index(ni, nj);
            if (occupied_[q] && !label_[q]) {
              label_[q] = n;
              stack.push_back(q);
            }
          }
      }
      cell_count_.push_back(count);
    }
  // A disk's cells are connected to the cell of its centre, so that cell's label is the disk's.
  particles_.assign(n + 1, {});
  for (const Disk& d : disks_) {
    const int l = LabelAt(d.x, d.y);
    if (l > 0) particles_[l].push_back(d.particle);
  }
  for (auto& v : particles_) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return n;
}

int Footprint::LabelAt(double x, double y) const {
  const int i = static_cast<int>(std::floor((x - x0_) / cell_));
  const int j = static_cast<int>(std::floor((y - y0_) / cell_));
  if (i < 0 || i >= nx_ || j < 0 || j >= ny_ || label_.empty()) return 0;
  return label_[Index(i, j)];
}

std::vector<Point2> Footprint::Outline(int label) const {
  // Indicator of the part on a grid padded by one empty cell on every side.
  const int px = nx_ + 2, py = ny_ + 2;
  std::vector<uint8_t> f(static_cast<size_t>(px) * py, 0);
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i)
      if (label_[Index(i, j)] == label && covered_[Index(i, j)]) f[(j + 1) * px + (i + 1)] = 1;
  // Fill holes: empty cells not reachable from the border (4-connected, the complement of an
  // 8-connected set) become part of it.
  std::vector<uint8_t> outside(f.size(), 0);
  std::vector<int> stack{0};
  outside[0] = 1;
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    const int ci = c % px, cj = c / px;
    const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& d : nb) {
      const int ni = ci + d[0], nj = cj + d[1];
      if (ni < 0 || ni >= px || nj < 0 || nj >= py) continue;
      const int q = nj * px + ni;
      if (!f[q] && !outside[q]) {
        outside[q] = 1;
        stack.push_back(q);
      }
    }
  }
  for (size_t q = 0; q < f.size(); ++q) f[q] = !outside[q];

  // Marching squares over the cell centres. Edge midpoints are keyed by doubled sample
  // coordinates; corners c0..c3 = (I,J), (I+1,J), (I+1,J+1), (I,J+1); edges e0..e3 = bottom,
  // right, top, left. Saddles join the two inside corners (8-connectivity).
  static constexpr int kSegments[16][4] = {
      {-1, -1, -1, -1}, {3, 0, -1, -1}, {0, 1, -1, -1}, {3, 1, -1, -1},
      {1, 2, -1, -1},   {0, 1, 2, 3},   {0, 2, -1, -1}, {3, 2, -1, -1},
      {2, 3, -1, -1},   {0, 2, -1, -1}, {3, 0, 1, 2},   {1, 2, -1, -1},
      {1, 3, -1, -1},   {0, 1, -1, -1}, {3, 0, -1, -1}, {-1, -1, -1, -1}};
  const auto key = [](int kx, int ky) { return (static_cast<int64_t>(ky) << 32) | kx; };
  const auto edge_key = [&](int e, int I, int J) {
    switch (e) {
      case 0: return key(2 * I + 1, 2 * J);
      case 1: return key(2 * I + 2, 2 * J + 1);
      case 2: return key(2 * I + 1, 2 * J + 2);
      default: return key(2 * I, 2 * J + 1);
    }
  };
  std::unordered_map<int64_t, std::array<int64_t, 2>> adj;
  const auto link = [&](int64_t a, int64_t b) {
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, a}}) {
      auto it = adj.find(u);
      if (it == adj.end()) {
        adj[u] = {v, -1};
      } else {
        it->second[1] = v;
      }
    }
  };
  for (int J = 0; J + 1 < py; ++J)
    for (int I = 0; I + 1 < px; ++I) {
      const int code = f[J * px + I] | f[J * px + I + 1] << 1 | f[(J + 1) * px + I + 1] << 2 |
                       f[(J + 1) * px + I] << 3;
      const int* s = kSegments[code];
      for (int k = 0; k < 4 && s[k] >= 0; k += 2)
        link(edge_key(s[k], I, J), edge_key(s[k + 1], I, J));
    }
  // Walk the loops; keep the one enclosing the largest area (the outer boundary).
  std::vector<Point2> best;
  double best_area = 0;
  std::unordered_map<int64_t, bool> seen;
  for (const auto& [start, unused] : adj) {
    if (seen.count(start)) continue;
    std::vector<Point2> loop;
    int64_t prev = -1, cur = start;
    while (true) {
      seen[cur] = true;
      const int kx = static_cast<int>(cur & 0xffffffff), ky = static_cast<int>(cur >> 32);
      // Doubled padded sample coordinates -> metres (sample I sits at x0 + (I - 1/2) cell).
      loop.push_back({x0_ + (0.5 * kx - 0.5) * cell_, y0_ + (0.5 * ky - 0.5) * cell_});
      const auto& nb = adj[cur];
      const int64_t next = nb[0] != prev ? nb[0] : nb[1];
      prev = cur;
      cur = next;
      if (cur == start || cur < 0) break;
    }
    const double a = std::abs(PolygonArea(loop));
    if (a > best_area) {
      best_area = a;
      best = std::move(loop);
    }
  }
  if (PolygonArea(best) < 0) std::reverse(best.begin(), best.end());
  // Drop vertices on a straight run (collinear with both neighbours).
  std::vector<Point2> out;
  const size_t n = best.size();
  for (size_t k = 0; k < n; ++k) {
    const Point2& a = best[(k + n - 1) % n];
    const Point2& b = best[k];
    const Point2& c = best[(k + 1) % n];
    const double cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
    if (std::abs(cross) > 1e-9 * cell_ * cell_) out.push_back(b);
  }
  return out;
}

double PolygonArea(const std::vector<Point2>& p) {
  double a = 0;
  const size_t n = p.size();
  for (size_t k = 0; k < n; ++k) {
    const Point2& u = p[k];
    const Point2& v = p[(k + 1) % n];
    a += u.x * v.y - v.x * u.y;
  }
  return 0.5 * a;
}

}  // namespace dem::analysis
