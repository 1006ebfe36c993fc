// The Generate RPC over a real server: a working stream, sequences, and a
// clear status for every bad request.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include "core/base/motion.h"
#include "core/model/generator.h"
#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"
#include "server/service.h"
#include "server/service_test_fixture.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

constexpr double kFps = 60.0;

// A head and two feet (y up) moving along x with a cycle of `hz`.
Motion Body(const std::string& name, double hz, double speed, int frames,
            std::vector<std::string> names = {"head", "lfoot", "rfoot"}) {
  Motion m;
  m.name = name;
  m.fps = kFps;
  m.point_names = names;
  m.point_parts = {0, 4, 5};
  m.positions.resize(frames, 9);
  for (int f = 0; f < frames; ++f) {
    const double t = f / kFps, w = 2 * M_PI * hz;
    for (int k = 0; k < 3; ++k) {
      const double side = k == 0 ? 0.0 : (k == 1 ? 1.0 : -1.0);
      m.positions(f, 3 * k + 0) = speed * t + side * 180 * std::sin(w * t);
      m.positions(f, 3 * k + 1) = k == 0 ? 1700 : 80 + 50 * (1 + std::cos(2 * w * t + side));
      m.positions(f, 3 * k + 2) = side * 120 + 20 * std::cos(w * t);
    }
  }
  return m;
}

class GenerateTest : public ServiceFixture {
 protected:
  void SetUp() override {
    OpenStore("motiondb-generate-test");
    Put(Body("walk", 1.0, 1200, 300), {});
    Put(Body("hop", 1.6, 300, 300), {150});
    Put(Body("robot", 1.0, 0, 300, {"x", "y", "z"}), {});
    StartServer();
  }

  void Put(const Motion& m, std::vector<int> cuts,
           CenterKind centers = CenterKind::kHarmonic) {
    IngestOptions o;
    o.fit.satellites = 25;
    o.fit.cuts = cuts;
    o.fit.centers = centers;
    IngestResult result;
    const Status st = store_->Ingest(m, "hash-" + m.name, o, &result);
    ASSERT_TRUE(st.ok()) << st.ToString();
  }

  grpc::Status Generate(const v1::GenerateRequest& req, std::vector<v1::ReconstructChunk>* chunks) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    auto reader = stub_->Generate(&ctx, req);
    v1::ReconstructChunk chunk;
    while (reader->Read(&chunk)) chunks->push_back(chunk);
    return reader->Finish();
  }

  static v1::GenerateRequest Request(const std::string& motion) {
    v1::GenerateRequest req;
    req.add_parts()->set_motion(motion);
    return req;
  }
};

TEST_F(GenerateTest, StreamsTheRequestedLengthAtTheTempo) {
  v1::GenerateRequest req = Request("walk");
  req.set_tempo(1.5);
  req.set_seconds(12.0);
  req.set_frames_per_chunk(100);
  std::vector<v1::ReconstructChunk> chunks;
  grpc::Status st = Generate(req, &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(chunks.empty());
  const v1::ReconstructChunk& first = chunks[0];
  EXPECT_EQ(first.total_frames(), 720);
  EXPECT_EQ(first.fps(), kFps);
  ASSERT_EQ(first.point_names_size(), 3);
  ASSERT_EQ(first.generated_size(), 1);
  const v1::GeneratedPart& part = first.generated(0);
  EXPECT_EQ(part.motion(), "walk");
  EXPECT_EQ(part.segment(), -1);
  ASSERT_GT(part.frequencies_hz_size(), 0);
  for (int i = 0; i < part.frequencies_hz_size(); ++i)
    EXPECT_DOUBLE_EQ(part.frequencies_hz(i), 1.5 * part.stored_frequencies_hz(i));
  EXPECT_EQ(part.end_frame(), 720);
  int frames = 0;
  double last_head_x = 0.0;
  for (const v1::ReconstructChunk& c : chunks) {
    EXPECT_EQ(c.first_frame(), frames);
    ASSERT_EQ(c.positions_size() % 9, 0);
    for (double v : c.positions()) ASSERT_TRUE(std::isfinite(v));
    frames += c.positions_size() / 9;
    last_head_x = c.positions(c.positions_size() - 9);
  }
  EXPECT_EQ(frames, 720);
  // 12 s at 1.5 x 1200 mm/s, carried past the 5 s recording.
  EXPECT_NEAR(last_head_x - chunks[0].positions(0), 12.0 * 1800, 1500);

  // Unset seconds: the recorded duration / tempo.
  req.clear_seconds();
  chunks.clear();
  ASSERT_TRUE(Generate(req, &chunks).ok());
  EXPECT_EQ(chunks[0].total_frames(), 200);
}

TEST_F(GenerateTest, NonlinearStoredCentersGenerateWithNonlinearCenters) {
  Put(Body("walk_nl", 1.0, 1200, 300), {}, CenterKind::kPendulum);
  std::vector<v1::ReconstructChunk> harmonic, nonlinear;
  v1::GenerateRequest req = Request("walk");
  req.set_tempo(1.5);
  req.set_seconds(4.0);
  ASSERT_TRUE(Generate(req, &harmonic).ok());
  req.mutable_parts(0)->set_motion("walk_nl");
  grpc::Status st = Generate(req, &nonlinear);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(nonlinear[0].total_frames(), harmonic[0].total_frames());
  ASSERT_EQ(nonlinear[0].generated(0).frequencies_hz_size(), 1);
  EXPECT_DOUBLE_EQ(nonlinear[0].generated(0).frequencies_hz(0),
                   1.5 * nonlinear[0].generated(0).stored_frequencies_hz(0));
  // Same recording, other centers: another network, other positions.
  double most = 0.0;
  for (int i = 0; i < harmonic[0].positions_size(); ++i)
    most = std::max(most, std::abs(harmonic[0].positions(i) - nonlinear[0].positions(i)));
  EXPECT_GT(most, 0.0);
  for (double v : nonlinear[0].positions()) ASSERT_TRUE(std::isfinite(v));
}

TEST_F(GenerateTest, SequenceOfMotionsAndSegments) {
  v1::GenerateRequest req = Request("walk");
  v1::GeneratePart* next = req.add_parts();
  next->set_motion("hop");
  next->set_segment(1);
  next->set_has_segment(true);
  req.set_seconds(8.0);
  req.set_transition_s(0.5);
  std::vector<v1::ReconstructChunk> chunks;
  grpc::Status st = Generate(req, &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(chunks[0].generated_size(), 2);
  const v1::GeneratedPart& a = chunks[0].generated(0);
  const v1::GeneratedPart& b = chunks[0].generated(1);
  EXPECT_EQ(b.segment(), 1);
  EXPECT_EQ(a.end_frame(), b.first_frame());
  EXPECT_EQ(b.end_frame(), 480);
  EXPECT_EQ(a.switch_end() - a.switch_start(), 30);
  // walk (5 s) and hop's segment 1 (2.5 s) share 8 s in proportion.
  EXPECT_EQ(a.end_frame(), 320);
}

TEST_F(GenerateTest, BadRequestsHaveClearCodes) {
  struct Case {
    v1::GenerateRequest req;
    grpc::StatusCode code;
    std::string names;
  };
  std::vector<Case> cases;
  auto add = [&](v1::GenerateRequest req, grpc::StatusCode code, const std::string& names) {
    cases.push_back({std::move(req), code, names});
  };
  const grpc::StatusCode kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
  for (double tempo : {0.0, -1.0, 4.5}) {
    v1::GenerateRequest r = Request("walk");
    r.set_tempo(tempo);
    add(r, kInvalid, "tempo");
  }
  for (double seconds : {0.0, -3.0, kMaxGenerateSeconds + 1}) {
    v1::GenerateRequest r = Request("walk");
    r.set_seconds(seconds);
    add(r, kInvalid, "seconds");
  }
  v1::GenerateRequest r = Request("walk");
  r.set_tempo(0.005);  // unset seconds: 5 s / 0.005 = 1000 s
  add(r, kInvalid, "seconds");
  r = Request("walk");
  r.set_transition_s(0.0);
  add(r, kInvalid, "transition_s");
  r = Request("walk");
  r.add_parts()->set_motion("hop");
  r.set_transition_s(6.0);  // longer than either part's 5 s share
  add(r, kInvalid, "transition");
  add(Request("nope"), grpc::StatusCode::NOT_FOUND, "nope");
  r = Request("hop");
  r.mutable_parts(0)->set_segment(7);
  r.mutable_parts(0)->set_has_segment(true);
  add(r, grpc::StatusCode::NOT_FOUND, "segment 7");
  r = Request("walk");
  r.add_parts()->set_motion("robot");
  add(r, kInvalid, "share no point names");
  add(v1::GenerateRequest(), kInvalid, "parts");
  r = Request("");
  add(r, kInvalid, "motion");
  for (const Case& c : cases) {
    std::vector<v1::ReconstructChunk> chunks;
    const grpc::Status st = Generate(c.req, &chunks);
    EXPECT_EQ(st.error_code(), c.code) << c.req.ShortDebugString() << ": " << st.error_message();
    EXPECT_NE(st.error_message().find(c.names), std::string::npos)
        << c.req.ShortDebugString() << ": " << st.error_message();
    EXPECT_TRUE(chunks.empty());
  }
}

}  // namespace
}  // namespace motiondb
