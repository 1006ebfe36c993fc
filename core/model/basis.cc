#include "core/model/basis.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "core/model/center_orbit.h"
#include "core/model/least_squares.h"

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

// The torus bumps use cos(theta - c_j) = cos(theta) cos(c_j) +
// sin(theta) sin(c_j): a row costs one sine and cosine and per_axis
// vectorised exponentials.
void HarmonicFactor(const BasisSpec& spec, const Eigen::ArrayXd& theta, Eigen::MatrixXd* out) {
  const int m = spec.per_axis;
  const double b = spec.sharpness;
  const Eigen::ArrayXd q = theta.sin();
  out->resize(theta.size(), m);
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

// A nonlinear center's orbit and the states of its torus centres (the
// orbit at phases j / m). A center that cannot reach its frequency (p0
// not > 0, or outside the reachable range) falls back to the harmonic
// state, so evaluation never fails and stays deterministic.
struct OrbitCentres {
  bool harmonic = false;
  CenterOrbit orbit;
  std::vector<double> u, v;
  void StateAt(double phase, double* su, double* sv) const {
    if (!harmonic) return orbit.StateAt(phase, su, sv);
    *su = std::sin(2.0 * M_PI * phase);
    *sv = std::cos(2.0 * M_PI * phase);
  }
};

const OrbitCentres& CentresFor(const BasisSpec& spec, double freq_hz,
                               std::map<double, OrbitCentres>* cache) {
  auto it = cache->find(freq_hz);
  if (it != cache->end()) return it->second;
  OrbitCentres oc;
  oc.harmonic = !CenterOrbit::Make(spec.center_p0, freq_hz, &oc.orbit).ok();
  const int m = spec.per_axis;
  oc.u.resize(m);
  oc.v.resize(m);
  for (int j = 0; j < m; ++j) oc.StateAt(static_cast<double>(j) / m, &oc.u[j], &oc.v[j]);
  return cache->emplace(freq_hz, std::move(oc)).first->second;
}

// The factor of a nonlinear center from its normalised state (u, v): the
// torus bumps become Gaussian RBFs exp(-b/2 |s - s_j|^2) around the orbit's
// states s_j (on the unit circle this is the harmonic torus bump); the
// other kinds use u where harmonic centers use sin theta.
void NonlinearFactor(const BasisSpec& spec, const Eigen::VectorXd& phases,
                     const Eigen::VectorXd& freqs_hz, Eigen::MatrixXd* out) {
  const int m = spec.per_axis;
  const double b = spec.sharpness;
  const int rows = static_cast<int>(phases.size());
  out->resize(rows, m);
  std::map<double, OrbitCentres> cache;
  for (int r = 0; r < rows; ++r) {
    const OrbitCentres& oc = CentresFor(spec, freqs_hz(r), &cache);
    double u = 0.0, v = 0.0;
    oc.StateAt(phases(r), &u, &v);
    for (int j = 0; j < m; ++j) {
      double x = 0.0;
      switch (spec.kind) {
        case BasisKind::kTorus: {
          const double du = u - oc.u[j], dv = v - oc.v[j];
          x = std::exp(-0.5 * b * (du * du + dv * dv));
          break;
        }
        case BasisKind::kPaperRbf: {
          const double centre = m > 1 ? -1.0 + 2.0 * j / (m - 1) : 0.0;
          x = std::exp(-0.5 * (b * (u - centre)) * (b * (u - centre)));
          break;
        }
        case BasisKind::kHarmonic: x = std::cos(b * j * u); break;
        case BasisKind::kPolynomial: x = std::pow(u, j); break;
      }
      (*out)(r, j) = x;
    }
  }
}

}  // namespace

void AxisFactor(const BasisSpec& spec, double freq_hz, const Eigen::VectorXd& t,
                Eigen::MatrixXd* out) {
  if (spec.centers == CenterKind::kHarmonic) {
    HarmonicFactor(spec, (2.0 * M_PI * freq_hz) * t.array(), out);
    return;
  }
  const Eigen::VectorXd phases = freq_hz * t;
  NonlinearFactor(spec, phases, Eigen::VectorXd::Constant(t.size(), freq_hz), out);
}

void EvaluateBasisAtPhases(const BasisSpec& spec, const Eigen::MatrixXd& phases_cycles,
                           const Eigen::MatrixXd& freqs_hz, Eigen::MatrixXd* phi) {
  std::vector<Eigen::MatrixXd> factors(spec.oscillators);
  for (int i = 0; i < spec.oscillators; ++i) {
    if (spec.centers == CenterKind::kHarmonic) {
      HarmonicFactor(spec, (2.0 * M_PI) * phases_cycles.col(i).array(), &factors[i]);
    } else {
      NonlinearFactor(spec, phases_cycles.col(i), freqs_hz.col(i), &factors[i]);
    }
  }
  std::vector<const Eigen::MatrixXd*> pointers;
  for (const Eigen::MatrixXd& f : factors) pointers.push_back(&f);
  CombineFactors(spec, pointers, phi);
}

int BasisSatellites(const BasisSpec& spec) {
  const int full = IntPow(spec.per_axis, spec.oscillators);
  return DropsZeroOrder(spec.kind) ? full - 1 : full;
}

void EvaluateBasis(const BasisSpec& spec, const std::vector<double>& freqs_hz,
                   const Eigen::VectorXd& t, Eigen::MatrixXd* phi) {
  EvaluateBasisGram(spec, freqs_hz, t, phi, nullptr);
}

void EvaluateBasisGram(const BasisSpec& spec, const std::vector<double>& freqs_hz,
                       const Eigen::VectorXd& t, Eigen::MatrixXd* phi, Eigen::MatrixXd* gram) {
  std::vector<Eigen::MatrixXd> factors(spec.oscillators);
  for (int i = 0; i < spec.oscillators; ++i) AxisFactor(spec, freqs_hz[i], t, &factors[i]);
  std::vector<const Eigen::MatrixXd*> pointers;
  for (const Eigen::MatrixXd& f : factors) pointers.push_back(&f);
  CombineFactors(spec, pointers, phi);
  if (gram != nullptr) FactorGram(spec, pointers, *phi, gram);
}

namespace {

// Columns a <= c of a factor's pairwise products, pair (a, c) at PairIndex.
int PairIndex(int a, int c, int m) {
  if (a > c) std::swap(a, c);
  return a * m - a * (a - 1) / 2 + (c - a);
}

}  // namespace

Eigen::MatrixXd FactorPairProducts(const Eigen::MatrixXd& f) {
  const int m = static_cast<int>(f.cols());
  Eigen::MatrixXd out(f.rows(), m * (m + 1) / 2);
  for (int a = 0; a < m; ++a)
    for (int c = a; c < m; ++c) out.col(PairIndex(a, c, m)) = f.col(a).cwiseProduct(f.col(c));
  return out;
}

namespace {

// FactorGram for three oscillators: entry ((a,b,c), (a',b',c')) is
// H(pair(a,a') * P + pair(b,b'), pair(c,c')) for H = K01^T P2, where K01's
// columns are the products of P0's and P1's columns (P pairs each); the
// constant column's entries are phi's column sums.
void ThreeFactorGram(const BasisSpec& spec, const std::vector<const Eigen::MatrixXd*>& pairs,
                     const Eigen::MatrixXd& phi, Eigen::MatrixXd* gram) {
  const int m = spec.per_axis;
  const int np = m * (m + 1) / 2;
  const Eigen::MatrixXd& p0 = *pairs[0];
  const Eigen::MatrixXd& p1 = *pairs[1];
  Eigen::MatrixXd k01(p0.rows(), np * np);
  for (int i = 0; i < np; ++i)
    for (int j = 0; j < np; ++j) k01.col(i * np + j) = p0.col(i).cwiseProduct(p1.col(j));
  Eigen::MatrixXd h(np * np, np);
  h.noalias() = k01.transpose() * *pairs[2];
  std::vector<int> pair(m * m);  // PairIndex(a, c, m) at a * m + c
  for (int a = 0; a < m; ++a)
    for (int c = 0; c < m; ++c) pair[a * m + c] = PairIndex(a, c, m);
  // Satellite columns in CombineFactors' order, oscillator 0 slowest.
  std::vector<int> ia, ib, ic;
  const bool drop = DropsZeroOrder(spec.kind);
  for (int flat = 0; flat < m * m * m; ++flat) {
    if (drop && flat == 0) continue;
    ia.push_back(flat / (m * m));
    ib.push_back(flat / m % m);
    ic.push_back(flat % m);
  }
  const int p = 1 + static_cast<int>(ia.size());
  gram->resize(p, p);
  (*gram)(0, 0) = static_cast<double>(phi.rows());
  for (int k = 1; k < p; ++k) {
    (*gram)(0, k) = (*gram)(k, 0) = phi.col(k).sum();
    const int* row_a = &pair[ia[k - 1] * m];
    const int* row_b = &pair[ib[k - 1] * m];
    const int* row_c = &pair[ic[k - 1] * m];
    for (int l = 1; l <= k; ++l) {
      const double v = h(row_a[ia[l - 1]] * np + row_b[ib[l - 1]], row_c[ic[l - 1]]);
      (*gram)(k, l) = (*gram)(l, k) = v;
    }
  }
}

}  // namespace

void FactorGram(const BasisSpec& spec, const std::vector<const Eigen::MatrixXd*>& factors,
                const Eigen::MatrixXd& phi, Eigen::MatrixXd* gram,
                const std::vector<const Eigen::MatrixXd*>& pair_products) {
  if (spec.oscillators == 3) {
    std::vector<Eigen::MatrixXd> own;
    std::vector<const Eigen::MatrixXd*> pairs = pair_products;
    if (pairs.size() != 3) {
      for (const Eigen::MatrixXd* f : factors) own.push_back(FactorPairProducts(*f));
      pairs.clear();
      for (const Eigen::MatrixXd& pp : own) pairs.push_back(&pp);
    }
    ThreeFactorGram(spec, pairs, phi, gram);
    return;
  }
  if (spec.oscillators != 2) {
    *gram = Gram(phi);
    return;
  }
  const Eigen::MatrixXd& f0 = *factors[0];
  const Eigen::MatrixXd& f1 = *factors[1];
  const int m = spec.per_axis;
  Eigen::MatrixXd h(m * (m + 1) / 2, m * (m + 1) / 2);
  if (pair_products.size() == 2) {
    h.noalias() = pair_products[0]->transpose() * *pair_products[1];
  } else {
    h.noalias() = FactorPairProducts(f0).transpose() * FactorPairProducts(f1);
  }
  Eigen::MatrixXd cross(m, m);
  cross.noalias() = f0.transpose() * f1;
  // Satellite columns in CombineFactors' order: (a, b) = (flat / m, flat % m).
  std::vector<int> ca, cb;
  const bool drop = DropsZeroOrder(spec.kind);
  for (int flat = 0; flat < m * m; ++flat) {
    if (drop && flat == 0) continue;
    ca.push_back(flat / m);
    cb.push_back(flat % m);
  }
  std::vector<int> pair(m * m);  // PairIndex(a, c, m) at a * m + c
  for (int a = 0; a < m; ++a)
    for (int c = 0; c < m; ++c) pair[a * m + c] = PairIndex(a, c, m);
  const int p = 1 + static_cast<int>(ca.size());
  gram->resize(p, p);
  (*gram)(0, 0) = static_cast<double>(f0.rows());
  for (int k = 1; k < p; ++k) {
    (*gram)(0, k) = (*gram)(k, 0) = cross(ca[k - 1], cb[k - 1]);
    const int* row_a = &pair[ca[k - 1] * m];
    const int* row_b = &pair[cb[k - 1] * m];
    for (int l = 1; l <= k; ++l) {
      const double v = h(row_a[ca[l - 1]], row_b[cb[l - 1]]);
      (*gram)(k, l) = (*gram)(l, k) = v;
    }
  }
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
