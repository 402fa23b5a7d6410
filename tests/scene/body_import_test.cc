// Imported bodies: a block read from a CSV file (the engine's own snapshot CSV included), so
// that a packing settled once starts many runs.
#include "worker/scene/body_import.h"

#include <gtest/gtest.h>

#include <cmath>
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

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d + "/";
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Balls (group 0) and two-sphere clumps (group 1) settle in a bin; the final snapshot CSV is
// the packing.
const char kSettle[] = R"({
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "default_interaction": {"restitution": 0.3, "sliding_friction": 0.5},
  "templates": [
    {"name": "ball", "sphere": {"radius": 0.002}},
    {"name": "pair", "spheres": [{"center": [-0.0015, 0, 0], "radius": 0.002},
                                 {"center": [0.0015, 0, 0], "radius": 0.002}]}
  ],
  "walls": [{"name": "bin", "type": "box", "lo": [-0.02, -0.02, 0], "hi": [0.02, 0.02, 0.1],
             "open_top": true}],
  "insertion": [
    {"name": "balls", "template": "ball", "count": 120, "seed": 2,
     "region": {"lo": [-0.02, -0.02, 0], "hi": [0.02, 0.02, 0.05]}},
    {"name": "pairs", "template": "pair", "count": 60, "seed": 3, "group": 1,
     "region": {"lo": [-0.02, -0.02, 0.05], "hi": [0.02, 0.02, 0.1]}}
  ],
  "stages": {"settle": {"kinetic_energy_per_body": 1e-10, "min_time": 0.2, "max_time": 3},
             "run": {"time": 0.002}},
  "outputs": {"formats": ["csv"], "snapshot_interval": 0, "timeseries_interval": 0.001}
})";

// The same materials and templates, the packing imported.
const char kImport[] = R"({
  "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "default_interaction": {"restitution": 0.3, "sliding_friction": 0.5},
  "templates": [
    {"name": "ball", "sphere": {"radius": 0.002}},
    {"name": "pair", "spheres": [{"center": [-0.0015, 0, 0], "radius": 0.002},
                                 {"center": [0.0015, 0, 0], "radius": 0.002}]}
  ],
  "walls": [{"name": "bin", "type": "box", "lo": [-0.02, -0.02, 0], "hi": [0.02, 0.02, 0.1],
             "open_top": true}],
  "insertion": [{"name": "packing", "file": "packing.csv"}],
  "stages": {"run": {"time": 0.02}},
  "outputs": {"snapshot_interval": 0, "timeseries_interval": 0.01}
})";

// Settles kSettle once per process and returns its final snapshot CSV's path.
const std::string& Packing() {
  static const std::string path = [] {
    const std::string dir = Dir("import_settle");
    Result<Scene> s = ParseScene(kSettle, "settle.json", "");
    EXPECT_TRUE(s.ok()) << s.status().message();
    Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
    EXPECT_TRUE(b.ok()) << b.status().message();
    RunnerOptions ro;
    ro.out_dir = dir;
    ro.progress = nullptr;
    Result<RunSummary> r = RunScene(*s, &*b, ro);
    EXPECT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->settle_reason, SettleReason::kSettled);
    return dir + "snap_000001.csv";
  }();
  return path;
}

Result<BuiltScene> BuildIn(const std::string& dir, const std::string& text) {
  Result<Scene> s = ParseScene(text, "scene.json", dir);
  if (!s.ok()) return s.status();
  return BuildSimulation(*s, {.threads = 1});
}

TEST(BodyImportTest, TheSnapshotCsvComesBackExactlyAndTheImportedPackingStaysAtRest) {
  const std::string dir = Dir("import_exact");
  std::filesystem::copy_file(Packing(), dir + "packing.csv");
  // The snapshot as written: each body's row.
  std::ifstream in(dir + "packing.csv");
  std::string header, line;
  std::getline(in, header);
  ASSERT_EQ(header.rfind("id,template,group,mass_kg,x_m,y_m,z_m,qw,qx,qy,qz,", 0), 0u) << header;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) v.push_back(std::stod(f));
    rows.push_back(v);
  }
  ASSERT_EQ(rows.size(), 180u);

  Result<Scene> s = ParseScene(kImport, "scene.json", dir);
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<BuiltScene> b = BuildSimulation(*s, {.threads = 1});
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_EQ(b->sim->num_bodies(), 180);
  ASSERT_EQ(b->insertion.size(), 1u);
  EXPECT_EQ(b->insertion[0].bodies, 180);
  EXPECT_EQ(b->groups, (std::vector<int>{0, 1}));
  const Snapshot snap = b->sim->TakeSnapshot();
  for (size_t k = 0; k < rows.size(); ++k) {
    const BodyState& body = snap.bodies[k];
    const std::vector<double>& r = rows[k];
    EXPECT_EQ(body.template_id, static_cast<int>(r[1]));
    EXPECT_EQ(body.group, static_cast<int>(r[2]));
    EXPECT_NEAR(body.mass, r[3], 1e-12 * r[3]);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(body.position[i], r[4 + i]) << "body " << k;  // 17 digits: exact
      EXPECT_EQ(body.velocity[i], r[11 + i]) << "body " << k;
      EXPECT_NEAR(body.angular_velocity[i], r[14 + i], 1e-12 * (1 + std::abs(r[14 + i])));
    }
    EXPECT_NEAR(std::abs(body.orientation.dot(
                    Eigen::Quaterniond(r[7], r[8], r[9], r[10]).normalized())),
                1.0, 1e-15);
  }
  // Settled packing, started again: it stays at rest (no body faster than 1 cm/s after 0.02 s).
  RunnerOptions ro;
  ro.out_dir = dir + "out";
  ro.progress = nullptr;
  Result<RunSummary> r = RunScene(*s, &*b, ro);
  ASSERT_TRUE(r.ok()) << r.status().message();
  double vmax = 0;
  for (const BodyState& body : b->sim->TakeSnapshot().bodies) vmax = std::max(vmax, body.velocity.norm());
  EXPECT_LT(vmax, 0.01);
}

TEST(BodyImportTest, TranslateGroupAndRestApplyAndLaterBlocksKeepClear) {
  const std::string dir = Dir("import_options");
  // Two rows by template name, with velocities.
  Write(dir + "two.csv",
        "template,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,group\n"
        "ball,0,0,0.01,1,0,0,4\n"
        "pair, 0.005, 0.005, 0.01, 0, 2, 0, 5\r\n");
  std::string text = Patch(kImport, "{\"name\": \"packing\", \"file\": \"packing.csv\"}",
                           "{\"name\": \"two\", \"file\": \"two.csv\", \"translate\": [0, 0, 0.02], "
                           "\"group\": 7, \"keep_velocities\": false},\n"
                           "    {\"name\": \"more\", \"template\": \"ball\", \"count\": 40, "
                           "\"seed\": 9, \"region\": {\"lo\": [-0.01, -0.01, 0.02], "
                           "\"hi\": [0.01, 0.01, 0.04]}}");
  Result<BuiltScene> b = BuildIn(dir, text);
  ASSERT_TRUE(b.ok()) << b.status().message();
  const Snapshot snap = b->sim->TakeSnapshot();
  ASSERT_EQ(snap.bodies.size(), 42u);
  EXPECT_EQ(snap.bodies[0].position, Eigen::Vector3d(0, 0, 0.03));
  EXPECT_EQ(snap.bodies[1].position, Eigen::Vector3d(0.005, 0.005, 0.03));
  EXPECT_EQ(snap.bodies[0].group, 7);
  EXPECT_EQ(snap.bodies[1].group, 7);
  EXPECT_EQ(snap.bodies[0].velocity.norm(), 0.0);
  EXPECT_EQ(snap.bodies[1].velocity.norm(), 0.0);
  EXPECT_EQ(snap.bodies[1].template_id, 1);
  // The random block placed around them: no bounding sphere of its overlaps theirs.
  const double r_ball = 0.002, r_pair = 0.0035;
  for (size_t k = 2; k < snap.bodies.size(); ++k) {
    EXPECT_GE((snap.bodies[k].position - snap.bodies[0].position).norm(), 2 * r_ball - 1e-12);
    EXPECT_GE((snap.bodies[k].position - snap.bodies[1].position).norm(), r_ball + r_pair - 1e-12);
  }
  EXPECT_EQ(b->groups, (std::vector<int>{0, 7}));

  // Without the overrides: the file's groups and velocities.
  Result<BuiltScene> plain = BuildIn(
      dir, Patch(kImport, "\"file\": \"packing.csv\"}", "\"file\": \"two.csv\"}"));
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  const Snapshot p = plain->sim->TakeSnapshot();
  EXPECT_EQ(p.bodies[0].group, 4);
  EXPECT_EQ(p.bodies[1].group, 5);
  EXPECT_EQ(p.bodies[0].velocity, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(p.bodies[1].velocity, Eigen::Vector3d(0, 2, 0));
}

TEST(BodyImportTest, BadFilesAreRefusedNamingTheLineAndTheField) {
  const std::string dir = Dir("import_bad");
  const std::string good_header = "template,x_m,y_m,z_m\n";
  struct Case {
    std::string content;
    std::string expect;
  };
  std::string nul = good_header + "ball,0,0,0.01\n";
  nul[nul.size() - 3] = '\0';
  const std::vector<Case> cases = {
      {"", "packing.csv: empty file (a header is required)"},
      {good_header, "packing.csv: no bodies"},
      {"template,x_m,y_m,z_m,colour\nball,0,0,0,red\n",
       "packing.csv line 1: unknown column \"colour\" (allowed: template, x_m"},
      {"template,x_m,y_m\nball,0,0\n", "packing.csv line 1: the header has no \"z_m\" column"},
      {"template,x_m,y_m,z_m,x_m\n", "packing.csv line 1: column \"x_m\" appears twice"},
      {"template,x_m,y_m,z_m,qw,qx\n", "line 1: give all of qw, qx, qy, qz or none"},
      {good_header + "ball,0,0,0.01\nball,0,abc,0.01\n",
       "packing.csv line 3: y_m: not a finite number: \"abc\""},
      {good_header + "ball,0,0,nan\n", "line 2: z_m: not a finite number: \"nan\""},
      {good_header + "ball,0,0\n", "line 2: 3 fields, the header has 4"},
      {good_header + "rock,0,0,0.01\n", "line 2: unknown template \"rock\" (defined: ball, pair)"},
      {good_header + "2,0,0,0.01\n", "line 2: template 2 is not an index of the scene's 2 templates"},
      {"template,x_m,y_m,z_m,mass_kg\nball,0,0,0.01,0.5\n",
       "line 2: mass_kg 0.5 is not template \"ball\"'s 8.37758e-05 kg at this scene's density"},
      {"template,x_m,y_m,z_m,qw,qx,qy,qz\nball,0,0,0.01,1,1,0,0\n",
       "line 2: qw, qx, qy, qz: not a unit quaternion (norm 1.41421)"},
      {"template,x_m,y_m,z_m,group\nball,0,0,0.01,1001\n",
       "line 2: group: must be an integer in [0, 1000], got \"1001\""},
      {"\"template\",x_m,y_m,z_m\n", "line 1: quoted fields are not supported"},
      {nul, "line 2: holds a NUL byte"},
      {good_header + "ball,0,0," + std::string(5000, '1') + "\n", "line 2: longer than 4096 bytes"},
  };
  for (const Case& c : cases) {
    Write(dir + "packing.csv", c.content);
    Result<BuiltScene> b = BuildIn(dir, kImport);
    ASSERT_FALSE(b.ok()) << c.expect;
    EXPECT_NE(b.status().message().find(c.expect), std::string::npos)
        << "got: " << b.status().message() << "\nwant: " << c.expect;
    EXPECT_EQ(b.status().message().rfind("scene.json: insertion[0] (packing): ", 0), 0u)
        << b.status().message();
  }
  std::filesystem::remove(dir + "packing.csv");
  Result<BuiltScene> missing = BuildIn(dir, kImport);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("packing.csv: no such file"), std::string::npos)
      << missing.status().message();

  // A scale column: at most 10,000 distinct values (each is a template of its own).
  std::string scaled = "template,x_m,y_m,z_m,scale\n";
  for (int k = 0; k < 10001; ++k)
    scaled += "ball," + std::to_string(0.01 * (k % 100)) + "," + std::to_string(0.01 * (k / 100)) +
              ",0.01," + std::to_string(1 + 1e-5 * k) + "\n";
  Write(dir + "packing.csv", scaled);
  Result<BuiltScene> many = BuildIn(dir, kImport);
  ASSERT_FALSE(many.ok());
  EXPECT_NE(many.status().message().find("line 10002: more than 10000 distinct scales"),
            std::string::npos)
      << many.status().message();
  for (const char* v : {"-1", "0.0001", "2000"}) {
    Write(dir + "packing.csv", std::string("template,x_m,y_m,z_m,scale\nball,0,0,0.01,") + v + "\n");
    Result<BuiltScene> out = BuildIn(dir, kImport);
    ASSERT_FALSE(out.ok()) << v;
    EXPECT_NE(out.status().message().find(std::string("line 2: scale: must be in [0.001, 1000], got ") + v),
              std::string::npos)
        << out.status().message();
  }

  // A device is refused before it is read (/dev/stdin would block; /dev/zero never ends).
  Result<BuiltScene> dev = BuildIn(
      dir, Patch(kImport, "\"file\": \"packing.csv\"}", "\"file\": \"/dev/zero\"}"));
  ASSERT_FALSE(dev.ok());
  EXPECT_NE(dev.status().message().find("/dev/zero: not a regular file"), std::string::npos)
      << dev.status().message();

  // The block takes only its own keys.
  Result<Scene> extra = ParseScene(
      Patch(kImport, "\"file\": \"packing.csv\"}", "\"file\": \"packing.csv\", \"count\": 3}"),
      "scene.json", dir);
  ASSERT_FALSE(extra.ok());
  EXPECT_NE(extra.status().message().find("count"), std::string::npos) << extra.status().message();
}

// An imported block counts in the scene's size check: 1000 balls for 1e6 s at a 69 us step
// are 1.5e13 sphere-steps, past the 1e13 limit (the same scene for 1 s is fine).
TEST(BodyImportTest, ImportedBodiesCountInTheSizeCheck) {
  const std::string dir = Dir("import_size");
  std::string rows = "template,x_m,y_m,z_m\n";
  for (int k = 0; k < 1000; ++k)
    rows += "ball," + std::to_string(-0.018 + 0.004 * (k % 10)) + "," +
            std::to_string(-0.018 + 0.004 * ((k / 10) % 10)) + "," +
            std::to_string(0.002 + 0.004 * (k / 100)) + "\n";
  Write(dir + "packing.csv", rows);
  Result<BuiltScene> ok = BuildIn(dir, Patch(kImport, "\"time\": 0.02", "\"time\": 1"));
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->sim->num_bodies(), 1000);
  Result<BuiltScene> big = BuildIn(dir, Patch(kImport, "\"time\": 0.02", "\"time\": 1e6"));
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.status().message().find("sphere-steps; at most 1e+13"), std::string::npos)
      << big.status().message();
}

}  // namespace
}  // namespace dem::scene
