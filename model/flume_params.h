// FlumeParams: every number of the paper's flume experiment (Table 1) and of how a case is run,
// with SI units, and the named presets (paper, standard, medium, quick, tiny).
//
// Each field has a snake_case name with its unit as suffix (the same names in case files, the
// API and result.json); ApplyOverride sets one by that name. Validate() names the bad field.
#ifndef DEMSVC_MODEL_FLUME_PARAMS_H_
#define DEMSVC_MODEL_FLUME_PARAMS_H_

#include <string>
#include <string_view>
#include <vector>

#include "model/limits.h"
#include "model/status.h"

namespace dem::scenario {

struct FlumeParams {
  // --- Table 1 ---
  double fine_diameter_m = 0.004;       // fine base sphere diameter
  double coarse_diameter_m = 0.014;     // coarse base sphere diameter
  double density_kg_m3 = 2100;          // particle density
  double shear_modulus_pa = 1.0e9;      // G (particles and walls)
  double poisson_ratio = 0.26;
  double restitution = 0.40;            // e, all pairs
  double friction_particle = 0.42;      // mu_pp
  double friction_wall = 0.44;          // mu_ps, particle-chute and particle-base plate
  double rolling_friction = 0.05;       // mu_pr (EDEM's CDT rolling model)
  double total_mass_kg = 30;            // M, coarse + fine
  double chute_length_m = 1.8;
  double chute_width_m = 0.35;          // also the box's width
  double chute_wall_height_m = 0.3;
  double plate_length_m = 3.0;          // along the flow, from the toe line
  double plate_width_m = 2.0;
  double box_length_m = 0.4;            // along the chute, from its top end to the gate
  double box_height_m = 0.2;            // normal to the chute floor (the box's lid)
  double volume_ratio = 46.9;           // coarse / fine particle volume
  // A rigid barrier across the base plate (a wall named "barrier": its force and torque are in
  // timeseries.csv and summary.json): its distance from the toe line along the plate, m (0:
  // none), and its height, m.
  double barrier_distance_m = 0;
  double barrier_height_m = 0.1;

  // --- how the case is run ---
  // Time step as a fraction of the Rayleigh time of the fine base sphere (the engine's default
  // is 0.2; the flume's 0.3 since session 22: with the contact onset time the deposits agree
  // with 0.1 and 0.2 within the replicates' scatter in a third fewer steps, docs/flume.md
  // "Time step"). The paper's dt (6.26616e-5 s) is not stable at G = 1 GPa; see DESIGN §3.
  double rayleigh_fraction = 0.3;
  // The fill is inserted without overlaps into the box lengthened upslope by this factor (a
  // random loose insertion cannot hold the whole mass in the box itself) and slides down
  // against the gate while it settles; the lid keeps it under box_height_m.
  double fill_length_factor = 3.0;
  // 1: the fill is inserted at the sites of a cubic lattice per particle kind (bounding
  // diameter + gap apart, taken in a random order) instead of at uniform random positions: a
  // denser fill, which fits a shorter channel (fill_length_factor) and so settles sooner.
  // 0 (default): at random.
  double fill_lattice = 0;
  // m/s: the fill is inserted moving down the chute at this speed (0: at rest), so that a
  // fill inserted near the gate still meets it as one that slid down a longer channel would.
  double fill_speed_m_s = 0;
  // Local non-viscous damping of the bodies' loads while the fill settles, in [0, 1) (0: none):
  // settles in fewer steps; off from the gate's opening on (docs/flume.md). It starts once
  // the kinetic energy per body has fallen to settle_damping_onset times the rest threshold
  // (1/2 m rest_speed^2), so the fill falls and slides undamped and only its last jostling is
  // damped.
  double settle_damping = 0;
  double settle_damping_onset = 100;
  double settle_max_time_s = 3.0;       // settling ends at rest or here
  double rest_speed_m_s = 0.01;         // at rest: RMS body speed below this ...
  double rest_sustain_s = 0.1;          // ... for this long
  double min_run_time_s = 0.5;          // the run never ends at rest before this (s after the gate)
  double max_run_time_s = 10.0;         // the run ends here if not at rest
  double sample_interval_s = 0.01;      // time-series rows
  double snapshot_interval_s = 0.1;     // particle snapshots (VTK); 0 = first and last only

  Status Validate() const;
};

// A case's replicate is at most 1e6 and its packing seed at most 2^53 (exact in a JSON
// number), in case files and at demd alike.
inline constexpr int kMaxReplicate = 1000000;
inline constexpr long long kMaxSeed = 1LL << 53;

// What a case implies, from its numbers alone (no clump is built): demd refuses at submission
// what the worker would refuse before allocating, with the same figures.
struct CaseSize {
  double fine_bodies = 0, coarse_bodies = 0;  // the fill's clumps (rounded to whole bodies)
  double bodies_unrounded = 0;                // their sum before rounding
  double spheres = 0;                         // 4 per clump
  double time_step_s = 0;                     // rayleigh_fraction x the fine sphere's Rayleigh time
  double steps = 0;                           // upper bound: settle cap + run cap
  double sphere_steps = 0;
  double memory_bytes = 0;                    // kBytesPerSphere per sphere
  double seconds_per_thread = 0;              // at kSphereStepsPerThread (an upper bound)
  double snapshots = 0;                       // particle snapshots (VTP), at most one a step
  double output_bytes = 0;                    // the case's files, at most
};
// What a particle snapshot costs on disk per sphere (ASCII VTP: the medium preset's are 385
// bytes a sphere), and a time-series row (timeseries.csv and case_series.csv together).
inline constexpr double kSnapshotBytesPerSphere = 400;
inline constexpr double kRowBytes = 600;
// At most this many snapshots and this many bytes of files a case.
inline constexpr double kMaxSnapshots = 10000;
inline constexpr double kMaxOutputBytes = 2e11;
// A fine clump (four spheres of radius r, a regular tetrahedron of edge r) has the union volume
// kFineClumpUnitVolume r^3 (the engine's clump integration; FlumeTest checks the value), and a
// coarse one volume_ratio times a fine one's.
inline constexpr double kFineClumpUnitVolume = 11.16633501;
// Sphere-steps per second and thread of a flume run on the project's machine (measured with
// the quick preset; an estimate is only as good as this figure on another machine).
inline constexpr double kSphereStepsPerThread = 5e6;
// Limits: at most 1e8 clumps in a fill (the insertion's), and the engine's (worker/engine/
// limits.h: 1e7 spheres, 1e13 sphere-steps).
inline constexpr double kMaxFillBodies = 1e8;
CaseSize EstimateSize(double stone_pct, const FlumeParams& p);
// InvalidArgument when the size passes a limit (or holds no particle), naming the fields that
// set it, the estimate and the limit. `p` must be valid (FlumeParams::Validate).
Status CheckSize(double stone_pct, const FlumeParams& p);
// Part of CheckSize: whether the fill can fit its region at all (each clump within it along
// every axis, their bounding spheres within its volume, and with fill_lattice 1 as many
// lattice sites as clumps), from lower bounds on the clumps' bounding radii: what it refuses,
// the worker's insertion would fail on.
Status CheckFill(double stone_pct, const FlumeParams& p, const CaseSize& s);

// A named set of changes to Table 1.
struct Preset {
  std::string name;
  std::string summary;  // one line: what it changes and why
  FlumeParams params;
};

// The preset of a case that names none (a case file, a request to demd, demctl without
// --preset): the one place that says which.
inline constexpr const char* kDefaultPreset = "quick";

// Presets in order: paper, standard, medium, quick, tiny.
const std::vector<Preset>& Presets();
// Their names, comma-separated in that order ("paper, standard, ...").
std::string PresetNames();
// nullptr if there is no preset of that name.
const Preset* FindPreset(std::string_view name);

// The (name, value) pairs of every field, in declaration order.
std::vector<std::pair<std::string, double>> ParamList(const FlumeParams& p);
// Sets a field by name; InvalidArgument naming it if unknown.
Status ApplyOverride(FlumeParams* p, std::string_view name, double value);

// Lines saying where `p` differs from Table 1 (the paper preset), e.g.
// "shear_modulus_pa: 1e+07 (Table 1: 1e+09)".
std::vector<std::string> DescribeChanges(const FlumeParams& p);

}  // namespace dem::scenario

#endif  // DEMSVC_MODEL_FLUME_PARAMS_H_
