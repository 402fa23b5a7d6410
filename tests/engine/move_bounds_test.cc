// The rebuild rule's bounds (worker/engine/move_bounds.h): each covers every pair it claims to,
// on random displacement sets and against brute force; and, in a run, the lists built on them
// miss no contact while rebuilding far less often than the classic 2 max |d| > skin.
#include "worker/engine/move_bounds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "worker/engine/simulation.h"

namespace dem {
namespace {

// A body: its spheres' build positions, radii and displacements.
struct Body {
  std::vector<Vec3> x0, d;
  std::vector<double> r;
};

// Bodies of 1-4 spheres (radius 0.5-1 mm, within 1 mm of the first) in a box of 40 x 20 x
// `height` mm, displaced by a shear flow along x (0 at z = 0, `shear` at the top), `drift`
// along y for all, a random jitter of up to `jitter` per body and, for a fraction `flyers` of
// them, 3 x shear in a random direction.
std::vector<Body> RandomBodies(std::mt19937& rng, int n, double shear, double drift,
                               double jitter, double height = 0.02, double flyers = 0.005) {
  std::uniform_real_distribution<double> u(0, 1), s(-1, 1);
  std::vector<Body> bodies(n);
  for (Body& b : bodies) {
    const Vec3 c{0.04 * u(rng), 0.02 * u(rng), height * u(rng)};
    const int m = 1 + static_cast<int>(4 * u(rng)) % 4;
    Vec3 jit{jitter * s(rng), jitter * s(rng), jitter * s(rng)};
    if (u(rng) < flyers) jit = 3 * shear * Vec3{s(rng), s(rng), s(rng)};
    const double rot = 0.05 * s(rng);  // a small rotation about z
    for (int k = 0; k < m; ++k) {
      const Vec3 off = k == 0 ? Vec3{} : Vec3{0.6e-3 * s(rng), 0.6e-3 * s(rng), 0.6e-3 * s(rng)};
      const Vec3 x0 = c + off;
      b.x0.push_back(x0);
      b.r.push_back(0.5e-3 + 0.5e-3 * u(rng));
      const Vec3 spin{-rot * off.y, rot * off.x, 0};
      b.d.push_back(Vec3{shear * x0.z / height, drift, 0} + jit + spin);
    }
  }
  return bodies;
}

Moves GlobalMoves(const std::vector<Body>& bodies) {
  Moves m;
  for (const Body& b : bodies) {
    double max2 = 0;
    for (const Vec3& d : b.d) {
      m.AddDisplacement(d);
      max2 = std::max(max2, Norm2(d));
    }
    m.AddBody(max2);
  }
  return m;
}

double LargestPairMove(const std::vector<Body>& bodies) {
  double worst = 0;
  for (size_t a = 0; a < bodies.size(); ++a)
    for (size_t b = a + 1; b < bodies.size(); ++b)
      for (const Vec3& da : bodies[a].d)
        for (const Vec3& db : bodies[b].d) worst = std::max(worst, Norm(da - db));
  return worst;
}

TEST(MoveBoundsTest, PairBoundCoversEveryPairOfBodies) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    const auto bodies = RandomBodies(rng, 300, 1e-3 * (trial % 5), 2e-3 * (trial % 3), 1e-4);
    const Moves m = GlobalMoves(bodies);
    const double truth = LargestPairMove(bodies);
    EXPECT_GE(m.PairBound(), truth - 1e-15) << "trial " << trial;
    EXPECT_LE(m.PairBound(), 2 * m.Largest() + 1e-15);
  }
  // One body moved along the diagonal, the others jitter by 0.1 mm along each axis: the sum
  // of the two largest (1.1 mm) is below the box's diagonal (sqrt 3 x 0.677 mm).
  Moves lone;
  const double a = 1e-3 / std::sqrt(3.0);
  for (const Vec3 d : {Vec3{a, a, a}, Vec3{1e-4, 0, 0}, Vec3{-1e-4, 0, 0}, Vec3{0, 1e-4, 0},
                       Vec3{0, -1e-4, 0}, Vec3{0, 0, 1e-4}, Vec3{0, 0, -1e-4}}) {
    lone.AddDisplacement(d);
    lone.AddBody(Norm2(d));
  }
  EXPECT_NEAR(lone.PairBound(), 1.1e-3, 1e-15);
  // A layer sliding 1 mm over one at rest: the box's diagonal, half the sum.
  Moves layer;
  for (int k = 0; k < 10; ++k) {
    layer.AddDisplacement({k % 2 * 1e-3, 0, 0});
    layer.AddBody(k % 2 * 1e-6);
  }
  EXPECT_NEAR(layer.PairBound(), 1e-3, 1e-15);
  EXPECT_NEAR(layer.Largest(), 1e-3, 1e-15);
  // Everything moving together: nothing moved against anything.
  Moves all;
  for (int k = 0; k < 10; ++k) {
    all.AddDisplacement({3e-3, -1e-3, 2e-3});
    all.AddBody(14e-6);
  }
  EXPECT_EQ(all.PairBound(), 0.0);
  EXPECT_NEAR(all.Largest(), std::sqrt(14e-6), 1e-18);
}

TEST(MoveBoundsTest, AReferenceAtInfinityFailsEveryComparison) {
  const double inf = std::numeric_limits<double>::infinity();
  Moves m;
  m.AddDisplacement({-inf, 0, 0});
  m.AddBody(inf);
  EXPECT_FALSE(m.PairBound() <= 1.0);
  MoveBlocks blocks;
  blocks.Assign({{inf, 0, 0}, {0, 0, 0}}, {1e-3, 1e-3}, 0.01, 0.001, 1, 2, 0);
  blocks.Begin(1);
  {
    MoveBlocks::Adder add(&blocks, 0);
    add.AddSphere(0, {-inf, 0, 0});
    add.AddSphere(1, {0, 0, 0});
  }
  EXPECT_FALSE(blocks.NearBound(1) <= 1.0);
  EXPECT_FALSE(0.0 <= blocks.global().wall_slack);  // the walls' rule rebuilds too
}

// A body alone in its block (and no neighbours) bounds nothing, however its members move
// apart (a clump spinning clear of the deposit); a second body in the block brings the box of
// both back.
TEST(MoveBoundsTest, ALoneBodysOwnSpreadBoundsNothing) {
  const double side = 0.04;
  MoveBlocks blocks;
  blocks.Assign({{0.01, 0.01, 0.01}, {0.5, 0.5, 0.5}}, {1e-3, 1e-3}, side, 0.005, 1, 0, 2);
  auto near = [&] {
    blocks.Begin(1);
    {
      MoveBlocks::Adder add(&blocks, 0);
      MoveBox spin;
      spin.Add({1e-3, 0, 0});
      spin.Add({-1e-3, 0, 0});
      add.Add(0, spin, 1e-6);
      MoveBox still;
      still.Add({0, 0, 0});
      add.Add(1, still, 0);
    }
    return blocks.NearBound(1);
  };
  EXPECT_EQ(near(), 0.0);
  blocks.Assign({{0.01, 0.01, 0.01}, {0.02, 0.01, 0.01}}, {1e-3, 1e-3}, side, 0.005, 1, 0, 2);
  EXPECT_NEAR(near(), 2e-3, 1e-15);
}

// The guarantee the engine relies on: when the blocks hold (largest |d| within far_limit and
// NearBound within the skin), no pair of spheres of two bodies that was farther apart than
// r_i + r_j + skin at the build touches now. Over shear flows, and not vacuous: in some
// trials the blocks hold where the global bound does not.
TEST(MoveBoundsTest, BlocksHideNoPairThatCanTouch) {
  std::mt19937 rng(11);
  const double skin = 0.25e-3;
  int held = 0, held_where_global_failed = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double shear = 0.1e-3 * (1 + trial % 6), drift = 0.2e-3 * (trial % 4);
    const auto bodies = RandomBodies(rng, 400, shear, drift, 2e-5, 0.04, 0.0);
    std::vector<Vec3> ref;
    double reach = 0;
    for (const Body& b : bodies) {
      ref.push_back(b.x0[0]);
      for (size_t k = 0; k < b.x0.size(); ++k)
        reach = std::max(reach, Norm(b.x0[k] - b.x0[0]) + b.r[k]);
    }
    const int threads = 1 + trial % 3;
    // Each unit's wall gap, between one skin and four (as the engine's builds give).
    std::uniform_real_distribution<double> gap_of(skin, 4 * skin);
    std::vector<double> gap(bodies.size());
    for (double& g : gap) g = gap_of(rng);
    MoveBlocks blocks;
    blocks.Assign(ref, gap, 2 * reach + 8 * skin, reach, threads, 0, bodies.size());
    blocks.Begin(threads);
    // Units split among "threads" in contiguous runs, as the engine's static schedule does.
    for (int t = 0; t < threads; ++t) {
      MoveBlocks::Adder add(&blocks, t);
      const size_t u0 = bodies.size() * t / threads, u1 = bodies.size() * (t + 1) / threads;
      for (size_t u = u0; u < u1; ++u) {
        MoveBox box;
        double max2 = 0;
        for (const Vec3& d : bodies[u].d) {
          box.Add(d);
          max2 = std::max(max2, Norm2(d));
        }
        add.Add(static_cast<int>(u), box, max2);
      }
    }
    const Moves m = GlobalMoves(bodies);
    const double near = blocks.NearBound(threads);
    // The blocks gather the global bounds too (the engine takes them from there).
    EXPECT_EQ(blocks.global().PairBound(), m.PairBound());
    EXPECT_EQ(blocks.global().Largest(), m.Largest());
    // The wall slack: the least of gap - largest |d| over the units, whichever thread added
    // them.
    double slack = std::numeric_limits<double>::infinity();
    for (size_t u = 0; u < bodies.size(); ++u) {
      double max2 = 0;
      for (const Vec3& d : bodies[u].d) max2 = std::max(max2, Norm2(d));
      slack = std::min(slack, gap[u] - std::sqrt(max2));
    }
    EXPECT_EQ(blocks.global().wall_slack, slack);
    EXPECT_LT(slack, 4 * skin);
    // The definitions, by brute force over the blocks (floor(ref / side) on each axis): bodies
    // of blocks at most one apart on every axis moved against each other by at most `near`;
    // bodies of blocks farther apart were more than `side` apart on that axis.
    const double side = 2 * reach + 8 * skin;
    for (size_t a = 0; a < bodies.size(); ++a)
      for (size_t b = a + 1; b < bodies.size(); ++b) {
        const Vec3 ra = ref[a], rb = ref[b];
        const double gx = std::abs(std::floor(ra.x / side) - std::floor(rb.x / side));
        const double gy = std::abs(std::floor(ra.y / side) - std::floor(rb.y / side));
        const double gz = std::abs(std::floor(ra.z / side) - std::floor(rb.z / side));
        if (gx <= 1 && gy <= 1 && gz <= 1) {
          for (const Vec3& da : bodies[a].d)
            for (const Vec3& db : bodies[b].d) ASSERT_LE(Norm(da - db), near + 1e-15);
        } else {
          const double apart = gx >= 2 ? std::abs(ra.x - rb.x)
                               : gy >= 2 ? std::abs(ra.y - rb.y) : std::abs(ra.z - rb.z);
          ASSERT_GT(apart, side);
        }
      }
    const bool hold = m.Largest() <= blocks.far_limit() && near <= skin;
    if (!hold) continue;
    ++held;
    if (!(m.PairBound() <= skin)) ++held_where_global_failed;
    for (size_t a = 0; a < bodies.size(); ++a)
      for (size_t b = a + 1; b < bodies.size(); ++b)
        for (size_t i = 0; i < bodies[a].x0.size(); ++i)
          for (size_t j = 0; j < bodies[b].x0.size(); ++j) {
            const double contact = bodies[a].r[i] + bodies[b].r[j];
            if (Norm(bodies[a].x0[i] - bodies[b].x0[j]) < contact + skin) continue;  // listed
            const Vec3 now = bodies[a].x0[i] + bodies[a].d[i] - bodies[b].x0[j] - bodies[b].d[j];
            ASSERT_GE(Norm(now), contact) << "trial " << trial << ": bodies " << a << ", " << b;
          }
  }
  std::printf("  blocks held in %d of 60 trials, %d of them where the global bound did not\n",
              held, held_where_global_failed);
  EXPECT_GE(held, 10);
  EXPECT_GE(held_where_global_failed, 5);
}

// In a run: a lattice of two-sphere clumps flies at 0.5 m/s into a lattice of free spheres at
// rest (no gravity, no walls). At every step the contacts the lists found are the contacts a
// search over all pairs finds, and during the approach (the moving block moves as a whole)
// the lists are rebuilt far less often than the classic rule's every skin / (2 v dt) steps.
TEST(MoveBoundsTest, ListsMissNoContactWhenABlockHitsABlock) {
  SimulationOptions o;
  o.gravity.setZero();
  o.threads = 2;
  Simulation sim(o);
  Material mat;
  mat.shear_modulus = 1e7;
  mat.density = 2500;
  const int m = sim.AddMaterial(mat);
  InteractionProps ip;
  ip.restitution = 0.5;
  ip.sliding_friction = 0.5;
  sim.SetDefaultInteraction(ip);
  ClumpTemplate one, two;
  one.spheres = {{Eigen::Vector3d::Zero(), 1e-3}};
  two.spheres = {{Eigen::Vector3d(-0.5e-3, 0, 0), 0.8e-3}, {Eigen::Vector3d(0.5e-3, 0, 0), 0.8e-3}};
  const int t_one = *sim.AddTemplate(one, m), t_two = *sim.AddTemplate(two, m);
  const double pitch = 2.2e-3;
  const int side = 6;
  for (int block = 0; block < 2; ++block)
    for (int i = 0; i < side; ++i)
      for (int j = 0; j < side; ++j)
        for (int k = 0; k < side; ++k) {
          BodyInit b;
          b.material = m;
          b.template_id = block == 0 ? t_two : t_one;
          b.group = block;
          b.position = Eigen::Vector3d(i * pitch + block * (side * pitch + 8e-3), j * pitch,
                                       k * pitch);
          if (block == 0) b.velocity = Eigen::Vector3d(0.5, 0, 0);
          ASSERT_TRUE(sim.AddBody(b).ok());
        }
  ASSERT_TRUE(sim.Initialize().ok());
  const double dt = sim.time_step(), skin = 0.5 * 0.8e-3;  // default skin: half r_min
  const long approach = static_cast<long>(8e-3 / 0.5 / dt);
  long builds_at_impact = -1, max_contacts = 0;
  for (long step = 0; step < 2 * approach; ++step) {
    sim.Step();
    if (builds_at_impact < 0 && sim.num_contacts() > 0) builds_at_impact = sim.neighbor_builds();
    const Snapshot snap = sim.TakeSnapshot();
    int want = 0;
    for (size_t a = 0; a < snap.spheres.size(); ++a)
      for (size_t b = a + 1; b < snap.spheres.size(); ++b) {
        if (snap.spheres[a].body == snap.spheres[b].body) continue;
        const double r = snap.spheres[a].radius + snap.spheres[b].radius;
        want += (snap.spheres[a].position - snap.spheres[b].position).squaredNorm() < r * r;
      }
    ASSERT_EQ(sim.num_contacts(), want) << "step " << step;
    max_contacts = std::max<long>(max_contacts, want);
  }
  const double classic = approach * 2 * 0.5 * dt / skin;
  std::printf("  %ld steps to impact: %ld list builds (the classic rule: about %.0f); up to %ld "
              "contacts, all found\n",
              approach, builds_at_impact, classic, max_contacts);
  EXPECT_GT(max_contacts, 30);  // the blocks did collide
  EXPECT_LT(builds_at_impact, 0.25 * classic);
}

}  // namespace
}  // namespace dem
