// grpc.health.v1.Health/Check through the generic stub, for tests of the
// server and the motiondb-server binary (header only: index_tests, which
// link test_util.cc, have no gRPC).
#ifndef MOTIONDB_TESTS_HEALTH_CHECK_H_
#define MOTIONDB_TESTS_HEALTH_CHECK_H_

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

namespace motiondb {
namespace testing_util {

// Checks `service` ("" = the whole server) over `channel` with a 10 s
// deadline. Returns the call's status; *serving_status is the reply's
// status field (1 SERVING, 2 NOT_SERVING), -1 without a readable reply.
inline grpc::Status CheckHealth(const std::shared_ptr<grpc::Channel>& channel,
                                const std::string& service, int* serving_status) {
  grpc::GenericStub generic(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  // HealthCheckRequest{service}: field 1, length-delimited.
  const std::string request_bytes =
      service.empty() ? "" : "\x0a" + std::string(1, static_cast<char>(service.size())) + service;
  grpc::Slice slice(request_bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::CompletionQueue cq;
  auto call = generic.PrepareUnaryCall(&ctx, "/grpc.health.v1.Health/Check", request, &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  const bool finished = cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  if (!finished) return grpc::Status(grpc::StatusCode::INTERNAL, "completion queue shut down");
  *serving_status = -1;
  std::vector<grpc::Slice> slices;
  if (!status.ok() || !response.Dump(&slices).ok()) return status;
  std::string bytes;
  for (const grpc::Slice& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  // HealthCheckResponse{status}: field 1 varint.
  if (bytes.size() == 2 && bytes[0] == '\x08') *serving_status = bytes[1];
  return status;
}

}  // namespace testing_util
}  // namespace motiondb

#endif  // MOTIONDB_TESTS_HEALTH_CHECK_H_
