#include "server/convert.h"

#include <cerrno>
#include <cstdlib>

namespace dem::server {

grpc::Status ToGrpcStatus(const Status& s) {
  switch (s.code()) {
    case Status::Code::kOk: return grpc::Status::OK;
    case Status::Code::kInvalidArgument:
      return {grpc::StatusCode::INVALID_ARGUMENT, s.message()};
    case Status::Code::kNotFound: return {grpc::StatusCode::NOT_FOUND, s.message()};
    case Status::Code::kFailedPrecondition:
      return {grpc::StatusCode::FAILED_PRECONDITION, s.message()};
    case Status::Code::kIoError:
    case Status::Code::kInternal: return {grpc::StatusCode::INTERNAL, s.message()};
    case Status::Code::kCancelled: return {grpc::StatusCode::CANCELLED, s.message()};
    case Status::Code::kUnauthenticated:
      return {grpc::StatusCode::UNAUTHENTICATED, s.message()};
    case Status::Code::kPermissionDenied:
      return {grpc::StatusCode::PERMISSION_DENIED, s.message()};
    case Status::Code::kUnavailable: return {grpc::StatusCode::UNAVAILABLE, s.message()};
    case Status::Code::kDataLoss: return {grpc::StatusCode::DATA_LOSS, s.message()};
    case Status::Code::kResourceExhausted:
      return {grpc::StatusCode::RESOURCE_EXHAUSTED, s.message()};
    case Status::Code::kAborted: return {grpc::StatusCode::ABORTED, s.message()};
  }
  return {grpc::StatusCode::UNKNOWN, s.message()};
}

Result<int64_t> ParseId(const std::string& text, char prefix, const std::string& field) {
  const std::string want = std::string(1, prefix) + "-";
  const char* kind = prefix == 'c' ? "case" : "sweep";
  if (text.compare(0, 2, want) == 0 && text.size() > 2 && text.size() < 22) {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(text.c_str() + 2, &end, 10);
    if (errno == 0 && *end == '\0' && v > 0) return static_cast<int64_t>(v);
  }
  return Status::InvalidArgument(field + " = " + Shown(text) + " is not a " + kind + " id (" +
                                 want + "<number>)");
}

std::string CaseId(int64_t id) { return "c-" + std::to_string(id); }
std::string SweepId(int64_t id) { return "s-" + std::to_string(id); }

namespace {

// The length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlong forms, no
// surrogates, at most U+10FFFF), or 0.
size_t Utf8Length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  size_t n;
  unsigned char lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

}  // namespace

std::string Utf8Clean(std::string_view s, size_t max_bytes) {
  static constexpr std::string_view kReplacement = "\xEF\xBF\xBD";
  std::string out;
  for (size_t i = 0; i < s.size();) {
    const size_t n = Utf8Length(s, i);
    const std::string_view piece = n > 0 ? s.substr(i, n) : kReplacement;
    if (out.size() + piece.size() > max_bytes) break;
    out += piece;
    i += n > 0 ? n : 1;
  }
  return out;
}

std::string Shown(std::string_view s) {
  constexpr size_t kShown = 64;
  std::string out(1, '"');
  out += Utf8Clean(s, kShown);
  if (s.size() > kShown) out += "...";
  out += '"';
  if (s.size() > kShown) out += " (" + std::to_string(s.size()) + " bytes)";
  return out;
}

v1::Case ToProto(const CaseRecord& c) {
  v1::Case p;
  p.set_id(CaseId(c.id));
  if (c.sweep_id != 0) p.set_sweep_id(SweepId(c.sweep_id));
  ParseStored(c.spec, p.mutable_spec());
  p.mutable_spec()->DiscardUnknownFields();  // rows stored by an older demd may hold them
  p.set_state(static_cast<v1::JobState>(c.state));
  p.set_attempts(c.attempts);
  p.set_worker_id(c.worker_id);
  p.set_error(Utf8Clean(c.error));  // rows of older demds may hold a cut character
  p.set_cancel_requested(c.cancel_requested);
  p.set_created_unix_ms(c.created_ms);
  p.set_started_unix_ms(c.started_ms);
  p.set_finished_unix_ms(c.finished_ms);
  if (!c.progress.empty()) {
    ParseStored(c.progress, p.mutable_progress());
    p.mutable_progress()->DiscardUnknownFields();
  }
  return p;
}

v1::Sweep ToProto(const SweepRecord& s) {
  v1::Sweep p;
  p.set_id(SweepId(s.id));
  ParseStored(s.spec, p.mutable_spec());
  p.mutable_spec()->DiscardUnknownFields();
  p.set_total(s.counts[0]);
  p.set_queued(s.counts[1]);
  p.set_running(s.counts[2]);
  p.set_succeeded(s.counts[3]);
  p.set_failed(s.counts[4]);
  p.set_cancelled(s.counts[5]);
  p.set_created_unix_ms(s.created_ms);
  v1::JobState state = v1::JOB_STATE_QUEUED;
  if (s.counts[1] + s.counts[2] == 0) {
    state = s.counts[4] > 0   ? v1::JOB_STATE_FAILED
            : s.counts[5] > 0 ? v1::JOB_STATE_CANCELLED
                              : v1::JOB_STATE_SUCCEEDED;
  } else if (s.counts[2] > 0 || s.counts[3] + s.counts[4] + s.counts[5] > 0) {
    state = v1::JOB_STATE_RUNNING;
  }
  p.set_state(state);
  return p;
}

}  // namespace dem::server
