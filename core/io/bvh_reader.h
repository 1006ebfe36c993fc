// BVH (Biovision hierarchy) reading: parsing the text into a skeleton plus
// channel values, and forward kinematics to world joint positions.
// Internal to core; other layers go through core/io/motion_io.h.
#ifndef MOTIONDB_CORE_IO_BVH_READER_H_
#define MOTIONDB_CORE_IO_BVH_READER_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace bvh {

enum class Channel : uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation,
};

struct Joint {
  std::string name;       // "End Site" for End Sites
  int parent = -1;        // index into BvhData::joints; -1 for a ROOT
  bool end_site = false;  // End Sites carry no channels and no point
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<Channel> channels;  // in file order
  int first_channel = 0;          // column of channels[0] in a frame row
  int line = 0;                   // line of its ROOT/JOINT/End keyword
};

struct BvhData {
  // File order: a parent always precedes its children.
  std::vector<Joint> joints;
  int num_channels = 0;
  int frames = 0;
  double frame_time = 0.0;  // seconds, > 0
  // frames x num_channels, row-major: values[f * num_channels + c].
  // Rotations in degrees, positions in file length units.
  std::vector<double> values;
};

// Parses BVH text. `source_name` prefixes every message, which names the
// 1-based line: "131_01.bvh:188: expected 96 values, got 95".
// Returns InvalidArgument on any syntax or consistency error.
Status ParseBvh(std::string_view text, std::string_view source_name,
                BvhData* bvh);

// Millimetres per file unit guessed from the rest-pose size; see the .cc
// for the rule. Always > 0.
double InferUnitScaleMm(const BvhData& bvh);

// World positions of every ROOT/JOINT (End Sites skipped), in file order:
// frames x (3 * joints), multiplied by `unit_scale_mm`. Per joint,
// local = translate(offset + position channels) * R, where R composes the
// rotation channels in the order listed (R = R1 * R2 * R3 on column
// vectors); world = parent_world * local.
void ComputePositions(const BvhData& bvh, double unit_scale_mm,
                      Eigen::MatrixXd* positions);

// Names of the points ComputePositions returns, in the same order.
std::vector<std::string> PointNames(const BvhData& bvh);
// Per point of PointNames, the point index of its parent joint; -1 for a
// ROOT. A parent always precedes its children.
std::vector<int> PointParents(const BvhData& bvh);

// Parse + forward kinematics + body parts. Fills source_format ("bvh"),
// fps, point_names, point_parts, point_parents and positions (mm); leaves name, label and
// source_file to the caller. Uses options.unit_scale_mm when > 0, else
// InferUnitScaleMm.
Status ReadBvh(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion);

}  // namespace bvh
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_BVH_READER_H_
