// Generating new motion from generator networks (core/model/generator.h):
// one motion retimed and looped to any length, or several played one after
// another, each switch driven by the switching module (core/model/
// switching.h) so the blend weights change continuously.
//
// A switch from A to B over W frames centred on their boundary blends
//   x = (1 - u) x_A + u x_B,   u = smoothstep of the module's z between its
// two rest points, with the module's time scaled so the switch takes W
// frames. Each network's phases integrate its own frequencies x tempo
// (optionally both glide from A's cadence to B's); B enters at the phase
// whose poses over the switch are nearest A's, and its body continues from
// where A's is on the horizontal axes (the vertical axis is the one along
// which the body is tallest). The body's drift is the weighted sum of the
// parts' drift velocities, integrated, on the horizontal axes only.
#ifndef MOTIONDB_CORE_MODEL_SEQUENCE_H_
#define MOTIONDB_CORE_MODEL_SEQUENCE_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/base/motion.h"
#include "core/base/status.h"
#include "core/model/generator.h"

namespace motiondb {

// The generator network generate fits: one oscillator, so the network is
// periodic and every phase of it is trained on every recorded cycle (with
// two at unrelated frequencies, playing on reaches untrained parts of the
// torus).
FitOptions GenerateFitOptions();

// Limits of a generate call (besides kMaxGenerateSeconds/Frames).
constexpr int kMaxSequenceParts = 16;
constexpr double kMaxTempo = 4.0;
constexpr double kDefaultTransitionSeconds = 1.0;
constexpr double kMaxTransitionSeconds = 10.0;

// The numbers of a generate request; unset ones take their defaults
// (tempo 1, seconds = recorded duration / tempo, transition 1 s).
struct GenerateSettings {
  std::optional<double> tempo;
  std::optional<double> seconds;
  std::optional<double> transition_s;
};

// The names errors give the three numbers (flags or request fields).
struct GenerateFieldNames {
  std::string tempo = "tempo";
  std::string seconds = "seconds";
  std::string transition = "transition_s";
};

// InvalidArgument naming the field unless tempo is in (0, kMaxTempo],
// seconds in (0, kMaxGenerateSeconds] and transition in
// (0, kMaxTransitionSeconds] (each when set).
Status ValidateGenerateSettings(const GenerateSettings& settings,
                                const GenerateFieldNames& names);

// How the weight moves from one part to the next over a switch.
enum class TransitionKind {
  kSwitching,   // the switching module (the product's behaviour)
  kLinearFade,  // a linear ramp (a baseline)
  kHardCut,     // a step at the boundary (a baseline)
};

struct SequenceOptions {
  double tempo = 1.0;
  double transition_s = kDefaultTransitionSeconds;
  TransitionKind transition = TransitionKind::kSwitching;
  bool align_phase = true;  // B enters at the phase nearest A's poses
  bool carry_root = true;   // B's body continues from A's (horizontally)
  // Over a switch both parts' cycle rates glide from A's cadence to B's
  // (their phases stay locked). Off (the default): each plays at its own
  // rate, which measured lower peak accelerations (bench/README.md).
  bool glide_cadence = false;
};

struct SequencePart {
  const GeneratorModel* model = nullptr;
  int frames = 0;  // output frames this part owns
};

// Where a part lies in the output: it owns [first_frame, end_frame); the
// switch into the next part spans [switch_start, switch_end)
// (switch_start == switch_end == end_frame for the last part).
struct PartSpan {
  int first_frame = 0;
  int end_frame = 0;
  int switch_start = 0;
  int switch_end = 0;
};

// Plays the parts in order at the first model's fps: frames = sum of the
// parts' frames, x (3 * points) mm. Every model must have the same points
// (SelectPoints). InvalidArgument when tempo is outside (0, kMaxTempo], the
// total is over kMaxGenerateFrames, or a part is shorter than a switch.
Status PlaySequence(const std::vector<SequencePart>& parts,
                    const SequenceOptions& options, Eigen::MatrixXd* positions,
                    std::vector<PartSpan>* spans);

// Splits `total` frames among parts in proportion to `durations` (> 0),
// each getting at least one; the shares sum to `total`.
std::vector<int> ShareFrames(int total, const std::vector<double>& durations);

// The next part's weight at each of `frames` frames of a switch: in (0, 1),
// non-decreasing (kHardCut: 0 then 1 from the middle frame).
Status SwitchWeights(TransitionKind kind, int frames, std::vector<double>* weights);

// Points are matched by name: the names every set holds, in the first
// set's order.
std::vector<std::string> SharedPointNames(
    const std::vector<std::vector<std::string>>& sets);

// `motion` restricted to `names` (each must be one of its points), in
// that order. InvalidArgument naming a missing point.
Status SelectPoints(const Motion& motion, const std::vector<std::string>& names,
                    Motion* out);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_SEQUENCE_H_
