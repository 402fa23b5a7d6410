// Footprint: the plan view of a deposit on a square grid, its connected parts and its outline.
//
// A cell is occupied when its square meets the projected disk of some sphere (the disk of
// radius r around the sphere's (x, y)); parts are 8-connected sets of occupied cells. That
// test is generous on purpose, so that touching particles always share a part, but it dilates
// the footprint by about half a cell. The outline of a part is therefore drawn from the cells
// of the part whose centre lies inside some disk: the marching-squares contour of their
// indicator at the cell centres (level 1/2, holes filled), which runs along cell edges with
// corners cut. It is within half a cell of the true edge either way, so the area it encloses
// is an unbiased estimate of the plan area.
#ifndef DEMSVC_WORKER_ANALYSIS_FOOTPRINT_H_
#define DEMSVC_WORKER_ANALYSIS_FOOTPRINT_H_

#include <cstdint>
#include <vector>

namespace dem::analysis {

struct Point2 {
  double x = 0, y = 0;
};

// A disk in plan view that belongs to a particle.
struct Disk {
  double x = 0, y = 0, r = 0;  // m
  int particle = 0;            // caller's index
};

class Footprint {
 public:
  // Grid covering [x0, x1] x [y0, y1] with square cells of side `cell` (m).
  Footprint(double x0, double y0, double x1, double y1, double cell);

  void Add(const Disk& d);

  // Labels the 8-connected parts; returns how many (labels 1..n; 0 = empty).
  int Label();
  // Label of the cell holding (x, y) (0 if outside or empty). After Label().
  int LabelAt(double x, double y) const;
  // Particles whose disks touch part `label`.
  const std::vector<int>& Particles(int label) const { return particles_[label]; }
  int CellCount(int label) const { return cell_count_[label]; }

  // Outer boundary of part `label` (counter-clockwise, first vertex not repeated).
  std::vector<Point2> Outline(int label) const;

  double cell() const { return cell_; }

 private:
  int Index(int i, int j) const { return j * nx_ + i; }
  double x0_, y0_, cell_;
  int nx_, ny_;
  std::vector<uint8_t> occupied_;  // the square meets a disk
  std::vector<uint8_t> covered_;   // the centre lies in a disk
  std::vector<int> label_;
  std::vector<std::vector<int>> particles_;
  std::vector<int> cell_count_;
  std::vector<Disk> disks_;
};

// Shoelace area (positive for counter-clockwise), m^2.
double PolygonArea(const std::vector<Point2>& p);

}  // namespace dem::analysis

#endif  // DEMSVC_WORKER_ANALYSIS_FOOTPRINT_H_
