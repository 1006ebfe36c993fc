// Rhythmic DMP (Ijspeert et al. 2013, Neural Comput. 25:328) of one
// coordinate, shared by the baseline benches (header-only: each *_bench.cc
// is its own executable).
#ifndef MOTIONDB_BENCH_RHYTHMIC_DMP_H_
#define MOTIONDB_BENCH_RHYTHMIC_DMP_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace motiondb {
namespace bench {

struct RhythmicDmp {
  double alpha = 25.0, beta = 25.0 / 4.0;
  double tau = 1.0;   // the phase advances 1 / tau rad/s
  double goal = 0.0;  // the anchor of the limit cycle
  Eigen::VectorXd w;  // forcing-term weights, one per basis function
  int n_bfs = 0;

  double Psi(double phi, int j) const {
    return std::exp(n_bfs * (std::cos(phi - 2 * M_PI * j / n_bfs) - 1));
  }
  double Forcing(double phi) const {
    double num = 0, den = 0;
    for (int j = 0; j < n_bfs; ++j) {
      const double p = Psi(phi, j);
      num += p * w(j);
      den += p;
    }
    return num / den;
  }
};

// Central differences (one-sided at the ends).
inline Eigen::VectorXd Derivative(const Eigen::VectorXd& y, double dt) {
  const int n = static_cast<int>(y.size());
  Eigen::VectorXd d(n);
  for (int i = 0; i < n; ++i) {
    const int a = std::max(i - 1, 0), b = std::min(i + 1, n - 1);
    d(i) = (y(b) - y(a)) / ((b - a) * dt);
  }
  return d;
}

// Imitates y (sampled every dt, phase 0 at y(0)) with one cycle lasting
// `period` seconds; weights by global least squares or, as in the paper,
// locally weighted regression.
inline RhythmicDmp FitRhythmicDmp(const Eigen::VectorXd& y, double dt, int n_bfs,
                                  bool least_squares, double period) {
  RhythmicDmp dmp;
  const int n = static_cast<int>(y.size());
  dmp.n_bfs = n_bfs;
  dmp.tau = period / (2 * M_PI);
  dmp.goal = 0.5 * (y.maxCoeff() + y.minCoeff());
  const Eigen::VectorXd yd = Derivative(y, dt), ydd = Derivative(yd, dt);
  const double tau = dmp.tau;
  Eigen::VectorXd f_target(n);
  Eigen::MatrixXd feat(n, n_bfs);
  for (int i = 0; i < n; ++i) {
    const double phi = i * dt / tau;
    f_target(i) = tau * tau * ydd(i) - dmp.alpha * (dmp.beta * (dmp.goal - y(i)) - tau * yd(i));
    double s = 0;
    for (int j = 0; j < n_bfs; ++j) s += (feat(i, j) = dmp.Psi(phi, j));
    feat.row(i) /= s;
  }
  dmp.w.resize(n_bfs);
  if (least_squares) {
    Eigen::MatrixXd g = feat.transpose() * feat;
    g.diagonal().array() += 1e-8 * g.diagonal().mean();
    dmp.w = g.llt().solve(feat.transpose() * f_target);
  } else {
    for (int j = 0; j < n_bfs; ++j) {
      double num = 0, den = 0;
      for (int i = 0; i < n; ++i) {
        const double p = dmp.Psi(i * dt / tau, j);
        num += p * f_target(i);
        den += p;
      }
      dmp.w(j) = den > 0 ? num / den : 0;
    }
  }
  return dmp;
}

// `n` samples every dt from position y0, velocity yd0 at time t0 (phase
// t0 / tau), integrated with substeps (the transformation system is stiff
// at dt). out(0) = y0.
inline Eigen::VectorXd RollOutDmp(const RhythmicDmp& dmp, double y0, double yd0, double t0,
                                  double dt, int n) {
  Eigen::VectorXd out(n);
  double yy = y0, z = dmp.tau * yd0;
  const int sub = 10;
  const double h_dt = dt / sub;
  for (int i = 0; i < n; ++i) {
    out(i) = yy;
    for (int s = 0; s < sub; ++s) {
      const double phi = (t0 + i * dt + s * h_dt) / dmp.tau;
      const double f = dmp.Forcing(phi);
      const double dz = (dmp.alpha * (dmp.beta * (dmp.goal - yy) - z) + f) / dmp.tau;
      const double dy = z / dmp.tau;
      z += dz * h_dt;
      yy += dy * h_dt;
    }
  }
  return out;
}

}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_RHYTHMIC_DMP_H_
