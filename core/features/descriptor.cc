#include "core/features/descriptor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace motiondb {

namespace {

// frames x 3 centroid of `points` per frame over the finite ones; frames
// without any take the nearest frame that has one. False when no frame has.
bool Centroid(const Eigen::MatrixXd& x, const std::vector<int>& points,
              Eigen::MatrixXd* out) {
  const int frames = static_cast<int>(x.rows());
  out->setZero(frames, 3);
  std::vector<bool> valid(frames, false);
  bool any = false;
  for (int r = 0; r < frames; ++r) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (int k : points) {
      const Eigen::Vector3d p = x.block<1, 3>(r, 3 * k).transpose();
      if (!p.allFinite()) continue;
      sum += p;
      ++n;
    }
    if (n == 0) continue;
    out->row(r) = (sum / n).transpose();
    valid[r] = any = true;
  }
  if (!any) return false;
  int last = -1;
  for (int r = 0; r < frames; ++r) {
    if (valid[r]) {
      last = r;
    } else if (last >= 0) {
      out->row(r) = out->row(last);
    }
  }
  // Leading frames (before the first valid one) take the first valid.
  int first = 0;
  while (!valid[first]) ++first;
  for (int r = 0; r < first; ++r) out->row(r) = out->row(first);
  return true;
}


// Per-part centroid tracks and the root track (trunk, else all points,
// else zero).
struct PartTracks {
  std::array<Eigen::MatrixXd, kNumBodyParts> centroid;
  std::array<bool, kNumBodyParts> present{};
  Eigen::MatrixXd root;
};

void GatherParts(const Eigen::MatrixXd& positions,
                 const std::vector<int>& point_parts, PartTracks* t) {
  const int frames = static_cast<int>(positions.rows());
  const int points = static_cast<int>(point_parts.size());
  std::array<std::vector<int>, kNumBodyParts> members;
  std::vector<int> all;
  for (int k = 0; k < points; ++k) {
    if (point_parts[k] >= 0 && point_parts[k] < kNumBodyParts)
      members[point_parts[k]].push_back(k);
    all.push_back(k);
  }
  for (int p = 0; p < kNumBodyParts; ++p)
    t->present[p] =
        !members[p].empty() && Centroid(positions, members[p], &t->centroid[p]);
  const int trunk = static_cast<int>(BodyPart::kTrunk);
  if (t->present[trunk]) {
    t->root = t->centroid[trunk];
  } else if (!Centroid(positions, all, &t->root)) {
    t->root.setZero(frames, 3);
  }
}

// Body frame from the segment's means: up from the legs to the root (else
// root to head, else +Y), left from the right to the left side. *rot has
// rows left, up, forward; *size is the mean up-vector length.
void BodyAxes(const PartTracks& t, int frames, Eigen::Matrix3d* rot,
              double* size) {
  const int ll = static_cast<int>(BodyPart::kLeftLeg);
  const int rl = static_cast<int>(BodyPart::kRightLeg);
  const int la = static_cast<int>(BodyPart::kLeftArm);
  const int ra = static_cast<int>(BodyPart::kRightArm);
  const int head = static_cast<int>(BodyPart::kHead);
  Eigen::Vector3d up(0, 1, 0);
  *size = 0.0;
  if (t.present[ll] || t.present[rl]) {
    Eigen::MatrixXd legs = Eigen::MatrixXd::Zero(frames, 3);
    int n = 0;
    for (int p : {ll, rl})
      if (t.present[p]) {
        legs += t.centroid[p];
        ++n;
      }
    legs /= n;
    const Eigen::MatrixXd d = t.root - legs;
    up = d.colwise().mean().transpose();
    *size = d.rowwise().norm().mean();
  } else if (t.present[head]) {
    const Eigen::MatrixXd d = t.centroid[head] - t.root;
    up = d.colwise().mean().transpose();
    *size = d.rowwise().norm().mean();
  }
  if (up.norm() < 1e-9) up = Eigen::Vector3d(0, 1, 0);
  up.normalize();
  Eigen::Vector3d left = Eigen::Vector3d::Zero();
  if (t.present[ll] && t.present[rl]) {
    left = (t.centroid[ll] - t.centroid[rl]).colwise().mean().transpose();
  } else if (t.present[la] && t.present[ra]) {
    left = (t.centroid[la] - t.centroid[ra]).colwise().mean().transpose();
  }
  left -= left.dot(up) * up;
  if (left.norm() < 1e-9) {
    // No sides: any horizontal axis (the recording's X projected).
    left = Eigen::Vector3d(1, 0, 0) - up.x() * up;
    if (left.norm() < 1e-9) left = Eigen::Vector3d(0, 0, 1) - up.z() * up;
  }
  left.normalize();
  const Eigen::Vector3d forward = left.cross(up);
  rot->row(0) = left.transpose();
  rot->row(1) = up.transpose();
  rot->row(2) = forward.transpose();
}

// Each present part relative to the root (the trunk: the detrended root),
// rotated, scaled and linearly resampled to n samples.
void ResampleParts(const PartTracks& t, const Eigen::Matrix3d& rot,
                   double scale, int frames, int n, PartTrajectories* out) {
  const int trunk = static_cast<int>(BodyPart::kTrunk);
  for (int p = 0; p < kNumBodyParts; ++p) {
    out->parts[p].clear();
    if (!t.present[p]) continue;
    Eigen::MatrixXd rel;
    if (p == trunk) {
      rel = t.root;
      DetrendColumns(&rel);
    } else {
      rel = t.centroid[p] - t.root;
    }
    rel = (rel * rot.transpose()) * scale;
    std::vector<float>& v = out->parts[p];
    v.resize(3 * n);
    for (int i = 0; i < n; ++i) {
      const double tt = static_cast<double>(i) * (frames - 1) / (n - 1);
      const int r0 = std::min(static_cast<int>(tt), frames - 2);
      const double a = tt - r0;
      for (int c = 0; c < 3; ++c)
        v[3 * i + c] =
            static_cast<float>((1 - a) * rel(r0, c) + a * rel(r0 + 1, c));
    }
  }
}

}  // namespace

Status ComputePartTrajectories(const Eigen::MatrixXd& positions,
                               const std::vector<int>& point_parts, double fps,
                               const TrajectoryOptions& options,
                               PartTrajectories* out) {
  const int frames = static_cast<int>(positions.rows());
  const int points = static_cast<int>(point_parts.size());
  if (positions.cols() != 3 * points)
    return Status::InvalidArgument(
        "trajectories: positions have " + std::to_string(positions.cols()) +
        " columns for " + std::to_string(points) + " points");
  if (!(fps > 0)) return Status::InvalidArgument("trajectories: fps must be positive");
  if (frames < 2)
    return Status::InvalidArgument("trajectories: need at least 2 frames");
  if (!(options.rate_hz > 0) || options.max_samples < 2)
    return Status::InvalidArgument(
        "trajectories: rate_hz must be > 0 and max_samples >= 2");

  PartTracks tracks;
  GatherParts(positions, point_parts, &tracks);
  Eigen::Matrix3d rot;
  double size = 0.0;
  BodyAxes(tracks, frames, &rot, &size);
  if (!options.heading_normalise) rot.setIdentity();
  const double scale =
      options.scale_normalise && size > 1e-6 ? 1.0 / size : 1.0;

  const double duration = frames / fps;
  const int n = std::clamp(static_cast<int>(std::lround(duration * options.rate_hz)),
                           2, options.max_samples);
  out->samples = n;
  ResampleParts(tracks, rot, scale, frames, n, out);
  return Status::OK();
}

double DtwDistance(const float* a, int na, const float* b, int nb, int dims,
                   int band) {
  auto row_norm_mean = [dims](const float* x, int n) {
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
      double q = 0.0;
      for (int c = 0; c < dims; ++c) q += double(x[i * dims + c]) * x[i * dims + c];
      s += std::sqrt(q);
    }
    return n > 0 ? s / n : 0.0;
  };
  if (na <= 0 || nb <= 0) return row_norm_mean(na > 0 ? a : b, na > 0 ? na : nb);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> prev(nb + 1, inf), cur(nb + 1, inf);
  prev[0] = 0.0;
  // The band is around the diagonal scaled to the two lengths and at least
  // wide enough that the corner (na, nb) stays reachable.
  for (int i = 1; i <= na; ++i) {
    int lo = 1, hi = nb;
    if (band > 0) {
      const int width = std::max(band, (nb + na - 1) / na);
      const double centre = static_cast<double>(i) * nb / na;
      lo = std::max(1, static_cast<int>(std::floor(centre - width)));
      hi = std::min(nb, static_cast<int>(std::ceil(centre + width)));
    }
    std::fill(cur.begin(), cur.end(), inf);
    const float* ra = a + (i - 1) * dims;
    for (int j = lo; j <= hi; ++j) {
      const float* rb = b + (j - 1) * dims;
      double q = 0.0;
      for (int c = 0; c < dims; ++c) {
        const double d = double(ra[c]) - rb[c];
        q += d * d;
      }
      const double best = std::min({prev[j], prev[j - 1], cur[j - 1]});
      cur[j] = std::sqrt(q) + best;
    }
    std::swap(prev, cur);
  }
  return prev[nb] / (na + nb);
}

std::array<double, kNumBodyParts> PartDtwDistances(const PartTrajectories& a,
                                                   const PartTrajectories& b,
                                                   int band) {
  std::array<double, kNumBodyParts> d{};
  for (int p = 0; p < kNumBodyParts; ++p) {
    const std::vector<float>& x = a.parts[p];
    const std::vector<float>& y = b.parts[p];
    if (x.empty() && y.empty()) continue;
    d[p] = DtwDistance(x.data(), x.empty() ? 0 : a.samples, y.data(),
                       y.empty() ? 0 : b.samples, 3, band);
  }
  return d;
}

void DetrendColumns(Eigen::MatrixXd* x) {
  const int n = static_cast<int>(x->rows());
  if (n < 2) return;
  const double tm = (n - 1) / 2.0;
  double stt = 0.0;
  for (int r = 0; r < n; ++r) stt += (r - tm) * (r - tm);
  for (int c = 0; c < x->cols(); ++c) {
    const double mean = x->col(c).mean();
    double sty = 0.0;
    for (int r = 0; r < n; ++r) sty += (r - tm) * ((*x)(r, c) - mean);
    const double slope = sty / stt;
    for (int r = 0; r < n; ++r) (*x)(r, c) -= mean + slope * (r - tm);
  }
}

}  // namespace motiondb
