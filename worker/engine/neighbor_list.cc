#include "worker/engine/neighbor_list.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace dem {
namespace {

struct Cell {
  int x, y, z;
  bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
};

inline uint32_t HashCell(int x, int y, int z, uint32_t mask) {
  const uint32_t h = static_cast<uint32_t>(x) * 73856093u ^ static_cast<uint32_t>(y) * 19349663u ^
                     static_cast<uint32_t>(z) * 83492791u;
  return (h ^ (h >> 13)) & mask;
}

// One size level: its spheres binned into a hashed grid (counting sort, ascending index).
struct Level {
  double r_max = 0, cell = 0, inv_cell = 0;
  uint32_t mask = 0;
  std::vector<int> members;       // sphere indices
  std::vector<Cell> member_cell;  // parallel to items
  std::vector<int> bucket_start;  // size mask + 2
  std::vector<int> items;         // sphere indices sorted by bucket
  std::vector<Cell> item_cell;

  Cell CellOf(Vec3 p) const {
    return {static_cast<int>(std::floor(p.x * inv_cell)),
            static_cast<int>(std::floor(p.y * inv_cell)),
            static_cast<int>(std::floor(p.z * inv_cell))};
  }
  void Bin(const std::vector<Vec3>& x) {
    uint32_t nb = 1;
    while (nb < 2 * members.size() + 16) nb <<= 1;
    mask = nb - 1;
    bucket_start.assign(nb + 1, 0);
    std::vector<uint32_t> key(members.size());
    member_cell.resize(members.size());
    for (size_t k = 0; k < members.size(); ++k) {
      const Cell cc = CellOf(x[members[k]]);
      member_cell[k] = cc;
      key[k] = HashCell(cc.x, cc.y, cc.z, mask);
      ++bucket_start[key[k] + 1];
    }
    for (uint32_t b = 0; b < nb; ++b) bucket_start[b + 1] += bucket_start[b];
    std::vector<int> fill(bucket_start.begin(), bucket_start.end() - 1);
    items.resize(members.size());
    item_cell.resize(members.size());
    for (size_t k = 0; k < members.size(); ++k) {
      const int pos = fill[key[k]]++;
      items[pos] = members[k];
      item_cell[pos] = member_cell[k];
    }
  }
};

}  // namespace

void InitHistory(bool with_rolling, int threads, const NeighborList& old, NeighborList* out) {
  out->hist.assign(out->other.size(), ContactHistory{});
  out->active.assign(out->other.size(), 0);
  out->rolling.assign(with_rolling ? out->other.size() : 0, Vec3{});
  const bool copy_rolling = with_rolling && old.rolling.size() == old.size();
  const size_t owners = out->start.size() - 1;
  if (old.start.size() != owners + 1 || old.size() == 0) return;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long i = 0; i < static_cast<long>(owners); ++i) {
    const int o0 = old.start[i], o1 = old.start[i + 1];
    if (o0 == o1) continue;
    for (int k = out->start[i]; k < out->start[i + 1]; ++k) {
      const int j = out->other[k];
      for (int m = o0; m < o1; ++m) {
        if (old.other[m] == j) {
          if (old.active[m]) {
            out->hist[k] = old.hist[m];
            out->active[k] = 1;
            if (copy_rolling) out->rolling[k] = old.rolling[m];
          }
          break;
        }
      }
    }
  }
}

void BuildSphereList(const std::vector<Vec3>& x, const std::vector<double>& r,
                     const std::vector<int>& clump, double skin, int threads, bool with_rolling,
                     const NeighborList& old, NeighborList* out) {
  const int n = static_cast<int>(x.size());
  // Size levels: sort radii, start a new level when r exceeds twice the level's smallest.
  std::vector<double> radii(r.begin(), r.end());
  std::sort(radii.begin(), radii.end());
  radii.erase(std::unique(radii.begin(), radii.end()), radii.end());
  std::vector<double> level_min;
  for (double v : radii)
    if (level_min.empty() || v > 2.0 * level_min.back()) level_min.push_back(v);
  const int nl = static_cast<int>(level_min.size());
  std::vector<int> level_of(n, 0);
  std::vector<Level> levels(nl);
  for (int i = 0; i < n; ++i) {
    const int l =
        static_cast<int>(std::upper_bound(level_min.begin(), level_min.end(), r[i]) -
                         level_min.begin()) - 1;
    level_of[i] = l;
    levels[l].members.push_back(i);
    levels[l].r_max = std::max(levels[l].r_max, r[i]);
  }
  for (Level& lv : levels) {
    lv.cell = 2.0 * lv.r_max + skin;
    lv.inv_cell = 1.0 / lv.cell;
    lv.Bin(x);
  }

  // Each thread builds the rows of a contiguous range of owners; rows are then concatenated.
  std::vector<std::vector<int>> part_other(threads);
  std::vector<int> counts(n, 0);
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    const int i0 = static_cast<int>(static_cast<long>(n) * tid / nt);
    const int i1 = static_cast<int>(static_cast<long>(n) * (tid + 1) / nt);
    std::vector<int>& mine = part_other[tid];
    std::vector<int> row;
    for (int i = i0; i < i1; ++i) {
      row.clear();
      const Vec3 xi = x[i];
      const int li = level_of[i];
      for (int m = 0; m <= li; ++m) {
        const Level& lv = levels[m];
        const double reach = r[i] + lv.r_max + skin;
        const Cell lo = lv.CellOf({xi.x - reach, xi.y - reach, xi.z - reach});
        const Cell hi = lv.CellOf({xi.x + reach, xi.y + reach, xi.z + reach});
        for (int cz = lo.z; cz <= hi.z; ++cz)
          for (int cy = lo.y; cy <= hi.y; ++cy)
            for (int cx = lo.x; cx <= hi.x; ++cx) {
              const uint32_t b = HashCell(cx, cy, cz, lv.mask);
              const Cell want{cx, cy, cz};
              for (int p = lv.bucket_start[b]; p < lv.bucket_start[b + 1]; ++p) {
                const int j = lv.items[p];
                if (m == li && j <= i) continue;
                if (!(lv.item_cell[p] == want)) continue;
                if (clump[i] >= 0 && clump[i] == clump[j]) continue;
                const Vec3 d = xi - x[j];
                const double cut = r[i] + r[j] + skin;
                if (Norm2(d) < cut * cut) row.push_back(j);
              }
            }
      }
      std::sort(row.begin(), row.end());
      counts[i] = static_cast<int>(row.size());
      mine.insert(mine.end(), row.begin(), row.end());
    }
  }
  AssembleList(part_other, counts, with_rolling, old, out);
}

void AssembleList(const std::vector<std::vector<int>>& parts, const std::vector<int>& counts,
                  bool with_rolling, const NeighborList& old, NeighborList* out) {
  const size_t n = counts.size();
  out->start.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) out->start[i + 1] = out->start[i] + counts[i];
  out->other.clear();
  out->other.reserve(out->start[n]);
  for (const auto& p : parts) out->other.insert(out->other.end(), p.begin(), p.end());
  InitHistory(with_rolling, std::max<int>(1, static_cast<int>(parts.size())), old, out);
}

}  // namespace dem
