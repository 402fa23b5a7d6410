// Conversions between the flume's types and the API's messages, on the worker side: the
// leased CaseSpec becomes a scenario::CaseSpec, and a finished case becomes a DepositResult.
#ifndef DEMSVC_WORKER_SERVE_RESULT_PROTO_H_
#define DEMSVC_WORKER_SERVE_RESULT_PROTO_H_

#include "dem/v1/case.pb.h"
#include "dem/v1/job.pb.h"
#include "worker/scenario/case_runner.h"
#include "worker/scenario/case_spec.h"

namespace dem::serve {

scenario::CaseSpec FromProto(const v1::CaseSpec& p);
v1::DepositResult ToProto(const scenario::CaseSpec& spec, const scenario::CaseResult& r);

}  // namespace dem::serve

#endif  // DEMSVC_WORKER_SERVE_RESULT_PROTO_H_
