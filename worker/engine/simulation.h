// Simulation: the DEM engine's one entry point.
//
// Usage: add materials, interactions, particle templates, bodies and walls; call Initialize()
// (which validates, computes the stable time step and builds the neighbour lists); then Step()
// or Run(). Not thread-safe: one caller at a time; the engine itself uses OpenMP inside Step().
//
// Step order (velocity Verlet, equivalent to the paper's leapfrog eqs. 1-3):
//   1. half kick: v += dt/2 (F/m + g), free spheres w += dt/2 T/I, clumps L += dt/2 T
//   2. drift: x += dt v; clump orientation by the symplectic splitting of free rotation
//      (Dullweber, Leimkuhler, McLachlan 1997), which keeps |L| exactly and energy bounded
//   3. walls moved/removed per their schedule; neighbour lists rebuilt if anything moved more
//      than half the skin since the last build
//   4. forces: Hertz-Mindlin sphere-sphere and sphere-wall contacts
//   5. half kick with the new forces
#ifndef DEMSVC_WORKER_ENGINE_SIMULATION_H_
#define DEMSVC_WORKER_ENGINE_SIMULATION_H_

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "worker/engine/clump.h"
#include "worker/engine/material.h"
#include "worker/engine/snapshot.h"
#include "model/status.h"
#include "worker/engine/periodic.h"
#include "worker/engine/wall.h"

namespace dem {

// Vector width of the sphere-sphere contact kernel. All levels give bit-identical results;
// they differ only in speed. kAuto = the widest this CPU and build have (BestSimd()).
enum class SimdLevel { kAuto, kSse2, kAvx2, kAvx512 };
bool SimdAvailable(SimdLevel level);  // on this CPU, in this build
SimdLevel BestSimd();
const char* SimdName(SimdLevel level);  // "auto", "sse2", "avx2", "avx512"
int SimdLanes(SimdLevel level);         // contacts per instruction: 2, 4, 8

struct SimulationOptions {
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // m/s^2
  double time_step = 0.0;          // s; 0 = rayleigh_fraction x Rayleigh time of the smallest sphere
  double rayleigh_fraction = 0.2;  // dimensionless in (0, 1]: the stable limit as a fraction of T_R
  double skin = 0.0;               // m, Verlet skin; 0 = 0.25 x smallest sphere diameter
  bool allow_tensile_normal = false;  // keep attractive normal force from damping (off: Fn >= 0)
  // Off: damping exactly as DESIGN §3 (EDEM), whose realised restitution exceeds the requested
  // one at low e (0.2 -> 0.32, 0.4 -> 0.47 with Fn >= 0). On: damping chosen so the realised
  // restitution equals the requested one.
  bool calibrate_restitution = false;
  // Steps between spatial re-orderings of bodies and spheres (at the next neighbour rebuild);
  // 0 = never. Keeps neighbours close in memory as the material flows.
  int sort_every = 1000;
  int threads = 0;  // OpenMP threads; 0 = automatic (1 per 4000 spheres, at most OMP's default)
  SimdLevel simd = SimdLevel::kAuto;  // Initialize fails if this CPU or build lacks it
  // Periodic boundaries (periodic.h): along axis a (0 x, 1 y, 2 z) when periodic[a].on, with
  // period hi - lo, m. Each period must be at least 3 x (2 x the largest bounding radius of a
  // body + skin) (Initialize says so otherwise). Snapshots give each body inside [lo, hi).
  struct PeriodicAxis {
    bool on = false;
    double lo = 0, hi = 0;  // m
  };
  PeriodicAxis periodic[3];
  Status Validate() const;
  // The periodic axes as the engine uses them (periodic.h).
  PeriodicBox periodic_box() const {
    PeriodicBox b;
    for (int a = 0; a < 3; ++a)
      if (periodic[a].on) b.Set(a, periodic[a].lo, periodic[a].hi);
    return b;
  }
};

// Body being added: a template placed in the world.
struct BodyInit {
  int template_id = 0;
  int material = 0;
  int group = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // centre of mass, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body (principal) -> world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();   // m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s, world frame
};

// Wall-clock seconds Step() has spent in each of its parts since Initialize (not kept in
// checkpoints). For profiling a run: where its time goes at this size and thread count. Read
// it from the thread that steps.
struct StepTimes {
  double integrate = 0;    // kicks, drift, clump rotation, placing clump members
  double rebuild = 0;      // spatial sorts and neighbour-list builds (sphere and wall lists)
  double pair_forces = 0;  // sphere-sphere contacts
  double wall_forces = 0;  // sphere-wall contacts
  double other = 0;        // the rest: clumps' load sums, statistics, the walls' schedule
  // Neighbour-list builds by what asked for them: a sphere pair's bound on its relative
  // displacement, a periodic box's quarter period, a sphere's own displacement against the
  // walls (the first of these that held), else a body found in a sink.
  long builds_for_pairs = 0, builds_for_walls = 0, builds_for_sinks = 0,
       builds_for_period = 0;
  double total() const { return integrate + rebuild + pair_forces + wall_forces + other; }
};

// A region that removes from the simulation every body whose centre of mass enters it (what
// has left the domain of interest stops costing steps and no longer holds a run short of rest).
// Bodies are checked every kSinkCheckEvery steps and at each neighbour rebuild; a removed
// body's id is not reused.
struct Sink {
  enum class Kind { kHalfSpace, kBox };
  std::string name;
  Kind kind = Kind::kHalfSpace;
  // Half-space: removes bodies with (x - point) . normal < 0 (the normal points into what is
  // kept; it need not be a unit vector).
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::UnitZ();
  // Box: removes bodies with lo <= x <= hi in every coordinate.
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  Status Validate() const;
};
constexpr int kSinkCheckEvery = 10;

// Bodies one sink has removed, of one group (kept in checkpoints).
struct SinkCount {
  int32_t sink = 0;   // index of the sink, in the order added
  int32_t group = 0;  // the bodies' group
  int64_t bodies = 0;
  double mass = 0;    // kg
};

// What the particles exert on one wall at one step: the sum over its contacts of the force on
// the wall, and of its moment about the wall's load point (which moves with the wall), rolling
// resistance's couples included. Contacts with the wall's primitives only; not kept in
// checkpoints (each step recomputes it).
struct WallLoad {
  Vec3 force;   // N
  Vec3 torque;  // N m, about the load point
};

class Engine;  // implementation (hot arrays, neighbour lists)

class Simulation {
 public:
  explicit Simulation(const SimulationOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // --- set-up (before Initialize) ---
  int AddMaterial(const Material& m);
  void SetInteraction(int material_a, int material_b, const InteractionProps& p);
  void SetDefaultInteraction(const InteractionProps& p);
  // Prepares the template (mass properties at the density of `material`); returns its id.
  Result<int> AddTemplate(const ClumpTemplate& t, int material);
  const PreparedClump& prepared_template(int id) const;
  // Template `base` scaled by `scale` (finite, > 0; a size distribution's class): returns its
  // id. Scaled templates keep the base's material; a body of one reports the base's id and the
  // scale in snapshots (BodyState).
  Result<int> AddScaledTemplate(int base, double scale);
  int num_templates() const;
  Result<int> AddBody(const BodyInit& b);  // before or after Initialize
  int AddPlane(const std::string& name, Vec3 point, Vec3 normal, int material);
  int AddRectangle(const std::string& name, Vec3 center, Vec3 half_u, Vec3 half_v, int material);
  // Six rectangles on the faces of an axis-aligned box [lo, hi]; `open_top` omits the z = hi face.
  int AddBox(const std::string& name, Vec3 lo, Vec3 hi, int material, bool open_top);
  int AddMesh(const std::string& name, const TriangleMesh& mesh, int material);
  // Before or after Initialize (after: the lists are rebuilt at the next step).
  Status SetWallMotion(int wall, const WallMotion& motion);
  // Before or after Initialize; returns the sink's index.
  Result<int> AddSink(const Sink& sink);
  int FindWall(const std::string& name) const;  // -1 if none
  // From the next step on, sums each wall's load (WallLoad) every step; `points[w]` is wall
  // w's load point in its initial frame (m). One point per wall, finite; call after the walls
  // are added (before or after Initialize).
  Status TrackWallLoads(const std::vector<Vec3>& points);
  // The loads at the last step, one per wall (zero for a removed wall); empty unless tracked.
  const std::vector<WallLoad>& wall_loads() const;

  // From the next step on, local non-viscous damping of every body's force and torque by
  // `alpha` in [0, 1) (Cundall's; 0 = none, the default): each component loses alpha times
  // the net load's magnitude on it (weight included), against the velocity on that axis. A
  // numerical aid to reach rest sooner (e.g. a settling stage), not a physical law: switch it
  // off before the part of a run that is measured. Not kept in checkpoints.
  Status SetLocalDamping(double alpha);
  double local_damping() const;

  Status Initialize();

  // --- running ---
  void Step();
  void Run(long steps);
  // Requests contact statistics to be gathered during the next step; with_records also keeps
  // every sphere-sphere contact of that step for ContactRecords().
  void RequestContactStats(bool with_records = false);
  StepStats Stats() const;  // energies always; contacts if requested for the last step
  // The sphere-sphere contacts of the last step if it was asked for records, else empty.
  std::vector<ContactRecord> ContactRecords() const;

  // --- state ---
  double time() const;
  long step() const;
  double time_step() const;
  double rayleigh_time() const;  // of the smallest sphere, s
  int num_bodies() const;        // bodies present (added, less those sinks removed)
  int bodies_added() const;      // bodies ever added (ids run from 0 to this)
  int num_spheres() const;
  int num_contacts() const;      // sphere-sphere contacts with overlap at the last step
  SimdLevel simd_level() const;  // the contact kernel's width in use (after Initialize)
  long neighbor_builds() const;
  StepTimes step_times() const;
  Snapshot TakeSnapshot() const;
  const SimulationOptions& options() const;
  const MaterialTable& materials() const;
  const std::vector<Wall>& walls() const;
  const std::vector<WallPrimitive>& primitives() const;
  bool wall_active(int wall) const;
  const std::vector<Sink>& sinks() const;
  // What the sinks have removed so far, one entry per (sink, group) that removed anything,
  // ascending by sink then group.
  const std::vector<SinkCount>& removed() const;

  // Checkpoint: the complete state (bodies, walls' clocks, contact histories, counters).
  // Restoring it into a Simulation built by the same set-up calls continues bit for bit.
  Status SaveCheckpoint(const std::string& path) const;
  // `bodies_added`: the state may hold bodies added after the set-up's (a scene's factories);
  // the set-up's must still be the first ones.
  Status LoadCheckpoint(const std::string& path, bool bodies_added = false);

 private:
  std::unique_ptr<Engine> engine_;
};

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_SIMULATION_H_
