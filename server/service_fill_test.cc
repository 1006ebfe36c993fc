// The Fill RPC over a real server: an upload comes back with its gaps
// filled and its recorded samples as sent, and nothing is stored.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"
#include "server/service.h"
#include "server/service_test_fixture.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

constexpr int kFrames = 240;
constexpr double kFps = 60.0;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// Three markers on a swinging limb, x, y, z in mm; "b" misses frames
// [100, 130), "c" has no sample at all.
std::vector<double> Recording() {
  std::vector<double> v;
  for (int f = 0; f < kFrames; ++f) {
    const double t = f / kFps, w = 2 * M_PI * 1.1;
    for (int p = 0; p < 3; ++p) {
      const bool missing = (p == 1 && f >= 100 && f < 130) || p == 2;
      v.push_back(missing ? kNaN : 200.0 * p + 150.0 * std::sin(w * t + p));
      v.push_back(missing ? kNaN : 900.0 + 80.0 * std::cos(w * t + 0.5 * p));
      v.push_back(missing ? kNaN : 30.0 * p + 10.0 * std::sin(2 * w * t));
    }
  }
  return v;
}

class FillTest : public ServiceFixture {
 protected:
  void SetUp() override {
    OpenStore("motiondb-fill-test");
    StartServer();
  }

  // Sends `messages` and reads every chunk back.
  grpc::Status Fill(const std::vector<v1::IngestRequest>& messages,
                    std::vector<v1::FillChunk>* chunks) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    auto stream = stub_->Fill(&ctx);
    for (const v1::IngestRequest& m : messages) stream->Write(m);
    stream->WritesDone();
    v1::FillChunk chunk;
    while (stream->Read(&chunk)) chunks->push_back(chunk);
    return stream->Finish();
  }

  static std::vector<v1::IngestRequest> FramesUpload(const std::vector<double>& values) {
    std::vector<v1::IngestRequest> messages(2);
    v1::IngestHeader* header = messages[0].mutable_header();
    header->set_name("limb");
    for (const char* name : {"a", "b", "c"}) header->mutable_frames()->add_point_names(name);
    header->mutable_frames()->set_fps(kFps);
    header->mutable_frames()->set_frames(kFrames);
    for (double v : values) {
      messages[1].mutable_frames()->add_positions(static_cast<float>(v));
    }
    return messages;
  }
};

TEST_F(FillTest, StreamsTheRecordingWithItsGapsFilled) {
  const std::vector<double> recorded = Recording();
  std::vector<v1::FillChunk> chunks;
  grpc::Status st = Fill(FramesUpload(recorded), &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(chunks.empty());
  const v1::FillChunk& first = chunks[0];
  EXPECT_EQ(first.total_frames(), kFrames);
  EXPECT_EQ(first.fps(), kFps);
  ASSERT_EQ(first.point_names_size(), 3);
  EXPECT_EQ(first.filled_samples(), 30);
  EXPECT_EQ(first.gaps(), 1);
  EXPECT_NEAR(first.longest_gap_s(), 0.5, 1e-9);
  ASSERT_EQ(first.points_without_data_size(), 1);
  EXPECT_EQ(first.points_without_data(0), "c");

  int frames = 0;
  double worst_filled_mm = 0.0;
  for (const v1::FillChunk& c : chunks) {
    EXPECT_EQ(c.first_frame(), frames);
    const int n = c.positions_size() / 9;
    ASSERT_EQ(c.filled_size(), 3 * n);
    for (int i = 0; i < n; ++i) {
      const int f = frames + i;
      for (int p = 0; p < 3; ++p) {
        const bool gap = p == 1 && f >= 100 && f < 130;
        EXPECT_EQ(c.filled(3 * i + p), gap) << "frame " << f << " point " << p;
        for (int a = 0; a < 3; ++a) {
          const double got = c.positions(9 * i + 3 * p + a);
          const double want = recorded[9 * f + 3 * p + a];
          if (p == 2) {
            EXPECT_TRUE(std::isnan(got));
          } else if (!gap) {
            EXPECT_EQ(got, static_cast<double>(static_cast<float>(want)));
          }
        }
        if (gap) {
          // The truth of the gap: the same formula without the hole.
          const double t = f / kFps, w = 2 * M_PI * 1.1;
          const double dx = c.positions(9 * i + 3) - (200.0 + 150.0 * std::sin(w * t + 1));
          worst_filled_mm = std::max(worst_filled_mm, std::abs(dx));
        }
      }
    }
    frames += n;
  }
  EXPECT_EQ(frames, kFrames);
  EXPECT_LT(worst_filled_mm, 40.0);
  StoreStats stats;
  ASSERT_TRUE(store_->Stats(&stats).ok());
  EXPECT_EQ(stats.catalog.motions, 0);  // nothing is stored
}

TEST_F(FillTest, BadUploadsAreClearErrors) {
  std::vector<v1::FillChunk> chunks;
  grpc::Status st = Fill({}, &chunks);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("header"), std::string::npos) << st.error_message();

  std::vector<double> all_missing(kFrames * 9, kNaN);
  chunks.clear();
  st = Fill(FramesUpload(all_missing), &chunks);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_TRUE(chunks.empty());

  std::vector<v1::IngestRequest> short_upload = FramesUpload(Recording());
  short_upload[1].mutable_frames()->mutable_positions()->Truncate(9 * (kFrames - 1));
  chunks.clear();
  st = Fill(short_upload, &chunks);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_TRUE(chunks.empty());
}

}  // namespace
}  // namespace motiondb
