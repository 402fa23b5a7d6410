// The API's dem.v1.CaseSpec as the one case model (model/case_spec.h): demd reads a request's
// case through it before validating, and the worker a leased one before running. A separate
// library (dem_model_proto) so that the engine, which links dem_model, needs no protobuf.
#ifndef DEMSVC_MODEL_CASE_PROTO_H_
#define DEMSVC_MODEL_CASE_PROTO_H_

#include <string_view>

#include "dem/v1/case.pb.h"
#include "model/case_spec.h"
#include "model/status.h"

namespace dem {

// The message as a CaseSpec: the default preset for an empty name, overrides by field name.
// InvalidArgument (field `path` + "overrides") when the overrides hold a field this build does
// not know (a newer client's): dropping it would run the preset's value instead. The ranges
// are CaseSpec::Validate's, not checked here.
Result<scenario::CaseSpec> CaseFromProto(const v1::CaseSpec& p, std::string_view path = "");

}  // namespace dem

#endif  // DEMSVC_MODEL_CASE_PROTO_H_
