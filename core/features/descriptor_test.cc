#include "core/features/descriptor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/io/motion_io.h"
#include "core/synth/synth.h"

namespace motiondb {
namespace {

Motion SynthMotion(const std::string& style, uint64_t seed) {
  SynthStyleInfo info;
  EXPECT_TRUE(GetSynthStyleInfo(style, &info).ok());
  std::string text;
  EXPECT_TRUE(GenerateSynthBvh(style, info.min_tempo_hz, info.nominal_stride, 3,
                               60, seed, &text)
                  .ok());
  Motion m;
  EXPECT_TRUE(ParseMotion(text, style + ".bvh", ReadOptions(), &m).ok());
  return m;
}

TEST(DtwTest, IdenticalIsZeroAndWarpedCopyIsCloserThanOther) {
  std::vector<float> a, warped, other;
  for (int i = 0; i < 40; ++i) a.push_back(std::sin(i * 0.3f));
  // The same curve, its first half played at half speed.
  for (int i = 0; i < 60; ++i) {
    const double t = i < 40 ? i * 0.5 : 20 + (i - 40);
    warped.push_back(std::sin(t * 0.3));
  }
  for (int i = 0; i < 40; ++i) other.push_back(std::cos(i * 0.7f));
  EXPECT_DOUBLE_EQ(DtwDistance(a.data(), 40, a.data(), 40, 1), 0.0);
  const double dw = DtwDistance(a.data(), 40, warped.data(), 60, 1);
  const double dother = DtwDistance(a.data(), 40, other.data(), 40, 1);
  EXPECT_LT(dw, 0.05);
  EXPECT_GT(dother, 5 * dw);
  // Symmetric; a band can only make the alignment worse.
  EXPECT_NEAR(DtwDistance(warped.data(), 60, a.data(), 40, 1), dw, 1e-12);
  EXPECT_GE(DtwDistance(a.data(), 40, warped.data(), 60, 1, 2), dw);
}

TEST(DtwTest, EmptySideIsTheOthersMeanNorm) {
  const std::vector<float> a = {3, 4, 0, 0};  // rows (3, 4) and (0, 0)
  EXPECT_DOUBLE_EQ(DtwDistance(a.data(), 2, nullptr, 0, 2), 2.5);
  EXPECT_DOUBLE_EQ(DtwDistance(nullptr, 0, nullptr, 0, 2), 0.0);
}

TEST(PartTrajectoriesTest, HeadingAndPlaceDoNotMatter) {
  const Motion m = SynthMotion("wave", 5);
  // The same motion turned 70 degrees about the vertical (Y) and moved.
  Motion turned = m;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(70 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int f = 0; f < m.frames(); ++f)
    for (int k = 0; k < m.points(); ++k) {
      const Eigen::Vector3d p = m.positions.block<1, 3>(f, 3 * k).transpose();
      turned.positions.block<1, 3>(f, 3 * k) =
          (r * p + Eigen::Vector3d(1500, 0, -800)).transpose();
    }
  TrajectoryOptions o;
  PartTrajectories a, b;
  ASSERT_TRUE(ComputePartTrajectories(m.positions, m.point_parts, m.fps, o, &a).ok());
  ASSERT_TRUE(
      ComputePartTrajectories(turned.positions, turned.point_parts, m.fps, o, &b).ok());
  ASSERT_EQ(a.samples, 30);  // 3 s at 10 Hz
  for (int p = 0; p < kNumBodyParts; ++p) {
    ASSERT_EQ(a.parts[p].size(), 3u * a.samples) << BodyPartName(p);
    for (size_t i = 0; i < a.parts[p].size(); ++i)
      EXPECT_NEAR(a.parts[p][i], b.parts[p][i], 1e-4) << BodyPartName(p) << " " << i;
  }
  // Without heading normalisation the recording's axes show through.
  o.heading_normalise = false;
  ASSERT_TRUE(ComputePartTrajectories(m.positions, m.point_parts, m.fps, o, &a).ok());
  ASSERT_TRUE(
      ComputePartTrajectories(turned.positions, turned.point_parts, m.fps, o, &b).ok());
  const int arm = static_cast<int>(BodyPart::kRightArm);
  double diff = 0;
  for (size_t i = 0; i < a.parts[arm].size(); ++i)
    diff += std::abs(a.parts[arm][i] - b.parts[arm][i]);
  EXPECT_GT(diff / a.parts[arm].size(), 0.05);
}

TEST(PartTrajectoriesTest, WaveDiffersFromWalkInTheArmsMost) {
  const Motion wave = SynthMotion("wave", 3), walk = SynthMotion("walk", 3);
  PartTrajectories a, b;
  ASSERT_TRUE(ComputePartTrajectories(wave.positions, wave.point_parts, wave.fps,
                                      TrajectoryOptions(), &a).ok());
  ASSERT_TRUE(ComputePartTrajectories(walk.positions, walk.point_parts, walk.fps,
                                      TrajectoryOptions(), &b).ok());
  const auto d = PartDtwDistances(a, b);
  const double arms = std::max(d[static_cast<int>(BodyPart::kLeftArm)],
                               d[static_cast<int>(BodyPart::kRightArm)]);
  EXPECT_GT(arms, d[static_cast<int>(BodyPart::kHead)]);
  EXPECT_GT(arms, d[static_cast<int>(BodyPart::kTrunk)]);
}

TEST(PartTrajectoriesTest, RejectsBadInput) {
  PartTrajectories t;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(10, 6);
  EXPECT_FALSE(ComputePartTrajectories(x, {0}, 60, TrajectoryOptions(), &t).ok());
  EXPECT_FALSE(ComputePartTrajectories(x, {0, 1}, 0, TrajectoryOptions(), &t).ok());
  EXPECT_FALSE(ComputePartTrajectories(Eigen::MatrixXd::Zero(1, 6), {0, 1}, 60,
                                       TrajectoryOptions(), &t).ok());
  EXPECT_TRUE(ComputePartTrajectories(x, {0, 1}, 60, TrajectoryOptions(), &t).ok());
}

}  // namespace
}  // namespace motiondb
