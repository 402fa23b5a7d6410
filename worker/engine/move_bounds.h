// When the neighbour lists must be rebuilt: bounds on how far spheres have moved relative to
// one another since the lists were built.
//
// The sphere-sphere list holds every pair closer than r_i + r_j + skin at the build. A pair
// that was not listed can touch only once |d_i - d_j| > skin, for the displacements d_i, d_j
// since the build of two spheres of different bodies (spheres of one clump are never listed).
// The classic rule, 2 max |d| > skin, bounds |d_i - d_j| by |d_i| + |d_j|: in a flow that
// moves at 3.5 m/s it rebuilds every 7 steps however little the grains move against their
// neighbours. Three bounds here, each an upper bound on max |d_i - d_j| over the pairs it
// covers, and each independent of the order the spheres are added in (min, max: the same
// rebuild steps for any thread count):
//   - the two largest |d| of different bodies, summed (Moves::PairBound): what one fast body
//     thrown clear leaves;
//   - the diagonal of the box around every d (Moves::PairBound): a layer sliding over one at
//     rest gives about v t against the sum's 2 v t;
//   - by blocks (MoveBlocks): space cut into cubes of side B at the build, each body (a clump
//     or a free sphere) in the one that holds its reference point (a clump's first sphere);
//     every sphere of a body was within delta of that point, so two spheres of bodies whose
//     blocks are not neighbours (their indices differ by 2 or more on some axis) were more than
//     B - 2 delta apart along it, and cannot touch while 2 max |d| <= B - 2 (delta + r_max);
//     two spheres of neighbouring blocks (or of one) are covered by the diagonal of the box
//     around the d of both blocks' spheres. Grains move with their neighbours: in the medium
//     flume 0.2-1.2 s after the gate, the worst such diagonal of velocities over 20-40 mm
//     blocks was 0.37-0.48 of the whole flow's box.
#ifndef DEMSVC_WORKER_ENGINE_MOVE_BOUNDS_H_
#define DEMSVC_WORKER_ENGINE_MOVE_BOUNDS_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "worker/engine/vec3.h"

namespace dem {

// The box around a set of displacements (empty: lo > hi).
struct MoveBox {
  static constexpr double kInf = __builtin_inf();
  Vec3 lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  void Add(Vec3 d) {
    lo = {std::min(lo.x, d.x), std::min(lo.y, d.y), std::min(lo.z, d.z)};
    hi = {std::max(hi.x, d.x), std::max(hi.y, d.y), std::max(hi.z, d.z)};
  }
  void Merge(const MoveBox& o) {
    lo = {std::min(lo.x, o.lo.x), std::min(lo.y, o.lo.y), std::min(lo.z, o.lo.z)};
    hi = {std::max(hi.x, o.hi.x), std::max(hi.y, o.hi.y), std::max(hi.z, o.hi.z)};
  }
  bool empty() const { return !(hi.x >= lo.x); }
  // The box's diagonal (0 when empty). NaN when a displacement is infinite (a sphere's
  // reference at infinity means "rebuild now"): callers compare with `!(x <= limit)`.
  double Diagonal() const { return empty() ? 0.0 : Norm(hi - lo); }
};

// Every sphere's displacement, globally.
struct Moves {
  double first2 = 0, second2 = 0;  // squared |d|: the largest, the largest of another body
  MoveBox box;
  // The least over bodies of their wall gap (MoveBlocks::Assign) less their largest |d|: no
  // sphere can touch a primitive missing from its wall row while the walls have moved less.
  double wall_slack = MoveBox::kInf;

  // One sphere's displacement.
  void AddDisplacement(Vec3 d) { box.Add(d); }
  // One body's largest squared |d| over its spheres (once per body).
  void AddBody(double max2) {
    if (max2 > first2) {
      second2 = first2;
      first2 = max2;
    } else if (max2 > second2) {
      second2 = max2;
    }
  }
  void Merge(const Moves& o) {
    AddBody(o.first2);
    AddBody(o.second2);
    box.Merge(o.box);
    wall_slack = std::min(wall_slack, o.wall_slack);
  }
  // The largest |d|.
  double Largest() const { return std::sqrt(first2); }
  // An upper bound on |d_i - d_j| over spheres of different bodies: the smaller of the sum
  // and the diagonal (a NaN diagonal gives way to the sum, then infinite).
  double PairBound() const {
    const double sum = std::sqrt(first2) + std::sqrt(second2);
    const double diag = box.Diagonal();
    return diag < sum ? diag : sum;
  }
};

// The block bound, over "units" (the engine's bodies, numbered as it likes). Assign() at each
// build, then per step Begin(), an Adder in each thread for its units, and NearBound().
class MoveBlocks {
 public:
  // Cuts space into cubes of side `side` and puts unit u in the one that holds ref[u], where
  // every sphere of a unit lies within `reach` (its distance to ref at the build plus its
  // radius) of ref[u]. `spheres` and `clumps` are the engine's counts, for assigned().
  // `wall_gap[u]`: how far unit u may move before a sphere of it can touch a primitive its
  // wall row lacks (for Moves::wall_slack).
  void Assign(const std::vector<Vec3>& ref, const std::vector<double>& wall_gap, double side,
              double reach, int threads, size_t spheres, size_t clumps);
  // Whether Assign has run for these counts since the last Invalidate (bodies re-ordered,
  // added or removed).
  bool assigned(size_t spheres, size_t clumps) const {
    return valid_ && spheres == spheres_ && clumps == clumps_;
  }
  void Invalidate() { valid_ = false; }
  // Empties every thread's boxes (before they add).
  void Begin(int threads);
  // One thread's adder: keeps the displacements of the block it is in until a unit of another
  // block comes (consecutive units mostly share one: writing each through to memory made the
  // loop wait on its own stores). The destructor writes out the last one.
  class Adder {
   public:
    Adder(MoveBlocks* m, int thread)
        : of_(m->block_of_.data()),
          gap_(m->wall_gap_.data()),
          out_(m->box_[thread].data()),
          top_(&m->top_[thread]) {}
    ~Adder() {
      if (cur_ >= 0) out_[cur_].Merge(run_);
      top_->AddBody(first2_);
      top_->AddBody(second2_);
      top_->wall_slack = std::min(top_->wall_slack, slack_);
    }
    // Unit u's spheres' displacements: their box, and the largest squared |d| among them (one
    // body's).
    void Add(int u, const MoveBox& box, double max2) {
      Block(u);
      run_.Merge(box);
      Body(u, max2);
    }
    // Unit u is one free sphere displaced by d.
    void AddSphere(int u, Vec3 d) {
      Block(u);
      run_.Add(d);
      Body(u, Norm2(d));
    }

   private:
    void Block(int u) {
      const int id = of_[u];
      if (id == cur_) return;
      if (cur_ >= 0) out_[cur_].Merge(run_);
      cur_ = id;
      run_ = MoveBox{};
    }
    // The thread's two largest over all its bodies (not per block: a maximum that restarts
    // from 0 at every block made the comparisons unpredictable).
    void Body(int u, double max2) {
      slack_ = std::min(slack_, gap_[u] - std::sqrt(max2));
      if (max2 > second2_) {
        if (max2 > first2_) {
          second2_ = first2_;
          first2_ = max2;
        } else {
          second2_ = max2;
        }
      }
    }
    const int* of_;
    const double* gap_;
    MoveBox* out_;
    Moves* top_;
    int cur_ = -1;
    MoveBox run_;
    double first2_ = 0, second2_ = 0, slack_ = MoveBox::kInf;
  };
  // The largest diagonal of the box around the displacements of two neighbouring blocks (or
  // of one that holds two units or more: a lone clump's spinning members never meet each
  // other), over all of them; NaN when some displacement is infinite. Also gathers every
  // block's into global().
  double NearBound(int threads);
  // After NearBound: every unit's displacements together (the global bounds).
  const Moves& global() const { return global_; }
  // Spheres of blocks that are not neighbours cannot touch while the largest |d| is at most
  // this: side / 2 - reach, less a margin for the rounding of the block indices.
  double far_limit() const { return far_limit_; }
  size_t blocks() const { return cells_.size(); }

 private:
  struct Key {
    int x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  int Find(Key k) const;
  int Insert(Key k);

  bool valid_ = false;
  size_t spheres_ = 0, clumps_ = 0;
  double far_limit_ = 0;
  std::vector<int> block_of_;  // per unit
  std::vector<double> wall_gap_;  // per unit
  std::vector<Key> cells_;     // per block
  std::vector<int> forward_;   // per block, 13 ids of its forward neighbours (-1: none)
  std::vector<uint8_t> shared_;  // per block, 1 if it holds two units or more
  std::vector<int> table_;     // open-addressed hash of the blocks, -1 empty
  uint32_t mask_ = 0;
  int bits_ = 0;
  std::vector<std::vector<MoveBox>> box_;  // [thread][block]
  std::vector<Moves> top_;                 // [thread]: its bodies' two largest squared |d|
  Moves global_;
};

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_MOVE_BOUNDS_H_
