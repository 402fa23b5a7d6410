#include "worker/engine/wall_search.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "worker/engine/clamped_floor.h"

namespace dem {
namespace {

// Brute force is cheaper than a grid for a handful of primitives (boxes, the flume's plates).
constexpr size_t kGridThreshold = 16;

inline uint64_t CellKey(int64_t x, int64_t y, int64_t z) {
  const uint64_t m = (1u << 21) - 1;
  return (static_cast<uint64_t>(x) & m) | ((static_cast<uint64_t>(y) & m) << 21) |
         ((static_cast<uint64_t>(z) & m) << 42);
}

// Wall-grid indices within +-2^40 (the grid's cells are within the walls' reach, far inside).
inline int64_t GridIndex(double v) { return ClampedFloor<int64_t>(v, 1099511627776.0); }

bool Near(const WallPrimitive& p, Vec3 off, Vec3 x, double reach) {
  if (p.kind == PrimitiveKind::kPlane) return Dot(x - (p.a + off), p.n) < reach;
  TriangleFeature f;
  return Norm2(x - ClosestPoint(p, off, x, &f)) < reach * reach;
}

// The distance from x to the primitive (a plane's signed: negative behind it).
double Distance(const WallPrimitive& p, Vec3 off, Vec3 x) {
  if (p.kind == PrimitiveKind::kPlane) return Dot(x - (p.a + off), p.n);
  TriangleFeature f;
  return Norm(x - ClosestPoint(p, off, x, &f));
}

void Bounds(const WallPrimitive& p, Vec3 off, Vec3* lo, Vec3* hi) {
  Vec3 pts[4];
  int n = 0;
  if (p.kind == PrimitiveKind::kRectangle) {
    const Vec3 c = p.a + off;
    pts[n++] = c + p.b + p.c;
    pts[n++] = c + p.b - p.c;
    pts[n++] = c - p.b + p.c;
    pts[n++] = c - p.b - p.c;
  } else {
    pts[n++] = p.a + off;
    pts[n++] = p.b + off;
    pts[n++] = p.c + off;
  }
  *lo = *hi = pts[0];
  for (int k = 1; k < n; ++k) {
    lo->x = std::min(lo->x, pts[k].x);
    lo->y = std::min(lo->y, pts[k].y);
    lo->z = std::min(lo->z, pts[k].z);
    hi->x = std::max(hi->x, pts[k].x);
    hi->y = std::max(hi->y, pts[k].y);
    hi->z = std::max(hi->z, pts[k].z);
  }
}

}  // namespace

void BuildWallList(const std::vector<Vec3>& x, const std::vector<double>& r, double skin,
                   const std::vector<WallPrimitive>& prims, const std::vector<Vec3>& wall_offset,
                   const std::vector<uint8_t>& wall_active, int threads, bool with_rolling,
                   const NeighborList& old, NeighborList* out, WallGridCache* cache,
                   double gap_reach, std::vector<double>* gap) {
  const int n = static_cast<int>(x.size());
  double r_max = 0;
  for (double v : r) r_max = std::max(r_max, v);
  // How far beyond a surface primitives are looked for: the skin, or the gaps' reach.
  gap_reach = std::max(gap_reach, skin);
  const double reach_max = r_max + (gap != nullptr ? gap_reach : skin);
  if (gap != nullptr) gap->resize(n);
  WallGridCache local;
  WallGridCache& c = cache != nullptr ? *cache : local;
  bool same_offsets = c.wall_offset.size() == wall_offset.size();
  for (size_t w = 0; same_offsets && w < wall_offset.size(); ++w)
    same_offsets = c.wall_offset[w].x == wall_offset[w].x && c.wall_offset[w].y == wall_offset[w].y &&
                   c.wall_offset[w].z == wall_offset[w].z;
  const bool reuse = c.valid && c.num_prims == prims.size() && c.reach_max == reach_max &&
                     same_offsets && c.wall_active == wall_active;
  if (!reuse) {
    c = WallGridCache{};
    c.num_prims = prims.size();
    c.reach_max = reach_max;
    c.wall_offset = wall_offset;
    c.wall_active = wall_active;
    for (size_t p = 0; p < prims.size(); ++p) {
      if (!wall_active[prims[p].wall]) continue;
      if (prims[p].kind == PrimitiveKind::kPlane) {
        c.always.push_back(static_cast<int>(p));
      } else {
        c.finite.push_back(static_cast<int>(p));
      }
    }
    c.use_grid = c.finite.size() > kGridThreshold;
    if (!c.use_grid) c.always.insert(c.always.end(), c.finite.begin(), c.finite.end());
    std::sort(c.always.begin(), c.always.end());
  }
  const std::vector<int>& always = c.always;
  const std::vector<int>& finite = c.finite;
  const bool use_grid = c.use_grid;
  // Each tested-by-all finite primitive's bounding box grown by the largest reach: a sphere
  // outside it cannot be within reach, and six comparisons are far cheaper than the closest
  // point (the flume's box walls, chute and plate were 25 % of a rebuild of 452k spheres).
  struct Tested {
    int p;
    bool bounded;
    Vec3 lo, hi;
  };
  std::vector<Tested> tested;
  for (int p : always) {
    Tested t{p, prims[p].kind != PrimitiveKind::kPlane, {}, {}};
    if (t.bounded) {
      Bounds(prims[p], wall_offset[prims[p].wall], &t.lo, &t.hi);
      t.lo = t.lo - Vec3{reach_max, reach_max, reach_max};
      t.hi = t.hi + Vec3{reach_max, reach_max, reach_max};
    }
    tested.push_back(t);
  }

  // Grid: a primitive goes into every cell whose centre is within reach_max + half a cell
  // diagonal of it, so a sphere in that cell within reach of the primitive always finds it.
  const double h = std::max(2.0 * reach_max, 1e-9);
  const double inv_h = 1.0 / h;
  std::unordered_map<uint64_t, std::vector<int>>& grid = c.grid;
  if (use_grid && !reuse) {
    const double pad = reach_max + 0.5 * std::sqrt(3.0) * h;
    for (int p : finite) {
      const Vec3 off = wall_offset[prims[p].wall];
      Vec3 lo, hi;
      Bounds(prims[p], off, &lo, &hi);
      const int64_t x0 = GridIndex((lo.x - pad) * inv_h), x1 = GridIndex((hi.x + pad) * inv_h);
      const int64_t y0 = GridIndex((lo.y - pad) * inv_h), y1 = GridIndex((hi.y + pad) * inv_h);
      const int64_t z0 = GridIndex((lo.z - pad) * inv_h), z1 = GridIndex((hi.z + pad) * inv_h);
      for (int64_t cz = z0; cz <= z1; ++cz)
        for (int64_t cy = y0; cy <= y1; ++cy)
          for (int64_t cx = x0; cx <= x1; ++cx) {
            const Vec3 centre{(cx + 0.5) * h, (cy + 0.5) * h, (cz + 0.5) * h};
            if (Near(prims[p], off, centre, pad)) grid[CellKey(cx, cy, cz)].push_back(p);
          }
    }
  }

  std::vector<std::vector<int>> part(threads);
  std::vector<int> counts(n, 0);
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
    const int i0 = static_cast<int>(static_cast<long>(n) * tid / nt);
    const int i1 = static_cast<int>(static_cast<long>(n) * (tid + 1) / nt);
    std::vector<int>& mine = part[tid];
    std::vector<int> row;
    for (int i = i0; i < i1; ++i) {
      row.clear();
      const double reach = r[i] + skin;
      const Vec3 xi = x[i];
      // Listed within reach; the gap is the least distance beyond it (outside a tested box,
      // or in no cell of the primitive, a primitive is farther than reach_max from x).
      double gi = gap_reach;
      // Beyond this a primitive is neither listed nor nearer than the gap's cap; a finite one
      // is at least as far as its plane, whose distance costs a dot product (the closest point
      // on the flume's tilted rectangles, whose boxes hold most of the fill, was most of the
      // search). The slack covers the two distances' rounding.
      const double cutoff = r[i] + (gap == nullptr ? skin : gap_reach);
      const double slack =
          1e-15 + 1e-12 * (std::abs(xi.x) + std::abs(xi.y) + std::abs(xi.z) + cutoff);
      auto consider = [&](int p) {
        const WallPrimitive& pr = prims[p];
        if (pr.kind != PrimitiveKind::kPlane &&
            std::abs(Dot(xi - (pr.a + wall_offset[pr.wall]), pr.n)) >= cutoff + slack)
          return;
        if (gap == nullptr) {
          if (Near(prims[p], wall_offset[prims[p].wall], xi, reach)) row.push_back(p);
          return;
        }
        const double d = Distance(prims[p], wall_offset[prims[p].wall], xi);
        if (d < reach) {
          row.push_back(p);
        } else {
          gi = std::min(gi, d - r[i]);
        }
      };
      for (const Tested& t : tested) {
        if (t.bounded && ((xi.x < t.lo.x) | (xi.x > t.hi.x) | (xi.y < t.lo.y) | (xi.y > t.hi.y) |
                          (xi.z < t.lo.z) | (xi.z > t.hi.z)))
          continue;
        consider(t.p);
      }
      if (use_grid) {
        const auto it = grid.find(
            CellKey(GridIndex(x[i].x * inv_h), GridIndex(x[i].y * inv_h), GridIndex(x[i].z * inv_h)));
        if (it != grid.end())
          for (int p : it->second) consider(p);
        std::sort(row.begin(), row.end());
      }
      if (gap != nullptr) (*gap)[i] = gi;
      counts[i] = static_cast<int>(row.size());
      mine.insert(mine.end(), row.begin(), row.end());
    }
  }
  c.valid = true;
  AssembleList(part, counts, with_rolling, old, out);
}

}  // namespace dem
