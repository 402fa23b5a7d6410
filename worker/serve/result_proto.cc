#include "worker/serve/result_proto.h"

#include <cmath>

#include "model/result_scalars.h"
#include "worker/scenario/result_files.h"

namespace dem::serve {

namespace {

// Sets the message's fields by name from one of analysis' field tables (FlankFitFields,
// BandFields): the names are the message's own (serve_tests checks every field is covered).
void SetFields(const std::vector<std::pair<const char*, double>>& fields,
               google::protobuf::Message* m) {
  const google::protobuf::Descriptor* d = m->GetDescriptor();
  const google::protobuf::Reflection* r = m->GetReflection();
  for (const auto& [name, v] : fields) {
    const google::protobuf::FieldDescriptor* f = d->FindFieldByName(name);
    if (f == nullptr) continue;
    if (f->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_INT32) {
      r->SetInt32(m, f, static_cast<int32_t>(v));
    } else {
      r->SetDouble(m, f, v);
    }
  }
}

}  // namespace

v1::DepositResult ToProto(const scenario::CaseSpec& spec, const scenario::CaseResult& r) {
  v1::DepositResult p;
  p.set_stop_reason(Name(r.stop_reason));
  p.set_settle_reason(Name(r.settle_reason));
  // The scalars by the one table (model/result_scalars.h): each into the map, and into the
  // message's own field of that name where there is one (runout_m, ... kept for the API's
  // users since v1).
  const google::protobuf::Descriptor* desc = p.GetDescriptor();
  const google::protobuf::Reflection* refl = p.GetReflection();
  for (const ResultScalar& s : ResultScalars()) {
    auto it = r.scalars.find(s.name);
    const double v = it == r.scalars.end() ? std::nan("") : it->second;
    (*p.mutable_scalars())[s.name] = v;
    const google::protobuf::FieldDescriptor* f = desc->FindFieldByName(s.name);
    if (f != nullptr && !f->is_repeated() &&
        f->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE)
      refl->SetDouble(&p, f, v);
  }
  for (const analysis::Band& b : r.deposit.bands) SetFields(analysis::BandFields(b), p.add_bands());
  SetFields(analysis::FlankFitFields(r.deposit.pos_x), p.mutable_fit_pos_x());
  SetFields(analysis::FlankFitFields(r.deposit.neg_x), p.mutable_fit_neg_x());
  for (const analysis::Point2& q : r.deposit.outline) {
    v1::Point2* pp = p.add_outline();
    pp->set_x_m(q.x);
    pp->set_y_m(q.y);
  }
  static const char* const kPairs[] = {"ff", "cc", "fc"};
  for (const analysis::CaseSample& s : r.series) {
    v1::SeriesRow* row = p.add_series();
    row->set_time_s(s.time);
    row->set_arrived_fine_kg(s.arrived.fine);
    row->set_arrived_coarse_kg(s.arrived.coarse);
    row->set_ke_trans_fine_j(s.ke_trans_fine);
    row->set_ke_rot_fine_j(s.ke_rot_fine);
    row->set_ke_trans_coarse_j(s.ke_trans_coarse);
    row->set_ke_rot_coarse_j(s.ke_rot_coarse);
    for (int k = 0; k < 3; ++k) {
      const analysis::CaseSample::Pair& q = s.pairs[k];
      v1::PairForces* pf = row->add_pairs();
      pf->set_pair(kPairs[k]);
      pf->set_contacts(q.contacts);
      pf->set_fn_x_n(q.fn[0]);
      pf->set_fn_y_n(q.fn[1]);
      pf->set_fn_z_n(q.fn[2]);
      pf->set_ft_x_n(q.ft[0]);
      pf->set_ft_y_n(q.ft[1]);
      pf->set_ft_z_n(q.ft[2]);
      pf->set_overlap_m(q.overlap);
    }
  }
  Result<scenario::FlumeParams> params = spec.Params();
  if (params.ok()) {
    for (const auto& [k, v] : scenario::ParamList(*params)) (*p.mutable_params())[k] = v;
    for (const auto& [k, v] :
         analysis::DepositDefinitions(scenario::FlumeDepositOptions(*params)))
      (*p.mutable_definitions())[k] = v;
  }
  p.set_engine_version(scenario::EngineVersion());
  p.set_packing_seed(spec.PackingSeed());
  return p;
}

}  // namespace dem::serve
