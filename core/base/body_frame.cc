#include "core/base/body_frame.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace motiondb {

namespace {

// Fills the rows that `valid` marks false from the nearest earlier valid row
// (the first valid row for leading ones). False when no row is valid.
bool FillFromNeighbours(const std::vector<bool>& valid, Eigen::MatrixXd* x) {
  const int rows = static_cast<int>(x->rows());
  int first = 0;
  while (first < rows && !valid[first]) ++first;
  if (first == rows) return false;
  for (int r = 0; r < first; ++r) x->row(r) = x->row(first);
  int last = first;
  for (int r = first; r < rows; ++r) {
    if (valid[r]) {
      last = r;
    } else {
      x->row(r) = x->row(last);
    }
  }
  return true;
}

// Mean height along `up` of each of `points` over its finite samples.
int HighestPoint(const Eigen::MatrixXd& positions, const std::vector<int>& points,
                 const Eigen::Vector3d& up) {
  int best = -1;
  double best_height = -std::numeric_limits<double>::infinity();
  for (int k : points) {
    double sum = 0.0;
    int n = 0;
    for (int r = 0; r < positions.rows(); ++r) {
      const Eigen::Vector3d p = positions.block<1, 3>(r, 3 * k).transpose();
      if (!p.allFinite()) continue;
      sum += p.dot(up);
      ++n;
    }
    if (n > 0 && sum / n > best_height) {
      best_height = sum / n;
      best = k;
    }
  }
  return best;
}

// The recording axis (signed) along which the lowest point of each frame
// moves least: the floor's normal. Used when no body part says where up is.
Eigen::Vector3d FloorNormal(const Eigen::MatrixXd& positions) {
  const int points = static_cast<int>(positions.cols() / 3);
  Eigen::Vector3d best = Eigen::Vector3d::UnitY();
  double best_spread = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      double sum = 0.0, sq = 0.0;
      int n = 0;
      for (int r = 0; r < positions.rows(); ++r) {
        double low = std::numeric_limits<double>::infinity();
        for (int k = 0; k < points; ++k) {
          const double v = sign * positions(r, 3 * k + axis);
          if (std::isfinite(v)) low = std::min(low, v);
        }
        if (!std::isfinite(low)) continue;
        sum += low;
        sq += low * low;
        ++n;
      }
      if (n < 2) continue;
      const double spread = sq / n - (sum / n) * (sum / n);
      if (spread < best_spread) {
        best_spread = spread;
        best = Eigen::Vector3d::Zero();
        best(axis) = sign;
      }
    }
  }
  return best;
}

// frames x 3 left vectors from `a` (left side) minus `b`, horizontal,
// smoothed over `window` frames and normalised; false if never defined.
bool SideVectors(const Eigen::MatrixXd& positions, int a, int b,
                 const Eigen::Vector3d& up, int window, Eigen::MatrixXd* left) {
  const int frames = static_cast<int>(positions.rows());
  Eigen::MatrixXd raw = Eigen::MatrixXd::Zero(frames, 3);
  std::vector<bool> valid(frames, false);
  for (int r = 0; r < frames; ++r) {
    Eigen::Vector3d d = (positions.block<1, 3>(r, 3 * a) -
                         positions.block<1, 3>(r, 3 * b)).transpose();
    if (!d.allFinite()) continue;
    d -= d.dot(up) * up;
    raw.row(r) = d.transpose();
    valid[r] = true;
  }
  // Moving sum over the valid rows of a centred window, then normalised.
  Eigen::MatrixXd prefix = Eigen::MatrixXd::Zero(frames + 1, 3);
  for (int r = 0; r < frames; ++r) prefix.row(r + 1) = prefix.row(r) + raw.row(r);
  left->setZero(frames, 3);
  std::vector<bool> ok(frames, false);
  const int half = std::max(0, window / 2);
  for (int r = 0; r < frames; ++r) {
    const int lo = std::max(0, r - half), hi = std::min(frames, r + half + 1);
    const Eigen::RowVector3d s = prefix.row(hi) - prefix.row(lo);
    const double norm = s.norm();
    if (norm < 1e-9) continue;
    left->row(r) = s / norm;
    ok[r] = true;
  }
  return FillFromNeighbours(ok, left);
}

}  // namespace

Eigen::MatrixXd PointsCentroid(const Eigen::MatrixXd& positions,
                               const std::vector<int>& points, bool* any) {
  const int frames = static_cast<int>(positions.rows());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(frames, 3);
  std::vector<bool> valid(frames, false);
  for (int r = 0; r < frames; ++r) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (int k : points) {
      const Eigen::Vector3d p = positions.block<1, 3>(r, 3 * k).transpose();
      if (!p.allFinite()) continue;
      sum += p;
      ++n;
    }
    if (n == 0) continue;
    out.row(r) = (sum / n).transpose();
    valid[r] = true;
  }
  *any = FillFromNeighbours(valid, &out);
  if (!*any) out.setZero();
  return out;
}

std::vector<int> PartPoints(const std::vector<int>& point_parts, int part) {
  std::vector<int> out;
  for (size_t k = 0; k < point_parts.size(); ++k)
    if (point_parts[k] == part) out.push_back(static_cast<int>(k));
  return out;
}

BodyFrame EstimateBodyFrame(const Motion& motion, double smooth_s) {
  const Eigen::MatrixXd& x = motion.positions;
  const std::vector<int>& parts = motion.point_parts;
  BodyFrame f;
  std::vector<int> all(motion.points());
  for (int k = 0; k < motion.points(); ++k) all[k] = k;
  bool any = false;
  f.root = PointsCentroid(x, PartPoints(parts, static_cast<int>(BodyPart::kTrunk)), &any);
  if (!any) f.root = PointsCentroid(x, all, &any);

  std::vector<int> legs = PartPoints(parts, static_cast<int>(BodyPart::kLeftLeg));
  const std::vector<int> right_leg = PartPoints(parts, static_cast<int>(BodyPart::kRightLeg));
  legs.insert(legs.end(), right_leg.begin(), right_leg.end());
  bool have_legs = false, have_head = false;
  const Eigen::MatrixXd leg_centre = PointsCentroid(x, legs, &have_legs);
  const Eigen::MatrixXd head = PointsCentroid(
      x, PartPoints(parts, static_cast<int>(BodyPart::kHead)), &have_head);
  Eigen::MatrixXd axis;
  if (have_legs) {
    axis = f.root - leg_centre;
  } else if (have_head) {
    axis = head - f.root;
  }
  if (axis.rows() > 0 && axis.colwise().mean().norm() > 1e-9) {
    f.up = axis.colwise().mean().transpose().normalized();
    f.size_mm = axis.rowwise().norm().mean();
  } else {
    f.up = FloorNormal(x);
    // Twice the mean distance of the points from the root: about a leg.
    double sum = 0.0;
    int n = 0;
    for (int r = 0; r < x.rows(); ++r)
      for (int k = 0; k < motion.points(); ++k) {
        const Eigen::RowVector3d d = x.block<1, 3>(r, 3 * k) - f.root.row(r);
        if (d.allFinite()) {
          sum += d.norm();
          ++n;
        }
      }
    if (n > 0) f.size_mm = 2.0 * sum / n;
  }
  if (!(f.size_mm > 1.0)) f.size_mm = 1000.0;

  const int window = static_cast<int>(std::lround(smooth_s * motion.fps));
  bool sided = false;
  for (auto [l, r] : {std::pair{BodyPart::kLeftLeg, BodyPart::kRightLeg},
                      std::pair{BodyPart::kLeftArm, BodyPart::kRightArm}}) {
    const int a = HighestPoint(x, PartPoints(parts, static_cast<int>(l)), f.up);
    const int b = HighestPoint(x, PartPoints(parts, static_cast<int>(r)), f.up);
    if (a >= 0 && b >= 0 && SideVectors(x, a, b, f.up, window, &f.left)) {
      sided = true;
      break;
    }
  }
  if (!sided) {
    Eigen::Vector3d e = Eigen::Vector3d::UnitX() - f.up.x() * f.up;
    if (e.norm() < 1e-6) e = Eigen::Vector3d::UnitZ() - f.up.z() * f.up;
    f.left = e.normalized().transpose().replicate(motion.frames(), 1);
  }
  return f;
}

}  // namespace motiondb
