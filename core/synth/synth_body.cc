// Kinematics of the synthetic skeleton: forward kinematics of the feet, the
// floor contact used to anchor non-gait styles, and the gait engine that
// places walking and running legs by inverse kinematics.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "core/synth/synth_internal.h"

namespace motiondb {
namespace synth_internal {
namespace {

Eigen::Matrix3d Rotation(const Euler& e) {
  return (Eigen::AngleAxisd(e.z * kDeg, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.y * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.x * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// ---------------------------------------------------------------------------
// Gait engine: footprints on the floor and inverse kinematics for the legs.
// "Ground frame": the floor at y = 0, the line of travel along +z, x to the
// subject's left; the pelvis is at z = stride * c.

Eigen::Matrix3d RotX(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX())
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

}  // namespace

Eigen::Matrix3d RotY(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY())
      .toRotationMatrix();
}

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

double LowerFootWeight(const FootPoints& f) {
  constexpr double kSoft = 1.0;  // cm
  double low[2];
  for (int i = 0; i < 2; ++i) {
    low[i] = std::min({f.heel[i].y(), f.ball[i].y(), f.tip[i].y()});
  }
  return 1.0 / (1.0 + std::exp((low[0] - low[1]) / kSoft));
}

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

}  // namespace synth_internal
}  // namespace motiondb
