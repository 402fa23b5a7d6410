#include "server/job_service.h"

#include <google/protobuf/util/message_differencer.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "server/artifact_store.h"
#include "server/convert.h"
#include "server/validate.h"
#include "worker/analysis/sweep_stats.h"

namespace dem::server {
namespace {

constexpr int kDefaultPageSize = 100;
constexpr int kMaxPageSize = 1000;

Result<int> PageSize(int requested) {
  if (requested < 0 || requested > kMaxPageSize)
    return Status::InvalidArgument("page_size = " + std::to_string(requested) +
                                   " is out of range; allowed 1 to 1000 (0: 100)");
  return requested == 0 ? kDefaultPageSize : requested;
}

Result<int64_t> PageAfter(const std::string& token) {
  if (token.empty()) return int64_t{0};
  char* end = nullptr;
  const long long v = std::strtoll(token.c_str(), &end, 10);
  if (*end != '\0' || v < 0)
    return Status::InvalidArgument("page_token = " + Shown(token) + " is not one this server gave");
  return static_cast<int64_t>(v);
}

NewCase ToNewCase(const v1::CaseSpec& spec) {
  return {spec.SerializeAsString(), spec.slope_deg(), spec.stone_pct(), spec.replicate()};
}

// Each attached file's size and SHA-256, as demd records them.
void FillDigests(v1::SceneSpec* scene) {
  for (v1::SceneFile& f : *scene->mutable_files()) {
    Sha256 sha;
    sha.Update(f.data().data(), f.data().size());
    f.set_size_bytes(static_cast<int64_t>(f.data().size()));
    f.set_sha256(sha.Hex());
  }
}

std::string SceneName(const v1::SceneSpec& s) {
  return s.name().empty() ? std::string("(unnamed)") : "\"" + s.name() + "\"";
}

// A key seen before must come with the request it came with then: a client that reuses one
// for another case would otherwise be told that its case is queued while the earlier one
// runs. The stored spec is compared as a message (a map's order on the wire is not fixed).
template <class Message>
Status SameAsBefore(const Message& now, const SubmitOutcome& out, const std::string& key,
                    const std::string& what) {
  if (!out.existed) return Status::Ok();
  Message then;
  if (then.ParseFromString(out.spec) &&
      google::protobuf::util::MessageDifferencer::Equals(now, then))
    return Status::Ok();
  return Status::InvalidArgument("idempotency_key = " + Shown(key) + " was used for " + what +
                                 " with another spec; a new request needs a new key");
}

}  // namespace

grpc::Status JobServiceImpl::SubmitCase(grpc::ServerContext* ctx,
                                        const v1::SubmitCaseRequest* req,
                                        v1::SubmitCaseResponse* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_RETURN_IF_ERROR(ValidateCase(req->spec(), "spec", true));
  DEM_GRPC_RETURN_IF_ERROR(ValidateIdempotencyKey(req->idempotency_key()));
  v1::CaseSpec spec = req->spec();
  // Fields this demd does not know are dropped, not stored: a client padding its request with
  // them grew every case row (a 1 MiB sweep of 100 cases added 213 MB) until listings no
  // longer fit a reply.
  spec.DiscardUnknownFields();
  if (spec.has_scene()) {
    FillDigests(spec.mutable_scene());
  } else {
    spec.set_preset(PresetOrDefault(spec));
  }
  DEM_GRPC_ASSIGN(out, b_->store->AddCase(ToNewCase(spec), req->idempotency_key(), b_->now_ms()));
  DEM_GRPC_RETURN_IF_ERROR(
      ToGrpcStatus(SameAsBefore(spec, out, req->idempotency_key(), "case " + CaseId(out.id))));
  DEM_GRPC_ASSIGN(rec, b_->store->GetCase(out.id));
  if (!out.existed && spec.has_scene()) {
    spdlog::info("case {} queued: scene {} ({} bytes, {} files)", CaseId(out.id),
                 SceneName(spec.scene()), spec.scene().scene_json().size(),
                 spec.scene().files_size());
  } else if (!out.existed) {
    spdlog::info("case {} queued: slope {} deg, stone {} %, replicate {}, preset {}", CaseId(out.id),
                 spec.slope_deg(), spec.stone_pct(), spec.replicate(), spec.preset());
  }
  if (!out.existed) {
    b_->hub->Notify(out.id, 0);
    b_->work.Notify();
  }
  *resp->mutable_case_() = ToProto(rec);
  resp->set_existed(out.existed);
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::SubmitScene(grpc::ServerContext* ctx,
                                         const v1::SubmitSceneRequest* req,
                                         v1::SubmitCaseResponse* resp) {
  v1::SubmitCaseRequest as_case;
  *as_case.mutable_spec()->mutable_scene() = req->scene();
  as_case.set_idempotency_key(req->idempotency_key());
  grpc::Status s = SubmitCase(ctx, &as_case, resp);
  // The request's own field names: "scene...", not "spec.scene...".
  if (!s.ok() && s.error_message().rfind("spec.", 0) == 0)
    s = grpc::Status(s.error_code(), s.error_message().substr(5));
  return s;
}

grpc::Status JobServiceImpl::SubmitSweep(grpc::ServerContext* ctx,
                                         const v1::SubmitSweepRequest* req,
                                         v1::SubmitSweepResponse* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  const bool is_scene = req->spec().base().has_scene();
  std::vector<scene::SceneVariant> variants;
  if (is_scene) {
    DEM_GRPC_ASSIGN(expanded, ExpandSceneSweep(req->spec(), "spec"));
    variants = std::move(expanded);
  } else {
    DEM_GRPC_RETURN_IF_ERROR(ValidateSweep(req->spec(), "spec"));
  }
  DEM_GRPC_RETURN_IF_ERROR(ValidateIdempotencyKey(req->idempotency_key()));
  v1::SweepSpec sweep = req->spec();
  sweep.DiscardUnknownFields();  // as SubmitCase: its cases are copies of the base
  std::vector<NewCase> cases;
  if (is_scene) {
    // The files' bytes are kept once, with the sweep's first case; the sweep and every other
    // case hold the files' names and digests (Lease puts the bytes back). Kept with the sweep
    // they were parsed again at every GetSweep, and a watch of the sweep does one per change.
    FillDigests(sweep.mutable_base()->mutable_scene());
    const v1::SceneSpec with_bytes = sweep.base().scene();
    for (v1::SceneFile& f : *sweep.mutable_base()->mutable_scene()->mutable_files()) f.clear_data();
    for (const scene::SceneVariant& v : variants) {
      v1::CaseSpec c;
      c.set_replicate(v.replicate);
      v1::SceneSpec* s = c.mutable_scene();
      *s = cases.empty() ? with_bytes : sweep.base().scene();
      s->set_scene_json(v.text);
      for (const auto& [field, value] : v.values) (*s->mutable_values())[field] = value;
      cases.push_back(ToNewCase(c));
    }
  } else {
    sweep.set_replicates(std::max(1, sweep.replicates()));
    sweep.mutable_base()->set_preset(PresetOrDefault(sweep.base()));
  }
  for (double slope : sweep.slopes_deg()) {
    for (double stone : sweep.stone_pcts()) {
      for (int r = 0; r < sweep.replicates(); ++r) {
        v1::CaseSpec c = sweep.base();
        c.set_slope_deg(slope);
        c.set_stone_pct(stone);
        c.set_replicate(r);
        if (c.has_seed()) c.set_seed(c.seed() + r);
        cases.push_back(ToNewCase(c));
      }
    }
  }
  DEM_GRPC_ASSIGN(out, b_->store->AddSweep(sweep.SerializeAsString(), cases,
                                           req->idempotency_key(), b_->now_ms()));
  DEM_GRPC_RETURN_IF_ERROR(
      ToGrpcStatus(SameAsBefore(sweep, out, req->idempotency_key(), "sweep " + SweepId(out.id))));
  DEM_GRPC_ASSIGN(rec, b_->store->GetSweep(out.id));
  if (!out.existed) {
    spdlog::info("sweep {} \"{}\" queued: {} {}cases ({} to {})", SweepId(out.id), sweep.name(),
                 out.case_ids.size(), is_scene ? "scene " : "", CaseId(out.case_ids.front()),
                 CaseId(out.case_ids.back()));
    for (int64_t id : out.case_ids) b_->hub->Notify(id, out.id);
    b_->work.Notify();
  }
  *resp->mutable_sweep() = ToProto(rec);
  for (int64_t id : out.case_ids) resp->add_case_ids(CaseId(id));
  resp->set_existed(out.existed);
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::GetCase(grpc::ServerContext* ctx, const v1::GetCaseRequest* req,
                                     v1::Case* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), 'c', "id"));
  DEM_GRPC_ASSIGN(rec, b_->store->GetCase(id));
  *resp = ToProto(rec);
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::GetSweep(grpc::ServerContext* ctx, const v1::GetSweepRequest* req,
                                      v1::Sweep* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), 's', "id"));
  DEM_GRPC_ASSIGN(rec, b_->store->GetSweep(id));
  *resp = ToProto(rec);
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::ListCases(grpc::ServerContext* ctx, const v1::ListCasesRequest* req,
                                       v1::ListCasesResponse* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  CaseFilter f;
  if (!req->sweep_id().empty()) {
    DEM_GRPC_ASSIGN(sweep, ParseId(req->sweep_id(), 's', "sweep_id"));
    f.sweep_id = sweep;
  }
  if (req->state() != v1::JOB_STATE_UNSPECIFIED) f.state = static_cast<CaseState>(req->state());
  DEM_GRPC_ASSIGN(limit, PageSize(req->page_size()));
  DEM_GRPC_ASSIGN(after, PageAfter(req->page_token()));
  DEM_GRPC_ASSIGN(cases, b_->store->ListCases(f, after, limit + 1));
  for (size_t i = 0; i < cases.size() && static_cast<int>(i) < limit; ++i)
    *resp->add_cases() = ListingView(cases[i]);
  if (static_cast<int>(cases.size()) > limit)
    resp->set_next_page_token(std::to_string(cases[limit - 1].id));
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::ListSweeps(grpc::ServerContext* ctx,
                                        const v1::ListSweepsRequest* req,
                                        v1::ListSweepsResponse* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(limit, PageSize(req->page_size()));
  DEM_GRPC_ASSIGN(after, PageAfter(req->page_token()));
  DEM_GRPC_ASSIGN(sweeps, b_->store->ListSweeps(after, limit + 1));
  for (size_t i = 0; i < sweeps.size() && static_cast<int>(i) < limit; ++i)
    *resp->add_sweeps() = ListingView(sweeps[i]);
  if (static_cast<int>(sweeps.size()) > limit)
    resp->set_next_page_token(std::to_string(sweeps[limit - 1].id));
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::Watch(grpc::ServerContext* ctx, const v1::WatchRequest* req,
                                   grpc::ServerWriter<v1::WatchEvent>* writer) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  const bool is_sweep = req->id().compare(0, 2, "s-") == 0;
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), is_sweep ? 's' : 'c', "id"));
  const int64_t case_id = is_sweep ? 0 : id, sweep_id = is_sweep ? id : 0;
  uint64_t version = b_->hub->version();  // before the first read: no change can slip by

  // Sends the given cases' current state; returns whether the watched thing has ended.
  auto send = [&](const std::vector<int64_t>& ids, bool* done) -> grpc::Status {
    v1::Sweep sweep;
    if (is_sweep) {
      DEM_GRPC_ASSIGN(s, b_->store->GetSweep(sweep_id));
      sweep = ListingView(s);
      *done = s.counts[1] + s.counts[2] == 0;
    }
    for (size_t i = 0; i < ids.size(); ++i) {
      DEM_GRPC_ASSIGN(c, b_->store->GetCase(ids[i]));
      v1::WatchEvent ev;
      *ev.mutable_case_() = ListingView(c);
      if (is_sweep) *ev.mutable_sweep() = sweep;
      if (!is_sweep) *done = IsFinal(c.state);
      ev.set_done(*done && i + 1 == ids.size());
      if (!writer->Write(ev)) return ToGrpcStatus(Status::Cancelled("watcher went away"));
    }
    return grpc::Status::OK;
  };
  auto all_ids = [&]() -> Result<std::vector<int64_t>> {
    if (!is_sweep) return std::vector<int64_t>{case_id};
    std::vector<int64_t> ids;
    CaseFilter f;
    f.sweep_id = sweep_id;
    Result<std::vector<CaseRecord>> cases = b_->store->ListCases(f, 0, kMaxSweepCases);
    if (!cases.ok()) return cases.status();
    for (const CaseRecord& c : *cases) ids.push_back(c.id);
    return ids;
  };

  DEM_GRPC_ASSIGN(ids, all_ids());
  if (is_sweep) DEM_GRPC_RETURN_IF_ERROR(b_->store->GetSweep(sweep_id).status());
  bool done = false;
  DEM_GRPC_RETURN_IF_ERROR(send(ids, &done));
  while (!done) {
    if (ctx->IsCancelled()) return grpc::Status::CANCELLED;
    ProgressHub::Changes ch =
        b_->hub->Wait(&version, case_id, sweep_id, std::chrono::milliseconds(1000));
    if (ch.shutdown) return ToGrpcStatus(Status::Unavailable("demd is shutting down; watch again"));
    if (ch.resync) {
      DEM_GRPC_ASSIGN(again, all_ids());
      ch.case_ids = again;
    }
    if (!ch.case_ids.empty()) DEM_GRPC_RETURN_IF_ERROR(send(ch.case_ids, &done));
  }
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::GetCaseResult(grpc::ServerContext* ctx,
                                           const v1::GetCaseResultRequest* req,
                                           v1::CaseResult* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), 'c', "id"));
  DEM_GRPC_ASSIGN(rec, b_->store->GetCase(id));
  *resp->mutable_case_() = ToProto(rec);
  DEM_GRPC_ASSIGN(result, b_->store->GetResult(id));
  ParseStored(result, resp->mutable_result());
  DEM_GRPC_ASSIGN(artifacts, b_->store->ListArtifacts(id));
  for (const ArtifactRecord& a : artifacts) {
    v1::Artifact* p = resp->add_artifacts();
    p->set_name(a.name);
    p->set_size_bytes(a.size_bytes);
    p->set_sha256(a.sha256);
  }
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::GetSweepStats(grpc::ServerContext* ctx,
                                           const v1::GetSweepStatsRequest* req,
                                           v1::SweepStats* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), 's', "id"));
  DEM_GRPC_ASSIGN(sweep_rec, b_->store->GetSweep(id));
  v1::SweepSpec sweep;
  ParseStored(sweep_rec.spec, &sweep);
  const bool is_scene = sweep.base().has_scene();
  DEM_GRPC_ASSIGN(cases, b_->store->ListCases({.sweep_id = id, .state = CaseState::kSucceeded},
                                              0, kMaxSweepCases));
  std::vector<analysis::CaseScalars> scalars;
  for (const CaseRecord& c : cases) {
    DEM_GRPC_ASSIGN(bytes, b_->store->GetResult(c.id));
    v1::DepositResult r;
    ParseStored(bytes, &r);
    analysis::CaseScalars s{c.slope_deg, c.stone_pct, c.replicate, {}, {}};
    for (const auto& [k, v] : r.scalars()) s.values[k] = v;
    if (is_scene) {
      // The group: the values of the fields that are not replicates, in the sweep's order.
      v1::CaseSpec spec;
      ParseStored(c.spec, &spec);
      for (const v1::SceneVary& f : sweep.vary()) {
        if (f.replicates()) continue;
        auto it = spec.scene().values().find(f.field());
        s.labels.emplace_back(f.field(), it == spec.scene().values().end() ? "" : it->second);
      }
    }
    scalars.push_back(std::move(s));
  }
  resp->set_cases_used(static_cast<int>(scalars.size()));
  if (scalars.empty()) return grpc::Status::OK;
  const analysis::SweepStats st =
      is_scene ? analysis::LabelledSweepStats(scalars) : analysis::PaperSweepStats(scalars);
  for (const analysis::GroupStats& g : st.groups) {
    v1::GroupStats* p = resp->add_groups();
    p->set_slope_deg(g.slope_deg);
    p->set_stone_pct(g.stone_pct);
    p->set_replicates(g.replicates);
    for (const auto& [field, value] : g.labels) (*p->mutable_values())[field] = value;
    for (const auto& [k, ms] : g.values) {
      (*p->mutable_mean())[k] = ms.mean;
      (*p->mutable_std())[k] = ms.std;
    }
  }
  for (const analysis::QuadraticTrend& q : st.quadratic) {
    v1::QuadraticFit* p = resp->add_quadratic();
    p->set_scalar(q.scalar);
    p->set_against(q.against);
    p->set_fixed(q.fixed);
    for (double c : q.fit.coeffs) p->add_coefficients(c);
    p->set_r2(q.fit.r2);
  }
  for (const analysis::Trend& t : st.trends) {
    v1::TrendRow* p = resp->add_trends();
    p->set_scalar(t.scalar);
    p->set_against(t.against);
    for (double x : t.x) p->add_x(x);
    for (double m : t.mean) p->add_mean(m);
    p->set_direction(t.direction);
  }
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::Cancel(grpc::ServerContext* ctx, const v1::CancelRequest* req,
                                    v1::CancelResponse* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  const bool is_sweep = req->id().compare(0, 2, "s-") == 0;
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), is_sweep ? 's' : 'c', "id"));
  if (is_sweep) {
    DEM_GRPC_RETURN_IF_ERROR(b_->store->GetSweep(id).status());
  } else {
    DEM_GRPC_RETURN_IF_ERROR(b_->store->GetCase(id).status());
  }
  const int64_t now = b_->now_ms();
  DEM_GRPC_ASSIGN(touched, is_sweep ? b_->store->CancelSweep(id, now)
                                    : b_->store->CancelCase(id, now));
  for (const CaseRecord& c : touched) {
    spdlog::info("case {} {}", CaseId(c.id),
                 c.state == CaseState::kCancelled ? "cancelled" : "asked to stop (running)");
    b_->hub->Notify(c.id, c.sweep_id);
  }
  resp->set_cancelled(static_cast<int>(touched.size()));
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::GetProgressHistory(grpc::ServerContext* ctx,
                                                const v1::GetProgressHistoryRequest* req,
                                                v1::ProgressHistory* resp) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(id, ParseId(req->id(), 'c', "id"));
  DEM_GRPC_RETURN_IF_ERROR(b_->store->GetCase(id).status());
  DEM_GRPC_ASSIGN(points, b_->store->ProgressHistory(id));
  for (const ProgressPoint& p : points) ParseStored(p.progress, resp->add_points());
  return grpc::Status::OK;
}

grpc::Status JobServiceImpl::DownloadArtifact(grpc::ServerContext* ctx,
                                              const v1::DownloadArtifactRequest* req,
                                              grpc::ServerWriter<v1::ArtifactChunk>* writer) {
  DEM_GRPC_RETURN_IF_ERROR(b_->tokens->Authorize(*ctx, Role::kClient));
  DEM_GRPC_ASSIGN(id, ParseId(req->case_id(), 'c', "case_id"));
  DEM_GRPC_RETURN_IF_ERROR(b_->store->GetCase(id).status());
  // Only what a worker's upload recorded, never a leftover or planted file of the folder.
  DEM_GRPC_RETURN_IF_ERROR(ValidateArtifactName(req->name()));
  DEM_GRPC_ASSIGN(record, b_->store->GetArtifact(id, req->name()));
  DEM_GRPC_ASSIGN(reader, b_->artifacts->OpenReader(id, record));
  // The reader checks the recorded SHA-256 before it hands out the last bytes: a client never
  // gets a damaged file whole and with OK.
  std::string buf(1 << 20, '\0');
  do {
    const int64_t offset = reader->offset();
    Result<size_t> n = reader->Read(buf.data(), buf.size());
    if (!n.ok()) return ToGrpcStatus(Status::DataLoss(n.status().message()));
    v1::ArtifactChunk chunk;
    chunk.set_data(buf.data(), *n);
    chunk.set_offset(offset);
    chunk.set_total_bytes(reader->size());
    if (!writer->Write(chunk)) return ToGrpcStatus(Status::Cancelled("client went away"));
  } while (reader->offset() < reader->size());
  return grpc::Status::OK;
}

}  // namespace dem::server
