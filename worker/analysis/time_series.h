// Time-series measures of a run (DESIGN §4, the paper's §3.4-3.5): mass arrived on the base
// plate over time, coarse and fine, and the divergence time; mean kinetic energy per particle
// and mean contact forces per pair type come from the engine's StepStats (see CaseSample).
#ifndef DEMSVC_WORKER_ANALYSIS_TIME_SERIES_H_
#define DEMSVC_WORKER_ANALYSIS_TIME_SERIES_H_

#include <vector>

#include "worker/engine/snapshot.h"

namespace dem::analysis {

// Mass whose centre of mass has passed the toe line (y >= toe_y) and is not below the plate's
// surface, kg.
struct Arrival {
  double time = 0;  // s
  double fine = 0, coarse = 0;
};
Arrival MassArrived(const Snapshot& snap, double toe_y, double plate_z, int fine_group,
                    int coarse_group);

// First sample time at which |coarse - fine| exceeds `threshold` (kg); NaN if never.
double DivergenceTime(const std::vector<Arrival>& series, double threshold);

// One row of the case's time series: what the engine reports, per particle.
struct CaseSample {
  double time = 0;  // s after the gate opened
  Arrival arrived;
  double ke_trans_fine = 0, ke_rot_fine = 0;      // J per fine particle (mean)
  double ke_trans_coarse = 0, ke_rot_coarse = 0;  // J per coarse particle
  // Per pair type: fine-fine, coarse-coarse, fine-coarse (index 0, 1, 2).
  struct Pair {
    long contacts = 0;
    double fn[3] = {0, 0, 0};  // mean |Fn| component x, y, z, N
    double ft[3] = {0, 0, 0};  // mean |Ft| component, N
    double overlap = 0;        // mean overlap, m
  } pairs[3];
};
CaseSample SampleFromStats(const StepStats& st, const Arrival& arrived, int fine_group,
                           int coarse_group);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_TIME_SERIES_H_
