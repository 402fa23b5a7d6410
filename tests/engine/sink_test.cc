// Sinks: bodies whose centre of mass enters one leave the simulation within kSinkCheckEvery
// steps, counted per sink and group; the rest carry on with their contacts, ids and
// checkpoints (which then hold fewer bodies than the set-up made).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "worker/engine/simulation.h"

namespace dem {
namespace {

constexpr double kR = 2e-3;  // m, sphere radius

// A 10 cm square floor at z = 0 with a 5 x 5 layer of resting spheres (group 0) on it, and a
// row of falling bodies beyond its +x edge: spheres (group 1) and two-sphere clumps (group 2)
// released at rest from z = 1 cm. A half-space sink takes everything below z = -2 cm.
struct Scene {
  std::unique_ptr<Simulation> sim;
  int falling = 0;
  std::map<int, double> falling_mass;  // by group
};

Scene Build(int threads, bool with_sink, double skin = 0) {
  SimulationOptions o;
  o.threads = threads;
  o.skin = skin;
  Scene sc;
  sc.sim = std::make_unique<Simulation>(o);
  Simulation& sim = *sc.sim;
  Material m;
  m.shear_modulus = 1e7;
  m.density = 2500;
  const int mat = sim.AddMaterial(m);
  InteractionProps ip;
  ip.restitution = 0.5;
  ip.sliding_friction = 0.5;
  sim.SetDefaultInteraction(ip);
  ClumpTemplate ball, pair;
  ball.spheres = {{Eigen::Vector3d::Zero(), kR}};
  pair.spheres = {{Eigen::Vector3d(-1e-3, 0, 0), kR}, {Eigen::Vector3d(1e-3, 0, 0), kR}};
  const int t_ball = *sim.AddTemplate(ball, mat), t_pair = *sim.AddTemplate(pair, mat);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      BodyInit b;
      b.template_id = t_ball;
      b.material = mat;
      b.position = {-0.02 + 0.01 * i, -0.02 + 0.01 * j, kR};
      EXPECT_TRUE(sim.AddBody(b).ok());
    }
  for (int k = 0; k < 6; ++k) {
    BodyInit b;
    const bool clump = k % 2 == 1;
    b.template_id = clump ? t_pair : t_ball;
    b.group = clump ? 2 : 1;
    b.material = mat;
    b.position = {0.07 + 0.01 * k, 0, 0.01};
    EXPECT_TRUE(sim.AddBody(b).ok());
    sc.falling_mass[b.group] += sim.prepared_template(b.template_id).props.mass;
    ++sc.falling;
  }
  sim.AddRectangle("floor", {0, 0, 0}, {0.05, 0, 0}, {0, 0.05, 0}, mat);
  if (with_sink) {
    Sink s;
    s.name = "below";
    s.point = {0, 0, -0.02};
    s.normal = {0, 0, 1};
    EXPECT_TRUE(sim.AddSink(s).ok());
  }
  EXPECT_TRUE(sim.Initialize().ok());
  return sc;
}

TEST(SinkTest, BodiesEnteringAreRemovedWithinTheCheckIntervalAndCountedByGroup) {
  Scene sc = Build(1, true);
  Simulation& sim = *sc.sim;
  const int total = sim.num_bodies();
  // Free fall from z = 1 cm to the sink at -2 cm: t = sqrt(2 * 0.03 / 9.81) = 78 ms.
  const double t_enter = std::sqrt(2 * 0.03 / 9.81);
  long first_inside = -1, last_present_inside = -1;
  while (sim.time() < 0.12) {
    sim.Step();
    bool inside = false;
    for (const BodyState& b : sim.TakeSnapshot().bodies) inside |= b.position.z() < -0.02;
    if (inside && first_inside < 0) first_inside = sim.step();
    if (inside) last_present_inside = sim.step();
  }
  ASSERT_GT(first_inside, 0);
  // Entered when free fall says, within a step.
  EXPECT_NEAR(first_inside * sim.time_step(), t_enter, 2 * sim.time_step());
  // And none stayed more than the check interval (all six fall together: within it of the first).
  EXPECT_LE(last_present_inside - first_inside, kSinkCheckEvery);
  EXPECT_EQ(sim.num_bodies(), total - sc.falling);
  EXPECT_EQ(sim.num_spheres(), 25);
  ASSERT_EQ(sim.removed().size(), 2u);  // groups 1 and 2, in that order
  long removed = 0;
  for (const SinkCount& c : sim.removed()) {
    EXPECT_EQ(c.sink, 0);
    EXPECT_EQ(c.bodies, 3);
    EXPECT_NEAR(c.mass, sc.falling_mass[c.group], 1e-15);
    removed += c.bodies;
  }
  EXPECT_EQ(sim.removed()[0].group, 1);
  EXPECT_EQ(sim.removed()[1].group, 2);
  EXPECT_EQ(removed, sc.falling);
  // The resting layer keeps its ids (0-24) and its contacts with the floor.
  const Snapshot snap = sim.TakeSnapshot();
  for (size_t b = 0; b < snap.bodies.size(); ++b) {
    EXPECT_EQ(snap.bodies[b].id, static_cast<int>(b));
    EXPECT_NEAR(snap.bodies[b].position.z(), kR, 1e-4);
  }
}

// The layer on the floor sees no difference but rounding: removing bodies far from it leaves
// its state as in a run without a sink (the same spheres, the same contacts).
TEST(SinkTest, TheRemainingBodiesMoveAsWithoutTheSink) {
  Scene a = Build(1, true), b = Build(1, false);
  a.sim->Run(6000);
  b.sim->Run(6000);
  const Snapshot sa = a.sim->TakeSnapshot(), sb = b.sim->TakeSnapshot();
  ASSERT_EQ(sa.bodies.size() + 6, sb.bodies.size());
  for (size_t k = 0; k < sa.bodies.size(); ++k) {
    EXPECT_EQ(sa.bodies[k].id, sb.bodies[k].id);
    EXPECT_NEAR((sa.bodies[k].position - sb.bodies[k].position).norm(), 0, 1e-12);
  }
}

TEST(SinkTest, ABoxSinkRemovesWhatEntersIt) {
  Scene sc = Build(1, false);
  Sink box;
  box.name = "catch";
  box.kind = Sink::Kind::kBox;
  box.lo = {0.065, -0.01, -1};
  box.hi = {0.095, 0.01, 0.005};  // under the first three falling bodies only
  ASSERT_TRUE(sc.sim->AddSink(box).ok());
  sc.sim->Run(2000);  // 40 ms: each falls 8 mm, into the box's top at z = 5 mm
  ASSERT_EQ(sc.sim->removed().size(), 2u);
  EXPECT_EQ(sc.sim->removed()[0].bodies + sc.sim->removed()[1].bodies, 3);
  EXPECT_EQ(sc.sim->num_bodies(), 31 - 3);
}

TEST(SinkTest, BadSinksAreRefusedNamingTheField) {
  Simulation sim;
  Sink s;
  s.name = "s";
  s.normal = {0, 0, 0};
  Result<int> r = sim.AddSink(s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sink s: normal must not be zero"), std::string::npos);
  s.kind = Sink::Kind::kBox;
  s.lo = {0, 0, 0};
  s.hi = {1, 0, 1};
  r = sim.AddSink(s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("hi must exceed lo along y"), std::string::npos);
}

TEST(SinkTest, RemovingEveryBodyLeavesASimulationThatSteps) {
  Scene sc = Build(2, false);
  Sink all;
  all.name = "everything";
  all.point = {0, 0, 10};  // everything is below z = 10 m
  all.normal = {0, 0, 1};
  ASSERT_TRUE(sc.sim->AddSink(all).ok());
  sc.sim->Run(50);
  EXPECT_EQ(sc.sim->num_bodies(), 0);
  EXPECT_EQ(sc.sim->num_spheres(), 0);
  EXPECT_EQ(sc.sim->Stats().kinetic_energy, 0);
  EXPECT_TRUE(sc.sim->TakeSnapshot().bodies.empty());
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Saved after the sink removed bodies, loaded into a simulation built by the same set-up (so
// holding every body again): it carries on bit for bit, with the removed counts.
TEST(SinkTest, ACheckpointAfterRemovalsContinuesBitForBit) {
  const std::string path = ::testing::TempDir() + "/sink_checkpoint.bin";
  Scene a = Build(2, true);
  a.sim->Run(5000);
  ASSERT_EQ(a.sim->num_bodies(), 25);
  ASSERT_TRUE(a.sim->SaveCheckpoint(path).ok());
  a.sim->Run(500);
  Scene b = Build(2, true);
  const Status st = b.sim->LoadCheckpoint(path);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(b.sim->num_bodies(), 25);
  ASSERT_EQ(b.sim->removed().size(), 2u);
  EXPECT_EQ(b.sim->removed()[1].mass, a.sim->removed()[1].mass);
  b.sim->Run(500);
  const Snapshot sa = a.sim->TakeSnapshot(), sb = b.sim->TakeSnapshot();
  ASSERT_EQ(sa.bodies.size(), sb.bodies.size());
  for (size_t k = 0; k < sa.bodies.size(); ++k) {
    EXPECT_EQ(sa.bodies[k].id, sb.bodies[k].id);
    EXPECT_EQ(sa.bodies[k].position, sb.bodies[k].position);
    EXPECT_EQ(sa.bodies[k].velocity, sb.bodies[k].velocity);
  }
  // A file claiming more bodies than the set-up made is refused.
  Simulation other;
  Material m;
  const int mat = other.AddMaterial(m);
  ClumpTemplate ball;
  ball.spheres = {{Eigen::Vector3d::Zero(), kR}};
  const int t = *other.AddTemplate(ball, mat);
  BodyInit one;
  one.template_id = t;
  ASSERT_TRUE(other.AddBody(one).ok());
  other.AddRectangle("floor", {0, 0, 0}, {0.05, 0, 0}, {0, 0.05, 0}, mat);
  ASSERT_TRUE(other.Initialize().ok());
  EXPECT_FALSE(other.LoadCheckpoint(path).ok());
  std::remove(path.c_str());
}

// A checkpoint taken right after a body was added mid-run (before the rebuild it forces: the
// spheres' wall gaps are of the build before) is read back and continues bit for bit.
TEST(SinkTest, ACheckpointRightAfterABodyIsAddedContinuesExactly) {
  const std::string path = ::testing::TempDir() + "/sink_added.bin";
  Scene a = Build(1, false);
  a.sim->Run(100);
  BodyInit late;
  late.template_id = 0;
  late.position = {0.0, 0.0, 0.02};
  ASSERT_TRUE(a.sim->AddBody(late).ok());
  ASSERT_TRUE(a.sim->SaveCheckpoint(path).ok());
  a.sim->Run(300);
  Scene b = Build(1, false);
  const Status st = b.sim->LoadCheckpoint(path, /*bodies_added=*/true);
  ASSERT_TRUE(st.ok()) << st.message();
  b.sim->Run(300);
  const Snapshot sa = a.sim->TakeSnapshot(), sb = b.sim->TakeSnapshot();
  ASSERT_EQ(sa.bodies.size(), 32u);
  ASSERT_EQ(sa.bodies.size(), sb.bodies.size());
  for (size_t k = 0; k < sa.bodies.size(); ++k) {
    EXPECT_EQ(sa.bodies[k].id, sb.bodies[k].id);
    EXPECT_EQ(sa.bodies[k].position, sb.bodies[k].position);
  }
  std::remove(path.c_str());
}

// A checkpoint loaded into a set-up with another skin (its lists rebuilt at the next step) can
// be saved and read back before that step.
TEST(SinkTest, ACheckpointOfAnotherSkinCanBeSavedAgainBeforeItsRebuild) {
  const std::string path = ::testing::TempDir() + "/sink_skin.bin",
                    again = ::testing::TempDir() + "/sink_skin_again.bin";
  Scene a = Build(1, false);
  a.sim->Run(100);
  ASSERT_TRUE(a.sim->SaveCheckpoint(path).ok());
  Scene b = Build(1, false, 1.2345e-5);  // m: a tenth of the default or less
  Status st = b.sim->LoadCheckpoint(path);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_TRUE(b.sim->SaveCheckpoint(again).ok());
  Scene c = Build(1, false, 1.2345e-5);
  st = c.sim->LoadCheckpoint(again);
  EXPECT_TRUE(st.ok()) << st.message();
  c.sim->Run(10);
  std::remove(path.c_str());
  std::remove(again.c_str());
}

// A body refused mid-run (its group out of range) is not added at all.
TEST(SinkTest, ABodyRefusedMidRunLeavesTheSimulationAsItWas) {
  Scene a = Build(1, false);
  a.sim->Run(10);
  const int n = a.sim->num_bodies(), spheres = a.sim->num_spheres();
  BodyInit bad;
  bad.template_id = 0;
  bad.position = {0, 0, 0.03};
  bad.group = 5000;
  const Result<int> id = a.sim->AddBody(bad);
  ASSERT_FALSE(id.ok());
  EXPECT_NE(id.status().message().find("group"), std::string::npos);
  EXPECT_EQ(a.sim->num_bodies(), n);
  EXPECT_EQ(a.sim->num_spheres(), spheres);
  a.sim->Run(10);
  EXPECT_EQ(a.sim->TakeSnapshot().bodies.size(), static_cast<size_t>(n));
}

// A corrupt body count cannot switch the checks off: 2^63 read as a long is negative, which
// the reader takes for "any length".
TEST(SinkTest, ACheckpointWithACorruptBodyCountIsRefused) {
  const std::string good = ::testing::TempDir() + "/sink_good.bin",
                    bad = ::testing::TempDir() + "/sink_bad.bin";
  Scene a = Build(1, true);
  a.sim->Run(100);
  ASSERT_TRUE(a.sim->SaveCheckpoint(good).ok());
  for (uint64_t nb : {uint64_t{1} << 63, uint64_t{32}, uint64_t{0}}) {
    std::string bytes = ReadFile(good);
    std::memcpy(&bytes[8 + 4 * 8], &nb, sizeof nb);
    std::ofstream(bad, std::ios::binary) << bytes;
    Scene b = Build(1, true);
    EXPECT_FALSE(b.sim->LoadCheckpoint(bad).ok()) << nb;
    EXPECT_EQ(b.sim->num_bodies(), 31);  // untouched
  }
  std::remove(good.c_str());
  std::remove(bad.c_str());
}

// A body added mid-run has no rows in the lists until the next rebuild; a sink removing
// something at that step (and a sort) walk the lists by sphere and must see its empty rows.
TEST(SinkTest, ABodyAddedMidRunThenASinkRemovalAtTheNextStep) {
  SimulationOptions o;
  o.threads = 1;
  o.sort_every = 1;  // the sort and the removal at the same rebuild
  Simulation sim(o);
  Material m;
  const int mat = sim.AddMaterial(m);
  ClumpTemplate ball;
  ball.spheres = {{Eigen::Vector3d::Zero(), kR}};
  const int t = *sim.AddTemplate(ball, mat);
  for (int k = 0; k < 10; ++k) {
    BodyInit b;
    b.template_id = t;
    b.position = {0.005 * k, 0, 0.5 * kR + 0.004 * (k % 2)};
    ASSERT_TRUE(sim.AddBody(b).ok());
  }
  sim.AddPlane("floor", {0, 0, 0}, {0, 0, 1}, mat);
  Sink s;
  s.name = "right";
  s.point = {0.0425, 0, 0};
  s.normal = {-1, 0, 0};  // removes x > 0.0425: the last body
  ASSERT_TRUE(sim.AddSink(s).ok());
  ASSERT_TRUE(sim.Initialize().ok());
  sim.Run(3);
  BodyInit late;
  late.template_id = t;
  late.position = {0.01, 0.01, 0.01};
  ASSERT_TRUE(sim.AddBody(late).ok());
  sim.Run(kSinkCheckEvery);
  EXPECT_EQ(sim.num_bodies(), 10);
  EXPECT_EQ(sim.bodies_added(), 11);
  ASSERT_EQ(sim.removed().size(), 1u);
  EXPECT_EQ(sim.removed()[0].bodies, 1);
  bool late_present = false;
  for (const BodyState& b : sim.TakeSnapshot().bodies) late_present |= b.id == 10;
  EXPECT_TRUE(late_present);
}

// Version 4 and 5 checkpoints are still read: made here from a version 6 file of a run that
// removed nothing. A version 4 file (before sinks) has no body count in the header and no ids
// or removals at the end; neither has the wall gaps of version 6 (the spheres' gaps are then
// the skin, the rule those builds followed). Both continue as one run, and as the original
// within rounding (their lists are rebuilt on another schedule).
TEST(SinkTest, Version4And5CheckpointsAreStillRead) {
  const std::string v6 = ::testing::TempDir() + "/sink_v6.bin",
                    v5 = ::testing::TempDir() + "/sink_v5.bin",
                    v4 = ::testing::TempDir() + "/sink_v4.bin";
  Scene a = Build(1, false);
  a.sim->Run(300);
  ASSERT_TRUE(a.sim->SaveCheckpoint(v6).ok());
  std::string bytes = ReadFile(v6);
  const size_t nb = static_cast<size_t>(a.sim->num_bodies());
  const size_t ns = static_cast<size_t>(a.sim->num_spheres());
  ASSERT_EQ(bytes[7], '6');
  bytes[7] = '5';
  bytes.resize(bytes.size() - (8 + 8 * ns));  // the gaps: count and doubles
  std::ofstream(v5, std::ios::binary) << bytes;
  bytes[7] = '4';
  bytes.erase(8 + 4 * 8, 24);  // body count, bodies added and skin, after the four counts
  // The tail: body ids (count + ints), the removed counts (count, none).
  const size_t tail = 8 + 4 * nb + 8;
  bytes.resize(bytes.size() - tail);
  std::ofstream(v4, std::ios::binary) << bytes;
  a.sim->Run(300);
  Scene b = Build(1, false), c = Build(1, false);
  Status st = b.sim->LoadCheckpoint(v4);
  ASSERT_TRUE(st.ok()) << st.message();
  st = c.sim->LoadCheckpoint(v5);
  ASSERT_TRUE(st.ok()) << st.message();
  b.sim->Run(300);
  c.sim->Run(300);
  const Snapshot sa = a.sim->TakeSnapshot(), sb = b.sim->TakeSnapshot(),
                 sc = c.sim->TakeSnapshot();
  ASSERT_EQ(sa.bodies.size(), sb.bodies.size());
  ASSERT_EQ(sa.bodies.size(), sc.bodies.size());
  double worst = 0;
  for (size_t k = 0; k < sa.bodies.size(); ++k) {
    EXPECT_EQ(sa.bodies[k].id, sb.bodies[k].id);
    EXPECT_EQ(sb.bodies[k].position, sc.bodies[k].position);
    worst = std::max(worst, (sa.bodies[k].position - sb.bodies[k].position).norm());
  }
  EXPECT_LT(worst, 1e-9);  // m
  std::printf("  version 4/5 against 6: bodies within %.2e m after 300 steps\n", worst);
  std::remove(v6.c_str());
  std::remove(v5.c_str());
  std::remove(v4.c_str());
}

}  // namespace
}  // namespace dem
