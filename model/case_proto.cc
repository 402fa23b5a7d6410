#include "model/case_proto.h"

#include <google/protobuf/unknown_field_set.h>

#include <string>

namespace dem {

Result<scenario::CaseSpec> CaseFromProto(const v1::CaseSpec& p, std::string_view path) {
  scenario::CaseSpec c;
  c.slope_deg = p.slope_deg();
  c.stone_pct = p.stone_pct();
  c.replicate = p.replicate();
  if (!p.preset().empty()) c.preset = p.preset();
  if (p.has_seed()) c.seed = p.seed();
  // Overrides by field name: the proto's names are FlumeParams' names (a test checks).
  const google::protobuf::Message& o = p.overrides();
  const google::protobuf::Reflection* r = o.GetReflection();
  const google::protobuf::UnknownFieldSet& unknown = r->GetUnknownFields(o);
  if (!unknown.empty())
    return Status::InvalidArgument(std::string(path) + "overrides holds field number " +
                                   std::to_string(unknown.field(0).number()) +
                                   ", unknown to this build (an override of a newer release?); "
                                   "upgrade or leave it out");
  const google::protobuf::Descriptor* d = o.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const google::protobuf::FieldDescriptor* f = d->field(i);
    if (r->HasField(o, f)) c.overrides.emplace_back(f->name(), r->GetDouble(o, f));
  }
  return c;
}

}  // namespace dem
