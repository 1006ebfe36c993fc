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

// The left/right mirror image of `motion`: the recording axis nearest the
// subject's left at the first frame with one (core/base/body_frame.h; x
// without left/right parts), other than the axis nearest up, negated in
// every position (exact: no coordinate is rounded), and every left part's
// point assigned to the right one and back. Names stay as recorded, so a name-based guess of
// parts (AssignBodyParts) would undo the swap: keep the out's point_parts.
Status MirrorMotion(const Motion& motion, Motion* out);

// `motion` played `speed` times as fast at its own fps: frame i of the out
// is source frame i * speed, interpolated linearly between the two nearest
// (NaN where either is missing), over round((frames - 1) / speed) + 1
// frames. InvalidArgument unless speed is finite and positive and the
// motion has frames.
Status RetimeMotion(const Motion& motion, double speed, Motion* out);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_MOTION_EDIT_H_
