#include "model/status.h"

namespace dem {

std::string Status::ToString() const {
  const char* name = "OK";
  switch (code_) {
    case Code::kOk: return "OK";
    case Code::kInvalidArgument: name = "invalid argument"; break;
    case Code::kNotFound: name = "not found"; break;
    case Code::kIoError: name = "I/O error"; break;
    case Code::kFailedPrecondition: name = "failed precondition"; break;
    case Code::kInternal: name = "internal error"; break;
    case Code::kCancelled: name = "cancelled"; break;
    case Code::kUnauthenticated: name = "unauthenticated"; break;
    case Code::kPermissionDenied: name = "permission denied"; break;
    case Code::kUnavailable: name = "unavailable"; break;
    case Code::kDataLoss: name = "data loss"; break;
    case Code::kResourceExhausted: name = "resource exhausted"; break;
    case Code::kAborted: name = "aborted"; break;
  }
  return std::string(name) + ": " + message_;
}

}  // namespace dem
