// The settle stage's local damping (stages.settle.damping, damping_below): a layer of balls
// dropped onto a floor with restitution 1 and no friction never comes to rest undamped, and
// does with damping; the damping starts at the stated energy and time and is off in the run
// stage; a settle stopped after the damping started and resumed writes the same files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "worker/scene/json.h"
#include "worker/scene/runner.h"
#include "worker/scene/scene.h"
#include "worker/scene/scene_builder.h"
#include "tests/scene/scene_test_util.h"

namespace dem::scene {
namespace {

using testutil::Patch;
using testutil::ReadAll;

// 16 balls of 2 mm dropped from 1-6 mm above an elastic, frictionless floor: undamped, they
// bounce for ever (a ball's kinetic energy at 1 mm of fall is 3e-6 J, far above the threshold).
const char kBounce[] = R"({
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "default_interaction": {"restitution": 1, "sliding_friction": 0},
  "templates": [{"name": "ball", "sphere": {"radius": 0.002}}],
  "walls": [{"name": "floor", "type": "plane", "normal": [0, 0, 1]}],
  "insertion": [
    {"name": "layer", "template": "ball", "count": 16, "seed": 3, "packing": "lattice",
     "region": {"lo": [-0.009, -0.009, 0.003], "hi": [0.009, 0.009, 0.008]}}
  ],
  "stages": {
    "settle": {"kinetic_energy_per_body": 1e-10, "sustain": 0.01, "min_time": 0.02,
               "max_time": 0.5},
    "run": {"time": 0.01}
  },
  "outputs": {"timeseries_interval": 0.005, "snapshot_interval": 0, "formats": ["csv"]}
})";

struct Ran {
  Result<RunSummary> summary = Status::Internal("not run");
  std::unique_ptr<Simulation> sim;
  std::string progress;
};

Ran RunBounce(const std::string& text, const std::string& dir, int cancel_at = 0) {
  Ran out;
  Result<Scene> s = ParseScene(text, "scene.json", "");
  EXPECT_TRUE(s.ok()) << s.status().message();
  if (!s.ok()) return out;
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  EXPECT_TRUE(b.ok()) << b.status().message();
  if (!b.ok()) return out;
  RunnerOptions ro;
  ro.out_dir = dir;
  char* buf = nullptr;
  size_t len = 0;
  FILE* progress = open_memstream(&buf, &len);
  ro.progress = progress;
  ro.resume_interval_s = 1e9;
  ro.resume = true;
  ro.resume_key = "k";
  int polls = 0;
  ro.cancelled = [&] { return cancel_at > 0 && ++polls == cancel_at; };
  out.summary = RunScene(*s, &*b, ro);
  std::fclose(progress);
  out.progress.assign(buf, len);
  std::free(buf);
  out.sim = std::move(b->sim);
  return out;
}

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(d);
  return d;
}

TEST(SettleDampingTest, ABouncingLayerSettlesOnlyWithDampingWhichIsOffInTheRun) {
  Ran undamped = RunBounce(kBounce, Dir("settle_undamped"));
  ASSERT_TRUE(undamped.summary.ok()) << undamped.summary.status().message();
  EXPECT_EQ(undamped.summary->settle_reason, SettleReason::kMaxTime);

  const std::string text =
      Patch(kBounce, "\"max_time\": 0.5}", "\"max_time\": 0.5, \"damping\": 0.5}");
  Ran damped = RunBounce(text, Dir("settle_damped"));
  ASSERT_TRUE(damped.summary.ok()) << damped.summary.status().message();
  EXPECT_EQ(damped.summary->settle_reason, SettleReason::kSettled);
  EXPECT_LT(damped.summary->settle_time, 0.25);
  EXPECT_EQ(damped.sim->local_damping(), 0.0);  // off again for the run stage
  EXPECT_NE(damped.progress.find("[settle] damping 0.5 from the start"), std::string::npos)
      << damped.progress;

  // With an onset energy below what the bouncing layer ever falls to undamped, the damping
  // never starts and the stage runs to its cap as without it.
  Ran late = RunBounce(Patch(text, "\"damping\": 0.5}", "\"damping\": 0.5, \"damping_below\": 1e-12}"),
                 Dir("settle_late"));
  ASSERT_TRUE(late.summary.ok()) << late.summary.status().message();
  EXPECT_EQ(late.summary->settle_reason, SettleReason::kMaxTime);
  EXPECT_EQ(late.progress.find("[settle] damping"), std::string::npos) << late.progress;
}

// The damping starts at min_time (0.02 s: the energy is below damping_below throughout); the
// run is stopped after that, and the resumed one must carry on damped from its first step
// (not from its first energy check), or its files differ.
TEST(SettleDampingTest, ASettleStoppedAfterTheDampingStartedResumesDamped) {
  const std::string text = Patch(kBounce, "\"max_time\": 0.5}",
                                 "\"max_time\": 0.5, \"damping\": 0.3, \"damping_below\": 1}");
  const std::string ref = Dir("settle_resume_ref"), cut = Dir("settle_resume_cut");
  Ran a = RunBounce(text, ref);
  ASSERT_TRUE(a.summary.ok()) << a.summary.status().message();
  ASSERT_EQ(a.summary->settle_reason, SettleReason::kSettled);
  EXPECT_NE(a.progress.find("[settle] damping 0.3 from t=0.02"), std::string::npos) << a.progress;
  // Polled every 10 steps: stop about half-way through the settling, well after 0.02 s.
  const int stop_poll = static_cast<int>(a.summary->settle_steps / 20);
  ASSERT_GT(stop_poll * 10 * a.summary->time_step, 0.03);
  Ran b1 = RunBounce(text, cut, stop_poll);
  ASSERT_TRUE(b1.summary.ok()) << b1.summary.status().message();
  EXPECT_EQ(b1.summary->stop_reason, StopReason::kInterrupted);
  Ran b2 = RunBounce(text, cut);
  ASSERT_TRUE(b2.summary.ok()) << b2.summary.status().message();
  EXPECT_GT(b2.summary->resumed_at_step, 0);
  EXPECT_EQ(b2.summary->settle_steps, a.summary->settle_steps);
  for (const char* f : {"timeseries.csv", "snap_000001.csv"}) {
    const std::string x = ReadAll(ref + "/" + f), y = ReadAll(cut + "/" + f);
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, y) << f;
  }
}

TEST(SettleDampingTest, BadDampingIsNamed) {
  for (const char* bad : {"1", "-0.1", "\"x\""}) {
    Result<Scene> s = ParseScene(
        Patch(kBounce, "\"max_time\": 0.5}", std::string("\"max_time\": 0.5, \"damping\": ") + bad + "}"),
        "scene.json", "");
    ASSERT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.status().message().find("stages.settle.damping"), std::string::npos)
        << s.status().message();
  }
  Result<Scene> s = ParseScene(
      Patch(kBounce, "\"max_time\": 0.5}", "\"max_time\": 0.5, \"damping_below\": 0}"),
      "scene.json", "");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("stages.settle.damping_below"), std::string::npos)
      << s.status().message();
}

}  // namespace
}  // namespace dem::scene
