#include "core/synth/synth.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace motiondb {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2 * kPi;
constexpr double kDeg = kPi / 180.0;

// ---------------------------------------------------------------------------
// Randomness: SplitMix64, fully specified, so a seed means the same numbers
// with every compiler and standard library.

uint64_t Mix(uint64_t x) {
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

uint64_t HashName(const std::string& s) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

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

const JointDef kJoints[kNumJoints] = {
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

Eigen::Vector3d Vec(const double v[3]) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// A point under the ankle at the back of the heel, in LeftFoot/RightFoot
// coordinates: not a joint of the file, only used to keep heels above the
// floor.
const Eigen::Vector3d kHeel(0, -7, -5);

// Joint of a side: side +1 is the subject's left, -1 the right.
int UpLeg(int side) { return side > 0 ? kLeftUpLeg : kRightUpLeg; }
int Knee(int side) { return side > 0 ? kLeftLeg : kRightLeg; }
int Ankle(int side) { return side > 0 ? kLeftFoot : kRightFoot; }
int Toe(int side) { return side > 0 ? kLeftToeBase : kRightToeBase; }
int Clavicle(int side) { return side > 0 ? kLeftShoulder : kRightShoulder; }
int UpperArm(int side) { return side > 0 ? kLeftArm : kRightArm; }
int ForeArm(int side) { return side > 0 ? kLeftForeArm : kRightForeArm; }
int Wrist(int side) { return side > 0 ? kLeftHand : kRightHand; }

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

// Anatomical helpers; angles in degrees, positive = the named direction.
void SetPelvis(Pose* p, double tilt_forward, double left_up) {
  for (int j : {kLHipJoint, kRHipJoint, kLowerBack}) {
    p->rot[j].x = tilt_forward;
    p->rot[j].z = left_up;
  }
}
void SetHip(Pose* p, int side, double flex, double abduct, double rot_out) {
  Euler& e = p->rot[UpLeg(side)];
  e.x = -flex;
  e.z = side * abduct;
  e.y = side * rot_out;
}
void SetKnee(Pose* p, int side, double flex) { p->rot[Knee(side)].x = flex; }
void SetAnkle(Pose* p, int side, double dorsi, double evert = 0) {
  p->rot[Ankle(side)].x = -dorsi;
  p->rot[Ankle(side)].z = side * evert;
}
void SetToe(Pose* p, int side, double extend) { p->rot[Toe(side)].x = -extend; }
// Moves both feet `left` cm towards the subject's right relative to the
// pelvis, which the foot anchoring turns into a pelvis shift to the left.
void ShiftPelvis(Pose* p, double left) {
  const double deg = std::atan2(left, kLegLength) / kDeg;
  p->rot[kLeftUpLeg].z -= deg;
  p->rot[kRightUpLeg].z -= deg;
}
void SetTrunk(Pose* p, double flex, double lean_left, double turn_left) {
  const int joints[3] = {kLowerBack, kSpine, kSpine1};
  const double share[3] = {0.4, 0.35, 0.25};
  for (int i = 0; i < 3; ++i) {
    p->rot[joints[i]].x += share[i] * flex;
    p->rot[joints[i]].z += -share[i] * lean_left;
    p->rot[joints[i]].y += share[i] * turn_left;
  }
}
void SetHead(Pose* p, double flex, double turn_left, double tilt_left = 0) {
  for (int j : {kNeck, kNeck1, kHead}) {
    p->rot[j].x = flex / 3;
    p->rot[j].y = turn_left / 3;
    p->rot[j].z = -tilt_left / 3;
  }
}
void SetClavicle(Pose* p, int side, double elevate) {
  p->rot[Clavicle(side)].z = side * elevate;
}
// flex: forward raise; abduct: sideways raise; adduct_h: horizontal
// adduction of a raised arm towards the midline.
void SetArm(Pose* p, int side, double flex, double abduct,
            double adduct_h = 0) {
  Euler& e = p->rot[UpperArm(side)];
  e.x = -flex;
  e.z = side * abduct;
  e.y = -side * adduct_h;
}
void SetElbow(Pose* p, int side, double flex, double bend_out = 0) {
  p->rot[ForeArm(side)].x = -flex;
  p->rot[ForeArm(side)].z = side * bend_out;
}
void SetWrist(Pose* p, int side, double flex, double dev_out = 0) {
  p->rot[Wrist(side)].x = -flex;
  p->rot[Wrist(side)].z = side * dev_out;
}

// ---------------------------------------------------------------------------
// Smooth periodic curves of the cycle position c (1 = one cycle).

double Cos(double c, double at) { return std::cos(kTwoPi * (c - at)); }
double Sin(double c, double at) { return std::sin(kTwoPi * (c - at)); }
// 1 at c = at (mod 1), falling smoothly to ~0; larger kappa is narrower.
double Bump(double c, double at, double kappa) {
  return std::exp(kappa * (std::cos(kTwoPi * (c - at)) - 1));
}
struct Key {
  double c, v;
};

// Periodic C1 cubic (Catmull-Rom tangents) through keys sorted by c in
// [0, 1).
double Loop(const Key* k, int n, double c) {
  double u = c - std::floor(c);
  if (u < k[0].c) u += 1.0;
  int i = n - 1;
  for (int j = 0; j + 1 < n; ++j) {
    if (u < k[j + 1].c) {
      i = j;
      break;
    }
  }
  auto at = [&](int j, double* x, double* v) {
    const int m = ((j % n) + n) % n;
    *x = k[m].c + (j - m) / n;
    *v = k[m].v;
  };
  double x0, v0, x1, v1, x2, v2, x3, v3;
  at(i - 1, &x0, &v0);
  at(i, &x1, &v1);
  at(i + 1, &x2, &v2);
  at(i + 2, &x3, &v3);
  const double s01 = (v1 - v0) / (x1 - x0);
  const double s12 = (v2 - v1) / (x2 - x1);
  const double s23 = (v3 - v2) / (x3 - x2);
  const double m1 = 0.5 * (s01 + s12), m2 = 0.5 * (s12 + s23);
  const double h = x2 - x1, s = (u - x1) / h;
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * v1 + (s3 - 2 * s2 + s) * h * m1 +
         (-2 * s3 + 3 * s2) * v2 + (s3 - s2) * h * m2;
}
template <int N>
double Loop(const Key (&keys)[N], double c) {
  return Loop(keys, N, c);
}

// ---------------------------------------------------------------------------
// Styles. Each fills a Pose for cycle position c; `amp` scales amplitudes
// (1 = nominal), `side` picks the arm or leg of one-sided styles.

struct StyleParams {
  double amp = 1;
  double tempo_hz = 1;
  int side = 1;
};

void StandingLegs(Pose* p, double knee, double hip) {
  for (int s : {1, -1}) {
    SetHip(p, s, hip, 3, 0);
    SetKnee(p, s, knee);
    SetAnkle(p, s, knee - hip);  // foot flat on the floor
  }
}

void RestingArm(Pose* p, int side, double c) {
  SetClavicle(p, side, 0);
  SetArm(p, side, 4 + 2 * Sin(c, 0.1), 7);
  SetElbow(p, side, 12);
}

// Walk and run: the legs come from the gait engine (see Gait below); these
// set the pelvis, trunk, head and arms. c = 0 is the left foot strike.
void PoseWalk(const StyleParams& q, double c, Pose* p) {
  const double a = q.amp;
  for (int s : {1, -1}) {
    const double co = s > 0 ? c + 0.5 : c;  // arms swing with the other leg
    SetClavicle(p, s, 1 * Cos(co, 0.9));
    SetArm(p, s, 4 + 17 * a * Cos(co, 0.92), 7);
    SetElbow(p, s, 18 + 8 * a * (1 + Cos(co, 0.92)));
    SetWrist(p, s, 5, 0);
  }
  const double pelvis_turn = -5 * a * Cos(c, 0.0);
  p->yaw = pelvis_turn;
  SetPelvis(p, 1.5 * Cos(2 * c, 0.1), 4 * a * Sin(c, -0.05));
  SetTrunk(p, 4, 2 * Sin(c, -0.05), -1.6 * pelvis_turn);
  SetHead(p, -3, 0.6 * pelvis_turn, -1 * Sin(c, -0.05));
}

void PoseRun(const StyleParams& q, double c, Pose* p) {
  const double a = q.amp;
  for (int s : {1, -1}) {
    const double co = s > 0 ? c + 0.5 : c;
    SetClavicle(p, s, 2 * Cos(co, 0.9));
    SetArm(p, s, 12 + 32 * a * Cos(co, 0.9), 10, 8 * Cos(co, 0.9));
    SetElbow(p, s, 88 + 12 * Cos(co, 0.9));
    SetWrist(p, s, 8, 0);
  }
  const double pelvis_turn = -7 * a * Cos(c, 0.0);
  p->yaw = pelvis_turn;
  SetPelvis(p, 3 + 2 * Cos(2 * c, 0.1), 4 * a * Sin(c, -0.05));
  SetTrunk(p, 11, 1.5 * Sin(c, -0.05), -1.8 * pelvis_turn);
  SetHead(p, -8, 0.8 * pelvis_turn);
}

// Jump: repeated two-footed vertical jumps; flight over c in [kTakeoff,
// kLanding).
constexpr double kTakeoff = 0.37, kLanding = 0.62;
void PoseJump(const StyleParams& q, double c, Pose* p) {
  static const Key kHip[] = {{0.00, 6},  {0.16, 58}, {0.36, 2},  {0.47, 8},
                             {0.58, 20}, {0.68, 50}, {0.80, 14}, {0.90, 7}};
  static const Key kKnee[] = {{0.00, 6},  {0.16, 82}, {0.36, 2},  {0.47, 12},
                              {0.58, 24}, {0.68, 72}, {0.80, 16}, {0.90, 7}};
  static const Key kPlantar[] = {{0.00, 0},   {0.20, 0},   {0.33, -28},
                                 {0.40, -36}, {0.50, -28}, {0.60, -12},
                                 {0.66, 0},   {0.90, 0}};
  static const Key kTrunk[] = {{0.00, 3}, {0.16, 32}, {0.36, 2},
                               {0.50, 3}, {0.68, 24}, {0.82, 6}};
  static const Key kShoulder[] = {{0.00, 6},   {0.16, -35}, {0.38, 140},
                                  {0.48, 150}, {0.60, 100}, {0.72, 22},
                                  {0.86, 6}};
  static const Key kElbow[] = {{0.00, 15}, {0.16, 10}, {0.36, 25},
                               {0.50, 22}, {0.70, 35}, {0.85, 15}};
  const double a = std::min(q.amp, 1.2);
  const double hip = 6 + (Loop(kHip, c) - 6) * a;
  const double knee = 6 + (Loop(kKnee, c) - 6) * a;
  for (int s : {1, -1}) {
    SetHip(p, s, hip, 4, 3);
    SetKnee(p, s, knee);
    SetAnkle(p, s, knee - hip + Loop(kPlantar, c));
    SetToe(p, s, 0);
    SetClavicle(p, s, 6 * std::max(0.0, Loop(kShoulder, c)) / 165);
    SetArm(p, s, Loop(kShoulder, c), 10);
    SetElbow(p, s, Loop(kElbow, c));
  }
  SetTrunk(p, 3 + (Loop(kTrunk, c) - 3) * a, 0, 0);
  SetHead(p, -0.5 * (Loop(kTrunk, c) - 3) * a, 0);
  // Ballistic flight: duration from the tempo, height h = g T^2 / 8.
  const double u = c - std::floor(c);
  if (u > kTakeoff && u < kLanding) {
    const double flight_s = (kLanding - kTakeoff) / q.tempo_hz;
    const double h_cm = 100 * 9.81 * flight_s * flight_s / 8;
    const double s = std::sin(kPi * (u - kTakeoff) / (kLanding - kTakeoff));
    p->lift = std::min(h_cm, 30.0) * s * s;
  }
}

// Wave: standing, one arm raised waving from the elbow; c = 0 the hand is
// in the middle, moving outwards.
void PoseWave(const StyleParams& q, double c, Pose* p) {
  const double a = q.amp;
  const int w = q.side;
  StandingLegs(p, 5, 3);
  SetClavicle(p, w, 8);
  SetArm(p, w, 15, 112 + 4 * a * Sin(c, 0.1));
  SetElbow(p, w, 10, 45 + 28 * a * Sin(c, 0.0));
  SetWrist(p, w, 0, 12 * a * Sin(c, 0.08));
  RestingArm(p, -w, 0.05 * c);
  SetTrunk(p, 2, -3 * w, 4 * w);
  SetHead(p, -2, 6 * w, 0.5 * w * Sin(c, 0.1));
}

// Squat: c = 0 standing, c = 0.5 at the bottom.
void PoseSquat(const StyleParams& q, double c, Pose* p) {
  const double a = std::min(q.amp, 1.15);
  const double d = std::pow(0.5 - 0.5 * Cos(c, 0.0), 1.3);  // 0 .. 1
  const double hip = 5 + 88 * a * d, knee = 5 + 105 * a * d;
  for (int s : {1, -1}) {
    SetHip(p, s, hip, 5 + 3 * d, 3);
    SetKnee(p, s, knee);
    SetAnkle(p, s, knee - hip);
    SetClavicle(p, s, 3 * d);
    SetArm(p, s, 6 + 80 * a * d, 6 + 4 * d, 4 * d);
    SetElbow(p, s, 12 - 6 * d);
  }
  SetTrunk(p, 3 + 32 * a * d, 0, 0);
  SetHead(p, -3 - 22 * d, 0);
}

// Kick: front kicks with one leg; c ~ 0.3 the leg is extended.
void PoseKick(const StyleParams& q, double c, Pose* p) {
  static const Key kHip[] = {{0.00, 6},  {0.12, 22}, {0.22, 75}, {0.30, 86},
                             {0.38, 76}, {0.50, 26}, {0.60, 7},  {0.80, 6}};
  static const Key kKnee[] = {{0.00, 8},  {0.12, 42}, {0.22, 102}, {0.30, 10},
                              {0.38, 96}, {0.50, 42}, {0.60, 10},  {0.80, 8}};
  static const Key kDorsi[] = {{0.00, 2},  {0.12, 10}, {0.22, -8}, {0.30, -28},
                               {0.38, -8}, {0.50, 8},  {0.60, 3},  {0.80, 2}};
  const double a = std::min(q.amp, 1.15);
  const int k = q.side;  // kicking leg
  const double strike = Bump(c, 0.3, 6);
  SetHip(p, k, 6 + (Loop(kHip, c) - 6) * a, 4, 4);
  SetKnee(p, k, Loop(kKnee, c));
  SetAnkle(p, k, Loop(kDorsi, c));
  const double sk = 12 + 8 * strike, sh = 9 + 6 * strike;
  SetHip(p, -k, sh, 4, 8);
  SetKnee(p, -k, sk);
  SetAnkle(p, -k, sk - sh);
  ShiftPelvis(p, -k * (2 + 2 * strike));  // over the standing foot
  for (int s : {1, -1}) {
    const double counter = (s == k ? -18 : 10) * strike;
    SetClavicle(p, s, 4);
    SetArm(p, s, 32 + counter, 16);
    SetElbow(p, s, 105 - 10 * strike);
  }
  SetTrunk(p, 6 - 16 * strike * a, 0, -k * 6 * strike);
  SetHead(p, -4 + 8 * strike, 0);
}

// Punch: a left jab at c ~ 0.15 and a right cross at c ~ 0.65 from a guard.
void PunchArm(Pose* p, int s, double hit, double a) {
  SetClavicle(p, s, 6 - 4 * hit);
  SetArm(p, s, 42 + 44 * hit, 22 - 14 * hit, 14 * hit);
  SetElbow(p, s, 122 - 112 * std::min(1.0, hit * a));
  SetWrist(p, s, 0, 0);
}
void PosePunch(const StyleParams& q, double c, Pose* p) {
  const double a = q.amp;
  const double left = Bump(c, 0.15, 10), right = Bump(c, 0.65, 10);
  PunchArm(p, 1, left, a);
  PunchArm(p, -1, right, a);
  const double turn = (18 * right - 12 * left) * a;
  // A boxing stance: feet apart, knees soft, bouncing twice a cycle.
  const double bounce = 4 * Bump(2 * c, 0.1, 2);
  for (int s : {1, -1}) {
    const double hip = 14 + bounce, knee = 18 + 1.5 * bounce;
    SetHip(p, s, hip, 8, 6);
    SetKnee(p, s, knee);
    SetAnkle(p, s, knee - hip);
  }
  p->yaw = 0.4 * turn;
  SetTrunk(p, 8, 0, 0.6 * turn);
  SetHead(p, -6, -0.8 * turn);
}

// Jumping jack: c = 0 closed (arms down, feet together), c = 0.5 open; a hop
// at each change (c ~ 0.25 and ~ 0.75).
void PoseJumpingJack(const StyleParams& q, double c, Pose* p) {
  const double a = std::min(q.amp, 1.1);
  const double open = 0.5 - 0.5 * Cos(c, 0.0);
  // The feet move apart and together during the hops.
  const double feet = 0.5 - 0.5 * std::tanh(4 * Cos(c, 0.0)) / std::tanh(4.0);
  const double hop = Bump(2 * c, 0.5, 3);
  const double land = Bump(2 * c, 0.0, 4);
  for (int s : {1, -1}) {
    const double hip = 5 + 10 * land, knee = 6 + 20 * land;
    SetHip(p, s, hip, 2 + 17 * a * feet, 4);
    SetKnee(p, s, knee);
    SetAnkle(p, s, knee - hip - 25 * hop, -8 * a * feet);
    SetClavicle(p, s, 14 * open);
    SetArm(p, s, 8, 8 + 150 * a * open);
    SetElbow(p, s, 12 + 14 * open);
    SetWrist(p, s, 0, 10 * open);
  }
  SetTrunk(p, 2, 0, 0);
  SetHead(p, -2 * open, 0);
  p->lift = 9 * a * hop;
}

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

Gait WalkGait() {
  Gait g;
  g.contact = 84;  // duty 0.62 at the nominal 1.35 m stride
  g.min_duty = 0.55;
  g.max_duty = 0.65;
  g.duty = 0;
  g.strike_pitch = 15;
  g.flat_at = 0.12;
  g.heel_off = 0.50;
  g.toeoff_pitch = -55;
  g.clearance = 6;
  g.clearance_at = 0.3;
  g.swing_dorsi = 20;
  g.hover = 2;
  g.half_width = 6;
  g.ahead = -5;
  g.toe_out = 6;
  g.height = 92.8;
  g.bob = -2.3;
  g.bob_at = 0.08;
  g.sway = 2.5;
  g.surge = 1.0;
  return g;
}

Gait RunGait() {
  Gait g;
  g.contact = 88;  // duty 0.35 at the nominal 2.5 m stride
  g.min_duty = 0.26;
  g.max_duty = 0.45;
  g.duty = 0;
  g.strike_pitch = 5;
  g.flat_at = 0.15;
  g.heel_off = 0.45;
  g.toeoff_pitch = -45;
  g.clearance = 20;
  g.clearance_at = 0.4;
  g.swing_dorsi = 20;
  g.hover = 5;
  g.half_width = 4;
  g.ahead = -14;
  g.toe_out = 5;
  g.height = 87;
  g.bob = 1.0;
  g.bob_at = 0.42;
  g.sway = 1.5;
  g.surge = 0.8;
  return g;
}

const Gait kWalkGait = WalkGait();
const Gait kRunGait = RunGait();

struct StyleDef {
  const char* name;
  double min_tempo, max_tempo;
  const Gait* gait;  // walk, run: stride in metres, the root travels
  double nominal_stride, min_stride, max_stride;
  PoseFn pose;
  const char* description;
};

const StyleDef kStyles[] = {
    {"walk", 0.8, 1.2, &kWalkGait, 1.35, 0.5, 1.9, PoseWalk,
     "walking forward, heel strike to toe off, arms swinging opposite"},
    {"run", 1.3, 1.8, &kRunGait, 2.5, 1.2, 3.2, PoseRun,
     "running forward with flight phases, bent arms, forward lean"},
    {"jump", 0.55, 0.8, nullptr, 1.0, 0.5, 1.5, PoseJump,
     "repeated two-footed vertical jumps with crouch and arm swing"},
    {"wave", 1.5, 3.0, nullptr, 1.0, 0.5, 1.5, PoseWave,
     "standing, one arm raised waving from the elbow"},
    {"squat", 0.25, 0.5, nullptr, 1.0, 0.5, 1.5, PoseSquat,
     "repeated deep squats, arms raised forward for balance"},
    {"kick", 0.4, 0.8, nullptr, 1.0, 0.5, 1.5, PoseKick,
     "repeated front kicks with one leg, guard up"},
    {"punch", 0.6, 1.2, nullptr, 1.0, 0.5, 1.5, PosePunch,
     "boxing stance, alternating left jab and right cross"},
    {"jumping_jack", 0.8, 1.3, nullptr, 1.0, 0.5, 1.5, PoseJumpingJack,
     "jumping jacks: arms overhead and feet apart, hops in between"},
};

const StyleDef* FindStyle(const std::string& name) {
  for (const StyleDef& s : kStyles) {
    if (name == s.name) return &s;
  }
  return nullptr;
}

std::string StyleList() {
  std::string out;
  for (const StyleDef& s : kStyles) {
    if (!out.empty()) out += ", ";
    out += s.name;
  }
  return out;
}

// ---------------------------------------------------------------------------
// Forward kinematics (cm) with the root at the origin.

Eigen::Matrix3d Rotation(const Euler& e) {
  return (Eigen::AngleAxisd(e.z * kDeg, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.y * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.x * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

struct FootPoints {
  // Per side (0 left, 1 right): heel, ball, toe tip; relative to the root,
  // world axes.
  Eigen::Vector3d heel[2], ball[2], tip[2];
};

void FeetOf(const Pose& pose, const Eigen::Matrix3d& root_rot,
            FootPoints* feet) {
  std::array<Eigen::Matrix3d, kNumJoints> rot;
  std::array<Eigen::Vector3d, kNumJoints> pos;
  for (int j = 0; j < kNumJoints; ++j) {
    const int parent = kJoints[j].parent;
    if (parent < 0) {
      rot[j] = root_rot;
      pos[j].setZero();
      continue;
    }
    if (j > kRightToeBase) break;  // feet only
    pos[j] = pos[parent] + rot[parent] * Vec(kJoints[j].offset);
    rot[j] = rot[parent] * Rotation(pose.rot[j]);
  }
  for (int i = 0; i < 2; ++i) {
    const int a = i == 0 ? kLeftFoot : kRightFoot;
    const int t = i == 0 ? kLeftToeBase : kRightToeBase;
    feet->heel[i] = pos[a] + rot[a] * kHeel;
    feet->ball[i] = pos[t];
    feet->tip[i] = pos[t] + rot[t] * Vec(kJoints[t].end);
  }
}

// Smooth minimum of y over the contact points of both feet (cm): within
// 0.6 cm below the true minimum, differentiable everywhere.
double FloorContact(const FootPoints& f) {
  constexpr double kSoft = 0.3;
  const double m = std::min({f.heel[0].y(), f.ball[0].y(), f.tip[0].y(),
                             f.heel[1].y(), f.ball[1].y(), f.tip[1].y()});
  double sum = 0;
  for (int i = 0; i < 2; ++i) {
    for (double y : {f.heel[i].y(), f.ball[i].y(), f.tip[i].y()}) {
      sum += std::exp(-(y - m) / kSoft);
    }
  }
  return m - kSoft * std::log(sum);
}

// Weight of the left foot when anchoring: ~1 when it is clearly the lower
// foot, 0.5 when both are equally low (both down, or both in the air).
double LowerFootWeight(const FootPoints& f) {
  constexpr double kSoft = 1.0;  // cm
  double low[2];
  for (int i = 0; i < 2; ++i) {
    low[i] = std::min({f.heel[i].y(), f.ball[i].y(), f.tip[i].y()});
  }
  return 1.0 / (1.0 + std::exp((low[0] - low[1]) / kSoft));
}

// How far the parts of foot `i` that touch the floor moved from `prev` to
// `cur` (horizontal, cm): the heel, ball and toe tip weighted by how close
// each is to the lowest of them, so a foot rolling from heel to toe keeps
// the touching part still.
Eigen::Vector3d ContactSlip(const FootPoints& prev, const FootPoints& cur,
                            int i) {
  constexpr double kSoft = 1.0;  // cm
  const Eigen::Vector3d* now[3] = {&cur.heel[i], &cur.ball[i], &cur.tip[i]};
  const Eigen::Vector3d* before[3] = {&prev.heel[i], &prev.ball[i],
                                      &prev.tip[i]};
  const double m = std::min({cur.heel[i].y(), cur.ball[i].y(), cur.tip[i].y()});
  Eigen::Vector3d slip = Eigen::Vector3d::Zero();
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    const double w = std::exp(-(now[k]->y() - m) / kSoft);
    slip += w * (*now[k] - *before[k]);
    sum += w;
  }
  slip /= sum;
  slip.y() = 0;
  return slip;
}

// ---------------------------------------------------------------------------
// Gait engine: footprints on the floor and inverse kinematics for the legs.
// "Ground frame": the floor at y = 0, the line of travel along +z, x to the
// subject's left; the pelvis is at z = stride * c.

Eigen::Matrix3d RotX(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX())
      .toRotationMatrix();
}
Eigen::Matrix3d RotY(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY())
      .toRotationMatrix();
}

// Euler angles (R = Rz * Ry * Rx) of a rotation matrix.
Euler ToEuler(const Eigen::Matrix3d& r) {
  Euler e;
  e.y = std::asin(std::clamp(-r(2, 0), -1.0, 1.0)) / kDeg;
  e.z = std::atan2(r(1, 0), r(0, 0)) / kDeg;
  e.x = std::atan2(r(2, 1), r(2, 2)) / kDeg;
  return e;
}

double SmoothStep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// min(a, b), rounded off within k of the crossing; C1.
double SoftMin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k / 4;
}

template <typename T>
T Hermite(const T& p0, const T& m0, const T& p1, const T& m1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 +
         (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
}

const double kThigh = -kJoints[kLeftLeg].offset[1];
const double kShin = -kJoints[kLeftFoot].offset[1];
const Eigen::Vector3d kBall = Vec(kJoints[kLeftToeBase].offset);
const double kAnkleHeight = -kJoints[kLeftToeBase].offset[1];

struct FootTarget {
  Eigen::Vector3d ankle;  // ground frame
  double pitch = 0;       // toes up, degrees
  double toe = 0;         // toe extension, degrees
};

// The stance foot at stance fraction u with the footprint's ankle (foot
// flat) at `flat`: it rocks on the heel, then lies flat, then rolls over
// the ball, the touching part never moving.
FootTarget StanceFoot(const Gait& g, int side, double u,
                      const Eigen::Vector3d& flat) {
  double pitch = 0;
  if (u < g.flat_at) {
    pitch = g.strike_pitch * (1 - SmoothStep(u / g.flat_at));
  } else if (u > g.heel_off) {
    const double s = (u - g.heel_off) / (1 - g.heel_off);
    pitch = g.toeoff_pitch * s * s;
  }
  const Eigen::Matrix3d turn = RotY(side * g.toe_out);
  const Eigen::Vector3d& pivot = pitch >= 0 ? kHeel : kBall;
  FootTarget f;
  f.ankle = flat + turn * pivot - turn * RotX(-pitch) * pivot;
  f.pitch = pitch;
  f.toe = pitch < 0 ? -pitch : 0;
  return f;
}

// Footprint k of a leg: the ankle of the flat foot, with a little seeded
// scatter per step.
Eigen::Vector3d Footprint(const Gait& g, int side, double k, double leg_lag,
                          double stride_cm, uint64_t step_seed) {
  Rng rng(step_seed ^ Mix(static_cast<uint64_t>(static_cast<int64_t>(k)) * 2 +
                          (side > 0 ? 1 : 0)));
  const double dx = rng.Uniform(-1.2, 1.2), dz = rng.Uniform(-2.5, 2.5);
  return Eigen::Vector3d(side * g.half_width + dx, kAnkleHeight,
                         stride_cm * (k + g.duty / 2 - leg_lag) + g.ahead + dz);
}

// Foot of leg `side` at its own cycle position c_leg (= c + leg_lag).
// *in_stance is 1 in stance and fades out after toe off and back in before
// the next strike, so the swing leg does not hold the pelvis down.
FootTarget GaitFoot(const Gait& g, int side, double c_leg, double leg_lag,
                    double stride_cm, uint64_t step_seed, double* in_stance) {
  const double k = std::floor(c_leg), u = c_leg - k;
  const Eigen::Vector3d here =
      Footprint(g, side, k, leg_lag, stride_cm, step_seed);
  if (u < g.duty) {
    *in_stance = 1;
    return StanceFoot(g, side, u / g.duty, here);
  }
  // Swing: a C1 curve from toe off to the next foot strike.
  const Eigen::Vector3d next =
      Footprint(g, side, k + 1, leg_lag, stride_cm, step_seed);
  constexpr double kEps = 1e-4;
  const FootTarget off = StanceFoot(g, side, 1, here);
  const FootTarget off0 = StanceFoot(g, side, 1 - kEps, here);
  const FootTarget on = StanceFoot(g, side, 0, next);
  const FootTarget on1 = StanceFoot(g, side, kEps, next);
  const double per_swing = (1 - g.duty) / (g.duty * kEps);
  const double s = (u - g.duty) / (1 - g.duty);
  // The foot arrives over its footprint at 93% of the swing and then comes
  // straight down, so it does not skid in over the floor.
  constexpr double kArrive = 0.93;
  const double sa = std::min(s / kArrive, 1.0);
  FootTarget f;
  f.ankle = Hermite<Eigen::Vector3d>(
      off.ankle, (off.ankle - off0.ankle) * (per_swing * kArrive), on.ankle,
      (on1.ankle - on.ankle) * (per_swing * kArrive), sa);
  f.ankle.y() = Hermite<double>(
      off.ankle.y(), (off.ankle.y() - off0.ankle.y()) * per_swing, on.ankle.y(),
      (on1.ankle.y() - on.ankle.y()) * per_swing, s);
  f.pitch = Hermite<double>(off.pitch, (off.pitch - off0.pitch) * per_swing,
                            on.pitch, (on1.pitch - on.pitch) * per_swing, s);
  // Toes up through the swing so they clear the floor.
  const double lift = std::sin(kPi * s);
  f.pitch += g.swing_dorsi * lift * lift;
  const double p = g.clearance_at, n = 2 / p - 2;
  f.ankle.y() +=
      g.clearance * std::pow(s / p, 2) * std::pow((1 - s) / (1 - p), n) +
      g.hover * SmoothStep(s / 0.3) * (1 - SmoothStep((s - 0.8) / 0.2));
  f.toe = off.toe * (1 - SmoothStep(s / 0.3));
  *in_stance = 1 - SmoothStep(s / 0.25) * (1 - SmoothStep((s - 0.5) / 0.45));
  return f;
}

double LegLength(double knee_deg) {
  return std::sqrt(kThigh * kThigh + kShin * kShin +
                   2 * kThigh * kShin * std::cos(knee_deg * kDeg));
}

// Hip (UpLeg) and knee angles that put the ankle at `t`, given relative to
// the hip joint in the frame of the UpLeg's parent. Near full extension
// the distance is eased (30-degree knee: exact; beyond reach: towards a
// 2-degree knee, never locked) so the knee does not snap straight when a
// swinging foot reaches out; the ankle then falls short along the target's
// direction (by at most 5 mm for the stance legs, which ReachHeight keeps
// within a 12-degree knee).
void LegIk(const Eigen::Vector3d& t, Euler* hip, double* knee) {
  const double soft = LegLength(30), hard = LegLength(2);
  double d = std::max(t.norm(), 0.3 * hard);
  if (d > soft)
    d = soft + (hard - soft) * std::tanh((d - soft) / (hard - soft));
  const Eigen::Vector3d ts = t * (d / std::max(t.norm(), 1e-9));
  const double cos_k =
      (d * d - kThigh * kThigh - kShin * kShin) / (2 * kThigh * kShin);
  const double k = std::acos(std::clamp(cos_k, -1.0, 1.0));
  // The bent leg before the hip rotates: thigh down, shin swung back by k.
  const double u = -kThigh - kShin * std::cos(k), w = -kShin * std::sin(k);
  const double r = std::hypot(ts.x(), ts.y());
  const double abduct = std::atan2(ts.x(), -ts.y());
  double flex = std::atan2(ts.z(), -r) - std::atan2(w, u);
  flex = std::remainder(flex, kTwoPi);
  hip->z = abduct / kDeg;
  hip->y = 0;
  hip->x = flex / kDeg;
  *knee = k / kDeg;
}

// Reach of a leg: the highest root height (ground frame) at which the hip
// at horizontal distance `dh` from an ankle at height `ankle_y` still
// reaches it (knee bent >= 12 degrees); `hip_dy` = hip height - root
// height.
double ReachHeight(double ankle_y, double dh, double hip_dy) {
  const double max_d = LegLength(12);
  return ankle_y - hip_dy + std::sqrt(std::max(max_d * max_d - dh * dh, 1.0));
}

// Places the legs of `pose` (pelvis and upper body already set) for cycle
// position c and returns the root in the ground frame.
Eigen::Vector3d PlaceGaitLegs(const Gait& g, double c, double amp,
                              double stride_cm, uint64_t step_seed,
                              Pose* pose) {
  // Over the left foot at c ~ 0.3; fastest forward in double support.
  Eigen::Vector3d root(
      g.sway * amp * std::cos(kTwoPi * (c - 0.3)), 0,
      stride_cm * c + g.surge * amp * std::sin(4 * kPi * (c - 0.05)));
  const Eigen::Matrix3d yaw = RotY(pose->yaw);
  FootTarget foot[2];
  Eigen::Vector3d hip[2];  // hip joints relative to the root
  Eigen::Matrix3d frame[2];
  double reach[2], weight[2];
  for (int i = 0; i < 2; ++i) {
    const int side = i == 0 ? 1 : -1;
    const double lag = i == 0 ? 0 : 0.5;
    double in_stance = 0;
    foot[i] = GaitFoot(g, side, c + lag, lag, stride_cm, step_seed, &in_stance);
    frame[i] = yaw * Rotation(pose->rot[i == 0 ? kLHipJoint : kRHipJoint]);
    hip[i] = frame[i] * Vec(kJoints[UpLeg(side)].offset);
    const double dh = std::hypot(root.x() + hip[i].x() - foot[i].ankle.x(),
                                 root.z() + hip[i].z() - foot[i].ankle.z());
    reach[i] = ReachHeight(foot[i].ankle.y(), dh, hip[i].y());
    weight[i] = in_stance;
  }
  const double cap = g.height + g.bob * std::cos(4 * kPi * (c - g.bob_at));
  // A leg leaving (or nearing) the floor lets go of the pelvis gradually.
  for (int i = 0; i < 2; ++i) {
    reach[i] =
        weight[i] * reach[i] + (1 - weight[i]) * std::max(reach[i], cap + 6);
  }
  root.y() = SoftMin(cap, SoftMin(reach[0], reach[1], 4.0), 1.5);
  for (int i = 0; i < 2; ++i) {
    const int side = i == 0 ? 1 : -1;
    Euler& h = pose->rot[UpLeg(side)];
    double knee = 0;
    LegIk(frame[i].transpose() * (foot[i].ankle - root - hip[i]), &h, &knee);
    pose->rot[Knee(side)] = Euler();
    pose->rot[Knee(side)].x = knee;
    const Eigen::Matrix3d shin = frame[i] * Rotation(h) * RotX(knee);
    const Eigen::Matrix3d want = RotY(side * g.toe_out) * RotX(-foot[i].pitch);
    pose->rot[Ankle(side)] = ToEuler(shin.transpose() * want);
    pose->rot[Toe(side)] = Euler();
    pose->rot[Toe(side)].x = -foot[i].toe;
  }
  return root;
}

// ---------------------------------------------------------------------------
// Smooth noise: a few slow sinusoids per channel.

struct Wobble {
  double amp[3], freq[3], phase[3];
  void Init(Rng* rng, double total_deg) {
    double w[3], sum = 0;
    for (int i = 0; i < 3; ++i) {
      w[i] = rng->Uniform(0.3, 1.0);
      sum += w[i];
      freq[i] = rng->Uniform(0.12, 0.9);
      phase[i] = rng->Uniform(0, kTwoPi);
    }
    for (int i = 0; i < 3; ++i) amp[i] = total_deg * w[i] / sum;
  }
  double At(double t) const {
    double v = 0;
    for (int i = 0; i < 3; ++i)
      v += amp[i] * std::sin(kTwoPi * freq[i] * t + phase[i]);
    return v;
  }
};

// ---------------------------------------------------------------------------
// BVH text.

void AppendNumber(double v, std::string* out) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.4f", v);
  if (std::string_view(buf) == "-0.0000") {
    out->append("0.0000");
  } else {
    out->append(buf);
  }
}

void AppendJoint(int j, int depth, std::string* out) {
  const std::string indent(depth, '\t');
  const JointDef& d = kJoints[j];
  out->append(indent).append(d.parent < 0 ? "ROOT " : "JOINT ").append(d.name);
  out->append("\n").append(indent).append("{\n");
  out->append(indent).append("\tOFFSET ");
  for (int i = 0; i < 3; ++i) {
    if (i) out->push_back(' ');
    AppendNumber(d.offset[i], out);
  }
  out->append("\n").append(indent);
  out->append(d.parent < 0 ? "\tCHANNELS 6 Xposition Yposition Zposition "
                             "Zrotation Yrotation Xrotation\n"
                           : "\tCHANNELS 3 Zrotation Yrotation Xrotation\n");
  for (int c = j + 1; c < kNumJoints; ++c) {
    if (kJoints[c].parent == j) AppendJoint(c, depth + 1, out);
  }
  if (d.end_site) {
    out->append(indent).append("\tEnd Site\n");
    out->append(indent).append("\t{\n");
    out->append(indent).append("\t\tOFFSET ");
    for (int i = 0; i < 3; ++i) {
      if (i) out->push_back(' ');
      AppendNumber(d.end[i], out);
    }
    out->append("\n").append(indent).append("\t}\n");
  }
  out->append(indent).append("}\n");
}

bool Finite(double v) { return std::isfinite(v); }

constexpr long kMaxFrames = 1000000;  // ~0.6 GB of text

Status CheckStride(const StyleDef& def, double stride) {
  if (!Finite(stride) || stride < def.min_stride || stride > def.max_stride) {
    char buf[160];
    std::snprintf(buf, sizeof(buf),
                  "synth: stride %g out of range [%g, %g] for style \"%s\"",
                  stride, def.min_stride, def.max_stride, def.name);
    return Status::InvalidArgument(buf);
  }
  return Status::OK();
}

Status CheckFps(double fps) {
  if (!Finite(fps) || fps < 1 || fps > 1000) {
    return Status::InvalidArgument("synth: fps " + std::to_string(fps) +
                                   " out of range [1, 1000]");
  }
  return Status::OK();
}

}  // namespace

const std::vector<std::string>& SynthStyles() {
  static const std::vector<std::string>* names = [] {
    auto* v = new std::vector<std::string>();
    for (const StyleDef& s : kStyles) v->push_back(s.name);
    return v;
  }();
  return *names;
}

Status GetSynthStyleInfo(const std::string& style, SynthStyleInfo* info) {
  const StyleDef* def = FindStyle(style);
  if (def == nullptr) {
    return Status::InvalidArgument("synth: unknown style \"" + style +
                                   "\" (styles: " + StyleList() + ")");
  }
  if (info == nullptr) return Status::InvalidArgument("synth: info is null");
  info->name = def->name;
  info->min_tempo_hz = def->min_tempo;
  info->max_tempo_hz = def->max_tempo;
  info->stride_is_metres = def->gait != nullptr;
  info->nominal_stride = def->nominal_stride;
  info->min_stride = def->min_stride;
  info->max_stride = def->max_stride;
  info->description = def->description;
  return Status::OK();
}

Status GenerateSynthBvh(const std::string& style, double tempo_hz,
                        double stride, double seconds, double fps,
                        uint64_t seed, std::string* bvh_text) {
  if (bvh_text == nullptr) {
    return Status::InvalidArgument("synth: bvh_text is null");
  }
  const StyleDef* def = FindStyle(style);
  if (def == nullptr) {
    return Status::InvalidArgument("synth: unknown style \"" + style +
                                   "\" (styles: " + StyleList() + ")");
  }
  if (!Finite(tempo_hz) || tempo_hz <= 0 || tempo_hz > 10) {
    return Status::InvalidArgument("synth: tempo_hz " +
                                   std::to_string(tempo_hz) +
                                   " out of range (0, 10]");
  }
  MOTIONDB_RETURN_IF_ERROR(CheckStride(*def, stride));
  MOTIONDB_RETURN_IF_ERROR(CheckFps(fps));
  if (!Finite(seconds) || seconds <= 0 || seconds > 3600) {
    return Status::InvalidArgument("synth: seconds " + std::to_string(seconds) +
                                   " out of range (0, 3600]");
  }
  const long frames = std::lround(seconds * fps);
  if (frames < 2 || frames > kMaxFrames) {
    return Status::InvalidArgument(
        "synth: " + std::to_string(seconds) + " s at " + std::to_string(fps) +
        " fps is " + std::to_string(frames) + " frames, outside [2, " +
        std::to_string(kMaxFrames) + "]");
  }

  // Every random draw, in a fixed order.
  Rng rng(seed ^ HashName(style));
  const double phase0 = rng.Uniform();
  const double heading = rng.Uniform(-180, 180);
  const double start_x = rng.Uniform(-100, 100);
  const double start_z = rng.Uniform(-100, 100);
  const int side = rng.Uniform() < 0.5 ? 1 : -1;
  const double drift_cycles = rng.Uniform(0.005, 0.02);
  const double drift_hz = rng.Uniform(0.05, 0.2);
  const double drift_phase = rng.Uniform(0, kTwoPi);
  const double env_hz = rng.Uniform(0.05, 0.25);
  const double env_phase = rng.Uniform(0, kTwoPi);
  std::array<std::array<Wobble, 3>, kNumJoints> noise;
  for (int j = 0; j < kNumJoints; ++j) {
    for (int axis = 0; axis < 3; ++axis) {
      const bool leg = (j >= kLeftUpLeg && j <= kLeftToeBase) ||
                       (j >= kRightUpLeg && j <= kRightToeBase);
      noise[j][axis].Init(&rng, j == kHips ? 1.5 : leg ? 0.6 : 1.0);
    }
  }

  const uint64_t step_seed = rng.Next();

  StyleParams params;
  params.tempo_hz = tempo_hz;
  params.side = side;
  params.amp = def->gait ? stride / def->nominal_stride : stride;
  params.amp = std::clamp(params.amp, 0.5, 1.5);
  const double base_amp = params.amp;
  Gait gait = def->gait ? *def->gait : Gait();
  if (def->gait) {
    gait.duty =
        std::clamp(gait.contact / (stride * 100), gait.min_duty, gait.max_duty);
  }

  std::string& out = *bvh_text;
  out.clear();
  out.reserve(2048 + static_cast<size_t>(frames) * (3 * kNumJoints + 3) * 9);
  out.append("HIERARCHY\n");
  AppendJoint(kHips, 0, &out);
  out.append("MOTION\nFrames: ").append(std::to_string(frames)).append("\n");
  char buf[64];
  std::snprintf(buf, sizeof(buf), "Frame Time: %.8f\n", 1.0 / fps);
  out.append(buf);

  const Eigen::Vector3d start(start_x, 0, start_z);
  const Eigen::Matrix3d heading_rot = RotY(heading);
  Eigen::Vector3d root = start;
  FootPoints prev;
  for (long f = 0; f < frames; ++f) {
    const double t = f / fps;
    const double c =
        tempo_hz * t + phase0 +
        drift_cycles * std::sin(kTwoPi * drift_hz * t + drift_phase);
    params.amp =
        base_amp * (1 + 0.04 * std::sin(kTwoPi * env_hz * t + env_phase));
    Pose pose;
    def->pose(params, c, &pose);
    for (int j = 1; j < kNumJoints; ++j) {
      // Gait legs come from inverse kinematics below.
      if (def->gait && ((j >= kLeftUpLeg && j <= kLeftToeBase) ||
                        (j >= kRightUpLeg && j <= kRightToeBase))) {
        continue;
      }
      pose.rot[j].z += noise[j][0].At(t);
      pose.rot[j].y += noise[j][1].At(t);
      pose.rot[j].x += noise[j][2].At(t);
    }
    pose.yaw += noise[kHips][1].At(t);
    const double yaw = heading + pose.yaw;
    if (def->gait) {
      const Eigen::Vector3d ground =
          PlaceGaitLegs(gait, c, params.amp, stride * 100, step_seed, &pose);
      root = start + heading_rot * ground;
    } else {
      FootPoints feet;
      FeetOf(pose, RotY(yaw), &feet);
      root.y() = -FloorContact(feet) + pose.lift;
      if (f > 0) {
        const double wl = LowerFootWeight(feet);
        root -= wl * ContactSlip(prev, feet, 0) +
                (1 - wl) * ContactSlip(prev, feet, 1);
      }
      prev = feet;
    }

    AppendNumber(root.x(), &out);
    out.push_back(' ');
    AppendNumber(root.y(), &out);
    out.push_back(' ');
    AppendNumber(root.z(), &out);
    out.append(" 0.0000 ");
    AppendNumber(yaw, &out);
    out.append(" 0.0000");
    for (int j = 1; j < kNumJoints; ++j) {
      out.push_back(' ');
      AppendNumber(pose.rot[j].z, &out);
      out.push_back(' ');
      AppendNumber(pose.rot[j].y, &out);
      out.push_back(' ');
      AppendNumber(pose.rot[j].x, &out);
    }
    out.push_back('\n');
  }
  return Status::OK();
}

namespace {

Status WriteFileAtomically(const std::string& path, const std::string& data) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    if (!file) return Status::IOError("synth: cannot create " + tmp);
    file.write(data.data(), static_cast<std::streamsize>(data.size()));
    file.close();
    if (!file) return Status::IOError("synth: cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Status::IOError("synth: cannot rename " + tmp + " to " + path);
  }
  return Status::OK();
}

Status MakeDirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir, ec)) {
    return Status::IOError("synth: cannot create directory " + dir + ": " +
                           ec.message());
  }
  return Status::OK();
}

double Round4(double v) { return std::round(v * 1e4) / 1e4; }

}  // namespace

Status WriteSynthCorpus(const SynthOptions& options,
                        std::vector<SynthFile>* files) {
  if (files != nullptr) files->clear();
  if (options.out_dir.empty()) {
    return Status::InvalidArgument("synth: out_dir is empty");
  }
  if (options.count < 1 || options.count > 1000000) {
    return Status::InvalidArgument("synth: count " +
                                   std::to_string(options.count) +
                                   " out of range [1, 1000000]");
  }
  MOTIONDB_RETURN_IF_ERROR(CheckFps(options.fps));
  if (!Finite(options.min_seconds) || !Finite(options.max_seconds) ||
      options.min_seconds <= 0 || options.max_seconds < options.min_seconds ||
      options.max_seconds > 3600) {
    return Status::InvalidArgument(
        "synth: need 0 < min_seconds <= max_seconds <= 3600, got " +
        std::to_string(options.min_seconds) + " and " +
        std::to_string(options.max_seconds));
  }
  if (std::lround(options.min_seconds * options.fps) < 2) {
    return Status::InvalidArgument(
        "synth: min_seconds gives fewer than 2 frames");
  }
  std::vector<const StyleDef*> styles;
  for (const std::string& name :
       options.styles.empty() ? SynthStyles() : options.styles) {
    const StyleDef* def = FindStyle(name);
    if (def == nullptr) {
      return Status::InvalidArgument("synth: unknown style \"" + name +
                                     "\" (styles: " + StyleList() + ")");
    }
    styles.push_back(def);
  }

  namespace fs = std::filesystem;
  const fs::path root(options.out_dir);
  MOTIONDB_RETURN_IF_ERROR(MakeDirs(root.string()));

  std::string labels = "file,name,style,tempo_hz,stride,frames\n";
  std::vector<int> per_style(std::size(kStyles), 0);
  std::string text;
  for (int i = 0; i < options.count; ++i) {
    const StyleDef& def = *styles[i % styles.size()];
    const int style_index = static_cast<int>(&def - kStyles);
    const int n = per_style[style_index]++;
    const uint64_t file_seed =
        Mix(options.seed ^ Mix(static_cast<uint64_t>(i) + 1));
    Rng rng(file_seed);
    SynthFile file;
    file.style = def.name;
    file.tempo_hz = Round4(rng.Uniform(def.min_tempo, def.max_tempo));
    file.stride = Round4(def.nominal_stride * rng.Uniform(0.8, 1.2));
    const double seconds =
        rng.Uniform(options.min_seconds, options.max_seconds);
    file.frames =
        static_cast<int>(std::max(2L, std::lround(seconds * options.fps)));
    char name[64];
    std::snprintf(name, sizeof(name), "synth_%s_%03d", def.name, n);
    file.name = name;
    const fs::path dir = root / def.name;
    const fs::path path = dir / (file.name + ".bvh");
    file.path = path.string();

    MOTIONDB_RETURN_IF_ERROR(MakeDirs(dir.string()));
    MOTIONDB_RETURN_IF_ERROR(GenerateSynthBvh(
        def.name, file.tempo_hz, file.stride, file.frames / options.fps,
        options.fps, file_seed, &text));
    MOTIONDB_RETURN_IF_ERROR(WriteFileAtomically(file.path, text));

    char row[256];
    std::snprintf(row, sizeof(row), "%s/%s.bvh,%s,%s,%.4f,%.4f,%d\n", def.name,
                  file.name.c_str(), file.name.c_str(), def.name, file.tempo_hz,
                  file.stride, file.frames);
    labels.append(row);
    if (files != nullptr) files->push_back(std::move(file));
  }
  MOTIONDB_RETURN_IF_ERROR(
      WriteFileAtomically((root / "labels.csv").string(), labels));

  std::string readme =
      "Synthetic motion capture data -- not recorded from people.\n\n"
      "Generated by motiondb synth (MotionDB core/synth/synth.cc, "
      "WriteSynthCorpus) with\n";
  char line[256];
  std::snprintf(line, sizeof(line),
                "  seed %llu, count %d, fps %g, duration %g-%g s, styles: ",
                static_cast<unsigned long long>(options.seed), options.count,
                options.fps, options.min_seconds, options.max_seconds);
  readme += line;
  for (size_t s = 0; s < styles.size(); ++s) {
    readme += (s ? ", " : "") + std::string(styles[s]->name);
  }
  readme += ".\nThe same options give byte-identical files:\n";
  std::snprintf(line, sizeof(line),
                "  motiondb synth --out DIR --count %d --seed %llu --fps %g "
                "--min-seconds %g --max-seconds %g",
                options.count, static_cast<unsigned long long>(options.seed),
                options.fps, options.min_seconds, options.max_seconds);
  readme += line;
  if (!options.styles.empty()) {
    readme += " --styles ";
    for (size_t s = 0; s < styles.size(); ++s) {
      readme += (s ? "," : "") + std::string(styles[s]->name);
    }
  }
  readme +=
      "\n\n"
      "<style>/synth_<style>_NNN.bvh: BVH, CMU cgspeed joint names, Y up,\n"
      "centimetres, floor at y = 0, one simple ~174 cm humanoid.\n"
      "labels.csv: file,name,style,tempo_hz,stride,frames per file.\n"
      "  tempo_hz: cycles per second of the movement (walk/run: gait\n"
      "  cycles, i.e. two steps).\n"
      "  stride: walk/run metres per gait cycle; other styles a\n"
      "  dimensionless amplitude scale (1 = nominal).\n\nStyles:\n";
  for (const StyleDef* s : styles) {
    std::snprintf(line, sizeof(line), "  %-13s %.2f-%.2f Hz  %s\n", s->name,
                  s->min_tempo, s->max_tempo, s->description);
    if (readme.find(line) == std::string::npos) readme += line;
  }
  return WriteFileAtomically((root / "README.txt").string(), readme);
}

}  // namespace motiondb
