#include "core/model/generator.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

constexpr double kSpeed = 1200.0;  // mm/s forward along x
constexpr double kCycleHz = 0.9;

// Two points walking forward: a 0.9 Hz cycle (with a harmonic) on top of a
// constant forward speed.
double Truth(int point, int axis, double t) {
  const double w = 2 * M_PI * kCycleHz;
  const double side = point == 0 ? 1.0 : -1.0;
  switch (axis) {
    case 0: return kSpeed * t + side * 150 * std::sin(w * t) + 20 * std::cos(2 * w * t);
    case 1: return 900 + 40 * std::cos(2 * w * t + side);
    default: return side * 100 + 30 * std::sin(w * t + 0.5);
  }
}

Motion Walk(double fps, int frames) {
  Motion m;
  m.name = "walk";
  m.fps = fps;
  m.point_names = {"lfoot", "rfoot"};
  m.point_parts = {4, 5};
  m.positions.resize(frames, 6);
  for (int f = 0; f < frames; ++f)
    for (int k = 0; k < 2; ++k)
      for (int a = 0; a < 3; ++a) m.positions(f, 3 * k + a) = Truth(k, a, f / fps);
  return m;
}

FitOptions Options() {
  FitOptions o;
  o.oscillators = 1;
  o.satellites = 24;
  return o;
}

TEST(GeneratorTest, FindsTheCycleAndTheDrift) {
  const Motion m = Walk(60, 360);
  GeneratorModel g;
  ASSERT_TRUE(FitGenerator(m, Options(), &g).ok());
  EXPECT_EQ(g.kind, GeneratorKind::kRhythm);
  ASSERT_EQ(g.rhythm.frequencies_hz.size(), 1u);
  EXPECT_NEAR(g.rhythm.frequencies_hz[0], kCycleHz, 0.01);
  EXPECT_NEAR(g.drift_mm_per_s(0), kSpeed, 15.0);
  EXPECT_NEAR(g.drift_mm_per_s(3), kSpeed, 15.0);
  EXPECT_NEAR(g.drift_mm_per_s(1), 0.0, 15.0);
}

TEST(GeneratorTest, ExtendContinuesTheDrift) {
  const double fps = 60;
  const Motion m = Walk(fps, 360);
  Motion out;
  ASSERT_TRUE(ExtendMotion(m, Options(), 2.0, &out).ok());
  ASSERT_EQ(out.frames(), 360 + 120);
  EXPECT_EQ(out.points(), 2);
  EXPECT_EQ(out.fps, fps);
  // The continuation follows the walk: forward, not back to the start.
  double max_err = 0.0;
  for (int f = 360; f < out.frames(); ++f)
    for (int k = 0; k < 2; ++k)
      for (int a = 0; a < 3; ++a)
        max_err = std::max(max_err, std::abs(out.positions(f, 3 * k + a) - Truth(k, a, f / fps)));
  EXPECT_LT(max_err, 30.0);
  EXPECT_GT(out.positions(out.frames() - 1, 0), m.positions(359, 0) + 0.9 * 2 * kSpeed - 400);
}

TEST(GeneratorTest, JoinMeetsTheLastRecordedFrame) {
  Motion m = Walk(60, 300);
  // A recorded offset the periodic model cannot follow.
  for (int f = 280; f < 300; ++f) m.positions(f, 2) += 3.0 * (f - 280);
  Motion out;
  ASSERT_TRUE(ExtendMotion(m, Options(), 1.0, &out).ok());
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(out.positions(299, c), m.positions(299, c), 1e-6);
  // No jump across the join beyond a frame's motion.
  const double step = (out.positions.row(300) - out.positions.row(299)).cwiseAbs().maxCoeff();
  EXPECT_LT(step, 2 * kSpeed / 60 + 10);
}

TEST(GeneratorTest, PlayingFromAnyFrameMatchesOnePlay) {
  const Motion m = Walk(60, 300);
  GeneratorModel g;
  ASSERT_TRUE(FitGenerator(m, Options(), &g).ok());
  GeneratorState s0 = StateAtFrame(g, 0);
  Eigen::MatrixXd all, tail;
  ASSERT_TRUE(PlayGenerator(g, 1.0, 400, &s0, &all).ok());
  GeneratorState s1 = StateAtFrame(g, 250);
  ASSERT_TRUE(PlayGenerator(g, 1.0, 150, &s1, &tail).ok());
  EXPECT_LT((all.bottomRows(150) - tail).cwiseAbs().maxCoeff(), 1e-6);
  // Two plays in a row continue each other.
  GeneratorState s2 = StateAtFrame(g, 0);
  Eigen::MatrixXd a, b;
  ASSERT_TRUE(PlayGenerator(g, 1.0, 250, &s2, &a).ok());
  ASSERT_TRUE(PlayGenerator(g, 1.0, 150, &s2, &b).ok());
  EXPECT_LT((all.bottomRows(150) - b).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(GeneratorTest, TempoScalesFrequencyAndDrift) {
  const Motion m = Walk(60, 300);
  GeneratorModel g;
  ASSERT_TRUE(FitGenerator(m, Options(), &g).ok());
  GeneratorState fast = StateAtFrame(g, 0), slow = StateAtFrame(g, 0);
  Eigen::MatrixXd pf, ps;
  ASSERT_TRUE(PlayGenerator(g, 2.0, 100, &fast, &pf).ok());
  ASSERT_TRUE(PlayGenerator(g, 1.0, 200, &slow, &ps).ok());
  for (int r = 0; r < 100; ++r)
    EXPECT_LT((pf.row(r) - ps.row(2 * r)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_FALSE(PlayGenerator(g, 0.0, 10, &fast, &pf).ok());
  EXPECT_FALSE(PlayGenerator(g, 1.0, -1, &fast, &pf).ok());
}

TEST(GeneratorTest, LimitsAreInvalidArgument) {
  const Motion m = Walk(60, 120);
  Motion out;
  for (double s : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity(), kMaxGenerateSeconds + 1}) {
    const Status st = ExtendMotion(m, Options(), s, &out);
    EXPECT_TRUE(st.code() == Status::Code::kInvalidArgument) << s;
    EXPECT_NE(st.message().find("seconds"), std::string::npos) << st.message();
  }
  // Within the seconds limit but over the frame limit at a high rate.
  EXPECT_TRUE(CheckGenerateSeconds("--seconds", 500, 1000).code() == Status::Code::kInvalidArgument);
  EXPECT_TRUE(CheckGenerateSeconds("--seconds", 500, 120).ok());
  const Motion tiny = Walk(60, 10);
  EXPECT_TRUE(ExtendMotion(tiny, Options(), 1.0, &out).code() == Status::Code::kInvalidArgument);
}

TEST(GeneratorTest, ShortClipExtrapolatesTheLastPose) {
  const Motion m = Walk(60, 30);  // 0.5 s: two cycles would need 4 Hz
  Motion out;
  GeneratorModel g;
  ASSERT_TRUE(ExtendMotion(m, Options(), 0.5, &out, &g).ok());
  EXPECT_EQ(g.kind, GeneratorKind::kHold);
  EXPECT_EQ(g.rhythm_weight, 0.0);
  EXPECT_EQ(out.frames(), 60);
  // The continuation starts at the last recorded pose.
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(out.positions(29, c), m.positions(29, c), 1e-9);
  EXPECT_LT((out.positions.row(30) - m.positions.row(29)).cwiseAbs().maxCoeff(), 50.0);
}

// A body walking straight at a steady speed, raising its hand over the
// last half of the clip at 1200 mm/s.
Motion GlideAndReach(double fps, int frames) {
  Motion m;
  m.name = "reach";
  m.fps = fps;
  m.point_names = {"root", "lfoot", "rfoot", "lhand"};
  m.point_parts = {1, 4, 5, 2};
  const double offsets[4][3] = {{0, 0, 0}, {0, -900, 100}, {0, -900, -100}, {0, 200, 250}};
  const double half_s = 0.5 * frames / fps;
  m.positions.resize(frames, 12);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    for (int k = 0; k < 4; ++k) {
      m.positions(f, 3 * k) = 800 * t + offsets[k][0];
      m.positions(f, 3 * k + 1) = 1000 + offsets[k][1];
      m.positions(f, 3 * k + 2) = offsets[k][2];
    }
    m.positions(f, 10) += 1200 * std::max(0.0, t - half_s);
  }
  return m;
}

TEST(GeneratorTest, WithoutACycleTheBodyCarriesOnAndThePoseSettles) {
  const int frames = 60;  // 0.5 s at 120 fps: too short for two cycles
  const Motion m = GlideAndReach(120, frames);
  Motion out;
  GeneratorModel g;
  ASSERT_TRUE(ExtendMotion(m, Options(), 1.0, &out, &g).ok());
  EXPECT_EQ(g.rhythm_weight, 0.0);
  const Eigen::RowVectorXd last = m.positions.row(frames - 1);
  const Eigen::RowVectorXd end = out.positions.row(out.frames() - 1);
  // The root goes on forward, slowing, and stays at its height.
  EXPECT_GT(end(0), last(0) + 200);
  EXPECT_LT(end(0), last(0) + 800);
  EXPECT_NEAR(end(1), last(1), 5.0);
  // The raised hand comes back down towards the pose the clip mostly held.
  const double raised = last(10) - last(1), settled = end(10) - end(1);
  EXPECT_LT(settled, raised - 100);
  EXPECT_GT(settled, 200 - 10);
}

}  // namespace
}  // namespace motiondb
