#include "core/model/oscillator.h"

#include <cmath>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

TEST(OscillatorTest, HarmonicPeriodIsTwoPiOverOmega) {
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kHarmonic;
  double t = 0;
  ASSERT_TRUE(OscillatorPeriod(osc, 4.0, &t).ok());
  EXPECT_NEAR(t, 2 * M_PI / 2.0, 1e-9);
}

TEST(OscillatorTest, PendulumPeriodMatchesSimulationAndLargeAmplitudeLaw) {
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kSine;
  osc.p0 = 1.5;  // amplitude ~ 97 degrees: far from the linear regime
  const double z = 2.0;
  double t = 0;
  ASSERT_TRUE(OscillatorPeriod(osc, z, &t).ok());
  // Exact pendulum law: T = 4 K(k) / sqrt(z), k = sin(theta0 / 2),
  // with E = p0^2/2 = z (1 - cos theta0).
  const double theta0 = std::acos(1 - osc.p0 * osc.p0 / (2 * z));
  const double k = std::sin(theta0 / 2);
  // K(k) by the arithmetic-geometric mean.
  double a = 1, g = std::sqrt(1 - k * k);
  for (int i = 0; i < 30; ++i) {
    const double an = (a + g) / 2;
    g = std::sqrt(a * g);
    a = an;
  }
  const double exact = 4 * (M_PI / (2 * a)) / std::sqrt(z);
  EXPECT_NEAR(t, exact, exact * 1e-6);
  const double dt = 1e-3;
  const std::vector<double> q = SimulateOscillator(osc, z, dt, 40000);
  EXPECT_NEAR(MeasuredPeriod(q, dt), t, t * 1e-5);
}

TEST(OscillatorTest, CubicPeriodMatchesSimulation) {
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kCubic;
  osc.a = 1.0;
  osc.b = 0.2;
  osc.p0 = 1.0;
  const double z = 1.3;
  double t = 0;
  ASSERT_TRUE(OscillatorPeriod(osc, z, &t).ok());
  const double dt = 1e-3;
  const std::vector<double> q = SimulateOscillator(osc, z, dt, 60000);
  EXPECT_NEAR(MeasuredPeriod(q, dt), t, t * 1e-5);
  // Softening spring: slower than the linearised oscillator.
  EXPECT_GT(t, 2 * M_PI / std::sqrt(z * osc.a));
}

TEST(OscillatorTest, InverseMapHitsTargetFrequency) {
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kSine;
  osc.p0 = 1.0;
  for (double hz : {0.3, 0.72, 1.5}) {
    const double omega = 2 * M_PI * hz;
    double z = 0;
    ASSERT_TRUE(ControlForFrequency(osc, omega, &z).ok()) << hz;
    double t = 0;
    ASSERT_TRUE(OscillatorPeriod(osc, z, &t).ok());
    EXPECT_NEAR(2 * M_PI / t, omega, omega * 1e-9);
    const double dt = 1e-3;
    const std::vector<double> q =
        SimulateOscillator(osc, z, dt, static_cast<int>(5 * t / dt));
    EXPECT_NEAR(MeasuredPeriod(q, dt), t, t * 1e-4);
  }
}

TEST(OscillatorTest, PendulumOverTheTopIsAnError) {
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kSine;
  osc.p0 = 3.0;  // E = 4.5 > 2 z for z = 1: it rotates, never returns
  double t = 0;
  EXPECT_EQ(OscillatorPeriod(osc, 1.0, &t).code(), Status::Code::kInvalidArgument);
}

}  // namespace
}  // namespace motiondb
