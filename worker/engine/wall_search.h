// Sphere-wall candidate lists: every (sphere, primitive) pair closer than r + skin.
//
// Planes are tested against every sphere. Finite primitives (rectangles, triangles) are binned
// into a hashed grid first (each primitive into the cells whose centres lie within reach of it),
// so a sphere looks at the primitives of its own cell only: the cost of a rebuild grows with
// the number of spheres, not spheres x triangles.
#ifndef DEMSVC_WORKER_ENGINE_WALL_SEARCH_H_
#define DEMSVC_WORKER_ENGINE_WALL_SEARCH_H_

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "worker/engine/neighbor_list.h"
#include "worker/engine/wall.h"

namespace dem {

// The grid of finite primitives of the last build, kept while the walls stand still: it
// depends only on the primitives, the walls' offsets and active flags and the largest reach
// (a terrain of 14,400 triangles rebinned at every build was 70 % of a run's step time).
struct WallGridCache {
  bool valid = false;
  size_t num_prims = 0;
  double reach_max = 0;
  std::vector<Vec3> wall_offset;
  std::vector<uint8_t> wall_active;
  std::vector<int> always, finite;
  bool use_grid = false;
  std::unordered_map<uint64_t, std::vector<int>> grid;
};

// `cache` (optional) is reused when it matches this build's walls and reach.
//
// `gap` (optional) gets, per sphere, how far its surface is from the nearest active primitive
// it is not listed with (at least `skin`, since closer ones are listed), capped at
// `gap_reach`: a sphere cannot touch a primitive missing from its row before it has moved
// (relative to the walls) by its gap. The search then looks `gap_reach` beyond each surface
// instead of `skin`.
void BuildWallList(const std::vector<Vec3>& x, const std::vector<double>& r, double skin,
                   const std::vector<WallPrimitive>& prims, const std::vector<Vec3>& wall_offset,
                   const std::vector<uint8_t>& wall_active, int threads, bool with_rolling,
                   const NeighborList& old, NeighborList* out, WallGridCache* cache = nullptr,
                   double gap_reach = 0, std::vector<double>* gap = nullptr);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_WALL_SEARCH_H_
