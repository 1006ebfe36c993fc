// Where a long take changes from one action to another.
//
// Every frame becomes a pose in the body's own frame (core/base/body_frame.h):
// each point relative to the root, along the subject's left, up and
// forward, in body sizes. A cut at t is likely when the poses on the two
// sides do not explain each other: for every pose within `window_s` after
// t we look for the nearest pose within `window_s` before it, and back (a
// symmetric Chamfer distance between the two sets). Repeating one action
// keeps finding its earlier poses, so the distance stays low inside an
// action and peaks where another begins. Peaks above `threshold` are cuts;
// each is then moved to the frame that best splits the poses near it into
// those closer to the left and those closer to the right side.
#ifndef MOTIONDB_CORE_MODEL_CHANGE_POINTS_H_
#define MOTIONDB_CORE_MODEL_CHANGE_POINTS_H_

#include <vector>

#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

struct ChangePointOptions {
  double rate_hz = 10.0;       // poses compared per second (block means)
  double window_s = 6.0;       // poses considered on each side of a cut
  double min_context_s = 5.0;  // no cut closer than this to either end
  double min_gap_s = 2.0;      // cuts at least this far apart
  // Novelty (RMS over points, in body sizes) a peak needs to be a cut.
  double threshold = 0.16;
  double refine_s = 1.5;  // how far refinement may move a cut
};

struct ChangePoints {
  std::vector<int> cuts;          // interior frames, ascending
  std::vector<double> strengths;  // novelty at each cut's peak
  // Novelty per pose sample; sample s covers frames from s * step.
  std::vector<double> novelty;
  int step = 1;
};

// InvalidArgument for options out of range or a motion without fps/points.
// A motion too short for two contexts gets no cuts.
Status FindChangePoints(const Motion& motion, const ChangePointOptions& options,
                        ChangePoints* out);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_CHANGE_POINTS_H_
