// A gtest fixture for the service tests: a MotionDbService over a store in
// a temporary folder, served on a loopback port, with a stub connected.
#ifndef MOTIONDB_SERVER_SERVICE_TEST_FIXTURE_H_
#define MOTIONDB_SERVER_SERVICE_TEST_FIXTURE_H_

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"
#include "server/service.h"
#include "tests/test_util.h"

namespace motiondb {

class ServiceFixture : public ::testing::Test {
 protected:
  // Call in SetUp: the store first (tests may fill it), then the server.
  void OpenStore(const std::string& dir_prefix) {
    dir_ = testing_util::MakeTempDir(dir_prefix);
    ASSERT_TRUE(MotionStore::Open(dir_ + "/db.sqlite", &store_).ok());
  }

  void StartServer() {
    ServiceOptions options;
    options.fit_workers = 1;
    service_ = std::make_unique<MotionDbService>(store_.get(), options);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::MotionDb::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                                      grpc::InsecureChannelCredentials()));
  }

  void TearDown() override {
    stub_.reset();
    if (server_ != nullptr) server_->Shutdown(std::chrono::system_clock::now());
    server_.reset();
    service_.reset();
    store_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::string dir_;
  std::unique_ptr<MotionStore> store_;
  std::unique_ptr<MotionDbService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
};

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_SERVICE_TEST_FIXTURE_H_
