#include "server/validate.h"

#include <gtest/gtest.h>

#include <google/protobuf/unknown_field_set.h>

#include <cmath>

#include "server/auth.h"
#include "model/flume_params.h"

namespace dem::server {
namespace {

v1::CaseSpec Good() {
  v1::CaseSpec c;
  c.set_slope_deg(45);
  c.set_stone_pct(30);
  c.set_preset("tiny");
  return c;
}

void ExpectNamed(const Status& s, const std::string& field) {
  ASSERT_FALSE(s.ok()) << field;
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find(field), std::string::npos) << s.message();
}

TEST(ValidateTest, CaseFieldsAreCheckedAndNamed) {
  EXPECT_TRUE(ValidateCase(Good(), "spec", true).ok());
  v1::CaseSpec c = Good();
  c.set_slope_deg(90);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.slope_deg");
  c = Good();
  c.set_stone_pct(std::nan(""));
  ExpectNamed(ValidateCase(c, "spec", true), "spec.stone_pct");
  c = Good();
  c.set_preset("Quick");
  ExpectNamed(ValidateCase(c, "spec", true), "spec.preset");
  c = Good();
  c.mutable_overrides()->set_coarse_diameter_m(0.002);  // below the fine one
  ExpectNamed(ValidateCase(c, "spec", true), "spec.overrides.coarse_diameter_m");
  c = Good();
  c.mutable_overrides()->set_rolling_friction(-0.1);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.overrides.rolling_friction");
  c = Good();
  c.clear_preset();
  EXPECT_EQ(PresetOrDefault(c), "quick");
}

// An unknown preset's error names every preset from the table (medium included) and shows at
// most 64 bytes of the bad name with its length, not the megabyte a client sent.
TEST(ValidateTest, AnUnknownPresetIsShownCutAndTheKnownOnesListed) {
  v1::CaseSpec c = Good();
  c.set_preset(std::string(1 << 20, 'x'));
  const Status s = ValidateCase(c, "spec", true);
  ExpectNamed(s, "spec.preset");
  EXPECT_LT(s.message().size(), 300u) << s.message().substr(0, 300);
  EXPECT_NE(s.message().find("(1048576 bytes)"), std::string::npos) << s.message().substr(0, 300);
  EXPECT_NE(s.message().find(scenario::PresetNames()), std::string::npos) << s.message();
  EXPECT_NE(scenario::PresetNames().find("medium"), std::string::npos);
  c.set_preset("medium");
  EXPECT_TRUE(ValidateCase(c, "spec", true).ok());
}

// 18.7: what the worker refuses (or no worker could finish) is refused at submission, with
// the estimate and the limit; seeds cannot overflow.
TEST(ValidateTest, CasesNoWorkerWouldRunAreRefusedAtSubmission) {
  v1::CaseSpec c = Good();
  c.set_replicate(1000001);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.replicate");
  c.set_replicate(1000000);
  EXPECT_TRUE(ValidateCase(c, "spec", true).ok());
  c = Good();
  c.set_seed((int64_t{1} << 53) + 1);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.seed");
  const std::pair<void (*)(v1::FlumeOverrides*), const char*> bad[] = {
      {[](v1::FlumeOverrides* o) { o->set_volume_ratio(1e6); }, "cannot be reached"},
      {[](v1::FlumeOverrides* o) { o->set_total_mass_kg(1e-9); }, "less than half of one"},
      {[](v1::FlumeOverrides* o) {
         o->set_fine_diameter_m(1e-3);
         o->set_coarse_diameter_m(3.5e-3);
       },
       "GB of memory); at most 1e+07"},
      {[](v1::FlumeOverrides* o) { o->set_density_kg_m3(1e-300); }, "particles; at most 1e+08"},
      // A fill that cannot fit its box (the worker's insertion fails on it).
      {[](v1::FlumeOverrides* o) { o->set_total_mass_kg(1000); }, "exceed the fill region"},
      {[](v1::FlumeOverrides* o) {
         o->set_total_mass_kg(70);
         o->set_fill_lattice(1);
       },
       "lattice in the fill region has at most"},
  };
  for (const auto& [set, says] : bad) {
    c = Good();
    set(c.mutable_overrides());
    const Status st = ValidateCase(c, "spec", true);
    ExpectNamed(st, "spec.overrides");
    EXPECT_NE(st.message().find(says), std::string::npos) << st.message();
    // A sweep with that base is refused too, for each stone content it holds.
    v1::SweepSpec s;
    s.add_slopes_deg(45);
    s.add_stone_pcts(30);
    *s.mutable_base() = c;
    ExpectNamed(ValidateSweep(s, "spec"), "spec.base.overrides");
  }
  // An override field this demd does not know is refused, not dropped.
  c = Good();
  c.mutable_overrides()->GetReflection()->MutableUnknownFields(c.mutable_overrides())
      ->AddFixed64(999, 0x3FE0000000000000);  // 0.5 as a double
  ExpectNamed(ValidateCase(c, "spec", true), "spec.overrides holds field number 999");
  // Half a particle is none, also a hair above half (the worker's volumes differ by 1e-5).
  c = Good();
  c.mutable_overrides()->set_total_mass_kg(1e-6);
  ExpectNamed(ValidateCase(c, "spec", true), "less than half of one particle");
  // The paper preset itself (3e12 sphere-steps at most) is a case a worker can run.
  c = Good();
  c.set_preset("paper");
  EXPECT_TRUE(ValidateCase(c, "spec", true).ok()) << ValidateCase(c, "spec", true).message();
  // Case r of a sweep has the base's seed + r: 2^63 - 1 overflowed into negative seeds.
  v1::SweepSpec s;
  s.add_slopes_deg(45);
  s.add_stone_pcts(30);
  s.set_replicates(3);
  *s.mutable_base() = Good();
  s.mutable_base()->set_seed(INT64_MAX);
  ExpectNamed(ValidateSweep(s, "spec"), "spec.base.seed");
  s.mutable_base()->set_seed((int64_t{1} << 53) - 1);
  ExpectNamed(ValidateSweep(s, "spec"), "spec.base.seed");
  s.mutable_base()->set_seed((int64_t{1} << 53) - 2);
  EXPECT_TRUE(ValidateSweep(s, "spec").ok());
}

// Every override in the API is a flume parameter of the same name, and the other way round.
TEST(ValidateTest, OverridesMatchTheFlumeParameterTable) {
  const google::protobuf::Descriptor* d = v1::FlumeOverrides::descriptor();
  const auto params = scenario::ParamList(scenario::FlumeParams());
  ASSERT_EQ(d->field_count(), static_cast<int>(params.size()));
  for (int i = 0; i < d->field_count(); ++i) EXPECT_EQ(d->field(i)->name(), params[i].first);
}

TEST(ValidateTest, SweepListsAndSizesAreBounded) {
  v1::SweepSpec s;
  s.add_slopes_deg(30);
  s.add_stone_pcts(0);
  *s.mutable_base() = Good();
  EXPECT_TRUE(ValidateSweep(s, "spec").ok());
  s.set_replicates(101);
  ExpectNamed(ValidateSweep(s, "spec"), "spec.replicates");
  s.set_replicates(3);
  s.add_slopes_deg(-1);
  ExpectNamed(ValidateSweep(s, "spec"), "spec.slopes_deg[1]");
  s.clear_stone_pcts();
  ExpectNamed(ValidateSweep(s, "spec"), "spec.stone_pcts");
}

TEST(TokenTableTest, ParsesRolesAndNamesTheBadLine) {
  auto t = TokenTable::Parse("# tokens\nclient:abcdefgh\n\n worker:12345678  # w\nadmin:zzzzzzzz\n",
                             "tokens");
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->size(), 3u);
  auto bad = TokenTable::Parse("client:abcdefgh\nroot:abcdefgh\n", "tokens");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("tokens:2"), std::string::npos);
  EXPECT_FALSE(TokenTable::Parse("client:short\n", "t").ok());
  EXPECT_FALSE(TokenTable::Parse("justatoken\n", "t").ok());
}

// Issue 18.6: an empty table allows every call, so a tokens file that names none must not
// parse (demd started with every call allowed).
TEST(TokenTableTest, AFileWithNoTokensIsRefused) {
  for (const char* text : {"", "\n\n", "# client:abcdefgh\n   # nothing\n"}) {
    auto t = TokenTable::Parse(text, "tokens.txt");
    ASSERT_FALSE(t.ok()) << "\"" << text << "\"";
    EXPECT_NE(t.status().message().find("tokens.txt: holds no tokens"), std::string::npos)
        << t.status().message();
  }
}

}  // namespace
}  // namespace dem::server

namespace dem::server {
namespace {

constexpr char kSceneText[] = R"({
  "materials": [{"name": "m", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "templates": [{"name": "ball", "material": "m", "sphere": {"radius": 0.004}}],
  "walls": [{"name": "chute", "type": "mesh", "material": "m", "stl": "chute.stl"}],
  "insertion": [{"template": "ball", "count": 10, "seed": 3,
                 "region": {"lo": [0, 0, 0.1], "hi": [0.1, 0.1, 0.2]}}],
  "stages": {"run": {"time": 0.1}}
})";

v1::CaseSpec SceneCase() {
  v1::CaseSpec c;
  c.mutable_scene()->set_scene_json(kSceneText);
  v1::SceneFile* f = c.mutable_scene()->add_files();
  f->set_path("chute.stl");
  f->set_data("solid x\nendsolid x\n");
  return c;
}

// A scene case is checked by the scene's rules, with every message under spec.scene, and may
// not carry the flume's fields.
TEST(ValidateSceneTest, SceneCasesAreCheckedByTheSceneParserAndNamed) {
  EXPECT_TRUE(ValidateCase(SceneCase(), "spec", true).ok());
  v1::CaseSpec c = SceneCase();
  c.set_slope_deg(45);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.slope_deg is a flume case's");
  c = SceneCase();
  c.set_preset("tiny");
  ExpectNamed(ValidateCase(c, "spec", true), "spec.preset");
  c = SceneCase();
  c.mutable_overrides()->set_restitution(0.5);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.overrides");
  c = SceneCase();
  c.set_seed(3);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.seed");
  c = SceneCase();
  (*c.mutable_scene()->mutable_values())["x"] = "1";
  ExpectNamed(ValidateCase(c, "spec", true), "spec.scene.values is set by demd");
  c = SceneCase();
  c.mutable_scene()->clear_scene_json();
  ExpectNamed(ValidateCase(c, "spec", true), "spec.scene.scene_json is empty");
  c = SceneCase();
  c.mutable_scene()->set_name(std::string(201, 'n'));
  ExpectNamed(ValidateCase(c, "spec", true), "spec.scene.name is 201 characters");
  // The scene's own fields, by the worker's parser.
  c = SceneCase();
  std::string text = kSceneText;
  text.replace(text.find("\"count\": 10"), 11, "\"count\": 0");
  c.mutable_scene()->set_scene_json(text);
  ExpectNamed(ValidateCase(c, "spec", true), "spec.scene.scene_json: insertion[0].count");
  // The attachments.
  c = SceneCase();
  c.mutable_scene()->mutable_files(0)->set_path("../chute.stl");
  ExpectNamed(ValidateCase(c, "spec", true), "spec.scene.files[0].path = \"../chute.stl\"");
  c = SceneCase();
  c.mutable_scene()->clear_files();
  ExpectNamed(ValidateCase(c, "spec", true),
              "spec.scene.scene_json: walls[0].stl names \"chute.stl\", which is not attached");
}

TEST(ValidateSceneTest, SceneSweepsExpandToEveryCombination) {
  v1::SweepSpec s;
  *s.mutable_base() = SceneCase();
  v1::SceneVary* v = s.add_vary();
  v->set_field("insertion[0].count");
  v->add_values("5");
  v->add_values("7");
  v = s.add_vary();
  v->set_field("insertion[0].seed");
  v->add_values("1");
  v->add_values("2");
  v->add_values("3");
  v->set_replicates(true);
  Result<std::vector<scene::SceneVariant>> cases = ExpandSceneSweep(s, "spec");
  ASSERT_TRUE(cases.ok()) << cases.status().message();
  ASSERT_EQ(cases->size(), 6u);
  EXPECT_EQ((*cases)[4].replicate, 1);
  EXPECT_EQ((*cases)[4].values[0].second, "7");
  // A flume sweep's lists, a bad value, a field that does not fit: each named.
  v1::SweepSpec bad = s;
  bad.add_slopes_deg(45);
  EXPECT_NE(ExpandSceneSweep(bad, "spec").status().message().find("spec.slopes_deg is a flume"),
            std::string::npos);
  bad = s;
  bad.set_replicates(3);
  EXPECT_NE(ExpandSceneSweep(bad, "spec").status().message().find("spec.replicates"),
            std::string::npos);
  bad = s;
  bad.mutable_vary(0)->set_values(1, "-7");
  const std::string m = ExpandSceneSweep(bad, "spec").status().message();
  EXPECT_NE(m.find("spec.vary: with insertion[0].count = -7, insertion[0].seed = 1:"),
            std::string::npos) << m;
  bad = s;
  bad.mutable_vary(1)->set_field("insertion[4].seed");
  EXPECT_NE(ExpandSceneSweep(bad, "spec").status().message().find("spec.vary[1].field"),
            std::string::npos);
  bad = s;
  bad.mutable_vary(1)->set_values(0, "[1,");
  EXPECT_NE(ExpandSceneSweep(bad, "spec").status().message().find("spec.vary[1].values[0]"),
            std::string::npos) << ExpandSceneSweep(bad, "spec").status().message();
  bad = s;
  bad.mutable_base()->mutable_scene()->mutable_files(0)->set_path("other.stl");
  EXPECT_NE(ExpandSceneSweep(bad, "spec").status().message().find("spec.base.scene."),
            std::string::npos) << ExpandSceneSweep(bad, "spec").status().message();
  // A flume sweep may not carry vary.
  v1::SweepSpec flume;
  flume.add_slopes_deg(45);
  flume.add_stone_pcts(30);
  flume.mutable_base()->set_preset("tiny");
  EXPECT_TRUE(ValidateSweep(flume, "spec").ok());
  *flume.add_vary() = s.vary(0);
  ExpectNamed(ValidateSweep(flume, "spec"), "spec.vary is a scene sweep's");
}

}  // namespace
}  // namespace dem::server
