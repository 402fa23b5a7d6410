// Engine::SortSpheres: re-orders bodies (and so their spheres) along a Morton curve of their
// cells, so that spheres close in space are close in memory. A flow scrambles the order it was
// inserted in; without this, 100k spheres cost ~40 % more per step than 20k (cache misses on
// neighbours), as LIGGGHTS avoids with its own periodic atom sort.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "worker/engine/engine.h"

namespace dem {
namespace {

// Interleaves the low 21 bits of x, y, z (z highest).
uint64_t Morton(uint32_t x, uint32_t y, uint32_t z) {
  auto spread = [](uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  return spread(x) | spread(y) << 1 | spread(z) << 2;
}

template <class T>
void Permute(std::vector<T>& v, const std::vector<int>& old_of) {
  std::vector<T> out(v.size());
  for (size_t i = 0; i < old_of.size(); ++i) out[i] = v[old_of[i]];
  v.swap(out);
}

// The active pairs of `list` in the new numbering, each stored under both ends (the history
// negated under the partner, since delta_t and the rolling torque are those of the owner), so
// that the next build finds it whichever end then owns the pair.
NeighborList RemapPairs(const NeighborList& list, const std::vector<int>& new_of) {
  const int n = static_cast<int>(new_of.size());
  NeighborList out;
  out.start.assign(n + 1, 0);
  for (int i = 0; i < n; ++i)
    for (int k = list.start[i]; k < list.start[i + 1]; ++k)
      if (list.active[k]) {
        ++out.start[new_of[i] + 1];
        ++out.start[new_of[list.other[k]] + 1];
      }
  for (int i = 0; i < n; ++i) out.start[i + 1] += out.start[i];
  const size_t m = out.start[n];
  out.other.resize(m);
  out.hist.resize(m);
  out.active.assign(m, 1);
  const bool rolling = !list.rolling.empty();
  if (rolling) out.rolling.resize(m);
  std::vector<int> fill(out.start.begin(), out.start.end() - 1);
  for (int i = 0; i < n; ++i)
    for (int k = list.start[i]; k < list.start[i + 1]; ++k) {
      if (!list.active[k]) continue;
      const int a = new_of[i], b = new_of[list.other[k]];
      const int pa = fill[a]++, pb = fill[b]++;
      out.other[pa] = b;
      out.hist[pa] = list.hist[k];
      out.other[pb] = a;
      out.hist[pb].shear = -list.hist[k].shear;
      if (rolling) {
        out.rolling[pa] = list.rolling[k];
        out.rolling[pb] = -list.rolling[k];
      }
    }
  // Rows ascending, as built lists are, so that the next build's InitHistory merges them.
  // Rows hold a sphere's contacts (a handful): insertion sort, history moving with its pair.
  for (int i = 0; i < n; ++i)
    for (int k = out.start[i] + 1; k < out.start[i + 1]; ++k) {
      const int o = out.other[k];
      const ContactHistory h = out.hist[k];
      const Vec3 rl = rolling ? out.rolling[k] : Vec3{};
      int m = k;
      for (; m > out.start[i] && out.other[m - 1] > o; --m) {
        out.other[m] = out.other[m - 1];
        out.hist[m] = out.hist[m - 1];
        if (rolling) out.rolling[m] = out.rolling[m - 1];
      }
      out.other[m] = o;
      out.hist[m] = h;
      if (rolling) out.rolling[m] = rl;
    }
  return out;
}

// Wall pairs keep their owner (the sphere); only the rows move.
NeighborList RemapWallPairs(const NeighborList& list, const std::vector<int>& old_of) {
  const int n = static_cast<int>(old_of.size());
  NeighborList out;
  out.start.assign(n + 1, 0);
  for (int i = 0; i < n; ++i)
    out.start[i + 1] = out.start[i] + list.start[old_of[i] + 1] - list.start[old_of[i]];
  const bool rolling = !list.rolling.empty();
  for (int i = 0; i < n; ++i)
    for (int k = list.start[old_of[i]]; k < list.start[old_of[i] + 1]; ++k) {
      out.other.push_back(list.other[k]);
      out.hist.push_back(list.hist[k]);
      out.active.push_back(list.active[k]);
      if (rolling) out.rolling.push_back(list.rolling[k]);
    }
  return out;
}

}  // namespace

void Engine::SortSpheres() {
  const int n = static_cast<int>(s.size());
  const int nb = static_cast<int>(bodies.size());
  // Cells of the size used by the neighbour grid of the largest spheres, over the bounding box.
  double r_max = 0;
  Vec3 lo = s.p[0].x, hi = s.p[0].x;
  for (const SpherePos& p : s.p) {
    r_max = std::max(r_max, p.r);
    lo = {std::min(lo.x, p.x.x), std::min(lo.y, p.x.y), std::min(lo.z, p.x.z)};
    hi = {std::max(hi.x, p.x.x), std::max(hi.y, p.x.y), std::max(hi.z, p.x.z)};
  }
  double cell = 2 * r_max + skin;
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  cell = std::max(cell, extent / 2.0e6);  // 21 bits per axis
  std::vector<uint64_t> key(nb);
  for (int b = 0; b < nb; ++b) {
    const Vec3 x = bodies[b].clump ? c.x[bodies[b].index] : s.p[bodies[b].index].x;
    key[b] = Morton(static_cast<uint32_t>((x.x - lo.x) / cell),
                    static_cast<uint32_t>((x.y - lo.y) / cell),
                    static_cast<uint32_t>((x.z - lo.z) / cell));
  }
  std::vector<int> order(nb);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });

  std::vector<int> old_of;        // new sphere index -> old
  std::vector<int> clump_old_of;  // new clump index -> old
  old_of.reserve(n);
  clump_old_of.reserve(c.size());
  for (int b : order) {
    const BodyRef& ref = bodies[b];
    if (!ref.clump) {
      old_of.push_back(ref.index);
    } else {
      clump_old_of.push_back(ref.index);
      const int s0 = c.first_sphere[ref.index];
      for (int i = s0; i < s0 + c.num_spheres[ref.index]; ++i) old_of.push_back(i);
    }
  }
  std::vector<int> new_of(n);
  for (int i = 0; i < n; ++i) new_of[old_of[i]] = i;
  std::vector<int> clump_new_of(c.size());
  for (size_t k = 0; k < c.size(); ++k) clump_new_of[clump_old_of[k]] = static_cast<int>(k);

  pairs = RemapPairs(pairs, new_of);
  wall_pairs = RemapWallPairs(wall_pairs, old_of);
  Permute(s.p, old_of);
  Permute(s.k, old_of);
  Permute(s.load, old_of);
  Permute(s.mass, old_of);
  Permute(s.inv_mass, old_of);
  Permute(s.inv_inertia, old_of);
  Permute(s.clump, old_of);
  Permute(s.body, old_of);
  Permute(s.offset, old_of);
  Permute(s.body_offset, old_of);
  Permute(x_at_build, old_of);
  // Clumps follow their spheres, so that the clump loops (integration, placing members,
  // collecting their loads) walk the sphere arrays in order: with clumps left in insertion
  // order, a settled or flowing pile had each clump's members at a random place and those
  // loops took 40 % of a flume step, nearly all of it cache misses.
  Permute(c.x, clump_old_of);
  Permute(c.v, clump_old_of);
  Permute(c.w, clump_old_of);
  Permute(c.ang_mom, clump_old_of);
  Permute(c.f, clump_old_of);
  Permute(c.t, clump_old_of);
  Permute(c.q, clump_old_of);
  Permute(c.inertia, clump_old_of);
  Permute(c.mass, clump_old_of);
  Permute(c.first_sphere, clump_old_of);
  Permute(c.num_spheres, clump_old_of);
  Permute(c.body, clump_old_of);
  for (int& k : s.clump)
    if (k >= 0) k = clump_new_of[k];
  for (BodyRef& ref : bodies) ref.index = ref.clump ? clump_new_of[ref.index] : new_of[ref.index];
  for (size_t k = 0; k < c.size(); ++k) c.first_sphere[k] = new_of[c.first_sphere[k]];
  IndexWallRows();  // the rows moved (Step rebuilds next anyway)
  last_sort_step = step;
}

}  // namespace dem
