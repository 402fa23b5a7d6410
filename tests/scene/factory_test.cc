// Factories: insertion over time. Counts and masses against the rates asked, bodies inside
// their regions, a region too full that catches up later, a scene that starts empty, and a
// run stopped and resumed mid-pour that writes the same files as one never stopped.
#include "worker/scene/factory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "worker/scene/runner.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"
#include "tests/scene/scene_test_util.h"

namespace dem::scene {
namespace {

using testutil::Patch;
using testutil::ReadAll;

// Balls poured from a box 5 cm over a floor (no insertion block: the scene starts empty).
const char kPour[] = R"({
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "templates": [{"name": "ball", "sphere": {"radius": 0.002}},
                {"name": "big", "sphere": {"radius": 0.003}}],
  "walls": [{"name": "floor", "type": "plane", "normal": [0, 0, 1]}],
  "factories": [
    {"name": "pour", "template": "ball", "rate": 1000, "start": 0, "end": 0.1, "interval": 0.01,
     "velocity": [0, 0, -1], "seed": 5,
     "region": {"type": "box", "lo": [-0.03, -0.03, 0.05], "hi": [0.03, 0.03, 0.07]}}
  ],
  "stages": {"run": {"time": 0.045}},
  "outputs": {"snapshot_interval": 0, "timeseries_interval": 0.005}
})";

struct Ran {
  Result<RunSummary> summary = Status::Internal("not run");
  std::unique_ptr<Simulation> sim;
  std::string dir, progress;
};

Ran RunPour(const std::string& text, const std::string& name) {
  Ran out;
  Result<Scene> s = ParseScene(text, "scene.json", "");
  EXPECT_TRUE(s.ok()) << s.status().message();
  if (!s.ok()) return out;
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  EXPECT_TRUE(b.ok()) << b.status().message();
  if (!b.ok()) return out;
  out.dir = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(out.dir);
  const std::string log = out.dir + ".log";
  FILE* progress = std::fopen(log.c_str(), "w");
  RunnerOptions ro;
  ro.out_dir = out.dir;
  ro.progress = progress;
  out.summary = RunScene(*s, &*b, ro);
  std::fclose(progress);
  out.progress = ReadAll(log);
  out.sim = std::move(b->sim);
  return out;
}

TEST(FactoryTest, ARateFactoryInsertsWhatIsDueAtEachInsertion) {
  Ran r = RunPour(kPour, "factory_rate");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  // Insertions at 0, 0.01, ..., 0.04 s, each bringing the total to 1000 / s x (k + 1) 0.01 s.
  ASSERT_EQ(r.summary->factories.size(), 1u);
  const FactoryReport& f = r.summary->factories[0];
  EXPECT_EQ(f.insertions, 5);
  EXPECT_EQ(f.bodies, 50);
  EXPECT_EQ(f.asked_bodies, 50);
  EXPECT_EQ(f.short_insertions, 0);
  EXPECT_EQ(r.sim->num_bodies(), 50);
  const double m = 2500 * 4.0 / 3.0 * 3.14159265358979323846 * 8e-9;
  EXPECT_NEAR(f.mass, 50 * m, 1e-12);
  const std::string summary = ReadAll(r.dir + "/summary.json");
  EXPECT_NE(summary.find("\"factory\": \"pour\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"bodies\": 50"), std::string::npos) << summary;
  // The step and skin follow from the smallest template (no body at the start): 0.2 of the
  // 2 mm ball's Rayleigh time.
  EXPECT_NEAR(r.summary->time_step / r.summary->rayleigh_time, 0.2, 1e-12);
}

TEST(FactoryTest, AMassRateMixKeepsItsFractionsAndABodyLeavesItsRegionAtItsVelocity) {
  std::string text = Patch(kPour, "\"template\": \"ball\", \"rate\": 1000",
                           "\"templates\": [{\"template\": \"ball\", \"mass_fraction\": 0.25},"
                           " {\"template\": \"big\", \"mass_fraction\": 0.75, \"group\": 1}],"
                           " \"mass_rate\": 0.05, \"velocity_spread\": 0.2");
  Ran r = RunPour(text, "factory_mass");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  const FactoryReport& f = r.summary->factories[0];
  const double target = 0.05 * 0.05;  // kg by the end of the 5th insertion's interval
  const double m_ball = 2500 * 4.0 / 3.0 * 3.14159265358979323846 * 8e-9;
  const double m_big = m_ball * 3.375;
  EXPECT_NEAR(f.asked_mass, target, 1e-15);
  EXPECT_NEAR(f.mass, target, 0.5 * (m_ball + m_big));
  double mass[2] = {0, 0};
  for (const BodyState& b : r.sim->TakeSnapshot().bodies) {
    mass[b.group] += b.mass;
    // Each component of the velocity within the spread of (0, 0, -1), plus what gravity
    // gave it since (at most 0.045 s: 0.44 m/s), before any reached the floor.
    EXPECT_LE(std::abs(b.velocity.x()), 0.2 + 1e-12);
    EXPECT_LE(std::abs(b.velocity.y()), 0.2 + 1e-12);
  }
  EXPECT_NEAR(mass[0], 0.25 * target, 0.5 * m_ball);
  EXPECT_NEAR(mass[1], 0.75 * target, 0.5 * m_big);
}

TEST(FactoryTest, BodiesStartInsideTheirCylinderOrOnTheirDisc) {
  // No gravity, no velocity: bodies stay where they were put.
  std::string cyl = Patch(kPour, "\"templates\"", "\"simulation\": {\"gravity\": [0, 0, 0]},\n  \"templates\"");
  cyl = Patch(cyl, "\"velocity\": [0, 0, -1]", "\"velocity\": [0, 0, 0]");
  const std::string box = "{\"type\": \"box\", \"lo\": [-0.03, -0.03, 0.05], \"hi\": [0.03, 0.03, 0.07]}";
  std::string tilted = Patch(cyl, box, "{\"type\": \"cylinder\", \"center\": [0.01, 0, 0.02], "
                                       "\"axis\": [1, 0, 1], \"radius\": 0.015, \"height\": 0.03}");
  Ran r = RunPour(tilted, "factory_cylinder");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  EXPECT_EQ(r.sim->num_bodies(), 50);
  const Eigen::Vector3d c(0.01, 0, 0.02), axis = Eigen::Vector3d(1, 0, 1).normalized();
  for (const BodyState& b : r.sim->TakeSnapshot().bodies) {
    const Eigen::Vector3d d = b.position - c;
    const double along = d.dot(axis), off = (d - along * axis).norm();
    EXPECT_GE(along, 0.002 - 1e-12);
    EXPECT_LE(along, 0.03 - 0.002 + 1e-12);
    EXPECT_LE(off, 0.015 - 0.002 + 1e-12);
  }
  Ran disc = RunPour(Patch(cyl, box, "{\"type\": \"disc\", \"center\": [0, 0, 0.05], "
                                 "\"normal\": [0, 0, 1], \"radius\": 0.03}"),
                 "factory_disc");
  ASSERT_TRUE(disc.summary.ok()) << disc.summary.status().message();
  EXPECT_EQ(disc.sim->num_bodies(), 50);
  for (const BodyState& b : disc.sim->TakeSnapshot().bodies) {
    EXPECT_LE(std::abs(b.position.z() - 0.05), 0.002 * (1 + 1e-6));  // centres on the face
    EXPECT_LE(std::hypot(b.position.x(), b.position.y()), 0.03 - 0.002 + 1e-12);
  }
}

TEST(FactoryTest, ARegionTooFullSaysSoAndCatchesUpOnceTheBodiesFallAway) {
  // A 9 mm cube holds one or two 4 mm balls at a time; 100 are due each 0.01 s. Those placed
  // fall out of it at 1 m/s, so each insertion finds room for a few more: fewer than asked,
  // said on the progress stream, and more than one insertion's worth in all.
  std::string text = Patch(kPour, "\"lo\": [-0.03, -0.03, 0.05], \"hi\": [0.03, 0.03, 0.07]",
                           "\"lo\": [0, 0, 0.05], \"hi\": [0.009, 0.009, 0.059]");
  text = Patch(text, "\"rate\": 1000", "\"rate\": 10000");
  Ran r = RunPour(text, "factory_full");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  const FactoryReport& f = r.summary->factories[0];
  EXPECT_EQ(f.asked_bodies, 500);
  EXPECT_EQ(f.short_insertions, 5);
  EXPECT_LT(f.bodies, 60);
  EXPECT_GT(f.bodies, 8);  // one insertion finds room for at most 8 (one per corner)
  EXPECT_NE(r.progress.find("scene.json: pour: inserted "), std::string::npos) << r.progress;
  EXPECT_NE(r.progress.find("(the region is too full); the rest are due again at the next insertion"),
            std::string::npos)
      << r.progress;
}

TEST(FactoryTest, AStoppedAndResumedPourWritesTheSameFiles) {
  std::string text = Patch(kPour, "\"time\": 0.045", "\"time\": 0.08");
  text = Patch(text, "\"snapshot_interval\": 0", "\"snapshot_interval\": 0.02, \"formats\": [\"csv\"]");
  Result<Scene> s = ParseScene(text, "scene.json", "");
  ASSERT_TRUE(s.ok()) << s.status().message();
  auto run = [&](const std::string& dir, int cancel_at) -> Result<RunSummary> {
    Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
    if (!b.ok()) return b.status();
    RunnerOptions ro;
    ro.out_dir = dir;
    ro.progress = nullptr;
    ro.resume_interval_s = 1e9;
    ro.resume = true;
    ro.resume_key = "k";
    int polls = 0;
    ro.cancelled = [&] { return cancel_at > 0 && ++polls == cancel_at; };
    return RunScene(*s, &*b, ro);
  };
  const std::string ref = ::testing::TempDir() + "/factory_ref", cut = ::testing::TempDir() + "/factory_cut";
  std::filesystem::remove_all(ref);
  std::filesystem::remove_all(cut);
  Result<RunSummary> a = run(ref, 0);
  ASSERT_TRUE(a.ok()) << a.status().message();
  // Stopped a little past 0.03 s (three insertions in), then carried on to the end.
  const long stop_poll = static_cast<long>(0.033 / a->time_step / 10);
  Result<RunSummary> b1 = run(cut, static_cast<int>(stop_poll));
  ASSERT_TRUE(b1.ok()) << b1.status().message();
  EXPECT_EQ(b1->stop_reason, StopReason::kInterrupted);
  EXPECT_GT(b1->factories[0].bodies, 20);
  EXPECT_LT(b1->factories[0].bodies, 80);
  Result<RunSummary> b2 = run(cut, 0);
  ASSERT_TRUE(b2.ok()) << b2.status().message();
  EXPECT_GT(b2->resumed_at_step, 0);
  EXPECT_EQ(b2->factories[0].bodies, a->factories[0].bodies);
  EXPECT_EQ(a->factories[0].bodies, 80);
  auto strip = [](std::string text) {
    std::string out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
      if (line.find("wall_time") == std::string::npos) out += line + "\n";
    return out;
  };
  for (const char* f : {"timeseries.csv", "summary.json", "snap_000004.csv"}) {
    const std::string x = strip(ReadAll(ref + "/" + f)), y = strip(ReadAll(cut + "/" + f));
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, y) << f;
  }
}

TEST(FactoryTest, BadFactoriesAreNamed) {
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases = {
      {"\"rate\": 1000", "\"rate\": 1000, \"mass_rate\": 1",
       "factories[0]: give exactly one of \"rate\" (bodies/s) or \"mass_rate\" (kg/s)"},
      {"\"end\": 0.1", "\"end\": 0", "factories[0].end: must be > start (0 s), got 0"},
      {"\"interval\": 0.01", "\"interval\": 0", "factories[0].interval: must be > 0 s"},
      {"{\"type\": \"box\",", "{\"type\": \"sphere\",", "factories[0].region.type: unknown region type \"sphere\""},
      {"\"template\": \"ball\", \"rate\": 1000",
       "\"templates\": [{\"template\": \"ball\", \"mass_fraction\": 0.5}, "
       "{\"template\": \"big\", \"mass_fraction\": 0.5}], \"rate\": 1000",
       "factories[0].rate: a mix of templates is inserted by \"mass_rate\""},
      {"\"seed\": 5", "\"seed\": 5, \"colour\": 1", "unknown key \"colour\""},
  };
  for (const Case& c : cases) {
    Result<Scene> s = ParseScene(Patch(kPour, c.from, c.to), "scene.json", "");
    ASSERT_FALSE(s.ok()) << c.expect;
    EXPECT_NE(s.status().message().find(c.expect), std::string::npos)
        << "got: " << s.status().message() << "\nwant: " << c.expect;
  }
  // A region that cannot hold the template: refused before the first step.
  Ran r = RunPour(Patch(kPour, "\"hi\": [0.03, 0.03, 0.07]", "\"hi\": [0.03, 0.03, 0.053]"), "factory_small");
  ASSERT_FALSE(r.summary.ok());
  EXPECT_NE(r.summary.status().message().find(
                "scene.json: factories[0] (pour): the region is too small for template \"ball\""),
            std::string::npos)
      << r.summary.status().message();
}

// Insertion times closer than the step are one insertion per step, the counts still exact; a
// factory with more than 1e6 insertion times by the run's end is refused before it starts (an
// interval of 1e-15 s had spun for minutes inside one step, deaf to SIGTERM).
TEST(FactoryTest, InsertionTimesWithinAStepAreOneAndTooManyAreRefused) {
  Ran r = RunPour(Patch(kPour, "\"interval\": 0.01", "\"interval\": 1e-5"), "factory_fine");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  EXPECT_EQ(r.summary->factories[0].bodies, 45);  // round(1000 / s x 0.045 s)
  EXPECT_EQ(r.summary->factories[0].insertions, 4500);
  Ran bad = RunPour(Patch(kPour, "\"interval\": 0.01", "\"interval\": 1e-15"), "factory_spin");
  ASSERT_FALSE(bad.summary.ok());
  EXPECT_NE(bad.summary.status().message().find("insertion times by the run's end; at most 1e6"),
            std::string::npos)
      << bad.summary.status().message();
}

// A resume point's factory state that no run could have made is refused (a negative mass in
// had asked for 1e15 bodies and aborted the worker with bad_alloc).
TEST(FactoryTest, ACorruptFactoryStateIsRefused) {
  Result<Scene> s = ParseScene(kPour, "scene.json", "");
  ASSERT_TRUE(s.ok());
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok());
  Result<std::unique_ptr<Factories>> f = Factories::Make(*s, b->sim.get());
  ASSERT_TRUE(f.ok()) << f.status().message();
  const std::string good = (*f)->Encode();
  EXPECT_TRUE((*f)->Decode(good).ok());
  std::string bad = good;
  const double negative = -1e10;
  std::memcpy(&bad[bad.size() - 8], &negative, 8);  // the component's inserted mass
  EXPECT_FALSE((*f)->Decode(bad).ok());
  bad = good;
  const int64_t back = -1;
  std::memcpy(&bad[8], &back, 8);  // the next insertion's index
  EXPECT_FALSE((*f)->Decode(bad).ok());
  EXPECT_FALSE((*f)->Decode(good.substr(0, good.size() - 1)).ok());
}

// A mass rate with a size distribution: each insertion's few bodies drawn by number keep the
// sieve's split (half the mass in 4-8 mm), where drawing them by mass had dropped nearly every
// large body (a coarse share of 0 at 0.002 kg/s). About 25 coarse bodies: 0.5 +- 0.2.
TEST(FactoryTest, AMassRateKeepsASieveCurvesSplit) {
  std::string text = Patch(kPour, "{\"name\": \"ball\", \"sphere\": {\"radius\": 0.002}}",
                           "{\"name\": \"ball\", \"sphere\": {\"radius\": 0.002}, \"size\": "
                           "{\"distribution\": \"sieve\", \"diameters\": [0.002, 0.004, 0.008], "
                           "\"passing\": [0, 0.5, 1]}}");
  text = Patch(text, "\"rate\": 1000", "\"mass_rate\": 0.02");
  text = Patch(text, "\"end\": 0.1", "\"end\": 0.5");
  text = Patch(text, "\"time\": 0.045", "\"time\": 0.5");
  text = Patch(text, "\"templates\"", "\"simulation\": {\"gravity\": [0, 0, 0]},\n  \"templates\"");
  text = Patch(text, "\"lo\": [-0.03, -0.03, 0.05], \"hi\": [0.03, 0.03, 0.07]",
               "\"lo\": [-0.1, -0.1, 0.05], \"hi\": [0.1, 0.1, 0.15]");
  text = Patch(text, "\"velocity\": [0, 0, -1]", "\"velocity\": [0, 0, 0]");
  Ran r = RunPour(text, "factory_sieve_rate");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  double coarse = 0, total = 0;
  for (const BodyState& b : r.sim->TakeSnapshot().bodies) {
    total += b.mass;
    if (b.scale > 1.0) coarse += b.mass;  // volume-equivalent diameter above 4 mm
  }
  EXPECT_NEAR(total, 0.01, 0.3 * 0.01);
  EXPECT_NEAR(coarse / total, 0.5, 0.2);
  std::printf("  sieve by mass rate: %.4f kg, coarse share %.3f\n", total, coarse / total);
}

// The run does not stop at rest before a factory's first insertion (an empty scene has no
// kinetic energy), nor before its last.
TEST(FactoryTest, TheRunIsNotAtRestBeforeTheFactoriesAreDone) {
  std::string text = Patch(kPour, "\"start\": 0, \"end\": 0.1", "\"start\": 0.05, \"end\": 0.08");
  text = Patch(text, "{\"time\": 0.045}",
               "{\"at_rest\": {\"kinetic_energy_per_body\": 2e-6, \"sustain\": 0.005, "
               "\"max_time\": 2}}");
  // Rolling resistance, so that the balls do stop rolling on the floor.
  text = Patch(text, "\"templates\"",
               "\"default_interaction\": {\"rolling_friction\": 0.3},\n  \"templates\"");
  Ran r = RunPour(text, "factory_rest");
  ASSERT_TRUE(r.summary.ok()) << r.summary.status().message();
  EXPECT_EQ(r.summary->factories[0].bodies, 30);
  EXPECT_EQ(r.summary->stop_reason, StopReason::kAtRest)
      << Name(r.summary->stop_reason) << " at " << r.summary->simulated_time << " s";
  EXPECT_GT(r.summary->simulated_time, 0.08);
  // Without an end the factory inserts until the run's cap: never at rest before (the empty
  // scene had stopped "at rest" at 0.005 s, before the first insertion at 0.05 s).
  std::string endless = Patch(text, "\"start\": 0.05, \"end\": 0.08", "\"start\": 0.05");
  endless = Patch(endless, "\"max_time\": 2}", "\"max_time\": 0.1}");
  Ran e = RunPour(endless, "factory_endless");
  ASSERT_TRUE(e.summary.ok()) << e.summary.status().message();
  EXPECT_EQ(e.summary->stop_reason, StopReason::kMaxTime) << Name(e.summary->stop_reason);
  EXPECT_EQ(e.summary->factories[0].bodies, 50);  // insertions at 0.05 ... 0.09 s, 10 each
}

}  // namespace
}  // namespace dem::scene
