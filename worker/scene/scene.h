// Scene: the parsed, validated contents of a scene file (JSON, SI units; docs/scene-format.md).
//
// ParseScene checks every field's type and range and every cross-reference (material and
// template names, keyframe order, region bounds) and reports the first problem as one line
// naming the field path, the allowed range and the position in the file. A Scene that parsed
// is plain data; BuildSimulation (scene_builder.h) turns it into a configured Simulation.
#ifndef DEMSVC_WORKER_SCENE_SCENE_H_
#define DEMSVC_WORKER_SCENE_SCENE_H_

#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "worker/engine/clump.h"
#include "worker/engine/material.h"
#include "worker/engine/simulation.h"
#include "model/status.h"
#include "worker/engine/wall.h"
#include "worker/scene/size_distribution.h"

namespace dem::scene {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct InteractionSpec {
  std::string material_a, material_b;
  InteractionProps props;
};

struct TemplateSpec {
  ClumpTemplate shape;   // shape.name is the template's name
  std::string material;  // name of a material in Scene::materials
  SizeDistribution size;  // "size": the bodies' sizes (none: all as the template)
};

enum class WallType { kPlane, kRectangle, kBox, kMesh, kTerrain };

struct WallSpec {
  std::string name;
  WallType type = WallType::kPlane;
  std::string material;
  Vec3 point, normal;           // plane: a point on it (m) and its unit normal
  Vec3 center, half_u, half_v;  // rectangle: centre (m) and perpendicular half-extents (m)
  Vec3 lo, hi;                  // box corners, m
  bool open_top = false;        // box: omit the z = hi face
  std::string stl_path;         // mesh: resolved against the scene file's directory
  double scale = 1.0;           // mesh: factor applied to the STL's coordinates
  Vec3 translate;               // mesh: added after scaling, m
  // terrain (worker/terrain/terrain.h): a DEM in a projected CRS in metres, resolved against
  // the scene file's directory; its nodes inside `window` (xmin, ymin, xmax, ymax, CRS), resampled
  // to `cell` m apart (0: the raster's own); engine = CRS - origin (default: the window's or
  // raster's south-west node, elevation 0).
  std::string terrain_path;
  bool has_window = false;
  double window[4] = {0, 0, 0, 0};
  double terrain_cell = 0;
  bool has_origin = false;
  Vec3 origin;
  WallMotion motion;            // times relative to the start of the run stage
  // The point the wall's torque is reported about (m, in its initial frame, moving with it);
  // without one, the centre of the box around the wall's corners (a plane: its point).
  bool has_load_point = false;
  Vec3 load_point;
  std::string where;            // "<source>: walls[i]" for messages raised at build time
};

struct InsertionComponent {
  std::string template_name;
  double mass_fraction = 1.0;  // share of the block's mass, in (0, 1]
  int group = 0;
};

struct InsertionBlock {
  std::string name;  // defaults to "insertion[i]"
  std::vector<InsertionComponent> components;
  long count = 0;   // bodies to insert (one template); 0 when `mass` is used
  double mass = 0;  // kg to insert; 0 when `count` is used
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  // region, m (in the frame below)
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
  // The region's frame: world = origin + frame * local (identity: an axis-aligned box).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Quaterniond frame = Eigen::Quaterniond::Identity();
  uint64_t seed = 1;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // initial velocity, m/s
  double min_gap = 0;         // m, clearance kept between bounding spheres and to walls
  long max_attempts = 10000;  // random tries per body before giving up
  bool random_orientation = true;
  bool lattice = false;       // "packing": "lattice" (see PlacementRequest::lattice)
  // An imported block ("file"): bodies read from a CSV file (body_import.h) instead of placed;
  // then only name, translate, group (when group_set) and keep_velocities apply.
  std::string file;  // resolved against the scene file's directory; empty: a placed block
  Eigen::Vector3d translate = Eigen::Vector3d::Zero();  // m, added to every imported position
  bool group_set = false;       // "group" given: every imported body takes `group`
  int group = 0;
  bool keep_velocities = true;  // false: imported bodies start at rest
  bool imported() const { return !file.empty(); }
  // A release on the terrain ("release"): bodies inserted over the polygon (a vector file in
  // the terrain's CRS, resolved against the scene's directory) from the terrain's surface up to
  // release_insert_height, as much mass as fills the polygon to release_depth at a solid
  // fraction of release_solid_fraction (or as fills release_volume m^3 at it).
  std::string release_polygon;
  double release_depth = 0, release_volume = 0;
  double release_solid_fraction = 0.6;
  double release_insert_height = 0;  // m; 0: 3 x the depth
  bool release() const { return !release_polygon.empty(); }
};

// Where a factory inserts: a box, a cylinder, or a face (rectangle, disc) on which the bodies'
// centres lie (within their bounding radius of it).
struct FactoryRegion {
  enum class Kind { kBox, kCylinder, kRectangle, kDisc };
  Kind kind = Kind::kBox;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();  // box, m
  // Cylinder: the centre of its base, its axis (unit), radius and height. Disc: its centre,
  // normal (unit, as `axis`) and radius. Rectangle: centre and perpendicular half-extents.
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), axis = Eigen::Vector3d::UnitZ();
  double radius = 0, height = 0;
  Eigen::Vector3d half_u = Eigen::Vector3d::Zero(), half_v = Eigen::Vector3d::Zero();
};

// Insertion over time (as LIGGGHTS's insert/rate/region, EDEM's dynamic factories): every
// `interval` of the run stage from `start` to `end`, the bodies due by then at `rate`
// (bodies/s, one template) or `mass_rate` (kg/s, a mix by mass fraction) are placed in the
// region clear of every body and wall; what does not fit is tried again at the next insertion.
struct Factory {
  std::string name;
  std::vector<InsertionComponent> components;
  double rate = 0;       // bodies/s; 0 when mass_rate is used
  double mass_rate = 0;  // kg/s
  double start = 0, end = std::numeric_limits<double>::infinity();  // s, run-stage clock
  double interval = 0.01;  // s between insertions
  FactoryRegion region;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  double velocity_spread = 0;  // m/s: each component + uniform in [-spread, spread]
  uint64_t seed = 1;
  double min_gap = 0;        // m
  long max_attempts = 1000;  // random tries per body at each insertion
  bool random_orientation = true;
};

struct SettleStage {
  bool enabled = false;
  double kinetic_energy_per_body = 0;  // J; settled when below this for `sustain`
  double sustain = 0.01;               // s
  double min_time = 0.1;               // s, never stop earlier
  double max_time = 10.0;              // s, stop here even if not settled
  // Local non-viscous damping during this stage only, in [0, 1) (0 = none; Simulation::
  // SetLocalDamping): a numerical aid to reach rest in fewer steps, off again for the run. It
  // acts from the first energy check at or after `min_time` at which the kinetic energy per
  // body is at most `damping_below` (J; infinite = from the start) to the stage's end, so that
  // a fill can first fall and slide undamped and only its last jostling is damped.
  double damping = 0;
  double damping_below = std::numeric_limits<double>::infinity();
};

struct RunStage {
  double time = kInfinity;  // s, end time (run-stage clock)
  bool at_rest = false;
  double kinetic_energy_per_body = 0;  // J
  double sustain = 0.01;               // s
  double min_time = -1;                // s; < 0 = the latest wall event (keyframe or removal)
  double max_time = 60.0;              // s; cap when only at_rest ends the run
};

struct OutputOptions {
  double timeseries_interval = 0.01;  // s of simulated time between timeseries.csv rows
  double snapshot_interval = 0.1;     // s; 0 = first and last frame only
  bool vtp = true;                    // write snap_NNNNNN.vtp
  bool csv = false;                   // write snap_NNNNNN.csv
  double checkpoint_interval = 0;     // s; 0 = no checkpoints
  double plane_half_size = 0;         // m, size of planes in walls .vtp; 0 = from the scene
  double progress_interval = 2.0;     // s of wall-clock time between progress lines
  bool wall_loads = true;             // force and torque on each wall in timeseries and summary
};

struct Scene {
  std::string source;    // as given, for messages
  std::string base_dir;  // directory of the scene file ("" = current)
  SimulationOptions options;
  std::vector<Material> materials;
  InteractionProps default_interaction;
  std::vector<InteractionSpec> interactions;
  std::vector<TemplateSpec> templates;
  std::vector<WallSpec> walls;
  std::vector<Sink> sinks;  // regions that remove the bodies entering them (both stages)
  std::vector<InsertionBlock> insertion;
  std::vector<Factory> factories;  // insertion over time, in the run stage
  SettleStage settle;
  RunStage run;
  OutputOptions outputs;

  int FindMaterial(std::string_view name) const;  // -1 if none
  int FindTerrain() const;                        // the terrain wall's index, -1 if none
  int FindTemplate(std::string_view name) const;  // -1 if none
  // Sorted distinct groups used by the insertion blocks.
  std::vector<int> Groups() const;
  // Latest keyframe time or finite removal time of any wall, or finite end of a factory, s
  // (0 if none): the run does not stop at rest before it.
  double LastWallEvent() const;
  bool WallsMove() const;
};

// Parses a scene from text. `source` names the file in messages; `base_dir` resolves STL paths.
Result<Scene> ParseScene(std::string_view text, const std::string& source,
                         const std::string& base_dir);
// Reads and parses the file at `path` (an unreadable file is an IoError naming it).
Result<Scene> LoadScene(const std::string& path);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_SCENE_H_
