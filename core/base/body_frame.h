// The body's own frame over a whole take: where the root is, which way is
// up, which way the subject faces at each frame and how big the body is.
// Segmentation, composite takes and window features describe poses in it,
// so that where the subject stands and which way it faces do not matter.
#ifndef MOTIONDB_CORE_BASE_BODY_FRAME_H_
#define MOTIONDB_CORE_BASE_BODY_FRAME_H_

#include <vector>

#include <Eigen/Core>

#include "core/base/motion.h"

namespace motiondb {

// frames x 3 mean of `points` per frame over their finite samples; a frame
// where none is finite takes the nearest frame that has one. All zeros when
// no frame has one (then *any = false).
Eigen::MatrixXd PointsCentroid(const Eigen::MatrixXd& positions,
                               const std::vector<int>& points, bool* any);

// Indices of the points of `part` (0..5).
std::vector<int> PartPoints(const std::vector<int>& point_parts, int part);

struct BodyFrame {
  Eigen::MatrixXd root;  // frames x 3: trunk centroid (else of every point)
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();  // unit, over the take
  // frames x 3 unit vectors: the subject's left, horizontal; a take with no
  // left/right parts keeps the recording's first horizontal axis.
  Eigen::MatrixXd left;
  double size_mm = 1000.0;  // mean root-to-legs distance (else a fallback)
};

// Estimates the frame of `motion` (positions in mm, NaN = missing).
// Up: the mean direction from the legs to the root, else from the root to
// the head, else the recording axis along which the lowest point per frame
// varies least (the floor). Left: from the right hip to the left hip (the
// highest point of each leg), else shoulder to shoulder, smoothed over
// `smooth_s` seconds.
BodyFrame EstimateBodyFrame(const Motion& motion, double smooth_s = 0.5);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_BODY_FRAME_H_
