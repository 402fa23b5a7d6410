// BodyPlacer: random, overlap-free insertion of bodies into axis-aligned regions (at uniform
// random positions, or at lattice sites taken in a random order).
//
// Each body's bounding sphere (plus the block's min_gap) must lie inside the region and clear
// the bounding spheres of every body placed before it (in this block or earlier ones), found
// through a uniform cell grid of cell size >= the largest bounding diameter, so only the 27
// neighbouring cells are searched. Its component spheres must also clear every wall primitive
// (one-sided planes: the centre at least r in front; rectangles and triangles: at least r from
// the closest point). Positions are uniform in the region, orientations uniform on SO(3)
// (Shoemake 1992) from a 64-bit Mersenne Twister seeded per block, so a scene inserts the same
// bodies on every machine. Larger bodies of a mix are placed first: placement is still random in
// space, but big bodies fit far more easily into an empty region.
#ifndef DEMSVC_WORKER_SCENE_INSERTION_H_
#define DEMSVC_WORKER_SCENE_INSERTION_H_

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include "worker/engine/clump.h"
#include "worker/engine/simulation.h"
#include "model/status.h"
#include "worker/engine/wall.h"

namespace dem::scene {

// One template of a block, resolved against the simulation.
struct PlacementShape {
  const PreparedClump* clump = nullptr;
  int template_id = 0;
  int material = 0;
  int group = 0;
  double mass_fraction = 1.0;  // of the block's mass
  long count = -1;             // >= 0: exactly this many bodies (a size class), whatever the block asks
};

struct PlacementRequest {
  std::string name;  // for messages, e.g. "scene.json: insertion[1] (fill)"
  std::vector<PlacementShape> shapes;
  long count = 0;   // bodies (one shape) or 0 to use mass
  double mass = 0;  // kg
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();  // region, m
  // Frame of the region: world = origin + frame * local, lo/hi local (a tilted box).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Quaterniond frame = Eigen::Quaterniond::Identity();
  uint64_t seed = 1;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  double min_gap = 0;                                  // m
  long max_attempts = 10000;                           // per body
  bool random_orientation = true;
  // Positions from a simple cubic lattice per template (pitch: its bounding diameter plus
  // min_gap, sites in a random order) instead of uniform at random: bounding spheres fill up
  // to pi/6 of the region against about 0.35 at random (a denser fill settles sooner).
  bool lattice = false;
  // Optional: whether a body of bounding radius r (min_gap included) centred at `local` (region
  // coordinates) lies in the region (a cylinder or a disc within its bounding box).
  std::function<bool(const Eigen::Vector3d& local, double r)> inside;
  // Each velocity component gets a uniform random addition in [-spread, spread] (m/s).
  double velocity_spread = 0;
  // A body that cannot be placed is passed over and the next (smaller) one tried, instead of
  // the request failing; after kMaxPassedOver such bodies the placement ends, Ok (a factory's
  // region too full). The report counts them.
  bool pass_over = false;
  static constexpr long kMaxPassedOver = 10;
  // Polled every 256 bodies; true stops the placement with Status::Cancelled (a worker told
  // to stop while it places millions of bodies must not keep on for a minute).
  std::function<bool()> cancelled;
};

struct PlacementReport {
  long bodies = 0;
  long passed_over = 0;    // bodies that did not fit (PlacementRequest::pass_over)
  double mass = 0;         // kg placed
  double target_mass = 0;  // kg requested (mass blocks), else 0
};

class BodyPlacer {
 public:
  // `walls`: primitives already displaced to where they are when the run starts.
  // `max_bounding_radius`: the largest bounding radius of any body to be placed, m.
  BodyPlacer(std::vector<WallPrimitive> walls, double max_bounding_radius);

  // Places the request's bodies and appends them to *out. Fails (InvalidArgument naming the
  // block, and how many it placed) when a body cannot be fitted in max_attempts tries.
  Status Place(const PlacementRequest& request, std::vector<BodyInit>* out,
               PlacementReport* report);

  // Periodic axes: a body must also keep clear of the others' images across the faces.
  void SetPeriodic(const PeriodicBox& p) { periodic_ = p; }

  // A body placed by other means (an imported one) that later requests must keep clear of:
  // its centre of mass and bounding radius, m.
  void AddObstacle(const Eigen::Vector3d& center, double bounding_radius);

  // Number of bodies placed so far by all calls.
  long placed() const { return static_cast<long>(centers_.size()); }

 private:
  struct Cell {
    int64_t i, j, k;
  };
  Cell CellOf(const Eigen::Vector3d& x) const;
  static uint64_t Key(int64_t i, int64_t j, int64_t k);
  bool ClearOfBodies(const Eigen::Vector3d& x, double radius, double gap) const;
  bool ClearOfBodiesAt(const Eigen::Vector3d& x, double radius, double gap) const;
  bool ClearOfWalls(const std::vector<Eigen::Vector3d>& centers, const std::vector<double>& radii,
                    double bounding_radius, const Eigen::Vector3d& com, double gap) const;
  bool ClearOfWall(size_t w, const std::vector<Eigen::Vector3d>& centers,
                   const std::vector<double>& radii, double bounding_radius,
                   const Eigen::Vector3d& com, double gap) const;

  std::vector<WallPrimitive> walls_;
  std::vector<Eigen::Vector3d> wall_lo_, wall_hi_;  // bounding boxes of rectangles/triangles
  // More than 64 rectangles and triangles: a grid of them (cells of wall_cell_), planes and
  // primitives spanning many cells in wall_linear_; wall_stamp_ marks those tested per body.
  double wall_cell_ = 1.0;
  std::unordered_map<uint64_t, std::vector<int>> wall_grid_;
  std::vector<int> wall_linear_;
  mutable std::vector<uint32_t> wall_stamp_;
  mutable uint32_t stamp_ = 0;
  double cell_ = 1.0;
  std::unordered_map<uint64_t, std::vector<int>> grid_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<double> radii_;
  PeriodicBox periodic_;
};

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_INSERTION_H_
