// A motion as a generator: a periodic network at the motion's own cycle
// (not the slow "clock" frequencies a reconstruction fit may use, which
// wrap around to the start) plus the body's drift, so it can be played on
// past the recorded frames.
//
//   x(t) = rhythm(phase(t)) + drift_origin_mm + drift_mm_per_s * t,
//   phase_i(t) = f_i t,
//
// t = 0 at source frame 0. ExtendMotion adds a continuity correction (the
// recorded - model offset at the last frame, decaying away from it) and
// blends the continuation with an extrapolation of the body (root and pose).
#ifndef MOTIONDB_CORE_MODEL_GENERATOR_H_
#define MOTIONDB_CORE_MODEL_GENERATOR_H_

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/base/motion.h"
#include "core/base/status.h"
#include "core/model/fit.h"

namespace motiondb {

// Limits per call, shared by extend and generate (server and CLI check them).
constexpr double kMaxGenerateSeconds = 600.0;
constexpr int kMaxGenerateFrames = 200000;

// How the generator continues the motion past the source.
enum class GeneratorKind : int {
  kRhythm = 0,  // the periodic network plus drift
  kHold = 1,    // too short for two cycles: the last pose, standing still
};
// "rhythm", "hold".
const char* GeneratorKindName(GeneratorKind kind);

struct GeneratorModel {
  double fps = 0.0;
  int frames = 0;  // source frames the model was fitted on
  int points = 0;
  GeneratorKind kind = GeneratorKind::kRhythm;
  // The periodic network, fitted over [0, frames) to the source minus the
  // body's path (its centroid averaged over a cycle), so the body bob stays
  // in it and the walk does not; its frequencies_hz are the generator's.
  // kHold: no oscillators, the constant term the last pose minus the path.
  SegmentModel rhythm;
  Eigen::MatrixXd path_mm;            // frames x 3: the body's path over the source
  Eigen::RowVectorXd drift_mm_per_s;  // 3 * points: the path's velocity at the end
  // 3 * points: the drift position at t = 0, so that drift_origin_mm +
  // drift_mm_per_s * t meets the path at the last source frame.
  Eigen::RowVectorXd drift_origin_mm;

  // The continuation past the last frame (ExtendMotion) blends the rhythm
  // with a body extrapolation: the root (the trunk's centroid, else every
  // point's) glides on at its horizontal end velocity, which decays, and
  // its height relaxes towards its mean; the pose relative to the root
  // moves on at its end velocity for a moment and relaxes towards the
  // source's mean relative pose. The blend is chosen by a backtest on the
  // source's last part.
  Eigen::RowVectorXd end_pose_mm;  // the last source pose (model where NaN)
  Eigen::RowVector3d end_root_mm = Eigen::RowVector3d::Zero();
  Eigen::RowVector3d root_velocity_mm_per_s = Eigen::RowVector3d::Zero();  // horizontal
  Eigen::RowVector3d up = Eigen::RowVector3d::UnitY();  // the body's up (unit)
  double mean_root_height_mm = 0.0;  // of the root along `up` over the source
  // 3 * points: the pose minus the root, its velocity over the last frames
  // and its mean over the source (the end pose's where a coordinate has none).
  Eigen::RowVectorXd relative_velocity_mm_per_s;
  Eigen::RowVectorXd mean_relative_mm;
  // Recorded - model at the last source frame (0 where it has no data),
  // decaying exponentially with offset_decay_s on either side of it.
  Eigen::RowVectorXd end_offset_mm;
  double offset_decay_s = 0.0;
  double rhythm_weight = 1.0;     // 1: rhythm only, 0: body extrapolation only
  double backtest_mpjpe_mm = 0.0;  // of the chosen blend on the held-out part
  double fit_seconds = 0.0;        // wall time of FitGenerator
};

// Fits the generator of `source`. `options` gives the network (basis,
// satellites, max_hz); the rhythm has one oscillator (a second at an
// unrelated frequency makes a torus the clip never goes round, which fits
// anything and continues nothing), and min_hz is raised so it makes at
// least two cycles over the source. Cuts and auto segmentation are ignored.
// A source too short for that gets kHold. InvalidArgument when the source
// has fewer than 16 frames or no data.
Status FitGenerator(const Motion& source, const FitOptions& options,
                    GeneratorModel* model);

// Where a player is: the phase of every oscillator (cycles) and the drift
// position (3 * points, mm) added to the rhythm.
struct GeneratorState {
  std::vector<double> phase_cycles;
  Eigen::RowVectorXd drift_mm;
};

// The state at source frame `frame` (any integer, also past the source).
GeneratorState StateAtFrame(const GeneratorModel& model, int frame);

// The periodic part at `phases` (rows x oscillators, cycles), no drift:
// rows x (3 * points). `time_rate` (rows; null: 1) is how fast the
// network's time runs at each row (the tempo): nonlinear centers then
// oscillate at rate x their frequency on the orbit of the z that the
// z <-> omega map gives that frequency (eq. 10-11), so a faster tempo also
// changes the orbit's shape; harmonic orbits do not depend on it.
void EvaluateRhythm(const GeneratorModel& model, const Eigen::MatrixXd& phases,
                    Eigen::MatrixXd* positions, const Eigen::VectorXd* time_rate = nullptr);

// Plays `frames` frames from *state at `tempo` (frequencies and drift speed
// times tempo), advancing *state past them. positions: frames x (3 * points).
// InvalidArgument when tempo is not positive and finite, frames is outside
// [0, kMaxGenerateFrames] or the state does not fit the model.
Status PlayGenerator(const GeneratorModel& model, double tempo, int frames,
                     GeneratorState* state, Eigen::MatrixXd* positions);

// Frames `seconds` add at `fps`: round(seconds * fps).
int ExtraFrames(double seconds, double fps);

// InvalidArgument naming `field` unless seconds is finite, > 0, at most
// kMaxGenerateSeconds and adds at most kMaxGenerateFrames frames at fps.
Status CheckGenerateSeconds(std::string_view field, double seconds, double fps);

// The source frames reconstructed by its generator (rhythm + path), then
// `seconds` more (the continuation above): frames + ExtraFrames(seconds,
// fps) rows, same points and fps. The join at the last source frame meets
// the recorded pose. `model` (optional) receives the generator.
Status ExtendMotion(const Motion& source, const FitOptions& options, double seconds,
                    Motion* extended, GeneratorModel* model = nullptr);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_GENERATOR_H_
