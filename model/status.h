// Status and Result<T>: the error values of the engine and of the service layers above it (no
// exceptions cross their APIs). A Status is either OK or carries a code and a one-line message
// that names what to change. demd turns one into a gRPC status at the RPC edge only
// (server/convert.h, ToGrpcStatus), with the code of the same name.
#ifndef DEMSVC_MODEL_STATUS_H_
#define DEMSVC_MODEL_STATUS_H_

#include <optional>
#include <string>
#include <utility>

namespace dem {

class Status {
 public:
  enum class Code {
    kOk,
    kInvalidArgument,
    kNotFound,
    kIoError,
    kFailedPrecondition,
    kInternal,
    kCancelled,  // stopped on request before it finished (nothing wrong with the input)
    // The service's:
    kUnauthenticated,    // no known credentials
    kPermissionDenied,   // known credentials of the wrong role
    kUnavailable,        // try again later (shutting down, a peer away)
    kDataLoss,           // bytes lost or damaged (an upload cut short, a file damaged on disk)
    kResourceExhausted,  // past a limit of size or count
    kAborted,            // given up for now; the caller may retry the whole operation
  };

  Status() = default;
  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string msg) { return {Code::kInvalidArgument, std::move(msg)}; }
  static Status NotFound(std::string msg) { return {Code::kNotFound, std::move(msg)}; }
  static Status IoError(std::string msg) { return {Code::kIoError, std::move(msg)}; }
  static Status FailedPrecondition(std::string msg) {
    return {Code::kFailedPrecondition, std::move(msg)};
  }
  static Status Internal(std::string msg) { return {Code::kInternal, std::move(msg)}; }
  static Status Cancelled(std::string msg) { return {Code::kCancelled, std::move(msg)}; }
  static Status Unauthenticated(std::string msg) {
    return {Code::kUnauthenticated, std::move(msg)};
  }
  static Status PermissionDenied(std::string msg) {
    return {Code::kPermissionDenied, std::move(msg)};
  }
  static Status Unavailable(std::string msg) { return {Code::kUnavailable, std::move(msg)}; }
  static Status DataLoss(std::string msg) { return {Code::kDataLoss, std::move(msg)}; }
  static Status ResourceExhausted(std::string msg) {
    return {Code::kResourceExhausted, std::move(msg)};
  }
  static Status Aborted(std::string msg) { return {Code::kAborted, std::move(msg)}; }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  std::string ToString() const;

  // Returns a copy whose message is "prefix: message" (used to add the path of a field).
  Status WithPrefix(const std::string& prefix) const {
    return ok() ? *this : Status(code_, prefix + ": " + message_);
  }
  // A copy with another message and the same code.
  Status WithMessage(std::string msg) const {
    return ok() ? *this : Status(code_, std::move(msg));
  }

 private:
  Status(Code code, std::string msg) : code_(code), message_(std::move(msg)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

// A value or the Status that explains why there is none.
template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {}  // NOLINT: implicit by design
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() { return *value_; }
  const T& operator*() const { return *value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

#define DEM_RETURN_IF_ERROR(expr)        \
  do {                                   \
    ::dem::Status dem_status_ = (expr);  \
    if (!dem_status_.ok()) return dem_status_; \
  } while (0)

}  // namespace dem

#endif  // DEMSVC_MODEL_STATUS_H_
