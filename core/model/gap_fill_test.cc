#include "core/model/gap_fill.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Four points on a rigid body moving and turning, one more swinging.
Motion RigidTake(int frames) {
  Motion m;
  m.name = "rigid";
  m.fps = 100.0;
  m.point_names = {"a", "b", "c", "d", "swing"};
  m.point_parts.assign(5, -1);
  m.positions.resize(frames, 15);
  const double body[4][3] = {{0, 0, 0}, {100, 0, 0}, {0, 120, 0}, {0, 0, 90}};
  for (int f = 0; f < frames; ++f) {
    const double t = f / m.fps, angle = 0.8 * std::sin(1.3 * t);
    const double c = std::cos(angle), s = std::sin(angle);
    for (int p = 0; p < 4; ++p) {
      const double* q = body[p];
      m.positions(f, 3 * p) = c * q[0] - s * q[1] + 500 * std::sin(0.5 * t);
      m.positions(f, 3 * p + 1) = s * q[0] + c * q[1] + 40 * t;
      m.positions(f, 3 * p + 2) = q[2] + 900;
    }
    m.positions(f, 12) = 300 * std::sin(2.1 * t);
    m.positions(f, 13) = 200 * std::cos(1.7 * t);
    m.positions(f, 14) = 1000 + 50 * std::sin(3.0 * t);
  }
  return m;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

TEST(GapFillTest, FillsGapsAndKeepsRecordedSamplesBitForBit) {
  for (FillMethod method : {FillMethod::kCombined, FillMethod::kLinear,
                            FillMethod::kCubicSpline, FillMethod::kIterativeSvd}) {
    SCOPED_TRACE(FillMethodName(method));
    Motion m = RigidTake(600);
    m.positions.block(100, 0, 50, 3).setConstant(kNaN);  // a: 50 frames
    m.positions.block(0, 6, 20, 3).setConstant(kNaN);    // c: at the start
    m.positions.block(590, 9, 10, 3).setConstant(kNaN);  // d: at the end
    m.positions(300, 13) = kNaN;                         // swing: y only
    const Eigen::MatrixXd before = m.positions;
    GapFillOptions options;
    options.method = method;
    GapFillReport report;
    ASSERT_TRUE(FillGaps(options, &m, &report).ok());
    EXPECT_EQ(report.gaps, 4);
    EXPECT_EQ(report.filled_samples, 50 + 20 + 10 + 1);
    EXPECT_EQ(report.longest_gap_frames, 50);
    EXPECT_TRUE(report.points_without_data.empty());
    ASSERT_TRUE(m.positions.allFinite());
    for (Eigen::Index f = 0; f < before.rows(); ++f) {
      for (Eigen::Index c = 0; c < before.cols(); ++c) {
        if (!std::isnan(before(f, c))) {
          ASSERT_TRUE(SameBits(before(f, c), m.positions(f, c))) << f << "," << c;
        }
      }
    }
  }
}

TEST(GapFillTest, RigidClusterRecoversLongGapOnRigidBody) {
  const Motion truth = RigidTake(1000);
  Motion m = truth;
  m.positions.block(400, 0, 150, 3).setConstant(kNaN);  // 1.5 s of point a
  GapFillReport report;
  ASSERT_TRUE(FillGaps(GapFillOptions(), &m, &report).ok());
  double worst = 0.0;
  for (int f = 400; f < 550; ++f) {
    worst = std::max(worst, (m.positions.block<1, 3>(f, 0) -
                             truth.positions.block<1, 3>(f, 0)).norm());
  }
  EXPECT_LT(worst, 0.5);  // exact up to rounding on a rigid body
}

TEST(GapFillTest, PointWithoutDataStaysMissingAndIsReported) {
  Motion m = RigidTake(200);
  m.positions.middleCols(12, 3).setConstant(kNaN);
  m.positions(10, 0) = kNaN;
  GapFillReport report;
  ASSERT_TRUE(FillGaps(GapFillOptions(), &m, &report).ok());
  EXPECT_EQ(report.points_without_data, std::vector<std::string>{"swing"});
  EXPECT_EQ(report.filled_samples, 1);
  EXPECT_TRUE(m.positions.middleCols(12, 3).array().isNaN().all());
  EXPECT_TRUE(m.positions.leftCols(12).allFinite());
}

TEST(GapFillTest, RejectsAllMissingAndInfinite) {
  Motion m = RigidTake(50);
  m.positions.setConstant(kNaN);
  GapFillReport report;
  Status s = FillGaps(GapFillOptions(), &m, &report);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("no point has a recorded sample"), std::string::npos);
  m = RigidTake(50);
  m.positions(7, 4) = std::numeric_limits<double>::infinity();
  s = FillGaps(GapFillOptions(), &m, &report);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument) << s.ToString();
}

// Mean error (mm) of `method` on `count` gaps of `seconds` planted in the
// recorded samples of a real take.
double PlantedGapError(const Motion& take, double seconds, int count,
                       FillMethod method) {
  const int length = static_cast<int>(std::lround(seconds * take.fps));
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> point(0, take.points() - 1);
  std::uniform_int_distribution<int> start(1, take.frames() - length - 2);
  Motion holed = take;
  std::vector<std::pair<int, int>> gaps;
  for (int tries = 0; tries < 1000 && static_cast<int>(gaps.size()) < count; ++tries) {
    const int p = point(rng), s = start(rng);
    if (!holed.positions.block(s - 1, 3 * p, length + 2, 3).allFinite()) continue;
    holed.positions.block(s, 3 * p, length, 3).setConstant(kNaN);
    gaps.emplace_back(p, s);
  }
  GapFillOptions options;
  options.method = method;
  GapFillReport report;
  EXPECT_TRUE(FillGaps(options, &holed, &report).ok());
  double sum = 0.0;
  for (const auto& [p, s] : gaps) {
    for (int f = s; f < s + length; ++f) {
      sum += (holed.positions.block<1, 3>(f, 3 * p) -
              take.positions.block<1, 3>(f, 3 * p)).norm();
    }
  }
  return sum / (static_cast<double>(gaps.size()) * length);
}

// Floors above the errors measured when this was written (in comments).
// At 0.1 s every fill is within about a millimetre and the choice among
// them is noisy: this take's ten gaps are one where the spline wins.
TEST(GapFillTest, PlantedGapAccuracyOnRealMarkers) {
  MOTIONDB_REQUIRE_DATA();
  Motion take;
  ASSERT_TRUE(ReadMotionFile(testing_util::DataPath("numediart_mocaprecovery/85_02.c3d"),
                             ReadOptions(), &take)
                  .ok());
  struct Case {
    double seconds, max_error_mm, max_ratio;
  };
  // Measured (10 gaps, seed 7): 0.1 s 1.01 mm (1.55x the spline's 0.65).
  for (const Case& c : {Case{0.1, 2.0, 2.0}, Case{1.0, 80.0, 0.5}}) {
    SCOPED_TRACE(c.seconds);
    const double combined = PlantedGapError(take, c.seconds, 10, FillMethod::kCombined);
    double best = std::numeric_limits<double>::infinity();
    for (FillMethod b : {FillMethod::kLinear, FillMethod::kCubicSpline,
                         FillMethod::kIterativeSvd}) {
      best = std::min(best, PlantedGapError(take, c.seconds, 10, b));
    }
    EXPECT_LT(combined, c.max_error_mm);
    EXPECT_LT(combined, c.max_ratio * best) << "best baseline " << best;
    std::printf("%.1f s gaps: combined %.2f mm, best baseline %.2f mm\n",
                c.seconds, combined, best);
  }
}

}  // namespace
}  // namespace motiondb
