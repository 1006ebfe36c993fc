#include "core/basis.h"

#include <cmath>

namespace motiondb {

namespace {

bool DropsZeroOrder(BasisKind kind) {
  return kind == BasisKind::kHarmonic || kind == BasisKind::kPolynomial;
}

int IntPow(int base, int exp) {
  int r = 1;
  for (int i = 0; i < exp; ++i) r *= base;
  return r;
}

// One oscillator's factor: rows = times, cols = per_axis.
void AxisFactor(const BasisSpec& spec, double freq_hz, const Eigen::VectorXd& t,
                Eigen::MatrixXd* out) {
  const int m = spec.per_axis;
  const int rows = static_cast<int>(t.size());
  const double b = spec.sharpness;
  out->resize(rows, m);
  for (int r = 0; r < rows; ++r) {
    const double theta = 2.0 * M_PI * freq_hz * t(r);
    const double q = std::sin(theta);
    for (int j = 0; j < m; ++j) {
      double v = 0.0;
      switch (spec.kind) {
        case BasisKind::kTorus:
          v = std::exp(b * (std::cos(theta - 2.0 * M_PI * j / m) - 1.0));
          break;
        case BasisKind::kPaperRbf: {
          const double c = m > 1 ? -1.0 + 2.0 * j / (m - 1) : 0.0;
          const double d = b * (q - c);
          v = std::exp(-0.5 * d * d);
          break;
        }
        case BasisKind::kHarmonic:
          v = std::cos(b * j * q);
          break;
        case BasisKind::kPolynomial:
          v = std::pow(q, j);
          break;
      }
      (*out)(r, j) = v;
    }
  }
}

}  // namespace

int BasisSatellites(const BasisSpec& spec) {
  const int full = IntPow(spec.per_axis, spec.oscillators);
  return DropsZeroOrder(spec.kind) ? full - 1 : full;
}

void EvaluateBasis(const BasisSpec& spec, const std::vector<double>& freqs_hz,
                   const Eigen::VectorXd& t, Eigen::MatrixXd* phi) {
  const int n = spec.oscillators;
  const int m = spec.per_axis;
  const int rows = static_cast<int>(t.size());
  const int full = IntPow(m, n);
  const bool drop = DropsZeroOrder(spec.kind);
  std::vector<Eigen::MatrixXd> factors(n);
  for (int i = 0; i < n; ++i) AxisFactor(spec, freqs_hz[i], t, &factors[i]);
  phi->resize(rows, 1 + BasisSatellites(spec));
  phi->col(0).setOnes();
  // Row-wise Kronecker product of the factors, oscillator 0 slowest.
  int col = 1;
  std::vector<int> idx(n, 0);
  for (int flat = 0; flat < full; ++flat) {
    int rem = flat;
    bool all_zero = true;
    for (int i = n - 1; i >= 0; --i) {
      idx[i] = rem % m;
      rem /= m;
      if (idx[i] != 0) all_zero = false;
    }
    if (drop && all_zero) continue;
    Eigen::VectorXd v = factors[0].col(idx[0]);
    for (int i = 1; i < n; ++i) v.array() *= factors[i].col(idx[i]).array();
    phi->col(col++) = v;
  }
}

}  // namespace motiondb
