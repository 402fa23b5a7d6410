#include "model/result_scalars.h"

namespace dem {
namespace {

constexpr ResultScalar kScalars[] = {
    {"runout_m", "m", "runout (toe line to the deposit's front)",
     "front edge of the main deposit (largest y + r of its spheres) minus the toe line", true},
    {"width_m", "m", "width", "largest x + r minus smallest x - r over the main deposit", true},
    {"max_thickness_m", "m", "maximum thickness",
     "highest sphere top of the main deposit above the plate", true},
    {"area_m2", "m^2", "plan area",
     "area inside the main deposit's outline (marching squares at the footprint's cell "
     "centres, holes filled)",
     true},
    {"angle_pos_x_deg", "deg", "static accumulation angle, +x flank",
     "atan|k| of a line fitted to the +x flank of the silhouette seen along the flow (eq. 19)",
     true},
    {"angle_neg_x_deg", "deg", "static accumulation angle, -x flank",
     "atan|k| of a line fitted to the -x flank of the silhouette seen along the flow (eq. 19)",
     true},
    {"angle_mean_deg", "deg", "static accumulation angle, mean of the flanks",
     "(angle_pos_x_deg + angle_neg_x_deg) / 2", false},
    {"crest_x_m", "m", "crest of the silhouette",
     "x of the highest column of the silhouette seen along the flow", false},
    {"critical_distance_m", "m", "critical distance L_c",
     "first band centre from the toe where the coarse share of the coarse volume exceeds the "
     "fine share of the fine volume; empty if never",
     true},
    {"deposited_mass_kg", "kg", "mass deposited on the base plate",
     "bodies whose centre of mass lies over the plate and not below it (strays included)",
     true},
    {"deposited_mass_fine_kg", "kg", "fine mass deposited on the plate",
     "deposited_mass_kg of the fine group", false},
    {"deposited_mass_coarse_kg", "kg", "coarse mass deposited on the plate",
     "deposited_mass_kg of the coarse group", false},
    {"main_deposit_mass_kg", "kg", "mass of the main deposit",
     "mass of the bodies in the 8-connected part of the footprint with the most mass", false},
    {"stray_bodies", "1", "stray bodies",
     "deposited bodies outside the main deposit", false},
    {"mass_lost_kg", "kg", "mass lost off the plate (removed)",
     "bodies that left the plate or the chute and were removed during the run", true},
    {"mass_lost_fine_kg", "kg", "fine mass lost off the plate", "mass_lost_kg of the fine group",
     false},
    {"mass_lost_coarse_kg", "kg", "coarse mass lost off the plate",
     "mass_lost_kg of the coarse group", false},
    {"divergence_time_s", "s", "coarse/fine divergence time",
     "first sample time at which |coarse - fine| mass arrived past the toe exceeds "
     "divergence_threshold_kg; empty if never",
     true},
    {"divergence_threshold_kg", "kg", "divergence threshold",
     "0.5 kg at 30 kg of fill, scaled with the total mass", false},
    {"barrier_peak_force_N", "N", "peak force on the barrier",
     "largest |F| the barrier carried in any step after the gate (barrier_distance_m > 0); "
     "empty without a barrier",
     false},
    {"barrier_peak_force_time_s", "s", "time of the barrier's peak force",
     "time after the gate of barrier_peak_force_N; empty without a barrier", false},
    {"barrier_impulse_N_s", "N s", "impulse on the barrier",
     "|integral of the barrier's force over the run after the gate|; empty without a barrier",
     false},
    {"total_mass_kg", "kg", "mass of the fill", "fine and coarse mass placed in the box", false},
    {"fine_bodies", "1", "fine particles", "fine clumps placed in the box", false},
    {"coarse_bodies", "1", "coarse particles", "coarse clumps placed in the box", false},
    {"run_time_s", "s", "simulated time after the gate",
     "simulated time from the gate's opening to the end of the run", false},
    {"settle_time_s", "s", "simulated settling time",
     "simulated time the fill settled in the closed box", false},
    {"time_step_s", "s", "time step", "the engine's time step", false},
    {"steps", "1", "steps", "engine steps, settling included", false},
    {"wall_time_s", "s", "wall time", "wall-clock time of the run on its worker", false},
};

}  // namespace

std::span<const ResultScalar> ResultScalars() { return kScalars; }

const ResultScalar* FindResultScalar(std::string_view name) {
  for (const ResultScalar& s : kScalars)
    if (name == s.name) return &s;
  return nullptr;
}

}  // namespace dem
