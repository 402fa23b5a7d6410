// One set of rules for a case (scenario::CaseSpec::Validate): a case file (dem-worker run),
// a request to demd (ValidateCase) and a lease on the worker (CaseFromProto, then Params, as
// RunLeased does) accept and refuse the same values of every field, and name the field.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "model/case_proto.h"
#include "model/case_spec.h"
#include "server/validate.h"
#include "worker/scenario/case_file.h"

namespace dem {
namespace {

struct Probe {
  std::string field;  // as named in every message
  std::string json;   // the case file's member(s) after slope and stone (or replacing them)
  bool ok;
};

// A case at slope 45, stone 30, preset tiny, with the probe's fields on top.
std::string CaseJson(const Probe& p) {
  std::string j = "{\"preset\": \"tiny\"";
  if (p.json.find("\"slope_deg\"") == std::string::npos) j += ", \"slope_deg\": 45";
  if (p.json.find("\"stone_pct\"") == std::string::npos) j += ", \"stone_pct\": 30";
  if (!p.json.empty()) j += ", " + p.json;
  return j + "}";
}

// The same case as the API's message (through the file reader's parse of the numbers, so
// that both hold the same doubles).
v1::CaseSpec CaseMessage(const scenario::CaseSpec& c) {
  v1::CaseSpec m;
  m.set_slope_deg(c.slope_deg);
  m.set_stone_pct(c.stone_pct);
  m.set_replicate(c.replicate);
  m.set_preset(c.preset);
  if (c.seed) m.set_seed(*c.seed);
  const google::protobuf::Message& o = m.overrides();
  for (const auto& [name, value] : c.overrides) {
    const google::protobuf::FieldDescriptor* f = o.GetDescriptor()->FindFieldByName(name);
    EXPECT_NE(f, nullptr) << name;
    if (f != nullptr) m.mutable_overrides()->GetReflection()->SetDouble(m.mutable_overrides(), f, value);
  }
  return m;
}

TEST(CaseRulesTest, TheFileDemdAndTheWorkerAcceptAndRefuseTheSameValues) {
  const std::vector<Probe> probes = {
      {"slope_deg", "\"slope_deg\": 1e-9", true},   {"slope_deg", "\"slope_deg\": 0", false},
      {"slope_deg", "\"slope_deg\": 89.999", true}, {"slope_deg", "\"slope_deg\": 90", false},
      {"slope_deg", "\"slope_deg\": -5", false},    {"stone_pct", "\"stone_pct\": 0", true},
      {"stone_pct", "\"stone_pct\": 100", true},    {"stone_pct", "\"stone_pct\": -1e-9", false},
      {"stone_pct", "\"stone_pct\": 100.001", false},
      {"replicate", "\"replicate\": 1000000", true}, {"replicate", "\"replicate\": 1000001", false},
      {"replicate", "\"replicate\": -1", false},
      {"seed", "\"seed\": 0", true},                 {"seed", "\"seed\": 9007199254740992", true},
      {"seed", "\"seed\": 9007199254740994", false}, {"seed", "\"seed\": -1", false},
      {"preset", "\"preset\": \"huge\"", false},
      {"overrides.restitution", "\"overrides\": {\"restitution\": 0.9}", true},
      {"overrides.restitution", "\"overrides\": {\"restitution\": 1.5}", false},
      {"overrides.shear_modulus_pa", "\"overrides\": {\"shear_modulus_pa\": -1}", false},
      // What the case implies: 1e-300 kg/m^3 asks for more bodies than a long holds.
      {"overrides", "\"overrides\": {\"density_kg_m3\": 1e-300}", false},
  };
  for (const Probe& p : probes) {
    std::string text = CaseJson(p);
    if (p.field == "preset") text.replace(text.find("\"preset\": \"tiny\", "), 18, "");
    SCOPED_TRACE(text);
    // The file: parsed, then the rules.
    const Result<scenario::CaseSpec> file = scenario::ParseCase(text, "case.json");
    EXPECT_EQ(file.ok(), p.ok) << file.status().message();
    if (!file.ok()) {
      EXPECT_NE(file.status().message().find(p.field), std::string::npos)
          << file.status().message();
    }
    // Read without the rules, to carry the same values into the message.
    scenario::CaseSpec raw;
    {
      Result<scenario::CaseSpec> good = scenario::ParseCase(CaseJson({"", "", true}), "x");
      ASSERT_TRUE(good.ok());
      raw = *good;
      if (p.field == "slope_deg") raw.slope_deg = std::stod(p.json.substr(p.json.find(':') + 1));
      if (p.field == "stone_pct") raw.stone_pct = std::stod(p.json.substr(p.json.find(':') + 1));
      if (p.field == "replicate") raw.replicate = std::stoi(p.json.substr(p.json.find(':') + 1));
      if (p.field == "seed") raw.seed = std::stoll(p.json.substr(p.json.find(':') + 1));
      if (p.field == "preset") raw.preset = "huge";
      if (p.field.rfind("overrides", 0) == 0) {
        const size_t q = p.json.find('"', p.json.find('{')) + 1;
        const std::string name = p.json.substr(q, p.json.find('"', q) - q);
        raw.overrides = {{name, std::stod(p.json.substr(p.json.rfind(':') + 1))}};
      }
    }
    const v1::CaseSpec message = CaseMessage(raw);
    // demd at submission.
    const Status demd = server::ValidateCase(message, "spec", true);
    EXPECT_EQ(demd.ok(), p.ok) << demd.message();
    if (!demd.ok()) {
      EXPECT_NE(demd.message().find("spec." + p.field), std::string::npos) << demd.message();
    }
    // The worker with a lease (an older demd's, say): read, then the parameters it runs.
    const Result<scenario::CaseSpec> leased = CaseFromProto(message, "spec.");
    ASSERT_TRUE(leased.ok()) << leased.status().message();
    const Result<scenario::FlumeParams> params = leased->Params("spec.");
    EXPECT_EQ(params.ok(), p.ok) << params.status().message();
    if (!params.ok()) {
      EXPECT_EQ(params.status().message(), demd.message()) << "the worker and demd differ";
    }
  }
}

TEST(CaseRulesTest, AnOverrideOfANewerReleaseIsRefusedNotDropped) {
  v1::CaseSpec m;
  m.set_slope_deg(45);
  m.set_stone_pct(30);
  // Field 999 of the overrides message, unknown to this build.
  m.mutable_overrides()->GetReflection()->MutableUnknownFields(m.mutable_overrides())
      ->AddFixed64(999, 0x3ff0000000000000ULL);
  const Result<scenario::CaseSpec> c = CaseFromProto(m, "spec.");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("spec.overrides holds field number 999"),
            std::string::npos) << c.status().message();
  EXPECT_FALSE(server::ValidateCase(m, "spec", true).ok());
}

}  // namespace
}  // namespace dem
