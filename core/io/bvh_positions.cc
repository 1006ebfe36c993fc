// BVH forward kinematics: the unit rule, point names, joint positions and
// ReadBvh (parse, then positions in millimetres).
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/io/bvh_reader.h"
#include "core/io/reader_util.h"

namespace motiondb {
namespace bvh {

namespace {

using reader_util::kDegToRad;
// CMU mocap length unit: 1/0.45 inch (http://mocap.cs.cmu.edu/faqs.php).
constexpr double kCmuUnitMm = 25.4 / 0.45;

// m = m * R_axis(angle): only two columns change.
inline void RotateRight(Eigen::Matrix3d* m, int axis, double radians) {
  const double c = std::cos(radians);
  const double s = std::sin(radians);
  const int a = (axis + 1) % 3;  // X: (1,2)  Y: (2,0)  Z: (0,1)
  const int b = (axis + 2) % 3;
  const Eigen::Vector3d ca = m->col(a);
  const Eigen::Vector3d cb = m->col(b);
  m->col(a) = c * ca + s * cb;
  m->col(b) = c * cb - s * ca;
}

}  // namespace

// Unit rule. H = the largest side of the bounding box of every joint and
// End Site in the rest pose (offsets only), i.e. about a person's height
// or arm span; leg length is about H / 2.
//   H < 4        metres (1000 mm)               person 1.5-2 m
//   4 <= H < 50  CMU unit, 1/0.45 inch (56.444) cgspeed CMU: H ~ 24-35
//   50 <= H < 90 inches (25.4)                  person 60-75 in
//   90 <= H < 400 centimetres (10)              person 150-200 cm
//   H >= 400     millimetres (1); also when H is 0 (no offsets at all).
double InferUnitScaleMm(const BvhData& bvh) {
  const size_t n = bvh.joints.size();
  std::vector<Eigen::Vector3d> rest(n);
  Eigen::Vector3d lo =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (size_t j = 0; j < n; ++j) {
    const Joint& joint = bvh.joints[j];
    rest[j] = joint.offset;
    if (joint.parent >= 0) rest[j] += rest[joint.parent];
    lo = lo.cwiseMin(rest[j]);
    hi = hi.cwiseMax(rest[j]);
  }
  const double h = n == 0 ? 0.0 : (hi - lo).maxCoeff();
  if (!(h > 0.0) || !std::isfinite(h)) return 1.0;
  if (h < 4.0) return 1000.0;
  if (h < 50.0) return kCmuUnitMm;
  if (h < 90.0) return 25.4;
  if (h < 400.0) return 10.0;
  return 1.0;
}

std::vector<std::string> PointNames(const BvhData& bvh) {
  std::vector<std::string> names;
  for (const Joint& joint : bvh.joints) {
    if (!joint.end_site) names.push_back(joint.name);
  }
  return names;
}

std::vector<int> PointParents(const BvhData& bvh) {
  std::vector<int> point_of(bvh.joints.size(), -1);
  std::vector<int> parents;
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    const Joint& joint = bvh.joints[j];
    if (joint.end_site) continue;
    point_of[j] = static_cast<int>(parents.size());
    parents.push_back(joint.parent >= 0 ? point_of[joint.parent] : -1);
  }
  return parents;
}

void ComputePositions(const BvhData& bvh, double unit_scale_mm,
                      Eigen::MatrixXd* positions) {
  const int nj = static_cast<int>(bvh.joints.size());
  std::vector<int> point_of(nj, -1);
  int points = 0;
  for (int j = 0; j < nj; ++j) {
    if (!bvh.joints[j].end_site) point_of[j] = points++;
  }
  // Per channel: joint-local action, precomputed once.
  struct Op {
    int column;
    int axis;  // 0, 1, 2
    bool rotation;
  };
  std::vector<bool> has_children(nj, false);
  for (int j = 0; j < nj; ++j) {
    const Joint& joint = bvh.joints[j];
    if (joint.parent >= 0 && !joint.end_site) has_children[joint.parent] = true;
  }
  std::vector<std::vector<Op>> ops(nj);
  for (int j = 0; j < nj; ++j) {
    const Joint& joint = bvh.joints[j];
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      const int c = static_cast<int>(joint.channels[k]);
      ops[j].push_back(
          Op{joint.first_channel + static_cast<int>(k), c % 3, c >= 3});
    }
  }
  positions->resize(bvh.frames, 3 * points);
  std::vector<Eigen::Matrix3d> world_r(nj);
  std::vector<Eigen::Vector3d> world_t(nj);
  const size_t nch = static_cast<size_t>(bvh.num_channels);
  for (int f = 0; f < bvh.frames; ++f) {
    const double* row = bvh.values.data() + static_cast<size_t>(f) * nch;
    for (int j = 0; j < nj; ++j) {
      const Joint& joint = bvh.joints[j];
      if (joint.end_site) continue;
      Eigen::Vector3d t = joint.offset;
      Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
      for (const Op& op : ops[j]) {
        const double v = row[op.column];
        if (op.rotation) {
          // Exact zeros are common (unused degrees of freedom).
          if (v != 0.0) RotateRight(&r, op.axis, v * kDegToRad);
        } else {
          t[op.axis] += v;
        }
      }
      if (joint.parent < 0) {
        world_r[j] = r;
        world_t[j] = t;
      } else {
        const int p = joint.parent;
        world_t[j].noalias() = world_r[p] * t;
        world_t[j] += world_t[p];
        if (has_children[j]) world_r[j].noalias() = world_r[p] * r;
      }
      const int col = 3 * point_of[j];
      (*positions)(f, col + 0) = world_t[j].x() * unit_scale_mm;
      (*positions)(f, col + 1) = world_t[j].y() * unit_scale_mm;
      (*positions)(f, col + 2) = world_t[j].z() * unit_scale_mm;
    }
  }
}

Status ReadBvh(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion) {
  if (!std::isfinite(options.unit_scale_mm)) {
    return Status::InvalidArgument(std::string(source_name) +
                                   ": unit_scale_mm must be finite");
  }
  BvhData bvh;
  MOTIONDB_RETURN_IF_ERROR(ParseBvh(text, source_name, &bvh));
  const double scale = options.unit_scale_mm > 0.0 ? options.unit_scale_mm
                                                   : InferUnitScaleMm(bvh);
  Eigen::MatrixXd positions;
  ComputePositions(bvh, scale, &positions);
  if (!positions.allFinite()) {
    return Status::InvalidArgument(
        std::string(source_name) +
        ": joint positions overflow (values too large for the unit scale)");
  }
  double fps = 1.0 / bvh.frame_time;
  // CMU writes ".0083333" for 120 Hz: snap rates that are near-integers.
  const double rounded = std::round(fps);
  if (std::fabs(fps - rounded) < 0.01) fps = rounded;

  motion->source_format = "bvh";
  motion->fps = fps;
  motion->point_names = PointNames(bvh);
  motion->point_parents = PointParents(bvh);
  motion->positions = std::move(positions);
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace bvh
}  // namespace motiondb
