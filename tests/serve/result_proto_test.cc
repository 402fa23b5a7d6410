// The worker fills exactly the scalars of the one result table (model/result_scalars.h), and
// the API's message gets each of them, in its map and in its own field where it has one.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "model/result_scalars.h"
#include "worker/scenario/result_files.h"
#include "worker/serve/result_proto.h"

namespace dem::scenario {
namespace {

struct Filled {
  CaseSpec spec;
  FlumeScene flume;
  scene::RunSummary summary;
  CaseResult result;
  CaseFiles files;
  Filled() {
    flume.fine_bodies = 7;
    flume.coarse_bodies = 3;
    flume.fine_mass = 20;
    flume.coarse_mass = 10;
    summary.steps = 1234;
    summary.time_step = 1e-5;
    summary.removed.push_back({0, kCoarseGroup, 1, 0.25});
    result.deposit.runout = 1.25;
    result.deposit.crest_x = -0.01;
    result.divergence_time = 0.7;
    files.spec = &spec;
    files.flume = &flume;
    files.summary = &summary;
    files.result = &result;
    files.divergence_threshold = 0.4;
  }
};

std::set<std::string> TableNames() {
  std::set<std::string> names;
  for (const ResultScalar& s : ResultScalars()) names.insert(s.name);
  return names;
}

TEST(ResultScalarsTest, TheWorkerFillsEveryScalarOfTheTableAndNoOther) {
  Filled f;
  const std::map<std::string, double> m = CaseScalars(f.files);
  std::set<std::string> keys;
  for (const auto& [k, v] : m) keys.insert(k);
  EXPECT_EQ(keys, TableNames());
  EXPECT_EQ(keys.size(), ResultScalars().size()) << "a name appears twice in the table";
  EXPECT_EQ(m.at("total_mass_kg"), 30);
  EXPECT_EQ(m.at("mass_lost_coarse_kg"), 0.25);
  EXPECT_EQ(m.at("mass_lost_kg"), 0.25);
  EXPECT_EQ(m.at("crest_x_m"), -0.01);
  EXPECT_EQ(m.at("divergence_threshold_kg"), 0.4);
  EXPECT_EQ(m.at("steps"), 1234);
}

TEST(ResultScalarsTest, EveryRowHasAUnitALabelAndADefinition) {
  const std::set<std::string> units = {"m", "m^2", "deg", "kg", "s", "N", "N s", "1"};
  for (const ResultScalar& s : ResultScalars()) {
    EXPECT_TRUE(units.count(s.unit)) << s.name << ": " << s.unit;
    EXPECT_GT(std::string(s.label).size(), 3u) << s.name;
    EXPECT_GT(std::string(s.definition).size(), 10u) << s.name;
    EXPECT_EQ(FindResultScalar(s.name), &s);
  }
  EXPECT_EQ(FindResultScalar("columns"), nullptr);
}

TEST(ResultScalarsTest, TheApiMessageCarriesEveryScalarInItsMapAndItsOwnFields) {
  Filled f;
  f.result.scalars = CaseScalars(f.files);
  const v1::DepositResult p = serve::ToProto(f.spec, f.result);
  std::set<std::string> keys;
  for (const auto& [k, v] : p.scalars()) keys.insert(k);
  EXPECT_EQ(keys, TableNames());
  // Every double field of the message is a scalar of the table, with the map's value.
  const google::protobuf::Descriptor* d = p.GetDescriptor();
  int own = 0;
  for (int i = 0; i < d->field_count(); ++i) {
    const google::protobuf::FieldDescriptor* fd = d->field(i);
    if (fd->is_repeated() || fd->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE)
      continue;
    ASSERT_NE(FindResultScalar(fd->name()), nullptr) << fd->name() << " is not in the table";
    const double v = p.GetReflection()->GetDouble(p, fd);
    const double in_map = p.scalars().at(fd->name());
    if (std::isnan(in_map)) {
      EXPECT_TRUE(std::isnan(v)) << fd->name();
    } else {
      EXPECT_EQ(v, in_map) << fd->name();
    }
    ++own;
  }
  EXPECT_EQ(own, 11);  // runout_m ... divergence_time_s, mass_lost_fine/coarse_kg
  EXPECT_EQ(p.runout_m(), 1.25);
  EXPECT_EQ(p.mass_lost_coarse_kg(), 0.25);
  EXPECT_EQ(p.divergence_time_s(), 0.7);
}

// The names a flank fit's and a band's fields go under (analysis::FlankFitFields, BandFields:
// result.json writes them) are exactly the API messages' fields, and ToProto fills them all.
TEST(ResultScalarsTest, FlankFitsAndBandsHaveTheApisNamesAndValues) {
  auto names = [](const std::vector<std::pair<const char*, double>>& fields) {
    std::set<std::string> out;
    for (const auto& [n, v] : fields) out.insert(n);
    return out;
  };
  auto message_names = [](const google::protobuf::Descriptor* d) {
    std::set<std::string> out;
    for (int i = 0; i < d->field_count(); ++i) out.insert(d->field(i)->name());
    return out;
  };
  EXPECT_EQ(names(analysis::FlankFitFields({})), message_names(v1::FlankFit::descriptor()));
  EXPECT_EQ(names(analysis::BandFields({})), message_names(v1::Band::descriptor()));
  Filled f;
  f.result.deposit.pos_x = {6.5, 0.114, 0.97, 41, -0.4, -0.05};
  f.result.deposit.bands = {{0, 0.15, 1e-3, 2e-4}};
  f.result.scalars = CaseScalars(f.files);
  const v1::DepositResult p = serve::ToProto(f.spec, f.result);
  EXPECT_EQ(p.fit_pos_x().angle_deg(), 6.5);
  EXPECT_EQ(p.fit_pos_x().slope(), 0.114);
  EXPECT_EQ(p.fit_pos_x().r2(), 0.97);
  EXPECT_EQ(p.fit_pos_x().points(), 41);
  EXPECT_EQ(p.fit_pos_x().x_from_m(), -0.4);
  EXPECT_EQ(p.fit_pos_x().x_to_m(), -0.05);
  ASSERT_EQ(p.bands_size(), 1);
  EXPECT_EQ(p.bands(0).to_m(), 0.15);
  EXPECT_EQ(p.bands(0).fine_volume_m3(), 1e-3);
  EXPECT_EQ(p.bands(0).coarse_volume_m3(), 2e-4);
}

}  // namespace
}  // namespace dem::scenario
