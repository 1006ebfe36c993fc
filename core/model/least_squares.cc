#include "core/model/least_squares.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace motiondb {

Eigen::MatrixXd Gram(const Eigen::MatrixXd& phi) {
  const int p = static_cast<int>(phi.cols());
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(p, p);
  g.selfadjointView<Eigen::Lower>().rankUpdate(phi.transpose());
  g.triangularView<Eigen::StrictlyUpper>() = g.transpose();
  return g;
}

Eigen::MatrixXd RidgeSolve(Eigen::MatrixXd g, const Eigen::MatrixXd& b,
                           double lambda, Eigen::VectorXd* added) {
  const int p = static_cast<int>(g.rows());
  double mean_diag = g.diagonal().mean();
  if (!(mean_diag > 0)) mean_diag = 1.0;
  Eigen::VectorXd add = Eigen::VectorXd::Constant(p, lambda * mean_diag);
  add(0) = 1e-12 * mean_diag;
  g.diagonal() += add;
  Eigen::LLT<Eigen::MatrixXd> llt(g);
  if (llt.info() != Eigen::Success) {
    // A stronger ridge; the bases are never this degenerate in practice,
    // but a solve must not fail.
    g.diagonal().array() += 1e-6 * mean_diag;
    add.array() += 1e-6 * mean_diag;
    llt.compute(g);
  }
  if (added != nullptr) *added = std::move(add);
  return llt.solve(b);
}

double RidgeResidual(const Eigen::MatrixXd& g, const Eigen::MatrixXd& b, double yy,
                     double lambda) {
  Eigen::VectorXd added;
  const Eigen::MatrixXd w = RidgeSolve(g, b, lambda, &added);
  const double penalty = (w.rowwise().squaredNorm().array() * added.array()).sum();
  return std::max(0.0, yy - w.cwiseProduct(b).sum() - penalty);
}

std::vector<int> CompleteColumnIndices(const Eigen::MatrixXd& x) {
  std::vector<int> out;
  for (int c = 0; c < x.cols(); ++c)
    if (!x.col(c).hasNaN()) out.push_back(c);
  return out;
}

Eigen::MatrixXd SolveWeights(const Eigen::MatrixXd& phi,
                             const Eigen::MatrixXd& x, double lambda) {
  return SolveWeights(phi, Gram(phi), x, lambda);
}

Eigen::MatrixXd SolveWeights(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gram,
                             const Eigen::MatrixXd& x, double lambda) {
  const int p = static_cast<int>(phi.cols());
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(p, x.cols());
  const std::vector<int> complete = CompleteColumnIndices(x);
  if (!complete.empty()) {
    Eigen::MatrixXd xc(x.rows(), complete.size());
    for (size_t i = 0; i < complete.size(); ++i) xc.col(i) = x.col(complete[i]);
    Eigen::MatrixXd wc = RidgeSolve(gram, phi.transpose() * xc, lambda);
    for (size_t i = 0; i < complete.size(); ++i) w.col(complete[i]) = wc.col(i);
  }
  if (static_cast<int>(complete.size()) == x.cols()) return w;
  size_t next = 0;
  for (int c = 0; c < x.cols(); ++c) {
    if (next < complete.size() && complete[next] == c) {
      ++next;
      continue;
    }
    std::vector<int> rows;
    for (int r = 0; r < x.rows(); ++r)
      if (!std::isnan(x(r, c))) rows.push_back(r);
    if (rows.empty()) continue;
    Eigen::MatrixXd phi_r(rows.size(), p);
    Eigen::VectorXd x_r(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      phi_r.row(i) = phi.row(rows[i]);
      x_r(i) = x(rows[i], c);
    }
    w.col(c) = RidgeSolve(Gram(phi_r), phi_r.transpose() * x_r, lambda);
  }
  return w;
}

}  // namespace motiondb
