#include "core/model_selection.h"

#include <cmath>
#include <limits>
#include <map>
#include <string>

namespace motiondb {

ModelScore ScoreSegment(const Motion& motion, const SegmentModel& segment) {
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
  const double k = static_cast<double>(s.parameters);
  const double nn = static_cast<double>(n);
  if (nn <= k + 1 || n == 0) {
    s.aicc = std::numeric_limits<double>::infinity();
  } else {
    // A floor on RSS keeps a perfect fit from scoring -inf.
    const double rss = std::max(s.rss, 1e-12 * nn);
    s.aicc = nn * std::log(rss / nn) + 2 * k + 2 * k * (k + 1) / (nn - k - 1);
  }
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
      MotionModel model;
      MOTIONDB_RETURN_IF_ERROR(FitMotion(motion, o, &model));
      ModelScore score = ScoreSegment(motion, model.segments[0]);
      table->push_back(score);
      if (score.aicc < best_aicc) {
        best_aicc = score.aicc;
        *best = o;
      }
    }
  }
  return Status::OK();
}

Status AutoSegment(const Motion& motion, const FitOptions& options,
                   const SegmentationOptions& seg_options,
                   std::vector<int>* cuts) {
  const int frames = motion.frames();
  const double fps = motion.fps;
  if (!(fps > 0)) return Status::InvalidArgument("fps must be positive");
  int step = std::max(1, static_cast<int>(std::lround(seg_options.step_s * fps)));
  while (frames / step > seg_options.max_candidates) step *= 2;
  const int min_len = std::max(8, static_cast<int>(std::lround(seg_options.min_s * fps)));
  // Candidate boundaries: 0, step, 2 step, ..., frames.
  std::vector<int> nodes;
  for (int f = 0; f < frames; f += step) nodes.push_back(f);
  if (frames - nodes.back() < step / 2 && nodes.size() > 1) nodes.back() = frames;
  else nodes.push_back(frames);
  const int m = static_cast<int>(nodes.size());
  // cost[i][j]: AICc of one segment [nodes[i], nodes[j]).
  std::map<std::pair<int, int>, double> cost;
  auto segment_cost = [&](int i, int j, double* out) -> Status {
    auto key = std::make_pair(i, j);
    auto it = cost.find(key);
    if (it != cost.end()) {
      *out = it->second;
      return Status::OK();
    }
    Motion part;
    part.name = motion.name;
    part.fps = fps;
    part.point_names = motion.point_names;
    part.point_parts = motion.point_parts;
    part.positions = motion.positions.middleRows(nodes[i], nodes[j] - nodes[i]);
    FitOptions o = options;
    o.cuts.clear();
    MotionModel model;
    MOTIONDB_RETURN_IF_ERROR(FitMotion(part, o, &model));
    *out = ScoreSegment(part, model.segments[0]).aicc;
    cost[key] = *out;
    return Status::OK();
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> best(m, inf);
  std::vector<int> prev(m, -1);
  best[0] = 0.0;
  for (int j = 1; j < m; ++j) {
    for (int i = 0; i < j; ++i) {
      if (best[i] == inf) continue;
      const int len = nodes[j] - nodes[i];
      // Too-short segments are allowed only when nothing else is possible.
      if (len < min_len && !(i == 0 && j == m - 1)) continue;
      double c = 0;
      MOTIONDB_RETURN_IF_ERROR(segment_cost(i, j, &c));
      if (best[i] + c < best[j]) {
        best[j] = best[i] + c;
        prev[j] = i;
      }
    }
  }
  cuts->clear();
  if (best[m - 1] == inf) return Status::OK();  // keep one segment
  for (int j = prev[m - 1]; j > 0; j = prev[j]) cuts->insert(cuts->begin(), nodes[j]);
  return Status::OK();
}

}  // namespace motiondb
