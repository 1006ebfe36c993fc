#include "core/model/fit_segment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/model/basis.h"
#include "core/model/center_orbit.h"
#include "core/model/frequency_search.h"
#include "core/model/least_squares.h"

namespace motiondb {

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

Eigen::VectorXd FrameTimes(int rows, int offset, double fps) {
  Eigen::VectorXd t(rows);
  for (int i = 0; i < rows; ++i) t(i) = static_cast<double>(i + offset) / fps;
  return t;
}

Status SearchColumns(const Motion& motion, const std::vector<std::string>& names,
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
                                     "' is not a joint/marker of " + motion.name);
    }
    const int k = static_cast<int>(it - motion.point_names.begin());
    for (int a = 0; a < 3; ++a) cols->push_back(3 * k + a);
  }
  return Status::OK();
}

Status SearchSegmentFrequencies(const Motion& motion, const FitOptions& options,
                                const SegmentRange& range,
                                std::vector<double>* frequencies_hz,
                                const std::vector<double>& known) {
  const int frames = range.fit_end - range.fit_start;
  std::vector<int> cols;
  MOTIONDB_RETURN_IF_ERROR(SearchColumns(motion, options.frequency_markers, &cols));
  Eigen::MatrixXd xs(frames, cols.size());
  for (size_t i = 0; i < cols.size(); ++i)
    xs.col(i) = motion.positions.col(cols[i]).segment(range.fit_start, frames);
  return SearchFrequencies(xs, motion.fps, options, frequencies_hz, nullptr, known);
}

namespace {

// Rotates the (centred) training and test coordinates onto the principal
// axes of the training ones, dropping axes that carry under 1e-10 of their
// variance: every held-out error below then shifts by the same constant
// (the test data off those axes) up to ~1e-10, and mocap coordinates are
// correlated enough (93 -> 60-80 columns) to shrink every solve. The
// eigen-decomposition (~c^3) pays only for bases of at least c columns
// (basis_columns; measured: a gain at 2 x 100, a loss at 2 x 7).
void ProjectOnTrainingComponents(int basis_columns, Eigen::MatrixXd* x_train,
                                 Eigen::MatrixXd* x_test) {
  const int c = static_cast<int>(x_train->cols());
  const double total = x_train->squaredNorm();
  if (c < 8 || basis_columns < c || !(total > 0)) return;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(x_train->transpose() * *x_train);
  int keep = 0;
  double kept = 0.0;
  while (keep < c && total - kept > 1e-10 * total)
    kept += std::max(0.0, eig.eigenvalues()(c - 1 - keep++));
  if (keep >= c) return;
  const Eigen::MatrixXd axes = eig.eigenvectors().rightCols(std::max(keep, 1));
  *x_train = *x_train * axes;
  *x_test = *x_test * axes;
}

}  // namespace

WeightPlan ChooseWeightPlan(const Motion& motion, const FitOptions& options,
                            const std::vector<double>& freqs, const SegmentRange& range) {
  // Fit on every q-th frame, test on the frames halfway between (complete
  // coordinates only; one Gram matrix per sharpness serves every ridge).
  const int frames = range.fit_end - range.fit_start;
  const SearchPlan search = PlanSearch(options, frames, motion.fps);
  WeightPlan plan;
  plan.spec = search.spec;
  // Nonlinear centers need a p0 even when the held-out choice is skipped.
  plan.spec.centers = options.centers;
  if (options.centers != CenterKind::kHarmonic && !freqs.empty())
    plan.spec.center_p0 = CenterP0Candidates(*std::min_element(freqs.begin(), freqs.end()))[0];
  plan.sharpness_index = static_cast<int>(SharpnessCandidates(search.spec).size() / 2);
  const Eigen::MatrixXd x = motion.positions.middleRows(range.fit_start, frames);
  const std::vector<int> cols_ok = CompleteColumnIndices(x);
  const int q = std::max(2, search.stride);
  std::vector<int> train, test;
  for (int r = 0; r < frames; ++r) {
    if (r % q == 0) train.push_back(r);
    if (r % q == q / 2) test.push_back(r);
  }
  if (cols_ok.empty() || static_cast<int>(train.size()) <= 8) return plan;
  auto gather = [&](const std::vector<int>& rows, Eigen::MatrixXd* xs, Eigen::VectorXd* ts) {
    xs->resize(rows.size(), cols_ok.size());
    ts->resize(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      for (size_t c = 0; c < cols_ok.size(); ++c) (*xs)(i, c) = x(rows[i], cols_ok[c]);
      (*ts)(i) = static_cast<double>(rows[i]) / motion.fps;
    }
  };
  Eigen::MatrixXd x_train, x_test;
  Eigen::VectorXd t_train, t_test;
  gather(train, &x_train, &t_train);
  gather(test, &x_test, &t_test);
  // Centred on the training mean (the unpenalised constant column absorbs
  // it), so the test error below is not a difference of large sums.
  const Eigen::RowVectorXd mean = x_train.colwise().mean();
  x_train.rowwise() -= mean;
  x_test.rowwise() -= mean;
  ProjectOnTrainingComponents(plan.spec.satellites() + 1, &x_train, &x_test);
  const double xx_test = x_test.squaredNorm();
  double best_err = std::numeric_limits<double>::infinity();
  const std::vector<double> sharpness = SharpnessCandidates(search.spec);
  for (double p0 : plan.spec.centers == CenterKind::kHarmonic
                       ? std::vector<double>{0.0}
                       : CenterP0Candidates(*std::min_element(freqs.begin(), freqs.end()))) {
    for (size_t si = 0; si < sharpness.size(); ++si) {
      BasisSpec s = plan.spec;
      s.sharpness = sharpness[si];
      s.center_p0 = p0;
      // |x_test - phi_test w|^2 = |x_test|^2 - 2 tr(w^T bt) + tr(w^T gt w):
      // per ridge a p x p product instead of a test-rows x p one.
      Eigen::MatrixXd phi_train, phi_test, g, gt;
      EvaluateBasisGram(s, freqs, t_train, &phi_train, &g);
      EvaluateBasisGram(s, freqs, t_test, &phi_test, &gt);
      const Eigen::MatrixXd b = phi_train.transpose() * x_train;
      const Eigen::MatrixXd bt = phi_test.transpose() * x_test;
      for (double lambda : {1e-9, 1e-7, 1e-5, 1e-3}) {
        const Eigen::MatrixXd w = RidgeSolve(g, b, lambda);
        const double err = xx_test - 2.0 * w.cwiseProduct(bt).sum() + w.cwiseProduct(gt * w).sum();
        if (err < best_err) {
          best_err = err;
          plan.spec = s;
          plan.sharpness_index = static_cast<int>(si);
          plan.lambda = lambda;
        }
      }
    }
  }
  return plan;
}

WeightPlan SameWeightPlanFor(const FitOptions& options, const WeightPlan& plan,
                             int frames, double fps) {
  WeightPlan out;
  out.spec = PlanSearch(options, frames, fps).spec;
  const std::vector<double> sharpness = SharpnessCandidates(out.spec);
  out.sharpness_index = std::clamp(plan.sharpness_index, 0,
                                   static_cast<int>(sharpness.size()) - 1);
  out.spec.sharpness = sharpness[out.sharpness_index];
  out.spec.centers = plan.spec.centers;
  out.spec.center_p0 = plan.spec.center_p0;
  out.lambda = plan.lambda;
  return out;
}

Status FitSegmentWeights(const Motion& motion, const std::vector<double>& freqs,
                         const WeightPlan& plan, const SegmentRange& range,
                         SegmentModel* seg) {
  const int frames = range.fit_end - range.fit_start;
  Eigen::MatrixXd phi, gram;
  EvaluateBasisGram(plan.spec, freqs, FrameTimes(frames, 0, motion.fps), &phi, &gram);
  seg->start = range.start;
  seg->end = range.end;
  seg->origin = range.fit_start;
  seg->frequencies_hz = freqs;
  seg->basis = plan.spec;
  seg->weights = SolveWeights(phi, gram, motion.positions.middleRows(range.fit_start, frames),
                              plan.lambda);
  // The segment's own frames are rows of phi (the same times as
  // EvaluateSegment would use).
  Eigen::MatrixXd fit(range.end - range.start, seg->weights.cols());
  fit.noalias() = phi.middleRows(range.start - range.fit_start, range.end - range.start) *
                  seg->weights;
  const Eigen::MatrixXd own = motion.positions.middleRows(range.start, range.end - range.start);
  seg->relative_error = RelativeError(own, fit);
  const AbsoluteErrors e = ComputeAbsoluteErrors(own, fit);
  seg->rmse_mm = e.rmse_mm;
  seg->mpjpe_mm = e.mpjpe_mm;
  return Status::OK();
}

Status FitSegment(const Motion& motion, const FitOptions& options,
                  const SegmentRange& range, SegmentModel* segment) {
  std::vector<double> freqs;
  MOTIONDB_RETURN_IF_ERROR(SearchSegmentFrequencies(motion, options, range, &freqs));
  const WeightPlan plan = ChooseWeightPlan(motion, options, freqs, range);
  return FitSegmentWeights(motion, freqs, plan, range, segment);
}

}  // namespace motiondb
