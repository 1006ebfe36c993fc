// The fills that look at one point over time (linear, cubic spline) and at
// its rigid neighbours (gap_fill_internal.h).
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "core/model/gap_fill_internal.h"

namespace motiondb {
namespace gap_fill {

namespace {

constexpr int kSplineKnotsPerSide = 30;
constexpr int kMaxDonors = 8;
constexpr int kDonorsUsed = 4;
// Donor ranking looks at no more than this many frames (evenly spaced).
constexpr int kRankingFrames = 2000;

// Up to `count` recorded frames of p going outward from `from` by `step`.
std::vector<int> Knots(const Take& take, int p, int from, int step,
                       int count) {
  std::vector<int> knots;
  for (int f = from; f >= 0 && f < take.frames &&
                     static_cast<int>(knots.size()) < count;
       f += step) {
    if (take.Observed(p, f)) knots.push_back(f);
  }
  return knots;
}

// Second derivatives of the natural cubic spline through (t, y).
Eigen::MatrixXd NaturalSplineMoments(const std::vector<double>& t,
                                     const Eigen::MatrixXd& y) {
  const int n = static_cast<int>(t.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, y.cols());
  if (n < 3) return m;
  // Tridiagonal system for the interior moments (Thomas algorithm).
  std::vector<double> diag(n), upper(n);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, y.cols());
  for (int i = 1; i + 1 < n; ++i) {
    const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
    diag[i] = 2.0 * (h0 + h1);
    upper[i] = h1;
    rhs.row(i) = 6.0 * ((y.row(i + 1) - y.row(i)) / h1 -
                        (y.row(i) - y.row(i - 1)) / h0);
  }
  for (int i = 2; i + 1 < n; ++i) {
    const double lower = t[i] - t[i - 1];
    const double w = lower / diag[i - 1];
    diag[i] -= w * upper[i - 1];
    rhs.row(i) -= w * rhs.row(i - 1);
  }
  for (int i = n - 2; i >= 1; --i) {
    Eigen::RowVectorXd r = rhs.row(i);
    if (i + 2 < n) r -= upper[i] * m.row(i + 1);
    m.row(i) = r / diag[i];
  }
  return m;
}

// The rigid motion taking `from` (3 x m) to `to`, applied to `point`; a
// translation only when fewer than 3 donors are given.
Eigen::Vector3d MoveRigidly(const Eigen::Matrix3Xd& from,
                            const Eigen::Matrix3Xd& to,
                            const Eigen::Vector3d& point) {
  const Eigen::Vector3d cf = from.rowwise().mean();
  const Eigen::Vector3d ct = to.rowwise().mean();
  if (from.cols() < 3) return point - cf + ct;
  const Eigen::Matrix3d h =
      (from.colwise() - cf) * (to.colwise() - ct).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU |
                                               Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) {
    d(2, 2) = -1.0;
  }
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  return r * (point - cf) + ct;
}

Eigen::Matrix3Xd DonorPositions(const Take& take,
                                const std::vector<int>& donors, int f) {
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(donors.size()));
  for (size_t i = 0; i < donors.size(); ++i) {
    out.col(static_cast<Eigen::Index>(i)) = take.At(f, donors[i]);
  }
  return out;
}

}  // namespace

Take::Take(const Eigen::MatrixXd& positions)
    : x(positions),
      frames(static_cast<int>(positions.rows())),
      points(static_cast<int>(positions.cols() / 3)) {
  observed.assign(static_cast<size_t>(frames) * points, 0);
  for (int p = 0; p < points; ++p) {
    for (int f = 0; f < frames; ++f) {
      observed[static_cast<size_t>(p) * frames + f] =
          positions.block<1, 3>(f, 3 * p).array().isFinite().all() ? 1 : 0;
    }
  }
}

bool Take::ObservedSpan(int p, int a, int b) const {
  for (int f = std::max(a, 0); f < std::min(b, frames); ++f) {
    if (!Observed(p, f)) return false;
  }
  return true;
}

void LinearFill(const Take& take, int p, int a, int b, GapPositions* out) {
  out->resize(b - a, 3);
  const bool left = a > 0, right = b < take.frames;
  const Eigen::Vector3d l = take.At(left ? a - 1 : b, p);
  const Eigen::Vector3d r = take.At(right ? b : a - 1, p);
  for (int f = a; f < b; ++f) {
    const double w = static_cast<double>(f - a + 1) / (b - a + 1);
    out->row(f - a) = ((1.0 - w) * l + w * r).transpose();
  }
}

void SplineFill(const Take& take, int p, int a, int b, GapPositions* out) {
  std::vector<int> before = Knots(take, p, a - 1, -1, kSplineKnotsPerSide);
  const std::vector<int> after = Knots(take, p, b, 1, kSplineKnotsPerSide);
  if (before.empty() || after.empty() || before.size() + after.size() < 3) {
    LinearFill(take, p, a, b, out);
    return;
  }
  std::reverse(before.begin(), before.end());
  std::vector<int> knots = before;
  knots.insert(knots.end(), after.begin(), after.end());
  const int n = static_cast<int>(knots.size());
  std::vector<double> t(n);
  Eigen::MatrixXd y(n, 3);
  for (int i = 0; i < n; ++i) {
    t[i] = knots[i];
    y.row(i) = take.At(knots[i], p).transpose();
  }
  const Eigen::MatrixXd m = NaturalSplineMoments(t, y);
  const int j = static_cast<int>(before.size()) - 1;  // knot a - 1
  const double h = t[j + 1] - t[j];
  out->resize(b - a, 3);
  for (int f = a; f < b; ++f) {
    const double u = t[j + 1] - f, v = f - t[j];
    out->row(f - a) = m.row(j) * (u * u * u / (6 * h)) +
                      m.row(j + 1) * (v * v * v / (6 * h)) +
                      (y.row(j) / h - m.row(j) * (h / 6)) * u +
                      (y.row(j + 1) / h - m.row(j + 1) * (h / 6)) * v;
  }
}

std::vector<int> RigidDonors(const Take& take, int p) {
  const int step = std::max(1, take.frames / kRankingFrames);
  int own = 0;
  for (int f = 0; f < take.frames; f += step) own += take.Observed(p, f);
  std::vector<std::pair<double, int>> ranked;
  for (int q = 0; q < take.points; ++q) {
    if (q == p) continue;
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int f = 0; f < take.frames; f += step) {
      if (!take.Observed(p, f) || !take.Observed(q, f)) continue;
      const double d = (take.At(f, p) - take.At(f, q)).norm();
      sum += d;
      sum2 += d * d;
      ++n;
    }
    // A donor must share most of p's recorded frames to be ranked fairly.
    if (n < 2 || 2 * n < own) continue;
    const double mean = sum / n;
    ranked.emplace_back(std::sqrt(std::max(0.0, sum2 / n - mean * mean)), q);
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> donors;
  for (size_t i = 0; i < ranked.size() && i < kMaxDonors; ++i) {
    donors.push_back(ranked[i].second);
  }
  return donors;
}

bool RigidFill(const Take& take, const std::vector<int>& donors, int p, int a,
               int b, GapPositions* out) {
  const bool left = a > 0, right = b < take.frames;
  std::vector<int> used;
  for (int q : donors) {
    if (static_cast<int>(used.size()) == kDonorsUsed) break;
    if (take.ObservedSpan(q, a - 1, b + 1)) used.push_back(q);
  }
  if (used.empty()) return false;
  Eigen::Matrix3Xd ref_l, ref_r;
  Eigen::Vector3d p_l = Eigen::Vector3d::Zero(), p_r = p_l;
  if (left) {
    ref_l = DonorPositions(take, used, a - 1);
    p_l = take.At(a - 1, p);
  }
  if (right) {
    ref_r = DonorPositions(take, used, b);
    p_r = take.At(b, p);
  }
  out->resize(b - a, 3);
  for (int f = a; f < b; ++f) {
    const Eigen::Matrix3Xd now = DonorPositions(take, used, f);
    Eigen::Vector3d from_l = Eigen::Vector3d::Zero(), from_r = from_l;
    if (left) from_l = MoveRigidly(ref_l, now, p_l);
    if (right) from_r = MoveRigidly(ref_r, now, p_r);
    if (!left) from_l = from_r;
    if (!right) from_r = from_l;
    const double w = static_cast<double>(f - a + 1) / (b - a + 1);
    out->row(f - a) = ((1.0 - w) * from_l + w * from_r).transpose();
  }
  return true;
}

}  // namespace gap_fill
}  // namespace motiondb
