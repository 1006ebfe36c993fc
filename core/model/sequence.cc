#include "core/model/sequence.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace motiondb {

namespace {

constexpr int kBlockRows = 2048;     // rows evaluated at once (memory bound)
constexpr int kAlignSamples = 8;     // frames of a switch compared for alignment
constexpr int kAlignCandidates = 96; // entry phases tried for the next part

double Fundamental(const GeneratorModel& m) {
  return m.rhythm.frequencies_hz.empty() ? 0.0 : m.rhythm.frequencies_hz.front();
}

// How fast a part's own time runs (x tempo) while the cadence glides from
// fa to fb at weight u: both parts then make cycles at the same rate.
double GlideRate(double fa, double fb, double u, double own) {
  if (!(fa > 0) || !(fb > 0) || !(own > 0)) return 1.0;
  return ((1 - u) * fa + u * fb) / own;
}

// One part's playback: the output frames it covers, its weight and phases
// per frame, its own elapsed time (s) and its constant offset. The drift is
// not a part's own: the body moves by the weighted sum of the parts' drift
// velocities, integrated, so the root's speed changes as smoothly as the
// weights instead of its position being cross-faded between two lines.
struct Track {
  const GeneratorModel* model = nullptr;
  int first = 0;
  int end = 0;
  std::vector<double> weight;
  Eigen::MatrixXd increments;   // phase gained since `first` (rows x oscillators)
  Eigen::VectorXd time_rate;    // how fast the part's own time runs, per row
  std::vector<double> elapsed;  // own seconds since `first`
  std::vector<double> start_phase;
  Eigen::RowVectorXd offset;    // added to every frame (3 * points)
  Eigen::RowVectorXd drift;     // horizontal drift velocity (3 * points)
};

// The axis (0..2) along which the pose at the start of `model` is tallest.
int VerticalAxis(const GeneratorModel& model) {
  const GeneratorState s = StateAtFrame(model, 0);
  Eigen::MatrixXd phases(1, s.phase_cycles.size());
  for (size_t i = 0; i < s.phase_cycles.size(); ++i) phases(0, i) = s.phase_cycles[i];
  Eigen::MatrixXd pose;
  EvaluateRhythm(model, phases, &pose);
  int best = 1;
  double best_extent = -1.0;
  for (int a = 0; a < 3; ++a) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int k = 0; k < model.points; ++k) {
      lo = std::min(lo, pose(0, 3 * k + a));
      hi = std::max(hi, pose(0, 3 * k + a));
    }
    if (hi - lo > best_extent) best_extent = hi - lo, best = a;
  }
  return best;
}

// Weights and rates of part p over its frames; fills the increments.
void PlanTrack(const std::vector<SequencePart>& parts, const std::vector<PartSpan>& spans,
               const std::vector<double>& switch_w, int p, const SequenceOptions& options,
               double fps, Track* t) {
  const int last = static_cast<int>(parts.size()) - 1;
  const GeneratorModel& m = *parts[p].model;
  t->model = &m;
  t->first = p > 0 ? spans[p - 1].switch_start : 0;
  t->end = p < last ? spans[p].switch_end : spans[p].end_frame;
  const int rows = t->end - t->first;
  const int n = static_cast<int>(m.rhythm.frequencies_hz.size());
  t->weight.assign(rows, 1.0);
  t->elapsed.assign(rows, 0.0);
  t->increments = Eigen::MatrixXd::Zero(rows, n);
  t->time_rate = Eigen::VectorXd::Zero(rows);
  const double own = Fundamental(m);
  double clock = 0.0;
  for (int r = 0; r < rows; ++r) {
    const int f = t->first + r;
    double rate = 1.0;
    if (p > 0 && f < spans[p - 1].switch_end) {
      const double u = switch_w[f - spans[p - 1].switch_start];
      t->weight[r] = u;
      rate = GlideRate(Fundamental(*parts[p - 1].model), own, u, own);
    } else if (p < last && f >= spans[p].switch_start) {
      const double u = switch_w[f - spans[p].switch_start];
      t->weight[r] = 1 - u;
      rate = GlideRate(own, Fundamental(*parts[p + 1].model), u, own);
    }
    if (!options.glide_cadence) rate = 1.0;
    t->elapsed[r] = clock;
    for (int i = 0; i < n; ++i) t->increments(r, i) = m.rhythm.frequencies_hz[i] * clock;
    t->time_rate(r) = options.tempo * rate;
    clock += options.tempo * rate / fps;
  }
}

// The part's positions (weight not applied) at its rows `rows`, with the
// start phases `start` in place of t.start_phase when given.
void TrackPositions(const Track& t, const std::vector<int>& rows,
                    const std::vector<double>* start, Eigen::MatrixXd* out) {
  const std::vector<double>& s = start != nullptr ? *start : t.start_phase;
  Eigen::MatrixXd phases(rows.size(), t.increments.cols());
  Eigen::VectorXd rate(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    for (int i = 0; i < phases.cols(); ++i) phases(r, i) = s[i] + t.increments(rows[r], i);
    rate(r) = t.time_rate(rows[r]);
  }
  EvaluateRhythm(*t.model, phases, out, &rate);
  for (size_t r = 0; r < rows.size(); ++r)
    out->row(r) += t.offset;
}

Eigen::Vector3d Centroid(const Eigen::MatrixXd& x, int row) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  const int points = static_cast<int>(x.cols() / 3);
  for (int k = 0; k < points; ++k) c += x.block<1, 3>(row, 3 * k).transpose();
  return c / std::max(points, 1);
}

// Sum over rows of the squared distance between the two poses, each taken
// about its own centroid.
double ShapeDistance(const Eigen::MatrixXd& a, int row_a, const Eigen::MatrixXd& b, int row_b) {
  const Eigen::Vector3d ca = Centroid(a, row_a), cb = Centroid(b, row_b);
  double d = 0.0;
  for (int k = 0; k < a.cols() / 3; ++k)
    d += (a.block<1, 3>(row_a, 3 * k).transpose() - ca -
          (b.block<1, 3>(row_b, 3 * k).transpose() - cb))
             .squaredNorm();
  return d;
}

// Chooses part b's entry phases (nearest poses to a's over the switch) and
// shifts its offset so its body continues where a's is (vertical axis
// excepted).
void EnterTrack(const Track& a, const SequenceOptions& options, int vertical, Track* b) {
  const GeneratorModel& m = *b->model;
  const int window = a.end - b->first;
  std::vector<int> rows_b, rows_a;
  const int samples = std::min(window, kAlignSamples);
  for (int k = 0; k < samples; ++k) {
    rows_b.push_back(static_cast<int>((k + 0.5) * window / samples));
    rows_a.push_back(rows_b.back() + b->first - a.first);
  }
  Eigen::MatrixXd pa;
  TrackPositions(a, rows_a, nullptr, &pa);
  const int count = options.align_phase ? std::min(kAlignCandidates, m.frames) : 1;
  double best = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd pb;
  for (int c = 0; c < count; ++c) {
    const std::vector<double> start =
        StateAtFrame(m, static_cast<int>(static_cast<int64_t>(c) * m.frames / count)).phase_cycles;
    TrackPositions(*b, rows_b, &start, &pb);
    double d = 0.0;
    for (int k = 0; k < samples; ++k) d += ShapeDistance(pa, k, pb, k);
    if (d < best) best = d, b->start_phase = start;
  }
  if (!options.carry_root) return;
  TrackPositions(*b, rows_b, nullptr, &pb);
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int k = 0; k < samples; ++k) shift += Centroid(pa, k) - Centroid(pb, k);
  shift /= samples;
  shift(vertical) = 0.0;
  for (int k = 0; k < m.points; ++k) b->offset.segment<3>(3 * k) += shift.transpose();
}

// Where a part's body is when it plays alone: its drift line at t = 0 on
// the horizontal axes, and on the vertical axis its mean height over the
// source (the rhythm is relative to the body's path).
Eigen::RowVectorXd OwnOffset(const GeneratorModel& m, int vertical) {
  Eigen::RowVectorXd offset = StateAtFrame(m, 0).drift_mm;
  if (offset.size() != 3 * m.points) offset = Eigen::RowVectorXd::Zero(3 * m.points);
  if (m.path_mm.rows() > 0 && m.path_mm.cols() == 3) {
    const double height = m.path_mm.col(vertical).mean();
    for (int k = 0; k < m.points; ++k) offset(3 * k + vertical) = height;
  }
  return offset;
}

// Adds the weighted positions of `t` into *out, a block of rows at a time,
// and its drift (weighted own time x velocity, summed) to every frame from
// its first on.
void AddTrack(const Track& t, Eigen::MatrixXd* out) {
  const int rows = t.end - t.first;
  double travelled = 0.0;  // weighted own seconds
  for (int r = 0; r < static_cast<int>(out->rows()) - t.first; ++r) {
    out->row(t.first + r) += t.drift * travelled;
    if (r + 1 < rows) travelled += t.weight[r] * (t.elapsed[r + 1] - t.elapsed[r]);
  }
  Eigen::MatrixXd block;
  for (int r0 = 0; r0 < rows; r0 += kBlockRows) {
    std::vector<int> idx;
    for (int r = r0; r < std::min(rows, r0 + kBlockRows); ++r) idx.push_back(r);
    TrackPositions(t, idx, nullptr, &block);
    for (size_t r = 0; r < idx.size(); ++r)
      out->row(t.first + idx[r]) += t.weight[idx[r]] * block.row(r);
  }
}

Status CheckParts(const std::vector<SequencePart>& parts, const SequenceOptions& options,
                  int switch_frames, int* total) {
  if (parts.empty()) return Status::InvalidArgument("a sequence needs at least one part");
  if (!std::isfinite(options.tempo) || options.tempo <= 0 || options.tempo > kMaxTempo)
    return Status::InvalidArgument("tempo must be in (0, 4] (got " +
                                   std::to_string(options.tempo) + ")");
  int64_t sum = 0;
  for (size_t p = 0; p < parts.size(); ++p) {
    const GeneratorModel* m = parts[p].model;
    if (m == nullptr || !(m->fps > 0) || m->points != parts[0].model->points ||
        m->rhythm.weights.cols() != 3 * m->points)
      return Status::InvalidArgument("sequence part " + std::to_string(p) +
                                     " has no generator or another point count");
    if (parts[p].frames < 1) return Status::InvalidArgument("every part needs frames");
    if (parts.size() > 1 && parts[p].frames < switch_frames)
      return Status::InvalidArgument(
          "transition of " + std::to_string(switch_frames) + " frames is longer than part " +
          std::to_string(p) + " (" + std::to_string(parts[p].frames) +
          " frames): shorten the transition or lengthen the output");
    sum += parts[p].frames;
  }
  if (sum > kMaxGenerateFrames)
    return Status::InvalidArgument(std::to_string(sum) + " frames is over the limit of " +
                                   std::to_string(kMaxGenerateFrames) + " per call");
  *total = static_cast<int>(sum);
  return Status::OK();
}

}  // namespace

Status PlaySequence(const std::vector<SequencePart>& parts, const SequenceOptions& options,
                    Eigen::MatrixXd* positions, std::vector<PartSpan>* spans) {
  const double fps = parts.empty() || parts[0].model == nullptr ? 0.0 : parts[0].model->fps;
  if (!std::isfinite(options.transition_s) || options.transition_s <= 0)
    return Status::InvalidArgument("transition must be a positive number of seconds");
  const int switch_frames =
      std::max(1, static_cast<int>(std::lround(options.transition_s * fps)));
  int total = 0;
  MOTIONDB_RETURN_IF_ERROR(CheckParts(parts, options, switch_frames, &total));
  std::vector<double> switch_w;
  MOTIONDB_RETURN_IF_ERROR(SwitchWeights(options.transition, switch_frames, &switch_w));
  spans->assign(parts.size(), PartSpan());
  int begin = 0;
  for (size_t p = 0; p < parts.size(); ++p) {
    PartSpan& s = (*spans)[p];
    s.first_frame = begin;
    s.end_frame = begin + parts[p].frames;
    s.switch_start = s.switch_end = s.end_frame;
    if (p + 1 < parts.size()) {
      s.switch_start = s.end_frame - switch_frames / 2;
      s.switch_end = s.switch_start + switch_frames;
    }
    begin = s.end_frame;
  }
  const int vertical = VerticalAxis(*parts[0].model);
  positions->setZero(total, 3 * parts[0].model->points);
  Track previous;
  for (size_t p = 0; p < parts.size(); ++p) {
    Track t;
    PlanTrack(parts, *spans, switch_w, static_cast<int>(p), options, fps, &t);
    t.drift = t.model->drift_mm_per_s;
    for (int k = 0; k < t.model->points; ++k) t.drift(3 * k + vertical) = 0.0;
    t.offset = OwnOffset(*t.model, vertical);
    t.start_phase = StateAtFrame(*t.model, 0).phase_cycles;
    if (p > 0) EnterTrack(previous, options, vertical, &t);
    AddTrack(t, positions);
    previous = std::move(t);
  }
  return Status::OK();
}

}  // namespace motiondb
