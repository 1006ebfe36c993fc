#include "core/fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "core/basis.h"
#include "core/frequency_search.h"
#include "core/least_squares.h"

namespace motiondb {

const char* BasisKindName(BasisKind kind) {
  switch (kind) {
    case BasisKind::kTorus: return "torus";
    case BasisKind::kPaperRbf: return "paper";
    case BasisKind::kHarmonic: return "harmonic";
    case BasisKind::kPolynomial: return "polynomial";
  }
  return "unknown";
}

bool ParseBasisKind(std::string_view name, BasisKind* kind) {
  static const BasisKind kAll[] = {BasisKind::kTorus, BasisKind::kPaperRbf,
                                   BasisKind::kHarmonic,
                                   BasisKind::kPolynomial};
  for (BasisKind k : kAll) {
    if (name == BasisKindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

int BasisSpec::satellites() const { return BasisSatellites(*this); }

namespace {

constexpr int kMinSegmentFrames = 8;

}  // namespace

double RelativeError(const Eigen::MatrixXd& x, const Eigen::MatrixXd& fit) {
  const int points = static_cast<int>(x.cols() / 3);
  double total = 0.0;
  int counted = 0;
  for (int k = 0; k < points; ++k) {
    double sum_rel = 0.0;
    int axes = 0;
    for (int a = 0; a < 3; ++a) {
      const int c = 3 * k + a;
      double err = 0.0, norm = 0.0;
      for (int r = 0; r < x.rows(); ++r) {
        const double v = x(r, c);
        if (std::isnan(v)) continue;
        const double d = v - fit(r, c);
        err += d * d;
        norm += v * v;
      }
      if (norm > 0) {
        sum_rel += err / norm;
        ++axes;
      } else if (err > 0) {
        // A coordinate that is identically zero: relative error undefined;
        // count it as fully wrong only if the fit is not zero too.
        sum_rel += 1.0;
        ++axes;
      }
    }
    if (axes > 0) {
      total += std::sqrt(sum_rel / axes);
      ++counted;
    }
  }
  return counted > 0 ? total / counted : 0.0;
}

namespace {

struct AbsoluteErrors {
  double rmse_mm = 0.0;
  double mpjpe_mm = 0.0;
  double sq_sum = 0.0;     // sum of squared coordinate errors
  int64_t coord_count = 0;
  double dist_sum = 0.0;   // sum of per-point Euclidean errors
  int64_t point_count = 0;
};

AbsoluteErrors ComputeAbsoluteErrors(const Eigen::MatrixXd& x,
                                     const Eigen::MatrixXd& fit) {
  AbsoluteErrors e;
  const int points = static_cast<int>(x.cols() / 3);
  for (int r = 0; r < x.rows(); ++r) {
    for (int k = 0; k < points; ++k) {
      double d2 = 0.0;
      bool valid = true;
      for (int a = 0; a < 3; ++a) {
        const double v = x(r, 3 * k + a);
        if (std::isnan(v)) {
          valid = false;
          continue;
        }
        const double d = v - fit(r, 3 * k + a);
        d2 += d * d;
        e.sq_sum += d * d;
        ++e.coord_count;
      }
      if (valid) {
        e.dist_sum += std::sqrt(d2);
        ++e.point_count;
      }
    }
  }
  if (e.coord_count > 0) e.rmse_mm = std::sqrt(e.sq_sum / e.coord_count);
  if (e.point_count > 0) e.mpjpe_mm = e.dist_sum / e.point_count;
  return e;
}

// Frame times (s) of `rows` frames starting `offset` frames after t = 0.
Eigen::VectorXd FrameTimes(int rows, int offset, double fps) {
  Eigen::VectorXd t(rows);
  for (int i = 0; i < rows; ++i) t(i) = static_cast<double>(i + offset) / fps;
  return t;
}

// Seconds of cross-fade on each side of a segment boundary.
constexpr double kBlendSeconds = 0.2;

// Columns of the points named in `names` (all points when empty).
Status SearchColumns(const Motion& motion,
                     const std::vector<std::string>& names,
                     std::vector<int>* cols) {
  cols->clear();
  if (names.empty()) {
    for (int c = 0; c < 3 * motion.points(); ++c) cols->push_back(c);
    return Status::OK();
  }
  for (const std::string& n : names) {
    auto it = std::find(motion.point_names.begin(), motion.point_names.end(), n);
    if (it == motion.point_names.end()) {
      return Status::InvalidArgument("--frequency-markers: '" + n +
                                     "' is not a joint/marker of " +
                                     motion.name);
    }
    const int k = static_cast<int>(it - motion.point_names.begin());
    for (int a = 0; a < 3; ++a) cols->push_back(3 * k + a);
  }
  return Status::OK();
}

}  // namespace

Status ValidateFitOptions(const FitOptions& options, const Motion& motion) {
  if (options.oscillators < 1 || options.oscillators > 4)
    return Status::InvalidArgument("oscillators must be 1..4, got " +
                                   std::to_string(options.oscillators));
  if (options.satellites < 1 || options.satellites > 1024)
    return Status::InvalidArgument("satellites must be 1..1024, got " +
                                   std::to_string(options.satellites));
  if (!(motion.fps > 0) || !std::isfinite(motion.fps))
    return Status::InvalidArgument(motion.name + ": fps must be positive");
  if (motion.points() < 1 || motion.positions.cols() != 3 * motion.points())
    return Status::InvalidArgument(motion.name +
                                   ": positions do not match the point list");
  if (motion.frames() < kMinSegmentFrames)
    return Status::InvalidArgument(
        motion.name + ": needs at least " + std::to_string(kMinSegmentFrames) +
        " frames, has " + std::to_string(motion.frames()));
  int prev = 0;
  for (size_t i = 0; i < options.cuts.size(); ++i) {
    const int c = options.cuts[i];
    if (c <= prev || c >= motion.frames())
      return Status::InvalidArgument(
          "segments: cut " + std::to_string(c) + " (position " +
          std::to_string(i + 1) + ") must increase and lie in (0, " +
          std::to_string(motion.frames()) + ")");
    if (c - prev < kMinSegmentFrames)
      return Status::InvalidArgument("segments: segment ending at frame " +
                                     std::to_string(c) + " is shorter than " +
                                     std::to_string(kMinSegmentFrames) +
                                     " frames");
    prev = c;
  }
  if (motion.frames() - prev < kMinSegmentFrames)
    return Status::InvalidArgument("segments: last segment is shorter than " +
                                   std::to_string(kMinSegmentFrames) +
                                   " frames");
  if (!(options.max_hz > 0) || (options.min_hz > 0 && options.min_hz >= options.max_hz))
    return Status::InvalidArgument("frequency range is empty");
  if (options.search == FrequencySearchKind::kUniformGrid &&
      options.grid_points != 0 &&
      (options.grid_points < 2 || options.grid_points > 1000))
    return Status::InvalidArgument("grid points must be 0 (auto) or 2..1000, got " +
                                   std::to_string(options.grid_points));
  std::vector<int> cols;
  return SearchColumns(motion, options.frequency_markers, &cols);
}

Status SearchFrequencies(const Eigen::MatrixXd& coords, double fps,
                         const FitOptions& options,
                         std::vector<double>* frequencies_hz,
                         double* relative_error) {
  if (coords.rows() < kMinSegmentFrames)
    return Status::InvalidArgument("frequency search needs at least " +
                                   std::to_string(kMinSegmentFrames) +
                                   " frames");
  const std::vector<int> cols = CompleteColumnIndices(coords);
  if (cols.empty())
    return Status::InvalidArgument(
        "frequency search: no coordinate has data in every frame");
  Eigen::MatrixXd x(coords.rows(), cols.size());
  for (size_t i = 0; i < cols.size(); ++i) x.col(i) = coords.col(cols[i]);
  SearchOutcome found = RunFrequencySearch(x, fps, options);
  *frequencies_hz = found.frequencies_hz;
  if (relative_error != nullptr) *relative_error = found.error;
  return Status::OK();
}

namespace {

// The segment's network at frames [first, first + count).
Status EvaluateSegmentRange(const SegmentModel& segment, double fps, int first,
                            int count, Eigen::MatrixXd* positions) {
  if (!(fps > 0)) return Status::InvalidArgument("fps must be positive");
  if (segment.end <= segment.start)
    return Status::InvalidArgument("segment has no frames");
  if (segment.origin > segment.start)
    return Status::Corruption("segment origin " + std::to_string(segment.origin) +
                              " is after its start " +
                              std::to_string(segment.start));
  if (static_cast<int>(segment.frequencies_hz.size()) !=
      segment.basis.oscillators)
    return Status::Corruption("segment has " +
                              std::to_string(segment.frequencies_hz.size()) +
                              " frequencies for " +
                              std::to_string(segment.basis.oscillators) +
                              " oscillators");
  if (segment.weights.rows() != segment.basis.satellites() + 1)
    return Status::Corruption("segment weights have " +
                              std::to_string(segment.weights.rows()) +
                              " rows, basis needs " +
                              std::to_string(segment.basis.satellites() + 1));
  Eigen::VectorXd t = FrameTimes(count, first - segment.origin, fps);
  Eigen::MatrixXd phi;
  EvaluateBasis(segment.basis, segment.frequencies_hz, t, &phi);
  positions->noalias() = phi * segment.weights;
  return Status::OK();
}

}  // namespace

Status EvaluateSegment(const SegmentModel& segment, double fps,
                       Eigen::MatrixXd* positions) {
  return EvaluateSegmentRange(segment, fps, segment.start, segment.frames(),
                              positions);
}

namespace {

// Fits the network of segment [start, end) on the frames [fit_start,
// fit_end) around it (the blend zones), with t = 0 at fit_start.
Status FitSegment(const Motion& motion, const FitOptions& options, int start,
                  int end, int fit_start, int fit_end, SegmentModel* seg) {
  const int frames = fit_end - fit_start;
  const double fps = motion.fps;
  Eigen::MatrixXd x = motion.positions.middleRows(fit_start, frames);

  // 1. Frequencies from the search coordinates.
  std::vector<int> cols;
  MOTIONDB_RETURN_IF_ERROR(
      SearchColumns(motion, options.frequency_markers, &cols));
  Eigen::MatrixXd xs(frames, cols.size());
  for (size_t i = 0; i < cols.size(); ++i) xs.col(i) = x.col(cols[i]);
  std::vector<double> freqs;
  MOTIONDB_RETURN_IF_ERROR(
      SearchFrequencies(xs, fps, options, &freqs, nullptr));

  // 2. Sharpness and ridge chosen by the error on held-out frames: fit on
  // every q-th frame, test on the frames halfway between (complete
  // coordinates only; one Gram matrix per sharpness serves every ridge).
  const SearchPlan plan = PlanSearch(options, frames, fps);
  BasisSpec spec = plan.spec;
  Eigen::VectorXd t_all = FrameTimes(frames, 0, fps);
  double best_lambda = 1e-6;
  const std::vector<int> cols_ok = CompleteColumnIndices(x);
  const int q = std::max(2, plan.stride);
  std::vector<int> train, test;
  for (int r = 0; r < frames; ++r) {
    if (r % q == 0) train.push_back(r);
    if (r % q == q / 2) test.push_back(r);
  }
  if (!cols_ok.empty() && static_cast<int>(train.size()) > 8) {
    Eigen::MatrixXd x_train(train.size(), cols_ok.size());
    Eigen::MatrixXd x_test(test.size(), cols_ok.size());
    Eigen::VectorXd t_train(train.size()), t_test(test.size());
    for (size_t i = 0; i < train.size(); ++i) {
      for (size_t c = 0; c < cols_ok.size(); ++c)
        x_train(i, c) = x(train[i], cols_ok[c]);
      t_train(i) = t_all(train[i]);
    }
    for (size_t i = 0; i < test.size(); ++i) {
      for (size_t c = 0; c < cols_ok.size(); ++c)
        x_test(i, c) = x(test[i], cols_ok[c]);
      t_test(i) = t_all(test[i]);
    }
    double best_err = std::numeric_limits<double>::infinity();
    double best_sharp = spec.sharpness;
    for (double sharp : SharpnessCandidates(spec)) {
      BasisSpec s = spec;
      s.sharpness = sharp;
      Eigen::MatrixXd phi_train, phi_test;
      EvaluateBasis(s, freqs, t_train, &phi_train);
      EvaluateBasis(s, freqs, t_test, &phi_test);
      const Eigen::MatrixXd g = Gram(phi_train);
      const Eigen::MatrixXd b = phi_train.transpose() * x_train;
      for (double lambda : {1e-9, 1e-7, 1e-5, 1e-3}) {
        const Eigen::MatrixXd w = RidgeSolve(g, b, lambda);
        const double err = (x_test - phi_test * w).squaredNorm();
        if (err < best_err) {
          best_err = err;
          best_sharp = sharp;
          best_lambda = lambda;
        }
      }
    }
    spec.sharpness = best_sharp;
  }

  // 3. Final weights on every frame; errors from the reconstruction itself.
  Eigen::MatrixXd phi;
  EvaluateBasis(spec, freqs, t_all, &phi);
  seg->start = start;
  seg->end = end;
  seg->origin = fit_start;
  seg->frequencies_hz = freqs;
  seg->basis = spec;
  seg->weights = SolveWeights(phi, x, best_lambda);
  Eigen::MatrixXd fit;
  MOTIONDB_RETURN_IF_ERROR(EvaluateSegment(*seg, fps, &fit));
  const Eigen::MatrixXd own = motion.positions.middleRows(start, end - start);
  seg->relative_error = RelativeError(own, fit);
  AbsoluteErrors e = ComputeAbsoluteErrors(own, fit);
  seg->rmse_mm = e.rmse_mm;
  seg->mpjpe_mm = e.mpjpe_mm;
  return Status::OK();
}

}  // namespace

Status FitMotion(const Motion& motion, const FitOptions& options,
                 MotionModel* model) {
  MOTIONDB_RETURN_IF_ERROR(ValidateFitOptions(options, motion));
  const auto t0 = std::chrono::steady_clock::now();
  MotionModel out;
  out.fps = motion.fps;
  out.frames = motion.frames();
  out.points = motion.points();
  std::vector<int> bounds;
  bounds.push_back(0);
  for (int c : options.cuts) bounds.push_back(c);
  bounds.push_back(motion.frames());
  // Blend zones: kBlendSeconds each side of a cut, at most a quarter of the
  // shortest segment so zones never overlap.
  if (bounds.size() > 2) {
    int shortest = motion.frames();
    for (size_t i = 0; i + 1 < bounds.size(); ++i)
      shortest = std::min(shortest, bounds[i + 1] - bounds[i]);
    out.blend_frames = std::max(
        1, std::min(static_cast<int>(std::lround(kBlendSeconds * motion.fps)),
                    shortest / 4));
  }
  const int w = out.blend_frames;
  for (size_t i = 0; i + 1 < bounds.size(); ++i) {
    SegmentModel seg;
    const int fit_start = std::max(0, bounds[i] - w);
    const int fit_end = std::min(motion.frames(), bounds[i + 1] + w);
    MOTIONDB_RETURN_IF_ERROR(FitSegment(motion, options, bounds[i],
                                        bounds[i + 1], fit_start, fit_end,
                                        &seg));
    out.segments.push_back(std::move(seg));
  }
  Eigen::MatrixXd recon;
  MOTIONDB_RETURN_IF_ERROR(ReconstructMotion(out, &recon));
  out.relative_error = RelativeError(motion.positions, recon);
  out.mpjpe_mm = ComputeAbsoluteErrors(motion.positions, recon).mpjpe_mm;
  out.fit_seconds = std::chrono::duration<double>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
  *model = std::move(out);
  return Status::OK();
}

Status ReconstructMotion(const MotionModel& model, Eigen::MatrixXd* positions) {
  if (model.segments.empty())
    return Status::InvalidArgument("model has no segments");
  const int w = model.blend_frames;
  if (w < 0) return Status::Corruption("negative blend width");
  Eigen::MatrixXd out(model.frames, 3 * model.points);
  const int n = static_cast<int>(model.segments.size());
  for (int i = 0; i < n; ++i) {
    const SegmentModel& seg = model.segments[i];
    if (seg.start < 0 || seg.end > model.frames ||
        seg.weights.cols() != 3 * model.points ||
        (i > 0 && seg.start != model.segments[i - 1].end) ||
        (i > 0 && seg.start - w < model.segments[i - 1].start) ||
        (i == 0 && seg.start != 0) || (i == n - 1 && seg.end != model.frames))
      return Status::Corruption("segment [" + std::to_string(seg.start) + ", " +
                                std::to_string(seg.end) +
                                ") does not fit the model");
    Eigen::MatrixXd part;
    MOTIONDB_RETURN_IF_ERROR(EvaluateSegment(seg, model.fps, &part));
    out.middleRows(seg.start, seg.frames()) = part;
  }
  // Cross-fade each cut: frames [cut - w, cut + w) mix the segment that
  // ends at the cut with the one that starts there (smoothstep weights).
  for (int i = 0; i + 1 < n && w > 0; ++i) {
    const SegmentModel& a = model.segments[i];
    const SegmentModel& b = model.segments[i + 1];
    const int lo = a.end - w, count = 2 * w;
    if (b.origin > lo)
      return Status::Corruption("segment " + std::to_string(i + 1) +
                                " was not fitted across its blend zone");
    Eigen::MatrixXd pa, pb;
    MOTIONDB_RETURN_IF_ERROR(EvaluateSegmentRange(a, model.fps, lo, count, &pa));
    MOTIONDB_RETURN_IF_ERROR(EvaluateSegmentRange(b, model.fps, lo, count, &pb));
    for (int k = 0; k < count; ++k) {
      const double u = (k + 0.5) / count;
      const double s = u * u * (3 - 2 * u);
      out.row(lo + k) = (1 - s) * pa.row(k) + s * pb.row(k);
    }
  }
  *positions = std::move(out);
  return Status::OK();
}

namespace {

// The columns (3 per point) of `points` in `m`.
Eigen::MatrixXd PointColumns(const Eigen::MatrixXd& m,
                             const std::vector<int>& points) {
  Eigen::MatrixXd out(m.rows(), 3 * static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) {
    out.middleCols(3 * static_cast<Eigen::Index>(i), 3) =
        m.middleCols(3 * points[i], 3);
  }
  return out;
}

}  // namespace

Status CompareFrequencyTransfer(const Motion& motion, const FitOptions& options,
                                const std::vector<std::string>& markers,
                                std::vector<TransferWay>* ways) {
  std::vector<bool> named(motion.point_names.size(), false);
  for (const std::string& name : markers) {
    bool found = false;
    for (size_t i = 0; i < motion.point_names.size(); ++i) {
      if (motion.point_names[i] == name) named[i] = found = true;
    }
    if (!found) {
      return Status::InvalidArgument("frequency markers: " + motion.name +
                                     " has no joint/marker named \"" + name +
                                     "\"");
    }
  }
  std::vector<int> named_idx, other_idx;
  std::vector<std::string> other_names;
  for (size_t i = 0; i < named.size(); ++i) {
    if (named[i]) {
      named_idx.push_back(static_cast<int>(i));
    } else {
      other_idx.push_back(static_cast<int>(i));
      other_names.push_back(motion.point_names[i]);
    }
  }
  if (named_idx.empty() || other_idx.empty()) {
    return Status::InvalidArgument(
        "frequency markers: a transfer needs named markers and at least one "
        "other point");
  }
  std::vector<TransferWay> out(3);
  out[0].search_on = "markers";
  out[0].search_points = markers;
  out[1].search_on = "others";
  out[1].search_points = other_names;
  out[2].search_on = "all";
  out[2].search_points = motion.point_names;
  const Eigen::MatrixXd recorded_named = PointColumns(motion.positions, named_idx);
  const Eigen::MatrixXd recorded_other = PointColumns(motion.positions, other_idx);
  for (TransferWay& way : out) {
    FitOptions o = options;
    o.frequency_markers = way.search_points;
    MOTIONDB_RETURN_IF_ERROR(FitMotion(motion, o, &way.model));
    Eigen::MatrixXd recon;
    MOTIONDB_RETURN_IF_ERROR(ReconstructMotion(way.model, &recon));
    const Eigen::MatrixXd fit_named = PointColumns(recon, named_idx);
    const Eigen::MatrixXd fit_other = PointColumns(recon, other_idx);
    way.mpjpe_markers_mm =
        ComputeAbsoluteErrors(recorded_named, fit_named).mpjpe_mm;
    way.mpjpe_others_mm =
        ComputeAbsoluteErrors(recorded_other, fit_other).mpjpe_mm;
    way.relative_error_markers = RelativeError(recorded_named, fit_named);
    way.relative_error_others = RelativeError(recorded_other, fit_other);
  }
  *ways = std::move(out);
  return Status::OK();
}

}  // namespace motiondb
