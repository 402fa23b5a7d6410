#include "worker/analysis/time_series.h"

#include <cmath>
#include <limits>

namespace dem::analysis {

Arrival MassArrived(const Snapshot& snap, double toe_y, double plate_z, int fine_group,
                    int coarse_group) {
  Arrival a;
  a.time = snap.time;
  for (const BodyState& b : snap.bodies) {
    if (b.position.y() < toe_y || b.position.z() < plate_z) continue;
    if (b.group == fine_group) a.fine += b.mass;
    if (b.group == coarse_group) a.coarse += b.mass;
  }
  return a;
}

double DivergenceTime(const std::vector<Arrival>& series, double threshold) {
  for (const Arrival& a : series)
    if (std::abs(a.coarse - a.fine) > threshold) return a.time;
  return std::numeric_limits<double>::quiet_NaN();
}

CaseSample SampleFromStats(const StepStats& st, const Arrival& arrived, int fine_group,
                           int coarse_group) {
  CaseSample s;
  s.time = st.time;
  s.arrived = arrived;
  for (const GroupEnergy& e : st.energy) {
    if (e.bodies == 0) continue;
    if (e.group == fine_group) {
      s.ke_trans_fine = e.translational / e.bodies;
      s.ke_rot_fine = e.rotational / e.bodies;
    } else if (e.group == coarse_group) {
      s.ke_trans_coarse = e.translational / e.bodies;
      s.ke_rot_coarse = e.rotational / e.bodies;
    }
  }
  for (const PairTypeStats& p : st.contacts) {
    int slot = -1;
    if (p.group_a == fine_group && p.group_b == fine_group) slot = 0;
    if (p.group_a == coarse_group && p.group_b == coarse_group) slot = 1;
    if ((p.group_a == fine_group && p.group_b == coarse_group) ||
        (p.group_a == coarse_group && p.group_b == fine_group))
      slot = 2;
    if (slot < 0) continue;
    CaseSample::Pair& q = s.pairs[slot];
    q.contacts = p.contacts;
    for (int k = 0; k < 3; ++k) {
      q.fn[k] = p.mean_abs_normal[k];
      q.ft[k] = p.mean_abs_tangential[k];
    }
    q.overlap = p.mean_overlap;
  }
  return s;
}

}  // namespace dem::analysis
