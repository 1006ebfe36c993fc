#include "core/model/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "core/model/basis.h"
#include "core/model/fit_segment.h"

namespace motiondb {

namespace {

// Every oscillator must make at least this many cycles over the source, so
// the network learns a repeating cycle rather than a one-off clock.
constexpr double kMinCycles = 2.0;

// Mean over points of each axis per frame (NaN samples left out; NaN when
// a frame has no data on an axis).
Eigen::MatrixXd Centroid(const Eigen::MatrixXd& x) {
  const int points = static_cast<int>(x.cols() / 3);
  Eigen::MatrixXd c(x.rows(), 3);
  for (int r = 0; r < x.rows(); ++r) {
    for (int a = 0; a < 3; ++a) {
      double sum = 0.0;
      int n = 0;
      for (int k = 0; k < points; ++k) {
        const double v = x(r, 3 * k + a);
        if (std::isnan(v)) continue;
        sum += v;
        ++n;
      }
      c(r, a) = n > 0 ? sum / n : std::nan("");
    }
  }
  return c;
}

// Least-squares slope (per second) of each column of y over rows
// [first, first + count), NaN rows left out; 0 with fewer than two rows.
Eigen::RowVectorXd Slopes(const Eigen::MatrixXd& y, int first, int count, double fps) {
  Eigen::RowVectorXd slope = Eigen::RowVectorXd::Zero(y.cols());
  for (int c = 0; c < y.cols(); ++c) {
    double st = 0, sy = 0, stt = 0, sty = 0;
    int n = 0;
    for (int r = first; r < first + count; ++r) {
      const double v = y(r, c);
      if (std::isnan(v)) continue;
      const double t = r / fps;
      st += t;
      sy += v;
      stt += t * t;
      sty += t * v;
      ++n;
    }
    const double den = n * stt - st * st;
    if (n >= 2 && den > 0) slope(c) = (n * sty - st * sy) / den;
  }
  return slope;
}

// The centroid's velocity repeated for every point (a rigid translation).
Eigen::RowVectorXd PerPoint(const Eigen::RowVectorXd& velocity3, int points) {
  Eigen::RowVectorXd v(3 * points);
  for (int k = 0; k < points; ++k) v.segment(3 * k, 3) = velocity3;
  return v;
}

Motion WithoutDrift(const Motion& source, const Eigen::RowVectorXd& drift) {
  Motion m = source;
  for (int r = 0; r < m.frames(); ++r) m.positions.row(r) -= drift * (r / m.fps);
  return m;
}

// Drift over the longest whole number of cycles of `hz` ending at the last
// frame, so the cycle itself does not tilt the line.
Eigen::RowVectorXd DriftOverCycles(const Motion& source, const Eigen::MatrixXd& centroid,
                                   double hz) {
  const int n = source.frames();
  int count = n;
  if (hz > 0) {
    const double cycles = std::floor(n / source.fps * hz);
    if (cycles >= 1) count = std::clamp(static_cast<int>(std::lround(cycles * source.fps / hz)), 2, n);
  }
  return PerPoint(Slopes(centroid, n - count, count, source.fps), source.points());
}

// For every coordinate, recorded - model at the last frame (0 where the
// last frame has no sample).
Eigen::RowVectorXd EndOffset(const Eigen::MatrixXd& recorded, const Eigen::MatrixXd& model) {
  const int last = static_cast<int>(recorded.rows()) - 1;
  Eigen::RowVectorXd offset = recorded.row(last) - model.row(last);
  for (int c = 0; c < offset.size(); ++c)
    if (std::isnan(offset(c))) offset(c) = 0.0;
  return offset;
}

Status FitRhythm(const Motion& source, const FitOptions& options, GeneratorModel* model) {
  const int n = source.frames();
  const double duration = n / source.fps;
  FitOptions o = options;
  o.min_hz = std::max(options.min_hz, kMinCycles / duration);
  o.cuts.clear();
  o.auto_segments = false;
  o.auto_size = false;
  const Eigen::MatrixXd centroid = Centroid(source.positions);
  // A first drift over the whole clip keeps the walk out of the search.
  const Eigen::RowVectorXd rough = PerPoint(Slopes(centroid, 0, n, source.fps), source.points());
  const Motion flat = WithoutDrift(source, rough);
  const SegmentRange range{0, n, 0, n};
  std::vector<double> freqs;
  MOTIONDB_RETURN_IF_ERROR(SearchSegmentFrequencies(flat, o, range, &freqs));
  model->drift_mm_per_s = DriftOverCycles(source, centroid, freqs.front());
  const Motion detrended = WithoutDrift(source, model->drift_mm_per_s);
  const WeightPlan plan = ChooseWeightPlan(detrended, o, freqs, range);
  MOTIONDB_RETURN_IF_ERROR(FitSegmentWeights(detrended, freqs, plan, range, &model->rhythm));
  model->kind = GeneratorKind::kRhythm;
  model->offset_decay_s = 0.5 / freqs.front();
  return Status::OK();
}

// The last pose with data per coordinate (0 where a coordinate has none).
Eigen::RowVectorXd LastPose(const Eigen::MatrixXd& x) {
  Eigen::RowVectorXd pose = Eigen::RowVectorXd::Zero(x.cols());
  for (int c = 0; c < x.cols(); ++c) {
    for (int r = static_cast<int>(x.rows()) - 1; r >= 0; --r) {
      if (!std::isnan(x(r, c))) {
        pose(c) = x(r, c);
        break;
      }
    }
  }
  return pose;
}

void FitHold(const Motion& source, GeneratorModel* model) {
  const int n = source.frames();
  model->kind = GeneratorKind::kHold;
  model->drift_mm_per_s = Eigen::RowVectorXd::Zero(3 * source.points());
  SegmentModel& seg = model->rhythm;
  seg = SegmentModel();
  seg.end = n;
  seg.basis.oscillators = 0;
  seg.weights = LastPose(source.positions);
  model->offset_decay_s = 0.0;
}

}  // namespace

const char* GeneratorKindName(GeneratorKind kind) {
  return kind == GeneratorKind::kHold ? "hold" : "rhythm";
}

int ExtraFrames(double seconds, double fps) {
  return static_cast<int>(std::lround(seconds * fps));
}

Status CheckGenerateSeconds(std::string_view field, double seconds, double fps) {
  const std::string name(field);
  if (!std::isfinite(seconds) || seconds <= 0)
    return Status::InvalidArgument(name + " must be a positive number of seconds (got " +
                                   std::to_string(seconds) + ")");
  if (seconds > kMaxGenerateSeconds)
    return Status::InvalidArgument(name + " must be at most " +
                                   std::to_string(static_cast<int>(kMaxGenerateSeconds)) +
                                   " seconds (got " + std::to_string(seconds) + ")");
  if (!(fps > 0) || seconds * fps > kMaxGenerateFrames)
    return Status::InvalidArgument(name + ": " + std::to_string(seconds) + " s at " +
                                   std::to_string(fps) + " fps is over " +
                                   std::to_string(kMaxGenerateFrames) + " frames");
  return Status::OK();
}

Status FitGenerator(const Motion& source, const FitOptions& options, GeneratorModel* model) {
  const auto start = std::chrono::steady_clock::now();
  if (!(source.fps > 0)) return Status::InvalidArgument("motion fps must be positive");
  if (source.points() == 0 || source.positions.cols() != 3 * source.points())
    return Status::InvalidArgument("motion " + source.name + " has no points");
  if (source.frames() < 2 * kMinSegmentFrames)
    return Status::InvalidArgument("motion " + source.name + " has " +
                                   std::to_string(source.frames()) + " frames; a generator needs " +
                                   std::to_string(2 * kMinSegmentFrames));
  *model = GeneratorModel();
  model->fps = source.fps;
  model->frames = source.frames();
  model->points = source.points();
  const double duration = source.frames() / source.fps;
  if (std::max(options.min_hz, kMinCycles / duration) < options.max_hz) {
    MOTIONDB_RETURN_IF_ERROR(FitRhythm(source, options, model));
  } else {
    FitHold(source, model);
  }
  GeneratorState state = StateAtFrame(*model, 0);
  Eigen::MatrixXd fit;
  MOTIONDB_RETURN_IF_ERROR(PlayGenerator(*model, 1.0, model->frames, &state, &fit));
  model->end_offset_mm = EndOffset(source.positions, fit);
  model->fit_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::OK();
}

GeneratorState StateAtFrame(const GeneratorModel& model, int frame) {
  GeneratorState state;
  const double t = frame / model.fps;
  for (double f : model.rhythm.frequencies_hz) state.phase_cycles.push_back(f * t);
  state.drift_mm = model.drift_mm_per_s * t;
  return state;
}

void EvaluateRhythm(const GeneratorModel& model, const Eigen::MatrixXd& phases,
                    Eigen::MatrixXd* positions) {
  const SegmentModel& seg = model.rhythm;
  const int rows = static_cast<int>(phases.rows());
  if (seg.basis.oscillators == 0) {
    *positions = seg.weights.row(0).replicate(rows, 1);
    return;
  }
  // theta = 2 pi f t with f = 1 Hz and t = phase (cycles).
  std::vector<Eigen::MatrixXd> factors(seg.basis.oscillators);
  std::vector<const Eigen::MatrixXd*> pointers;
  for (int i = 0; i < seg.basis.oscillators; ++i) {
    AxisFactor(seg.basis, 1.0, phases.col(i), &factors[i]);
    pointers.push_back(&factors[i]);
  }
  Eigen::MatrixXd phi;
  CombineFactors(seg.basis, pointers, &phi);
  *positions = phi * seg.weights;
}

Status PlayGenerator(const GeneratorModel& model, double tempo, int frames,
                     GeneratorState* state, Eigen::MatrixXd* positions) {
  if (!std::isfinite(tempo) || tempo <= 0)
    return Status::InvalidArgument("tempo must be positive and finite");
  if (frames < 0 || frames > kMaxGenerateFrames)
    return Status::InvalidArgument("frames must be in [0, " +
                                   std::to_string(kMaxGenerateFrames) + "]");
  const int n = static_cast<int>(model.rhythm.frequencies_hz.size());
  if (static_cast<int>(state->phase_cycles.size()) != n ||
      state->drift_mm.size() != model.drift_mm_per_s.size())
    return Status::InvalidArgument("generator state does not match the model");
  const double dt = tempo / model.fps;
  Eigen::MatrixXd phases(frames, n);
  for (int i = 0; i < n; ++i) {
    const double step = model.rhythm.frequencies_hz[i] * dt;
    for (int r = 0; r < frames; ++r) phases(r, i) = state->phase_cycles[i] + r * step;
  }
  EvaluateRhythm(model, phases, positions);
  for (int r = 0; r < frames; ++r)
    positions->row(r) += state->drift_mm + model.drift_mm_per_s * (r * dt);
  for (int i = 0; i < n; ++i) {
    // Keep phases small so long plays do not lose precision.
    const double p = state->phase_cycles[i] + frames * model.rhythm.frequencies_hz[i] * dt;
    state->phase_cycles[i] = p - std::floor(p);
  }
  state->drift_mm += model.drift_mm_per_s * (frames * dt);
  return Status::OK();
}

Status ExtendMotion(const Motion& source, const FitOptions& options, double seconds,
                    Motion* extended, GeneratorModel* model_out) {
  MOTIONDB_RETURN_IF_ERROR(CheckGenerateSeconds("seconds", seconds, source.fps));
  GeneratorModel model;
  MOTIONDB_RETURN_IF_ERROR(FitGenerator(source, options, &model));
  const int n = source.frames();
  const int total = n + ExtraFrames(seconds, source.fps);
  GeneratorState state = StateAtFrame(model, 0);
  Eigen::MatrixXd positions;
  MOTIONDB_RETURN_IF_ERROR(PlayGenerator(model, 1.0, total, &state, &positions));
  if (model.offset_decay_s > 0) {
    for (int r = 0; r < total; ++r) {
      const double dt = std::abs(r - (n - 1)) / source.fps;
      positions.row(r) += model.end_offset_mm * std::exp(-dt / model.offset_decay_s);
    }
  } else {
    positions.row(n - 1) += model.end_offset_mm;
  }
  *extended = source;
  extended->positions = std::move(positions);
  if (model_out != nullptr) *model_out = std::move(model);
  return Status::OK();
}

}  // namespace motiondb
