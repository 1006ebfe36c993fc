// FillGaps: finds the gaps, picks a fill per gap by self-validation and
// writes only the missing coordinates.
#include "core/model/gap_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "core/model/gap_fill_internal.h"

namespace motiondb {

namespace {

using gap_fill::GapPositions;
using gap_fill::LowRankModel;
using gap_fill::Take;

struct Gap {
  int point;
  int start;  // first missing frame
  int end;    // exclusive
};

// The candidates of kCombined, in the order used when nothing can be
// measured (a point with no recorded span as long as its gap).
enum Candidate : int { kMix, kLowRank, kRigid, kSpline, kLinear, kCount };

// Planted gaps per (point, gap length) for self-validation.
constexpr int kMinValidationGaps = 3;
constexpr int kMaxValidationGaps = 20;
constexpr int kValidationFrames = 600;

std::vector<Gap> FindGaps(const Take& take, const std::vector<bool>& has_data) {
  std::vector<Gap> gaps;
  for (int p = 0; p < take.points; ++p) {
    if (!has_data[p]) continue;
    for (int f = 0; f < take.frames;) {
      if (take.Observed(p, f)) {
        ++f;
        continue;
      }
      int end = f;
      while (end < take.frames && !take.Observed(p, end)) ++end;
      gaps.push_back(Gap{p, f, end});
      f = end;
    }
  }
  return gaps;
}

class CombinedFill {
 public:
  CombinedFill(const Take& take, const LowRankModel& model)
      : take_(take), low_rank_(take, model), donors_(take.points) {}

  // The chosen candidate's fill of `gap`.
  void Fill(const Gap& gap, GapPositions* out) {
    const std::vector<double> score = Scores(gap.point, gap.end - gap.start);
    std::vector<int> order;
    for (int c = 0; c < kCount; ++c) order.push_back(c);
    std::stable_sort(order.begin(), order.end(),
                     [&](int l, int r) { return score[l] < score[r]; });
    for (int c : order) {
      if (Run(static_cast<Candidate>(c), gap.point, gap.start, gap.end, out)) {
        return;
      }
    }
    gap_fill::LinearFill(take_, gap.point, gap.start, gap.end, out);
  }

 private:
  const std::vector<int>& Donors(int p) {
    if (!donors_ready_.count(p)) {
      donors_[p] = gap_fill::RigidDonors(take_, p);
      donors_ready_[p] = true;
    }
    return donors_[p];
  }

  bool Run(Candidate c, int p, int a, int b, GapPositions* out) {
    switch (c) {
      case kLinear:
        gap_fill::LinearFill(take_, p, a, b, out);
        return true;
      case kSpline:
        gap_fill::SplineFill(take_, p, a, b, out);
        return out->allFinite();
      case kLowRank:
        return low_rank_.Fill(p, a, b, out);
      case kRigid:
        return gap_fill::RigidFill(take_, Donors(p), p, a, b, out) &&
               out->allFinite();
      case kMix: {
        GapPositions rigid;
        if (!gap_fill::RigidFill(take_, Donors(p), p, a, b, &rigid) ||
            !low_rank_.Fill(p, a, b, out)) {
          return false;
        }
        *out = 0.5 * (*out + rigid);
        return out->allFinite();
      }
      default:
        return false;
    }
  }

  // Mean error of every candidate on recorded spans of p of `length`
  // frames (each with recorded samples on both sides); infinity for a
  // candidate that could not fill one of them. Cached per (p, length).
  std::vector<double> Scores(int p, int length) {
    const auto key = std::make_pair(p, length);
    auto it = scores_.find(key);
    if (it != scores_.end()) return it->second;
    // Starts s with p recorded over [s - 1, s + length], from p's runs of
    // recorded frames.
    std::vector<int> starts;
    for (int f = 0; f < take_.frames;) {
      if (!take_.Observed(p, f)) {
        ++f;
        continue;
      }
      int end = f;
      while (end < take_.frames && take_.Observed(p, end)) ++end;
      for (int s = f + 1; s + length + 1 <= end; ++s) starts.push_back(s);
      f = end;
    }
    // No measurement: the fixed order of Candidate.
    std::vector<double> score(kCount);
    for (int c = 0; c < kCount; ++c) score[c] = 1e300 * (1 + c);
    const int n = static_cast<int>(starts.size());
    if (n > 0) {
      std::fill(score.begin(), score.end(), 0.0);
      // Short gaps get more planted copies (their fills differ less, so
      // telling them apart needs more), long ones fewer.
      const int tests = std::min(
          n, std::clamp(kValidationFrames / length, kMinValidationGaps,
                        kMaxValidationGaps));
      GapPositions fill;
      for (int i = 0; i < tests; ++i) {
        const int a = starts[static_cast<size_t>((2 * i + 1) * n / (2 * tests))];
        const int b = a + length;
        for (int c = 0; c < kCount; ++c) {
          if (!Run(static_cast<Candidate>(c), p, a, b, &fill)) {
            score[c] = std::numeric_limits<double>::infinity();
            continue;
          }
          for (int f = a; f < b; ++f) {
            score[c] += (fill.row(f - a).transpose() - take_.At(f, p)).norm();
          }
        }
      }
    }
    scores_[key] = score;
    return score;
  }

  const Take& take_;
  gap_fill::LowRankFiller low_rank_;
  std::vector<std::vector<int>> donors_;
  std::map<int, bool> donors_ready_;
  std::map<std::pair<int, int>, std::vector<double>> scores_;
};

// Writes `fill` into the missing coordinates of gap.point over the gap.
void WriteGap(const Gap& gap, const GapPositions& fill,
              Eigen::MatrixXd* positions) {
  for (int f = gap.start; f < gap.end; ++f) {
    for (int c = 0; c < 3; ++c) {
      double& v = (*positions)(f, 3 * gap.point + c);
      if (std::isnan(v)) v = fill(f - gap.start, c);
    }
  }
}

}  // namespace

const char* FillMethodName(FillMethod method) {
  switch (method) {
    case FillMethod::kLinear:
      return "linear";
    case FillMethod::kCubicSpline:
      return "spline";
    case FillMethod::kIterativeSvd:
      return "svd";
    default:
      return "combined";
  }
}

Status FillGaps(const GapFillOptions& options, Motion* motion,
                GapFillReport* report) {
  MOTIONDB_RETURN_IF_ERROR(CheckFinitePositions(*motion));
  *report = GapFillReport();
  const Take take(motion->positions);
  std::vector<bool> has_data(take.points, false);
  for (int p = 0; p < take.points; ++p) {
    for (int f = 0; f < take.frames && !has_data[p]; ++f) {
      has_data[p] = take.Observed(p, f);
    }
    if (!has_data[p]) report->points_without_data.push_back(motion->point_names[p]);
  }
  if (std::find(has_data.begin(), has_data.end(), true) == has_data.end()) {
    return Status::InvalidArgument(
        motion->name + ": no point has a recorded sample (every x, y, z "
                       "is missing); nothing to fill from");
  }
  const std::vector<Gap> gaps = FindGaps(take, has_data);
  report->gaps = static_cast<int>(gaps.size());
  if (gaps.empty()) return Status::OK();
  LowRankModel model;
  if (options.method == FillMethod::kIterativeSvd ||
      options.method == FillMethod::kCombined) {
    gap_fill::FitLowRank(take, &model);
  }
  // Fills are computed from the recorded samples only, then written.
  std::vector<GapPositions> fills(gaps.size());
  CombinedFill combined(take, model);
  for (size_t i = 0; i < gaps.size(); ++i) {
    const Gap& g = gaps[i];
    switch (options.method) {
      case FillMethod::kLinear:
        gap_fill::LinearFill(take, g.point, g.start, g.end, &fills[i]);
        break;
      case FillMethod::kCubicSpline:
        gap_fill::SplineFill(take, g.point, g.start, g.end, &fills[i]);
        break;
      case FillMethod::kIterativeSvd:
        fills[i] = model.imputed.block(g.start, 3 * model.slot[g.point],
                                       g.end - g.start, 3);
        break;
      default:
        combined.Fill(g, &fills[i]);
    }
    report->filled_samples += g.end - g.start;
    report->longest_gap_frames =
        std::max(report->longest_gap_frames, g.end - g.start);
  }
  for (size_t i = 0; i < gaps.size(); ++i) {
    WriteGap(gaps[i], fills[i], &motion->positions);
  }
  return Status::OK();
}

}  // namespace motiondb
