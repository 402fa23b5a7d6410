// The flume scenario: presets, case files, particle shapes, the built scene, and a tiny case
// end to end at two slopes against the paper's Table 4 direction.
#include "worker/scenario/flume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "worker/engine/engine.h"
#include "worker/scenario/case_runner.h"
#include "worker/scenario/case_file.h"
#include "model/flume_params.h"

namespace dem::scenario {
namespace {

TEST(PresetsTest, FivePresetsInOrderAndStandardChangesOnlyG) {
  const auto& p = Presets();
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[0].name, "paper");
  EXPECT_EQ(p[1].name, "standard");
  EXPECT_EQ(p[2].name, "medium");
  EXPECT_EQ(p[3].name, "quick");
  EXPECT_EQ(p[4].name, "tiny");
  EXPECT_TRUE(DescribeChanges(p[0].params).empty());
  const auto std_changes = DescribeChanges(p[1].params);
  ASSERT_EQ(std_changes.size(), 1u);
  EXPECT_NE(std_changes[0].find("shear_modulus_pa"), std::string::npos);
  // medium differs from standard in the two diameters only, both doubled.
  const FlumeParams& st = p[1].params;
  const FlumeParams& md = p[2].params;
  EXPECT_DOUBLE_EQ(md.fine_diameter_m, 2 * st.fine_diameter_m);
  EXPECT_DOUBLE_EQ(md.coarse_diameter_m, 2 * st.coarse_diameter_m);
  const auto a = ParamList(st), b = ParamList(md);
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += a[i].second != b[i].second;
  EXPECT_EQ(differ, 2);
  for (const Preset& preset : p) EXPECT_TRUE(preset.params.Validate().ok()) << preset.name;
}

TEST(PresetsTest, FillLatticeIsZeroOrOne) {
  FlumeParams p;
  EXPECT_TRUE(p.Validate().ok());
  p.fill_lattice = 1;
  EXPECT_TRUE(p.Validate().ok());
  p.fill_lattice = 0.5;
  const Status st = p.Validate();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("fill_lattice must be 0 (at random) or 1 (on a lattice), got 0.5"),
            std::string::npos)
      << st.message();
  p.fill_lattice = 0;
  p.fill_speed_m_s = -1;
  EXPECT_NE(p.Validate().message().find("fill_speed_m_s must be in [0, 10]"), std::string::npos);
}

TEST(PresetsTest, OverrideByNameAndUnknownNameIsNamed) {
  FlumeParams f;
  ASSERT_TRUE(ApplyOverride(&f, "total_mass_kg", 12).ok());
  EXPECT_EQ(f.total_mass_kg, 12);
  const Status s = ApplyOverride(&f, "total_mass", 12);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("total_mass"), std::string::npos);
  f.poisson_ratio = 0.7;
  const Status v = f.Validate();
  EXPECT_NE(v.message().find("poisson_ratio"), std::string::npos);
  EXPECT_NE(v.message().find("[0, 0.5)"), std::string::npos);
}

TEST(CaseSpecTest, ParsesTheApiFields) {
  Result<CaseSpec> c = ParseCase(
      R"({"slope_deg": 45, "stone_pct": 30, "preset": "tiny", "replicate": 2,
          "overrides": {"shear_modulus_pa": 2e7}})",
      "case.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->slope_deg, 45);
  EXPECT_EQ(c->stone_pct, 30);
  EXPECT_EQ(c->preset, "tiny");
  EXPECT_EQ(c->replicate, 2);
  EXPECT_EQ(c->PackingSeed(), 3u);
  Result<FlumeParams> p = c->Params();
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->shear_modulus_pa, 2e7);
  EXPECT_EQ(p->total_mass_kg, FindPreset("tiny")->params.total_mass_kg);
}

TEST(CaseSpecTest, ErrorsNameTheFieldAndRange) {
  const auto message = [](const char* text) {
    Result<CaseSpec> c = ParseCase(text, "case.json");
    return c.ok() ? std::string("ok") : c.status().message();
  };
  EXPECT_NE(message(R"({"slope_deg": 95, "stone_pct": 30})").find("slope_deg"), std::string::npos);
  EXPECT_NE(message(R"({"slope_deg": 95, "stone_pct": 30})").find("(0, 90)"), std::string::npos);
  EXPECT_NE(message(R"({"slope_deg": 45, "stone_pct": -1})").find("stone_pct"), std::string::npos);
  EXPECT_NE(message(R"({"slope_deg": 45, "stone_pct": 30, "preset": "fast"})").find("quick"),
            std::string::npos);
  EXPECT_NE(message(R"({"slope_deg": 45, "stone_pct": 30, "slope": 3})").find("slope"),
            std::string::npos);
  EXPECT_NE(message(R"({"slope_deg": 45, "stone_pct": 30, "overrides": {"density": 1}})")
                .find("density"),
            std::string::npos);
  EXPECT_NE(message(R"({"slope_deg": 45, "stone_pct": 30, "overrides": {"restitution": 2}})")
                .find("restitution"),
            std::string::npos);
  EXPECT_NE(message(R"({"stone_pct": 30})").find("slope_deg"), std::string::npos);
  EXPECT_TRUE(LooksLikeCase(R"({"slope_deg": 45, "stone_pct": 30})"));
  EXPECT_FALSE(LooksLikeCase(R"({"materials": []})"));
}


// A resume point's key follows what the case resolves to: an override that restates the
// preset's value is the same run, any parameter moved is another (so a build whose version
// string does not change with its code, a dirty tree, cannot resume a point made under other
// defaults).
TEST(CaseSpecTest, TheResumeKeyFollowsTheResolvedParameters) {
  CaseSpec a;
  a.preset = "standard";
  const FlumeParams standard = FindPreset("standard")->params;
  CaseSpec same = a;
  same.overrides = {{"rayleigh_fraction", standard.rayleigh_fraction},
                    {"shear_modulus_pa", standard.shear_modulus_pa}};
  EXPECT_EQ(CaseResumeKey(a), CaseResumeKey(same));
  int moved = 0;
  for (const auto& [name, value] : ParamList(standard)) {
    CaseSpec b = a;
    b.overrides = {{name, value == 0 ? 1 : value * 1.01}};
    if (!b.Params().ok()) continue;  // e.g. a 0/1 switch or a range's edge: not a case
    EXPECT_NE(CaseResumeKey(a), CaseResumeKey(b)) << name;
    ++moved;
  }
  EXPECT_GT(moved, 25);
  CaseSpec other_replicate = a;
  other_replicate.replicate = 1;
  EXPECT_NE(CaseResumeKey(a), CaseResumeKey(other_replicate));
}
TEST(FlumeTest, CoarseFineVolumeRatioIs46Point9) {
  Result<ParticleShapes> s = MakeParticleShapes(FlumeParams{});
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_NEAR(s->ratio(), 46.9, 0.02 * 46.9);  // the issue's tolerance
  EXPECT_NEAR(s->ratio(), 46.9, 1e-3);         // what the solver achieves
  EXPECT_EQ(s->fine.spheres.size(), 4u);
  EXPECT_EQ(s->coarse.spheres.size(), 4u);
  EXPECT_DOUBLE_EQ(s->fine.spheres[0].radius, 0.002);
  EXPECT_DOUBLE_EQ(s->coarse.spheres[0].radius, 0.007);
  // The union of a fine clump is less than four spheres (they overlap) and more than one.
  const double v1 = 4.0 / 3.0 * M_PI * 0.002 * 0.002 * 0.002;
  EXPECT_GT(s->fine_volume, v1);
  EXPECT_LT(s->fine_volume, 4 * v1);
}

TEST(FlumeTest, UnreachableRatioIsNamed) {
  FlumeParams p;
  p.volume_ratio = 500;
  Result<ParticleShapes> s = MakeParticleShapes(p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("volume_ratio"), std::string::npos);
}

// Issue 18.1: density 1e-300 makes 30 kg some 1e305 particles; the count overflowed lround
// to a negative number, which passed every check, and the worker died in vector::insert.
TEST(FlumeTest, ACountPastEveryLimitIsRefusedNamingMassAndDensity) {
  for (double density : {1e-300, 1e-6}) {
    FlumeParams p = FindPreset("tiny")->params;
    p.density_kg_m3 = density;
    ASSERT_TRUE(p.Validate().ok());
    CaseSpec c;
    c.slope_deg = 45;
    c.stone_pct = 30;
    Result<FlumeScene> fs = BuildFlumeScene(c, p);
    ASSERT_FALSE(fs.ok()) << density;
    EXPECT_EQ(fs.status().code(), Status::Code::kInvalidArgument);
    const std::string& m = fs.status().message();
    EXPECT_NE(m.find("density_kg_m3"), std::string::npos) << m;
    EXPECT_NE(m.find("at most 1e+08"), std::string::npos) << m;
    EXPECT_FALSE(EstimateCost(c, p).ok());
  }
}

// demd's estimate (dem_params, no clump built) agrees with the scene the worker builds: the
// fine clump's unit volume, the counts (to one body: the coarse shape is solved to 1e-5) and
// the time step; every preset passes the limits at every stone content of the paper's grid.
TEST(FlumeTest, TheSizeEstimateMatchesTheBuiltScene) {
  const FlumeParams q = FindPreset("quick")->params;
  Result<ParticleShapes> shapes = MakeParticleShapes(q);
  ASSERT_TRUE(shapes.ok());
  const double rf = 0.5 * q.fine_diameter_m;
  EXPECT_NEAR(shapes->fine_volume / (rf * rf * rf), kFineClumpUnitVolume, 1e-7);
  for (const Preset& preset : Presets()) {
    for (double stone : {0.0, 10.0, 30.0, 50.0, 100.0}) {
      const CaseSize size = EstimateSize(stone, preset.params);
      EXPECT_TRUE(CheckSize(stone, preset.params).ok()) << preset.name << " " << stone;
      if (preset.name == "paper") continue;  // built like standard, with 10x the step count
      CaseSpec c;
      c.slope_deg = 45;
      c.stone_pct = stone;
      Result<FlumeScene> fs = BuildFlumeScene(c, preset.params);
      ASSERT_TRUE(fs.ok()) << fs.status().message();
      EXPECT_NEAR(size.fine_bodies, fs->fine_bodies, 1) << preset.name << " " << stone;
      EXPECT_NEAR(size.coarse_bodies, fs->coarse_bodies, 1) << preset.name << " " << stone;
      Result<CostEstimate> e = EstimateCost(c, preset.params);
      ASSERT_TRUE(e.ok());
      const double r = 0.5 * preset.params.fine_diameter_m;
      EXPECT_DOUBLE_EQ(size.time_step_s,
                       preset.params.rayleigh_fraction *
                           RayleighTime(r, preset.params.density_kg_m3,
                                        preset.params.shear_modulus_pa,
                                        preset.params.poisson_ratio));
    }
  }
}

// What no worker would run is refused before anything is built, naming the estimate and the
// limit: 1 mm fine grains (29 million spheres), 1e-9 kg (no particle), a coarse volume no
// 4-sphere clump has, and a run cap of 1e5 s (28 h of flow: 2e15 sphere-steps).
TEST(FlumeTest, SizesPastTheLimitsAreRefusedWithTheEstimate) {
  struct Bad {
    const char* field;
    double value;
    double coarse_diameter_m;  // 0: the preset's
    const char* says;
  };
  const Bad bad[] = {
      {"fine_diameter_m", 1e-3, 3.5e-3, "spheres (about"},  // standard's diameter ratio
      {"fine_diameter_m", 1e-3, 0, "cannot be reached"},    // against 14 mm coarse grains
      {"total_mass_kg", 1e-9, 0, "less than half of one particle"},
      {"volume_ratio", 1e6, 0, "cannot be reached"},
      {"volume_ratio", 1.0, 0, "cannot be reached"},
      {"max_run_time_s", 1e5, 0, "sphere-steps (about"},
      // Found by review: a snapshot every step (standard: 500k snapshots of 180 MB).
      {"snapshot_interval_s", 1e-9, 0, "particle snapshots; at most 10000"},
      {"snapshot_interval_s", 0.002, 0, "GB of files; at most 200 GB"},
  };
  for (const Bad& b : bad) {
    FlumeParams p = FindPreset("standard")->params;
    ASSERT_TRUE(ApplyOverride(&p, b.field, b.value).ok()) << b.field;
    if (b.coarse_diameter_m > 0) p.coarse_diameter_m = b.coarse_diameter_m;
    ASSERT_TRUE(p.Validate().ok()) << b.field << ": " << p.Validate().message();
    const Status st = CheckSize(30, p);
    ASSERT_FALSE(st.ok()) << b.field;
    EXPECT_NE(st.message().find(b.says), std::string::npos) << st.message();
    CaseSpec c;
    c.slope_deg = 45;
    c.stone_pct = 30;
    Result<FlumeScene> fs = BuildFlumeScene(c, p);
    ASSERT_FALSE(fs.ok()) << b.field;
    EXPECT_EQ(fs.status().message(), st.message());
  }
  FlumeParams p = FindPreset("standard")->params;
  p.fine_diameter_m = 1e-3;
  p.coarse_diameter_m = 3.5e-3;
  const CaseSize s = EstimateSize(30, p);
  EXPECT_GT(s.spheres, 2.5e7);
  EXPECT_LT(s.spheres, 3.2e7);  // 64x standard's 452k
  EXPECT_NE(CheckSize(30, p).message().find("at most 1e+07"), std::string::npos);
}

// A fill that cannot fit its region is refused before anything is built, by the worker and by
// demd at submission (the same function): 1000 kg in the quick box (bounding spheres of 6.8x
// its volume), a coarse grain wider than the box is tall, and a lattice with fewer sites than
// clumps. Each bound is a lower bound on what the insertion needs, so nothing it refuses
// could have been placed.
TEST(FlumeTest, AFillThatCannotFitItsRegionIsRefusedBeforeItIsBuilt) {
  struct Bad {
    std::vector<std::pair<const char*, double>> set;
    double stone;
    const char* says;
  };
  const Bad bad[] = {
      {{{"total_mass_kg", 1000}}, 30, "exceed the fill region"},
      {{{"coarse_diameter_m", 0.22}, {"volume_ratio", 2000}}, 50, "too small along box_height_m"},
      {{{"total_mass_kg", 70}, {"fill_lattice", 1}}, 0, "fill_lattice 1: the fine clumps"},
  };
  for (const Bad& b : bad) {
    FlumeParams p = FindPreset("quick")->params;
    for (const auto& [field, value] : b.set) ASSERT_TRUE(ApplyOverride(&p, field, value).ok());
    ASSERT_TRUE(p.Validate().ok()) << p.Validate().message();
    const Status st = CheckSize(b.stone, p);
    ASSERT_FALSE(st.ok()) << b.says;
    EXPECT_NE(st.message().find(b.says), std::string::npos) << st.message();
    CaseSpec c;
    c.slope_deg = 45;
    c.stone_pct = b.stone;
    EXPECT_EQ(BuildFlumeScene(c, p).status().message(), st.message());  // the worker's refusal
  }
  // Inside the bounds: 30 kg of fine quick grains on a lattice.
  FlumeParams p = FindPreset("quick")->params;
  ASSERT_TRUE(ApplyOverride(&p, "fill_lattice", 1).ok());
  EXPECT_TRUE(CheckSize(0, p).ok()) << CheckSize(0, p).message();
}

TEST(FlumeTest, SceneHasTheGeometryOfTheDesign) {
  CaseSpec c;
  c.slope_deg = 30;
  c.stone_pct = 50;
  const FlumeParams p = FindPreset("quick")->params;
  Result<FlumeScene> fs = BuildFlumeScene(c, p);
  ASSERT_TRUE(fs.ok()) << fs.status().message();
  const scene::Scene& s = fs->scene;
  const scene::WallSpec* floor = nullptr;
  const scene::WallSpec* gate = nullptr;
  const scene::WallSpec* plate = nullptr;
  for (const auto& w : s.walls) {
    if (w.name == "chute_floor") floor = &w;
    if (w.name == "gate") gate = &w;
    if (w.name == "base_plate") plate = &w;
  }
  ASSERT_TRUE(floor && gate && plate);
  // The chute floor ends at the toe (origin) and rises at the slope.
  const Vec3 end{floor->center.x + floor->half_u.x, floor->center.y + floor->half_u.y,
                 floor->center.z + floor->half_u.z};
  EXPECT_NEAR(end.y, 0, 1e-12);
  EXPECT_NEAR(end.z, 0, 1e-12);
  EXPECT_NEAR(2 * Norm(floor->half_u), p.chute_length_m, 1e-12);
  EXPECT_NEAR(std::atan2(-floor->half_u.z, floor->half_u.y) * 180 / M_PI, 30, 1e-9);
  EXPECT_EQ(gate->motion.remove_at, 0.0);
  EXPECT_NEAR(plate->center.y, 0.5 * p.plate_length_m, 1e-12);
  EXPECT_NEAR(2 * Norm(plate->half_v), p.plate_width_m, 1e-12);
  // Half the mass each way, to within half a body of each kind.
  const double mf = fs->shapes.fine_volume * p.density_kg_m3;
  const double mc = fs->shapes.coarse_volume * p.density_kg_m3;
  EXPECT_NEAR(fs->coarse_mass, 15.0, 0.5 * mc);
  EXPECT_NEAR(fs->fine_mass, 15.0, 0.5 * mf);
  // One sink: everything whose centre is a coarse diameter below the plate's top goes.
  ASSERT_EQ(fs->scene.sinks.size(), 1u);
  const Sink& sink = fs->scene.sinks[0];
  EXPECT_EQ(sink.name, "off_plate");
  EXPECT_EQ(sink.kind, Sink::Kind::kHalfSpace);
  EXPECT_EQ(sink.point.z(), -p.coarse_diameter_m);
  EXPECT_EQ(sink.normal, Eigen::Vector3d(0, 0, 1));
}

TEST(FlumeTest, CostEstimateOfQuickFitsTheBudget) {
  CaseSpec c;  // slope 45, stone 30
  c.preset = "quick";
  Result<CostEstimate> e = EstimateCost(c, FindPreset("quick")->params);
  ASSERT_TRUE(e.ok());
  EXPECT_GT(e->spheres, 1000);
  EXPECT_GT(e->time_step, 1e-5);
}

// The tiny preset at 30 and 65 degrees: the steeper chute sends the material further and
// leaves a thinner deposit (the paper's Table 4: runout up, maximum thickness down). Without
// stones: in tiny, a few coarse clumps 0.14 m across would set the maximum thickness alone.
// Three replicates per slope, compared by their means: a tiny deposit's maximum thickness (the
// highest sphere top) scatters by about 0.01 m between packings, as much as the slope moves it,
// so one replicate each went either way as rounding-level engine changes moved the flow (with
// 57a53e5: 30 deg 0.127, 0.118, 0.140 m; 65 deg 0.135, 0.112, 0.109 m). The runout differs
// by twice itself and is checked case by case. Six cases, two at a time, one thread each.
TEST(FlumeCaseTest, TinyRunoutGrowsAndThicknessFallsWithSlope) {
  const std::string root = testing::TempDir() + "/flume_case_test";
  std::filesystem::remove_all(root);
  constexpr int kReplicates = 3, kCases = 2 * kReplicates;
  const double slopes[2] = {30, 65};
  std::vector<Result<CaseResult>> results(kCases, Status::Internal("not run"));
  std::vector<std::string> dirs(kCases);
  for (int k = 0; k < kCases; ++k) dirs[k] = root + "/s" + std::to_string(k);
  // Case k: slope k % 2, replicate k / 2.
  std::vector<std::thread> workers;
  for (int w = 0; w < 2; ++w) {
    workers.emplace_back([&, w] {
      for (int k = w; k < kCases; k += 2) {
        CaseSpec c;
        c.slope_deg = slopes[k % 2];
        c.stone_pct = 0;
        c.preset = "tiny";
        c.replicate = k / 2;
        CaseRunOptions o;
        o.out_dir = dirs[k];
        o.progress = nullptr;
        o.threads = 1;
        results[k] = RunCase(c, o);
      }
    });
  }
  for (std::thread& t : workers) t.join();
  double mean_thickness[2] = {0, 0};
  for (int k = 0; k < kCases; ++k) {
    Result<CaseResult>& r = results[k];
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_FALSE(r->deposit.empty);
    mean_thickness[k % 2] += r->scalars.at("max_thickness_m") / kReplicates;
    EXPECT_GT(r->scalars.at("deposited_mass_kg"), 0.5 * 30.0);
    // What left the plate was removed and counted: never more than what was not deposited.
    const double lost = r->scalars.at("mass_lost_kg");
    EXPECT_GE(lost, 0);
    EXPECT_DOUBLE_EQ(lost, r->scalars.at("mass_lost_fine_kg") + r->scalars.at("mass_lost_coarse_kg"));
    EXPECT_LE(r->scalars.at("deposited_mass_kg") + lost, r->scalars.at("total_mass_kg") * (1 + 1e-12));
    if (k % 2 == 1) {  // 65 deg against 30 deg, same replicate
      EXPECT_GT(r->scalars.at("runout_m"), results[k - 1]->scalars.at("runout_m"))
          << "replicate " << k / 2;
    }
    if (k >= 2) continue;
    for (const char* f : {"result.json", "case_series.csv", "outline.geojson", "force_pdf.csv"})
      EXPECT_TRUE(std::filesystem::exists(dirs[k] + "/" + f)) << f;
    std::ifstream in(dirs[k] + "/result.json");
    std::stringstream text;
    text << in.rdbuf();
    for (const char* key : {"\"runout_m\"", "\"width_m\"", "\"max_thickness_m\"", "\"area_m2\"",
                            "\"angle_pos_x_deg\"", "\"angle_neg_x_deg\"",
                            "\"critical_distance_m\"", "\"deposited_mass_kg\"",
                            "\"mass_lost_kg\"", "\"stop_reason\""})
      EXPECT_NE(text.str().find(key), std::string::npos) << key;
  }
  std::printf("  mean maximum thickness over %d replicates: 30 deg %.4f m, 65 deg %.4f m\n",
              kReplicates, mean_thickness[0], mean_thickness[1]);
  EXPECT_LT(mean_thickness[1], mean_thickness[0]);
}

// A case stopped part way through its run stage (a worker stopping) and resumed gives the
// same result as one never stopped: every file the case writes, byte for byte, apart from
// the wall times. A short tiny case (0.4 s of run) keeps it cheap.
TEST(FlumeCaseTest, StoppedAndResumedCaseGivesTheSameResult) {
  const std::string root = testing::TempDir() + "/flume_resume_test";
  std::filesystem::remove_all(root);
  CaseSpec c;
  c.slope_deg = 45;
  c.stone_pct = 30;
  c.preset = "tiny";
  c.overrides = {{"min_run_time_s", 0.3}, {"max_run_time_s", 0.4}};
  auto run = [&](const std::string& dir, int stop_at_run_poll) {
    CaseRunOptions o;
    o.out_dir = dir;
    o.progress = nullptr;
    o.threads = 1;
    o.resume_interval_s = 1e9;  // a point on stopping only
    o.resume = true;
    bool running = false;
    int polls = 0;
    o.on_sample = [&](const analysis::CaseSample&) { running = true; };
    o.cancelled = [&] { return running && ++polls == stop_at_run_poll; };
    return RunCase(c, o);
  };
  Result<CaseResult> ref = Status::Internal("not run");
  std::thread reference([&] { ref = run(root + "/ref", 0); });
  Result<CaseResult> cut = run(root + "/cut", 120);  // 1200 steps into the run stage
  if (!cut.ok()) reference.join();
  ASSERT_TRUE(cut.ok()) << cut.status().message();
  EXPECT_EQ(cut->stop_reason, StopReason::kInterrupted);
  EXPECT_TRUE(std::filesystem::exists(root + "/cut/resume_state.bin"));
  Result<CaseResult> resumed = run(root + "/cut", 0);
  reference.join();
  ASSERT_TRUE(ref.ok()) << ref.status().message();
  ASSERT_TRUE(resumed.ok()) << resumed.status().message();
  EXPECT_GT(resumed->resumed_at_step, 0);
  EXPECT_EQ(resumed->stop_reason, ref->stop_reason);
  EXPECT_EQ(resumed->series.size(), ref->series.size());
  auto read = [](const std::string& path) {
    std::ifstream in(path);
    std::string out;
    for (std::string line; std::getline(in, line);)
      if (line.find("wall_time") == std::string::npos) out += line + "\n";
    return out;
  };
  for (const char* f : {"result.json", "case_series.csv", "outline.geojson", "force_pdf.csv",
                        "timeseries.csv", "summary.json"}) {
    const std::string a = read(root + "/ref/" + f), b = read(root + "/cut/" + f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_EQ(a, b) << f;
  }
  EXPECT_EQ(resumed->scalars.at("runout_m"), ref->scalars.at("runout_m"));
}

}  // namespace
// A rigid barrier across the plate (barrier_distance_m): the flow that ran out past it without
// the barrier is held behind it, and the barrier's loads are reported (summary.json's
// wall_loads, load point at its foot): pushed downstream (+y), its peak above its mean over the
// run, and the moment about its foot that tips it forward (-x about the foot: the resultant
// acts above the foot, +y force at positive z).
TEST(FlumeCaseTest, ABarrierHoldsTheDepositAndReportsItsLoads) {
  const std::string root = testing::TempDir() + "/flume_barrier_test";
  std::filesystem::remove_all(root);
  auto run = [&](double barrier, const std::string& dir) {
    CaseSpec c;
    c.slope_deg = 65;
    c.stone_pct = 0;
    c.preset = "tiny";
    if (barrier > 0) c.overrides = {{"barrier_distance_m", barrier}, {"barrier_height_m", 0.4}};
    CaseRunOptions o;
    o.out_dir = dir;
    o.progress = nullptr;
    o.threads = 1;
    return RunCase(c, o);
  };
  Result<CaseResult> open = Status::Internal("not run");
  std::thread t([&] { open = run(0, root + "/open"); });
  Result<CaseResult> held = run(0.25, root + "/held");
  t.join();
  ASSERT_TRUE(open.ok()) << open.status().message();
  ASSERT_TRUE(held.ok()) << held.status().message();
  ASSERT_GT(open->scalars.at("runout_m"), 0.35);  // without it the flow goes well past 0.25 m
  EXPECT_LE(held->scalars.at("runout_m"), 0.25 + 0.03);
  std::ifstream in(root + "/held/summary.json");
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const size_t at = s.find("\"wall\": \"barrier\"");
  ASSERT_NE(at, std::string::npos) << s;
  auto number_after = [&](const std::string& key, int element) {
    size_t k = s.find("\"" + key + "\"", at);
    EXPECT_NE(k, std::string::npos) << key;
    k = s.find(':', k) + 1;
    for (int e = 0; e < element; ++e) k = s.find(',', k) + 1;
    while (s[k] == ' ' || s[k] == '[' || s[k] == '\n') ++k;
    return std::stod(s.substr(k));
  };
  const double peak = number_after("peak_force_N", 0);
  const double impulse_y = number_after("impulse_N_s", 1);
  ASSERT_FALSE(held->series.empty());
  const double run_time = held->series.back().time;
  EXPECT_GT(impulse_y, 0);
  EXPECT_GT(peak, impulse_y / run_time);
  EXPECT_LT(number_after("angular_impulse_N_m_s", 0), 0);
  // The result's scalars carry the same figures (summary.json's to its printed digits);
  // without a barrier they are empty (NaN).
  EXPECT_NEAR(held->scalars.at("barrier_peak_force_N"), peak, 1e-9 * peak);
  EXPECT_NEAR(held->scalars.at("barrier_peak_force_time_s"), number_after("peak_force_time_s", 0),
              1e-9);
  const double ix = number_after("impulse_N_s", 0), iz = number_after("impulse_N_s", 2);
  EXPECT_NEAR(held->scalars.at("barrier_impulse_N_s"),
              std::sqrt(ix * ix + impulse_y * impulse_y + iz * iz), 1e-9 * impulse_y);
  EXPECT_GT(held->scalars.at("barrier_peak_force_time_s"), 0);
  EXPECT_LT(held->scalars.at("barrier_peak_force_time_s"), run_time);
  EXPECT_TRUE(std::isnan(open->scalars.at("barrier_peak_force_N")));
  EXPECT_TRUE(std::isnan(open->scalars.at("barrier_impulse_N_s")));
  std::printf("  barrier at 0.25 m: peak %.1f N, impulse %.2f N s over %.2f s; runout %.3f m "
              "(open: %.3f m)\n",
              peak, impulse_y, run_time, held->scalars.at("runout_m"),
              open->scalars.at("runout_m"));
}

}  // namespace dem::scenario
