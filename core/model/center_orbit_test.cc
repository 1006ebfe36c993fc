#include "core/model/center_orbit.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/model/basis.h"
#include "core/model/fit.h"
#include "core/model/oscillator.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

TEST(CenterOrbitTest, SmallSwingIsTheHarmonicState) {
  CenterOrbit orbit;
  ASSERT_TRUE(CenterOrbit::Make(1e-3, 1.3, &orbit).ok());
  for (double phase : {0.0, 0.1, 0.25, 0.6, 0.99, 3.7, -0.2}) {
    double u = 0, v = 0;
    orbit.StateAt(phase, &u, &v);
    EXPECT_NEAR(u, std::sin(2 * M_PI * phase), 1e-6) << phase;
    EXPECT_NEAR(v, std::cos(2 * M_PI * phase), 1e-6) << phase;
  }
}

TEST(CenterOrbitTest, WideSwingClosesAndLingersAtItsTurningPoints) {
  const double hz = 0.8;
  const std::vector<double> p0 = CenterP0Candidates(hz);
  ASSERT_EQ(p0.size(), 3u);
  CenterOrbit orbit;
  ASSERT_TRUE(CenterOrbit::Make(p0.back(), hz, &orbit).ok());
  double u0, v0, u1, v1, uq, vq;
  orbit.StateAt(0.0, &u0, &v0);
  orbit.StateAt(1.0 - 1e-12, &u1, &v1);
  orbit.StateAt(0.25, &uq, &vq);
  EXPECT_NEAR(u0, 0.0, 1e-12);
  EXPECT_NEAR(v0, 1.0, 1e-12);
  EXPECT_NEAR(u1, 0.0, 1e-4);  // one period later: back to the start
  EXPECT_NEAR(v1, 1.0, 1e-4);
  EXPECT_NEAR(uq, 1.0, 1e-4);  // the turning point at a quarter period
  EXPECT_NEAR(vq, 0.0, 1e-3);
  // A pendulum of 0.9 pi swing spends longer near its turning point than a
  // harmonic center: at phase 0.125 it is already further out.
  double u, v;
  orbit.StateAt(0.125, &u, &v);
  EXPECT_GT(u, std::sin(2 * M_PI * 0.125) + 0.05);
}

TEST(CenterOrbitTest, ControlReachesSlowFrequenciesNearTheSeparatrix) {
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kSine;
  osc.p0 = 1.0;
  double z = 0, period = 0;
  const double omega = 2 * M_PI * 0.05;  // slower than z = 2 * p0^2/4 gives
  ASSERT_TRUE(ControlForFrequency(osc, omega, &z).ok());
  ASSERT_TRUE(OscillatorPeriod(osc, z, &period).ok());
  EXPECT_NEAR(2 * M_PI / period, omega, 1e-6 * omega);
}

BasisSpec Spec(BasisKind kind, CenterKind centers) {
  BasisSpec s;
  s.kind = kind;
  s.oscillators = 2;
  s.per_axis = 5;
  s.sharpness = 2.0;
  s.centers = centers;
  s.center_p0 = CenterP0Candidates(0.4)[1];
  return s;
}

// EvaluateBasisAtPhases with phases f * t is EvaluateBasis at t: up to
// rounding for harmonic centers, exactly for nonlinear ones.
TEST(CenterOrbitTest, PhaseEvaluationMatchesTimeEvaluation) {
  const std::vector<double> freqs = {0.4, 1.1};
  Eigen::VectorXd t(50);
  for (int i = 0; i < t.size(); ++i) t(i) = 0.037 * i;
  Eigen::MatrixXd phases(t.size(), 2), f(t.size(), 2);
  for (int i = 0; i < t.size(); ++i)
    for (int k = 0; k < 2; ++k) {
      phases(i, k) = freqs[k] * t(i);
      f(i, k) = freqs[k];
    }
  for (BasisKind kind : {BasisKind::kTorus, BasisKind::kPaperRbf, BasisKind::kHarmonic,
                         BasisKind::kPolynomial}) {
    Eigen::MatrixXd by_time, by_phase;
    const BasisSpec h = Spec(kind, CenterKind::kHarmonic);
    EvaluateBasis(h, freqs, t, &by_time);
    EvaluateBasisAtPhases(h, phases, Eigen::MatrixXd::Zero(t.size(), 2), &by_phase);
    ASSERT_EQ(by_time.rows(), by_phase.rows());
    ASSERT_EQ(by_time.cols(), by_phase.cols());
    EXPECT_LT((by_time - by_phase).cwiseAbs().maxCoeff(), 1e-12) << BasisKindName(kind);
    const BasisSpec n = Spec(kind, CenterKind::kPendulum);
    EvaluateBasis(n, freqs, t, &by_time);
    EvaluateBasisAtPhases(n, phases, f, &by_phase);
    EXPECT_TRUE(by_time == by_phase) << BasisKindName(kind);
  }
}

// The nonlinear torus basis tends to the harmonic one as the swing shrinks.
TEST(CenterOrbitTest, NonlinearTorusTendsToTheHarmonicTorus) {
  Eigen::VectorXd t(40);
  for (int i = 0; i < t.size(); ++i) t(i) = 0.05 * i;
  BasisSpec h = Spec(BasisKind::kTorus, CenterKind::kHarmonic);
  BasisSpec n = h;
  n.centers = CenterKind::kPendulum;
  n.center_p0 = 1e-3;
  Eigen::MatrixXd a, b;
  EvaluateBasis(h, {0.5, 1.5}, t, &a);
  EvaluateBasis(n, {0.5, 1.5}, t, &b);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-5);
  n.center_p0 = CenterP0Candidates(0.5)[2];
  EvaluateBasis(n, {0.5, 1.5}, t, &b);
  EXPECT_GT((a - b).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(CenterOrbitTest, FitWithNonlinearCentersReconstructsExactly) {
  const Motion m = testing_util::SynthMotion("walk", 3.0, 7, "walk");
  FitOptions o;
  o.satellites = 36;
  o.centers = CenterKind::kPendulum;
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  ASSERT_EQ(model.segments.size(), 1u);
  const SegmentModel& seg = model.segments[0];
  EXPECT_EQ(seg.basis.centers, CenterKind::kPendulum);
  EXPECT_GT(seg.basis.center_p0, 0.0);
  Eigen::MatrixXd a, b;
  ASSERT_TRUE(ReconstructMotion(model, &a).ok());
  ASSERT_TRUE(ReconstructMotion(model, &b).ok());
  EXPECT_TRUE(a == b);
  EXPECT_LT(model.mpjpe_mm, 50.0);
}

}  // namespace
}  // namespace motiondb
