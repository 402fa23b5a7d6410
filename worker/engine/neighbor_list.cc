#include "worker/engine/neighbor_list.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include "worker/engine/clamped_floor.h"
#include "worker/engine/simd_dispatch.h"

// The candidate scan in AVX-512 beside the scalar one: in the generic x86-64 GCC build
// (picked at run time) and in a GCC build for a CPU that has it.
#if defined(DEMSVC_DISPATCH_X86) || (defined(__AVX512F__) && defined(__AVX512VL__) && \
                                     defined(__AVX512DQ__) && !defined(__clang__))
#define DEMSVC_WIDE_SCAN 1
#endif

namespace dem {
namespace {

// Cell indices within +-2^30, so that the search's +-1 around a cell stays an int.
inline int CellIndex(double v) { return ClampedFloor<int>(v, 1073741824.0); }

struct Cell {
  int x, y, z;
  bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
};

// Fibonacci hashing of the cell's coordinates (21 bits each, wrapped): the top `bits` bits of
// the key times 2^64 / golden ratio. Neighbouring cells land far apart, so the linear probing
// below stays short (the earlier xor-of-products hash clustered: half the build in probes).
inline uint32_t HashCell(int x, int y, int z, int bits) {
  const uint64_t key = (static_cast<uint64_t>(static_cast<uint32_t>(x) & 0x1FFFFFu)) |
                       (static_cast<uint64_t>(static_cast<uint32_t>(y) & 0x1FFFFFu) << 21) |
                       (static_cast<uint64_t>(static_cast<uint32_t>(z) & 0x1FFFFFu) << 42);
  return static_cast<uint32_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - bits));
}

// One size level: its spheres sorted by cell (ascending index within a cell), with their
// coordinates copied in that order (structure of arrays for the search loop). Cells are
// indexed densely over the level's bounding box when that box holds at most a few cells per
// sphere (a compact pile: a run of x-neighbouring cells is then one run of items, and no
// look-up is hashed), else through a hash table of the occupied cells (a spread-out flow).
struct Level {
  double r_max = 0, cell = 0, inv_cell = 0;
  std::vector<int> members;       // sphere indices, ascending
  std::vector<int> member_cell;   // cell id of each member
  std::vector<int> cell_start;    // items of cell c: cell_start[c] .. cell_start[c + 1]
  // Dense: cell id ((z - lo.z) * ny + y - lo.y) * nx + x - lo.x.
  bool dense = false;
  Cell lo{0, 0, 0};
  int nx = 0, ny = 0, nz = 0;
  // Hashed: occupied cells by id, the table maps a cell to its id (or -1), and for each cell
  // the ids of the 13 of its forward half-shell (ForForward; -1: empty), looked up once per
  // cell rather than per sphere.
  std::vector<Cell> cells;
  int bits = 0;
  uint32_t mask = 0;
  std::vector<int> table;
  std::vector<int> forward;
  // Items: members by cell.
  std::vector<int> item_cell;     // the cell of each item
  std::vector<int> item_count;    // BuildSphereList's row length of each item
  // Each item's coordinates, radius, clump and sphere, an array each: the search reads runs
  // of items (the cells of a row), and a run's x, y, z and r go into vector lanes by plain
  // loads (ScanWide). (One 40-byte record per item, which the scalar loop read in one
  // cache line, could only be gathered.)
  std::vector<double> ix, iy, iz, ir;
  std::vector<int> iclump, isphere;
  size_t size() const { return isphere.size(); }

  Cell CellOf(Vec3 p) const {
    return {CellIndex(p.x * inv_cell), CellIndex(p.y * inv_cell), CellIndex(p.z * inv_cell)};
  }
  int Find(Cell cc) const {
    for (uint32_t h = HashCell(cc.x, cc.y, cc.z, bits);; h = (h + 1) & mask) {
      const int id = table[h];
      if (id < 0 || cells[id] == cc) return id;
    }
  }
  // Calls f(p0, p1) for runs of items that together hold every item in cells [a, b].
  template <class F>
  void ForCells(Cell a, Cell b, F&& f) const {
    if (dense) {
      a = {std::max(a.x, lo.x), std::max(a.y, lo.y), std::max(a.z, lo.z)};
      b = {std::min(b.x, lo.x + nx - 1), std::min(b.y, lo.y + ny - 1),
           std::min(b.z, lo.z + nz - 1)};
      if (a.x > b.x) return;
      for (int z = a.z; z <= b.z; ++z)
        for (int y = a.y; y <= b.y; ++y) {
          const int row = ((z - lo.z) * ny + (y - lo.y)) * nx - lo.x;
          f(cell_start[row + a.x], cell_start[row + b.x + 1]);
        }
      return;
    }
    // A range of more cells than the level occupies (a sphere of a huge radius, found by
    // tests/fuzz in a checkpoint: billions of look-ups) is covered by every item at once; the
    // candidates are tested by distance, and rows are sorted, so the list is the same.
    const double range = (static_cast<double>(b.x) - a.x + 1) * (static_cast<double>(b.y) - a.y + 1) *
                         (static_cast<double>(b.z) - a.z + 1);
    if (range > static_cast<double>(cells.size())) {
      if (!cells.empty()) f(0, cell_start[cells.size()]);
      return;
    }
    for (int z = a.z; z <= b.z; ++z)
      for (int y = a.y; y <= b.y; ++y)
        for (int x = a.x; x <= b.x; ++x) {
          const int c = Find({x, y, z});
          if (c >= 0) f(cell_start[c], cell_start[c + 1]);
        }
  }
  // Calls f(p0, p1) for runs of items that together hold every item of the 13 cells after
  // cell c in the half of the 26 around it with (dz, dy, dx) > (0, 0, 0) lexicographically:
  // each pair of neighbouring cells is visited from one of them only.
  template <class F>
  void ForForward(int c, F&& f) const {
    if (dense) {
      const Cell cc{lo.x + c % nx, lo.y + (c / nx) % ny, lo.z + c / (nx * ny)};
      ForCells({cc.x + 1, cc.y, cc.z}, {cc.x + 1, cc.y, cc.z}, f);
      ForCells({cc.x - 1, cc.y + 1, cc.z}, {cc.x + 1, cc.y + 1, cc.z}, f);
      ForCells({cc.x - 1, cc.y - 1, cc.z + 1}, {cc.x + 1, cc.y + 1, cc.z + 1}, f);
      return;
    }
    const int* a = &forward[13 * c];
    for (int q = 0; q < 13; ++q)
      if (a[q] >= 0) f(cell_start[a[q]], cell_start[a[q] + 1]);
  }

  // Scratch of Bin, kept with the level so that a build reuses the last one's memory.
  std::vector<Cell> mc;
  std::vector<int> count, fill;

  void Bin(const std::vector<Vec3>& x, const std::vector<double>& r,
           const std::vector<int>& clump, int threads) {
    const size_t nm = members.size();
    mc.resize(nm);
    Cell hi{0, 0, 0};
    // The members' cells and their box, in parallel (the counting below stays serial:
    // per-thread counts over the dense grid's 1.3M cells cost what they saved).
    if (nm > 0) lo = hi = CellOf(x[members[0]]);
    const Cell first = lo;
#pragma omp parallel num_threads(threads)
    {
      Cell tlo = first, thi = first;
#pragma omp for schedule(static) nowait
      for (long k = 0; k < static_cast<long>(nm); ++k) {
        const Cell cc = CellOf(x[members[k]]);
        mc[k] = cc;
        tlo = {std::min(tlo.x, cc.x), std::min(tlo.y, cc.y), std::min(tlo.z, cc.z)};
        thi = {std::max(thi.x, cc.x), std::max(thi.y, cc.y), std::max(thi.z, cc.z)};
      }
#pragma omp critical
      {
        lo = {std::min(lo.x, tlo.x), std::min(lo.y, tlo.y), std::min(lo.z, tlo.z)};
        hi = {std::max(hi.x, thi.x), std::max(hi.y, thi.y), std::max(hi.z, thi.z)};
      }
    }
    auto extent = [](int a, int b) { return static_cast<double>(b) - a + 1; };
    const double box = extent(lo.x, hi.x) * extent(lo.y, hi.y) * extent(lo.z, hi.z);
    dense = nm > 0 && box <= 8.0 * static_cast<double>(nm) + 4096;
    member_cell.resize(nm);
    count.clear();
    if (dense) {
      nx = hi.x - lo.x + 1;
      ny = hi.y - lo.y + 1;
      nz = hi.z - lo.z + 1;
      count.assign(static_cast<size_t>(nx) * ny * nz, 0);
#pragma omp parallel for num_threads(threads) schedule(static)
      for (long k = 0; k < static_cast<long>(nm); ++k)
        member_cell[k] = ((mc[k].z - lo.z) * ny + (mc[k].y - lo.y)) * nx + (mc[k].x - lo.x);
      for (size_t k = 0; k < nm; ++k) ++count[member_cell[k]];
    } else {
      bits = 4;
      while ((1u << bits) < 2 * nm + 16) ++bits;
      mask = (1u << bits) - 1;
      table.assign(mask + 1, -1);
      cells.clear();
      for (size_t k = 0; k < nm; ++k) {
        const Cell cc = mc[k];
        uint32_t h = HashCell(cc.x, cc.y, cc.z, bits);
        while (table[h] >= 0 && !(cells[table[h]] == cc)) h = (h + 1) & mask;
        if (table[h] < 0) {
          table[h] = static_cast<int>(cells.size());
          cells.push_back(cc);
          count.push_back(0);
        }
        member_cell[k] = table[h];
        ++count[table[h]];
      }
    }
    const size_t nc = count.size();
    cell_start.assign(nc + 1, 0);
    for (size_t c = 0; c < nc; ++c) cell_start[c + 1] = cell_start[c] + count[c];
    fill.resize(nc);
    item_cell.resize(nm);
    for (auto* v : {&ix, &iy, &iz, &ir}) v->resize(nm);
    iclump.resize(nm);
    isphere.resize(nm);
    // The scatter into item order in parallel: each thread places the members of its own run
    // of cells (runs of about equal item counts), reading every member in order, so that a
    // cell's items stay in ascending sphere order as in a serial pass (the six arrays' scatter
    // was most of a serial binning: 14 ms of a full-scale build).
#pragma omp parallel num_threads(threads)
    {
      const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
      auto cell_at = [&](int t) -> int {
        if (t >= nt) return static_cast<int>(nc);
        const int target = static_cast<int>(static_cast<long>(nm) * t / nt);
        return static_cast<int>(std::lower_bound(cell_start.begin(), cell_start.begin() + nc,
                                                 target) - cell_start.begin());
      };
      const int c0 = cell_at(tid), c1 = cell_at(tid + 1);
      for (int c = c0; c < c1; ++c) fill[c] = cell_start[c];
      for (size_t k = 0; k < nm; ++k) {
        const int c = member_cell[k];
        if (c < c0 || c >= c1) continue;
        const int pos = fill[c]++;
        const int i = members[k];
        item_cell[pos] = c;
        ix[pos] = x[i].x;
        iy[pos] = x[i].y;
        iz[pos] = x[i].z;
        ir[pos] = r[i];
        iclump[pos] = clump[i];
        isphere[pos] = i;
      }
    }
    if (dense) return;
    // The forward half-shell in ForForward's dense order: (+1, 0, 0), then y + 1 with
    // x - 1 .. x + 1, then z + 1 with y - 1 .. y + 1 and x - 1 .. x + 1.
    forward.resize(13 * nc);
    for (size_t c = 0; c < nc; ++c) {
      const Cell cc = cells[c];
      int* out = &forward[13 * c];
      int q = 0;
      out[q++] = Find({cc.x + 1, cc.y, cc.z});
      for (int dx = -1; dx <= 1; ++dx) out[q++] = Find({cc.x + dx, cc.y + 1, cc.z});
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) out[q++] = Find({cc.x + dx, cc.y + dy, cc.z + 1});
    }
  }
};

// The sphere a row is searched for.
struct Probe {
  double x, y, z, r, skin;
  int clump;  // -1: a free sphere
};

// Appends to out[m..] the spheres of items [p0, p1) of `lv` closer to `o` than o.r + r +
// skin and not of o's clump; returns the new count. out must hold m + p1 - p0 + 8 entries.
// Branch-free: whether a candidate is near is a coin toss.
inline int ScanScalar(const Level& lv, int p0, int p1, const Probe& o, int* __restrict out,
                      int m) {
  const double* __restrict x = lv.ix.data();
  const double* __restrict y = lv.iy.data();
  const double* __restrict z = lv.iz.data();
  const double* __restrict r = lv.ir.data();
  const int* __restrict cl = lv.iclump.data();
  const int* __restrict sp = lv.isphere.data();
  for (int p = p0; p < p1; ++p) {
    const double dx = o.x - x[p], dy = o.y - y[p], dz = o.z - z[p];
    const double cut = o.r + r[p] + o.skin;
    const bool same_clump = o.clump >= 0 && cl[p] == o.clump;
    out[m] = sp[p];
    m += (dx * dx + dy * dy + dz * dz < cut * cut) & !same_clump;
  }
  return m;
}

#if defined(DEMSVC_WIDE_SCAN)
#pragma GCC push_options
#pragma GCC target("avx512f,avx512vl,avx512dq")
// ScanScalar eight candidates to an instruction (AVX-512), the same list: the same IEEE
// operations in the same order (this file is built without FMA contraction), the near ones
// packed by a compress into the row. A run is mostly one iteration (a row of three fine cells
// holds about six items); the lanes past its end are masked off in the loads.
[[gnu::noinline]] int ScanWide(const Level& lv, int p0, int p1, const Probe& o,
                               int* __restrict out, int m) {
  const __m512d ox = _mm512_set1_pd(o.x), oy = _mm512_set1_pd(o.y), oz = _mm512_set1_pd(o.z);
  const __m512d orr = _mm512_set1_pd(o.r), osk = _mm512_set1_pd(o.skin);
  const __m256i oc = _mm256_set1_epi32(o.clump);
  const bool in_clump = o.clump >= 0;
  for (int p = p0; p < p1; p += 8) {
    const int left = p1 - p;
    const __mmask8 live = left >= 8 ? 0xFF : static_cast<__mmask8>((1u << left) - 1);
    const __m512d dx = _mm512_sub_pd(ox, _mm512_maskz_loadu_pd(live, lv.ix.data() + p));
    const __m512d dy = _mm512_sub_pd(oy, _mm512_maskz_loadu_pd(live, lv.iy.data() + p));
    const __m512d dz = _mm512_sub_pd(oz, _mm512_maskz_loadu_pd(live, lv.iz.data() + p));
    const __m512d cut =
        _mm512_add_pd(_mm512_add_pd(orr, _mm512_maskz_loadu_pd(live, lv.ir.data() + p)), osk);
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                     _mm512_mul_pd(dz, dz));
    __mmask8 keep = _mm512_mask_cmp_pd_mask(live, d2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
    if (in_clump)
      keep &= static_cast<__mmask8>(~_mm256_cmpeq_epi32_mask(
          _mm256_maskz_loadu_epi32(live, lv.iclump.data() + p), oc));
    const __m256i spheres = _mm256_maskz_loadu_epi32(live, lv.isphere.data() + p);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + m),
                        _mm256_maskz_compress_epi32(keep, spheres));
    m += __builtin_popcount(keep);
  }
  return m;
}
#pragma GCC pop_options
#endif

// ScanWide when `wide` (and built), else ScanScalar: the same rows.
inline int Scan(bool wide, const Level& lv, int p0, int p1, const Probe& o, int* out, int m) {
#if defined(DEMSVC_WIDE_SCAN)
  if (wide) return ScanWide(lv, p0, p1, o, out, m);
#else
  (void)wide;
#endif
  return ScanScalar(lv, p0, p1, o, out, m);
}

}  // namespace

void InitHistory(bool with_rolling, int threads, const NeighborList& old, NeighborList* out,
                 bool symmetric) {
  // Sized without clearing (`out` may hold an earlier list's memory); each row is cleared by
  // the thread that fills it.
  out->hist.resize(out->other.size());
  out->active.resize(out->other.size());
  out->rolling.resize(with_rolling ? out->other.size() : 0);
  const bool copy_rolling = with_rolling && old.rolling.size() == old.size();
  const size_t owners = out->start.size() - 1;
  const bool have_old = old.start.size() == owners + 1 && old.size() > 0;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long i = 0; i < static_cast<long>(owners); ++i) {
    for (int k = out->start[i]; k < out->start[i + 1]; ++k) {
      out->hist[k] = ContactHistory{};
      out->active[k] = 0;
      if (with_rolling) out->rolling[k] = Vec3{};
    }
    if (!have_old) continue;
    auto take = [&](int k, int m, bool flip) {
      if (!old.active[m]) return;
      out->hist[k] = old.hist[m];
      out->active[k] = 1;
      if (copy_rolling) out->rolling[k] = old.rolling[m];
      if (flip) {  // delta_t and the rolling torque are the owner's: the other end's negated
        out->hist[k].shear = -out->hist[k].shear;
        if (copy_rolling) out->rolling[k] = -out->rolling[k];
      }
    };
    // Both rows ascending (built rows are sorted, and so are SortSpheres' re-numbered ones):
    // one merge walk.
    const int o0 = old.start[i], o1 = old.start[i + 1];
    int m = o0;
    for (int k = out->start[i]; k < out->start[i + 1]; ++k) {
      const int j = out->other[k];
      while (m < o1 && old.other[m] < j) ++m;
      if (m < o1 && old.other[m] == j) {
        take(k, m, false);
      } else if (symmetric) {
        // Owned from the other end before (a pair of one size level belongs to the sphere
        // whose cell comes first, and spheres move between cells).
        for (int q = old.start[j]; q < old.start[j + 1]; ++q)
          if (old.other[q] == static_cast<int>(i)) {
            take(k, q, true);
            break;
          }
      }
    }
  }
}

struct SphereListScratch::Impl {
  std::vector<Level> levels;
  std::vector<int> level_of;  // each sphere's size level
  std::vector<std::vector<int>> part_other;
  std::vector<int> counts;
};

SphereListScratch::SphereListScratch() : impl(std::make_unique<Impl>()) {}
SphereListScratch::~SphereListScratch() = default;

void BuildSphereList(const std::vector<Vec3>& x, const std::vector<double>& r,
                     const std::vector<int>& clump, double skin, int threads, bool with_rolling,
                     const NeighborList& old, NeighborList* out, SphereListScratch* scratch,
                     SimdLevel simd) {
  // (kAvx512 asked for on a CPU without it falls back to the scalar scan, not to a fault.)
  const bool wide = (simd == SimdLevel::kAuto ? BestSimd() : simd) == SimdLevel::kAvx512 &&
                    SimdAvailable(SimdLevel::kAvx512);
  SphereListScratch local;
  SphereListScratch::Impl& w = *(scratch != nullptr ? scratch : &local)->impl;
  const int n = static_cast<int>(x.size());
  // Size levels: sort the distinct radii, start a new level when r exceeds twice the level's
  // smallest. A run has a handful of distinct radii (the flume two), so they are collected
  // first: sorting all 452k radii of the flume took 5 % of each rebuild.
  std::vector<double> radii;
  constexpr size_t kFewRadii = 64;
  for (double v : r) {
    if (!radii.empty() && v == radii.back()) continue;
    if (std::find(radii.begin(), radii.end(), v) != radii.end()) continue;
    radii.push_back(v);
    if (radii.size() > kFewRadii) break;
  }
  if (radii.size() > kFewRadii) radii.assign(r.begin(), r.end());
  std::sort(radii.begin(), radii.end());
  radii.erase(std::unique(radii.begin(), radii.end()), radii.end());
  std::vector<double> level_min;
  for (double v : radii)
    if (level_min.empty() || v > 2.0 * level_min.back()) level_min.push_back(v);
  const int nl = static_cast<int>(level_min.size());
  std::vector<Level>& levels = w.levels;
  levels.resize(nl);
  // Each sphere's level, then the members of each level in ascending order: in parallel,
  // each thread counting its contiguous share, then filling its places.
  std::vector<int>& level_of = w.level_of;
  level_of.resize(n);
  std::vector<long> at(static_cast<size_t>(threads) * nl, 0);  // [thread][level]
  std::vector<double> r_top(static_cast<size_t>(threads) * nl, 0.0);
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
    const int i0 = static_cast<int>(static_cast<long>(n) * tid / nt);
    const int i1 = static_cast<int>(static_cast<long>(n) * (tid + 1) / nt);
    // Counted in the thread's own arrays and written out once: the threads' slots of `at`
    // share a cache line, and counting in them directly bounced that line between the cores
    // at every sphere (the levels took 6.4 ms of a full-scale build).
    std::vector<long> my_at(nl, 0);
    std::vector<double> my_top(nl, 0.0);
    for (int i = i0; i < i1; ++i) {
      const int l =
          static_cast<int>(std::upper_bound(level_min.begin(), level_min.end(), r[i]) -
                           level_min.begin()) - 1;
      level_of[i] = l;
      ++my_at[l];
      my_top[l] = std::max(my_top[l], r[i]);
    }
    for (int l = 0; l < nl; ++l) {
      at[static_cast<size_t>(tid) * nl + l] = my_at[l];
      r_top[static_cast<size_t>(tid) * nl + l] = my_top[l];
    }
#pragma omp barrier
#pragma omp single
    {
      for (int l = 0; l < nl; ++l) {
        long total = 0;
        levels[l].r_max = 0;
        for (int t = 0; t < nt; ++t) {
          const long c = at[static_cast<size_t>(t) * nl + l];
          at[static_cast<size_t>(t) * nl + l] = total;  // now the thread's first place
          total += c;
          levels[l].r_max = std::max(levels[l].r_max, r_top[static_cast<size_t>(t) * nl + l]);
        }
        levels[l].members.resize(total);
      }
    }
    for (int l = 0; l < nl; ++l) my_at[l] = at[static_cast<size_t>(tid) * nl + l];
    std::vector<int*> place(nl);
    for (int l = 0; l < nl; ++l) place[l] = levels[l].members.data() + my_at[l];
    for (int i = i0; i < i1; ++i) *place[level_of[i]]++ = i;
  }
  for (Level& lv : levels) {
    lv.cell = 2.0 * lv.r_max + skin;
    lv.inv_cell = 1.0 / lv.cell;
    lv.Bin(x, r, clump, threads);
  }
  // Rows by item, level by level, in chunks of each level's items. A
  // pair of one level is found once, from the item whose cell comes first (its own cell's
  // later items and the 13 cells of the forward half-shell: half the candidates of a search of
  // all 27), and owned by that item's sphere; a pair of two levels by the sphere of the higher
  // one, searching the lower level's cells within its reach. Rows land in per-thread buffers
  // and are then put in sphere order.
  // Everything the loop reads and writes per owner is in item order (the item arrays, the
  // row count per item), not in sphere order: at 452k spheres the sphere-indexed reads and
  // writes of each owner missed the cache and were most of the rows' time.
  // The items of each level in chunks, handed out to the threads as they come free (with a
  // static split by item count, one thread waited 12-14 ms of a 55 ms search at full scale
  // in one sitting on this 2-core host, none in the next: its cores' speeds wander); each
  // chunk's rows go to a buffer of its own, read back in chunk order, so the list does not
  // depend on which thread built what.
  const int per_level = threads > 1 ? 16 * threads : 1;
  const int chunks = nl * per_level;
  std::vector<std::vector<int>>& part_other = w.part_other;
  part_other.resize(chunks);
  auto chunk_range = [&](int ch, long* p_begin, long* p_end) {
    const long ni = static_cast<long>(levels[ch / per_level].size());
    const long c = ch % per_level;
    *p_begin = ni * c / per_level;
    *p_end = ni * (c + 1) / per_level;
  };
  std::vector<int>& counts = w.counts;
  counts.resize(n);
  for (Level& lv : levels) lv.item_count.resize(lv.size());
#pragma omp parallel num_threads(threads)
  {
    std::vector<int> row(64);
#pragma omp for schedule(dynamic, 1) nowait
    for (int ch = 0; ch < chunks; ++ch) {
      const int li = ch / per_level;
      Level& own = levels[li];
      std::vector<int>& mine = part_other[ch];
      mine.clear();
      long p_begin, p_end;
      chunk_range(ch, &p_begin, &p_end);
      // The runs of the forward half-shell, found once per cell for all of its items (a cell
      // holds two fine spheres at full scale, and finding them per item, with the dense
      // grid's divisions to decode the cell, was much of the search's time).
      int run_cell = -1, nruns = 0;
      int runs[2 * 13];  // (dense: 5 runs of cells in x; hashed: 13 cells)
      for (long pi = p_begin; pi < p_end; ++pi) {
        int m_row = 0;
        const Probe me{own.ix[pi], own.iy[pi], own.iz[pi], own.ir[pi], skin, own.iclump[pi]};
        const Vec3 xi{me.x, me.y, me.z};
        const double ri = me.r;
        // Candidates of items [p0, p1) of level lv, the row grown beforehand to hold them all.
        auto scan = [&](const Level& lv) {
          return [&](int p0, int p1) {
            if (static_cast<int>(row.size()) < m_row + p1 - p0 + 8)
              row.resize(2 * (m_row + p1 - p0 + 8));
            m_row = Scan(wide, lv, p0, p1, me, row.data(), m_row);
          };
        };
        // Its own cell's later items, the forward half-shell (the level's cells are wide
        // enough that the cells around hold every partner), then every smaller level.
        const int cell = own.item_cell[pi];
        if (cell != run_cell) {
          run_cell = cell;
          nruns = 0;
          own.ForForward(cell, [&](int p0, int p1) {
            if (p1 <= p0) return;
            runs[2 * nruns] = p0;
            runs[2 * nruns + 1] = p1;
            ++nruns;
          });
        }
        scan(own)(static_cast<int>(pi) + 1, own.cell_start[cell + 1]);
        for (int q = 0; q < nruns; ++q) scan(own)(runs[2 * q], runs[2 * q + 1]);
        for (int m = 0; m < li; ++m) {
          const Level& lv = levels[m];
          const double reach = ri + lv.r_max + skin;
          lv.ForCells(lv.CellOf({xi.x - reach, xi.y - reach, xi.z - reach}),
                      lv.CellOf({xi.x + reach, xi.y + reach, xi.z + reach}), scan(lv));
        }
        std::sort(row.begin(), row.begin() + m_row);
        own.item_count[pi] = m_row;
        mine.insert(mine.end(), row.begin(), row.begin() + m_row);
      }
    }
#pragma omp barrier
    // Row lengths by sphere, their offsets, then each chunk's rows (read in order from its
    // buffer) are copied to their places.
    for (int li = 0; li < nl; ++li) {
      const Level& own = levels[li];
      const long ni = static_cast<long>(own.size());
#pragma omp for schedule(static)
      for (long pi = 0; pi < ni; ++pi) counts[own.isphere[pi]] = own.item_count[pi];
    }
#pragma omp single
    {
      out->start.resize(n + 1);
      out->start[0] = 0;
      for (int i = 0; i < n; ++i) out->start[i + 1] = out->start[i] + counts[i];
      out->other.resize(out->start[n]);
    }
#pragma omp for schedule(dynamic, 1)
    for (int ch = 0; ch < chunks; ++ch) {
      const Level& own = levels[ch / per_level];
      const int* src = part_other[ch].data();
      long p_begin, p_end;
      chunk_range(ch, &p_begin, &p_end);
      for (long pi = p_begin; pi < p_end; ++pi) {
        const int m = own.item_count[pi];
        std::copy_n(src, m, out->other.data() + out->start[own.isphere[pi]]);
        src += m;
      }
    }
  }
  InitHistory(with_rolling, threads, old, out, /*symmetric=*/true);
}

void AssembleList(const std::vector<std::vector<int>>& parts, const std::vector<int>& counts,
                  bool with_rolling, const NeighborList& old, NeighborList* out) {
  const size_t n = counts.size();
  out->start.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) out->start[i + 1] = out->start[i] + counts[i];
  out->other.clear();
  out->other.reserve(out->start[n]);
  for (const auto& p : parts) out->other.insert(out->other.end(), p.begin(), p.end());
  InitHistory(with_rolling, std::max<int>(1, static_cast<int>(parts.size())), old, out,
              /*symmetric=*/false);
}

}  // namespace dem
