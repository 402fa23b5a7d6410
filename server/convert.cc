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

// Clients get a scene's files by name, size and digest: the bytes (up to 32 MiB a case) only
// go to the worker that runs it (WorkerService.Lease).
void DropFileData(v1::CaseSpec* spec) {
  if (!spec->has_scene()) return;
  for (v1::SceneFile& f : *spec->mutable_scene()->mutable_files()) f.clear_data();
}

}  // namespace

v1::Case ToProto(const CaseRecord& c) {
  v1::Case p;
  p.set_id(CaseId(c.id));
  if (c.sweep_id != 0) p.set_sweep_id(SweepId(c.sweep_id));
  ParseStored(c.spec, p.mutable_spec());
  p.mutable_spec()->DiscardUnknownFields();  // rows stored by an older demd may hold them
  DropFileData(p.mutable_spec());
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
  DropFileData(p.mutable_spec()->mutable_base());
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

v1::Case ListingView(const CaseRecord& c) {
  v1::Case p = ToProto(c);
  if (p.spec().has_scene()) p.mutable_spec()->mutable_scene()->clear_scene_json();
  return p;
}

v1::Sweep ListingView(const SweepRecord& s) {
  v1::Sweep p = ToProto(s);
  if (p.spec().base().has_scene())
    p.mutable_spec()->mutable_base()->mutable_scene()->clear_scene_json();
  return p;
}

}  // namespace dem::server
