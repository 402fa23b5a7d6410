// Copies of the particle state for output, analysis and progress. Separate from the solver's
// hot arrays: taking a snapshot never disturbs the run.
#ifndef DEMSVC_WORKER_ENGINE_SNAPSHOT_H_
#define DEMSVC_WORKER_ENGINE_SNAPSHOT_H_

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace dem {

struct BodyState {
  int id = 0;                 // body id as returned by Simulation::AddBody
  int template_id = 0;        // particle template (for a scaled one, the template it scales)
  double scale = 1.0;         // size relative to that template (a size distribution's class)
  int group = 0;              // caller's group (e.g. 0 fine, 1 coarse)
  double mass = 0;            // kg
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // centre of mass, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();   // m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s, world frame
};

struct SphereState {
  int body = 0;               // the id of its body (BodyState::id; not its index in bodies)
  double radius = 0;          // m
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m
};

struct Snapshot {
  double time = 0;            // s
  long step = 0;
  std::vector<BodyState> bodies;    // in body-id order
  std::vector<SphereState> spheres; // every component sphere
};

// For each sphere of `snap`, the index in snap.bodies of its body (BodyState::id equal to its
// SphereState::body), or -1 if no body has that id. Ids are indices until a sink removes a
// body; after that they are not.
std::vector<int> SphereBodyIndex(const Snapshot& snap);

// Kinetic energy of one particle group.
struct GroupEnergy {
  int group = 0;
  long bodies = 0;
  double translational = 0;   // J, sum over the group's bodies
  double rotational = 0;      // J
};

// Contact statistics of one pair type (group a <= group b, or a wall when b == kWallGroup).
struct PairTypeStats {
  static constexpr int kWallGroup = -1;
  int group_a = 0;
  int group_b = 0;
  long contacts = 0;
  Eigen::Vector3d mean_abs_normal = Eigen::Vector3d::Zero();      // mean |Fn| per component, N
  Eigen::Vector3d mean_abs_tangential = Eigen::Vector3d::Zero();  // mean |Ft| per component, N
  double mean_normal = 0;     // mean |Fn|, N
  double mean_overlap = 0;    // m
  double max_overlap = 0;     // m
};

// One sphere-sphere contact of a step for which records were requested (force on the sphere
// of group_a from the one of group_b).
struct ContactRecord {
  int group_a = 0, group_b = 0;
  Eigen::Vector3d normal_force = Eigen::Vector3d::Zero();      // N
  Eigen::Vector3d tangential_force = Eigen::Vector3d::Zero();  // N
  double overlap = 0;                                          // m
};

struct StepStats {
  double time = 0;
  long step = 0;
  std::vector<GroupEnergy> energy;     // one entry per group present, ascending group
  std::vector<PairTypeStats> contacts; // one entry per pair type with contacts
  double max_speed = 0;                // m/s, largest body speed
  double kinetic_energy = 0;           // J, all bodies, translational + rotational
};

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_SNAPSHOT_H_
