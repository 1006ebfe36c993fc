#include "core/model/fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "core/model/basis.h"
#include "core/model/fit_segment.h"
#include "core/model/frequency_search.h"
#include "core/model/least_squares.h"
#include "core/model/model_selection.h"
#include "core/model/segmentation.h"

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

const char* CenterKindName(CenterKind kind) {
  switch (kind) {
    case CenterKind::kHarmonic: return "harmonic";
    case CenterKind::kPendulum: return "nonlinear";
  }
  return "unknown";
}

bool ParseCenterKind(std::string_view name, CenterKind* kind) {
  for (CenterKind k : {CenterKind::kHarmonic, CenterKind::kPendulum}) {
    if (name == CenterKindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

int BasisSpec::satellites() const { return BasisSatellites(*this); }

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

void SetSegmentation(SegmentsMode mode, const std::vector<int>& cuts,
                     bool size_given, FitOptions* options) {
  options->cuts = mode == SegmentsMode::kCuts ? cuts : std::vector<int>();
  options->auto_segments = mode == SegmentsMode::kAuto;
  options->auto_size = options->auto_segments && !size_given;
}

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
  if (!(options.noise_floor_mm >= 0) || !(options.max_segment_mpjpe_mm > 0))
    return Status::InvalidArgument("noise floor must be >= 0 and the segment error bound > 0");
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
                         double* relative_error,
                         const std::vector<double>& known) {
  if (!known.empty() && static_cast<int>(known.size()) != options.oscillators - 1)
    return Status::InvalidArgument("frequency search: " + std::to_string(known.size()) +
                                   " known frequencies for " +
                                   std::to_string(options.oscillators) + " oscillators");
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
  SearchOutcome found = RunFrequencySearch(x, fps, options, known);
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

// The segments between options.cuts (one when there are none), each of
// options' network or of the size AICc picks (options.auto_size).
Status FitAtCuts(const Motion& motion, const FitOptions& options, MotionModel* out) {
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
    out->blend_frames = std::max(
        1, std::min(static_cast<int>(std::lround(kBlendSeconds * motion.fps)),
                    shortest / 4));
  }
  const int w = out->blend_frames;
  for (size_t i = 0; i + 1 < bounds.size(); ++i) {
    SegmentRange range;
    range.start = bounds[i];
    range.end = bounds[i + 1];
    range.fit_start = std::max(0, bounds[i] - w);
    range.fit_end = std::min(motion.frames(), bounds[i + 1] + w);
    SegmentModel seg;
    MOTIONDB_RETURN_IF_ERROR(FitSegmentModel(motion, options, range, &seg, nullptr));
    out->segments.push_back(std::move(seg));
  }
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
  if (options.cuts.empty() && options.auto_segments) {
    MOTIONDB_RETURN_IF_ERROR(
        SegmentMotion(motion, options, &out.blend_frames, &out.segments));
  } else {
    MOTIONDB_RETURN_IF_ERROR(FitAtCuts(motion, options, &out));
  }
  if (out.segments.size() == 1) {
    // One segment over every frame: the reconstruction is that segment's
    // fit, whose errors FitSegmentWeights measured on the same frames.
    out.relative_error = out.segments[0].relative_error;
    out.mpjpe_mm = out.segments[0].mpjpe_mm;
  } else {
    Eigen::MatrixXd recon;
    MOTIONDB_RETURN_IF_ERROR(ReconstructMotion(out, &recon));
    out.relative_error = RelativeError(motion.positions, recon);
    out.mpjpe_mm = ComputeAbsoluteErrors(motion.positions, recon).mpjpe_mm;
  }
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
