#include "core/features/features.h"

#include <array>
#include <cmath>
#include <vector>

#include "core/features/descriptor.h"
#include "core/base/motion_edit.h"
#include "core/features/window_features.h"

namespace motiondb {

namespace {

// Settings of the per-part frequency search.
FitOptions PartSearchOptions() {
  FitOptions o;
  o.oscillators = 2;
  o.satellites = 36;
  o.basis = BasisKind::kTorus;
  return o;
}

}  // namespace

Status ComputePartRhythms(const Motion& motion, const SegmentModel& segment,
                          PartRhythms* out) {
  const int start = segment.start, frames = segment.frames();
  if (start < 0 || frames <= 0 || segment.end > motion.frames())
    return Status::InvalidArgument("segment [" + std::to_string(start) + ", " +
                                   std::to_string(segment.end) +
                                   ") is outside the motion");
  if (static_cast<int>(motion.point_parts.size()) != motion.points())
    return Status::InvalidArgument(motion.name + ": body-part map has " +
                                   std::to_string(motion.point_parts.size()) +
                                   " entries for " +
                                   std::to_string(motion.points()) + " points");
  const Eigen::MatrixXd x = motion.positions.middleRows(start, frames);

  // Root trajectory: the mean of the trunk points (all points if none),
  // so limb features describe movement relative to the body.
  std::vector<int> root_points;
  for (int k = 0; k < motion.points(); ++k)
    if (motion.point_parts[k] == static_cast<int>(BodyPart::kTrunk))
      root_points.push_back(k);
  if (root_points.empty())
    for (int k = 0; k < motion.points(); ++k) root_points.push_back(k);
  Eigen::MatrixXd root = Eigen::MatrixXd::Zero(frames, 3);
  Eigen::MatrixXd root_count = Eigen::MatrixXd::Zero(frames, 3);
  for (int k : root_points)
    for (int r = 0; r < frames; ++r)
      for (int a = 0; a < 3; ++a) {
        const double v = x(r, 3 * k + a);
        if (std::isnan(v)) continue;
        root(r, a) += v;
        root_count(r, a) += 1;
      }
  root = root.cwiseQuotient(root_count.cwiseMax(1.0));

  *out = PartRhythms();
  const FitOptions search = PartSearchOptions();
  for (int part = 0; part < kNumBodyParts; ++part) {
    std::vector<int> pts;
    for (int k = 0; k < motion.points(); ++k)
      if (motion.point_parts[k] == part) pts.push_back(k);
    if (pts.empty()) continue;
    Eigen::MatrixXd xp(frames, 3 * pts.size());
    for (size_t i = 0; i < pts.size(); ++i)
      for (int a = 0; a < 3; ++a)
        xp.col(3 * i + a) = x.col(3 * pts[i] + a) - root.col(a);
    if (part == static_cast<int>(BodyPart::kTrunk)) {
      // The trunk relative to its own mean barely moves; its rhythm is the
      // body's bob and sway, so use absolute positions without travel.
      for (size_t i = 0; i < pts.size(); ++i)
        for (int a = 0; a < 3; ++a)
          xp.col(3 * i + a) = x.col(3 * pts[i] + a);
    }
    // Columns with missing samples are skipped by the search and by the
    // amplitude; a part with no complete column keeps zero features.
    Eigen::MatrixXd complete(frames, 0);
    {
      std::vector<int> cols;
      for (int c = 0; c < xp.cols(); ++c)
        if (xp.col(c).allFinite()) cols.push_back(c);
      complete.resize(frames, cols.size());
      for (size_t i = 0; i < cols.size(); ++i) complete.col(i) = xp.col(cols[i]);
    }
    if (complete.cols() == 0) continue;
    DetrendColumns(&complete);
    std::vector<double> freqs;
    Status st = SearchFrequencies(complete, motion.fps, search, &freqs, nullptr);
    if (!st.ok()) return st;
    out->present[part] = true;
    out->frequencies_hz[part] = {freqs[0], freqs[1]};
  }
  return Status::OK();
}

Status ComputeSegmentFeatures(const Motion& motion,
                              const SegmentModel& segment,
                              std::vector<float>* features) {
  FeatureFrames frames;
  if (segment.start == 0 && segment.end == motion.frames()) {
    MOTIONDB_RETURN_IF_ERROR(FeatureFrames::BuildWhole(motion, &frames));
  } else {
    Motion part;
    MOTIONDB_RETURN_IF_ERROR(SliceMotion(motion, segment.start, segment.end, &part));
    MOTIONDB_RETURN_IF_ERROR(FeatureFrames::BuildWhole(part, &frames));
  }
  WindowFeatures(frames, 0, frames.frames(), features);
  return Status::OK();
}

}  // namespace motiondb
