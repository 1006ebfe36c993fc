// Cutting motions into pieces and joining clips into one take (composite
// takes with known boundaries, for segmentation and sub-sequence tests).
#ifndef MOTIONDB_CORE_BASE_MOTION_EDIT_H_
#define MOTIONDB_CORE_BASE_MOTION_EDIT_H_

#include <vector>

#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

// Frames [start, end) of `motion` with its names, parts and fps.
// InvalidArgument unless 0 <= start < end <= frames.
Status SliceMotion(const Motion& motion, int start, int end, Motion* out);

struct ConcatOptions {
  // Seconds over which the pose difference at a join fades out (smoothstep),
  // so positions and velocities stay continuous; 0 joins as recorded.
  double blend_s = 0.5;
};

// Joins `clips` into one take named after the first. Every clip must have
// the first's point names in order and its fps. Each later clip is moved
// horizontally so that its root starts where the previous clip's ended
// (the root carried on); its height stays as recorded. `joins` gets the
// first frame of every clip after the first (the true boundaries).
Status ConcatenateMotions(const std::vector<Motion>& clips,
                          const ConcatOptions& options, Motion* out,
                          std::vector<int>* joins);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_MOTION_EDIT_H_
