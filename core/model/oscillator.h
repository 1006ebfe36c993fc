// Nonlinear centers (paper eq. 9-11): q'' + z f(q) = 0, q(0) = 0,
// q'(0) = p0. The solution is periodic with a period T(z) given by the
// energy integral; z is the control parameter a switching module sets.
#ifndef MOTIONDB_CORE_MODEL_OSCILLATOR_H_
#define MOTIONDB_CORE_MODEL_OSCILLATOR_H_

#include <vector>

#include "core/base/status.h"

namespace motiondb {

struct NonlinearOscillator {
  enum class Kind { kHarmonic, kSine, kCubic };
  Kind kind = Kind::kSine;
  double a = 1.0;   // kCubic: f(q) = a q - b q^3
  double b = 0.1;
  double p0 = 1.0;  // initial velocity q'(0)

  // f(q) and its antiderivative F(q) with F(0) = 0.
  double Force(double q) const;
  double Potential(double q) const;
};

// Period T(z) from the motion integral E = p0^2/2 = p^2/2 + z F(q):
// T = 4 * integral_0^qmax dq / sqrt(2 (E - z F(q))), evaluated with the
// substitution q = qmax sin(phi) (no endpoint singularity).
// InvalidArgument when z <= 0 or the orbit is not a closed oscillation
// (the pendulum goes over the top; the cubic escapes its well).
Status OscillatorPeriod(const NonlinearOscillator& osc, double z, double* period);

// The control z that gives angular frequency `omega` (the inverse map
// z -> omega used to hit a target frequency), by bisection in log z.
Status ControlForFrequency(const NonlinearOscillator& osc, double omega, double* z);

// One classic RK4 step of q' = p, p' = acc(q) over dt, in place; the one
// integrator of the simulated centers and of the nonlinear centers' orbits
// (core/model/center_orbit.h).
template <class Acceleration>
inline void Rk4Step(const Acceleration& acc, double dt, double* q, double* p) {
  const double k1q = *p, k1p = acc(*q);
  const double k2q = *p + 0.5 * dt * k1p, k2p = acc(*q + 0.5 * dt * k1q);
  const double k3q = *p + 0.5 * dt * k2p, k3p = acc(*q + 0.5 * dt * k2q);
  const double k4q = *p + dt * k3p, k4p = acc(*q + dt * k3q);
  *q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
  *p += dt / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
}

// Fixed-step RK4 of q'' = -z f(q) from q = 0, p = p0; samples q at
// every step (steps + 1 values including t = 0).
std::vector<double> SimulateOscillator(const NonlinearOscillator& osc, double z,
                                       double dt, int steps);

// Period measured from a simulated trajectory: mean spacing of upward
// zero crossings, linearly interpolated. 0 when fewer than 2 crossings.
double MeasuredPeriod(const std::vector<double>& q, double dt);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_OSCILLATOR_H_
