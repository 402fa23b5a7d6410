// Verlet neighbour lists built on cell grids (dense or hashed), with contact history carried over
// rebuilds.
//
// Spheres are split into size levels (radii within a factor 2 share a level); each level has
// its own grid with cells of 2 r_max + skin, so a 4 mm / 14 mm mixture does not search the
// large cells for small pairs. A pair is stored once, under its "owner": the sphere of the
// higher level, or within a level the sphere whose cell comes first (lexicographically by z,
// y, x; by index within a cell), so that each search visits half the cells around. Lists hold
// every pair closer than r_i + r_j + skin; they stay valid until some sphere has moved more
// than skin/2.
#ifndef DEMSVC_WORKER_ENGINE_NEIGHBOR_LIST_H_
#define DEMSVC_WORKER_ENGINE_NEIGHBOR_LIST_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "worker/engine/hertz_mindlin.h"
#include "worker/engine/simulation.h"
#include "worker/engine/vec3.h"

namespace dem {

// Compressed rows: the partners of owner i are other[start[i] .. start[i+1]).
struct NeighborList {
  std::vector<int> start;
  std::vector<int> other;
  std::vector<ContactHistory> hist;
  std::vector<uint8_t> active;  // 1 while the pair is in contact (history is meaningful)
  std::vector<Vec3> rolling;    // EPSD rolling torques, parallel to `other`; empty without EPSD
  size_t size() const { return other.size(); }
};

// BuildSphereList's working storage (cell grids, row buffers), kept between builds so that
// each reuses the last one's memory instead of allocating (and faulting in) fresh arrays.
class SphereListScratch {
 public:
  SphereListScratch();
  ~SphereListScratch();
  struct Impl;
  std::unique_ptr<Impl> impl;
};

// Builds the sphere-sphere list; histories of pairs that were active in `old` are kept.
// `with_rolling` allocates the EPSD torque history. `scratch` (optional) is reused. `simd`:
// the candidate scan's width (kAvx512 or the scalar one; kAuto: the widest here), which
// changes nothing in the list.
void BuildSphereList(const std::vector<Vec3>& x, const std::vector<double>& r,
                     const std::vector<int>& clump, double skin, int threads, bool with_rolling,
                     const NeighborList& old, NeighborList* out,
                     SphereListScratch* scratch = nullptr, SimdLevel simd = SimdLevel::kAuto);

// Fills `out` from rows built in parallel: `parts[t]` holds the partners of a contiguous run of
// owners (in owner order across t), `counts[i]` the row length of owner i; then InitHistory.
void AssembleList(const std::vector<std::vector<int>>& parts, const std::vector<int>& counts,
                  bool with_rolling, const NeighborList& old, NeighborList* out);

// Sizes the histories of `out` for its pairs (zero, inactive), then copies the history of each
// pair found in `old` that was active there: under the same owner and partner, or, with
// `symmetric` (sphere-sphere lists, whose pairs may change owner), under the partner's row
// with the owner as partner (its history then negated). The rows of both lists must be
// ascending.
void InitHistory(bool with_rolling, int threads, const NeighborList& old, NeighborList* out,
                 bool symmetric);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_NEIGHBOR_LIST_H_
