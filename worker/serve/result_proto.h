// A finished case as the API's DepositResult, on the worker side (a leased case becomes a
// scenario::CaseSpec through model/case_proto.h, as at demd).
#ifndef DEMSVC_WORKER_SERVE_RESULT_PROTO_H_
#define DEMSVC_WORKER_SERVE_RESULT_PROTO_H_

#include "dem/v1/case.pb.h"
#include "dem/v1/job.pb.h"
#include "worker/scenario/case_runner.h"
#include "model/case_spec.h"

namespace dem::serve {

v1::DepositResult ToProto(const scenario::CaseSpec& spec, const scenario::CaseResult& r);

}  // namespace dem::serve

#endif  // DEMSVC_WORKER_SERVE_RESULT_PROTO_H_
