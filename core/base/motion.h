// Motion: one recording as positions of named joints/markers over time.
// Every reader produces this type; positions are always millimetres.
#ifndef MOTIONDB_CORE_BASE_MOTION_H_
#define MOTIONDB_CORE_BASE_MOTION_H_

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/base/status.h"

namespace motiondb {

// The six body parts used for per-part features and query weights.
enum class BodyPart : int {
  kHead = 0,
  kTrunk = 1,
  kLeftArm = 2,
  kRightArm = 3,
  kLeftLeg = 4,
  kRightLeg = 5,
};
constexpr int kNumBodyParts = 6;

// "head", "trunk", "left_arm", "right_arm", "left_leg", "right_leg".
const char* BodyPartName(int part);
// Returns false when `name` is not one of the six names above.
bool ParseBodyPart(std::string_view name, int* part);

// Guesses the body part of a joint/marker from its name (CMU, cgspeed and
// DAZ BVH joints, CMU ASF bones, Vicon PlugInGait markers). Returns -1 when
// the name says nothing; callers decide what to do with unknown points.
int GuessBodyPart(std::string_view point_name);

struct Motion {
  std::string name;           // file name without extension unless renamed
  std::string label;          // free text (e.g. "walk"); empty if unknown
  std::string source_format;  // "bvh", "amc", "c3d", "trc", "csv"
  std::string source_file;    // base name of the file it came from
  double fps = 0.0;

  std::vector<std::string> point_names;
  // BodyPart index (0..5) of every point, or -1 when unassigned.
  std::vector<int> point_parts;
  // The rig's hierarchy when the file has one (BVH, ASF/AMC): per point,
  // the index of its parent point, -1 for a root. Empty for marker data.
  std::vector<int> point_parents;

  // frames x (3 * points): row f holds x,y,z of point 0, then point 1, ...
  // Millimetres. NaN marks a missing sample.
  Eigen::MatrixXd positions;

  // What the reader could not read as the file states (e.g. "file is
  // truncated: ..."); empty for a file read whole.
  std::vector<std::string> warnings;

  int frames() const { return static_cast<int>(positions.rows()); }
  int points() const { return static_cast<int>(point_names.size()); }
  double duration_s() const { return fps > 0 ? frames() / fps : 0.0; }
};

// Fills motion->point_parts from GuessBodyPart for every point.
void AssignBodyParts(Motion* motion);

// InvalidArgument naming the frame and point of the first infinite
// coordinate (no reader produces one); NaN, a missing sample, is fine.
Status CheckFinitePositions(const Motion& motion);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_MOTION_H_
