// The low-rank (PCA) model of a take and its fill (gap_fill_internal.h).
#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "core/model/gap_fill_internal.h"

namespace motiondb {
namespace gap_fill {

namespace {

// Share of the variance the kept components explain.
constexpr double kLowRankVariance = 0.999;
constexpr int kMaxIterations = 40;
// Iteration stops when the imputed samples move less than this (RMS, mm).
constexpr double kConvergedMm = 0.01;

// Columns of the model's points, with missing samples filled linearly.
Eigen::MatrixXd InitialImputation(const Take& take,
                                  const std::vector<int>& members) {
  Eigen::MatrixXd y(take.frames, 3 * static_cast<Eigen::Index>(members.size()));
  GapPositions line;
  for (size_t i = 0; i < members.size(); ++i) {
    const int p = members[i];
    const Eigen::Index c = 3 * static_cast<Eigen::Index>(i);
    for (int f = 0; f < take.frames;) {
      if (take.Observed(p, f)) {
        y.block<1, 3>(f, c) = take.x.block<1, 3>(f, 3 * p);
        ++f;
        continue;
      }
      int end = f;
      while (end < take.frames && !take.Observed(p, end)) ++end;
      LinearFill(take, p, f, end, &line);
      y.block(f, c, end - f, 3) = line;
      f = end;
    }
  }
  return y;
}

// Mean, kept components and noise level of the rows of y.
void Decompose(const Eigen::MatrixXd& y, LowRankModel* model) {
  model->mean = y.colwise().mean().transpose();
  const Eigen::MatrixXd centred = y.rowwise() - model->mean.transpose();
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(y.cols(), y.cols());
  cov.selfadjointView<Eigen::Lower>().rankUpdate(centred.transpose(),
                                                 1.0 / std::max<Eigen::Index>(
                                                           1, y.rows()));
  cov.triangularView<Eigen::StrictlyUpper>() = cov.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::VectorXd values = eig.eigenvalues().reverse().cwiseMax(0.0);
  const double total = values.sum();
  Eigen::Index k = 1;
  double kept = values(0);
  while (k < values.size() && kept < kLowRankVariance * total) {
    kept += values(k);
    ++k;
  }
  model->basis = eig.eigenvectors().rowwise().reverse().leftCols(k);
  model->variance = values.head(k);
  const Eigen::Index rest = values.size() - k;
  model->noise = rest > 0 ? values.tail(rest).mean() : 0.0;
}

// The model's prediction of p at frame f from the other points recorded
// there (the conditional mean of probabilistic PCA).
Eigen::Vector3d Predict(const Take& take, const LowRankModel& model, int p,
                        int f) {
  const Eigen::Index k = model.basis.cols();
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(k, k);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(k);
  for (int q = 0; q < take.points; ++q) {
    const int s = model.slot[q];
    if (s < 0) continue;
    const auto v = model.basis.middleRows(3 * s, 3);
    if (q == p || !take.Observed(q, f)) {
      a.noalias() -= v.transpose() * v;
    } else {
      const Eigen::Vector3d d =
          take.At(f, q) - model.mean.segment<3>(3 * s);
      rhs.noalias() += v.transpose() * d;
    }
  }
  const double floor = 1e-9 * std::max(1.0, model.variance(0));
  for (Eigen::Index j = 0; j < k; ++j) {
    a(j, j) += model.noise / std::max(model.variance(j), floor) + 1e-9;
  }
  const Eigen::VectorXd z = a.ldlt().solve(rhs);
  const int s = model.slot[p];
  return model.mean.segment<3>(3 * s) + model.basis.middleRows(3 * s, 3) * z;
}

}  // namespace

void FitLowRank(const Take& take, LowRankModel* model) {
  std::vector<int> members;
  model->slot.assign(take.points, -1);
  for (int p = 0; p < take.points; ++p) {
    bool any = false;
    for (int f = 0; f < take.frames && !any; ++f) any = take.Observed(p, f);
    if (any) {
      model->slot[p] = static_cast<int>(members.size());
      members.push_back(p);
    }
  }
  Eigen::MatrixXd y = InitialImputation(take, members);
  // Positions of the missing coordinates of y.
  std::vector<std::pair<int, int>> missing;  // (frame, column)
  for (size_t i = 0; i < members.size(); ++i) {
    for (int f = 0; f < take.frames; ++f) {
      if (take.Observed(members[i], f)) continue;
      for (int c = 0; c < 3; ++c) {
        missing.emplace_back(f, static_cast<int>(3 * i) + c);
      }
    }
  }
  for (int iter = 0; iter < kMaxIterations; ++iter) {
    Decompose(y, model);
    if (missing.empty()) break;
    const Eigen::MatrixXd scores =
        (y.rowwise() - model->mean.transpose()) * model->basis;
    double moved2 = 0.0;
    for (const auto& [f, c] : missing) {
      const double v = model->mean(c) + scores.row(f).dot(model->basis.row(c));
      moved2 += (v - y(f, c)) * (v - y(f, c));
      y(f, c) = v;
    }
    if (std::sqrt(moved2 / missing.size()) < kConvergedMm) break;
  }
  model->imputed = std::move(y);
}

Eigen::Vector3d LowRankFiller::Prediction(int p, int f) {
  if (known_[p].empty()) {
    known_[p].assign(take_.frames, 0);
    cache_[p].resize(take_.frames, 3);
  }
  if (!known_[p][f]) {
    cache_[p].row(f) = Predict(take_, model_, p, f).transpose();
    known_[p][f] = 1;
  }
  return cache_[p].row(f).transpose();
}

bool LowRankFiller::Fill(int p, int a, int b, GapPositions* out) {
  if (model_.slot[p] < 0 || model_.basis.cols() == 0) return false;
  out->resize(b - a, 3);
  for (int f = a; f < b; ++f) out->row(f - a) = Prediction(p, f).transpose();
  // Offsets that make the fill meet the recorded edge samples.
  const bool left = a > 0, right = b < take_.frames;
  Eigen::Vector3d off_l = Eigen::Vector3d::Zero(), off_r = off_l;
  if (left) off_l = take_.At(a - 1, p) - Prediction(p, a - 1);
  if (right) off_r = take_.At(b, p) - Prediction(p, b);
  if (!left) off_l = off_r;
  if (!right) off_r = off_l;
  for (int f = a; f < b; ++f) {
    const double w = static_cast<double>(f - a + 1) / (b - a + 1);
    out->row(f - a) += ((1.0 - w) * off_l + w * off_r).transpose();
  }
  return out->allFinite();
}

}  // namespace gap_fill
}  // namespace motiondb
