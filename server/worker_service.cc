#include "server/worker_service.h"

#include <spdlog/spdlog.h>

#include <thread>

#include "server/convert.h"

namespace dem::server {
namespace {

constexpr double kMaxLeaseWaitS = 30;
constexpr int kMaxResumable = 1000;
constexpr size_t kMaxChunkBytes = (1 << 20) + 1024;
constexpr int64_t kMaxArtifactBytes = int64_t{4} << 30;

Status CheckWorkerId(const std::string& id) {
  if (id.empty() || id.size() > 200)
    return Status::InvalidArgument("worker_id must be 1-200 characters, got " +
                                   std::to_string(id.size()));
  return Status::Ok();
}

bool IsLowerHexDigest(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

}  // namespace

// A scene sweep's cases hold their files by name and digest; the bytes are kept once, with
// the sweep's first case (JobServiceImpl::SubmitSweep).
Status WorkerServiceImpl::AttachSweepFiles(const CaseRecord& c, v1::CaseSpec* spec) {
  if (!spec->has_scene() || c.sweep_id == 0) return Status::Ok();
  bool missing = false;
  for (const v1::SceneFile& f : spec->scene().files()) missing |= f.data().empty() && f.size_bytes() > 0;
  if (!missing) return Status::Ok();
  CaseFilter of_sweep;
  of_sweep.sweep_id = c.sweep_id;
  Result<std::vector<CaseRecord>> first = b_->store->ListCases(of_sweep, 0, 1);
  if (!first.ok()) return first.status();
  if (first->empty())
    return Status::Internal("case " + CaseId(c.id) + ": its sweep has no cases");
  v1::CaseSpec holder;
  ParseStored(first->front().spec, &holder);
  for (v1::SceneFile& f : *spec->mutable_scene()->mutable_files()) {
    for (const v1::SceneFile& g : holder.scene().files())
      if (g.path() == f.path() && g.sha256() == f.sha256()) f.set_data(g.data());
    if (f.data().size() != static_cast<size_t>(f.size_bytes()))
      return Status::Internal("case " + CaseId(c.id) + ": the file \"" + f.path() +
                              "\" is not among its sweep's first case's");
  }
  return Status::Ok();
}

grpc::Status WorkerServiceImpl::Lease(grpc::ServerContext* ctx, const v1::LeaseRequest* req,
                                      v1::LeaseResponse* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kWorker));
  DEM_GRPC_RETURN_IF_ERROR(CheckWorkerId(req->worker_id()));
  if (!(req->wait_s() >= 0 && req->wait_s() <= kMaxLeaseWaitS))
    return ToGrpcStatus(Status::InvalidArgument("wait_s = " + std::to_string(req->wait_s()) +
                                                " is out of range; allowed [0, 30] s"));
  if (req->resumable_case_ids_size() > kMaxResumable)
    return ToGrpcStatus(Status::InvalidArgument("resumable_case_ids has " +
                                                std::to_string(req->resumable_case_ids_size()) +
                                                " ids; at most " + std::to_string(kMaxResumable)));
  std::vector<int64_t> preferred;
  for (int k = 0; k < req->resumable_case_ids_size(); ++k) {
    DEM_GRPC_ASSIGN(id, ParseId(req->resumable_case_ids(k), 'c',
                                "resumable_case_ids[" + std::to_string(k) + "]"));
    preferred.push_back(id);
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(req->wait_s() * 1000));
  uint64_t seen = b_->work.generation();
  while (true) {
    if (b_->draining) return ToGrpcStatus(Status::Unavailable("demd is shutting down"));
    DEM_GRPC_ASSIGN(leased, b_->store->LeaseNext(req->worker_id(), b_->now_ms(),
                                                 b_->options.lease_ms, preferred));
    if (leased.has_value()) {
      const CaseRecord& c = *leased;
      resp->set_case_id(CaseId(c.id));
      resp->set_lease_id(c.lease_id);
      ParseStored(c.spec, resp->mutable_spec());
      if (const Status files = AttachSweepFiles(c, resp->mutable_spec()); !files.ok()) {
        // Only a damaged database gets here: the case cannot run anywhere, so it fails
        // (rather than expiring and being leased again forever) and the next one is tried.
        spdlog::error("{}", files.message());
        DEM_GRPC_RETURN_IF_ERROR(b_->store
                                     ->Fail(c.id, c.lease_id, files.message(),
                                            JobStore::FailKind::kPermanent,
                                            b_->options.max_attempts, b_->now_ms(), -1)
                                     .status());
        b_->hub->Notify(c.id, c.sweep_id);
        resp->Clear();
        continue;
      }
      resp->set_deadline_unix_ms(c.deadline_ms);
      resp->set_attempt(c.attempts);
      spdlog::info("case {} running: leased to {} (attempt {})", CaseId(c.id), c.worker_id,
                   c.attempts);
      b_->hub->Notify(c.id, c.sweep_id);
      return grpc::Status::OK;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline || ctx->IsCancelled())
      return ToGrpcStatus(Status::NotFound("no queued case"));
    // A submission or requeue wakes us; the timeout also catches leases expiring elsewhere.
    b_->work.Wait(&seen, std::min(std::chrono::duration_cast<std::chrono::milliseconds>(
                                      deadline - now),
                                  std::chrono::milliseconds(1000)));
  }
}

grpc::Status WorkerServiceImpl::StreamProgress(
    grpc::ServerContext* ctx,
    grpc::ServerReaderWriter<v1::ProgressReply, v1::ProgressReport>* stream) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kWorker));
  v1::ProgressReport report;
  int64_t last_history_ms = 0;
  std::string last_lease;
  bool closed = false;  // the worker's closing report came
  while (stream->Read(&report)) {
    closed = report.last();
    DEM_GRPC_ASSIGN(id, ParseId(report.case_id(), 'c', "case_id"));
    const int64_t now = b_->now_ms();
    if (report.lease_id() != last_lease) {
      last_lease = report.lease_id();
      last_history_ms = 0;
    }
    v1::Progress p = report.progress();
    p.DiscardUnknownFields();  // stored with the case and served in every listing
    // (so bounded too: one worker's megabyte phase name broke every ListCases, as a long
    // failure reason did)
    if (p.phase().size() > 64) p.set_phase(Utf8Clean(p.phase(), 64));
    p.set_reported_unix_ms(now);
    const bool keep = now - last_history_ms >= b_->options.history_interval_ms;
    DEM_GRPC_ASSIGN(renewed, b_->store->Renew(id, report.lease_id(), p.SerializeAsString(), keep,
                                              now, b_->options.lease_ms));
    if (keep && !renewed.lost) last_history_ms = now;
    v1::ProgressReply reply;
    reply.set_cancel(renewed.cancel_requested);
    reply.set_lease_lost(renewed.lost);
    reply.set_deadline_unix_ms(renewed.deadline_ms);
    if (!renewed.lost) b_->hub->Notify(id, renewed.sweep_id);
    if (!stream->Write(reply)) break;
  }
  if (!closed && !ctx->IsCancelled())
    return ToGrpcStatus(Status::DataLoss(
        "the progress stream ended without the worker's closing report (a message that did "
        "not parse ends the reading like the end of the stream); reconnect and report again"));
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::Upload(const grpc::ServerContext& ctx,
                                       grpc::ServerReaderInterface<v1::UploadChunk>* reader,
                                       v1::UploadReply* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(ctx, Role::kWorker));
  v1::UploadChunk chunk;
  if (!reader->Read(&chunk))
    return ToGrpcStatus(Status::InvalidArgument("an upload needs at least one chunk"));
  DEM_GRPC_ASSIGN(id, ParseId(chunk.case_id(), 'c', "case_id"));
  const std::string lease = chunk.lease_id();
  // Size and digest are required: without them a stream cut short, or a message that did not
  // parse (gRPC reads both like the end of the stream), would be stored as a shorter file.
  if (!chunk.has_total_bytes())
    return ToGrpcStatus(Status::InvalidArgument(
        "total_bytes: required in the first chunk (the whole file's size in bytes)"));
  const int64_t total = chunk.total_bytes();
  const std::string sha256 = chunk.sha256();
  if (!(total >= 0 && total <= kMaxArtifactBytes))
    return ToGrpcStatus(Status::InvalidArgument("total_bytes = " + std::to_string(total) +
                                                " is out of range; allowed [0, 4 GiB]"));
  if (!IsLowerHexDigest(sha256))
    return ToGrpcStatus(Status::InvalidArgument(
        "sha256: required in the first chunk, 64 lower-case hex digits (the whole file's "
        "SHA-256); got " +
        std::to_string(sha256.size()) + " characters"));
  DEM_GRPC_RETURN_IF_ERROR(b_->store->CheckLease(id, lease));
  DEM_GRPC_ASSIGN(writer, b_->artifacts->Create(id, chunk.name()));
  do {
    if (chunk.data().size() > kMaxChunkBytes)
      return ToGrpcStatus(Status::InvalidArgument("data: chunks must be at most 1 MiB"));
    if (writer->size() + static_cast<int64_t>(chunk.data().size()) > kMaxArtifactBytes)
      return ToGrpcStatus(Status::InvalidArgument("an artifact must be at most 4 GiB"));
    DEM_GRPC_RETURN_IF_ERROR(writer->Append(chunk.data()));
  } while (reader->Read(&chunk));
  DEM_GRPC_ASSIGN(record, writer->Seal());
  if (record.size_bytes != total)
    return ToGrpcStatus(Status::DataLoss(
        "upload of \"" + record.name + "\" ended after " + std::to_string(record.size_bytes) +
        " of its " + std::to_string(total) +
        " bytes (the stream broke or a message did not parse); nothing was stored"));
  if (record.sha256 != sha256)
    return ToGrpcStatus(Status::DataLoss("upload of \"" + record.name +
                                         "\": the bytes received have SHA-256 " + record.sha256 +
                                         ", not the " + sha256 + " announced; nothing was stored"));
  // The rename happens under the store's lock, after the lease check of the same
  // transaction: a worker whose lease ended during the stream leaves the file alone.
  DEM_GRPC_RETURN_IF_ERROR(
      b_->store->PutArtifact(id, lease, record, [&] { return writer->Place(); }));
  resp->set_size_bytes(record.size_bytes);
  resp->set_sha256(record.sha256);
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::Complete(grpc::ServerContext* ctx, const v1::CompleteRequest* req,
                                         v1::CompleteReply* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kWorker));
  DEM_GRPC_ASSIGN(id, ParseId(req->case_id(), 'c', "case_id"));
  v1::DepositResult result = req->result();
  result.DiscardUnknownFields();  // stored with the case, as the progress is
  DEM_GRPC_RETURN_IF_ERROR(
      b_->store->Complete(id, req->lease_id(), result.SerializeAsString(), b_->now_ms()));
  DEM_GRPC_ASSIGN(rec, b_->store->GetCase(id));
  if (result.scalars().count("runout_m") > 0) {
    spdlog::info("case {} succeeded on {} (attempt {}): runout {:.3f} m, stop {}", CaseId(id),
                 rec.worker_id, rec.attempts, result.runout_m(), result.stop_reason());
  } else {  // a scene case
    spdlog::info("case {} succeeded on {} (attempt {}): stop {}", CaseId(id), rec.worker_id,
                 rec.attempts, result.stop_reason());
  }
  b_->hub->Notify(id, rec.sweep_id);
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::Fail(grpc::ServerContext* ctx, const v1::FailRequest* req,
                                     v1::FailReply* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kWorker));
  DEM_GRPC_ASSIGN(id, ParseId(req->case_id(), 'c', "case_id"));
  const std::string reason = Utf8Clean(req->reason(), 2000);
  const JobStore::FailKind kind = req->permanent()  ? JobStore::FailKind::kPermanent
                                  : req->handback() ? JobStore::FailKind::kHandback
                                                    : JobStore::FailKind::kRetry;
  // The step the case had reached (its latest progress): a hand-back after progress is free.
  int64_t step = -1;
  if (const Result<CaseRecord> now = b_->store->GetCase(id); now.ok() && !now->progress.empty()) {
    v1::Progress p;
    if (p.ParseFromString(now->progress)) step = p.step();
  }
  DEM_GRPC_ASSIGN(rec, b_->store->Fail(id, req->lease_id(), reason.empty() ? "failed" : reason,
                                       kind, b_->options.max_attempts, b_->now_ms(), step));
  spdlog::info("case {} {}: {}", CaseId(id), Name(rec.state), rec.error);
  b_->hub->Notify(id, rec.sweep_id);
  if (rec.state == CaseState::kQueued) b_->work.Notify();
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::FinishedCases(grpc::ServerContext* ctx,
                                              const v1::FinishedCasesRequest* req,
                                              v1::FinishedCasesReply* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kWorker));
  if (req->case_ids_size() > kMaxResumable)
    return ToGrpcStatus(Status::InvalidArgument("case_ids has " +
                                                std::to_string(req->case_ids_size()) +
                                                " ids; at most " + std::to_string(kMaxResumable)));
  std::vector<int64_t> ids;
  for (int k = 0; k < req->case_ids_size(); ++k) {
    DEM_GRPC_ASSIGN(id, ParseId(req->case_ids(k), 'c', "case_ids[" + std::to_string(k) + "]"));
    ids.push_back(id);
  }
  for (size_t k = 0; k < ids.size(); ++k) {
    Result<CaseRecord> c = b_->store->GetCase(ids[k]);
    if (!c.ok() && c.status().code() == Status::Code::kNotFound) continue;
    if (!c.ok()) return ToGrpcStatus(c.status());
    // Echoed as sent, so that the worker deletes only what it asked about.
    if (IsFinal(c->state)) resp->add_case_ids(req->case_ids(static_cast<int>(k)));
  }
  return grpc::Status::OK;
}

}  // namespace dem::server
