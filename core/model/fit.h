// The centralized network of Vakulenko et al. (Sensors 2017): n oscillator
// centers q_i(t) drive N satellites Phi_j(q); every coordinate is
// x_k(t) = W_k0 + sum_j W_kj Phi_j(q(t)). Frequencies come from a search
// minimising the paper's relative error (eq. 26), W from least squares.
#ifndef MOTIONDB_CORE_MODEL_FIT_H_
#define MOTIONDB_CORE_MODEL_FIT_H_

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/model/change_points.h"
#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

enum class BasisKind : int {
  kTorus = 0,       // periodic bumps on each oscillator phase, product grid
  kPaperRbf = 1,    // paper basis B: Gaussian RBF on q = sin(w t), grid
  kHarmonic = 2,    // paper basis A: cos(b j q_i)
  kPolynomial = 3,  // paper basis C: monomials of q
};
// "torus", "paper", "harmonic", "polynomial".
const char* BasisKindName(BasisKind kind);
bool ParseBasisKind(std::string_view name, BasisKind* kind);

// How the centers oscillate. kHarmonic: q'' + w^2 q = 0, whose state at
// phase theta is (sin theta, cos theta). kPendulum: the nonlinear center
// q'' + z sin q = 0, q(0) = 0, q'(0) = p0 of eq. 9-10; each center's z
// follows from its frequency (ControlForFrequency), so the frequency stays
// the model's parameter and the orbit's shape changes with it.
enum class CenterKind : int { kHarmonic = 0, kPendulum = 1 };
// "harmonic", "nonlinear".
const char* CenterKindName(CenterKind kind);
bool ParseCenterKind(std::string_view name, CenterKind* kind);

// Everything needed to evaluate a segment's satellites from stored numbers.
struct BasisSpec {
  BasisKind kind = BasisKind::kTorus;
  int oscillators = 2;
  int per_axis = 10;       // grid points per oscillator (torus / paper)
  double sharpness = 1.0;  // b of the paper (RBF width, harmonic step)
  CenterKind centers = CenterKind::kHarmonic;
  double center_p0 = 0.0;  // kPendulum: p0 of eq. 10, shared by the centers
  // Number of satellites Phi_j (excluding the constant term).
  int satellites() const;
};

struct SegmentModel {
  int start = 0;  // first frame, inclusive
  int end = 0;    // last frame, exclusive
  // Frame at which the network's time t is 0 (<= start). The network was
  // fitted on [origin, end + blend) so it is valid across the blend zones
  // around both of its boundaries.
  int origin = 0;
  std::vector<double> frequencies_hz;  // ascending, one per oscillator
  BasisSpec basis;
  // (1 + satellites) x (3 * points); row 0 multiplies the constant term.
  Eigen::MatrixXd weights;
  double relative_error = 0.0;  // eq. (26), mean over points with data
  double rmse_mm = 0.0;         // over every coordinate sample with data
  double mpjpe_mm = 0.0;        // mean per-point Euclidean error
  int frames() const { return end - start; }
};

struct MotionModel {
  double fps = 0.0;
  int frames = 0;
  int points = 0;
  // Half-width (frames) of the cross-fade between adjacent segments: the
  // reconstruction blends the two networks over [cut - blend, cut + blend)
  // so segments join without a jump. 0 for one segment.
  int blend_frames = 0;
  std::vector<SegmentModel> segments;
  double relative_error = 0.0;  // eq. (26) of the blended reconstruction
  double mpjpe_mm = 0.0;        // of the blended reconstruction
  double fit_seconds = 0.0;     // wall time of search + least squares
};

// kSpectral (default): an exhaustive grid over candidates drawn from the
// signal's spectrum. kUniformGrid: the paper's search, an exhaustive
// uniform grid in Hz for n <= 2 oscillators and uniform random vectors for
// n > 2, every point scored with the requested network. Both end with the
// same coarse-to-fine refinement and octave check.
enum class FrequencySearchKind { kSpectral, kUniformGrid };

struct FitOptions {
  int oscillators = 2;
  int satellites = 100;
  BasisKind basis = BasisKind::kTorus;
  // kPendulum: the frequency search scores harmonic centers; the weights
  // are fitted with nonlinear ones, p0 chosen per segment on held-out
  // frames (core/model/center_orbit.h).
  CenterKind centers = CenterKind::kHarmonic;
  // Empty: the whole motion is one segment (unless auto_segments).
  // Otherwise interior cut frames, strictly increasing, each in (0, frames).
  std::vector<int> cuts;
  // With no cuts: cut where the motion's content changes (core/
  // change_points.h), then split any segment whose network misses
  // max_segment_mpjpe_mm (core/model/segmentation.h).
  bool auto_segments = false;
  ChangePointOptions change_points;
  double max_segment_mpjpe_mm = 5.0;
  // Each segment gets the (oscillators, satellites) of lowest noise-aware
  // AICc among core/model/model_selection.h's candidates; `oscillators` and
  // `satellites` are then ignored.
  bool auto_size = false;
  // Residuals below this RMS per coordinate (mm) count as noise in the
  // AICc: more satellites are not rewarded for fitting closer than this.
  double noise_floor_mm = 1.0;
  // Points whose trajectories drive the frequency search; the others are
  // fitted with the frequencies found. Empty: an automatic choice.
  std::vector<std::string> frequency_markers;
  // Search range; min_hz <= 0 means "half a cycle over the segment".
  double min_hz = 0.0;
  double max_hz = 4.0;
  // How frequency candidates are drawn (core/model/frequency_search.h).
  FrequencySearchKind search = FrequencySearchKind::kSpectral;
  // kUniformGrid: grid points per oscillator over the search range (n <= 2;
  // n > 2 draws grid_points * n random vectors). 0 = spaced 1/(8 duration),
  // half the width of the error basins, at most 400 points; else 2..1000.
  int grid_points = 0;
};

// Checks option ranges against a motion; InvalidArgument names the field.
Status ValidateFitOptions(const FitOptions& options, const Motion& motion);

// How a motion is cut into segments: `--segments auto|none|F1,...` of the
// CLI, FitSettings.segments of the wire API.
enum class SegmentsMode { kAuto, kNone, kCuts };

// Sets options->cuts, auto_segments and auto_size: the one rule ingest,
// resegment and the offline `motiondb fit` share. kAuto cuts where the
// motion changes and sizes each segment by AICc unless `size_given`
// (oscillators or satellites set by the caller); kNone fits one segment
// and kCuts cuts at `cuts` (checked by ValidateFitOptions), both at
// options' size.
void SetSegmentation(SegmentsMode mode, const std::vector<int>& cuts,
                     bool size_given, FitOptions* options);

// Fits every segment of `motion`. Points/coordinates that are NaN in a
// frame are left out of the least squares and of the errors.
Status FitMotion(const Motion& motion, const FitOptions& options,
                 MotionModel* model);

// Evaluates the network of one segment alone at its own frames:
// (end - start) x (3 * points), millimetres. Deterministic: exactly the
// positions FitMotion used to compute the segment's own errors.
Status EvaluateSegment(const SegmentModel& segment, double fps,
                       Eigen::MatrixXd* positions);

// Evaluates every segment, cross-fading adjacent ones over the blend zones,
// and returns frames x (3 * points): exactly the positions FitMotion used
// for the motion's relative_error and mpjpe_mm.
Status ReconstructMotion(const MotionModel& model, Eigen::MatrixXd* positions);

// The paper's integral relative accuracy, eq. (26): per point
// sqrt(mean over x, y, z of sum_t (X - x)^2 / sum_t X^2), then the mean over
// points with data. `recorded` and `fitted` are frames x (3 * points);
// NaN samples of `recorded` are left out of both sums.
double RelativeError(const Eigen::MatrixXd& recorded,
                     const Eigen::MatrixXd& fitted);

// Frequency search only: the best `options.oscillators` frequencies for the
// coordinates `coords` (frames x C, no NaN handling beyond skipping NaN
// columns) sampled at `fps`. Used for per-body-part features. `known`:
// empty, or options.oscillators - 1 frequencies the result extends by one
// (searched among the signal's candidates, then all refined together).
Status SearchFrequencies(const Eigen::MatrixXd& coords, double fps,
                         const FitOptions& options,
                         std::vector<double>* frequencies_hz,
                         double* relative_error,
                         const std::vector<double>& known = {});

// One way of a frequency-transfer comparison: the whole motion fitted with
// frequencies searched on `search_points` only.
struct TransferWay {
  std::string search_on;  // "markers", "others" or "all"
  std::vector<std::string> search_points;
  MotionModel model;
  // Errors of model's reconstruction on the named markers and on every
  // other point (mpjpe_mm and eq. 26 as in MotionModel).
  double mpjpe_markers_mm = 0.0;
  double mpjpe_others_mm = 0.0;
  double relative_error_markers = 0.0;
  double relative_error_others = 0.0;
};

// The paper's frequency transfer measured both ways: frequencies searched
// on `markers` and fitted to all points, frequencies searched on every other
// point and fitted to all, and (reference) searched on all points. `ways`
// gets those three in that order. `options.frequency_markers` is ignored.
// InvalidArgument when a name is unknown or `markers` names every point.
Status CompareFrequencyTransfer(const Motion& motion, const FitOptions& options,
                                const std::vector<std::string>& markers,
                                std::vector<TransferWay>* ways);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_FIT_H_
