// WorkerService handlers (proto/dem/v1/worker_service.proto): leases, progress, artifacts,
// completion. Every call about a case quotes its lease id; one that no longer holds the case
// gets FAILED_PRECONDITION ("lease lost") and changes nothing, so a case that was re-leased
// after a worker vanished completes exactly once.
#ifndef DEMSVC_SERVER_WORKER_SERVICE_H_
#define DEMSVC_SERVER_WORKER_SERVICE_H_

#include "dem/v1/worker_service.grpc.pb.h"
#include "server/backend.h"

namespace dem::server {

class WorkerServiceImpl final : public v1::WorkerService::Service {
 public:
  explicit WorkerServiceImpl(Backend* b) : b_(b) {}

  grpc::Status Lease(grpc::ServerContext* ctx, const v1::LeaseRequest* req,
                     v1::LeaseResponse* resp) override;
  grpc::Status StreamProgress(
      grpc::ServerContext* ctx,
      grpc::ServerReaderWriter<v1::ProgressReply, v1::ProgressReport>* stream) override;
  grpc::Status UploadArtifact(grpc::ServerContext* ctx, grpc::ServerReader<v1::UploadChunk>* reader,
                              v1::UploadReply* resp) override {
    return Upload(*ctx, reader, resp);
  }
  // UploadArtifact over any reader of chunks (tests/fuzz/fuzz_upload.cc feeds it its own).
  grpc::Status Upload(const grpc::ServerContext& ctx,
                      grpc::ServerReaderInterface<v1::UploadChunk>* reader,
                      v1::UploadReply* resp);
  grpc::Status Complete(grpc::ServerContext* ctx, const v1::CompleteRequest* req,
                        v1::CompleteReply* resp) override;
  grpc::Status Fail(grpc::ServerContext* ctx, const v1::FailRequest* req,
                    v1::FailReply* resp) override;
  grpc::Status FinishedCases(grpc::ServerContext* ctx, const v1::FinishedCasesRequest* req,
                             v1::FinishedCasesReply* resp) override;

 private:
  Status AttachSweepFiles(const CaseRecord& c, v1::CaseSpec* spec);
  Backend* b_;
};

}  // namespace dem::server

#endif  // DEMSVC_SERVER_WORKER_SERVICE_H_
