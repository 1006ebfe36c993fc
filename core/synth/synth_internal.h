// Declarations shared by the synth sources (not part of the public API):
// the skeleton, poses, styles, the gait engine and BVH text helpers.
#ifndef MOTIONDB_CORE_SYNTH_SYNTH_INTERNAL_H_
#define MOTIONDB_CORE_SYNTH_SYNTH_INTERNAL_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

namespace motiondb {
namespace synth_internal {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2 * kPi;
constexpr double kDeg = kPi / 180.0;

// ---------------------------------------------------------------------------
// Randomness: SplitMix64, fully specified, so a seed means the same numbers
// with every compiler and standard library.

inline uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(Mix(seed)) {}
  uint64_t Next() {
    state_ += 0x9E3779B97F4A7C15ull;
    return Mix(state_);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  uint64_t state_;
};

// ---------------------------------------------------------------------------
// Skeleton. Centimetres, Y up, facing +Z, the subject's left is +X. Joint
// order is the file order (depth first), so a parent precedes its children.

enum Joint : int {
  kHips,
  kLHipJoint,
  kLeftUpLeg,
  kLeftLeg,
  kLeftFoot,
  kLeftToeBase,
  kRHipJoint,
  kRightUpLeg,
  kRightLeg,
  kRightFoot,
  kRightToeBase,
  kLowerBack,
  kSpine,
  kSpine1,
  kNeck,
  kNeck1,
  kHead,
  kLeftShoulder,
  kLeftArm,
  kLeftForeArm,
  kLeftHand,
  kRightShoulder,
  kRightArm,
  kRightForeArm,
  kRightHand,
  kNumJoints
};

struct JointDef {
  const char* name;
  int parent;
  double offset[3];
  bool end_site;
  double end[3];
};

// In the rest pose (arms hanging) the toes touch y = 0 when Hips is at
// 96 cm and the head's End Site is at 174 cm.
constexpr double kLegLength = 84.0;  // hip joint to ankle

inline constexpr JointDef kJoints[kNumJoints] = {
    {"Hips", -1, {0, 0, 0}, false, {0, 0, 0}},
    {"LHipJoint", kHips, {0, 0, 0}, false, {0, 0, 0}},
    {"LeftUpLeg", kLHipJoint, {9, -5, 0}, false, {0, 0, 0}},
    {"LeftLeg", kLeftUpLeg, {0, -42, 0}, false, {0, 0, 0}},
    {"LeftFoot", kLeftLeg, {0, -42, 0}, false, {0, 0, 0}},
    {"LeftToeBase", kLeftFoot, {0, -7, 12}, true, {0, 0, 6}},
    {"RHipJoint", kHips, {0, 0, 0}, false, {0, 0, 0}},
    {"RightUpLeg", kRHipJoint, {-9, -5, 0}, false, {0, 0, 0}},
    {"RightLeg", kRightUpLeg, {0, -42, 0}, false, {0, 0, 0}},
    {"RightFoot", kRightLeg, {0, -42, 0}, false, {0, 0, 0}},
    {"RightToeBase", kRightFoot, {0, -7, 12}, true, {0, 0, 6}},
    {"LowerBack", kHips, {0, 0, 0}, false, {0, 0, 0}},
    {"Spine", kLowerBack, {0, 11, 0}, false, {0, 0, 0}},
    {"Spine1", kSpine, {0, 14, 0}, false, {0, 0, 0}},
    {"Neck", kSpine1, {0, 21, 0}, false, {0, 0, 0}},
    {"Neck1", kNeck, {0, 9, 0}, false, {0, 0, 0}},
    {"Head", kNeck1, {0, 8, 0}, true, {0, 15, 0}},
    {"LeftShoulder", kSpine1, {2, 16, 0}, false, {0, 0, 0}},
    {"LeftArm", kLeftShoulder, {16, 4, 0}, false, {0, 0, 0}},
    {"LeftForeArm", kLeftArm, {0, -30, 0}, false, {0, 0, 0}},
    {"LeftHand", kLeftForeArm, {0, -26, 0}, true, {0, -18, 0}},
    {"RightShoulder", kSpine1, {-2, 16, 0}, false, {0, 0, 0}},
    {"RightArm", kRightShoulder, {-16, 4, 0}, false, {0, 0, 0}},
    {"RightForeArm", kRightArm, {0, -30, 0}, false, {0, 0, 0}},
    {"RightHand", kRightForeArm, {0, -26, 0}, true, {0, -18, 0}},
};

inline Eigen::Vector3d Vec(const double v[3]) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// A point under the ankle at the back of the heel, in LeftFoot/RightFoot
// coordinates: not a joint of the file, only used to keep heels above the
// floor.
inline const Eigen::Vector3d kHeel(0, -7, -5);

// Joint of a side: side +1 is the subject's left, -1 the right.
inline int UpLeg(int side) { return side > 0 ? kLeftUpLeg : kRightUpLeg; }
inline int Knee(int side) { return side > 0 ? kLeftLeg : kRightLeg; }
inline int Ankle(int side) { return side > 0 ? kLeftFoot : kRightFoot; }
inline int Toe(int side) { return side > 0 ? kLeftToeBase : kRightToeBase; }

// ---------------------------------------------------------------------------
// Poses. Rotations are the BVH channel values in degrees, R = Rz * Ry * Rx.
// With limbs hanging down (-Y) and the subject facing +Z, +X rotation swings
// a hanging segment backwards, +Z swings it towards the subject's left,
// +Y turns a forward-pointing segment to the left.

struct Euler {
  double z = 0, y = 0, x = 0;
};

struct Pose {
  std::array<Euler, kNumJoints> rot;
  double yaw = 0;   // degrees added to the file's heading (+ = turn left)
  double lift = 0;  // cm above the height that puts the feet on the floor
};

// Styles fill a Pose for cycle position c; `amp` scales amplitudes
// (1 = nominal), `side` picks the arm or leg of one-sided styles.
struct StyleParams {
  double amp = 1;
  double tempo_hz = 1;
  int side = 1;
};

using PoseFn = void (*)(const StyleParams&, double, Pose*);

// Legs of a locomotion style, placed by inverse kinematics so that the
// stance foot never slides: heel strike, foot flat, heel off, toe off, then
// a swing arc to the next footprint. Lengths in cm, angles in degrees,
// fractions of the stance (or swing) phase.
struct Gait {
  double contact;       // cm the pelvis travels over a stance foot; sets
  double min_duty;      // the stance fraction of a cycle, duty =
  double max_duty;      // contact / stride, within [min_duty, max_duty]
  double duty;          // (filled in per motion)
  double strike_pitch;  // toes up at foot strike
  double flat_at;       // the foot is flat from here...
  double heel_off;      // ...to here, then rolls over the ball
  double toeoff_pitch;  // toes down (negative) at toe off
  double clearance;     // extra ankle height in swing
  double clearance_at;  // where in the swing it peaks, (0, 0.5]
  double swing_dorsi;   // extra toes-up pitch mid-swing
  double hover;         // ankle height kept until the foot comes down
  double half_width;    // footprints left/right of the line of travel
  double ahead;         // footprint ahead of the pelvis at mid-stance
  double toe_out;       // footprints turned outwards
  double height;        // root height: height + bob * cos(4 pi (c - bob_at)),
  double bob;           // lowered where needed so stance legs reach the
  double bob_at;        // floor (walk: low in double support; run: high
                        // in flight)
  double sway;          // pelvis side to side over the stance foot
  double surge;         // forward speed swing, cm of lead/lag
};

struct StyleDef {
  const char* name;
  double min_tempo, max_tempo;
  const Gait* gait;  // walk, run: stride in metres, the root travels
  double nominal_stride, min_stride, max_stride;
  PoseFn pose;
  const char* description;
};

constexpr int kNumStyles = 8;
extern const StyleDef kStyles[kNumStyles];

// The style named `name`, or null.
const StyleDef* FindStyle(const std::string& name);
// "walk, run, ...": the style names for messages.
std::string StyleList();

// ---------------------------------------------------------------------------
// Kinematics (synth_body.cc), cm, with the root at the origin.

Eigen::Matrix3d RotY(double deg);

struct FootPoints {
  // Per side (0 left, 1 right): heel, ball, toe tip; relative to the root,
  // world axes.
  Eigen::Vector3d heel[2], ball[2], tip[2];
};

void FeetOf(const Pose& pose, const Eigen::Matrix3d& root_rot,
            FootPoints* feet);
// Smooth minimum of y over the contact points of both feet (cm): within
// 0.6 cm below the true minimum, differentiable everywhere.
double FloorContact(const FootPoints& f);
// Weight of the left foot when anchoring: ~1 when it is clearly the lower
// foot, 0.5 when both are equally low (both down, or both in the air).
double LowerFootWeight(const FootPoints& f);
// How far the touching parts of foot `i` moved from `prev` to `cur`
// (horizontal, cm).
Eigen::Vector3d ContactSlip(const FootPoints& prev, const FootPoints& cur,
                            int i);
// Places the legs of `pose` (pelvis and upper body already set) for cycle
// position c and returns the root in the ground frame (floor y = 0, travel
// along +z).
Eigen::Vector3d PlaceGaitLegs(const Gait& g, double c, double amp,
                              double stride_cm, uint64_t step_seed,
                              Pose* pose);

}  // namespace synth_internal
}  // namespace motiondb

#endif  // MOTIONDB_CORE_SYNTH_SYNTH_INTERNAL_H_
