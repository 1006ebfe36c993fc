#include "core/model/switching.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/model/basis.h"

namespace motiondb {

namespace {

double Sigma(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double Logit(double p) { return std::log(p / (1.0 - p)); }

// dz/dt with the satellites at equilibrium.
double ReducedRate(const SwitchingModule& s, double z) {
  double sum = 0.0;
  for (int j = 0; j < s.m(); ++j) sum += s.a[j] * Sigma(s.b[j] * z - s.h_sat[j]);
  return Sigma(sum - s.h) - s.xi * s.lambda * z;
}

}  // namespace

Status DesignSwitchingModule(int m, double beta, double kappa, double steepness,
                             SwitchingModule* module) {
  if (m < 1) return Status::InvalidArgument("switching module needs m >= 1");
  if (!(beta > 0 && beta < 1)) return Status::InvalidArgument("beta must be in (0, 1)");
  if (!(kappa > 0)) return Status::InvalidArgument("kappa must be > 0");
  if (!(steepness > 0)) return Status::InvalidArgument("steepness must be > 0");
  SwitchingModule s;
  s.kappa = kappa;
  s.xi = 1.0;
  // Slope of the line: the plateau levels mu * z_j* stay inside (0, 1).
  s.lambda = 1.0 / (m + 1.0);
  const double mu = s.xi * s.lambda;
  // Plateau j (z between c_{j-1} and c_j) has outer level L_j = mu z_j*,
  // z_j* = j - 1/2 + beta. Satellite j is the step at c_j = j + beta that
  // lifts the outer sigmoid's argument from logit(L_j) to logit(L_{j+1}).
  std::vector<double> level(m);
  for (int j = 0; j < m; ++j) level[j] = mu * (j + 0.5 + beta);
  s.h = -Logit(level[0]);
  for (int j = 0; j < m; ++j) {
    s.b.push_back(steepness);
    s.h_sat.push_back(steepness * (j + 1 + beta));
    // The last satellite (a_m > 0 as Lemma 1 wants) steps at c_m to a level
    // still under the line there, mu (m - 1/4 + beta) < mu c_m, so it adds
    // no rest point.
    const double next = j + 1 < m ? level[j + 1] : mu * (m - 0.25 + beta);
    s.a.push_back(Logit(next) - Logit(level[j]));
  }
  *module = s;
  return Status::OK();
}

Eigen::VectorXd SwitchingDerivative(const SwitchingModule& s,
                                    const Eigen::VectorXd& state, double z_input) {
  const int m = s.m();
  Eigen::VectorXd d(m + 1);
  const double z = state(m);
  double sum = 0.0;
  for (int i = 0; i < m; ++i) {
    d(i) = Sigma(s.b[i] * z - s.h_sat[i]) - state(i) / s.kappa;
    sum += s.a[i] * state(i);
  }
  d(m) = Sigma(sum / s.kappa - s.h) - s.xi * s.lambda * z + z_input;
  return d;
}

std::vector<RestPoint> SwitchingRestPoints(const SwitchingModule& s, double z_lo,
                                           double z_hi) {
  std::vector<RestPoint> out;
  const int samples = 20000;
  double prev_z = z_lo, prev = ReducedRate(s, z_lo);
  for (int i = 1; i <= samples; ++i) {
    const double z = z_lo + (z_hi - z_lo) * i / samples;
    const double r = ReducedRate(s, z);
    if ((prev > 0) != (r > 0)) {
      double lo = prev_z, hi = z;
      const bool lo_positive = prev > 0;
      for (int k = 0; k < 100; ++k) {
        const double mid = 0.5 * (lo + hi);
        ((ReducedRate(s, mid) > 0) == lo_positive ? lo : hi) = mid;
      }
      out.push_back(RestPoint{0.5 * (lo + hi), lo_positive});
    }
    prev_z = z;
    prev = r;
  }
  return out;
}

std::vector<double> SimulateSwitching(const SwitchingModule& s,
                                      Eigen::VectorXd* state, double dt, int steps,
                                      const std::vector<double>& input) {
  std::vector<double> z;
  z.reserve(steps + 1);
  const int m = s.m();
  z.push_back((*state)(m));
  for (int k = 0; k < steps; ++k) {
    const double u = k < static_cast<int>(input.size()) ? input[k] : 0.0;
    const Eigen::VectorXd& y = *state;
    const Eigen::VectorXd k1 = SwitchingDerivative(s, y, u);
    const Eigen::VectorXd k2 = SwitchingDerivative(s, y + 0.5 * dt * k1, u);
    const Eigen::VectorXd k3 = SwitchingDerivative(s, y + 0.5 * dt * k2, u);
    const Eigen::VectorXd k4 = SwitchingDerivative(s, y + dt * k3, u);
    *state = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    z.push_back((*state)(m));
  }
  return z;
}

Status GenerateSwitchedMotion(const std::vector<SegmentModel>& primitives,
                              const std::vector<double>& rest_z,
                              const std::vector<double>& z, double dt,
                              Eigen::MatrixXd* positions) {
  if (primitives.empty() || primitives.size() != rest_z.size())
    return Status::InvalidArgument("need one rest point per primitive");
  for (size_t j = 1; j < rest_z.size(); ++j)
    if (!(rest_z[j] > rest_z[j - 1]))
      return Status::InvalidArgument("rest points must increase");
  const BasisSpec& spec = primitives[0].basis;
  for (const SegmentModel& p : primitives) {
    if (p.basis.kind != spec.kind || p.basis.per_axis != spec.per_axis ||
        p.basis.oscillators != spec.oscillators || p.basis.centers != spec.centers ||
        p.weights.rows() != primitives[0].weights.rows() ||
        p.weights.cols() != primitives[0].weights.cols())
      return Status::InvalidArgument("primitives must share one basis and point set");
  }
  const int n = spec.oscillators;
  positions->resize(z.size(), primitives[0].weights.cols());
  std::vector<double> phase(n, 0.0);  // cycles, integrated
  for (size_t k = 0; k < z.size(); ++k) {
    // Blend factor between the two rest points around z (smoothstep).
    size_t j = 0;
    while (j + 1 < rest_z.size() && z[k] > rest_z[j + 1]) ++j;
    double u = 0.0;
    size_t j2 = j;
    if (j + 1 < rest_z.size() && z[k] > rest_z[j]) {
      j2 = j + 1;
      u = (z[k] - rest_z[j]) / (rest_z[j2] - rest_z[j]);
      u = u * u * (3 - 2 * u);
    }
    const SegmentModel& A = primitives[j];
    const SegmentModel& B = primitives[j2];
    std::vector<double> freqs(n);
    for (int i = 0; i < n; ++i)
      freqs[i] = (1 - u) * A.frequencies_hz[i] + u * B.frequencies_hz[i];
    if (k > 0)
      for (int i = 0; i < n; ++i) phase[i] += freqs[i] * dt;
    // Evaluate the basis at the integrated phase; the blended frequencies
    // set nonlinear centers' orbits.
    BasisSpec s = spec;
    s.sharpness = (1 - u) * A.basis.sharpness + u * B.basis.sharpness;
    s.center_p0 = (1 - u) * A.basis.center_p0 + u * B.basis.center_p0;
    const Eigen::Map<const Eigen::RowVectorXd> phase_row(phase.data(), n);
    const Eigen::Map<const Eigen::RowVectorXd> freq_row(freqs.data(), n);
    Eigen::MatrixXd phi;
    EvaluateBasisAtPhases(s, phase_row, freq_row, &phi);
    const Eigen::MatrixXd w = (1 - u) * A.weights + u * B.weights;
    positions->row(k) = phi * w;
  }
  return Status::OK();
}

}  // namespace motiondb
