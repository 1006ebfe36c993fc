#include "core/features/window_features.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/base/body_frame.h"
#include "core/model/frequency_search.h"

namespace motiondb {

namespace {

constexpr int kTrunk = static_cast<int>(BodyPart::kTrunk);

// (frames + 1) x cols running sums of `x` (rows = frames) from row 0; with
// `whole`, only rows 0 and frames (2 x cols), added in the same order.
// Four columns advance together in one vector: a column's running sum is a
// chain of dependent additions, and four chains overlap.
Eigen::MatrixXd PrefixSums(const Eigen::MatrixXd& x, bool whole) {
  const int rows = static_cast<int>(x.rows()), cols = static_cast<int>(x.cols());
  Eigen::MatrixXd s(whole ? 2 : rows + 1, cols);
  s.row(0).setZero();
  int c = 0;
  for (; c + 4 <= cols; c += 4) {
    Eigen::Array4d sum = Eigen::Array4d::Zero();
    for (int r = 0; r < rows; ++r) {
      sum += Eigen::Array4d(x(r, c), x(r, c + 1), x(r, c + 2), x(r, c + 3));
      if (!whole) s.block<1, 4>(r + 1, c) = sum.transpose().matrix();
    }
    if (whole) s.block<1, 4>(1, c) = sum.transpose().matrix();
  }
  for (; c < cols; ++c) {
    double sum = 0.0;
    for (int r = 0; r < rows; ++r) {
      sum += x(r, c);
      if (!whole) s(r + 1, c) = sum;
    }
    if (whole) s(1, c) = sum;
  }
  return s;
}

// Frames where at least one of `points` has a finite sample: 1, else 0.
Eigen::MatrixXd ValidFrames(const Eigen::MatrixXd& positions, const std::vector<int>& points) {
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(positions.rows(), 1);
  for (int r = 0; r < positions.rows(); ++r)
    for (int k : points)
      if (positions.block<1, 3>(r, 3 * k).allFinite()) {
        v(r, 0) = 1.0;
        break;
      }
  return v;
}

// Sum over a window [a, b) of the detrended squares of a column, from its
// prefix sums (time t - origin in `timed`).
double DetrendedSquares(double sum, double squares, double timed, int a, int b,
                        double origin) {
  const double n = b - a;
  if (n < 2) return 0.0;
  const double mean_t = 0.5 * (a + b - 1) - origin;
  const double cov = timed - mean_t * sum;
  const double var_t = n * (n * n - 1) / 12.0;
  return std::max(0.0, squares - sum * sum / n - cov * cov / var_t);
}

}  // namespace

double WindowScaleSeconds(int scale) { return std::ldexp(1.0, scale); }

namespace {

int WindowLength(double fps, int scale) {
  return std::max(2, static_cast<int>(std::lround(WindowScaleSeconds(scale) * fps)));
}

// Windows of `length` frames stepping by half of it, plus one ending at the
// last frame when the steps do not reach it.
int WindowCount(int frames, int length) {
  if (frames <= length) return 1;
  const int hop = std::max(1, length / 2);
  const int stepped = (frames - length) / hop + 1;
  return stepped + ((stepped - 1) * hop + length < frames ? 1 : 0);
}

}  // namespace

FrameSpan WindowSpanAt(int frames, double fps, int scale, int index) {
  const int length = WindowLength(fps, scale);
  if (index < 0 || index >= WindowCount(frames, length)) return {0, 0};
  if (frames <= length) return {0, frames};
  const int start = std::min(index * std::max(1, length / 2), frames - length);
  return {start, start + length};
}

std::vector<FrameSpan> WindowSpans(int frames, double fps, int scale) {
  std::vector<FrameSpan> out;
  const int count = WindowCount(frames, WindowLength(fps, scale));
  for (int i = 0; i < count; ++i) out.push_back(WindowSpanAt(frames, fps, scale, i));
  return out;
}

std::vector<int> QueryScales(double seconds) {
  int below = 0;
  while (below + 1 < kWindowScales && WindowScaleSeconds(below + 1) <= seconds) ++below;
  if (WindowScaleSeconds(below) >= seconds || below + 1 == kWindowScales) return {below};
  return {below, below + 1};
}

namespace {

// A part's amplitude coordinates (root-relative; the trunk's absolute),
// each centred on its mean and 0 where missing; `finite` marks the samples.
Eigen::MatrixXd CentredCoordinates(const Eigen::MatrixXd& x, const std::vector<int>& points,
                                   const Eigen::MatrixXd* root, Eigen::MatrixXd* finite) {
  const int rows = static_cast<int>(x.rows());
  Eigen::MatrixXd z(rows, 3 * points.size());
  finite->resize(rows, z.cols());
  for (size_t i = 0; i < points.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const int c = static_cast<int>(3 * i + a);
      const double* in = x.col(3 * points[i] + a).data();
      const double* base = root != nullptr ? root->col(a).data() : nullptr;
      double* out = z.col(c).data();
      double* ok = finite->col(c).data();
      double sum = 0.0, n = 0.0;
      for (int r = 0; r < rows; ++r) {
        const double v = base != nullptr ? in[r] - base[r] : in[r];
        const bool good = std::isfinite(v);
        out[r] = good ? v : 0.0;
        ok[r] = good ? 1.0 : 0.0;
        sum += out[r];
        n += ok[r];
      }
      const double mean = n > 0 ? sum / n : 0.0;
      for (int r = 0; r < rows; ++r) out[r] = ok[r] > 0 ? out[r] - mean : 0.0;
    }
  return z;
}

}  // namespace

void FeatureFrames::AddPart(int p, const Eigen::MatrixXd& x, const std::vector<int>& points,
                            const Eigen::MatrixXd& root, const Eigen::VectorXd& t) {
  // Centred, so the running sums stay well conditioned over long takes.
  Eigen::MatrixXd finite;
  coords_[p] = CentredCoordinates(x, points, p == kTrunk ? nullptr : &root, &finite);
  const Eigen::MatrixXd& z = coords_[p];
  Sums& s = amplitude_[p];
  valid_[p] = RunningSums(ValidFrames(x, points));
  if (whole_only_) {
    WholeSums(z, finite, t, &s);
    return;
  }
  s.count = RunningSums(finite);
  s.value = RunningSums(z);
  s.square = RunningSums(z.array().square().matrix());
  s.timed = RunningSums((z.array().colwise() * t.array()).matrix());
}

// The totals PrefixSums(..., true) gives for each of the four sums, in one
// pass and the same order of additions, without the squared and timed
// copies of `z`.
void FeatureFrames::WholeSums(const Eigen::MatrixXd& z, const Eigen::MatrixXd& finite,
                              const Eigen::VectorXd& t, Sums* s) {
  const int rows = static_cast<int>(z.rows()), cols = static_cast<int>(z.cols());
  for (Eigen::MatrixXd* m : {&s->count, &s->value, &s->square, &s->timed}) {
    m->resize(2, cols);
    m->row(0).setZero();
  }
  for (int c = 0; c < cols; ++c) {
    double count = 0.0, value = 0.0, square = 0.0, timed = 0.0;
    for (int r = 0; r < rows; ++r) {
      const double v = z(r, c);
      count += finite(r, c);
      value += v;
      square += v * v;
      timed += v * t(r);
    }
    s->count(1, c) = count;
    s->value(1, c) = value;
    s->square(1, c) = square;
    s->timed(1, c) = timed;
  }
}

Eigen::MatrixXd FeatureFrames::RunningSums(const Eigen::MatrixXd& x) const {
  return PrefixSums(x, whole_only_);
}

Status FeatureFrames::Build(const Motion& motion, FeatureFrames* out) {
  return Make(motion, false, out);
}

Status FeatureFrames::BuildWhole(const Motion& motion, FeatureFrames* out) {
  return Make(motion, true, out);
}

Status FeatureFrames::Make(const Motion& motion, bool whole_only, FeatureFrames* out) {
  if (static_cast<int>(motion.point_parts.size()) != motion.points())
    return Status::InvalidArgument(motion.name + ": body-part map has " +
                                   std::to_string(motion.point_parts.size()) +
                                   " entries for " + std::to_string(motion.points()) +
                                   " points");
  FeatureFrames f;
  f.whole_only_ = whole_only;
  const Eigen::MatrixXd& x = motion.positions;
  f.frames_ = motion.frames();
  f.fps_ = motion.fps;
  f.time_origin_ = 0.5 * f.frames_;
  std::array<std::vector<int>, kNumBodyParts> members;
  std::vector<int> all;
  for (int k = 0; k < motion.points(); ++k) {
    all.push_back(k);
    if (motion.point_parts[k] >= 0 && motion.point_parts[k] < kNumBodyParts)
      members[motion.point_parts[k]].push_back(k);
  }
  bool any = false;
  Eigen::MatrixXd root = PointsCentroid(x, members[kTrunk], &any);
  if (!any) root = PointsCentroid(x, all, &any);
  Eigen::VectorXd t(f.frames_);
  for (int r = 0; r < f.frames_; ++r) t(r) = r - f.time_origin_;
  std::array<Eigen::MatrixXd, kNumBodyParts> centroid;
  std::array<bool, kNumBodyParts> has{};
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (members[p].empty()) continue;
    f.AddPart(p, x, members[p], root, t);
    centroid[p] = PointsCentroid(x, members[p], &has[p]);
    f.offset_[p] = f.RunningSums(centroid[p] - root);
  }
  f.SetBodyAxis(root, centroid, has);
  Eigen::MatrixXd outer(f.frames_, 9);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) outer.col(3 * a + b) = root.col(a).cwiseProduct(root.col(b));
  f.root_ = f.RunningSums(root);
  f.root_outer_ = f.RunningSums(outer);
  f.root_timed_ = f.RunningSums(root.array().colwise() * t.array());
  *out = std::move(f);
  return Status::OK();
}

void FeatureFrames::SetBodyAxis(const Eigen::MatrixXd& root,
                                const std::array<Eigen::MatrixXd, kNumBodyParts>& centroid,
                                const std::array<bool, kNumBodyParts>& has) {
  // Legs (the mean of the leg parts' centroids) to root, else root to head;
  // columns x, y, z, length.
  Eigen::MatrixXd axis;
  int legs = 0;
  Eigen::MatrixXd leg_sum = Eigen::MatrixXd::Zero(frames_, 3);
  for (int p : {static_cast<int>(BodyPart::kLeftLeg), static_cast<int>(BodyPart::kRightLeg)}) {
    if (!has[p]) continue;
    leg_sum += centroid[p];
    ++legs;
  }
  const int head = static_cast<int>(BodyPart::kHead);
  if (legs > 0) {
    axis = root - leg_sum / legs;
  } else if (has[head]) {
    axis = centroid[head] - root;
  } else {
    return;
  }
  Eigen::MatrixXd with_length(frames_, 4);
  with_length << axis, axis.rowwise().norm();
  axis_ = RunningSums(with_length);
}

Eigen::MatrixXd FeatureFrames::RhythmCoords(int part, int a, int b) const {
  const int ra = Row(a), rb = Row(b);
  const Sums& s = amplitude_[part];
  std::vector<int> cols;
  for (int c = 0; c < s.count.cols(); ++c)
    if (s.count(rb, c) - s.count(ra, c) == b - a) cols.push_back(c);
  Eigen::MatrixXd x(b - a, cols.size());
  for (size_t i = 0; i < cols.size(); ++i) x.col(i) = coords_[part].col(cols[i]).segment(a, b - a);
  return x;
}

void FeatureFrames::Rhythms(int a, int b, Shape* shape) const {
  // One window: every part's spectrum on the same frames and grid.
  std::vector<Eigen::MatrixXd> coords;
  std::vector<int> parts;
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (!shape->present[p]) continue;
    coords.push_back(RhythmCoords(p, a, b));
    parts.push_back(p);
  }
  std::vector<const Eigen::MatrixXd*> sets;
  for (const Eigen::MatrixXd& x : coords) sets.push_back(&x);
  const double duration = (b - a) / fps_;
  const std::vector<double> hz =
      DominantFrequencies(sets, fps_, 1.0 / duration, kMaxRhythmHz, kRhythmRows);
  for (size_t i = 0; i < parts.size(); ++i) shape->rhythm_hz[parts[i]] = hz[i];
}

FeatureFrames::Shape FeatureFrames::WindowShape(int a, int b) const {
  Shape shape;
  if (whole_only_ && (a != 0 || b != frames_)) return shape;  // not answerable
  const int n = b - a;
  const int ra = Row(a), rb = Row(b);
  // The body's up axis and size over the window (core/features/descriptor.h).
  Eigen::Vector3d up(0, 1, 0);
  double size = 0.0;
  if (axis_.rows() > 0) {
    const Eigen::RowVector4d s = axis_.row(rb) - axis_.row(ra);
    if (s.head<3>().norm() >= 1e-9) up = s.head<3>().transpose().normalized();
    size = s(3) / n;
  }
  const double scale = size > 1e-6 ? 1.0 / size : 1.0;
  for (int p = 0; p < kNumBodyParts; ++p) {
    const Sums& s = amplitude_[p];
    if (s.count.cols() == 0) continue;
    double squares = 0.0;
    int complete = 0;
    for (int c = 0; c < s.count.cols(); ++c) {
      if (s.count(rb, c) - s.count(ra, c) < n) continue;
      ++complete;
      squares += DetrendedSquares(s.value(rb, c) - s.value(ra, c), s.square(rb, c) - s.square(ra, c),
                                  s.timed(rb, c) - s.timed(ra, c), a, b, time_origin_);
    }
    if (complete == 0) continue;
    shape.present[p] = true;
    shape.amplitude_mm[p] = std::sqrt(squares / (static_cast<double>(n) * complete));
    if (n < 2 || valid_[p](rb, 0) - valid_[p](ra, 0) <= 0) continue;
    if (p != kTrunk) {
      const Eigen::Vector3d mean = (offset_[p].row(rb) - offset_[p].row(ra)).transpose() / n;
      shape.posture[p] = mean.dot(up) * scale;
      continue;
    }
    // The trunk: RMS of the root's detrended height.
    const Eigen::Vector3d sum = (root_.row(rb) - root_.row(ra)).transpose();
    const Eigen::Vector3d timed = (root_timed_.row(rb) - root_timed_.row(ra)).transpose() -
                                  (0.5 * (a + b - 1) - time_origin_) * sum;
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = root_outer_(rb, 3 * i + j) - root_outer_(ra, 3 * i + j);
    const double var_t = n * (static_cast<double>(n) * n - 1) / 12.0;
    m -= sum * sum.transpose() / n + timed * timed.transpose() / var_t;
    shape.posture[p] = std::sqrt(std::max(0.0, up.dot(m * up)) / n) * scale;
  }
  Rhythms(a, b, &shape);
  return shape;
}

void WindowFeatures(const FeatureFrames& frames, int start, int end, std::vector<float>* out) {
  const FeatureFrames::Shape shape = frames.WindowShape(start, end);
  out->assign(kFeatureDims, 0.0f);
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (!shape.present[p]) continue;
    float* f = out->data() + p * kFeaturesPerPart;
    if (shape.rhythm_hz[p] > 0)
      f[0] = static_cast<float>(kRhythmScale * std::log2(shape.rhythm_hz[p]));
    f[1] = static_cast<float>(std::log2(1.0 + shape.amplitude_mm[p] / 10.0));
    f[2] = static_cast<float>(kPostureScale * shape.posture[p]);
  }
}

Status ComputeMotionFeatures(const Motion& motion, const MotionModel& model,
                             MotionFeatures* out) {
  if (model.segments.empty()) return Status::InvalidArgument(motion.name + ": no segments");
  FeatureFrames frames;
  MOTIONDB_RETURN_IF_ERROR(FeatureFrames::Build(motion, &frames));
  MotionFeatures f;
  f.segments.resize(model.segments.size());
  for (size_t i = 0; i < model.segments.size(); ++i) {
    const SegmentModel& s = model.segments[i];
    if (s.start < 0 || s.end > motion.frames() || s.end <= s.start)
      return Status::InvalidArgument(motion.name + ": segment " + std::to_string(i) +
                                     " is outside the motion");
    WindowFeatures(frames, s.start, s.end, &f.segments[i]);
  }
  WindowFeatures(frames, 0, motion.frames(), &f.whole);
  for (int scale = 0; scale < kWindowScales; ++scale) {
    std::vector<float> one;
    for (const FrameSpan& w : WindowSpans(motion.frames(), motion.fps, scale)) {
      WindowFeatures(frames, w.start, w.end, &one);
      f.windows[scale].insert(f.windows[scale].end(), one.begin(), one.end());
    }
  }
  *out = std::move(f);
  return Status::OK();
}

}  // namespace motiondb
