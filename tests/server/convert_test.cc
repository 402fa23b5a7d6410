// Stored rows to API messages: fields this demd does not know are dropped on the way out too,
// for rows stored before they were dropped at submission (issue 18.5: a padded sweep grew the
// database by 213 MB and broke every listing).
#include "server/convert.h"

#include <gtest/gtest.h>

#include <string>

#include "dem/v1/case.pb.h"

namespace dem::server {
namespace {

// A length-delimited field 999 of n bytes: what an old row padded by a client holds.
std::string UnknownField(size_t n) {
  std::string s;
  s += static_cast<char>(((999 << 3 | 2) & 0x7f) | 0x80);
  s += static_cast<char>((999 << 3 | 2) >> 7);
  size_t v = n;
  while (v >= 0x80) {
    s += static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  s += static_cast<char>(v);
  return s + std::string(n, 'p');
}

TEST(ConvertTest, StoredRowsLoseUnknownFieldsOnTheWayOut) {
  v1::CaseSpec spec;
  spec.set_slope_deg(45);
  spec.set_stone_pct(30);
  spec.set_preset("tiny");
  CaseRecord rec;
  rec.id = 7;
  rec.spec = spec.SerializeAsString() + UnknownField(1 << 20);
  v1::Progress progress;
  progress.set_percent(50);
  rec.progress = progress.SerializeAsString() + UnknownField(1000);
  {  // the padding is really there, and parses as unknown
    v1::CaseSpec raw;
    ASSERT_TRUE(raw.ParseFromString(rec.spec));
    ASSERT_GT(raw.ByteSizeLong(), 1u << 20);
  }
  const v1::Case c = ToProto(rec);
  EXPECT_EQ(c.spec().slope_deg(), 45);
  EXPECT_EQ(c.spec().preset(), "tiny");
  EXPECT_LT(c.ByteSizeLong(), 200u);
  EXPECT_DOUBLE_EQ(c.progress().percent(), 50);

  SweepRecord s;
  s.id = 3;
  v1::SweepSpec sweep;
  sweep.set_name("old");
  s.spec = sweep.SerializeAsString() + UnknownField(1 << 16);
  EXPECT_LT(ToProto(s).ByteSizeLong(), 200u);
}

// The one conversion at the RPC edge: each code of the shared Status becomes the gRPC code of
// the same name, the message unchanged (I/O errors are INTERNAL: the client cannot act on
// them).
TEST(ConvertTest, EveryStatusCodeHasItsGrpcCode) {
  const std::pair<Status, grpc::StatusCode> cases[] = {
      {Status::Ok(), grpc::StatusCode::OK},
      {Status::InvalidArgument("m"), grpc::StatusCode::INVALID_ARGUMENT},
      {Status::NotFound("m"), grpc::StatusCode::NOT_FOUND},
      {Status::IoError("m"), grpc::StatusCode::INTERNAL},
      {Status::FailedPrecondition("m"), grpc::StatusCode::FAILED_PRECONDITION},
      {Status::Internal("m"), grpc::StatusCode::INTERNAL},
      {Status::Cancelled("m"), grpc::StatusCode::CANCELLED},
      {Status::Unauthenticated("m"), grpc::StatusCode::UNAUTHENTICATED},
      {Status::PermissionDenied("m"), grpc::StatusCode::PERMISSION_DENIED},
      {Status::Unavailable("m"), grpc::StatusCode::UNAVAILABLE},
      {Status::DataLoss("m"), grpc::StatusCode::DATA_LOSS},
      {Status::ResourceExhausted("m"), grpc::StatusCode::RESOURCE_EXHAUSTED},
      {Status::Aborted("m"), grpc::StatusCode::ABORTED},
  };
  for (const auto& [st, code] : cases) {
    const grpc::Status g = ToGrpcStatus(st);
    EXPECT_EQ(g.error_code(), code) << st.ToString();
    if (!st.ok()) {
      EXPECT_EQ(g.error_message(), "m");
      EXPECT_NE(st.ToString().find(": m"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace dem::server
