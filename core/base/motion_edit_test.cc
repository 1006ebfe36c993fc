#include "core/base/motion_edit.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/body_frame.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

TEST(MotionEditTest, SliceKeepsEverythingButTheOtherFrames) {
  const Motion m = SynthMotion("walk", 2.0, 1, "walk");
  Motion part;
  ASSERT_TRUE(SliceMotion(m, 30, 90, &part).ok());
  EXPECT_EQ(part.frames(), 60);
  EXPECT_EQ(part.point_names, m.point_names);
  EXPECT_EQ(part.point_parts, m.point_parts);
  EXPECT_EQ(part.fps, m.fps);
  EXPECT_EQ(part.positions, m.positions.middleRows(30, 60));
  for (auto [a, b] : {std::pair{-1, 10}, std::pair{10, 10}, std::pair{0, 121}}) {
    const Status st = SliceMotion(m, a, b, &part);
    EXPECT_EQ(st.code(), Status::Code::kInvalidArgument) << a << ", " << b;
    EXPECT_NE(st.message().find("walk"), std::string::npos);
  }
}

TEST(MotionEditTest, ConcatenationCarriesTheRootAndBlendsTheJoin) {
  const Motion a = SynthMotion("walk", 3.0, 1, "a");
  const Motion b = SynthMotion("wave", 2.0, 2, "b");
  Motion m;
  std::vector<int> joins;
  ASSERT_TRUE(ConcatenateMotions({a, b, a}, ConcatOptions(), &m, &joins).ok());
  EXPECT_EQ(m.name, "a");
  EXPECT_EQ(m.frames(), a.frames() * 2 + b.frames());
  EXPECT_EQ(joins, (std::vector<int>{a.frames(), a.frames() + b.frames()}));
  EXPECT_EQ(m.positions.topRows(a.frames()), a.positions);
  // Positions stay continuous across each join: no step larger than the
  // largest step inside the clips.
  double largest_inside = 0, largest_at_join = 0;
  for (int r = 1; r < m.frames(); ++r) {
    const double step = (m.positions.row(r) - m.positions.row(r - 1)).cwiseAbs().maxCoeff();
    const bool near_join = std::abs(r - joins[0]) < 30 || std::abs(r - joins[1]) < 30;
    (near_join ? largest_at_join : largest_inside) =
        std::max(near_join ? largest_at_join : largest_inside, step);
  }
  EXPECT_LT(largest_at_join, 3 * largest_inside + 1.0);
  // The walk travels; the wave clip starts where the walk's root stopped
  // (horizontally), not back at its own recorded place.
  const BodyFrame whole = EstimateBodyFrame(m);
  Eigen::RowVector3d jump = whole.root.row(joins[0]) - whole.root.row(joins[0] - 1);
  jump -= jump.dot(whole.up.transpose()) * whole.up.transpose();
  EXPECT_LT(jump.norm(), 50.0);
}

TEST(MotionEditTest, ConcatenationRefusesMismatchedClips) {
  const Motion a = SynthMotion("walk", 1.0, 1, "a");
  Motion b = a;
  b.fps = 120;
  Motion m;
  std::vector<int> joins;
  Status st = ConcatenateMotions({a, b}, ConcatOptions(), &m, &joins);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("frame rate"), std::string::npos);
  b = a;
  b.point_names[3] = "Other";
  st = ConcatenateMotions({a, b}, ConcatOptions(), &m, &joins);
  EXPECT_NE(st.message().find("other points"), std::string::npos);
  EXPECT_EQ(ConcatenateMotions({}, ConcatOptions(), &m, &joins).code(),
            Status::Code::kInvalidArgument);
}

TEST(MotionEditTest, MirrorReflectsPositionsAndSwapsSides) {
  const Motion m = SynthMotion("walk", 2.0, 3, "walk");
  Motion mirrored;
  ASSERT_TRUE(MirrorMotion(m, &mirrored).ok());
  ASSERT_EQ(mirrored.frames(), m.frames());
  EXPECT_EQ(mirrored.point_names, m.point_names);
  const int swap[kNumBodyParts] = {0, 1, 3, 2, 5, 4};
  for (int k = 0; k < m.points(); ++k)
    EXPECT_EQ(mirrored.point_parts[k], m.point_parts[k] < 0 ? -1 : swap[m.point_parts[k]]);
  // One recording axis, horizontal, is negated; the others are as recorded.
  const BodyFrame frame = EstimateBodyFrame(m);
  int negated = -1;
  for (int a = 0; a < 3; ++a) {
    if (mirrored.positions.col(a) == -m.positions.col(a)) {
      EXPECT_EQ(negated, -1);
      negated = a;
    } else {
      EXPECT_EQ(mirrored.positions.col(a), m.positions.col(a)) << "axis " << a;
    }
  }
  ASSERT_GE(negated, 0);
  EXPECT_LT(std::fabs(frame.up(negated)), 0.5);
  // The mirror's own left (from its new right hip to its new left hip) is
  // the reflected left turned round.
  const BodyFrame mframe = EstimateBodyFrame(mirrored);
  Eigen::Vector3d want = frame.left.row(0).transpose();
  want(negated) = -want(negated);
  EXPECT_LT((mframe.left.row(0).transpose() + want).norm(), 1e-6);
  // Mirroring twice gives the recording back.
  Motion twice;
  ASSERT_TRUE(MirrorMotion(mirrored, &twice).ok());
  EXPECT_EQ(twice.point_parts, m.point_parts);
  EXPECT_LT((twice.positions - m.positions).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(MotionEditTest, RetimeInterpolatesAtTheNewSpeed) {
  const Motion m = SynthMotion("walk", 2.0, 1, "walk");
  ASSERT_EQ(m.frames(), 120);
  Motion fast;
  ASSERT_TRUE(RetimeMotion(m, 1.5, &fast).ok());
  EXPECT_EQ(fast.frames(), 80);  // round(119 / 1.5) + 1
  EXPECT_EQ(fast.fps, m.fps);
  EXPECT_EQ(fast.point_parts, m.point_parts);
  EXPECT_EQ(fast.positions.row(2), m.positions.row(3));
  const Eigen::RowVectorXd mid = 0.5 * (m.positions.row(1) + m.positions.row(2));
  EXPECT_LT((fast.positions.row(1) - mid).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(fast.positions.row(78), m.positions.row(117));
  const Eigen::RowVectorXd last = 0.5 * (m.positions.row(118) + m.positions.row(119));
  EXPECT_LT((fast.positions.row(79) - last).cwiseAbs().maxCoeff(), 1e-9);
  Motion same;
  ASSERT_TRUE(RetimeMotion(m, 1.0, &same).ok());
  EXPECT_EQ(same.positions, m.positions);
  for (double bad : {0.0, -1.0, std::nan("")})
    EXPECT_EQ(RetimeMotion(m, bad, &same).code(), Status::Code::kInvalidArgument) << bad;
}

}  // namespace
}  // namespace motiondb
