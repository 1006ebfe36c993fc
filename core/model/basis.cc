#include "core/model/basis.h"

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

}  // namespace

// The torus bumps use cos(theta - c_j) = cos(theta) cos(c_j) +
// sin(theta) sin(c_j): a row costs one sine and cosine and per_axis
// vectorised exponentials.
void AxisFactor(const BasisSpec& spec, double freq_hz, const Eigen::VectorXd& t,
                Eigen::MatrixXd* out) {
  const int m = spec.per_axis;
  const int rows = static_cast<int>(t.size());
  const double b = spec.sharpness;
  const Eigen::ArrayXd theta = (2.0 * M_PI * freq_hz) * t.array();
  const Eigen::ArrayXd q = theta.sin();
  out->resize(rows, m);
  switch (spec.kind) {
    case BasisKind::kTorus: {
      const Eigen::ArrayXd c = theta.cos();
      for (int j = 0; j < m; ++j) {
        const double centre = 2.0 * M_PI * j / m;
        out->col(j) = (b * (c * std::cos(centre) + q * std::sin(centre) - 1.0)).exp().matrix();
      }
      break;
    }
    case BasisKind::kPaperRbf:
      for (int j = 0; j < m; ++j) {
        const double centre = m > 1 ? -1.0 + 2.0 * j / (m - 1) : 0.0;
        out->col(j) = (-0.5 * (b * (q - centre)).square()).exp().matrix();
      }
      break;
    case BasisKind::kHarmonic:
      for (int j = 0; j < m; ++j) out->col(j) = (b * j * q).cos().matrix();
      break;
    case BasisKind::kPolynomial:
      for (int j = 0; j < m; ++j) out->col(j) = q.pow(j).matrix();
      break;
  }
}

int BasisSatellites(const BasisSpec& spec) {
  const int full = IntPow(spec.per_axis, spec.oscillators);
  return DropsZeroOrder(spec.kind) ? full - 1 : full;
}

void EvaluateBasis(const BasisSpec& spec, const std::vector<double>& freqs_hz,
                   const Eigen::VectorXd& t, Eigen::MatrixXd* phi) {
  std::vector<Eigen::MatrixXd> factors(spec.oscillators);
  for (int i = 0; i < spec.oscillators; ++i) AxisFactor(spec, freqs_hz[i], t, &factors[i]);
  std::vector<const Eigen::MatrixXd*> pointers;
  for (const Eigen::MatrixXd& f : factors) pointers.push_back(&f);
  CombineFactors(spec, pointers, phi);
}

void CombineFactors(const BasisSpec& spec, const std::vector<const Eigen::MatrixXd*>& factors,
                    Eigen::MatrixXd* phi) {
  const int n = spec.oscillators;
  const int m = spec.per_axis;
  const int rows = static_cast<int>(factors[0]->rows());
  const int full = IntPow(m, n);
  const bool drop = DropsZeroOrder(spec.kind);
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
    auto out = phi->col(col++);
    out = factors[0]->col(idx[0]);
    for (int i = 1; i < n; ++i) out.array() *= factors[i]->col(idx[i]).array();
  }
}

}  // namespace motiondb
