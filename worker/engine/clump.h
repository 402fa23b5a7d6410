// Rigid clumps of overlapping spheres and their mass properties.
//
// The mass, centre of mass and inertia tensor are those of the UNION of the spheres (overlaps
// counted once), integrated by exact radial intervals along rays from each sphere's centre and
// a Gauss-Legendre x trapezoid quadrature over directions; the angular resolution is doubled
// until two successive estimates of every quantity agree within the requested tolerance.
// Exact (to rounding) for one sphere and for spheres that do not overlap.
#ifndef DEMSVC_WORKER_ENGINE_CLUMP_H_
#define DEMSVC_WORKER_ENGINE_CLUMP_H_

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "model/status.h"

namespace dem {

struct SphereSpec {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // m, in the template's own frame
  double radius = 0.0;                                // m
};

// A particle shape: 1..N spheres in any frame (the engine moves it to principal axes).
struct ClumpTemplate {
  std::string name = "particle";
  std::vector<SphereSpec> spheres;
  Status Validate() const;
};

struct MassProperties {
  double volume = 0;                                   // m^3 (union of the spheres)
  double mass = 0;                                     // kg
  Eigen::Vector3d center = Eigen::Vector3d::Zero();    // centre of mass in the template frame, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();   // about the centre, template axes, kg m^2
  Eigen::Vector3d principal = Eigen::Vector3d::Zero(); // principal moments, ascending, kg m^2
  // Rotation from principal (body) axes to template axes: x_template = center + axes * x_body.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  double relative_error = 0;  // bound estimate: largest change at the last refinement
};

// Union-of-spheres mass properties at uniform density (kg/m^3); `tolerance` bounds the
// relative change between the last two refinements (default 1e-6).
Result<MassProperties> ComputeMassProperties(const ClumpTemplate& t, double density,
                                             double tolerance = 1e-6);

// A template prepared for the engine: spheres relative to the centre of mass, in principal axes.
struct PreparedClump {
  ClumpTemplate source;
  MassProperties props;
  std::vector<Eigen::Vector3d> body_offsets;  // sphere centres in the body (principal) frame
  std::vector<double> radii;
  double bounding_radius = 0;  // max |offset| + radius, m
  double min_radius = 0;       // smallest sphere, m
  // A copy of another template scaled by `scale` (Simulation::AddScaledTemplate): its id, else
  // -1 for a template prepared from its own spheres.
  int base_template = -1;
  double scale = 1.0;
};

// `base` with every length times `scale` (> 0): centres and radii, the volume and mass times
// scale^3, the inertia times scale^5, the axes kept. Exact scaling of the union's integrals.
PreparedClump ScalePreparedClump(const PreparedClump& base, double scale);

// The diameter of the sphere of the template's volume, (6 V / pi)^(1/3), m.
double EquivalentDiameter(const PreparedClump& pc);

Result<PreparedClump> PrepareClump(const ClumpTemplate& t, double density,
                                   double tolerance = 1e-6);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_CLUMP_H_
