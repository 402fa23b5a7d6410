// Between the store's records and the API's messages, and the one Status -> grpc::Status
// conversion. Proto types stop here and in the service files.
#ifndef DEMSVC_SERVER_CONVERT_H_
#define DEMSVC_SERVER_CONVERT_H_

#include <grpcpp/support/status.h>

#include <string>
#include <string_view>

#include "dem/v1/job.pb.h"
#include "server/job_store.h"
#include "model/status.h"
#include "model/text.h"

// In handlers: return on a failed Status (converted here, at the RPC edge) or grpc::Status,
// or bind `lhs` to a Result's value.
#define DEM_GRPC_RETURN_IF_ERROR(expr)                              \
  do {                                                              \
    const grpc::Status dem_gs_ = ::dem::server::AsGrpcStatus(expr); \
    if (!dem_gs_.ok()) return dem_gs_;                              \
  } while (0)

#define DEM_GRPC_ASSIGN(lhs, expr)                          \
  auto lhs##_result = (expr);                               \
  if (!lhs##_result.ok()) return ToGrpcStatus(lhs##_result.status()); \
  auto& lhs = *lhs##_result

namespace dem::server {

grpc::Status ToGrpcStatus(const Status& s);
inline grpc::Status AsGrpcStatus(const Status& s) { return ToGrpcStatus(s); }
inline grpc::Status AsGrpcStatus(const grpc::Status& s) { return s; }

// A message stored in the database, parsed without the fields this demd does not know: rows
// written before demd dropped them at submission (or by a newer demd) would otherwise carry
// them into every reply, and a padded one broke listings for everyone ("larger than max").
template <class Message>
void ParseStored(const std::string& bytes, Message* m) {
  m->ParseFromString(bytes);
  m->DiscardUnknownFields();
}

// "c-17" -> 17 (prefix 'c'), "s-3" -> 3 (prefix 's'); InvalidArgument naming `field`.
Result<int64_t> ParseId(const std::string& text, char prefix, const std::string& field);
std::string CaseId(int64_t id);   // "c-17"
std::string SweepId(int64_t id);  // "s-3"


// A case or sweep as clients get it: a scene's files by name, size and digest (their bytes go
// only to the worker that leases the case).
v1::Case ToProto(const CaseRecord& c);
v1::Sweep ToProto(const SweepRecord& s);
// The same for listings and watch events, without a scene's text (up to 1 MiB a case; GetCase
// and GetSweep have it).
v1::Case ListingView(const CaseRecord& c);
v1::Sweep ListingView(const SweepRecord& s);

}  // namespace dem::server

#endif  // DEMSVC_SERVER_CONVERT_H_
