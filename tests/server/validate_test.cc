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
