#include "core/model/switching.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/model/fit.h"

namespace motiondb {
namespace {

TEST(SwitchingTest, HasMStableRestPointsInLemmaIntervals) {
  for (int m : {2, 3, 5}) {
    const double beta = 0.3;
    SwitchingModule s;
    ASSERT_TRUE(DesignSwitchingModule(m, beta, 0.1, 40.0, &s).ok());
    std::vector<RestPoint> rest = SwitchingRestPoints(s, -1.0, m + 2.0);
    std::vector<double> stable;
    for (const RestPoint& r : rest)
      if (r.stable) stable.push_back(r.z);
    ASSERT_EQ(static_cast<int>(stable.size()), m) << "m=" << m;
    for (int j = 1; j <= m; ++j) {
      EXPECT_GT(stable[j - 1], j - 1 + beta) << "m=" << m << " j=" << j;
      EXPECT_LT(stable[j - 1], j + beta) << "m=" << m << " j=" << j;
    }
    // The full system started near each rest point settles on it.
    for (int j = 0; j < m; ++j) {
      Eigen::VectorXd state = Eigen::VectorXd::Zero(m + 1);
      state(m) = stable[j] + 0.2;
      std::vector<double> z = SimulateSwitching(s, &state, 0.01, 20000, {});
      EXPECT_NEAR(z.back(), stable[j], 1e-3) << "m=" << m << " j=" << j;
    }
  }
}

TEST(SwitchingTest, StrongDampingLeavesOneRestPointNearZero) {
  // Lemma 1 (ii): for large xi the module has a single equilibrium near 0.
  SwitchingModule s;
  ASSERT_TRUE(DesignSwitchingModule(3, 0.3, 0.1, 40.0, &s).ok());
  s.xi = 50.0;
  std::vector<RestPoint> rest = SwitchingRestPoints(s, -1.0, 5.0);
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_TRUE(rest[0].stable);
  EXPECT_LT(std::fabs(rest[0].z), 0.1);
}

TEST(SwitchingTest, PulseSwitchesPrimitiveWithContinuousTrajectory) {
  // Two primitives: the same point oscillating slowly and widely, then
  // fast and narrowly.
  auto primitive = [](double f_slow, double f_fast, double amp) {
    Motion m;
    m.name = "p";
    m.fps = 100;
    m.point_names = {"hand"};
    m.point_parts = {2};
    m.positions.resize(600, 3);
    for (int k = 0; k < 600; ++k) {
      const double t = k / 100.0;
      m.positions(k, 0) = amp * std::sin(2 * M_PI * f_fast * t);
      m.positions(k, 1) = 1000 + 0.3 * amp * std::cos(2 * M_PI * f_fast * t);
      m.positions(k, 2) = 0.2 * amp * std::sin(2 * M_PI * f_fast * t + f_slow);
    }
    // One oscillator: a periodic primitive whose network has seen its whole
    // phase circle, so it can be entered at any phase after a switch.
    FitOptions o;
    o.oscillators = 1;
    o.satellites = 16;
    MotionModel model;
    EXPECT_TRUE(FitMotion(m, o, &model).ok());
    return model.segments[0];
  };
  std::vector<SegmentModel> prims = {primitive(0.2, 0.8, 200), primitive(0.25, 2.0, 60)};
  SwitchingModule s;
  ASSERT_TRUE(DesignSwitchingModule(2, 0.3, 0.1, 40.0, &s).ok());
  std::vector<double> rest;
  for (const RestPoint& r : SwitchingRestPoints(s, -1.0, 4.0))
    if (r.stable) rest.push_back(r.z);
  ASSERT_EQ(rest.size(), 2u);
  const double dt = 0.01;
  const int steps = 1200;
  std::vector<double> input(steps, 0.0);
  for (int k = 400; k < 500; ++k) input[k] = 1.0;  // a 1 s pulse
  Eigen::VectorXd state = Eigen::VectorXd::Zero(3);
  state(2) = rest[0];
  std::vector<double> z = SimulateSwitching(s, &state, dt, steps, input);
  EXPECT_NEAR(z[399], rest[0], 1e-3);
  EXPECT_NEAR(z.back(), rest[1], 1e-2);
  Eigen::MatrixXd pos;
  ASSERT_TRUE(GenerateSwitchedMotion(prims, rest, z, dt, &pos).ok());
  // Continuous: no jump between consecutive frames larger than what the
  // faster primitive moves in one step (max speed ~ 2 pi f A).
  double max_step = 0;
  for (int k = 1; k < pos.rows(); ++k)
    max_step = std::max(max_step, (pos.row(k) - pos.row(k - 1)).norm());
  EXPECT_LT(max_step, 2 * M_PI * 0.8 * 200 * dt * 1.6);
  // Before the pulse the slow wide motion plays, after it the fast one:
  // compare x amplitude in the two windows.
  const double amp_before = pos.col(0).segment(100, 300).cwiseAbs().maxCoeff();
  const double amp_after = pos.col(0).segment(900, 300).cwiseAbs().maxCoeff();
  EXPECT_GT(amp_before, 150);
  EXPECT_LT(amp_after, 100);
}

}  // namespace
}  // namespace motiondb
