#include "core/model/center_orbit.h"

#include <algorithm>
#include <cmath>

#include "core/model/oscillator.h"

namespace motiondb {

Status CenterOrbit::Make(double p0, double freq_hz, CenterOrbit* orbit) {
  if (!(p0 > 0) || !std::isfinite(p0))
    return Status::InvalidArgument("nonlinear center p0 must be > 0");
  NonlinearOscillator osc;
  osc.kind = NonlinearOscillator::Kind::kSine;
  osc.p0 = p0;
  double z = 0.0;
  MOTIONDB_RETURN_IF_ERROR(ControlForFrequency(osc, 2.0 * M_PI * freq_hz, &z));
  CenterOrbit o;
  o.z_ = z;
  o.period_ = 1.0 / freq_hz;
  o.p0_ = p0;
  o.q_.resize(kSteps + 1);
  o.p_.resize(kSteps + 1);
  const double dt = o.period_ / kSteps;
  double q = 0.0, p = p0;
  auto acc = [z](double x) { return -z * std::sin(x); };
  o.q_[0] = q;
  o.p_[0] = p;
  for (int s = 1; s <= kSteps; ++s) {
    Rk4Step(acc, dt, &q, &p);
    o.q_[s] = q;
    o.p_[s] = p;
  }
  // Turning point from the energy: p0^2 / 2 = z (1 - cos qmax) = 2 z sin^2(qmax / 2).
  o.qmax_ = 2.0 * std::asin(std::min(1.0, p0 / (2.0 * std::sqrt(z))));
  *orbit = std::move(o);
  return Status::OK();
}

void CenterOrbit::StateAt(double phase, double* u, double* v) const {
  const double frac = phase - std::floor(phase);
  const double pos = std::min(frac * kSteps, static_cast<double>(kSteps));
  const int i = std::min(static_cast<int>(pos), kSteps - 1);
  const double s = pos - i;
  // Cubic Hermite in time on [t_i, t_i + dt]: dq/dt = p, dp/dt = -z sin q.
  const double dt = period_ / kSteps;
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  const double q0 = q_[i], q1 = q_[i + 1], p0 = p_[i], p1 = p_[i + 1];
  const double q = h00 * q0 + h10 * dt * p0 + h01 * q1 + h11 * dt * p1;
  const double p = h00 * p0 - h10 * dt * z_ * std::sin(q0) + h01 * p1 -
                   h11 * dt * z_ * std::sin(q1);
  *u = q / qmax_;
  *v = p / p0_;
}

std::vector<double> CenterP0Candidates(double slowest_hz) {
  // Pendulum of amplitude a: omega = pi sqrt(z) / (2 K(k)), k = sin(a / 2),
  // and the energy p0^2 / 2 = z (1 - cos a) gives p0 = 2 sqrt(z) k.
  std::vector<double> out;
  for (double a : {0.5 * M_PI, 0.75 * M_PI, 0.9 * M_PI}) {
    const double k = std::sin(0.5 * a);
    const double sqrt_z = 2.0 * (2.0 * M_PI * slowest_hz) * std::comp_ellint_1(k) / M_PI;
    out.push_back(2.0 * sqrt_z * k);
  }
  return out;
}

}  // namespace motiondb
