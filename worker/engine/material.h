// Materials and per-pair interaction properties.
//
// A Material holds bulk properties of one solid (particles or walls). The properties of a
// contact between two materials (restitution, friction, rolling model) belong to the pair and
// are set with MaterialTable::SetInteraction; a pair without its own entry uses the default
// InteractionProps. Walls have materials too, so particle-wall pairs are ordinary pairs.
#ifndef DEMSVC_WORKER_ENGINE_MATERIAL_H_
#define DEMSVC_WORKER_ENGINE_MATERIAL_H_

#include <string>
#include <vector>

#include "model/status.h"

namespace dem {

struct Material {
  std::string name = "material";
  double density = 2500.0;        // kg/m^3; unused for walls
  double shear_modulus = 1.0e7;   // G, Pa; Young's modulus E = 2G(1+nu)
  double poisson_ratio = 0.25;    // nu, dimensionless, in [0, 0.5)

  double YoungsModulus() const { return 2.0 * shear_modulus * (1.0 + poisson_ratio); }
  // Sets G from a Young's modulus E (Pa) at the current Poisson ratio.
  void SetYoungsModulus(double e) { shear_modulus = e / (2.0 * (1.0 + poisson_ratio)); }
  Status Validate() const;
};

enum class RollingModel {
  kNone,         // no rolling resistance
  kCdt,          // EDEM constant directional torque: tau_i = -mu_r Fn R_i w_i/|w_i|
  kCdtLiggghts,  // LIGGGHTS `cdt`: tau = -mu_r (kn dn) R* w_r/|w_r|, w_r = w_i - w_j in contact plane
  kEpsd,         // elastic-plastic spring-dashpot (Ai et al. 2011, LIGGGHTS epsd2)
};
// (Inline: the scene parser, which demd links without the engine, reads the names.)
inline const char* RollingModelName(RollingModel m) {
  switch (m) {
    case RollingModel::kNone: return "none";
    case RollingModel::kCdt: return "cdt";
    case RollingModel::kCdtLiggghts: return "cdt_liggghts";
    case RollingModel::kEpsd: return "epsd";
  }
  return "?";
}
// Parses "none", "cdt", "cdt_liggghts", "epsd"; false if the name is unknown.
inline bool ParseRollingModel(const std::string& name, RollingModel* out) {
  for (RollingModel m : {RollingModel::kNone, RollingModel::kCdt, RollingModel::kCdtLiggghts,
                         RollingModel::kEpsd}) {
    if (name == RollingModelName(m)) {
      *out = m;
      return true;
    }
  }
  return false;
}

struct InteractionProps {
  double restitution = 0.5;        // e, dimensionless, in (0, 1]
  double sliding_friction = 0.5;   // mu_s, dimensionless, >= 0
  double rolling_friction = 0.0;   // mu_r, dimensionless, >= 0 (lever arm fraction of R)
  RollingModel rolling_model = RollingModel::kCdt;
  double rolling_damping = 0.0;    // EPSD only: viscous damping ratio eta_r in [0, 1]
  Status Validate() const;
};

// Everything the contact kernel needs for one material pair, precomputed.
struct PairCoeffs {
  double e_star = 0;        // 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j, Pa
  double g_star = 0;        // 1/G* = (2-nu_i)/G_i + (2-nu_j)/G_j, Pa (DESIGN §3, corrected eq. 17)
  double damp = 0;          // -2 sqrt(5/6) beta >= 0, beta = ln e / sqrt(ln^2 e + pi^2)
  double damp_ratio_t = 0;  // sqrt(St/Sn) = sqrt(4 G*/E*): tangential over normal damping
  double mu_s = 0;          // sliding friction
  double mu_r = 0;          // rolling friction
  double rolling_damping = 0;
  RollingModel rolling = RollingModel::kNone;
};

class MaterialTable {
 public:
  // Adds a material and returns its id (0, 1, ...).
  int Add(const Material& m);
  // Sets the interaction of materials a and b (symmetric).
  void SetInteraction(int a, int b, const InteractionProps& p);
  void SetDefaultInteraction(const InteractionProps& p) { default_ = p; }

  int size() const { return static_cast<int>(materials_.size()); }
  const Material& material(int id) const { return materials_[id]; }
  const InteractionProps& interaction(int a, int b) const;

  // Validates every material and every pair; the message names the bad one.
  Status Validate() const;
  // Builds the flat coefficient table (size()^2 entries, row-major). With
  // `calibrate_restitution` the damping is chosen so that the realised restitution equals the
  // requested one (see restitution.h) for the given tensile setting.
  std::vector<PairCoeffs> BuildPairTable(bool calibrate_restitution = false,
                                         bool allow_tensile = false) const;

 private:
  std::vector<Material> materials_;
  std::vector<std::vector<int>> pair_index_;  // -1: default
  std::vector<InteractionProps> pairs_;
  InteractionProps default_;
};

// -2 sqrt(5/6) beta with beta = ln e / sqrt(ln^2 e + pi^2) (Tsuji et al. 1992, EDEM manual).
double DampingFactor(double restitution);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_MATERIAL_H_
