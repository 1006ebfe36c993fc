// In-process gRPC round trips through MotionDbService over a real
// MotionStore in a temp directory.
#include "server/service.h"

#ifdef __linux__
#include <dirent.h>
#include <sched.h>
#include <sys/resource.h>
#endif

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include "core/features/features.h"
#include "core/model/fit.h"
#include "core/model/generator.h"
#include "core/base/motion.h"
#include "core/base/motion_edit.h"
#include "core/io/content_hash.h"
#include "core/io/motion_io.h"
#include "index/catalog_test_util.h"
#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"
#include "tests/health_check.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

// gmock is not linked: a plain substring check.
#define EXPECT_CONTAINS(text, sub)                                   \
  EXPECT_NE(std::string(text).find(sub), std::string::npos)          \
      << "'" << (text) << "' does not contain '" << (sub) << "'"

// --- synthetic BVH ----------------------------------------------------------

struct BvhJoint {
  const char* name;
  int parent;  // index into the table, -1 for the root
  double offset[3];
};

// A small CMU-named skeleton: every body part has joints.
const BvhJoint kSkeleton[] = {
    {"Hips", -1, {0, 0, 0}},
    {"LeftUpLeg", 0, {1.0, -0.5, 0}},    {"LeftLeg", 1, {0, -4.0, 0}},
    {"LeftFoot", 2, {0, -4.0, 0}},       {"RightUpLeg", 0, {-1.0, -0.5, 0}},
    {"RightLeg", 4, {0, -4.0, 0}},       {"RightFoot", 5, {0, -4.0, 0}},
    {"Spine", 0, {0, 2.0, 0}},           {"Neck", 7, {0, 4.0, 0}},
    {"Head", 8, {0, 1.5, 0}},            {"LeftShoulder", 7, {1.5, 3.5, 0}},
    {"LeftArm", 10, {1.5, 0, 0}},        {"LeftForeArm", 11, {3.0, 0, 0}},
    {"LeftHand", 12, {2.5, 0, 0}},       {"RightShoulder", 7, {-1.5, 3.5, 0}},
    {"RightArm", 14, {-1.5, 0, 0}},      {"RightForeArm", 15, {-3.0, 0, 0}},
    {"RightHand", 16, {-2.5, 0, 0}},
};
constexpr int kJoints = sizeof(kSkeleton) / sizeof(kSkeleton[0]);

void WriteJoint(std::ostringstream& out, int j, int depth) {
  const std::string pad(depth, '\t');
  const BvhJoint& joint = kSkeleton[j];
  out << pad << (j == 0 ? "ROOT " : "JOINT ") << joint.name << "\n" << pad << "{\n";
  out << pad << "\tOFFSET " << joint.offset[0] << " " << joint.offset[1] << " "
      << joint.offset[2] << "\n";
  if (j == 0) {
    out << pad << "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  } else {
    out << pad << "\tCHANNELS 3 Zrotation Xrotation Yrotation\n";
  }
  bool leaf = true;
  for (int c = 0; c < kJoints; ++c) {
    if (kSkeleton[c].parent == j) {
      WriteJoint(out, c, depth + 1);
      leaf = false;
    }
  }
  if (leaf) {
    out << pad << "\tEnd Site\n" << pad << "\t{\n"
        << pad << "\t\tOFFSET 0 -1 0\n" << pad << "\t}\n";
  }
  out << pad << "}\n";
}

// A periodic "walk": limbs swing at `hz` with amplitude `amp_deg`, the head
// nods at twice the rate. `frames` frames at `fps`.
std::string MakeBvh(double hz, double amp_deg, int frames, double fps = 60.0) {
  std::ostringstream out;
  out.precision(6);
  out << std::fixed;
  out << "HIERARCHY\n";
  WriteJoint(out, 0, 0);
  out << "MOTION\nFrames: " << frames << "\nFrame Time: " << 1.0 / fps << "\n";
  const double kTwoPi = 6.283185307179586;
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    const double s = std::sin(kTwoPi * hz * t);
    const double c = std::cos(kTwoPi * hz * t);
    out << 2.0 * t << " " << 0.3 * s << " 0.0 0.0 0.0 " << 5.0 * s;
    for (int j = 1; j < kJoints; ++j) {
      const std::string name = kSkeleton[j].name;
      double x = 0.0, z = 0.0;
      if (name == "LeftUpLeg" || name == "RightArm") x = amp_deg * s;
      if (name == "RightUpLeg" || name == "LeftArm") x = -amp_deg * s;
      if (name == "LeftLeg" || name == "RightLeg") x = 0.5 * amp_deg * (1 + c);
      if (name == "LeftForeArm" || name == "RightForeArm") z = 0.3 * amp_deg * (1 + s);
      if (name == "Head") x = 0.2 * amp_deg * std::sin(2 * kTwoPi * hz * t);
      if (name == "Spine") z = 0.1 * amp_deg * c;
      out << " " << z << " " << x << " 0.0";
    }
    out << "\n";
  }
  return out.str();
}

// The 1-based line of the first frame row in MakeBvh's text.
int FirstFrameLine(const std::string& bvh) {
  std::istringstream in(bvh);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind("Frame Time:", 0) == 0) return n + 1;
  }
  return -1;
}

v1::FitSettings FastFit() {
  v1::FitSettings fit;
  fit.set_satellites(25);
  return fit;
}

// A FramesHeader for `points` points named p0, p1, ... at 60 fps.
v1::IngestHeader FramesHeader(int points, int frames, const std::string& name = "clip") {
  v1::IngestHeader header;
  header.set_name(name);
  *header.mutable_fit() = FastFit();
  for (int p = 0; p < points; ++p) {
    header.mutable_frames()->add_point_names("p" + std::to_string(p));
  }
  header.mutable_frames()->set_fps(60.0);
  header.mutable_frames()->set_frames(frames);
  return header;
}

// `frames` frames of `points` points on circles (mm), frame-major.
std::vector<float> CircleFrames(int points, int frames, int first_frame = 0) {
  std::vector<float> v;
  for (int f = first_frame; f < first_frame + frames; ++f) {
    for (int p = 0; p < points; ++p) {
      const double a = 6.283185307179586 * f / 60.0 + p;
      v.push_back(static_cast<float>(100 * p + 50 * std::cos(a)));
      v.push_back(static_cast<float>(900 + 50 * std::sin(a)));
      v.push_back(static_cast<float>(20 * std::sin(2 * a)));
    }
  }
  return v;
}

// --- the in-process server --------------------------------------------------

class ServiceTest : public ::testing::Test {
 protected:
  void TearDown() override { Stop(); }

  // Without `with_store` the service is made as while its store opens
  // (store_ is open; SetStore hands it over).
  void Start(ServiceOptions options = ServiceOptions(), bool with_store = true) {
    Stop();
    dir_ = testing_util::MakeTempDir("motiondb-service-test");
    ASSERT_TRUE(MotionStore::Open(dir_ + "/db.sqlite", &store_).ok());
    if (options.fit_workers <= 0) options.fit_workers = 2;
    service_ = with_store ? std::make_unique<MotionDbService>(store_.get(), options)
                          : std::make_unique<MotionDbService>(options);
    grpc::EnableDefaultHealthCheckService(true);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service_.get());
    builder.SetMaxReceiveMessageSize(64 << 20);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(port, 0);
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials());
    stub_ = v1::MotionDb::NewStub(channel_);
  }

  void Stop() {
    stub_.reset();
    channel_.reset();
    if (server_ != nullptr) {
      server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
      server_.reset();
    }
    service_.reset();
    store_.reset();
    if (!dir_.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
      dir_.clear();
    }
  }

  // A context with the token (if any) and a generous deadline.
  std::unique_ptr<grpc::ClientContext> Context(const std::string& token = "") {
    auto ctx = std::make_unique<grpc::ClientContext>();
    if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
    ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    return ctx;
  }

  // Streams `bytes` in `chunk`-byte pieces after `header` (no header when
  // send_header is false).
  grpc::Status Upload(const v1::IngestHeader& header, const std::string& bytes,
                      size_t chunk, v1::IngestReply* reply,
                      const std::string& token = "", bool send_header = true) {
    auto ctx = Context(token);
    auto writer = stub_->Ingest(ctx.get(), reply);
    if (send_header) {
      v1::IngestRequest first;
      *first.mutable_header() = header;
      if (!writer->Write(first)) return writer->Finish();
    }
    for (size_t pos = 0; pos < bytes.size(); pos += chunk) {
      v1::IngestRequest piece;
      piece.set_chunk(bytes.substr(pos, chunk));
      if (!writer->Write(piece)) break;
    }
    writer->WritesDone();
    return writer->Finish();
  }

  // A position upload: `header` (with frames set) then one FrameChunk per
  // entry of `chunks`.
  grpc::Status UploadFrames(const v1::IngestHeader& header,
                            const std::vector<std::vector<float>>& chunks,
                            v1::IngestReply* reply) {
    auto ctx = Context();
    auto writer = stub_->Ingest(ctx.get(), reply);
    v1::IngestRequest first;
    *first.mutable_header() = header;
    if (writer->Write(first)) {
      for (const std::vector<float>& values : chunks) {
        v1::IngestRequest piece;
        piece.mutable_frames()->mutable_positions()->Add(values.begin(), values.end());
        if (!writer->Write(piece)) break;
      }
    }
    writer->WritesDone();
    return writer->Finish();
  }

  grpc::Status FindContent(const std::vector<std::string>& hashes,
                           v1::FindContentReply* reply) {
    auto ctx = Context();
    v1::FindContentRequest req;
    for (const std::string& h : hashes) req.add_content_hashes(h);
    return stub_->FindContent(ctx.get(), req, reply);
  }

  grpc::Status UploadBvh(const std::string& file_name, const std::string& bytes,
                         v1::IngestReply* reply, const v1::FitSettings& fit = FastFit(),
                         const std::string& label = "", const std::string& token = "") {
    v1::IngestHeader header;
    header.set_file_name(file_name);
    header.set_label(label);
    *header.mutable_fit() = fit;
    header.set_total_bytes(static_cast<int64_t>(bytes.size()));
    return Upload(header, bytes, 997, reply, token);
  }

  grpc::Status Query(const v1::QueryRequest& request, v1::QueryReply* reply,
                     const std::string& token = "") {
    auto ctx = Context(token);
    return stub_->Query(ctx.get(), request, reply);
  }

  // Streams a reconstruction; fills the chunks received.
  grpc::Status Reconstruct(const v1::ReconstructRequest& request,
                           std::vector<v1::ReconstructChunk>* chunks) {
    auto ctx = Context();
    auto reader = stub_->Reconstruct(ctx.get(), request);
    v1::ReconstructChunk chunk;
    while (reader->Read(&chunk)) chunks->push_back(chunk);
    return reader->Finish();
  }

  // grpc.health.v1.Health/Check for the overall server ("" service);
  // returns the status and sets *serving.
  grpc::Status HealthCheck(bool* serving) {
    int serving_status = -1;
    grpc::Status status = testing_util::CheckHealth(channel_, "", &serving_status);
    *serving = serving_status == 1;
    return status;
  }

  std::string dir_;
  std::unique_ptr<MotionStore> store_;
  std::unique_ptr<MotionDbService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
};

// Three short walks: a and b are near-identical, c is twice as fast with a
// different swing.
class ServiceCorpusTest : public ServiceTest {
 protected:
  void SetUp() override {
    Start();
    bvh_a_ = MakeBvh(1.0, 30.0, 150);
    bvh_b_ = MakeBvh(1.05, 28.0, 150);
    bvh_c_ = MakeBvh(2.3, 12.0, 150);
    v1::IngestReply reply;
    grpc::Status st = UploadBvh("walk_a.bvh", bvh_a_, &reply, FastFit(), "walk");
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_FALSE(reply.skipped());
    info_a_ = reply.motion();
    st = UploadBvh("walk_b.bvh", bvh_b_, &reply, FastFit(), "walk");
    ASSERT_TRUE(st.ok()) << st.error_message();
    st = UploadBvh("dir/sub/run_c.bvh", bvh_c_, &reply, FastFit(), "run");
    ASSERT_TRUE(st.ok()) << st.error_message();
  }

  std::string bvh_a_, bvh_b_, bvh_c_;
  v1::MotionInfo info_a_;
};

TEST_F(ServiceCorpusTest, IngestReplyDescribesTheStoredMotion) {
  EXPECT_EQ(info_a_.name(), "walk_a");
  EXPECT_EQ(info_a_.label(), "walk");
  EXPECT_EQ(info_a_.source_format(), "bvh");
  EXPECT_EQ(info_a_.frames(), 150);
  EXPECT_NEAR(info_a_.fps(), 60.0, 1e-3);
  EXPECT_EQ(info_a_.point_names_size(), kJoints);
  EXPECT_EQ(info_a_.point_count(), kJoints);
  EXPECT_EQ(info_a_.content_hash(), ContentHash(bvh_a_));
  EXPECT_EQ(info_a_.satellites() > 0, true);
  ASSERT_GE(info_a_.segments_size(), 1);
  EXPECT_EQ(info_a_.segment_count(), info_a_.segments_size());
  const v1::SegmentInfo& seg = info_a_.segments(0);
  EXPECT_EQ(seg.start(), 0);
  EXPECT_EQ(seg.end(), 150);
  EXPECT_EQ(seg.frequencies_hz_size(), 2);
  EXPECT_EQ(seg.features_size(), kFeatureDims);
  EXPECT_GT(seg.rmse_mm(), 0.0);
  // Every body part of the synthetic skeleton is present with its joints.
  for (const char* part : {"head", "trunk", "left_arm", "right_arm", "left_leg", "right_leg"}) {
    ASSERT_EQ(info_a_.body_parts().count(part), 1u) << part;
    EXPECT_GT(info_a_.body_parts().at(part).names_size(), 0) << part;
  }
  const auto& left_leg = info_a_.body_parts().at("left_leg").names();
  EXPECT_NE(std::find(left_leg.begin(), left_leg.end(), "LeftLeg"), left_leg.end());
}

// A motion stored before schema version 5 knows only the FNV-1a 64 hash of
// its upload: FindContent answers it, and uploading the same bytes again
// is a skip that gives the motion its SHA-256.
TEST_F(ServiceCorpusTest, ContentStoredUnderItsLegacyHashIsStillFound) {
  const std::string sha = ContentHash(bvh_a_);
  const std::string fnv = LegacyContentHash(bvh_a_);
  catalog_test::RawExec(dir_ + "/db.sqlite",
                        "UPDATE motions SET content_hash = NULL, legacy_hash = '" + fnv +
                            "' WHERE name = 'walk_a'");
  v1::FindContentReply found;
  grpc::Status st = FindContent({sha, fnv}, &found);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(found.motions_size(), 2);
  EXPECT_EQ(found.motions(0), "");
  EXPECT_EQ(found.motions(1), "walk_a");

  v1::IngestReply reply;
  st = UploadBvh("copy_of_a.bvh", bvh_a_, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_TRUE(reply.skipped());
  EXPECT_EQ(reply.motion().name(), "walk_a");
  EXPECT_EQ(reply.motion().content_hash(), sha);
  found.Clear();
  st = FindContent({sha, fnv}, &found);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(found.motions_size(), 2);
  EXPECT_EQ(found.motions(0), "walk_a");
  EXPECT_EQ(found.motions(1), "walk_a");
}

TEST_F(ServiceCorpusTest, SecondIdenticalUploadIsSkipped) {
  v1::IngestReply reply;
  grpc::Status st = UploadBvh("walk_a.bvh", bvh_a_, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_TRUE(reply.skipped());
  EXPECT_EQ(reply.motion().name(), "walk_a");
  EXPECT_EQ(reply.fit_seconds(), 0.0);
  // The same bytes under another name are still the stored motion.
  st = UploadBvh("copy_of_a.bvh", bvh_a_, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_TRUE(reply.skipped());
  EXPECT_EQ(reply.motion().name(), "walk_a");

  auto ctx = Context();
  v1::ListMotionsReply list;
  ASSERT_TRUE(stub_->ListMotions(ctx.get(), v1::ListMotionsRequest(), &list).ok());
  EXPECT_EQ(list.motions_size(), 3);
}

TEST_F(ServiceCorpusTest, DifferentContentUnderATakenNameIsAlreadyExists) {
  v1::IngestReply reply;
  grpc::Status st = UploadBvh("walk_a.bvh", MakeBvh(1.5, 20.0, 120), &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::ALREADY_EXISTS) << st.error_message();
  EXPECT_CONTAINS(st.error_message(), "walk_a");
}

TEST_F(ServiceCorpusTest, GetListAndStats) {
  {
    auto ctx = Context();
    v1::GetMotionRequest req;
    req.set_motion("run_c");  // the directory part of the file name is dropped
    v1::MotionInfo info;
    grpc::Status st = stub_->GetMotion(ctx.get(), req, &info);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(info.name(), "run_c");
    EXPECT_EQ(info.source_file(), "run_c.bvh");
    EXPECT_EQ(info.label(), "run");
    EXPECT_EQ(info.segments_size(), 1);
  }
  {
    auto ctx = Context();
    v1::ListMotionsReply list;
    ASSERT_TRUE(stub_->ListMotions(ctx.get(), v1::ListMotionsRequest(), &list).ok());
    ASSERT_EQ(list.motions_size(), 3);
    for (const auto& m : list.motions()) {
      EXPECT_EQ(m.frames(), 150);
      EXPECT_EQ(m.segment_count(), 1);
      EXPECT_EQ(m.point_count(), kJoints);
    }
  }
  {
    auto ctx = Context();
    v1::ListMotionsRequest req;
    req.set_label_filter("walk");
    v1::ListMotionsReply list;
    ASSERT_TRUE(stub_->ListMotions(ctx.get(), req, &list).ok());
    ASSERT_EQ(list.motions_size(), 2);
    for (const auto& m : list.motions()) EXPECT_EQ(m.label(), "walk");
  }
  {
    auto ctx = Context();
    v1::StatsReply stats;
    ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
    EXPECT_EQ(stats.motions(), 3);
    EXPECT_EQ(stats.segments(), 3);
    EXPECT_EQ(stats.indexed_segments(), 3);
    EXPECT_GT(stats.db_bytes(), 0);
    EXPECT_EQ(stats.integrity(), "ok");
    EXPECT_GT(stats.schema_version(), 0);
  }
}

// Pages follow name order; the token carries on where the last page ended,
// with the label filter applied on every page.
TEST_F(ServiceCorpusTest, ListMotionsPages) {
  auto list = [&](const std::string& label, int size, const std::string& token,
                  v1::ListMotionsReply* reply) {
    auto ctx = Context();
    v1::ListMotionsRequest req;
    req.set_label_filter(label);
    req.set_page_size(size);
    req.set_page_token(token);
    reply->Clear();
    return stub_->ListMotions(ctx.get(), req, reply);
  };
  v1::ListMotionsReply page;
  ASSERT_TRUE(list("", 2, "", &page).ok());
  ASSERT_EQ(page.motions_size(), 2);
  EXPECT_EQ(page.motions(0).name(), "run_c");
  EXPECT_EQ(page.motions(1).name(), "walk_a");
  ASSERT_FALSE(page.next_page_token().empty());
  ASSERT_TRUE(list("", 2, page.next_page_token(), &page).ok());
  ASSERT_EQ(page.motions_size(), 1);
  EXPECT_EQ(page.motions(0).name(), "walk_b");
  EXPECT_TRUE(page.next_page_token().empty());

  ASSERT_TRUE(list("walk", 1, "", &page).ok());
  ASSERT_EQ(page.motions_size(), 1);
  EXPECT_EQ(page.motions(0).name(), "walk_a");
  ASSERT_TRUE(list("walk", 1, page.next_page_token(), &page).ok());
  ASSERT_EQ(page.motions_size(), 1);
  EXPECT_EQ(page.motions(0).name(), "walk_b");
  EXPECT_TRUE(page.next_page_token().empty());
  // A page exactly as long as what is left says there is no more.
  ASSERT_TRUE(list("", 3, "", &page).ok());
  EXPECT_EQ(page.motions_size(), 3);
  EXPECT_TRUE(page.next_page_token().empty());

  for (int bad : {-1, 1001}) {
    grpc::Status st = list("", bad, "", &page);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_CONTAINS(st.error_message(), "page_size");
  }
  for (const char* bad : {"walk_a", "p1.", "p1.zz", "p1.abc"}) {
    grpc::Status st = list("", 0, bad, &page);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_CONTAINS(st.error_message(), "page_token");
  }
}

// Every entry of a batch gets exactly the reply its own Query would, a bad
// entry its own status, and the others still run.
TEST_F(ServiceCorpusTest, QueryBatchAnswersEachEntryInOrder) {
  v1::QueryBatchRequest batch;
  v1::QueryRequest weighted;
  weighted.set_motion("walk_a");
  weighted.set_segment(-1);
  (*weighted.mutable_weights())["left_leg"] = 2.0;
  *batch.add_queries() = weighted;
  v1::QueryRequest unknown;
  unknown.set_motion("no_such_motion");
  *batch.add_queries() = unknown;
  v1::QueryRequest paged = weighted;
  paged.set_k(1);
  paged.set_offset(1);
  paged.set_label_filter("run");
  *batch.add_queries() = paged;
  v1::QueryRequest bad_weights = weighted;
  (*bad_weights.mutable_weights())["elbow"] = 1.0;
  *batch.add_queries() = bad_weights;
  v1::QueryRequest by_features;
  for (float v : info_a_.segments(0).features()) by_features.mutable_features()->add_values(v);
  *batch.add_queries() = by_features;

  auto ctx = Context();
  v1::QueryBatchReply reply;
  grpc::Status st = stub_->QueryBatch(ctx.get(), batch, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(reply.results_size(), 5);
  const grpc::StatusCode want[] = {grpc::StatusCode::OK, grpc::StatusCode::NOT_FOUND,
                                   grpc::StatusCode::OK, grpc::StatusCode::INVALID_ARGUMENT,
                                   grpc::StatusCode::OK};
  for (int i = 0; i < 5; ++i) {
    const v1::QueryBatchResult& r = reply.results(i);
    EXPECT_EQ(r.code(), static_cast<int>(want[i])) << i << ": " << r.message();
    if (r.code() != 0) {
      EXPECT_CONTAINS(r.message(), "queries[" + std::to_string(i) + "]");
      EXPECT_EQ(r.hits_size(), 0);
      continue;
    }
    v1::QueryReply alone;
    ASSERT_TRUE(Query(batch.queries(i), &alone).ok());
    ASSERT_EQ(r.hits_size(), alone.hits_size()) << i;
    for (int h = 0; h < alone.hits_size(); ++h) {
      EXPECT_EQ(r.hits(h).motion(), alone.hits(h).motion());
      EXPECT_EQ(r.hits(h).distance(), alone.hits(h).distance());
      EXPECT_EQ(r.hits(h).start(), alone.hits(h).start());
    }
  }
  EXPECT_CONTAINS(reply.results(1).message(), "no_such_motion");
  EXPECT_CONTAINS(reply.results(3).message(), "elbow");
  EXPECT_EQ(reply.results(2).hits_size(), 0);  // one run hit, skipped by offset

  v1::QueryBatchRequest empty;
  auto ctx2 = Context();
  ASSERT_TRUE(stub_->QueryBatch(ctx2.get(), empty, &reply).ok());
  EXPECT_EQ(reply.results_size(), 0);

  v1::QueryBatchRequest too_long;
  for (int i = 0; i <= kMaxBatchQueries; ++i) *too_long.add_queries() = weighted;
  auto ctx3 = Context();
  st = stub_->QueryBatch(ctx3.get(), too_long, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_CONTAINS(st.error_message(), "1024");
}

TEST_F(ServiceCorpusTest, QueryByMotionWithWeightsReturnsTheOthers) {
  v1::QueryRequest req;
  req.set_motion("walk_a");
  (*req.mutable_weights())["left_leg"] = 2.0;
  (*req.mutable_weights())["head"] = 0.0;
  v1::QueryReply reply;
  grpc::Status st = Query(req, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(reply.hits_size(), 2);
  for (const auto& hit : reply.hits()) {
    EXPECT_NE(hit.motion(), "walk_a");
    ASSERT_EQ(hit.part_distances_size(), kNumBodyParts);
    // distance = sum over parts of weight x part distance.
    double sum = 0.0;
    for (const auto& [part, d] : hit.part_distances()) {
      EXPECT_GE(d, 0.0) << part;
      const double w = part == "left_leg" ? 2.0 : part == "head" ? 0.0 : 1.0;
      sum += w * d;
    }
    EXPECT_NEAR(hit.distance(), sum, 1e-6 * (1.0 + sum));
  }
  EXPECT_LE(reply.hits(0).distance(), reply.hits(1).distance());
  EXPECT_EQ(reply.hits(0).motion(), "walk_b");
  EXPECT_EQ(reply.hits(0).label(), "walk");
  EXPECT_EQ(reply.hits(1).motion(), "run_c");

  // k and offset page through the same ranking; the label filter narrows it.
  req.set_k(1);
  reply.Clear();
  ASSERT_TRUE(Query(req, &reply).ok());
  ASSERT_EQ(reply.hits_size(), 1);
  EXPECT_EQ(reply.hits(0).motion(), "walk_b");
  req.set_offset(1);
  reply.Clear();
  ASSERT_TRUE(Query(req, &reply).ok());
  ASSERT_EQ(reply.hits_size(), 1);
  EXPECT_EQ(reply.hits(0).motion(), "run_c");
  req.set_offset(0);
  req.clear_k();
  req.set_label_filter("run");
  reply.Clear();
  ASSERT_TRUE(Query(req, &reply).ok());
  ASSERT_EQ(reply.hits_size(), 1);
  EXPECT_EQ(reply.hits(0).motion(), "run_c");
}

TEST_F(ServiceCorpusTest, QueryOneSegmentAndByFeatures) {
  v1::QueryRequest req;
  req.set_motion("walk_a");
  req.set_has_segment(true);
  req.set_segment(0);
  v1::QueryReply reply;
  ASSERT_TRUE(Query(req, &reply).ok());
  EXPECT_EQ(reply.hits_size(), 2);

  // A's own features find all of A first (nothing is excluded for a raw
  // vector); a raw vector has no duration, so windows of every length
  // answer, and shorter moments of a motion that do not overlap are hits
  // of their own.
  v1::QueryRequest by_features;
  for (float v : info_a_.segments(0).features()) by_features.mutable_features()->add_values(v);
  reply.Clear();
  grpc::Status st = Query(by_features, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_GE(reply.hits_size(), 3);
  EXPECT_EQ(reply.hits(0).motion(), "walk_a");
  EXPECT_EQ(reply.hits(0).start(), 0);
  EXPECT_EQ(reply.hits(0).end(), 150);
  EXPECT_NEAR(reply.hits(0).distance(), 0.0, 1e-9);
  for (int i = 0; i < reply.hits_size(); ++i)
    for (int j = 0; j < i; ++j) {
      const auto& a = reply.hits(i);
      const auto& b = reply.hits(j);
      EXPECT_FALSE(a.motion() == b.motion() && a.start() < b.end() && b.start() < a.end())
          << a.motion() << " hits overlap";
    }
}

TEST_F(ServiceCorpusTest, ResegmentRefitsFromTheKeptRecordingAndIsResumable) {
  auto get = [&](const std::string& name) {
    auto ctx = Context();
    v1::GetMotionRequest req;
    req.set_motion(name);
    v1::MotionInfo info;
    EXPECT_TRUE(stub_->GetMotion(ctx.get(), req, &info).ok());
    return info;
  };
  EXPECT_TRUE(info_a_.has_source());
  EXPECT_EQ(info_a_.segmentation(), "auto");
  v1::ResegmentRequest req;
  req.set_motion("walk_a");
  req.mutable_fit()->set_satellites(25);
  req.mutable_fit()->add_cuts(75);
  v1::ResegmentReply reply;
  {
    auto ctx = Context();
    grpc::Status st = stub_->Resegment(ctx.get(), req, &reply);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  EXPECT_FALSE(reply.unchanged());
  EXPECT_EQ(reply.motion().segments_size(), 2);
  EXPECT_EQ(reply.motion().segments(1).start(), 75);
  EXPECT_DOUBLE_EQ(reply.motion().segments(1).start_s(), 75 / 60.0);
  EXPECT_EQ(get("walk_a").segmentation(), "cuts");
  // The same settings again change nothing.
  {
    auto ctx = Context();
    ASSERT_TRUE(stub_->Resegment(ctx.get(), req, &reply).ok());
  }
  EXPECT_TRUE(reply.unchanged());
  EXPECT_EQ(reply.fit_seconds(), 0.0);
  // Queries see the new segments at once.
  v1::QueryRequest q;
  q.set_motion("walk_a");
  q.set_has_segment(true);
  q.set_segment(1);
  v1::QueryReply hits;
  ASSERT_TRUE(Query(q, &hits).ok());
  EXPECT_EQ(hits.hits_size(), 2);
  v1::StatsReply stats;
  auto ctx = Context();
  ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
  EXPECT_EQ(stats.segments(), 4);
  EXPECT_EQ(stats.indexed_segments(), 4);
  EXPECT_GT(stats.indexed_windows(), stats.indexed_segments());
}

TEST_F(ServiceCorpusTest, QueryByClipFitsOnTheFly) {
  // The clip is fitted with default settings; b's own bytes find b.
  v1::QueryRequest req;
  req.mutable_clip()->set_file_name("probe.bvh");
  req.mutable_clip()->set_data(bvh_b_);
  v1::QueryReply reply;
  grpc::Status st = Query(req, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(reply.hits_size(), 3);
  EXPECT_EQ(reply.hits(0).motion(), "walk_b");
  EXPECT_NEAR(reply.hits(0).distance(), 0.0, 1e-6);
  EXPECT_LE(reply.hits(1).distance(), reply.hits(2).distance());

  // A broken clip names its line.
  std::string bad = MakeBvh(1.0, 30.0, 20);
  bad.replace(bad.find("MOTION"), 6, "MOTON");
  req.mutable_clip()->set_data(bad);
  st = Query(req, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_CONTAINS(st.error_message(), "probe.bvh:");
}

TEST_F(ServiceCorpusTest, DeleteThenNotFound) {
  auto ctx = Context();
  v1::DeleteMotionRequest del;
  del.set_motion("walk_b");
  v1::DeleteMotionReply del_reply;
  ASSERT_TRUE(stub_->DeleteMotion(ctx.get(), del, &del_reply).ok());
  EXPECT_TRUE(del_reply.deleted());

  ctx = Context();
  v1::GetMotionRequest get;
  get.set_motion("walk_b");
  v1::MotionInfo info;
  grpc::Status st = stub_->GetMotion(ctx.get(), get, &info);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_CONTAINS(st.error_message(), "walk_b");

  ctx = Context();
  st = stub_->DeleteMotion(ctx.get(), del, &del_reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);

  v1::QueryRequest q;
  q.set_motion("walk_a");
  v1::QueryReply reply;
  ASSERT_TRUE(Query(q, &reply).ok());
  ASSERT_EQ(reply.hits_size(), 1);
  EXPECT_EQ(reply.hits(0).motion(), "run_c");

  ctx = Context();
  v1::StatsReply stats;
  ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
  EXPECT_EQ(stats.motions(), 2);
  EXPECT_EQ(stats.indexed_segments(), 2);

  // Deleted content may be ingested again.
  v1::IngestReply ingest;
  st = UploadBvh("walk_b.bvh", bvh_b_, &ingest);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_FALSE(ingest.skipped());
}

// Concatenates the chunks' positions, checking the chunk framing.
Eigen::MatrixXd Assemble(const std::vector<v1::ReconstructChunk>& chunks, int points,
                         int expected_first, int per_chunk) {
  const int cols = 3 * points;
  int total = chunks.empty() ? 0 : chunks[0].total_frames();
  Eigen::MatrixXd out(total, cols);
  int frame = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    const auto& chunk = chunks[i];
    if (i > 0) {
      EXPECT_EQ(chunk.point_names_size(), 0);
      EXPECT_EQ(chunk.total_frames(), 0);
    }
    EXPECT_EQ(chunk.first_frame(), expected_first + frame);
    EXPECT_EQ(chunk.positions_size() % cols, 0);
    const int n = chunk.positions_size() / cols;
    if (i + 1 < chunks.size()) {
      EXPECT_EQ(n, per_chunk);
    }
    EXPECT_LE(frame + n, total);
    if (frame + n > total) break;
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < cols; ++c) out(frame + r, c) = chunk.positions(r * cols + c);
    }
    frame += n;
  }
  EXPECT_EQ(frame, total);
  return out;
}

TEST_F(ServiceCorpusTest, ExtendContinuesTheKeptRecording) {
  v1::ExtendRequest req;
  req.set_motion("walk_a");
  req.set_seconds(1.0);
  req.set_frames_per_chunk(64);
  std::vector<v1::ReconstructChunk> chunks;
  {
    auto ctx = Context();
    auto reader = stub_->Extend(ctx.get(), req);
    v1::ReconstructChunk chunk;
    while (reader->Read(&chunk)) chunks.push_back(chunk);
    grpc::Status st = reader->Finish();
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  ASSERT_FALSE(chunks.empty());
  EXPECT_EQ(chunks[0].total_frames(), 150 + 60);
  EXPECT_EQ(chunks[0].point_names_size(), info_a_.point_names_size());
  EXPECT_DOUBLE_EQ(chunks[0].fps(), 60.0);
  const Eigen::MatrixXd got = Assemble(chunks, info_a_.point_names_size(), 0, 64);
  // Exactly what ExtendMotion makes of the kept recording.
  Motion recording, expected;
  StoredMotion stored;
  ASSERT_TRUE(store_->GetRecording("walk_a", &stored, &recording).ok());
  ASSERT_TRUE(ExtendMotion(recording, FitOptions(), 1.0, &expected).ok());
  ASSERT_EQ(got.rows(), expected.frames());
  EXPECT_LT((got - expected.positions).cwiseAbs().maxCoeff(), 1e-9);
  // The join meets the last recorded frame.
  EXPECT_LT((got.row(149) - recording.positions.row(149)).cwiseAbs().maxCoeff(), 1e-6);

  auto status_of = [&](const v1::ExtendRequest& r) {
    auto ctx = Context();
    auto reader = stub_->Extend(ctx.get(), r);
    v1::ReconstructChunk chunk;
    while (reader->Read(&chunk)) {
    }
    return reader->Finish();
  };
  for (double bad : {0.0, -2.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(), 601.0}) {
    v1::ExtendRequest r = req;
    r.set_seconds(bad);
    const grpc::Status st = status_of(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_CONTAINS(st.error_message(), "seconds");
  }
  v1::ExtendRequest r = req;
  r.set_frames_per_chunk(-1);
  EXPECT_EQ(status_of(r).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  r = req;
  r.set_motion("");
  EXPECT_EQ(status_of(r).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  r.set_motion("no_such_motion");
  const grpc::Status missing = status_of(r);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_CONTAINS(missing.error_message(), "no_such_motion");

  // from_frame: fitted on the frames before it, continued from there.
  r = req;
  r.set_from_frame(90);
  chunks.clear();
  {
    auto ctx = Context();
    auto reader = stub_->Extend(ctx.get(), r);
    v1::ReconstructChunk chunk;
    while (reader->Read(&chunk)) chunks.push_back(chunk);
    ASSERT_TRUE(reader->Finish().ok());
  }
  ASSERT_FALSE(chunks.empty());
  EXPECT_EQ(chunks[0].total_frames(), 90 + 60);
  Motion head, from_head;
  ASSERT_TRUE(SliceMotion(recording, 0, 90, &head).ok());
  ASSERT_TRUE(ExtendMotion(head, FitOptions(), 1.0, &from_head).ok());
  const Eigen::MatrixXd early = Assemble(chunks, info_a_.point_names_size(), 0, 64);
  EXPECT_LT((early - from_head.positions).cwiseAbs().maxCoeff(), 1e-9);
  for (int bad : {0, 15, 151}) {
    r.set_from_frame(bad);
    const grpc::Status st = status_of(r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_CONTAINS(st.error_message(), "from_frame");
  }
}

TEST_F(ServiceTest, ReconstructMatchesTheStoredModelExactly) {
  Start();
  v1::FitSettings fit = FastFit();
  fit.add_cuts(70);
  v1::IngestReply reply;
  grpc::Status st = UploadBvh("cut.bvh", MakeBvh(1.0, 25.0, 160), &reply, fit);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(reply.motion().segments_size(), 2);
  EXPECT_EQ(reply.motion().segments(0).end(), 70);
  EXPECT_EQ(reply.motion().segments(1).start(), 70);

  StoredMotion stored;
  ASSERT_TRUE(store_->GetMotion("cut", &stored).ok());
  Eigen::MatrixXd expected;
  ASSERT_TRUE(ReconstructMotion(stored.model, &expected).ok());
  ASSERT_EQ(expected.rows(), 160);

  v1::ReconstructRequest req;
  req.set_motion("cut");
  req.set_frames_per_chunk(32);
  std::vector<v1::ReconstructChunk> chunks;
  st = Reconstruct(req, &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(chunks.size(), 5u);  // 32 * 5 = 160
  EXPECT_EQ(chunks[0].total_frames(), 160);
  EXPECT_NEAR(chunks[0].fps(), 60.0, 1e-3);
  ASSERT_EQ(chunks[0].point_names_size(), kJoints);
  EXPECT_EQ(chunks[0].point_names(0), "Hips");
  Eigen::MatrixXd got = Assemble(chunks, kJoints, 0, 32);
  ASSERT_EQ(got.rows(), expected.rows());
  ASSERT_EQ(got.cols(), expected.cols());
  EXPECT_TRUE((got.array() == expected.array()).all()) << "max diff "
      << (got - expected).cwiseAbs().maxCoeff();

  // One segment: its frames of the whole reconstruction, numbered from its
  // start; outside the blend zone that is the segment's network alone.
  Eigen::MatrixXd seg_alone;
  ASSERT_TRUE(EvaluateSegment(stored.model.segments[1], stored.model.fps, &seg_alone).ok());
  const int blend = stored.model.blend_frames;
  ASSERT_GT(blend, 0);
  Eigen::MatrixXd seg_expected = expected.bottomRows(90);
  req.set_has_segment(true);
  req.set_segment(1);
  req.set_frames_per_chunk(0);  // default 256: one chunk
  chunks.clear();
  st = Reconstruct(req, &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(chunks.size(), 1u);
  EXPECT_EQ(chunks[0].total_frames(), 90);
  got = Assemble(chunks, kJoints, 70, 256);
  ASSERT_EQ(got.rows(), seg_expected.rows());
  EXPECT_TRUE((got.array() == seg_expected.array()).all());
  EXPECT_TRUE((got.bottomRows(90 - blend).array() ==
               seg_alone.bottomRows(90 - blend).array())
                  .all());

  // Bad requests.
  req.set_segment(2);
  chunks.clear();
  st = Reconstruct(req, &chunks);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_CONTAINS(st.error_message(), "segment 2");
  req.set_has_segment(false);
  req.set_frames_per_chunk(5000);
  st = Reconstruct(req, &chunks);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_CONTAINS(st.error_message(), "frames_per_chunk");
  req.set_frames_per_chunk(0);
  req.set_motion("nope");
  st = Reconstruct(req, &chunks);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceCorpusTest, BadRequestMatrix) {
  struct Case {
    const char* what;
    grpc::Status status;
    grpc::StatusCode code;
    const char* substring;
  };
  std::vector<Case> cases;
  v1::IngestReply ingest;

  // Ingest.
  v1::IngestHeader header;
  header.set_file_name("x.bvh");
  cases.push_back({"chunk before header", Upload(header, bvh_a_, 500, &ingest, "", false),
                   grpc::StatusCode::INVALID_ARGUMENT, "first message must be a header"});
  cases.push_back({"empty stream", Upload(header, "", 500, &ingest, "", false),
                   grpc::StatusCode::INVALID_ARGUMENT, "first message must be a header"});
  cases.push_back({"no file name", Upload(v1::IngestHeader(), bvh_a_, 500, &ingest),
                   grpc::StatusCode::INVALID_ARGUMENT, "file_name"});
  cases.push_back({"no data", Upload(header, "", 500, &ingest),
                   grpc::StatusCode::INVALID_ARGUMENT, "x.bvh"});
  {
    v1::IngestHeader h = header;
    h.set_total_bytes(static_cast<int64_t>(bvh_a_.size()) + 10);
    cases.push_back({"short upload", Upload(h, bvh_a_, 500, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "total_bytes"});
  }
  {
    // A frame row one value short: the message names file and line.
    std::string bad = MakeBvh(1.0, 30.0, 10);
    const int line = FirstFrameLine(bad) + 3;
    size_t pos = 0;
    for (int l = 1; l < line; ++l) pos = bad.find('\n', pos) + 1;
    const size_t eol = bad.find('\n', pos);
    const size_t last_space = bad.rfind(' ', eol);
    bad.erase(last_space, eol - last_space);
    v1::IngestReply r;
    grpc::Status st = UploadBvh("bad.bvh", bad, &r);
    const std::string where = "bad.bvh:" + std::to_string(line);
    cases.push_back({"bad BVH", st, grpc::StatusCode::INVALID_ARGUMENT, ""});
    EXPECT_CONTAINS(st.error_message(), where) << st.error_message();
  }
  cases.push_back({"not BVH at all", UploadBvh("junk.bvh", "hello\nworld\n", &ingest),
                   grpc::StatusCode::INVALID_ARGUMENT, "junk.bvh:1"});
  {
    v1::FitSettings fit = FastFit();
    fit.set_oscillators(7);
    cases.push_back({"oscillators", UploadBvh("f1.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.oscillators"});
    fit = FastFit();
    fit.set_satellites(5000);
    cases.push_back({"satellites", UploadBvh("f2.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.satellites"});
    fit = FastFit();
    fit.set_basis("wavelet");
    cases.push_back({"basis", UploadBvh("f3.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "wavelet"});
    fit = FastFit();
    fit.add_cuts(50);
    fit.add_cuts(40);
    cases.push_back({"cuts order", UploadBvh("f4.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.cuts"});
    fit = FastFit();
    fit.add_cuts(150);
    cases.push_back({"cut range", UploadBvh("f5.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.cuts"});
    fit = FastFit();
    fit.set_segments("grid");
    cases.push_back({"segments mode", UploadBvh("f6.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.segments: unknown mode 'grid'"});
    fit.set_segments("none");
    fit.add_cuts(40);
    cases.push_back({"segments none with cuts", UploadBvh("f7.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.cuts are given"});
    fit.clear_cuts();
    fit.set_segments("cuts");
    cases.push_back({"segments cuts without cuts", UploadBvh("f8.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.cuts is empty"});
    fit = FastFit();
    fit.set_centers("cubic");
    cases.push_back({"centers", UploadBvh("f9.bvh", bvh_a_, &ingest, fit),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.centers: unknown centers 'cubic'"});
  }

  // Query.
  v1::QueryReply qr;
  v1::QueryRequest q;
  q.set_motion("walk_a");
  {
    v1::QueryRequest r = q;
    (*r.mutable_weights())["tail"] = 1.0;
    cases.push_back({"unknown part", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "'tail'"});
  }
  {
    v1::QueryRequest r = q;
    (*r.mutable_weights())["left_arm"] = -0.5;
    cases.push_back({"negative weight", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "left_arm"});
  }
  {
    v1::QueryRequest r = q;
    (*r.mutable_weights())["trunk"] = std::numeric_limits<double>::quiet_NaN();
    cases.push_back({"NaN weight", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "trunk"});
    (*r.mutable_weights())["trunk"] = std::numeric_limits<double>::infinity();
    cases.push_back({"inf weight", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "trunk"});
  }
  {
    v1::QueryRequest r = q;
    r.set_k(0);
    cases.push_back({"k=0", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT, "k must be"});
    r.set_k(-3);
    cases.push_back({"k<0", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT, "k must be"});
    r.set_k(10001);
    cases.push_back({"k too big", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "10000"});
    r.set_k(5);
    r.set_offset(-1);
    cases.push_back({"offset", Query(r, &qr), grpc::StatusCode::INVALID_ARGUMENT, "offset"});
  }
  {
    v1::QueryRequest r;
    r.set_motion("no_such_motion");
    cases.push_back({"unknown motion", Query(r, &qr), grpc::StatusCode::NOT_FOUND,
                     "no_such_motion"});
    cases.push_back({"no target", Query(v1::QueryRequest(), &qr),
                     grpc::StatusCode::INVALID_ARGUMENT, "target"});
    v1::QueryRequest f;
    f.mutable_features()->add_values(1.0f);
    cases.push_back({"short features", Query(f, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "features"});
    // Shorter than the shortest windows: refused, naming the minimum.
    v1::QueryRequest shorty;
    shorty.mutable_clip()->set_file_name("short.bvh");
    shorty.mutable_clip()->set_data(MakeBvh(1.0, 30.0, 40));
    cases.push_back({"clip under 1 s", Query(shorty, &qr), grpc::StatusCode::INVALID_ARGUMENT,
                     "0.67 s (40 frames at 60 fps), shorter than the minimum query length of 1 s"});
    v1::QueryRequest amc;
    amc.mutable_clip()->set_file_name("07_01.amc");
    amc.mutable_clip()->set_data(":FULLY-SPECIFIED\n:DEGREES\n1\n");
    cases.push_back({"amc clip without asf", Query(amc, &qr),
                     grpc::StatusCode::INVALID_ARGUMENT, "needs its ASF skeleton"});
  }
  {
    auto ctx = Context();
    v1::GetMotionRequest get;
    get.set_motion("no_such_motion");
    v1::MotionInfo info;
    cases.push_back({"get unknown", stub_->GetMotion(ctx.get(), get, &info),
                     grpc::StatusCode::NOT_FOUND, "no_such_motion"});
  }

  // Ingest of positions (header.frames) instead of a file.
  {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    v1::IngestHeader h = FramesHeader(2, 4);
    const std::vector<float> good = CircleFrames(2, 4);
    v1::IngestHeader no_points = h;
    no_points.mutable_frames()->clear_point_names();
    cases.push_back({"frames: no points", UploadFrames(no_points, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames.point_names must not be empty"});
    v1::IngestHeader twice = h;
    twice.mutable_frames()->set_point_names(1, "p0");
    cases.push_back({"frames: duplicate point", UploadFrames(twice, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames.point_names[1]: 'p0' is named twice"});
    v1::IngestHeader empty_name = h;
    empty_name.mutable_frames()->set_point_names(0, "");
    cases.push_back({"frames: empty point name", UploadFrames(empty_name, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames.point_names[0] is empty"});
    v1::IngestHeader fps = h;
    fps.mutable_frames()->set_fps(0);
    cases.push_back({"frames: fps 0", UploadFrames(fps, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames.fps must be a finite number > 0 (got 0)"});
    fps.mutable_frames()->set_fps(std::numeric_limits<double>::quiet_NaN());
    cases.push_back({"frames: fps NaN", UploadFrames(fps, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames.fps"});
    v1::IngestHeader zero = h;
    zero.mutable_frames()->set_frames(0);
    cases.push_back({"frames: zero frames", UploadFrames(zero, {}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames.frames must be > 0 (got 0)"});
    std::vector<float> ragged = good;
    ragged.pop_back();
    cases.push_back({"frames: ragged chunk", UploadFrames(h, {ragged}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "frames chunk 1: 23 values is not a whole number of frames (6 values per "
                     "frame: x, y, z of 2 points)"});
    std::vector<float> with_inf = good;
    with_inf[2 * 6 + 3 + 1] = inf;  // frame 2, point 1, y
    cases.push_back({"frames: inf", UploadFrames(h, {with_inf}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "frames chunk 1: frame 2, point 'p1' (index 1): y is inf"});
    std::vector<float> half_nan(good.begin() + 12, good.end());
    half_nan[6 + 0] = nan;  // chunk 2 holds frames 2..3: frame 3, point 0, x
    cases.push_back({"frames: partial NaN",
                     UploadFrames(h, {std::vector<float>(good.begin(), good.begin() + 12),
                                      half_nan},
                                  &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "frames chunk 2: frame 3, point 'p0' (index 0): 1 of x, y, z are NaN"});
    cases.push_back({"frames: too few", UploadFrames(h, {std::vector<float>(good.begin(),
                                                                             good.begin() + 18)},
                                                     &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "frames: received 3 frames but frames.frames is 4"});
    cases.push_back({"frames: too many", UploadFrames(h, {good, CircleFrames(2, 1)}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "frames chunk 2: brings the upload to 5 frames, more than frames.frames (4)"});
    cases.push_back({"frames: empty chunk", UploadFrames(h, {good, {}}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "frames chunk 2: no positions"});
    v1::IngestHeader unnamed = h;
    unnamed.clear_name();
    cases.push_back({"frames: no name", UploadFrames(unnamed, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "header.name"});
    cases.push_back({"frames: bytes chunk", Upload(h, "abc", 10, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "message 1 after the header: a position upload (header.frames) takes only"});
    v1::IngestHeader file_header;
    file_header.set_file_name("x.bvh");
    cases.push_back({"file: frames chunk", UploadFrames(file_header, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "message 1 after the header: a file upload takes only `chunk` bytes"});
    v1::IngestHeader with_bytes = h;
    with_bytes.set_total_bytes(10);
    cases.push_back({"frames: total_bytes", UploadFrames(with_bytes, {good}, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "header.total_bytes is for file uploads"});
  }
  // ASF/AMC: the skeleton travels in header.asf.
  {
    v1::IngestHeader h;
    h.set_file_name("07_01.amc");
    cases.push_back({"amc without asf", Upload(h, ":FULLY-SPECIFIED\n:DEGREES\n1\n", 100, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT, "needs its ASF skeleton"});
    v1::IngestHeader b = header;
    b.set_asf(":version 1.10\n");
    cases.push_back({"asf with a bvh", Upload(b, bvh_a_, 500, &ingest),
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "header.asf is only for AMC uploads (x.bvh is read as 'bvh')"});
  }
  {
    auto ctx = Context();
    v1::ResegmentRequest r;
    v1::ResegmentReply reply;
    cases.push_back({"resegment: no name", stub_->Resegment(ctx.get(), r, &reply),
                     grpc::StatusCode::INVALID_ARGUMENT, "motion: a name is required"});
    auto ctx2 = Context();
    r.set_motion("no_such_motion");
    cases.push_back({"resegment: unknown", stub_->Resegment(ctx2.get(), r, &reply),
                     grpc::StatusCode::NOT_FOUND, "no_such_motion"});
    auto ctx3 = Context();
    r.set_motion("walk_a");
    r.mutable_fit()->add_cuts(400);
    cases.push_back({"resegment: cut past the end", stub_->Resegment(ctx3.get(), r, &reply),
                     grpc::StatusCode::INVALID_ARGUMENT, "fit.cuts"});
  }
  {
    v1::FindContentReply found;
    cases.push_back({"find content: too many",
                     FindContent(std::vector<std::string>(10001, "ab"), &found),
                     grpc::StatusCode::INVALID_ARGUMENT, "content_hashes: at most 10000"});
  }

  for (const Case& c : cases) {
    EXPECT_EQ(c.status.error_code(), c.code)
        << c.what << ": " << c.status.error_message();
    EXPECT_CONTAINS(c.status.error_message(), c.substring) << c.what;
  }

  // Nothing above was stored.
  auto ctx = Context();
  v1::StatsReply stats;
  ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
  EXPECT_EQ(stats.motions(), 3);
}

TEST_F(ServiceCorpusTest, PositionsUploadIsFittedAndDeduplicated) {
  // The positions of walk_a's BVH, sent as frames instead of the file.
  Motion walk;
  ASSERT_TRUE(ParseMotion(bvh_a_, "walk_a.bvh", ReadOptions(), &walk).ok());
  v1::IngestHeader header;
  header.set_name("walk_a_frames");
  header.set_label("walk");
  *header.mutable_fit() = FastFit();
  for (const std::string& n : walk.point_names) header.mutable_frames()->add_point_names(n);
  header.mutable_frames()->set_fps(walk.fps);
  header.mutable_frames()->set_frames(walk.frames());
  std::vector<std::vector<float>> chunks;
  for (int f0 = 0; f0 < walk.frames(); f0 += 64) {
    std::vector<float> chunk;
    for (int f = f0; f < std::min(walk.frames(), f0 + 64); ++f) {
      for (int c = 0; c < walk.positions.cols(); ++c) {
        chunk.push_back(static_cast<float>(walk.positions(f, c)));
      }
    }
    chunks.push_back(chunk);
  }
  // A missing sample (NaN in all of x, y, z) is accepted.
  chunks[0][3] = chunks[0][4] = chunks[0][5] = std::numeric_limits<float>::quiet_NaN();
  v1::IngestReply reply;
  grpc::Status st = UploadFrames(header, chunks, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_FALSE(reply.skipped());
  const v1::MotionInfo& m = reply.motion();
  EXPECT_EQ(m.name(), "walk_a_frames");
  EXPECT_EQ(m.source_format(), "frames");
  EXPECT_EQ(m.frames(), walk.frames());
  EXPECT_EQ(m.point_names_size(), walk.points());
  EXPECT_EQ(m.body_parts_size(), info_a_.body_parts_size());
  // Same motion up to float rounding: a fit of the same quality.
  EXPECT_NEAR(m.mpjpe_mm(), info_a_.mpjpe_mm(), 0.05 * info_a_.mpjpe_mm() + 0.05);
  EXPECT_EQ(m.content_hash().size(), 64u);
  // A copy: `m` points into `reply`, which the next upload overwrites.
  const std::string frames_hash = m.content_hash();

  // Identical positions are a skip; FindContent knows both hashes.
  header.set_name("walk_a_frames_again");
  ASSERT_TRUE(UploadFrames(header, chunks, &reply).ok());
  EXPECT_TRUE(reply.skipped());
  EXPECT_EQ(reply.motion().name(), "walk_a_frames");
  v1::FindContentReply found;
  st = FindContent({frames_hash, ContentHash(bvh_a_), "0000000000000000", ""}, &found);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(found.motions_size(), 4);
  EXPECT_EQ(found.motions(0), "walk_a_frames");
  EXPECT_EQ(found.motions(1), "walk_a");
  EXPECT_EQ(found.motions(2), "");
  EXPECT_EQ(found.motions(3), "");
}

TEST_F(ServiceTest, NonlinearCentersAreStoredReportedAndReconstructedExactly) {
  Start();
  v1::FitSettings fit = FastFit();
  fit.set_centers("nonlinear");
  v1::IngestReply reply;
  grpc::Status st = UploadBvh("swing.bvh", MakeBvh(1.0, 25.0, 160), &reply, fit);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(reply.motion().centers(), "nonlinear");
  StoredMotion stored;
  ASSERT_TRUE(store_->GetMotion("swing", &stored).ok());
  ASSERT_FALSE(stored.model.segments.empty());
  EXPECT_EQ(stored.model.segments[0].basis.centers, CenterKind::kPendulum);
  Eigen::MatrixXd expected;
  ASSERT_TRUE(ReconstructMotion(stored.model, &expected).ok());
  v1::ReconstructRequest req;
  req.set_motion("swing");
  std::vector<v1::ReconstructChunk> chunks;
  st = Reconstruct(req, &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  const Eigen::MatrixXd got = Assemble(chunks, kJoints, 0, 256);
  ASSERT_EQ(got.rows(), expected.rows());
  EXPECT_TRUE((got.array() == expected.array()).all());
  // A default fit reports harmonic centers.
  st = UploadBvh("plain.bvh", MakeBvh(1.3, 20.0, 160), &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(reply.motion().centers(), "harmonic");
}

TEST_F(ServiceTest, AmcWithItsAsfOverTheWire) {
  MOTIONDB_REQUIRE_DATA();
  Start();
  const std::string dir = testing_util::DataPath("cmu_asfamc_terryum");
  std::string amc, asf;
  ASSERT_TRUE(ReadFileBytes(dir + "/16_05.amc", &amc).ok());
  ASSERT_TRUE(ReadFileBytes(dir + "/16.asf", &asf).ok());
  Motion local;
  ASSERT_TRUE(ReadMotionFile(dir + "/16_05.amc", ReadOptions(), &local).ok());

  v1::IngestHeader header;
  header.set_file_name("16_05.amc");
  header.set_asf(asf);
  header.set_asf_file_name("16.asf");
  *header.mutable_fit() = FastFit();
  header.set_total_bytes(static_cast<int64_t>(amc.size()));
  v1::IngestReply reply;
  grpc::Status st = Upload(header, amc, 64 * 1024, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(reply.motion().name(), "16_05");
  EXPECT_EQ(reply.motion().source_format(), "amc");
  EXPECT_EQ(reply.motion().frames(), local.frames());
  EXPECT_EQ(reply.motion().point_names_size(), local.points());
  EXPECT_EQ(reply.motion().fps(), local.fps);
  // The content hash covers the skeleton too (see FindContentRequest).
  EXPECT_EQ(reply.motion().content_hash(), ContentHash(asf + amc));
  EXPECT_NE(reply.motion().content_hash(), ContentHash(amc));

  // A broken skeleton is named in the message; nothing is stored.
  header.set_name("broken");
  header.set_asf(asf.substr(0, asf.size() / 3));
  st = Upload(header, amc, 64 * 1024, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_CONTAINS(st.error_message(), "16.asf");
  auto ctx = Context();
  v1::StatsReply stats;
  ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
  EXPECT_EQ(stats.motions(), 1);
}

TEST_F(ServiceTest, BodyPartMapInTheHeaderOverridesTheGuess) {
  MOTIONDB_REQUIRE_DATA();
  Start();
  std::string bvh;
  ASSERT_TRUE(ReadFileBytes(testing_util::DataPath(
                                "cmu_bvh_bvh11_131/131_01.bvh"),
                            &bvh)
                  .ok());
  v1::IngestHeader header;
  header.set_file_name("131_01.bvh");
  *header.mutable_fit() = FastFit();
  // A bad map is named with its line; nothing is stored.
  header.set_body_part_map("left_arm: lhand\nlefthand: LFingers\n");
  v1::IngestReply reply;
  grpc::Status st = Upload(header, bvh, 64 * 1024, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_CONTAINS(st.error_message(),
                  "header.body_part_map:2: unknown body part \"lefthand\"");
  // Hands moved to the trunk, heads unassigned.
  header.set_body_part_map("none: Head\ntrunk: ?hand\n");
  st = Upload(header, bvh, 64 * 1024, &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  const auto& parts = reply.motion().body_parts();
  ASSERT_TRUE(parts.count("trunk"));
  const auto& trunk = parts.at("trunk").names();
  EXPECT_NE(std::find(trunk.begin(), trunk.end(), "lhand"), trunk.end());
  EXPECT_NE(std::find(trunk.begin(), trunk.end(), "rhand"), trunk.end());
  for (const auto& [part, list] : parts) {
    for (const std::string& name : list.names()) {
      EXPECT_NE(name, "Head") << part;
      if (part != "trunk") {
        EXPECT_NE(name, "lhand") << part;
      }
    }
  }
  auto ctx = Context();
  v1::StatsReply stats;
  ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
  EXPECT_EQ(stats.motions(), 1);
}

TEST_F(ServiceTest, TooManyFramesIsResourceExhausted) {
  ServiceOptions options;
  options.max_frames = 100;
  Start(options);
  v1::IngestReply reply;
  grpc::Status st = UploadFrames(FramesHeader(3, 101), {CircleFrames(3, 101)}, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_CONTAINS(st.error_message(), "frames.frames: 101 frames exceed the limit of 100");
  st = UploadBvh("long.bvh", MakeBvh(1.0, 30.0, 150), &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_CONTAINS(st.error_message(), "long.bvh: 150 frames exceed the limit of 100");
  st = UploadFrames(FramesHeader(3, 100), {CircleFrames(3, 60), CircleFrames(3, 40, 60)},
                    &reply);
  EXPECT_TRUE(st.ok()) << st.error_message();
  // Declared size over the upload limit: rejected from the header alone.
  options.max_frames = 1000000;
  options.max_upload_bytes = 1000;
  Start(options);
  st = UploadFrames(FramesHeader(3, 1000), {}, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_CONTAINS(st.error_message(), "max_upload_bytes");
}

TEST_F(ServiceTest, OversizeUploadIsResourceExhausted) {
  const std::string small = MakeBvh(1.0, 30.0, 12);
  const std::string bvh = MakeBvh(1.0, 30.0, 60);
  ServiceOptions options;
  options.max_upload_bytes = static_cast<int64_t>(small.size()) + 64;
  const std::string limit = std::to_string(options.max_upload_bytes);
  Start(options);
  ASSERT_GT(static_cast<int64_t>(bvh.size()), options.max_upload_bytes);
  v1::IngestReply reply;
  // Declared in the header: rejected before any data.
  grpc::Status st = UploadBvh("big.bvh", bvh, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_CONTAINS(st.error_message(), limit);
  // Undeclared: rejected once the bytes pass the limit.
  v1::IngestHeader header;
  header.set_file_name("big.bvh");
  st = Upload(header, bvh, 1000, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_CONTAINS(st.error_message(), limit);
  // A clip query has the same limit.
  v1::QueryRequest q;
  q.mutable_clip()->set_file_name("big.bvh");
  q.mutable_clip()->set_data(bvh);
  v1::QueryReply qr;
  st = Query(q, &qr);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // A small file still fits.
  st = UploadBvh("small.bvh", small, &reply);
  EXPECT_TRUE(st.ok()) << st.error_message();
}

TEST_F(ServiceTest, TokenIsRequiredExceptForHealthChecks) {
  ServiceOptions options;
  options.token = "s3cret";
  Start(options);
  const std::string bvh = MakeBvh(1.0, 30.0, 90);
  v1::IngestReply reply;
  grpc::Status st = UploadBvh("t.bvh", bvh, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_CONTAINS(st.error_message(), "missing or wrong bearer token");
  st = UploadBvh("t.bvh", bvh, &reply, FastFit(), "", "wrong");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  st = UploadBvh("t.bvh", bvh, &reply, FastFit(), "", "s3cret");
  ASSERT_TRUE(st.ok()) << st.error_message();

  {
    auto ctx = Context();
    v1::ListMotionsReply list;
    st = stub_->ListMotions(ctx.get(), v1::ListMotionsRequest(), &list);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    auto ctx = Context("s3cretX");
    v1::StatsReply stats;
    st = stub_->Stats(ctx.get(), v1::StatsRequest(), &stats);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    auto ctx = Context("s3cret");
    v1::StatsReply stats;
    st = stub_->Stats(ctx.get(), v1::StatsRequest(), &stats);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(stats.motions(), 1);
  }
  {
    v1::QueryRequest q;
    q.set_motion("t");
    v1::QueryReply qr;
    EXPECT_EQ(Query(q, &qr).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_TRUE(Query(q, &qr, "s3cret").ok());
    v1::QueryBatchRequest batch;
    *batch.add_queries() = q;
    v1::QueryBatchReply br;
    auto ctx = Context();
    EXPECT_EQ(stub_->QueryBatch(ctx.get(), batch, &br).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(br.results_size(), 0);
    auto good = Context("s3cret");
    ASSERT_TRUE(stub_->QueryBatch(good.get(), batch, &br).ok());
    ASSERT_EQ(br.results_size(), 1);
    EXPECT_EQ(br.results(0).code(), 0);
  }
  {
    v1::ReconstructRequest r;
    r.set_motion("t");
    std::vector<v1::ReconstructChunk> chunks;
    EXPECT_EQ(Reconstruct(r, &chunks).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_TRUE(chunks.empty());
  }
  bool serving = false;
  st = HealthCheck(&serving);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_TRUE(serving);
}

// A service made before its store is open answers every MotionDb RPC
// UNAVAILABLE with the opening message (after the token check) while
// health checks are answered, and serves once SetStore gives it the store.
TEST_F(ServiceTest, RpcsAreUnavailableUntilTheStoreIsSet) {
  ServiceOptions options;
  options.token = "s3cret";
  Start(options, /*with_store=*/false);
  auto stats = [&](const std::string& token, v1::StatsReply* reply) {
    auto ctx = Context(token);
    return stub_->Stats(ctx.get(), v1::StatsRequest(), reply);
  };
  v1::StatsReply reply;
  grpc::Status st = stats("s3cret", &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(st.error_message(), "opening the store");
  EXPECT_EQ(stats("wrong", &reply).error_code(), grpc::StatusCode::UNAUTHENTICATED);

  const std::string opening = "opening the store: indexing 2 of 3 motions";
  service_->SetOpening(opening);
  st = stats("s3cret", &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(st.error_message(), opening);
  v1::QueryRequest q;
  q.set_motion("t");
  v1::QueryReply qr;
  st = Query(q, &qr, "s3cret");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(st.error_message(), opening);
  {
    v1::QueryBatchRequest batch;
    *batch.add_queries() = q;
    v1::QueryBatchReply br;
    auto ctx = Context("s3cret");
    st = stub_->QueryBatch(ctx.get(), batch, &br);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_EQ(st.error_message(), opening);
  }
  v1::IngestReply ingest;
  st = UploadBvh("t.bvh", MakeBvh(1.0, 30.0, 90), &ingest, FastFit(), "", "s3cret");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(st.error_message(), opening);
  {
    v1::ReconstructRequest r;
    r.set_motion("t");
    auto ctx = Context("s3cret");
    auto reader = stub_->Reconstruct(ctx.get(), r);
    v1::ReconstructChunk chunk;
    EXPECT_FALSE(reader->Read(&chunk));
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  }
  bool serving = false;
  st = HealthCheck(&serving);
  EXPECT_TRUE(st.ok()) << st.error_message();

  service_->SetStore(store_.get());
  st = stats("s3cret", &reply);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(reply.motions(), 0);
  st = UploadBvh("t.bvh", MakeBvh(1.0, 30.0, 90), &ingest, FastFit(), "", "s3cret");
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_TRUE(Query(q, &qr, "s3cret").ok());
}

TEST_F(ServiceTest, StreamsBeyondTheLimitAreResourceExhausted) {
  ServiceOptions options;
  options.max_concurrent_streams = 1;
  Start(options);
  // Stream 1 sends its header and then waits, holding the only slot.
  auto ctx1 = Context();
  v1::IngestReply reply1;
  auto writer1 = stub_->Ingest(ctx1.get(), &reply1);
  v1::IngestRequest first;
  first.mutable_header()->set_file_name("held.bvh");
  *first.mutable_header()->mutable_fit() = FastFit();
  ASSERT_TRUE(writer1->Write(first));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (service_->active_streams() < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(service_->active_streams(), 1);

  v1::IngestReply reply2;
  grpc::Status st = UploadBvh("other.bvh", MakeBvh(1.0, 30.0, 60), &reply2);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_CONTAINS(st.error_message(), "concurrent streams");
  // Unary calls are not streams.
  auto ctx = Context();
  v1::StatsReply stats;
  EXPECT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());

  v1::IngestRequest piece;
  piece.set_chunk(MakeBvh(1.0, 30.0, 60));
  ASSERT_TRUE(writer1->Write(piece));
  writer1->WritesDone();
  st = writer1->Finish();
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(reply1.motion().name(), "held");
  EXPECT_EQ(service_->active_streams(), 0);
  st = UploadBvh("other.bvh", MakeBvh(1.0, 30.0, 60), &reply2);
  EXPECT_TRUE(st.ok()) << st.error_message();
}

TEST_F(ServiceTest, ExpiredDeadlineIsDeadlineExceeded) {
  Start();
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() - std::chrono::seconds(1));
  v1::QueryRequest q;
  q.mutable_clip()->set_file_name("late.bvh");
  q.mutable_clip()->set_data(MakeBvh(1.0, 30.0, 60));
  v1::QueryReply reply;
  grpc::Status st = stub_->Query(&ctx, q, &reply);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
}

TEST_F(ServiceTest, ConcurrentIngestsAllLand) {
  ServiceOptions options;
  options.fit_workers = 2;
  Start(options);
  constexpr int kStreams = 6;
  std::vector<grpc::Status> results(kStreams);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStreams; ++i) {
    threads.emplace_back([this, i, &results] {
      v1::IngestReply reply;
      results[i] = UploadBvh("c" + std::to_string(i) + ".bvh",
                             MakeBvh(0.8 + 0.2 * i, 20.0 + i, 90), &reply);
    });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kStreams; ++i) {
    EXPECT_TRUE(results[i].ok()) << i << ": " << results[i].error_message();
  }
  auto ctx = Context();
  v1::StatsReply stats;
  ASSERT_TRUE(stub_->Stats(ctx.get(), v1::StatsRequest(), &stats).ok());
  EXPECT_EQ(stats.motions(), kStreams);
}

// Unset fit_workers resolves to the default, which leaves a core to the
// queries on any machine with more than one.
TEST(FitWorkersTest, DefaultLeavesACoreForQueries) {
  std::string dir = testing_util::MakeTempDir("motiondb-fit-workers-test");
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(dir + "/db.sqlite", &store).ok());
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  {
    MotionDbService service(store.get(), ServiceOptions());
    EXPECT_EQ(service.fit_workers(), DefaultFitWorkers());
    EXPECT_GE(service.fit_workers(), 1);
    if (cpus > 1) {
      EXPECT_EQ(service.fit_workers(), cpus - 1);
    }
  }
  {
    ServiceOptions three;
    three.fit_workers = 3;
    MotionDbService service(store.get(), three);
    EXPECT_EQ(service.fit_workers(), 3);
  }
  store.reset();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

TEST(FitPriorityTest, NamesRoundTrip) {
  for (FitPriority p : {FitPriority::kIdle, FitPriority::kLow, FitPriority::kNormal}) {
    FitPriority parsed = FitPriority::kNormal;
    EXPECT_TRUE(ParseFitPriority(FitPriorityName(p), &parsed)) << FitPriorityName(p);
    EXPECT_EQ(parsed, p);
  }
  FitPriority parsed = FitPriority::kLow;
  EXPECT_FALSE(ParseFitPriority("IDLE", &parsed));
  EXPECT_FALSE(ParseFitPriority("", &parsed));
  EXPECT_FALSE(ParseFitPriority("nice", &parsed));
  EXPECT_EQ(parsed, FitPriority::kLow);
}

#ifdef __linux__
// Threads of this process whose scheduling satisfies `pred(tid)`.
template <typename Pred>
int CountThreads(Pred pred) {
  int n = 0;
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return -1;
  while (dirent* e = readdir(dir)) {
    const int tid = std::atoi(e->d_name);
    if (tid > 0 && pred(tid)) ++n;
  }
  closedir(dir);
  return n;
}
int IdleThreads() {
  return CountThreads([](int tid) { return sched_getscheduler(tid) == SCHED_IDLE; });
}
// The test's own nice value (Linux: the calling thread's).
int OwnNice() {
  errno = 0;
  const int nice = getpriority(PRIO_PROCESS, 0);
  return errno == 0 ? nice : 0;
}
// Threads at nice 19 while the test runs above it: the low pool's. Under
// `nice -n 19` every thread is there and none can be told apart.
int Nice19Threads() {
  return CountThreads([](int tid) {
    errno = 0;
    return getpriority(PRIO_PROCESS, static_cast<id_t>(tid)) == 19 && errno == 0;
  });
}

// Each priority: the pool's threads run at it (and no others do), and an
// ingest fitted on them lands and is queryable.
TEST_F(ServiceTest, IngestFitsOnThreadsOfEachPriority) {
  int round = 0;
  for (FitPriority priority :
       {FitPriority::kIdle, FitPriority::kLow, FitPriority::kNormal}) {
    SCOPED_TRACE(FitPriorityName(priority));
    Stop();
    const int idle_before = IdleThreads();
    const int low_before = Nice19Threads();
    ServiceOptions options;
    options.fit_workers = 3;
    options.fit_priority = priority;
    Start(options);
    EXPECT_EQ(IdleThreads() - idle_before, priority == FitPriority::kIdle ? 3 : 0);
    if (OwnNice() < 19) {
      EXPECT_EQ(Nice19Threads() - low_before, priority == FitPriority::kLow ? 3 : 0);
    }
    for (int i = 0; i < 2; ++i) {
      v1::IngestReply reply;
      const std::string name = "p" + std::to_string(round) + "_" + std::to_string(i);
      grpc::Status st =
          UploadBvh(name + ".bvh", MakeBvh(1.0 + 0.3 * i, 25.0, 120), &reply);
      ASSERT_TRUE(st.ok()) << st.error_message();
      EXPECT_FALSE(reply.skipped());
      EXPECT_EQ(reply.motion().name(), name);
      EXPECT_GT(reply.fit_seconds(), 0.0);
    }
    v1::QueryRequest q;
    q.set_motion("p" + std::to_string(round) + "_0");
    v1::QueryReply hits;
    grpc::Status st = Query(q, &hits);
    ASSERT_TRUE(st.ok()) << st.error_message();
    ASSERT_EQ(hits.hits_size(), 1);
    EXPECT_EQ(hits.hits(0).motion(), "p" + std::to_string(round) + "_1");
    ++round;
  }
  Stop();
  EXPECT_EQ(IdleThreads(), 0);  // the pools' threads are gone
}
#endif  // __linux__

// Real CMU data: two walks and a hop, streamed in 64 KiB chunks.
TEST_F(ServiceTest, RealBvhRoundTrip) {
  MOTIONDB_REQUIRE_DATA();
  Start();
  const std::vector<std::string> names = {"131_01", "131_02", "131_03"};
  for (const std::string& name : names) {
    std::string bytes;
    ASSERT_TRUE(ReadFileBytes(testing_util::DataPath("cmu_bvh_bvh11_131/" + name + ".bvh"),
                              &bytes).ok());
    v1::IngestHeader header;
    header.set_file_name(name + ".bvh");
    header.set_total_bytes(static_cast<int64_t>(bytes.size()));
    *header.mutable_fit() = FastFit();
    v1::IngestReply reply;
    grpc::Status st = Upload(header, bytes, 64 << 10, &reply);
    ASSERT_TRUE(st.ok()) << name << ": " << st.error_message();
    EXPECT_EQ(reply.motion().name(), name);
    EXPECT_EQ(reply.motion().point_names_size(), 31);
    EXPECT_GT(reply.fit_seconds(), 0.0);
    if (name == "131_01") {
      EXPECT_EQ(reply.motion().frames(), 994);
      EXPECT_NEAR(reply.motion().fps(), 120.0, 0.01);
      // Again: a skip.
      st = Upload(header, bytes, 64 << 10, &reply);
      ASSERT_TRUE(st.ok()) << st.error_message();
      EXPECT_TRUE(reply.skipped());
    }
  }
  v1::QueryRequest q;
  q.set_motion("131_01");
  v1::QueryReply qr;
  grpc::Status st = Query(q, &qr);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(qr.hits_size(), 2);
  for (const auto& hit : qr.hits()) EXPECT_NE(hit.motion(), "131_01");

  StoredMotion stored;
  ASSERT_TRUE(store_->GetMotion("131_01", &stored).ok());
  Eigen::MatrixXd expected;
  ASSERT_TRUE(ReconstructMotion(stored.model, &expected).ok());
  v1::ReconstructRequest r;
  r.set_motion("131_01");
  std::vector<v1::ReconstructChunk> chunks;
  st = Reconstruct(r, &chunks);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(chunks.size(), 4u);  // 994 frames / 256
  Eigen::MatrixXd got = Assemble(chunks, 31, 0, 256);
  ASSERT_EQ(got.rows(), 994);
  EXPECT_TRUE((got.array() == expected.array()).all());
}

}  // namespace
}  // namespace motiondb
