// Deposit analysis (DESIGN §4, the paper's §3.2-3.4): what a particle snapshot says about the
// material that came to rest on the base plate.
//
// Frame: y along the flow, z up, x lateral; the toe line is y = toe_y on the plate's top
// surface z = plate_z. Definitions (also written into result.json's "definitions"):
//   on the plate     a body whose centre of mass lies over the plate (toe_y <= y <= toe_y +
//                    plate_length, |x - plate_x| <= plate_width / 2) and not below its surface
//   footprint        plan-view grid of side cell_size; a cell is occupied when it meets the
//                    projected disk of a sphere of a body on the plate (footprint.h)
//   main deposit     the 8-connected part of the footprint with the most mass; the other parts
//                    are strays and count only in deposited mass and the bands
//   runout           front edge of the main deposit (largest y + r of its spheres) - toe_y
//   width            largest x + r minus smallest x - r over the main deposit's spheres
//   max thickness    highest sphere top of the main deposit above plate_z
//   area, outline    the main deposit's outer outline (marching squares at cell centres, holes
//                    filled) and the area it encloses
//   accumulation angle (eq. 19) the deposit seen along the flow: its silhouette z(x) (highest
//                    sphere surface over each column of width cell_size); on each flank of the
//                    crest the columns with fit_low h <= z <= fit_high h (h = crest height) are
//                    fitted with a line z = k x + b; angle = atan|k|
//   bands            volume (mass / density) of the bodies on the plate by centre of mass, in
//                    bands of band_width from the toe, split by group
//   critical distance L_c: going out from the toe, the first band centre where the coarse
//                    share of the coarse volume on the plate overtakes the fine share of the
//                    fine volume (interpolated linearly between band centres); NaN if never
#ifndef DEMSVC_WORKER_ANALYSIS_DEPOSIT_H_
#define DEMSVC_WORKER_ANALYSIS_DEPOSIT_H_

#include <string>
#include <utility>
#include <vector>

#include "worker/analysis/footprint.h"
#include "worker/engine/snapshot.h"

namespace dem::analysis {

struct DepositOptions {
  double toe_y = 0;            // m, the toe line
  double plate_z = 0;          // m, top surface of the base plate
  double plate_x = 0;          // m, the plate's centre line
  double plate_length = 3.0;   // m along y from the toe
  double plate_width = 2.0;    // m along x
  double cell_size = 0.01;     // m, footprint grid
  double fit_low = 0.2;        // fraction of the crest height where the flank fit starts
  double fit_high = 0.8;       // ... and ends
  double band_width = 0.15;    // m
  int min_bands = 10;          // A1..A10 at least; more when the deposit reaches further
  double density = 2100;       // kg/m^3, for volumes
  int fine_group = 0;
  int coarse_group = 1;
};

struct FlankFit {
  double angle_deg = 0;   // NaN when fewer than 3 columns fall in the fit range
  double slope = 0;       // k (dz/dx)
  double r2 = 0;
  int points = 0;
  double x_from = 0, x_to = 0;  // m, the fitted columns' range
};

struct Band {
  double from = 0, to = 0;           // m from the toe
  double fine_volume = 0, coarse_volume = 0;  // m^3
};

// A flank fit's and a band's fields under the one set of names that result.json and the API's
// FlankFit and Band messages share (issue 19: result.json's "columns" was the API's "points").
std::vector<std::pair<const char*, double>> FlankFitFields(const FlankFit& f);
std::vector<std::pair<const char*, double>> BandFields(const Band& b);

struct DepositResult {
  double deposited_mass = 0;         // kg of bodies on the plate (strays included)
  double deposited_mass_fine = 0, deposited_mass_coarse = 0;
  double main_mass = 0;              // kg in the main deposit
  int stray_bodies = 0;              // bodies on the plate outside the main deposit
  double runout = 0;                 // m
  double width = 0;                  // m
  double max_thickness = 0;          // m
  double area = 0;                   // m^2
  std::vector<Point2> outline;       // m, plan coordinates (x, y), counter-clockwise
  FlankFit pos_x, neg_x;             // +x and -x flanks
  double crest_x = 0;                // m, where the silhouette is highest
  std::vector<Band> bands;
  double critical_distance = 0;      // m from the toe, NaN if the shares never cross
  bool empty = true;                 // nothing on the plate
};

DepositResult AnalyzeDeposit(const Snapshot& snap, const DepositOptions& o);

// The definitions above as short text lines, for result files.
std::vector<std::pair<std::string, std::string>> DepositDefinitions(const DepositOptions& o);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_DEPOSIT_H_
