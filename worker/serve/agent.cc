#include "worker/serve/agent.h"

#include <grpcpp/grpcpp.h>
#include <openssl/evp.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <system_error>
#include <thread>
#include <vector>

#include "dem/v1/worker_service.grpc.pb.h"
#include "model/case_proto.h"
#include "proto/client_credentials.h"
#include "worker/scenario/case_runner.h"
#include "worker/scenario/result_files.h"
#include "worker/scene/scene_builder.h"
#include "worker/scene/scene_input.h"
#include "worker/scene/scene_result.h"
#include "worker/serve/result_proto.h"

namespace dem::serve {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr double kLeaseWaitS = 5;
constexpr size_t kChunkBytes = 1 << 20;
// Matches demd's limit on LeaseRequest.resumable_case_ids.
constexpr size_t kMaxResumable = 1000;
// How often the worker asks demd which of its case folders belong to finished cases.
constexpr int kFinishedCheckS = 600;
constexpr int kFinishedRetryS = 60;  // after demd did not answer
constexpr int kMaxLostUploads = 3;   // uploads of one file that did not arrive whole

// "c-N", N a positive decimal without sign or leading zeros: the form demd gives case ids.
bool CanonicalCaseId(const std::string& name) {
  if (name.size() < 3 || name.size() > 20 || name.rfind("c-", 0) != 0 || name[2] == '0')
    return false;
  for (size_t k = 2; k < name.size(); ++k)
    if (name[k] < '0' || name[k] > '9') return false;
  return true;
}

// The case folders ("c-N") under `work_dir`, at most `max`; with `resumable`, only those that
// hold a resume point.
std::vector<std::string> CaseFolders(const std::string& work_dir, size_t max, bool resumable) {
  std::vector<std::string> out;
  std::error_code ec;
  for (fs::directory_iterator it(work_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!CanonicalCaseId(name) || !it->is_directory(ec)) continue;
    if (resumable) {
      const Result<scene::ResumePointInfo> point = scene::ReadResumePoint(it->path().string());
      if (!point.ok() || !point->exists) continue;
    }
    out.push_back(name);
    if (out.size() >= max) break;
  }
  return out;
}

struct FileDigest {
  int64_t size = 0;
  std::string sha256;  // lower-case hex
};

Result<FileDigest> DigestFile(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return Status::IoError(path + ": cannot open: " + std::strerror(errno));
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr);
  FileDigest d;
  std::string buf(kChunkBytes, '\0');
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) {
    EVP_DigestUpdate(ctx.get(), buf.data(), n);
    d.size += static_cast<int64_t>(n);
  }
  if (std::ferror(f.get())) return Status::IoError(path + ": read failed");
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &len);
  static const char* hex = "0123456789abcdef";
  for (unsigned int i = 0; i < len; ++i) {
    d.sha256 += hex[md[i] >> 4];
    d.sha256 += hex[md[i] & 15];
  }
  return d;
}

bool Retryable(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAVAILABLE ||
         s.error_code() == grpc::StatusCode::DATA_LOSS ||
         s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED ||
         s.error_code() == grpc::StatusCode::INTERNAL ||
         s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
         s.error_code() == grpc::StatusCode::UNKNOWN;
}

bool AuthError(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
         s.error_code() == grpc::StatusCode::PERMISSION_DENIED;
}

// `run` (a case or a scene) with any exception turned into a failure of the case, so that a
// case the checks missed fails with its cause recorded instead of taking the worker down on
// every lease (a std::length_error from a count past every limit did, and the case then ended
// as "lease expired"). Running out of memory and system errors (files, threads) may be the
// worker's trouble (Internal: the case is retried within its attempts); anything else is the
// case's (InvalidArgument: it fails for good). An exception inside one of the engine's OpenMP
// regions cannot reach here: it still terminates the worker (out of memory while building a
// neighbour list, say).
template <class T>
Result<T> Catching(const std::function<Result<T>()>& run) {
  try {
    return run();
  } catch (const std::bad_alloc&) {
    return Status::Internal("out of memory while running the case");
  } catch (const std::system_error& e) {  // files, threads, streams: the worker's machine
    return Status::Internal(std::string("the case stopped on a system error: ") + e.what());
  } catch (const std::exception& e) {
    return Status::InvalidArgument(std::string("the case could not be run: ") + e.what());
  }
}

// How one attempt at a case ended: an error, stopped part way (a cancel or a hand-back), or a
// result to deliver.
struct Attempt {
  Status status = Status::Ok();
  bool interrupted = false;
  long resumed_at_step = -1;
  v1::DepositResult result;
  std::string done;  // for the log line: "runout 1.234 m (at_rest)"
};

class Agent {
 public:
  explicit Agent(const AgentOptions& o) : o_(o) {}
  int Run();

 private:
  bool Stopping() const { return o_.stop != nullptr && o_.stop->load(); }
  void Context(grpc::ClientContext* ctx, double timeout_s) const {
    if (!o_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + o_.token);
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
  }
  // Sleeps for the backoff (interrupted by a stop) and doubles it up to 10 s.
  void Backoff(double* s) const {
    const auto until = Clock::now() + std::chrono::milliseconds(static_cast<int64_t>(*s * 1000));
    while (Clock::now() < until && !Stopping())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    *s = std::min(10.0, *s * 2);
  }
  // Repeats `call` while demd is unreachable, for at most `patience_s` once stopping.
  grpc::Status WithRetry(const std::function<grpc::Status()>& call, const char* what);
  void RunLeased(const v1::LeaseResponse& lease);
  fs::path CaseFolder(const v1::LeaseResponse& lease) const;
  fs::path InputFolder(const v1::LeaseResponse& lease) const {
    return fs::path(o_.work_dir) / "inputs" / lease.case_id();
  }
  Attempt RunFlume(const v1::LeaseResponse& lease, const fs::path& dir);
  Attempt RunSceneCase(const v1::LeaseResponse& lease, const fs::path& dir);
  Result<scene::RunSummary> RunScene(const v1::LeaseResponse& lease, const fs::path& dir,
                                     Attempt* a);
  // The progress callback of both kinds of case: stage caps in s of simulated time.
  void OnProgress(const scene::RunProgress& p, double settle_cap, double total_cap,
                  Clock::time_point started);
  void EndAttempt(const v1::LeaseResponse& lease, const std::string& reason, bool permanent,
                  bool handback);
  void Deliver(const v1::LeaseResponse& lease, const v1::DepositResult& result,
               const std::string& done, const fs::path& dir, double wall_s);
  bool DropFinished(const std::vector<std::string>& held);  // false: ask again soon
  void Heartbeat(const v1::LeaseResponse& lease);
  grpc::Status Upload(const v1::LeaseResponse& lease, const fs::path& dir);

  AgentOptions o_;
  std::unique_ptr<v1::WorkerService::Stub> stub_;
  std::string id_;

  // Shared between the case and its heartbeat.
  std::mutex mu_;
  std::condition_variable cv_;
  v1::Progress progress_;
  bool case_done_ = false;
  std::atomic<bool> cancel_{false}, lost_{false};
};

grpc::Status Agent::WithRetry(const std::function<grpc::Status()>& call, const char* what) {
  double backoff = 0.5;
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  while (true) {
    grpc::Status s = call();
    if (s.ok() || !Retryable(s)) return s;
    if (Stopping() && Clock::now() > give_up) return s;
    spdlog::warn("{}: {} ({}); retrying in {:.1f} s", what, s.error_message(),
                 static_cast<int>(s.error_code()), backoff);
    Backoff(&backoff);
  }
}

void Agent::Heartbeat(const v1::LeaseResponse& lease) {
  double backoff = 0.5;
  std::unique_lock<std::mutex> lock(mu_);
  while (!case_done_ && !lost_) {
    lock.unlock();
    grpc::ClientContext ctx;
    if (!o_.token.empty()) ctx.AddMetadata("authorization", "Bearer " + o_.token);
    auto stream = stub_->StreamProgress(&ctx);
    bool broken = false;
    lock.lock();
    while (!case_done_ && !lost_ && !broken) {
      v1::ProgressReport report;
      report.set_case_id(lease.case_id());
      report.set_lease_id(lease.lease_id());
      *report.mutable_progress() = progress_;
      lock.unlock();
      v1::ProgressReply reply;
      if (!stream->Write(report) || !stream->Read(&reply)) {
        broken = true;
      } else {
        backoff = 0.5;
        if (reply.cancel() && !cancel_) {
          spdlog::info("case {}: cancel requested", lease.case_id());
          cancel_ = true;
        }
        if (reply.lease_lost()) {
          spdlog::warn("case {}: lease lost (expired or re-leased); stopping the case",
                       lease.case_id());
          lost_ = true;
        }
      }
      lock.lock();
      if (!broken) cv_.wait_for(lock, std::chrono::seconds(1), [&] { return case_done_; });
    }
    // The closing report (with the latest progress), so that demd can tell this end from a
    // stream cut by a message that did not parse.
    if (!broken) {
      v1::ProgressReport report;
      report.set_case_id(lease.case_id());
      report.set_lease_id(lease.lease_id());
      *report.mutable_progress() = progress_;
      report.set_last(true);
      lock.unlock();
      v1::ProgressReply reply;
      if (stream->Write(report)) stream->Read(&reply);
    } else {
      lock.unlock();
    }
    stream->WritesDone();
    const grpc::Status s = stream->Finish();
    if (broken) {
      spdlog::warn("case {}: progress stream to {} broke ({}); reconnecting in {:.1f} s",
                   lease.case_id(), o_.server, s.ok() ? "closed" : s.error_message(), backoff);
      Backoff(&backoff);
    }
    lock.lock();
  }
}

grpc::Status Agent::Upload(const v1::LeaseResponse& lease, const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;  // (the throwing iterator would end the worker: this runs outside
                       // RunCaseCatching)
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec)) files.push_back(it->path());
  if (ec) return {grpc::StatusCode::ABORTED, "upload: cannot list " + dir.string() + ": " +
                                                 ec.message()};
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const std::string name = fs::relative(f, dir).string();
    int lost = 0;  // uploads that did not arrive whole
    grpc::Status s = WithRetry(
        [&]() -> grpc::Status {
          // Size and digest first (each attempt: the file is read again), announced in the
          // first chunk, so that demd refuses an upload that did not arrive whole; its reply
          // is checked against them too.
          const Result<FileDigest> digest = DigestFile(f.string());
          if (!digest.ok())
            return {grpc::StatusCode::ABORTED, "upload: " + digest.status().message()};
          grpc::ClientContext ctx;
          Context(&ctx, 600);
          v1::UploadReply reply;
          auto writer = stub_->UploadArtifact(&ctx, &reply);
          std::ifstream in(f, std::ios::binary);
          std::string buf(kChunkBytes, '\0');
          bool first = true;
          do {
            in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
            v1::UploadChunk chunk;
            if (first) {
              chunk.set_case_id(lease.case_id());
              chunk.set_lease_id(lease.lease_id());
              chunk.set_name(name);
              chunk.set_total_bytes(digest->size);
              chunk.set_sha256(digest->sha256);
            }
            first = false;
            chunk.set_data(buf.data(), static_cast<size_t>(in.gcount()));
            if (!writer->Write(chunk)) break;
          } while (in);
          writer->WritesDone();
          grpc::Status st = writer->Finish();
          if (st.ok() && (reply.size_bytes() != digest->size || reply.sha256() != digest->sha256))
            st = {grpc::StatusCode::DATA_LOSS,
                  name + ": demd stored " + std::to_string(reply.size_bytes()) + " bytes, SHA-256 " +
                      reply.sha256() + "; sent " + std::to_string(digest->size) + ", " +
                      digest->sha256};
          // A few tries, then the case goes back to the queue (Aborted is not retried here).
          if (st.error_code() == grpc::StatusCode::DATA_LOSS && ++lost >= kMaxLostUploads)
            st = {grpc::StatusCode::ABORTED, st.error_message() + " (" +
                                                 std::to_string(lost) + " uploads lost; giving up)"};
          return st;
        },
        "upload");
    if (!s.ok()) return s;
  }
  spdlog::info("case {}: uploaded {} files", lease.case_id(), files.size());
  return grpc::Status::OK;
}

// The case's folder: one per case (not per attempt), so that a resume point left by an earlier
// attempt on this worker is carried on from; anything else in it is removed.
fs::path Agent::CaseFolder(const v1::LeaseResponse& lease) const {
  const fs::path dir = fs::path(o_.work_dir) / lease.case_id();
  if (Result<scene::ResumePointInfo> point = scene::ReadResumePoint(dir.string());
      point.ok() && point->exists) {
    spdlog::info("case {}: {} holds a resume point at step {} ({})", lease.case_id(),
                 dir.string(), point->step, Name(point->stage));
  } else {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  return dir;
}

// What the runner calls when it ignores the case's resume point (made under another key:
// another engine build, or other parameters) and starts afresh: say so.
std::function<void(long)> SayPointIgnored(const std::string& case_id) {
  return [case_id](long step) {
    spdlog::warn("case {}: the resume point at step {} was made by another engine build or "
                 "for other parameters; starting afresh", case_id, step);
  };
}

void Agent::OnProgress(const scene::RunProgress& p, double settle_cap, double total_cap,
                       Clock::time_point started) {
  const bool run = p.stage == Phase::kRunning;
  const double done = run ? settle_cap + p.time : p.time;
  std::lock_guard<std::mutex> lock(mu_);
  progress_.set_phase(Name(p.stage));
  progress_.set_phase_cap_s(p.cap);
  progress_.set_step(p.step);
  progress_.set_sim_time_s(p.time);
  progress_.set_wall_time_s(std::chrono::duration<double>(Clock::now() - started).count());
  progress_.set_kinetic_energy_j(p.kinetic_energy);
  progress_.set_percent(total_cap > 0 ? std::min(100.0, 100.0 * done / total_cap) : 0.0);
  progress_.set_eta_s(p.sim_per_wall > 0 ? (total_cap - done) / p.sim_per_wall : -1);
}

// Runs the flume case in `dir`, keeping progress_ up to date for the heartbeat.
Attempt Agent::RunFlume(const v1::LeaseResponse& lease, const fs::path& dir) {
  Attempt a;
  // A case this build cannot read (an override of a newer release) fails for good, saying why.
  const Result<scenario::CaseSpec> read = CaseFromProto(lease.spec(), "spec.");
  if (!read.ok()) {
    a.status = read.status();
    return a;
  }
  const scenario::CaseSpec& spec = *read;
  Result<scenario::FlumeParams> params = spec.Params();
  const double total_cap =
      params.ok() ? params->settle_max_time_s + params->max_run_time_s : 1.0;
  const double settle_cap = params.ok() ? params->settle_max_time_s : 0.0;
  const auto started = Clock::now();
  scenario::CaseRunOptions ro;
  ro.out_dir = dir.string();
  ro.threads = o_.threads;
  ro.progress = nullptr;
  ro.cancelled = [&] { return cancel_ || lost_ || Stopping(); };
  ro.on_progress = [&](const scene::RunProgress& p) {
    OnProgress(p, settle_cap, total_cap, started);
  };
  ro.resume_interval_s = o_.resume_every_s;
  ro.resume = true;
  ro.resume_key_must_match = false;
  ro.on_point_ignored = SayPointIgnored(lease.case_id());
  ro.on_sample = [&](const analysis::CaseSample& s) {
    std::lock_guard<std::mutex> lock(mu_);
    progress_.set_mass_arrived_kg(s.arrived.fine + s.arrived.coarse);
  };
  const Result<scenario::CaseResult> r = Catching<scenario::CaseResult>(
      [&] { return scenario::RunCase(spec, ro); });
  if (!r.ok()) {
    a.status = r.status();
    return a;
  }
  a.resumed_at_step = r->resumed_at_step;
  a.interrupted = r->stop_reason == StopReason::kInterrupted;
  a.result = ToProto(spec, *r);
  // (An interrupted case has no deposit: no runout.)
  const auto runout = r->scalars.find("runout_m");
  char done[96];
  std::snprintf(done, sizeof done, "runout %.3f m (%s)",
                runout == r->scalars.end() ? std::nan("") : runout->second, Name(r->stop_reason));
  a.done = done;
  return a;
}

// Writes the scene and its files under the case's input folder, builds and runs it in `dir`.
Result<scene::RunSummary> Agent::RunScene(const v1::LeaseResponse& lease, const fs::path& dir,
                                          Attempt* a) {
  const v1::SceneSpec& sp = lease.spec().scene();
  // demd's own rules again: a forged or damaged lease must not make this worker write outside
  // its folder.
  std::vector<std::pair<std::string, int64_t>> sizes;
  for (const v1::SceneFile& f : sp.files())
    sizes.emplace_back(f.path(), static_cast<int64_t>(f.data().size()));
  Result<scene::Scene> checked =
      scene::ValidateSceneInput(sp.scene_json(), "scene.json", sizes);
  if (!checked.ok()) return checked.status();
  const fs::path in = InputFolder(lease);
  std::error_code ec;
  fs::remove_all(in, ec);
  auto write = [&](const fs::path& path, const std::string& bytes) -> Status {
    std::error_code dir_ec;
    fs::create_directories(path.parent_path(), dir_ec);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) return Status::Internal("cannot write " + path.string() + ": " + std::strerror(errno));
    return Status::Ok();
  };
  DEM_RETURN_IF_ERROR(write(in / "scene.json", sp.scene_json()));
  for (const v1::SceneFile& f : sp.files()) DEM_RETURN_IF_ERROR(write(in / f.path(), f.data()));
  // The scene as it ran, among the case's files.
  DEM_RETURN_IF_ERROR(write(dir / "scene.json", sp.scene_json()));
  Result<scene::Scene> sc = scene::ParseScene(sp.scene_json(), "scene.json", in.string() + "/");
  if (!sc.ok()) return sc.status();
  const auto started = Clock::now();
  auto cancelled = [&] { return cancel_ || lost_ || Stopping(); };
  Result<scene::BuiltScene> built =
      scene::BuildSimulation(*sc, {.threads = o_.threads}, cancelled);
  if (!built.ok()) {
    if (built.status().code() != Status::Code::kCancelled) return built.status();
    a->interrupted = true;  // stopped while building: nothing to keep
    return scene::RunSummary{};
  }
  const double settle_cap = sc->settle.enabled ? sc->settle.max_time : 0.0;
  const double run_cap = std::isfinite(sc->run.time) ? sc->run.time : sc->run.max_time;
  scene::RunnerOptions ro;
  ro.out_dir = dir.string();
  ro.progress = nullptr;
  ro.cancelled = cancelled;
  ro.on_progress = [&](const scene::RunProgress& p) {
    OnProgress(p, settle_cap, settle_cap + run_cap, started);
  };
  ro.resume_interval_s = o_.resume_every_s;
  ro.resume = true;
  ro.resume_key_must_match = false;
  ro.resume_key = scene::SceneResumeKey(sp.scene_json(), *sc, scenario::EngineVersion());
  ro.on_point_ignored = SayPointIgnored(lease.case_id());
  Result<scene::RunSummary> summary = scene::RunScene(*sc, &*built, ro);
  if (!summary.ok()) return summary.status();
  a->interrupted = summary->stop_reason == StopReason::kInterrupted;
  a->resumed_at_step = summary->resumed_at_step;
  a->result.set_stop_reason(Name(summary->stop_reason));
  if (summary->settle_reason != SettleReason::kNone)
    a->result.set_settle_reason(Name(summary->settle_reason));
  for (const scene::SceneScalar& v : scene::SceneScalars(*sc, *summary)) {
    (*a->result.mutable_scalars())[v.name] = v.value;
    (*a->result.mutable_definitions())[v.name] = v.definition;
  }
  a->result.set_engine_version(scenario::EngineVersion());
  char done[128];
  std::snprintf(done, sizeof done, "scene, %ld steps, %.4g s of run stage (%s)", summary->steps,
                summary->simulated_time, Name(summary->stop_reason));
  a->done = done;
  return summary;
}

Attempt Agent::RunSceneCase(const v1::LeaseResponse& lease, const fs::path& dir) {
  Attempt a;
  const Result<scene::RunSummary> r =
      Catching<scene::RunSummary>([&] { return RunScene(lease, dir, &a); });
  if (!r.ok()) {
    // The files by the names the user gave them, not this worker's folder for them.
    std::string m = r.status().message();
    const std::string in = InputFolder(lease).string() + "/";
    for (size_t at; (at = m.find(in)) != std::string::npos;) m.erase(at, in.size());
    a.status = r.status().WithMessage(m);
  }
  return a;
}

// Tells demd the attempt ended without a result: failed (`permanent`: the case is bad), a
// user's cancel honoured, or handed back (`handback`: this worker is stopping).
void Agent::EndAttempt(const v1::LeaseResponse& lease, const std::string& reason,
                       bool permanent, bool handback) {
  grpc::Status s = WithRetry(
      [&] {
        grpc::ClientContext ctx;
        Context(&ctx, 30);
        v1::FailRequest req;
        req.set_case_id(lease.case_id());
        req.set_lease_id(lease.lease_id());
        req.set_reason(reason);
        req.set_permanent(permanent);
        req.set_handback(handback);
        v1::FailReply reply;
        return stub_->Fail(&ctx, req, &reply);
      },
      "fail");
  if (!s.ok())
    spdlog::warn("case {}: could not report the failure: {}", lease.case_id(), s.error_message());
}

// Uploads the files and completes the case with its result; a failed delivery ends the attempt.
void Agent::Deliver(const v1::LeaseResponse& lease, const v1::DepositResult& result,
                    const std::string& done, const fs::path& dir, double wall_s) {
  grpc::Status s = Upload(lease, dir);
  if (s.ok()) {
    s = WithRetry(
        [&] {
          grpc::ClientContext ctx;
          Context(&ctx, 60);
          v1::CompleteRequest req;
          req.set_case_id(lease.case_id());
          req.set_lease_id(lease.lease_id());
          *req.mutable_result() = result;
          v1::CompleteReply reply;
          return stub_->Complete(&ctx, req, &reply);
        },
        "complete");
  }
  if (s.ok()) {
    spdlog::info("case {} done in {:.1f} s: {}", lease.case_id(), wall_s, done);
  } else if (s.error_code() == grpc::StatusCode::FAILED_PRECONDITION) {
    spdlog::warn("case {}: {}; result dropped", lease.case_id(), s.error_message());
  } else {
    spdlog::error("case {}: could not deliver the result: {}", lease.case_id(),
                  s.error_message());
    EndAttempt(lease, "could not deliver the result: " + s.error_message(), false, false);
  }
}

void Agent::RunLeased(const v1::LeaseResponse& lease) {
  const bool is_scene = lease.spec().has_scene();
  if (is_scene) {
    const v1::SceneSpec& sp = lease.spec().scene();
    std::string values;
    for (const auto& [field, value] : sp.values())
      values += (values.empty() ? ", " : " ") + field + "=" + value.substr(0, 40);
    spdlog::info("case {} (attempt {}): scene \"{}\", {} attached files{}", lease.case_id(),
                 lease.attempt(), sp.name().substr(0, 80), sp.files_size(), values);
  } else {
    const v1::CaseSpec& spec = lease.spec();
    spdlog::info("case {} (attempt {}): slope {} deg, stone {} %, replicate {}, preset {}",
                 lease.case_id(), lease.attempt(), spec.slope_deg(), spec.stone_pct(),
                 spec.replicate(), spec.preset().empty() ? "(default)" : spec.preset());
  }
  const fs::path dir = CaseFolder(lease);
  {
    std::lock_guard<std::mutex> lock(mu_);
    progress_ = v1::Progress();
    progress_.set_phase(Name(Phase::kStarting));
    case_done_ = false;
  }
  cancel_ = false;
  lost_ = false;
  std::thread heartbeat([&] { Heartbeat(lease); });

  const auto started = Clock::now();
  const Attempt r = is_scene ? RunSceneCase(lease, dir) : RunFlume(lease, dir);
  if (r.status.ok() && r.resumed_at_step >= 0)
    spdlog::info("case {}: carried on from the resume point at step {}", lease.case_id(),
                 r.resumed_at_step);
  {
    std::lock_guard<std::mutex> lock(mu_);
    progress_.set_phase(Name(Phase::kUploading));
    progress_.set_wall_time_s(std::chrono::duration<double>(Clock::now() - started).count());
  }
  // Stopped part way: by the user (cancel_), because this worker is stopping (a hand-back),
  // or because the lease was lost while it ran.
  const bool interrupted = r.status.ok() && r.interrupted;
  auto stop_heartbeat = [&] {
    {
      std::lock_guard<std::mutex> lock(mu_);
      case_done_ = true;
    }
    cv_.notify_all();
    if (heartbeat.joinable()) heartbeat.join();
  };
  // Whether the lease was lost while the case ran, read before this worker gives the lease
  // up itself: a progress report in flight while demd takes a hand-back is answered "lease
  // lost", and read after it that answer had this worker delete the resume point it had just
  // handed back with (seen at a SIGTERM of demd: one of two local workers lost its case's
  // 10 minutes). The heartbeat is stopped before the lease is given up, for the same reason;
  // a delivery keeps it going, since the upload must hold the lease.
  const bool lost = lost_;
  if (lost) {
    // Another worker owns the case now; nothing of ours may count.
  } else if (!r.status.ok()) {
    stop_heartbeat();
    spdlog::error("case {} failed: {}", lease.case_id(), r.status.message());
    EndAttempt(lease, r.status.message(), r.status.code() == Status::Code::kInvalidArgument,
               false);
  } else if (interrupted && cancel_) {
    stop_heartbeat();
    spdlog::info("case {}: stopped on request", lease.case_id());
    EndAttempt(lease, "cancelled", false, false);
  } else if (interrupted) {
    stop_heartbeat();
    spdlog::info("case {}: handing it back (worker stopping)", lease.case_id());
    EndAttempt(lease, "worker " + id_ + " stopped; handed back", false, /*handback=*/true);
  } else {
    Deliver(lease, r.result, r.done, dir,
            std::chrono::duration<double>(Clock::now() - started).count());
  }
  stop_heartbeat();
  // Interrupted but not cancelled (handed back while stopping, or its lease lost while it
  // ran): keep the resume point, for when this worker leases the case again (demd hands a
  // worker the queued cases it can resume first); DropFinished deletes the folder once the
  // case has finished elsewhere. (A scene's inputs are written afresh at every lease.)
  const bool keep_point = interrupted && !cancel_;
  std::error_code ec;
  if (!keep_point || o_.resume_every_s <= 0) fs::remove_all(dir, ec);
  fs::remove_all(InputFolder(lease), ec);
}

// A case folder left by a crash or a hand-back whose case then finished elsewhere (another
// worker ran it, or it was cancelled) would never be carried on and can hold hundreds of MB
// (resume point, snapshots): delete it. An older demd without FinishedCases answers
// UNIMPLEMENTED: keep everything.
bool Agent::DropFinished(const std::vector<std::string>& held) {
  if (held.empty()) return true;
  grpc::ClientContext ctx;
  Context(&ctx, 30);
  v1::FinishedCasesRequest req;
  for (const std::string& c : held) req.add_case_ids(c);
  v1::FinishedCasesReply reply;
  const grpc::Status s = stub_->FinishedCases(&ctx, req, &reply);
  if (s.error_code() == grpc::StatusCode::UNIMPLEMENTED) return true;
  if (!s.ok()) {
    spdlog::warn("could not ask demd which case folders are finished: {}", s.error_message());
    return false;
  }
  // Only folders this worker asked about: never a name the reply made up.
  const std::set<std::string> asked(held.begin(), held.end());
  for (const std::string& c : reply.case_ids()) {
    if (asked.count(c) == 0) continue;
    const fs::path dir = fs::path(o_.work_dir) / c;
    std::error_code ec;
    uintmax_t bytes = 0;
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      std::error_code size_ec;
      const uintmax_t size = it->is_regular_file(size_ec) ? it->file_size(size_ec) : 0;
      if (!size_ec) bytes += size;
    }
    ec.clear();
    const uintmax_t removed = fs::remove_all(dir, ec);
    if (ec)
      spdlog::warn("case {} is finished; could not remove its folder {}: {}", c, dir.string(),
                   ec.message());
    else if (removed > 0)
      spdlog::info("case {} is finished; removed its folder {} ({:.1f} MB)", c, dir.string(),
                   bytes / 1e6);
  }
  return true;
}

int Agent::Run() {
  id_ = o_.worker_id;
  if (id_.empty()) {
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    // host:pid is not unique for containers on the host's network (each worker is pid 1 of
    // its own namespace there): a random suffix makes it so.
    std::random_device rd;
    char suffix[8];
    std::snprintf(suffix, sizeof suffix, "%04x", rd() & 0xffff);
    id_ = std::string(host) + ":" + std::to_string(getpid()) + "-" + suffix;
  }
  std::string error;
  std::shared_ptr<grpc::ChannelCredentials> creds = v1::ClientCredentials(o_.tls_ca, &error);
  if (creds == nullptr) {
    spdlog::error("{}", error);
    return 2;
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(48 << 20);  // a scene case's lease holds up to 33 MiB
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
  stub_ = v1::WorkerService::NewStub(grpc::CreateCustomChannel(o_.server, creds, args));
  spdlog::info("worker {} serving demd at {} ({} threads per case)", id_, o_.server, o_.threads);

  int done = 0;
  double backoff = 0.5;
  bool warned = false;
  Clock::time_point next_check = Clock::now();  // of the folders of finished cases
  while (!Stopping() && (o_.max_cases == 0 || done < o_.max_cases)) {
    if (Clock::now() >= next_check) {
      const bool asked = DropFinished(CaseFolders(o_.work_dir, kMaxResumable, /*resumable=*/false));
      next_check = Clock::now() + std::chrono::seconds(asked ? kFinishedCheckS : kFinishedRetryS);
    }
    grpc::ClientContext ctx;
    Context(&ctx, kLeaseWaitS + 10);
    v1::LeaseRequest req;
    req.set_worker_id(id_);
    req.set_wait_s(kLeaseWaitS);
    // Cases this worker can carry on from a resume point go first (demd picks the oldest
    // queued one of them).
    for (const std::string& c : CaseFolders(o_.work_dir, kMaxResumable, /*resumable=*/true))
      req.add_resumable_case_ids(c);
    v1::LeaseResponse lease;
    const grpc::Status s = stub_->Lease(&ctx, req, &lease);
    if (s.ok() && !CanonicalCaseId(lease.case_id())) {
      // The id names this worker's folder for the case, which it empties: "/" or "../.."
      // from a forged or broken demd must not reach the file system.
      spdlog::error("demd at {} leased a case with the id \"{}\", not of the form c-N; not "
                    "running it", o_.server, lease.case_id().substr(0, 64));
      Backoff(&backoff);
    } else if (s.ok()) {
      backoff = 0.5;
      warned = false;
      RunLeased(lease);
      ++done;
    } else if (s.error_code() == grpc::StatusCode::NOT_FOUND) {
      backoff = 0.5;
      warned = false;
    } else if (AuthError(s)) {
      spdlog::error("demd at {} refused this worker: {} (set DEM_WORKER_TOKEN to a worker token)",
                    o_.server, s.error_message());
      return 2;
    } else if (Retryable(s)) {
      if (!warned) spdlog::warn("demd at {} unreachable ({}); retrying with backoff", o_.server,
                                s.error_message());
      warned = true;
      Backoff(&backoff);
    } else {
      spdlog::error("lease: {}", s.error_message());
      Backoff(&backoff);
    }
  }
  spdlog::info("worker {} stopping after {} cases", id_, done);
  return 0;
}

}  // namespace

int RunAgent(const AgentOptions& o) { return Agent(o).Run(); }

}  // namespace dem::serve
