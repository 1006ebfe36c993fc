// The single fills behind FillGaps (core/model/gap_fill.h); internal to
// core/model. Every fill predicts point p over the frames [a, b) from the
// take's recorded samples outside that span only, so a span of recorded
// samples can be hidden and predicted to measure a fill (self-validation).
#ifndef MOTIONDB_CORE_MODEL_GAP_FILL_INTERNAL_H_
#define MOTIONDB_CORE_MODEL_GAP_FILL_INTERNAL_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace motiondb {
namespace gap_fill {

// The positions and which point samples are complete (x, y and z).
struct Take {
  explicit Take(const Eigen::MatrixXd& positions);
  const Eigen::MatrixXd& x;  // frames x (3 * points), NaN = missing
  int frames = 0;
  int points = 0;
  std::vector<uint8_t> observed;  // [p * frames + f]

  bool Observed(int p, int f) const {
    return observed[static_cast<size_t>(p) * frames + f] != 0;
  }
  Eigen::Vector3d At(int f, int p) const {
    return x.block<1, 3>(f, 3 * p).transpose();
  }
  // True when p is recorded at every frame of [a, b) (clipped to the take).
  bool ObservedSpan(int p, int a, int b) const;
};

// Gap frames x 3 (x, y, z).
using GapPositions = Eigen::Matrix<double, Eigen::Dynamic, 3>;

// Straight line between the samples at a - 1 and b; holds the one that
// exists at either end of the take.
void LinearFill(const Take& take, int p, int a, int b, GapPositions* out);

// Natural cubic spline through up to 30 recorded samples of p on each side
// of the gap; holds the nearest sample when one side has none.
void SplineFill(const Take& take, int p, int a, int b, GapPositions* out);

// Up to kMaxDonors other points, most rigidly attached to p first (lowest
// standard deviation of their distance to p over the frames both have).
std::vector<int> RigidDonors(const Take& take, int p);

// The rigid motion of the first (up to 4) donors recorded over the whole
// gap and its edge frames, applied to p's edge samples and blended across
// the gap. False when no donor qualifies.
bool RigidFill(const Take& take, const std::vector<int>& donors, int p, int a,
               int b, GapPositions* out);

// A low-rank (PCA) model of the points with data, fitted by iterative SVD
// imputation of the missing samples.
struct LowRankModel {
  std::vector<int> slot;   // point -> index among the model's points, or -1
  Eigen::VectorXd mean;    // 3m
  Eigen::MatrixXd basis;   // 3m x k, orthonormal columns
  Eigen::VectorXd variance;  // k, per component
  double noise = 0.0;      // mean variance of the components left out
  Eigen::MatrixXd imputed;  // frames x 3m: recorded or reconstructed
};

// Keeps the components that explain kLowRankVariance of the variance.
void FitLowRank(const Take& take, LowRankModel* model);

// The model's fill, with its per-frame predictions cached (they depend on
// the point and frame only: a prediction never uses the point itself).
class LowRankFiller {
 public:
  LowRankFiller(const Take& take, const LowRankModel& model)
      : take_(take), model_(model), cache_(take.points), known_(take.points) {}

  // p at every frame of [a, b) predicted from the other points recorded at
  // that frame, offset to meet p's samples at a - 1 and b.
  bool Fill(int p, int a, int b, GapPositions* out);

 private:
  Eigen::Vector3d Prediction(int p, int f);

  const Take& take_;
  const LowRankModel& model_;
  std::vector<Eigen::MatrixXd> cache_;    // per point: frames x 3
  std::vector<std::vector<uint8_t>> known_;  // per point and frame
};

}  // namespace gap_fill
}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_GAP_FILL_INTERNAL_H_
