#include "core/base/motion_edit.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/base/body_frame.h"

namespace motiondb {

Status SliceMotion(const Motion& motion, int start, int end, Motion* out) {
  if (start < 0 || end <= start || end > motion.frames())
    return Status::InvalidArgument(
        motion.name + ": frames [" + std::to_string(start) + ", " +
        std::to_string(end) + ") are not inside its " +
        std::to_string(motion.frames()) + " frames");
  Motion m;
  m.name = motion.name;
  m.label = motion.label;
  m.source_format = motion.source_format;
  m.source_file = motion.source_file;
  m.fps = motion.fps;
  m.point_names = motion.point_names;
  m.point_parts = motion.point_parts;
  m.point_parents = motion.point_parents;
  m.positions = motion.positions.middleRows(start, end - start);
  *out = std::move(m);
  return Status::OK();
}

Status ConcatenateMotions(const std::vector<Motion>& clips,
                          const ConcatOptions& options, Motion* out,
                          std::vector<int>* joins) {
  if (clips.empty()) return Status::InvalidArgument("concatenate: no clips");
  const Motion& first = clips[0];
  int total = 0;
  for (size_t i = 0; i < clips.size(); ++i) {
    const Motion& c = clips[i];
    if (c.point_names != first.point_names)
      return Status::InvalidArgument("concatenate: clip " + std::to_string(i) +
                                     " (" + c.name + ") has other points than " +
                                     first.name);
    if (c.fps != first.fps)
      return Status::InvalidArgument("concatenate: clip " + std::to_string(i) +
                                     " (" + c.name + ") is at another frame rate");
    if (c.frames() < 1)
      return Status::InvalidArgument("concatenate: clip " + std::to_string(i) +
                                     " (" + c.name + ") has no frames");
    total += c.frames();
  }
  const Eigen::Vector3d up = EstimateBodyFrame(first).up;
  Motion m = first;
  m.positions.resize(total, first.positions.cols());
  joins->clear();
  int at = 0;
  Eigen::RowVectorXd last_pose;  // previous clip's last frame, as placed
  Eigen::RowVector3d last_root;
  const int blend = static_cast<int>(std::lround(options.blend_s * first.fps));
  for (size_t i = 0; i < clips.size(); ++i) {
    Eigen::MatrixXd x = clips[i].positions;
    const BodyFrame frame = EstimateBodyFrame(clips[i]);
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    if (i > 0) {
      d = (last_root - frame.root.row(0)).transpose();
      d -= d.dot(up) * up;
      for (int k = 0; k < clips[i].points(); ++k)
        x.middleCols(3 * k, 3).rowwise() += d.transpose();
      // The pose offset at the join fades out over `blend` frames.
      const Eigen::RowVectorXd offset = last_pose - x.row(0);
      const int n = std::min(blend, static_cast<int>(x.rows()));
      for (int r = 0; r < n; ++r) {
        const double u = static_cast<double>(r) / n;
        const double w = 1.0 - u * u * (3.0 - 2.0 * u);
        for (int c = 0; c < x.cols(); ++c)
          if (std::isfinite(offset(c))) x(r, c) += w * offset(c);
      }
      joins->push_back(at);
    }
    m.positions.middleRows(at, x.rows()) = x;
    at += static_cast<int>(x.rows());
    last_pose = x.row(x.rows() - 1);
    last_root = frame.root.row(frame.root.rows() - 1) + d.transpose();
  }
  *out = std::move(m);
  return Status::OK();
}

Status MirrorMotion(const Motion& motion, Motion* out) {
  if (static_cast<int>(motion.point_parts.size()) != motion.points())
    return Status::InvalidArgument(motion.name + ": body-part map does not match the points");
  // The recording axis nearest the subject's left (at the first frame with
  // one), other than the one nearest up: negating it is exact.
  const BodyFrame frame = EstimateBodyFrame(motion);
  Eigen::Vector3d left = Eigen::Vector3d::UnitX();
  for (Eigen::Index f = 0; f < frame.left.rows(); ++f) {
    if (frame.left.row(f).allFinite() && frame.left.row(f).norm() > 0.5) {
      left = frame.left.row(f).transpose();
      break;
    }
  }
  int up_axis = 0, lateral = -1;
  frame.up.cwiseAbs().maxCoeff(&up_axis);
  for (int a = 0; a < 3; ++a)
    if (a != up_axis && (lateral < 0 || std::fabs(left(a)) > std::fabs(left(lateral)))) lateral = a;
  Motion m = motion;
  for (int k = 0; k < m.points(); ++k) {
    m.positions.col(3 * k + lateral) *= -1.0;
    int& part = m.point_parts[k];
    if (part == static_cast<int>(BodyPart::kLeftArm)) part = static_cast<int>(BodyPart::kRightArm);
    else if (part == static_cast<int>(BodyPart::kRightArm)) part = static_cast<int>(BodyPart::kLeftArm);
    else if (part == static_cast<int>(BodyPart::kLeftLeg)) part = static_cast<int>(BodyPart::kRightLeg);
    else if (part == static_cast<int>(BodyPart::kRightLeg)) part = static_cast<int>(BodyPart::kLeftLeg);
  }
  *out = std::move(m);
  return Status::OK();
}

Status RetimeMotion(const Motion& motion, double speed, Motion* out) {
  if (!std::isfinite(speed) || speed <= 0)
    return Status::InvalidArgument("speed must be a finite number > 0");
  if (motion.frames() < 1) return Status::InvalidArgument(motion.name + ": no frames");
  const int last = motion.frames() - 1;
  const int frames = static_cast<int>(std::lround(last / speed)) + 1;
  Motion m = motion;
  m.positions.resize(frames, motion.positions.cols());
  for (int i = 0; i < frames; ++i) {
    const double t = std::min(static_cast<double>(last), i * speed);
    const int a = static_cast<int>(std::floor(t));
    const double u = t - a;
    if (u == 0.0 || a == last) {
      m.positions.row(i) = motion.positions.row(a);
    } else {
      m.positions.row(i) = (1.0 - u) * motion.positions.row(a) + u * motion.positions.row(a + 1);
    }
  }
  *out = std::move(m);
  return Status::OK();
}

}  // namespace motiondb
