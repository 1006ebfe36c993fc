#include "core/model/oscillator.h"

#include <cmath>
#include <string>

namespace motiondb {

double NonlinearOscillator::Force(double q) const {
  switch (kind) {
    case Kind::kHarmonic: return q;
    case Kind::kSine: return std::sin(q);
    case Kind::kCubic: return a * q - b * q * q * q;
  }
  return 0.0;
}

double NonlinearOscillator::Potential(double q) const {
  switch (kind) {
    case Kind::kHarmonic: return 0.5 * q * q;
    case Kind::kSine: {
      const double s = std::sin(0.5 * q);  // 1 - cos q without cancellation
      return 2.0 * s * s;
    }
    case Kind::kCubic: return 0.5 * a * q * q - 0.25 * b * q * q * q * q;
  }
  return 0.0;
}

namespace {

// Turning point: smallest q > 0 with z F(q) = E. Returns false when the
// potential never reaches E before its first maximum (no oscillation).
bool TurningPoint(const NonlinearOscillator& osc, double z, double energy,
                  double* qmax) {
  // Potential maximum bounds the search: pi for the pendulum,
  // sqrt(a/b) for the cubic well; harmonic is unbounded.
  double hi = 0.0;
  switch (osc.kind) {
    case NonlinearOscillator::Kind::kHarmonic:
      *qmax = std::sqrt(2.0 * energy / z);
      return true;
    case NonlinearOscillator::Kind::kSine: hi = M_PI; break;
    case NonlinearOscillator::Kind::kCubic:
      if (osc.a <= 0) return false;
      hi = osc.b > 0 ? std::sqrt(osc.a / osc.b) : 1e6;
      break;
  }
  if (z * osc.Potential(hi) <= energy) return false;
  double lo = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (z * osc.Potential(mid) < energy ? lo : hi) = mid;
  }
  *qmax = 0.5 * (lo + hi);
  return true;
}

}  // namespace

Status OscillatorPeriod(const NonlinearOscillator& osc, double z, double* period) {
  if (!(z > 0) || !std::isfinite(z))
    return Status::InvalidArgument("oscillator control z must be > 0");
  const double energy = 0.5 * osc.p0 * osc.p0;
  double qmax = 0.0;
  if (!TurningPoint(osc, z, energy, &qmax))
    return Status::InvalidArgument(
        "oscillator with z=" + std::to_string(z) +
        " does not oscillate (energy above the potential barrier)");
  // T = 4 int_0^{pi/2} qmax cos(phi) / sqrt(2 (E - z F(qmax sin phi))) dphi.
  // Near phi = pi/2 both numerator and denominator vanish linearly, so the
  // integrand stays finite; Gauss-Legendre nodes avoid the endpoint.
  static const double kNodes[] = {
      -0.9931285991850949, -0.9639719272779138, -0.9122344282513259,
      -0.8391169718222188, -0.7463319064601508, -0.6360536807265150,
      -0.5108670019508271, -0.3737060887154195, -0.2277858511416451,
      -0.0765265211334973, 0.0765265211334973,  0.2277858511416451,
      0.3737060887154195,  0.5108670019508271,  0.6360536807265150,
      0.7463319064601508,  0.8391169718222188,  0.9122344282513259,
      0.9639719272779138,  0.9931285991850949};
  static const double kWeights[] = {
      0.0176140071391521, 0.0406014298003869, 0.0626720483341091,
      0.0832767415767048, 0.1019301198172404, 0.1181945319615184,
      0.1316886384491766, 0.1420961093183820, 0.1491729864726037,
      0.1527533871307258, 0.1527533871307258, 0.1491729864726037,
      0.1420961093183820, 0.1316886384491766, 0.1181945319615184,
      0.1019301198172404, 0.0832767415767048, 0.0626720483341091,
      0.0406014298003869, 0.0176140071391521};
  // Composite rule over 16 panels of [0, pi/2].
  const int panels = 16;
  const double h = (M_PI / 2) / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double mid = (p + 0.5) * h;
    for (int i = 0; i < 20; ++i) {
      const double phi = mid + 0.5 * h * kNodes[i];
      const double q = qmax * std::sin(phi);
      const double kinetic2 = 2.0 * (energy - z * osc.Potential(q));
      if (kinetic2 <= 0) continue;
      sum += 0.5 * h * kWeights[i] * qmax * std::cos(phi) / std::sqrt(kinetic2);
    }
  }
  *period = 4.0 * sum;
  return Status::OK();
}

Status ControlForFrequency(const NonlinearOscillator& osc, double omega, double* z) {
  if (!(omega > 0) || !std::isfinite(omega))
    return Status::InvalidArgument("target frequency must be > 0");
  // omega(z) increases with z; bracket in log z, then bisect.
  double lo = 1e-8, hi = 1e8;
  auto omega_at = [&](double zz, double* w) {
    double t = 0;
    Status st = OscillatorPeriod(osc, zz, &t);
    if (!st.ok()) return false;
    *w = 2 * M_PI / t;
    return true;
  };
  double w = 0;
  // Too small z may not oscillate (energy over the barrier): move lo up,
  // then towards the barrier while it is still too fast (omega -> 0 there).
  while (!omega_at(lo, &w) && lo < hi) lo *= 2;
  if (lo > 1e-8) {
    double over = lo / 2;
    for (int i = 0; i < 200 && omega_at(lo, &w) && w > omega; ++i) {
      const double mid = 0.5 * (over + lo);
      (omega_at(mid, &w) ? lo : over) = mid;
    }
  }
  if (!omega_at(lo, &w) || w > omega)
    return Status::InvalidArgument("frequency " + std::to_string(omega) +
                                   " rad/s is below what this oscillator reaches");
  if (!omega_at(hi, &w) || w < omega)
    return Status::InvalidArgument("frequency " + std::to_string(omega) +
                                   " rad/s is above what this oscillator reaches");
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    omega_at(mid, &w);
    (w < omega ? lo : hi) = mid;
    if (hi / lo < 1 + 1e-13) break;
  }
  *z = std::sqrt(lo * hi);
  return Status::OK();
}

std::vector<double> SimulateOscillator(const NonlinearOscillator& osc, double z,
                                       double dt, int steps) {
  std::vector<double> out;
  out.reserve(steps + 1);
  double q = 0.0, p = osc.p0;
  out.push_back(q);
  auto acc = [&](double qq) { return -z * osc.Force(qq); };
  for (int s = 0; s < steps; ++s) {
    Rk4Step(acc, dt, &q, &p);
    out.push_back(q);
  }
  return out;
}

double MeasuredPeriod(const std::vector<double>& q, double dt) {
  std::vector<double> crossings;
  for (size_t i = 1; i < q.size(); ++i)
    if (q[i - 1] < 0 && q[i] >= 0)
      crossings.push_back((i - 1 + (-q[i - 1]) / (q[i] - q[i - 1])) * dt);
  if (crossings.size() < 2) return 0.0;
  return (crossings.back() - crossings.front()) / (crossings.size() - 1);
}

}  // namespace motiondb
