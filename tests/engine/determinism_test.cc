// Reproducibility: the same set-up and thread count give bit-identical runs (the pair loop's
// per-thread buffers are reduced in a fixed order); another thread count changes only the
// rounding of force sums, which chaos then amplifies; and a checkpoint restored into a freshly
// built simulation continues bit for bit.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "worker/engine/simulation.h"

namespace dem {
namespace {

// A pile in an open box under gravity, G = 1e7 Pa, e = 0.5, mu = 0.5, EPSD rolling friction
// 0.05 (rolling history in the checkpoint too), on a cubic lattice of pitch 2.6 mm: every
// body fits in a 1.3 mm ball, and the free spheres (radius 1.3 mm) touch their lattice
// neighbours and the box, so the pack starts with contacts everywhere and compacts under
// gravity. Random velocities up to 0.1 m/s and spins up to 50 rad/s. With `clumps`, a quarter
// of the bodies are two-sphere and a quarter three-sphere clumps (bounding radius 1.3 mm,
// random orientations), and a quarter free spheres of 1.2 mm.
struct Pile {
  std::unique_ptr<Simulation> sim;
  int floor = -1, lid = -1;
};

Pile BuildPile(int threads, int nx, int ny, int nz, bool clumps, bool moving_wall,
               int sort_every = 1000, RollingModel rolling = RollingModel::kEpsd,
               SimdLevel simd = SimdLevel::kAuto, double skin = 0.1e-3) {
  SimulationOptions o;
  o.threads = threads;
  o.simd = simd;
  o.sort_every = sort_every;
  o.skin = skin;  // small skin: the lists are rebuilt (histories transferred) every few dozen steps
  Pile p;
  p.sim = std::make_unique<Simulation>(o);
  Simulation& sim = *p.sim;
  Material m;
  m.shear_modulus = 1e7;
  m.density = 2500;
  const int mat = sim.AddMaterial(m);
  InteractionProps ip;
  ip.restitution = 0.5;
  ip.sliding_friction = 0.5;
  ip.rolling_friction = 0.05;
  ip.rolling_model = rolling;  // EPSD (the default here) carries rolling history too
  sim.SetDefaultInteraction(ip);
  const double reach = 1.3e-3, spacing = 2 * reach;
  ClumpTemplate big, small, two, three;
  big.spheres = {{Eigen::Vector3d::Zero(), reach}};
  small.spheres = {{Eigen::Vector3d::Zero(), 1.2e-3}};
  two.spheres = {{Eigen::Vector3d(-0.6e-3, 0, 0), 0.7e-3}, {Eigen::Vector3d(0.6e-3, 0, 0), 0.7e-3}};
  // Three spheres on a circle of 0.6 mm, 120 degrees apart; radii 0.7, 0.65, 0.6 mm.
  for (int k = 0; k < 3; ++k) {
    const double a = 2 * M_PI * k / 3;
    three.spheres.push_back(
        {0.6e-3 * Eigen::Vector3d(std::cos(a), std::sin(a), 0), 0.7e-3 - 0.05e-3 * k});
  }
  const int t_big = *sim.AddTemplate(big, mat);
  int t_small = t_big, t_two = t_big, t_three = t_big;
  if (clumps) {
    t_small = *sim.AddTemplate(small, mat);
    t_two = *sim.AddTemplate(two, mat);
    t_three = *sim.AddTemplate(three, mat);
    for (int t : {t_two, t_three}) EXPECT_LE(sim.prepared_template(t).bounding_radius, 1.31e-3);
  }
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(-1, 1);
  int n = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i, ++n) {
        BodyInit b;
        b.material = mat;
        b.group = n % 2;
        const int kind = clumps ? n % 4 : 0;
        b.template_id = kind == 0 ? t_big : kind == 1 ? t_small : kind == 2 ? t_two : t_three;
        b.position = Eigen::Vector3d((i + 0.5) * spacing, (j + 0.5) * spacing, (k + 0.5) * spacing);
        b.velocity = 0.1 / std::sqrt(3.0) * Eigen::Vector3d(u(rng), u(rng), u(rng));
        b.orientation = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
        b.angular_velocity = 50.0 / std::sqrt(3.0) * Eigen::Vector3d(u(rng), u(rng), u(rng));
        EXPECT_TRUE(sim.AddBody(b).ok());
      }
  // Box faces touching the outer lattice spheres: the floor carries the bottom layer.
  p.floor = sim.AddBox("box", {0, 0, 0}, {nx * spacing, ny * spacing, (nz + 2) * spacing}, mat,
                       /*open_top=*/true);
  if (moving_wall) {
    // A plane pressing down from above the top layer: exercises the wall clock and velocity.
    p.lid = sim.AddPlane("lid", {0, 0, nz * spacing + 1e-4}, {0, 0, -1}, mat);
    WallMotion wm;
    wm.keyframes = {{0.0, {0, 0, 0}}, {1.0, {0, 0, -0.05}}};  // down at 5 cm/s
    EXPECT_TRUE(sim.SetWallMotion(p.lid, wm).ok());
  }
  const Status st = sim.Initialize();
  EXPECT_TRUE(st.ok()) << st.ToString();
  return p;
}

// Number of doubles that differ between two snapshots' bodies (positions, orientations,
// velocities, angular velocities) and the largest position difference.
struct Diff {
  long differing = 0;
  double max_dx = 0;
  double mean_dx = 0;  // |difference of the mean positions|
};
Diff Compare(const Snapshot& a, const Snapshot& b) {
  Diff d;
  EXPECT_EQ(a.bodies.size(), b.bodies.size());
  EXPECT_EQ(a.step, b.step);
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < a.bodies.size() && k < b.bodies.size(); ++k) {
    const BodyState &x = a.bodies[k], &y = b.bodies[k];
    for (int c = 0; c < 3; ++c) {
      d.differing += x.position[c] != y.position[c];
      d.differing += x.velocity[c] != y.velocity[c];
      d.differing += x.angular_velocity[c] != y.angular_velocity[c];
    }
    d.differing += x.orientation.coeffs() != y.orientation.coeffs();
    d.max_dx = std::max(d.max_dx, (x.position - y.position).norm());
    ma += x.position;
    mb += y.position;
  }
  d.mean_dx = (ma - mb).norm() / std::max<size_t>(1, a.bodies.size());
  return d;
}

// 10 x 10 x 20 = 2000 free spheres (radius 1.3 mm) for 2000 steps.
constexpr int kNx = 10, kNy = 10, kNz = 20;

TEST(DeterminismTest, SameThreadCountIsBitIdentical) {
  Pile a = BuildPile(2, kNx, kNy, kNz, false, false);
  Pile b = BuildPile(2, kNx, kNy, kNz, false, false);
  ASSERT_EQ(a.sim->num_spheres(), 2000);
  for (int chunk = 0; chunk < 4; ++chunk) {
    a.sim->Run(500);
    b.sim->Run(500);
    const Diff d = Compare(a.sim->TakeSnapshot(), b.sim->TakeSnapshot());
    EXPECT_EQ(d.differing, 0) << "after " << a.sim->step() << " steps";
  }
  EXPECT_GT(a.sim->num_contacts(), 1000);  // a real pile: contacts everywhere
  EXPECT_EQ(a.sim->num_contacts(), b.sim->num_contacts());
  EXPECT_EQ(a.sim->neighbor_builds(), b.sim->neighbor_builds());
  std::printf("  2000 spheres, %ld steps: %d contacts, %ld list builds, identical\n", a.sim->step(),
              a.sim->num_contacts(), a.sim->neighbor_builds());
}

// The contact loop's SSE2, AVX2 and AVX-512 builds (2, 4, 8 contacts per instruction) are
// the same arithmetic lane by lane and apply contacts in the same order: bit-identical runs.
// With the cdt_liggghts rolling model every contact goes through the lane kernel (EPSD would
// take the scalar one), and with clumps some lanes mix sphere species.
TEST(DeterminismTest, EverySimdWidthGivesTheSameBits) {
  EXPECT_TRUE(SimdAvailable(BestSimd()));
  EXPECT_TRUE(SimdAvailable(SimdLevel::kAuto));
  std::vector<SimdLevel> levels;
  for (SimdLevel l : {SimdLevel::kSse2, SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (SimdAvailable(l)) levels.push_back(l);
  ASSERT_FALSE(levels.empty());
  for (bool clumps : {false, true}) {
    std::vector<Pile> piles;
    for (SimdLevel l : levels) {
      piles.push_back(BuildPile(2, kNx, kNy, kNz, clumps, true, 1000, RollingModel::kCdtLiggghts, l));
      EXPECT_EQ(piles.back().sim->simd_level(), l);
    }
    for (Pile& p : piles) p.sim->Run(1500);
    EXPECT_GT(piles[0].sim->num_contacts(), clumps ? 100 : 1000);  // measured 219, 4615
    for (size_t k = 1; k < piles.size(); ++k) {
      const Diff d = Compare(piles[0].sim->TakeSnapshot(), piles[k].sim->TakeSnapshot());
      EXPECT_EQ(d.differing, 0) << SimdName(levels[k]) << " against " << SimdName(levels[0])
                                << (clumps ? ", clumps" : ", spheres");
      EXPECT_EQ(piles[k].sim->num_contacts(), piles[0].sim->num_contacts());
    }
    std::printf("  %s, 1500 steps, %d contacts: identical under", clumps ? "clumps" : "spheres",
                piles[0].sim->num_contacts());
    for (SimdLevel l : levels) std::printf(" %s (%d lanes)", SimdName(l), SimdLanes(l));
    std::printf("\n");
  }
}

TEST(DeterminismTest, OneVersusTwoThreadsAgreeWithinRounding) {
  Pile a = BuildPile(1, kNx, kNy, kNz, false, false);
  Pile b = BuildPile(2, kNx, kNy, kNz, false, false);
  // Step 0 (Initialize's forces) and the first steps differ only by summation order.
  a.sim->Run(200);
  b.sim->Run(200);
  const Diff d200 = Compare(a.sim->TakeSnapshot(), b.sim->TakeSnapshot());
  a.sim->Run(1800);
  b.sim->Run(1800);
  const Diff d2000 = Compare(a.sim->TakeSnapshot(), b.sim->TakeSnapshot());
  std::printf(
      "  1 vs 2 threads: after 200 steps max |dx| %.2e m, mean-position diff %.2e m; "
      "after 2000 steps %.2e m, %.2e m\n",
      d200.max_dx, d200.mean_dx, d2000.max_dx, d2000.mean_dx);
  // Rounding-level differences (1e-16 relative in the force sums) grow chaotically through
  // the contacts. Measured: after 200 steps max |dx| 1.1e-17 m and mean-position difference 0;
  // after 2000 steps max 2.7e-10 m, mean 1.6e-13 m (radius 1.3 mm). Stated tolerances, with
  // margin for other seeds and engine changes: after 200 steps 1e-12 m on the mean and 1e-9 m
  // on any body; after 2000 steps 1e-7 m on the mean position.
  EXPECT_LT(d200.mean_dx, 1e-12);
  EXPECT_LT(d200.max_dx, 1e-9);
  EXPECT_LT(d2000.mean_dx, 1e-7);
}

TEST(DeterminismTest, CheckpointContinuesBitForBit) {
  const std::string path = ::testing::TempDir() + "/determinism_checkpoint.bin";
  // 6 x 6 x 8 = 288 bodies: free spheres, two- and three-sphere clumps, an open box and a
  // moving lid; two threads.
  // Spatial re-ordering every 100 steps: sorts happen before and after the checkpoint.
  Pile a = BuildPile(2, 6, 6, 8, true, true, 100);
  const int steps_a = 600, steps_b = 600;
  a.sim->Run(steps_a - 1);
  a.sim->RequestContactStats();
  a.sim->Step();
  long wall_contacts = 0;
  for (const PairTypeStats& p : a.sim->Stats().contacts)
    if (p.group_b == PairTypeStats::kWallGroup) wall_contacts += p.contacts;
  std::printf("  at the checkpoint (step %ld): %d sphere contacts, %ld wall contacts\n",
              a.sim->step(), a.sim->num_contacts(), wall_contacts);
  ASSERT_GT(a.sim->num_contacts(), 30);  // contact histories are live
  const long builds_at_checkpoint = a.sim->neighbor_builds();
  ASSERT_GT(wall_contacts, 10);
  const double t_checkpoint = a.sim->time();
  const Status saved = a.sim->SaveCheckpoint(path);
  ASSERT_TRUE(saved.ok()) << saved.ToString();
  a.sim->Run(steps_b);
  const Snapshot s1 = a.sim->TakeSnapshot();

  Pile b = BuildPile(2, 6, 6, 8, true, true, 100);
  const Status loaded = b.sim->LoadCheckpoint(path);
  ASSERT_TRUE(loaded.ok()) << loaded.ToString();
  EXPECT_EQ(b.sim->step(), steps_a);
  EXPECT_EQ(b.sim->time(), t_checkpoint);
  b.sim->Run(steps_b);
  const Snapshot s2 = b.sim->TakeSnapshot();
  EXPECT_EQ(s1.time, s2.time);
  const Diff d = Compare(s1, s2);
  EXPECT_EQ(d.differing, 0) << "max |dx| " << d.max_dx;
  for (size_t i = 0; i < s1.spheres.size(); ++i)
    ASSERT_EQ(s1.spheres[i].position, s2.spheres[i].position) << "sphere " << i;
  EXPECT_EQ(a.sim->num_contacts(), b.sim->num_contacts());
  EXPECT_EQ(a.sim->neighbor_builds(), b.sim->neighbor_builds());
  EXPECT_GT(a.sim->neighbor_builds(), builds_at_checkpoint);  // lists rebuilt after the restart
  std::printf("  list builds: %ld at the checkpoint, %ld at the end; identical continuation\n",
              builds_at_checkpoint, a.sim->neighbor_builds());
  std::remove(path.c_str());
}

// Lists saved with one skin are not valid under a larger one: loaded into a set-up with
// another skin, the next step rebuilds them.
TEST(DeterminismTest, ACheckpointOfAnotherSkinIsRebuiltAtTheNextStep) {
  const std::string path = ::testing::TempDir() + "/determinism_skin.bin";
  Pile a = BuildPile(1, 4, 4, 4, true, false);
  a.sim->Run(200);
  ASSERT_TRUE(a.sim->SaveCheckpoint(path).ok());
  Pile same = BuildPile(1, 4, 4, 4, true, false);
  ASSERT_TRUE(same.sim->LoadCheckpoint(path).ok());
  const long builds = same.sim->neighbor_builds();
  same.sim->Step();
  EXPECT_EQ(same.sim->neighbor_builds(), builds);  // same skin: the saved lists are kept
  // The same set-up but a skin 3x larger.
  const double skin = a.sim->options().skin;
  ASSERT_GT(skin, 0);
  Pile c = BuildPile(1, 4, 4, 4, true, false, 1000, RollingModel::kEpsd, SimdLevel::kAuto,
                     3 * skin);
  ASSERT_TRUE(c.sim->LoadCheckpoint(path).ok());
  const long c_builds = c.sim->neighbor_builds();
  c.sim->Step();
  EXPECT_EQ(c.sim->neighbor_builds(), c_builds + 1);
  std::remove(path.c_str());
}

TEST(DeterminismTest, LoadCheckpointRejectsBadFiles) {
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/determinism_good.bin", garbage = dir + "/determinism_junk.bin",
                    cut = dir + "/determinism_cut.bin";
  Pile a = BuildPile(1, 3, 3, 3, true, false);
  a.sim->Run(10);
  ASSERT_TRUE(a.sim->SaveCheckpoint(good).ok());
  {
    std::ofstream f(garbage, std::ios::binary);
    f << "this is not a checkpoint, just some text of a reasonable length..........";
  }
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(cut, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  Pile b = BuildPile(1, 3, 3, 3, true, false);
  Status st = b.sim->LoadCheckpoint(garbage);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("not a demsvc checkpoint"), std::string::npos) << st.message();
  st = b.sim->LoadCheckpoint(cut);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("truncated or corrupt"), std::string::npos) << st.message();

  st = b.sim->LoadCheckpoint(dir + "/determinism_missing.bin");
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  EXPECT_NE(st.message().find("cannot open"), std::string::npos) << st.message();
  // A simulation with other bodies (a 3 x 3 x 4 pile): the message gives both counts.
  Pile c = BuildPile(1, 3, 3, 4, true, false);
  st = c.sim->LoadCheckpoint(good);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("same set-up"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find(std::to_string(a.sim->num_spheres()) + " spheres"), std::string::npos)
      << st.message();
  std::printf("  mismatch: %s\n", st.message().c_str());
  // After a failed load the simulation still holds its own valid state (the good file loads).
  EXPECT_TRUE(b.sim->LoadCheckpoint(good).ok());
  // Before Initialize.
  Simulation fresh;
  st = fresh.LoadCheckpoint(good);
  EXPECT_EQ(st.code(), Status::Code::kFailedPrecondition);
  std::remove(good.c_str());
  std::remove(garbage.c_str());
  std::remove(cut.c_str());
}

// A LoadCheckpoint that fails on a truncated file has read part of it over the live state; it
// must put the simulation's own state back, not leave a mix of the two.
TEST(DeterminismTest, FailedLoadLeavesStateUntouched) {
  const std::string good = ::testing::TempDir() + "/determinism_good2.bin",
                    cut = ::testing::TempDir() + "/determinism_cut2.bin";
  Pile a = BuildPile(1, 3, 3, 3, false, false);
  a.sim->Run(10);
  ASSERT_TRUE(a.sim->SaveCheckpoint(good).ok());
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(cut, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  Pile b = BuildPile(1, 3, 3, 3, false, false);
  const Snapshot before = b.sim->TakeSnapshot();
  EXPECT_FALSE(b.sim->LoadCheckpoint(cut).ok());
  EXPECT_EQ(b.sim->step(), 0);
  EXPECT_EQ(b.sim->time(), 0.0);
  EXPECT_EQ(Compare(before, b.sim->TakeSnapshot()).differing, 0);
  std::remove(good.c_str());
  std::remove(cut.c_str());
}

// Re-ordering spheres in memory (SortSpheres) changes only the summation order: with clumps,
// walls and EPSD histories, sorting every 50 steps against never agrees as 1 vs 2 threads do.
TEST(DeterminismTest, SpatialSortingChangesOnlyRounding) {
  Pile a = BuildPile(1, 8, 8, 10, true, true, 0);
  Pile b = BuildPile(1, 8, 8, 10, true, true, 50);
  a.sim->Run(200);
  b.sim->Run(200);
  const Diff d200 = Compare(a.sim->TakeSnapshot(), b.sim->TakeSnapshot());
  a.sim->Run(800);
  b.sim->Run(800);
  const Diff d1000 = Compare(a.sim->TakeSnapshot(), b.sim->TakeSnapshot());
  std::printf("  sorted vs unsorted: after 200 steps max |dx| %.2e m; after 1000 %.2e m (mean %.2e)\n",
              d200.max_dx, d1000.max_dx, d1000.mean_dx);
  EXPECT_LT(d200.mean_dx, 1e-12);
  EXPECT_LT(d200.max_dx, 1e-9);
  EXPECT_LT(d1000.mean_dx, 1e-7);
  EXPECT_EQ(a.sim->num_contacts(), b.sim->num_contacts());
}

// The step-time parts add up to the time spent in Step (clock reads and the loop aside) and
// none is negative; Initialize's own force pass is not counted.
TEST(StepTimesTest, PartsAddUpToTheTimeInStep) {
  Pile p = BuildPile(2, 6, 6, 6, true, false, 50);
  const StepTimes before = p.sim->step_times();
  EXPECT_EQ(before.total(), 0.0);  // Initialize's own force pass is not a step
  const auto t0 = std::chrono::steady_clock::now();
  p.sim->Run(300);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const StepTimes t = p.sim->step_times();
  for (double part : {t.integrate, t.rebuild, t.pair_forces, t.wall_forces}) EXPECT_GT(part, 0.0);
  EXPECT_GE(t.other, 0.0);
  EXPECT_LE(t.total(), wall);
  EXPECT_GT(t.total(), 0.9 * wall);
}

}  // namespace
}  // namespace dem
