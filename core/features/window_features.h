// Retrieval features (core/features/features.h) of any window of a motion.
// Sub-sequence retrieval indexes windows of several lengths over every
// stored take and compares them with queries of any length, so a window's
// features come from its own frames only: amplitude and posture from
// running sums over the frames (O(columns) per window), rhythm from the
// window's own spectrum per part.
#ifndef MOTIONDB_CORE_FEATURES_WINDOW_FEATURES_H_
#define MOTIONDB_CORE_FEATURES_WINDOW_FEATURES_H_

#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/features/features.h"
#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

// Window lengths: kWindowScales lengths of 1, 2, 4, ... seconds; windows of
// one length step by half of it. A motion shorter than a length has one
// window there: the whole motion.
constexpr int kWindowScales = 6;
// Version of the window layout (scales, step) and of the whole motion's
// vector, stored with them; bumped when either changes.
constexpr int kWindowFeaturesVersion = 1;
double WindowScaleSeconds(int scale);

struct FrameSpan {
  int start = 0;
  int end = 0;  // exclusive
};
// The windows of `scale` over `frames` frames at `fps`, in order; the last
// one ends at the last frame.
std::vector<FrameSpan> WindowSpans(int frames, double fps, int scale);
// Window `index` of WindowSpans(frames, fps, scale), without the list;
// {0, 0} for an index out of range.
FrameSpan WindowSpanAt(int frames, double fps, int scale, int index);
// The scales a query of `seconds` searches: the longest length at or below
// it and the shortest at or above (one scale at the ends of the range).
std::vector<int> QueryScales(double seconds);

// Running sums over a motion's frames from which the amplitude and posture
// features (core/features/features.h) of any window follow.
class FeatureFrames {
 public:
  // InvalidArgument when the body-part map does not match the points.
  static Status Build(const Motion& motion, FeatureFrames* out);
  // The same for the whole motion only, WindowShape(0, frames()) (a query
  // clip): the sums' totals instead of every frame's, added in Build's
  // order.
  static Status BuildWhole(const Motion& motion, FeatureFrames* out);

  int frames() const { return frames_; }
  struct Shape {
    // false: the part has no coordinate with data in every frame.
    std::array<bool, kNumBodyParts> present{};
    std::array<double, kNumBodyParts> amplitude_mm{};
    std::array<double, kNumBodyParts> posture{};
    // The part's dominant periodicity (DominantFrequency of its complete
    // coordinates over [1 / duration, kMaxRhythmHz]); 0: none.
    std::array<double, kNumBodyParts> rhythm_hz{};
  };
  // Frames [start, end), 0 <= start < end <= frames(); after BuildWhole
  // only [0, frames()) (any other window: nothing present).
  Shape WindowShape(int start, int end) const;

 private:
  struct Sums {  // prefix sums, frames + 1 rows
    Eigen::MatrixXd count, value, square, timed;
  };
  static Status Make(const Motion& motion, bool whole_only, FeatureFrames* out);
  static void WholeSums(const Eigen::MatrixXd& z, const Eigen::MatrixXd& finite,
                        const Eigen::VectorXd& t, Sums* s);
  // PrefixSums of `x`, or rows 0 and frames only when whole_only_.
  Eigen::MatrixXd RunningSums(const Eigen::MatrixXd& x) const;
  // Row of the sums at frame boundary `r` (0 or frames() when whole_only_).
  int Row(int r) const { return whole_only_ ? (r == 0 ? 0 : 1) : r; }
  // The part's complete coordinates over frames [start, end).
  Eigen::MatrixXd RhythmCoords(int part, int start, int end) const;
  // rhythm_hz of every part present in *shape over [start, end).
  void Rhythms(int start, int end, Shape* shape) const;
  // Fills part `p`'s coordinates and sums from its `points` of `x`.
  void AddPart(int p, const Eigen::MatrixXd& x, const std::vector<int>& points,
               const Eigen::MatrixXd& root, const Eigen::VectorXd& t);
  // Sums of the body axis from the root and the parts' centroids (`has`:
  // the part has one); none when neither legs nor head exist.
  void SetBodyAxis(const Eigen::MatrixXd& root,
                   const std::array<Eigen::MatrixXd, kNumBodyParts>& centroid,
                   const std::array<bool, kNumBodyParts>& has);

  int frames_ = 0;
  bool whole_only_ = false;
  double fps_ = 0.0;
  double time_origin_ = 0.0;
  // Per part its amplitude coordinates, centred, 0 where missing.
  std::array<Eigen::MatrixXd, kNumBodyParts> coords_;
  // Per part: its amplitude coordinates (root-relative, the trunk's
  // absolute), centred on their take means.
  std::array<Sums, kNumBodyParts> amplitude_;
  // Posture: per part the summed centroid offset from the root, frames
  // with a centroid; the body axis (legs to root, else root to head) and
  // its length; the root and its products for the trunk's bob.
  std::array<Eigen::MatrixXd, kNumBodyParts> offset_, valid_;
  Eigen::MatrixXd axis_, root_, root_outer_, root_timed_;
};

// Rhythms above this are not looked for; spectra use about this many
// frames (subsampled).
constexpr double kMaxRhythmHz = 4.0;
constexpr int kRhythmRows = 120;

// kFeatureDims features of frames [start, end): rhythm, amplitude and
// posture of the window. A part without a complete coordinate in the
// window gets zeros.
void WindowFeatures(const FeatureFrames& frames, int start, int end, std::vector<float>* out);

// Everything a stored motion is retrieved by.
struct MotionFeatures {
  std::vector<std::vector<float>> segments;  // one vector per segment
  std::vector<float> whole;                  // the whole motion
  // Per scale: WindowSpans' windows, kFeatureDims floats each, in order.
  std::array<std::vector<float>, kWindowScales> windows;
};
// Every vector above for `motion` segmented as `model`.
Status ComputeMotionFeatures(const Motion& motion, const MotionModel& model,
                             MotionFeatures* out);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_FEATURES_WINDOW_FEATURES_H_
