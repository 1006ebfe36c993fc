#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

// Float C3D holds positions to float precision: ~1e-7 relative.
void ExpectSamePositions(const Eigen::MatrixXd& want, const Eigen::MatrixXd& got) {
  ASSERT_EQ(want.rows(), got.rows());
  ASSERT_EQ(want.cols(), got.cols());
  for (Eigen::Index r = 0; r < want.rows(); ++r) {
    for (Eigen::Index c = 0; c < want.cols(); ++c) {
      if (std::isnan(want(r, c))) {
        ASSERT_TRUE(std::isnan(got(r, c))) << r << "," << c;
      } else {
        ASSERT_NEAR(got(r, c), want(r, c), 1e-6 * std::abs(want(r, c)) + 1e-6)
            << r << "," << c;
      }
    }
  }
}

TEST(C3dWriterTest, RealMotionRoundTripsThroughOurReader) {
  MOTIONDB_REQUIRE_DATA();
  Motion m;
  ASSERT_TRUE(ReadMotionFile(
                  testing_util::DataPath("cmu_bvh_bvh11_131/131_03.bvh"),
                  ReadOptions(), &m)
                  .ok());
  // Missing samples: one point in a run of frames, and a whole frame.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int f = 10; f < 20; ++f) m.positions.block(f, 6, 1, 3).setConstant(nan);
  m.positions.row(30).setConstant(nan);
  const std::string path = testing_util::MakeTempDir("c3dw") + "/out.c3d";
  Status s = WritePositionsC3d(path, m.point_names, m.fps, m.positions);
  ASSERT_TRUE(s.ok()) << s.ToString();
  Motion back;
  s = ReadMotionFile(path, ReadOptions(), &back);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(back.source_format, "c3d");
  EXPECT_EQ(back.point_names, m.point_names);
  EXPECT_EQ(back.point_parts, m.point_parts);
  EXPECT_FLOAT_EQ(back.fps, m.fps);
  ExpectSamePositions(m.positions, back.positions);
}

// Writes `points` x `frames` of a ramp, reads it back, compares.
void RoundTripRamp(int points, int frames, double fps) {
  std::vector<std::string> names;
  for (int k = 0; k < points; ++k) names.push_back("M" + std::to_string(k));
  Eigen::MatrixXd pos(frames, 3 * points);
  for (int f = 0; f < frames; ++f)
    for (int c = 0; c < 3 * points; ++c) pos(f, c) = (f % 97) + 0.25 * c;
  const std::string path = testing_util::MakeTempDir("c3dw") + "/ramp.c3d";
  Status s = WritePositionsC3d(path, names, fps, pos);
  ASSERT_TRUE(s.ok()) << s.ToString();
  Motion back;
  s = ReadMotionFile(path, ReadOptions(), &back);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(back.point_names, names);
  EXPECT_EQ(back.frames(), frames);
  EXPECT_EQ(back.fps, fps);
  ExpectSamePositions(pos, back.positions);
}

TEST(C3dWriterTest, ManyLabelsSpillIntoLabels2) {
  // A parameter holds at most 255 strings: 300 points need LABELS2.
  RoundTripRamp(300, 20, 100.0);
}

TEST(C3dWriterTest, LongMotionsStateFramesAsFloat) {
  // 70000 frames fit neither the 16-bit header nor an int16 POINT:FRAMES.
  RoundTripRamp(1, 70000, 200.0);
}

TEST(C3dWriterTest, RejectsWhatC3dCannotHold) {
  const std::string dir = testing_util::MakeTempDir("c3dw");
  Eigen::MatrixXd pos = Eigen::MatrixXd::Zero(5, 6);
  EXPECT_EQ(WritePositionsC3d(dir + "/a.c3d", {"a"}, 100, pos).code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(WritePositionsC3d(dir + "/a.c3d", {"a", "b"}, 0, pos).code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(WritePositionsC3d(dir + "/a.c3d", {}, 100, Eigen::MatrixXd(5, 0))
                .code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(WritePositionsC3d(dir + "/no/such/dir/a.c3d", {"a", "b"}, 100, pos)
                .code(),
            Status::Code::kIOError);
}

TEST(C3dWriterTest, GivenResidualsAreWrittenAndReadBack) {
  const std::string dir = testing_util::MakeTempDir("c3dw");
  Eigen::MatrixXd pos(3, 6);
  pos << 1, 2, 3, 4, 5, 6,  //
      7, 8, 9, NAN, NAN, NAN,  //
      10, 11, 12, 13, 14, 15;
  Eigen::MatrixXf res(3, 2);
  res << 0.0f, 3.5f,  //
      1234.0f, 0.0f,  //
      7.0f, 0.25f;
  const std::string path = dir + "/r.c3d";
  ASSERT_TRUE(WritePositionsC3d(path, {"a", "b"}, 100, pos, &res).ok());
  Motion m;
  Eigen::MatrixXf back;
  ASSERT_TRUE(ReadMotionFileWithResiduals(path, ReadOptions(), &m, &back).ok());
  ExpectSamePositions(pos, m.positions);
  ASSERT_EQ(back.rows(), 3);
  ASSERT_EQ(back.cols(), 2);
  EXPECT_EQ(back(0, 0), 0.0f);
  EXPECT_EQ(back(0, 1), 3.5f);
  EXPECT_EQ(back(1, 0), 1234.0f);
  EXPECT_TRUE(std::isnan(back(1, 1)));  // missing sample
  EXPECT_EQ(back(2, 1), 0.25f);
  // Without residuals every valid sample reads back with residual 0.
  ASSERT_TRUE(WritePositionsC3d(path, {"a", "b"}, 100, pos).ok());
  ASSERT_TRUE(ReadMotionFileWithResiduals(path, ReadOptions(), &m, &back).ok());
  EXPECT_EQ(back(0, 1), 0.0f);
  // An invalid residual for a recorded sample is refused.
  res(2, 0) = -1.0f;
  const Status st = WritePositionsC3d(path, {"a", "b"}, 100, pos, &res);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("frame 2, point 0"), std::string::npos)
      << st.message();
  // Other formats have no residuals.
  ASSERT_TRUE(WritePositionsCsv(dir + "/r.csv", {"a", "b"}, 100, pos).ok());
  ASSERT_TRUE(
      ReadMotionFileWithResiduals(dir + "/r.csv", ReadOptions(), &m, &back).ok());
  EXPECT_EQ(back.size(), 0);
}

}  // namespace
}  // namespace motiondb
