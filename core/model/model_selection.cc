#include "core/model/model_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/model/basis.h"
#include "core/model/least_squares.h"

namespace motiondb {

namespace {

// The noise-aware AICc (model_selection.h).
double Aicc(double rss, double samples, double parameters, double noise_floor_mm) {
  if (samples <= parameters + 1) return std::numeric_limits<double>::infinity();
  const double floor = std::max(noise_floor_mm * noise_floor_mm, 1e-12);
  const double variance = std::max(rss / samples, floor);
  return samples * std::log(variance) + 2 * parameters +
         2 * parameters * (parameters + 1) / (samples - parameters - 1);
}

}  // namespace

ModelScore ScoreSegment(const Motion& motion, const SegmentModel& segment,
                        double noise_floor_mm) {
  ModelScore s;
  s.oscillators = segment.basis.oscillators;
  s.satellites = segment.basis.satellites();
  const Eigen::MatrixXd x = motion.positions.middleRows(segment.start, segment.frames());
  int64_t n = 0;
  int coords_with_data = 0;
  for (int c = 0; c < x.cols(); ++c) {
    int64_t col = 0;
    for (int r = 0; r < x.rows(); ++r)
      if (!std::isnan(x(r, c))) ++col;
    n += col;
    if (col > 0) ++coords_with_data;
  }
  s.samples = n;
  s.parameters = static_cast<int64_t>(s.satellites + 1) * coords_with_data +
                 s.oscillators;
  s.rss = segment.rmse_mm * segment.rmse_mm * static_cast<double>(n);
  s.relative_error = segment.relative_error;
  s.mpjpe_mm = segment.mpjpe_mm;
  s.aicc = n == 0 ? std::numeric_limits<double>::infinity()
                 : Aicc(s.rss, static_cast<double>(n), static_cast<double>(s.parameters),
                        noise_floor_mm);
  return s;
}

Status SelectModelSize(const Motion& motion, const FitOptions& base,
                       const std::vector<int>& oscillators,
                       const std::vector<int>& satellites,
                       std::vector<ModelScore>* table, FitOptions* best) {
  if (oscillators.empty() || satellites.empty())
    return Status::InvalidArgument("model selection needs candidate sizes");
  table->clear();
  double best_aicc = std::numeric_limits<double>::infinity();
  *best = base;
  for (int n : oscillators) {
    for (int s : satellites) {
      FitOptions o = base;
      o.oscillators = n;
      o.satellites = s;
      o.cuts.clear();
      o.auto_segments = false;
      o.auto_size = false;
      MotionModel model;
      MOTIONDB_RETURN_IF_ERROR(FitMotion(motion, o, &model));
      ModelScore score = ScoreSegment(motion, model.segments[0], base.noise_floor_mm);
      table->push_back(score);
      if (score.aicc < best_aicc) {
        best_aicc = score.aicc;
        *best = o;
      }
    }
  }
  return Status::OK();
}

const std::vector<SizeCandidate>& AutoSizeCandidates() {
  static const std::vector<SizeCandidate> kCandidates = {
      {1, 6}, {1, 12}, {1, 24},
      {2, 4}, {2, 5}, {2, 6}, {2, 7}, {2, 8}, {2, 10}, {2, 12},
      {3, 3}, {3, 4}, {3, 5}, {3, 6},
  };
  return kCandidates;
}

namespace {

// options with `c`'s network: satellites such that PerAxisFor picks
// c.per_axis again.
FitOptions WithSize(const FitOptions& options, const SizeCandidate& c) {
  FitOptions o = options;
  o.oscillators = c.oscillators;
  BasisSpec spec;
  spec.kind = options.basis;
  spec.oscillators = c.oscillators;
  spec.per_axis = c.per_axis;
  o.satellites = spec.satellites();
  return o;
}

// AICc of candidate networks on a segment's fit range, from the residual
// of a least-squares fit to the principal components of its coordinates
// (|x - fit|^2 = |xV - fit V|^2 + the variance left out, which the fit
// cannot lower by more than itself), without forming any reconstruction.
// Only for ranges where every coordinate has every sample.
class SizeScorer {
 public:
  SizeScorer(const Motion& motion, const SegmentRange& range) : fps_(motion.fps) {
    const int frames = range.fit_end - range.fit_start;
    Eigen::MatrixXd x = motion.positions.middleRows(range.fit_start, frames);
    complete_ = !x.hasNaN();
    if (!complete_) return;
    x.rowwise() -= x.colwise().mean();
    const double total = x.squaredNorm();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(x.transpose() * x);
    const int c = static_cast<int>(x.cols());
    int keep = 0;
    double kept = 0.0;
    while (keep < c && total - kept > 1e-10 * total)
      kept += std::max(0.0, eig.eigenvalues()(c - 1 - keep++));
    y_ = x * eig.eigenvectors().rightCols(std::max(keep, 1));
    discarded_ = std::max(0.0, total - y_.squaredNorm());
    samples_ = static_cast<double>(frames) * c;
    coords_ = c;
    t_ = FrameTimes(frames, 0, fps_);
  }
  bool complete() const { return complete_; }

  double Score(const WeightPlan& plan, const std::vector<double>& freqs,
               double noise_floor_mm) const {
    Eigen::MatrixXd phi, g;
    EvaluateBasisGram(plan.spec, freqs, t_, &phi, &g);
    const Eigen::MatrixXd b = phi.transpose() * y_;
    const Eigen::MatrixXd w = RidgeSolve(g, b, plan.lambda);
    const double rss = std::max(
        0.0, y_.squaredNorm() - 2.0 * w.cwiseProduct(b).sum() + w.cwiseProduct(g * w).sum());
    const double parameters =
        static_cast<double>(plan.spec.satellites() + 1) * coords_ + plan.spec.oscillators;
    return Aicc(rss + discarded_, samples_, parameters, noise_floor_mm);
  }

 private:
  double fps_;
  bool complete_ = false;
  Eigen::MatrixXd y_;
  Eigen::VectorXd t_;
  double discarded_ = 0.0, samples_ = 0.0;
  int coords_ = 0;
};

}  // namespace

Status FitSegmentModel(const Motion& motion, const FitOptions& options,
                       const SegmentRange& range, SegmentModel* segment,
                       ModelScore* score) {
  if (!options.auto_size) {
    MOTIONDB_RETURN_IF_ERROR(FitSegment(motion, options, range, segment));
    if (score != nullptr) *score = ScoreSegment(motion, *segment, options.noise_floor_mm);
    return Status::OK();
  }
  const std::vector<SizeCandidate>& candidates = AutoSizeCandidates();
  const int frames = range.fit_end - range.fit_start;
  const SizeScorer scorer(motion, range);
  struct Best {
    double aicc = std::numeric_limits<double>::infinity();
    const SizeCandidate* size = nullptr;
    WeightPlan plan;
    std::vector<double> freqs;
  } best;
  WeightPlan plan_source;
  std::vector<double> two;  // the two-oscillator frequencies
  // Scores the grids of `n` oscillators, smallest first, until the AICc
  // rises; frequencies searched once with the middle grid's network.
  auto try_count = [&](int n, const std::vector<double>& known) -> Status {
    std::vector<const SizeCandidate*> grids;
    for (const SizeCandidate& c : candidates)
      if (c.oscillators == n) grids.push_back(&c);
    const FitOptions middle = WithSize(options, *grids[grids.size() / 2]);
    std::vector<double> freqs;
    MOTIONDB_RETURN_IF_ERROR(SearchSegmentFrequencies(motion, middle, range, &freqs, known));
    // Sharpness (relative to the grid spacing) and ridge come from held-out
    // frames once, with the two-oscillator middle grid.
    if (n == 2) {
      plan_source = ChooseWeightPlan(motion, middle, freqs, range);
      two = freqs;
    }
    double previous = std::numeric_limits<double>::infinity();
    for (const SizeCandidate* c : grids) {
      const WeightPlan plan =
          SameWeightPlanFor(WithSize(options, *c), plan_source, frames, motion.fps);
      double aicc = 0.0;
      if (scorer.complete()) {
        aicc = scorer.Score(plan, freqs, options.noise_floor_mm);
      } else {
        SegmentModel fitted;
        MOTIONDB_RETURN_IF_ERROR(FitSegmentWeights(motion, freqs, plan, range, &fitted));
        aicc = ScoreSegment(motion, fitted, options.noise_floor_mm).aicc;
      }
      if (best.size == nullptr || aicc < best.aicc) best = {aicc, c, plan, freqs};
      if (aicc > previous) break;
      previous = aicc;
    }
    return Status::OK();
  };
  // Two oscillators first; one only while the smallest two-oscillator grid
  // wins, three (extending the two) only while the largest does.
  MOTIONDB_RETURN_IF_ERROR(try_count(2, {}));
  const SizeCandidate* first_two = nullptr;
  const SizeCandidate* last_two = nullptr;
  for (const SizeCandidate& c : candidates)
    if (c.oscillators == 2) {
      if (first_two == nullptr) first_two = &c;
      last_two = &c;
    }
  if (best.size == first_two) MOTIONDB_RETURN_IF_ERROR(try_count(1, {}));
  if (best.size == last_two) MOTIONDB_RETURN_IF_ERROR(try_count(3, two));
  MOTIONDB_RETURN_IF_ERROR(FitSegmentWeights(motion, best.freqs, best.plan, range, segment));
  if (score != nullptr) *score = ScoreSegment(motion, *segment, options.noise_floor_mm);
  return Status::OK();
}

}  // namespace motiondb
