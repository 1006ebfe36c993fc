// Acclaim ASF/AMC (the CMU mocap database's native format): parsing the
// ASF skeleton and the AMC motion, and forward kinematics to bone-end
// positions. Internal to core; other layers go through core/io/motion_io.h.
//
// Conventions (Acclaim spec, as the CMU viewer implements it):
//  * An axis/order string "XYZ" (ASF `axis`) and a dof list "rx ry rz"
//    compose rotations in the order written, the first applied first:
//    R = R_z * R_y * R_x on column vectors.
//  * C = the bone's `axis` rotation (in world axes at rest), M = its AMC
//    rotation. The bone's world rotation is W = W_parent * C * M * C^-1
//    (W_root = C_root * M_root * C_root^-1), and its end point is
//    parent_end + W * (length * direction + C * t), where t holds the bone's
//    tx/ty/tz dof values and an `l` dof adds to the length.
//  * Points are the root (named "root") followed by the end of every bone
//    in bonedata order.
#ifndef MOTIONDB_CORE_IO_ASF_AMC_READER_H_
#define MOTIONDB_CORE_IO_ASF_AMC_READER_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace asf {

enum class Dof : uint8_t { kRx, kRy, kRz, kTx, kTy, kTz, kL };

struct Bone {
  std::string name;
  int id = 0;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // normalized
  double length = 0.0;                                  // file units
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();       // radians
  std::string axis_order = "XYZ";                       // upper case
  std::vector<Dof> dofs;                                // AMC value order
  std::vector<std::pair<double, double>> limits;        // as written
  int parent = -1;  // index into Skeleton::bones; -1 = the root
  int line = 0;     // line of its `begin`
};

struct Skeleton {
  std::string name;
  double mass = 1.0;
  double length_unit = 1.0;     // `:units length`
  bool degrees = true;          // `:units angle`
  std::vector<Dof> root_order;  // AMC root value order (TX TY TZ RX RY RZ)
  std::string root_axis = "XYZ";
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();     // file units
  Eigen::Vector3d root_orientation = Eigen::Vector3d::Zero();  // radians
  // Bonedata order. A bone's parent may come later in the file; fk_order
  // lists every bone with parents before children.
  std::vector<Bone> bones;
  std::vector<int> fk_order;
};

struct AmcData {
  int frames = 0;
  int first_frame = 1;  // the number of the first frame
  // Per frame: the root's values in Skeleton::root_order, then every bone's
  // dof values in bonedata order. Angles converted to radians, lengths in
  // file units. values[f * num_channels + c].
  int num_channels = 0;
  std::vector<double> values;
};

// Parses ASF text. Messages name the 1-based line:
// "10.asf:17: expected 3 numbers after 'direction'".
Status ParseAsf(std::string_view text, std::string_view source_name,
                Skeleton* skeleton);

// Parses AMC text against `skeleton`. A bone missing from a frame keeps
// its previous frame's values (zeros in the first frame); frame numbers
// must count up by one.
Status ParseAmc(std::string_view text, std::string_view source_name,
                const Skeleton& skeleton, AmcData* amc);

// Millimetres per ASF length unit. Acclaim lengths are inches times the
// `:units length` multiplier, so 25.4 / length_unit (CMU, length 0.45:
// 56.44 mm). When that makes the rest pose implausible for a person
// (taller than 4 m or shorter than 0.3 m), the BVH-style size rule of
// bvh::InferUnitScaleMm is used instead. Always > 0.
double InferUnitScaleMm(const Skeleton& skeleton);

// "root", then every bone name in bonedata order.
std::vector<std::string> PointNames(const Skeleton& skeleton);
// Per point of PointNames, its parent point: -1 for the root, 0 for a bone
// hanging from the root. A parent may come after its child.
std::vector<int> PointParents(const Skeleton& skeleton);

// World positions (frames x 3 * (1 + bones)) times `unit_scale_mm`.
void ComputePositions(const Skeleton& skeleton, const AmcData& amc,
                      double unit_scale_mm, Eigen::MatrixXd* positions);

// Parse both + forward kinematics + body parts. Fills source_format
// ("amc"), fps (options.fps when > 0, else 120, the CMU rate: AMC files do
// not state theirs), point_names, point_parts, point_parents and positions
// (mm).
Status ReadAsfAmc(std::string_view amc_text, std::string_view amc_source,
                  std::string_view asf_text, std::string_view asf_source,
                  const ReadOptions& options, Motion* motion);

// The ASF's rest pose as a one-frame motion (inspecting a bare .asf).
Status ReadAsfRestPose(std::string_view asf_text, std::string_view asf_source,
                       const ReadOptions& options, Motion* motion);

// True when `text` looks like an ASF (a `:bonedata` or `:root` keyword
// line before any AMC frame).
bool LooksLikeAsf(std::string_view text);

}  // namespace asf
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_ASF_AMC_READER_H_
