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

}  // namespace
}  // namespace motiondb
