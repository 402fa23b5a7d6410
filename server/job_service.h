// JobService handlers (proto/dem/v1/job_service.proto): each one checks the token, validates
// the request, calls the store and converts the answer. Stateless apart from the Backend.
#ifndef DEMSVC_SERVER_JOB_SERVICE_H_
#define DEMSVC_SERVER_JOB_SERVICE_H_

#include "dem/v1/job_service.grpc.pb.h"
#include "server/backend.h"

namespace dem::server {

class JobServiceImpl final : public v1::JobService::Service {
 public:
  explicit JobServiceImpl(Backend* b) : b_(b) {}

  grpc::Status SubmitCase(grpc::ServerContext* ctx, const v1::SubmitCaseRequest* req,
                          v1::SubmitCaseResponse* resp) override;
  grpc::Status SubmitScene(grpc::ServerContext* ctx, const v1::SubmitSceneRequest* req,
                           v1::SubmitCaseResponse* resp) override;
  grpc::Status SubmitSweep(grpc::ServerContext* ctx, const v1::SubmitSweepRequest* req,
                           v1::SubmitSweepResponse* resp) override;
  grpc::Status GetCase(grpc::ServerContext* ctx, const v1::GetCaseRequest* req,
                       v1::Case* resp) override;
  grpc::Status GetSweep(grpc::ServerContext* ctx, const v1::GetSweepRequest* req,
                        v1::Sweep* resp) override;
  grpc::Status ListCases(grpc::ServerContext* ctx, const v1::ListCasesRequest* req,
                         v1::ListCasesResponse* resp) override;
  grpc::Status ListSweeps(grpc::ServerContext* ctx, const v1::ListSweepsRequest* req,
                          v1::ListSweepsResponse* resp) override;
  grpc::Status Watch(grpc::ServerContext* ctx, const v1::WatchRequest* req,
                     grpc::ServerWriter<v1::WatchEvent>* writer) override;
  grpc::Status GetCaseResult(grpc::ServerContext* ctx, const v1::GetCaseResultRequest* req,
                             v1::CaseResult* resp) override;
  grpc::Status GetSweepStats(grpc::ServerContext* ctx, const v1::GetSweepStatsRequest* req,
                             v1::SweepStats* resp) override;
  grpc::Status Cancel(grpc::ServerContext* ctx, const v1::CancelRequest* req,
                      v1::CancelResponse* resp) override;
  grpc::Status GetProgressHistory(grpc::ServerContext* ctx,
                                  const v1::GetProgressHistoryRequest* req,
                                  v1::ProgressHistory* resp) override;
  grpc::Status DownloadArtifact(grpc::ServerContext* ctx, const v1::DownloadArtifactRequest* req,
                                grpc::ServerWriter<v1::ArtifactChunk>* writer) override;

 private:
  Backend* b_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_JOB_SERVICE_H_
