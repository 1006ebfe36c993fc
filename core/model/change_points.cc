#include "core/model/change_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/base/body_frame.h"

namespace motiondb {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Gives every sample that `valid` marks false the three values of columns
// [col, col + 3) of its nearest valid sample.
void FillNearest(const std::vector<bool>& valid, int col, Eigen::MatrixXd* x) {
  const int n = static_cast<int>(valid.size());
  std::vector<int> prev(n, -1), next(n, -1);
  for (int s = 0, last = -1; s < n; ++s) {
    if (valid[s]) last = s;
    prev[s] = last;
  }
  for (int s = n - 1, last = -1; s >= 0; --s) {
    if (valid[s]) last = s;
    next[s] = last;
  }
  for (int s = 0; s < n; ++s) {
    if (valid[s]) continue;
    int from = prev[s];
    if (from < 0 || (next[s] >= 0 && next[s] - s < s - from)) from = next[s];
    if (from >= 0) x->block<1, 3>(s, col) = x->block<1, 3>(from, col);
  }
}

// samples x (3 * used points) poses in the body frame, block means of
// `step` frames, in body sizes / sqrt(points) so that Euclidean distances
// are RMS over points. Samples where a point has no data take its nearest
// sample that has.
Eigen::MatrixXd PoseSamples(const Motion& motion, int step) {
  const BodyFrame body = EstimateBodyFrame(motion);
  const int frames = motion.frames();
  const int samples = frames / step;
  std::vector<int> used;
  for (int k = 0; k < motion.points(); ++k)
    if (motion.positions.middleCols(3 * k, 3).array().isFinite().any())
      used.push_back(k);
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(samples, 3 * used.size());
  if (used.empty()) return out;
  const double scale = 1.0 / (body.size_mm * std::sqrt(static_cast<double>(used.size())));
  for (size_t u = 0; u < used.size(); ++u) {
    const int k = used[u];
    std::vector<bool> valid(samples, false);
    for (int s = 0; s < samples; ++s) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (int r = s * step; r < (s + 1) * step; ++r) {
        const Eigen::Vector3d v =
            (motion.positions.block<1, 3>(r, 3 * k) - body.root.row(r)).transpose();
        if (!v.allFinite()) continue;
        const Eigen::Vector3d left = body.left.row(r).transpose();
        const Eigen::Vector3d forward = left.cross(body.up);
        sum += Eigen::Vector3d(v.dot(left), v.dot(body.up), v.dot(forward));
        ++n;
      }
      if (n == 0) continue;
      out.block<1, 3>(s, 3 * u) = (sum * (scale / n)).transpose();
      valid[s] = true;
    }
    FillNearest(valid, 3 * static_cast<int>(u), &out);
  }
  return out;
}

// Distances between pose samples i and j for |i - j| <= band, stored as
// band_dist(i, i - j + band).
class BandDistances {
 public:
  BandDistances(const Eigen::MatrixXd& poses, int band)
      : band_(band), d_(Eigen::MatrixXd::Constant(poses.rows(), 2 * band + 1, kInf)) {
    const int n = static_cast<int>(poses.rows());
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - band); j <= std::min(n - 1, i + band); ++j)
        d_(i, i - j + band) = (poses.row(i) - poses.row(j)).norm();
  }
  double operator()(int i, int j) const { return d_(i, i - j + band_); }

 private:
  int band_;
  Eigen::MatrixXd d_;
};

// Symmetric Chamfer distance between samples [t - h, t) and [t, t + h).
double Novelty(const BandDistances& dist, int t, int h) {
  std::vector<double> col_min(h, kInf);
  double rows = 0.0;
  for (int i = t; i < t + h; ++i) {
    double row_min = kInf;
    for (int j = t - h; j < t; ++j) {
      const double d = dist(i, j);
      row_min = std::min(row_min, d);
      col_min[j - (t - h)] = std::min(col_min[j - (t - h)], d);
    }
    rows += row_min;
  }
  double cols = 0.0;
  for (double c : col_min) cols += c;
  return 0.5 * (rows + cols) / h;
}

// Local maxima of `v` within +-gap samples above `threshold`, at least
// `gap` apart (the stronger wins).
std::vector<int> Peaks(const std::vector<double>& v, int gap, double threshold) {
  const int n = static_cast<int>(v.size());
  std::vector<int> out;
  for (int i = 0; i < n; ++i) {
    if (!(v[i] > threshold)) continue;
    bool is_max = true;
    for (int j = std::max(0, i - gap); j <= std::min(n - 1, i + gap) && is_max; ++j)
      if (v[j] > v[i] || (v[j] == v[i] && j < i)) is_max = false;
    if (is_max) out.push_back(i);
  }
  return out;
}

// The split s in [t - reach, t + reach] that best assigns the samples near
// t to the side whose poses (beyond the reach, within the window) are
// nearer; t itself when either side has too few samples.
int Refine(const BandDistances& dist, int n, int t, int window, int reach) {
  const int lo = std::max(0, t - reach), hi = std::min(n, t + reach);
  const int left_lo = std::max(0, t - window), right_hi = std::min(n, t + window);
  if (lo - left_lo < 3 || right_hi - hi < 3) return t;
  std::vector<double> lean(hi - lo);  // > 0: nearer the right side
  for (int i = lo; i < hi; ++i) {
    double to_left = kInf, to_right = kInf;
    for (int j = left_lo; j < lo; ++j) to_left = std::min(to_left, dist(i, j));
    for (int j = hi; j < right_hi; ++j) to_right = std::min(to_right, dist(i, j));
    lean[i - lo] = to_left - to_right;
  }
  // cost(s) = sum_{i < s} max(lean, 0) + sum_{i >= s} max(-lean, 0).
  double cost = 0.0;
  for (double l : lean) cost += std::max(-l, 0.0);
  double best = cost;
  int best_s = lo;
  for (int s = lo; s < hi; ++s) {
    cost += std::max(lean[s - lo], 0.0) - std::max(-lean[s - lo], 0.0);
    if (cost < best) {
      best = cost;
      best_s = s + 1;
    }
  }
  return best_s;
}

Status CheckOptions(const Motion& motion, const ChangePointOptions& o) {
  if (!(motion.fps > 0) || motion.points() < 1)
    return Status::InvalidArgument(motion.name + ": change points need fps and points");
  if (!(o.rate_hz > 0) || !(o.window_s > 0) || o.min_context_s < 0 ||
      o.min_gap_s < 0 || o.refine_s < 0 || !std::isfinite(o.threshold))
    return Status::InvalidArgument("change points: option out of range");
  return Status::OK();
}

}  // namespace

Status FindChangePoints(const Motion& motion, const ChangePointOptions& options,
                        ChangePoints* out) {
  MOTIONDB_RETURN_IF_ERROR(CheckOptions(motion, options));
  *out = ChangePoints();
  const double fps = motion.fps;
  const int step = std::max(1, static_cast<int>(std::lround(fps / options.rate_hz)));
  out->step = step;
  const double rate = fps / step;
  const int n = motion.frames() / step;
  const int window = std::max(1, static_cast<int>(std::lround(options.window_s * rate)));
  const int context = std::max(1, static_cast<int>(std::lround(options.min_context_s * rate)));
  const int gap = std::max(1, static_cast<int>(std::lround(options.min_gap_s * rate)));
  const int reach = std::min(window / 2, static_cast<int>(std::lround(options.refine_s * rate)));
  out->novelty.assign(std::max(n, 0), 0.0);
  if (n < 2 * context || n < 2) return Status::OK();
  const BandDistances dist(PoseSamples(motion, step), 2 * window);
  for (int t = context; t <= n - context; ++t)
    out->novelty[t] = Novelty(dist, t, std::min({window, t, n - t}));
  std::vector<int> cuts;
  std::vector<double> strengths;
  for (int p : Peaks(out->novelty, gap, options.threshold)) {
    // Refined, but never nearer an end than the context a cut needs.
    const int s = std::clamp(Refine(dist, n, p, window, reach), context, n - context);
    // Refinement may bring two cuts too close: the stronger one stays.
    if (!cuts.empty() && s - cuts.back() < gap) {
      if (out->novelty[p] <= strengths.back()) continue;
      cuts.pop_back();
      strengths.pop_back();
    }
    cuts.push_back(s);
    strengths.push_back(out->novelty[p]);
  }
  for (size_t i = 0; i < cuts.size(); ++i) {
    const int frame = cuts[i] * step;
    if (frame <= 0 || frame >= motion.frames()) continue;
    out->cuts.push_back(frame);
    out->strengths.push_back(strengths[i]);
  }
  return Status::OK();
}

}  // namespace motiondb
