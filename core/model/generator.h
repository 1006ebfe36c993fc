// A motion as a generator: a periodic network at the motion's own cycle
// (not the slow "clock" frequencies a reconstruction fit may use, which
// wrap around to the start) plus the body's drift, so it can be played on
// past the recorded frames.
//
//   x(t) = rhythm(phase(t)) + drift_mm_per_s * t,   phase_i(t) = f_i t,
//
// t = 0 at source frame 0. ExtendMotion adds a continuity correction: the
// recorded - model offset at the last frame, decaying away from it.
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
  kHold = 1,    // not periodic: the last pose plus drift
};
// "rhythm", "hold".
const char* GeneratorKindName(GeneratorKind kind);

struct GeneratorModel {
  double fps = 0.0;
  int frames = 0;  // source frames the model was fitted on
  int points = 0;
  GeneratorKind kind = GeneratorKind::kRhythm;
  // The periodic network, fitted to the source minus its drift over
  // [0, frames); its frequencies_hz are the generator's. kHold: a network
  // with no oscillators whose constant term is the last pose.
  SegmentModel rhythm;
  Eigen::RowVectorXd drift_mm_per_s;  // 3 * points, the velocity carried on
  // Recorded - model at the last source frame (0 where it has no data),
  // and the time constant of its exponential decay on either side.
  Eigen::RowVectorXd end_offset_mm;
  double offset_decay_s = 0.0;
  double fit_seconds = 0.0;  // wall time of FitGenerator
};

// Fits the generator of `source`. `options` gives the network (basis,
// oscillators, satellites, max_hz); min_hz is raised so every oscillator
// makes at least two cycles over the source. Cuts and auto segmentation are
// ignored. InvalidArgument when the source is too short or has no data.
Status FitGenerator(const Motion& source, const FitOptions& options,
                    GeneratorModel* model);

// Where a player is: the phase of every oscillator (cycles) and the drift
// displacement (3 * points, mm) since t = 0.
struct GeneratorState {
  std::vector<double> phase_cycles;
  Eigen::RowVectorXd drift_mm;
};

// The state at source frame `frame` (any integer, also past the source).
GeneratorState StateAtFrame(const GeneratorModel& model, int frame);

// The periodic part at `phases` (rows x oscillators, cycles), no drift:
// rows x (3 * points).
void EvaluateRhythm(const GeneratorModel& model, const Eigen::MatrixXd& phases,
                    Eigen::MatrixXd* positions);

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

// The source frames reconstructed by its generator, then `seconds` more:
// frames + ExtraFrames(seconds, fps) rows, same points and fps. The
// continuity correction makes the join at the last source frame meet the
// recorded pose. `model` (optional) receives the generator.
Status ExtendMotion(const Motion& source, const FitOptions& options, double seconds,
                    Motion* extended, GeneratorModel* model = nullptr);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_GENERATOR_H_
