#include "core/model/generator.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>

#include "core/base/body_frame.h"
#include "core/model/basis.h"
#include "core/model/fit_segment.h"

namespace motiondb {

namespace {

// Every oscillator must make at least this many cycles over the source, so
// the network learns a repeating cycle rather than a one-off clock.
constexpr double kMinCycles = 2.0;
// The end velocity is the slope over the last this many seconds of frames.
constexpr double kVelocitySeconds = 0.05;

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

// Least-squares line (value at t = 0 and slope per second) of each column
// of y over rows [first, first + count), NaN rows left out; a flat line
// through the mean with fewer than two rows.
struct Lines {
  Eigen::RowVectorXd at_zero, slope;
};
Lines FitLines(const Eigen::MatrixXd& y, int first, int count, double fps) {
  Lines lines{Eigen::RowVectorXd::Zero(y.cols()), Eigen::RowVectorXd::Zero(y.cols())};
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
    if (n == 0) continue;
    const double den = n * stt - st * st;
    if (n >= 2 && den > 0) lines.slope(c) = (n * sty - st * sy) / den;
    lines.at_zero(c) = (sy - lines.slope(c) * st) / n;
  }
  return lines;
}

// A 3-vector per point repeated for every point.
Eigen::RowVectorXd PerPoint(const Eigen::RowVectorXd& v3, int points) {
  Eigen::RowVectorXd v(3 * points);
  for (int k = 0; k < points; ++k) v.segment(3 * k, 3) = v3;
  return v;
}

Motion MinusPath(const Motion& source, const Eigen::MatrixXd& path) {
  Motion m = source;
  for (int r = 0; r < m.frames(); ++r) m.positions.row(r) -= PerPoint(path.row(r), m.points());
  return m;
}

// Mean of each column over rows [first, first + count), NaN left out.
Eigen::RowVectorXd MeanRows(const Eigen::MatrixXd& y, int first, int count) {
  Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(y.cols());
  for (int c = 0; c < y.cols(); ++c) {
    int n = 0;
    for (int r = first; r < first + count; ++r) {
      if (std::isnan(y(r, c))) continue;
      mean(c) += y(r, c);
      ++n;
    }
    if (n > 0) mean(c) /= n;
  }
  return mean;
}

// The path's line at the end: through the centroid's mean over the last
// cycle (`window` frames), sloped by the change of that mean from the cycle
// before, which a periodic motion on a straight walk leaves exact; the
// least-squares line over the last window when there is no cycle before.
Lines EndLine(const Eigen::MatrixXd& centroid, int window, double fps) {
  const int n = static_cast<int>(centroid.rows());
  window = std::clamp(window, 2, n);
  if (2 * window > n) return FitLines(centroid, n - window, window, fps);
  Lines line;
  const Eigen::RowVectorXd last = MeanRows(centroid, n - window, window);
  const Eigen::RowVectorXd before = MeanRows(centroid, n - 2 * window, window);
  line.slope = (last - before) * (fps / window);
  const double t_mid = (n - 0.5 * (window + 1)) / fps;
  line.at_zero = last - line.slope * t_mid;
  return line;
}

// The centroid averaged over a centred window of `window` frames; within
// half a window of either end, where that window does not fit, the line
// fitted over the first window or `tail`.
Eigen::MatrixXd SmoothPath(const Eigen::MatrixXd& centroid, int window, double fps,
                           const Lines& tail) {
  const int n = static_cast<int>(centroid.rows());
  const int half = std::clamp(window / 2, 0, (n - 1) / 2);
  const int width = 2 * half + 1;
  const Lines head = FitLines(centroid, 0, width, fps);
  Eigen::MatrixXd path(n, 3);
  for (int r = 0; r < n; ++r) {
    const double t = r / fps;
    if (r < half) {
      path.row(r) = head.at_zero + head.slope * t;
    } else if (r >= n - half) {
      path.row(r) = tail.at_zero + tail.slope * t;
    } else {
      for (int a = 0; a < 3; ++a) {
        double sum = 0;
        int count = 0;
        for (int i = r - half; i <= r + half; ++i) {
          if (std::isnan(centroid(i, a))) continue;
          sum += centroid(i, a);
          ++count;
        }
        path(r, a) = count > 0 ? sum / count : tail.at_zero(a) + tail.slope(a) * t;
      }
    }
  }
  return path;
}

// The cycle from the pose relative to the centroid, the path averaged over
// that cycle, and the network on the source minus the path.
Status FitRhythm(const Motion& source, const FitOptions& options, GeneratorModel* model) {
  const int n = source.frames();
  FitOptions o = options;
  o.min_hz = std::max(options.min_hz, kMinCycles * source.fps / n);
  o.oscillators = 1;
  o.cuts.clear();
  o.auto_segments = false;
  o.auto_size = false;
  const Eigen::MatrixXd centroid = Centroid(source.positions);
  const SegmentRange range{0, n, 0, n};
  std::vector<double> freqs;
  MOTIONDB_RETURN_IF_ERROR(SearchSegmentFrequencies(MinusPath(source, centroid), o, range, &freqs));
  const int window = static_cast<int>(std::lround(source.fps / freqs.front()));
  const Lines tail = EndLine(centroid, window, source.fps);
  model->path_mm = SmoothPath(centroid, window, source.fps, tail);
  model->drift_mm_per_s = PerPoint(tail.slope, source.points());
  model->drift_origin_mm = PerPoint(tail.at_zero, source.points());
  const Motion relative = MinusPath(source, model->path_mm);
  const WeightPlan plan = ChooseWeightPlan(relative, o, freqs, range);
  MOTIONDB_RETURN_IF_ERROR(FitSegmentWeights(relative, freqs, plan, range, &model->rhythm));
  model->kind = GeneratorKind::kRhythm;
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

// Too short for a cycle: the last pose, standing still.
void FitHold(const Motion& source, GeneratorModel* model) {
  const int n = source.frames();
  const int points = source.points();
  model->kind = GeneratorKind::kHold;
  const Eigen::MatrixXd centroid = Centroid(source.positions);
  model->path_mm = centroid.row(n - 1).replicate(n, 1);
  for (int a = 0; a < 3; ++a)
    if (std::isnan(model->path_mm(0, a))) model->path_mm.col(a).setZero();
  model->drift_mm_per_s = Eigen::RowVectorXd::Zero(3 * points);
  model->drift_origin_mm = PerPoint(model->path_mm.row(0), points);
  SegmentModel& seg = model->rhythm;
  seg = SegmentModel();
  seg.end = n;
  seg.basis.oscillators = 0;
  seg.weights = LastPose(source.positions) - model->drift_origin_mm;
}

// The source reconstructed: rhythm + path, without the end offset.
void Reconstruct(const GeneratorModel& model, Eigen::MatrixXd* positions) {
  GeneratorState state = StateAtFrame(model, 0);
  state.drift_mm.setZero();
  GeneratorModel still = model;
  still.drift_mm_per_s.setZero();
  PlayGenerator(still, 1.0, model.frames, &state, positions);
  for (int r = 0; r < model.frames; ++r)
    positions->row(r) += PerPoint(model.path_mm.row(r), model.points);
}

// The body extrapolation's state at the end of the source (needs
// end_pose_mm): the root's horizontal velocity and mean height, the
// relative pose's velocity over the last kVelocitySeconds and its mean.
void FitBodyEnd(const Motion& source, GeneratorModel* model) {
  const int n = source.frames();
  const int points = source.points();
  const BodyFrame frame = EstimateBodyFrame(source);
  const int last = std::min(n, std::max(3, static_cast<int>(std::lround(kVelocitySeconds * source.fps))));
  Eigen::RowVector3d v = FitLines(frame.root, n - last, last, source.fps).slope;
  model->up = frame.up.transpose();
  v -= v.dot(model->up) * model->up;
  model->root_velocity_mm_per_s = v;
  model->end_root_mm = frame.root.row(n - 1);
  model->mean_root_height_mm = (frame.root * frame.up).mean();
  Eigen::MatrixXd relative = source.positions;
  for (int r = 0; r < n; ++r) relative.row(r) -= PerPoint(frame.root.row(r), points);
  model->relative_velocity_mm_per_s = FitLines(relative, n - last, last, source.fps).slope;
  const Eigen::RowVectorXd end_relative = model->end_pose_mm - PerPoint(model->end_root_mm, points);
  model->mean_relative_mm = MeanRows(relative, 0, n);
  for (int c = 0; c < relative.cols(); ++c)
    if (relative.col(c).array().isNaN().all()) model->mean_relative_mm(c) = end_relative(c);
}

// Rhythm, path and the end state; the continuation's blend is left at its
// defaults (rhythm only, offset decaying over half a cycle).
Status FitCore(const Motion& source, const FitOptions& options, GeneratorModel* model) {
  *model = GeneratorModel();
  model->fps = source.fps;
  model->frames = source.frames();
  model->points = source.points();
  if (std::max(options.min_hz, kMinCycles * source.fps / source.frames()) < options.max_hz) {
    MOTIONDB_RETURN_IF_ERROR(FitRhythm(source, options, model));
    model->offset_decay_s = 0.5 / model->rhythm.frequencies_hz.front();
  } else {
    FitHold(source, model);
  }
  Eigen::MatrixXd fit;
  Reconstruct(*model, &fit);
  const int n = source.frames();
  model->end_offset_mm = source.positions.row(n - 1) - fit.row(n - 1);
  model->end_pose_mm = source.positions.row(n - 1);
  for (int c = 0; c < fit.cols(); ++c) {
    if (!std::isnan(model->end_offset_mm(c))) continue;
    model->end_offset_mm(c) = 0.0;
    model->end_pose_mm(c) = fit(n - 1, c);
  }
  FitBodyEnd(source, model);
  return Status::OK();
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
  auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", v);
    return std::string(buf);
  };
  if (!std::isfinite(seconds) || seconds <= 0)
    return Status::InvalidArgument(name + " must be a positive number of seconds (got " +
                                   num(seconds) + ")");
  if (seconds > kMaxGenerateSeconds)
    return Status::InvalidArgument(name + " must be at most " +
                                   std::to_string(static_cast<int>(kMaxGenerateSeconds)) +
                                   " seconds (got " + num(seconds) + ")");
  if (!(fps > 0) || seconds * fps > kMaxGenerateFrames)
    return Status::InvalidArgument(name + ": " + num(seconds) + " s at " + num(fps) +
                                   " fps is over " +
                                   std::to_string(kMaxGenerateFrames) + " frames");
  return Status::OK();
}

GeneratorState StateAtFrame(const GeneratorModel& model, int frame) {
  GeneratorState state;
  const double t = frame / model.fps;
  for (double f : model.rhythm.frequencies_hz) {
    const double p = f * t;
    state.phase_cycles.push_back(p - std::floor(p));
  }
  state.drift_mm = model.drift_origin_mm + model.drift_mm_per_s * t;
  return state;
}

void EvaluateRhythm(const GeneratorModel& model, const Eigen::MatrixXd& phases,
                    Eigen::MatrixXd* positions, const Eigen::VectorXd* time_rate) {
  const SegmentModel& seg = model.rhythm;
  const int rows = static_cast<int>(phases.rows());
  if (seg.basis.oscillators == 0) {
    *positions = seg.weights.row(0).replicate(rows, 1);
    return;
  }
  if (seg.basis.centers != CenterKind::kHarmonic) {
    Eigen::MatrixXd freqs(rows, seg.basis.oscillators);
    for (int r = 0; r < rows; ++r)
      for (int i = 0; i < seg.basis.oscillators; ++i)
        freqs(r, i) = seg.frequencies_hz[i] * (time_rate != nullptr ? (*time_rate)(r) : 1.0);
    Eigen::MatrixXd phi;
    EvaluateBasisAtPhases(seg.basis, phases, freqs, &phi);
    *positions = phi * seg.weights;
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
  const Eigen::VectorXd rate = Eigen::VectorXd::Constant(frames, tempo);
  EvaluateRhythm(model, phases, positions, &rate);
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

namespace {

// The branches of the continuation over `rows` frames after the last
// source frame (row 0 is one frame after it).
Eigen::MatrixXd RhythmBranch(const GeneratorModel& model, double offset_decay_s, int rows) {
  GeneratorState state = StateAtFrame(model, model.frames);
  Eigen::MatrixXd out;
  PlayGenerator(model, 1.0, rows, &state, &out);
  if (offset_decay_s > 0) {
    for (int r = 0; r < rows; ++r)
      out.row(r) += model.end_offset_mm * std::exp(-(r + 1) / model.fps / offset_decay_s);
  }
  return out;
}

// The body extrapolation's time constants (s), chosen on bench/extend_bench
// (bench/README.md): the root's velocity decays with kRootGlide, the
// relative pose's with kPoseGlide; the pose and the root's height relax
// towards their means with kPoseRelax.
constexpr double kRootGlide = 0.5;
constexpr double kPoseGlide = 0.1;
constexpr double kPoseRelax = 0.5;

// How far a velocity decaying with time constant tau carries in s seconds.
double Reach(double s, double tau) { return tau * (1 - std::exp(-s / tau)); }

Eigen::MatrixXd BodyBranch(const GeneratorModel& model, int rows) {
  const int points = model.points;
  const Eigen::RowVectorXd end_relative = model.end_pose_mm - PerPoint(model.end_root_mm, points);
  Eigen::MatrixXd out(rows, model.end_pose_mm.size());
  for (int r = 0; r < rows; ++r) {
    const double s = (r + 1) / model.fps;
    const double settle = 1 - std::exp(-s / kPoseRelax);
    const Eigen::RowVector3d root =
        model.end_root_mm + model.root_velocity_mm_per_s * Reach(s, kRootGlide) +
        model.up * ((model.mean_root_height_mm - model.end_root_mm.dot(model.up)) * settle);
    const Eigen::RowVectorXd moved =
        end_relative + model.relative_velocity_mm_per_s * Reach(s, kPoseGlide);
    out.row(r) = PerPoint(root, points) + model.mean_relative_mm +
                 (moved - model.mean_relative_mm) * (1 - settle);
  }
  return out;
}

Eigen::MatrixXd Continue(const GeneratorModel& model, int rows) {
  const Eigen::MatrixXd body = BodyBranch(model, rows);
  if (model.rhythm_weight <= 0) return body;
  const Eigen::MatrixXd rhythm = RhythmBranch(model, model.offset_decay_s, rows);
  return model.rhythm_weight * rhythm + (1 - model.rhythm_weight) * body;
}

// Candidates of the backtest: offset decays in cycles of the rhythm, and
// rhythm weights.
constexpr double kOffsetCycles[] = {0.25, 0.5, 1.0};
constexpr double kRhythmWeights[] = {0.25, 0.5, 0.75, 1.0};
// The backtest holds out this fraction of the source (at most kBacktestSeconds).
constexpr double kBacktestFraction = 0.2;
constexpr double kBacktestSeconds = 1.0;
constexpr double kBacktestMargin = 0.9;
// Held-out windows, each half a window before the next.
constexpr int kBacktestWindows = 3;

double Mpjpe(const Eigen::MatrixXd& recorded, const Eigen::MatrixXd& predicted) {
  return ComputeAbsoluteErrors(recorded, predicted).mpjpe_mm;
}

// The backtest's errors on one held-out window: the body extrapolation's
// and every blend's, [offset cycle][rhythm weight], added to *errors.
struct BacktestErrors {
  double body = 0.0;
  double blend[std::size(kOffsetCycles)][std::size(kRhythmWeights)] = {};
  int windows = 0;
};

// Fits the core on source frames [0, end) and scores the continuation on
// the next `held`. False when that prefix cannot be fitted or has no cycle.
bool ScoreWindow(const Motion& source, const FitOptions& options, int end, int held,
                 BacktestErrors* errors) {
  Motion part = source;
  part.positions = source.positions.topRows(end);
  GeneratorModel m;
  if (!FitCore(part, options, &m).ok() || m.rhythm.frequencies_hz.empty()) return false;
  const Eigen::MatrixXd truth = source.positions.middleRows(end, held);
  const double cycle = 1.0 / m.rhythm.frequencies_hz[0];
  const Eigen::MatrixXd body = BodyBranch(m, held);
  errors->body += Mpjpe(truth, body);
  for (size_t o = 0; o < std::size(kOffsetCycles); ++o) {
    const Eigen::MatrixXd rhythm = RhythmBranch(m, kOffsetCycles[o] * cycle, held);
    for (size_t i = 0; i < std::size(kRhythmWeights); ++i) {
      const double w = kRhythmWeights[i];
      errors->blend[o][i] += Mpjpe(truth, w * rhythm + (1 - w) * body);
    }
  }
  ++errors->windows;
  return true;
}

// Scores the continuation on the last kBacktestWindows windows of the
// source (each fitted on the frames before it) and picks the blend and
// offset decay with the least total error. False when too short.
bool Backtest(const Motion& source, const FitOptions& options, GeneratorModel* choice) {
  const int n = source.frames();
  const int held = std::min(static_cast<int>(std::lround(kBacktestFraction * n)),
                            static_cast<int>(std::lround(kBacktestSeconds * source.fps)));
  if (held < 4 || n - held < 2 * kMinSegmentFrames) return false;
  BacktestErrors errors;
  for (int k = 0; k < kBacktestWindows; ++k) {
    const int end = n - held - k * (held / 2);
    if (end < 2 * kMinSegmentFrames) break;
    if (!ScoreWindow(source, options, end, held, &errors)) break;
  }
  // The body extrapolation alone is the default; a share of the rhythm must
  // beat it by kBacktestMargin over the windows to be trusted.
  choice->offset_decay_s = kOffsetCycles[0];
  choice->rhythm_weight = 0.0;
  if (errors.windows == 0) return true;
  choice->backtest_mpjpe_mm = errors.body / errors.windows;
  double best = kBacktestMargin * errors.body;
  for (size_t o = 0; o < std::size(kOffsetCycles); ++o) {
    for (size_t i = 0; i < std::size(kRhythmWeights); ++i) {
      if (errors.blend[o][i] >= best) continue;
      best = errors.blend[o][i];
      choice->backtest_mpjpe_mm = best / errors.windows;
      choice->offset_decay_s = kOffsetCycles[o];  // in cycles until the final fit
      choice->rhythm_weight = kRhythmWeights[i];
    }
  }
  return true;
}

}  // namespace

Status FitGenerator(const Motion& source, const FitOptions& options, GeneratorModel* model) {
  const auto start = std::chrono::steady_clock::now();
  if (!(source.fps > 0)) return Status::InvalidArgument("motion fps must be positive");
  if (source.points() == 0 || source.positions.cols() != 3 * source.points())
    return Status::InvalidArgument("motion " + source.name + " has no points");
  if (source.frames() < 2 * kMinSegmentFrames)
    return Status::InvalidArgument("motion " + source.name + " has " +
                                   std::to_string(source.frames()) + " frames; a generator needs " +
                                   std::to_string(2 * kMinSegmentFrames));
  GeneratorModel choice;
  const bool tested = Backtest(source, options, &choice);
  MOTIONDB_RETURN_IF_ERROR(FitCore(source, options, model));
  if (tested) {
    const double cycle =
        model->rhythm.frequencies_hz.empty() ? 0.0 : 1.0 / model->rhythm.frequencies_hz[0];
    model->offset_decay_s = choice.offset_decay_s * cycle;
    model->rhythm_weight = cycle > 0 ? choice.rhythm_weight : 0.0;
    model->backtest_mpjpe_mm = choice.backtest_mpjpe_mm;
  } else if (model->kind == GeneratorKind::kHold) {
    model->rhythm_weight = 0.0;
  }
  model->fit_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::OK();
}

Status ExtendMotion(const Motion& source, const FitOptions& options, double seconds,
                    Motion* extended, GeneratorModel* model_out) {
  MOTIONDB_RETURN_IF_ERROR(CheckGenerateSeconds("seconds", seconds, source.fps));
  GeneratorModel model;
  MOTIONDB_RETURN_IF_ERROR(FitGenerator(source, options, &model));
  const int n = source.frames();
  const int extra = ExtraFrames(seconds, source.fps);
  Eigen::MatrixXd own;
  Reconstruct(model, &own);
  // The end offset, decaying backwards, makes the reconstruction meet the
  // last recorded pose, where the continuation starts.
  for (int r = 0; r < n; ++r) {
    const double dt = (n - 1 - r) / source.fps;
    const double k = model.offset_decay_s > 0 ? std::exp(-dt / model.offset_decay_s) : (r == n - 1);
    own.row(r) += model.end_offset_mm * k;
  }
  *extended = source;
  extended->positions.resize(n + extra, own.cols());
  extended->positions.topRows(n) = own;
  if (extra > 0) extended->positions.bottomRows(extra) = Continue(model, extra);
  if (model_out != nullptr) *model_out = std::move(model);
  return Status::OK();
}

}  // namespace motiondb
