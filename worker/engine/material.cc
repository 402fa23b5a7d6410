#include "worker/engine/material.h"

#include "worker/engine/restitution.h"

#include <cmath>
#include <sstream>

namespace dem {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

Status Material::Validate() const {
  if (!(density > 0) || !std::isfinite(density))
    return Status::InvalidArgument("density must be > 0 kg/m^3, got " + Num(density));
  if (!(shear_modulus > 0) || !std::isfinite(shear_modulus))
    return Status::InvalidArgument("shear_modulus must be > 0 Pa, got " + Num(shear_modulus));
  if (!(poisson_ratio >= 0 && poisson_ratio < 0.5))
    return Status::InvalidArgument("poisson_ratio must be in [0, 0.5), got " + Num(poisson_ratio));
  return Status::Ok();
}

Status InteractionProps::Validate() const {
  if (!(restitution > 0 && restitution <= 1))
    return Status::InvalidArgument("restitution must be in (0, 1], got " + Num(restitution));
  if (!(sliding_friction >= 0) || !std::isfinite(sliding_friction))
    return Status::InvalidArgument("sliding_friction must be >= 0, got " + Num(sliding_friction));
  if (!(rolling_friction >= 0) || !std::isfinite(rolling_friction))
    return Status::InvalidArgument("rolling_friction must be >= 0, got " + Num(rolling_friction));
  if (!(rolling_damping >= 0 && rolling_damping <= 1))
    return Status::InvalidArgument("rolling_damping must be in [0, 1], got " +
                                   Num(rolling_damping));
  return Status::Ok();
}

int MaterialTable::Add(const Material& m) {
  materials_.push_back(m);
  for (auto& row : pair_index_) row.push_back(-1);
  pair_index_.emplace_back(materials_.size(), -1);
  return size() - 1;
}

void MaterialTable::SetInteraction(int a, int b, const InteractionProps& p) {
  int idx = pair_index_[a][b];
  if (idx < 0) {
    idx = static_cast<int>(pairs_.size());
    pairs_.push_back(p);
  } else {
    pairs_[idx] = p;
  }
  pair_index_[a][b] = pair_index_[b][a] = idx;
}

const InteractionProps& MaterialTable::interaction(int a, int b) const {
  const int idx = pair_index_[a][b];
  return idx < 0 ? default_ : pairs_[idx];
}

Status MaterialTable::Validate() const {
  if (materials_.empty()) return Status::InvalidArgument("materials: at least one is required");
  for (int i = 0; i < size(); ++i)
    DEM_RETURN_IF_ERROR(materials_[i].Validate().WithPrefix("materials[" + std::to_string(i) +
                                                            "] (" + materials_[i].name + ")"));
  for (int a = 0; a < size(); ++a)
    for (int b = a; b < size(); ++b)
      DEM_RETURN_IF_ERROR(interaction(a, b).Validate().WithPrefix(
          "interaction " + materials_[a].name + "-" + materials_[b].name));
  return Status::Ok();
}

double DampingFactor(double restitution) {
  const double ln_e = std::log(restitution);
  const double beta = ln_e / std::sqrt(ln_e * ln_e + M_PI * M_PI);
  return -2.0 * std::sqrt(5.0 / 6.0) * beta;
}

std::vector<PairCoeffs> MaterialTable::BuildPairTable(bool calibrate_restitution,
                                                      bool allow_tensile) const {
  const int n = size();
  std::vector<PairCoeffs> table(n * n);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      const Material& ma = materials_[a];
      const Material& mb = materials_[b];
      const InteractionProps& p = interaction(a, b);
      PairCoeffs& c = table[a * n + b];
      c.e_star = 1.0 / ((1 - ma.poisson_ratio * ma.poisson_ratio) / ma.YoungsModulus() +
                        (1 - mb.poisson_ratio * mb.poisson_ratio) / mb.YoungsModulus());
      c.g_star = 1.0 / ((2 - ma.poisson_ratio) / ma.shear_modulus +
                        (2 - mb.poisson_ratio) / mb.shear_modulus);
      c.damp = calibrate_restitution ? CalibratedDampingFactor(p.restitution, allow_tensile)
                                     : DampingFactor(p.restitution);
      c.damp_ratio_t = std::sqrt(4.0 * c.g_star / c.e_star);
      c.mu_s = p.sliding_friction;
      c.mu_r = p.rolling_friction;
      c.rolling = p.rolling_friction > 0 ? p.rolling_model : RollingModel::kNone;
      c.rolling_damping = p.rolling_damping;
    }
  }
  return table;
}

}  // namespace dem
