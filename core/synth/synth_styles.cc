// The built-in styles: anatomical pose setters, periodic curves, one pose
// function per style, the two gaits and the style table.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/synth/synth.h"
#include "core/synth/synth_internal.h"

namespace motiondb {
namespace synth_internal {
namespace {

int Clavicle(int side) { return side > 0 ? kLeftShoulder : kRightShoulder; }
int UpperArm(int side) { return side > 0 ? kLeftArm : kRightArm; }
int ForeArm(int side) { return side > 0 ? kLeftForeArm : kRightForeArm; }
int Wrist(int side) { return side > 0 ? kLeftHand : kRightHand; }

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
// Styles: each fills a Pose for cycle position c (see StyleParams).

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

}  // namespace

const StyleDef kStyles[kNumStyles] = {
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

}  // namespace synth_internal

using synth_internal::FindStyle;
using synth_internal::kStyles;
using synth_internal::StyleDef;
using synth_internal::StyleList;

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

}  // namespace motiondb
