#include "core/model/model_selection.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/model/basis.h"

namespace motiondb {
namespace {

// Three points driven by a planted network: torus basis, 2 oscillators,
// 5 x 5 satellites, random weights, plus small Gaussian noise.
Motion PlantedMotion(int oscillators, int per_axis, uint64_t seed) {
  const double fps = 60;
  const int frames = 900;
  BasisSpec spec;
  spec.kind = BasisKind::kTorus;
  spec.oscillators = oscillators;
  spec.per_axis = per_axis;
  spec.sharpness = 1.0 / std::pow(0.8 * 2 * M_PI / per_axis, 2);
  std::vector<double> freqs = {0.31, 1.07, 2.3};
  freqs.resize(oscillators);
  Eigen::VectorXd t(frames);
  for (int f = 0; f < frames; ++f) t(f) = f / fps;
  Eigen::MatrixXd phi;
  EvaluateBasis(spec, freqs, t, &phi);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::MatrixXd w(phi.cols(), 9);
  for (int r = 0; r < w.rows(); ++r)
    for (int c = 0; c < w.cols(); ++c) w(r, c) = (r == 0 ? 500.0 : 40.0) * gauss(rng);
  Motion m;
  m.name = "planted";
  m.fps = fps;
  m.point_names = {"a", "b", "c"};
  m.point_parts = {2, 3, 4};
  m.positions = phi * w;
  for (int r = 0; r < frames; ++r)
    for (int c = 0; c < 9; ++c) m.positions(r, c) += 0.5 * gauss(rng);
  return m;
}

TEST(ModelSelectionTest, AiccChoosesThePlantedSize) {
  Motion m = PlantedMotion(2, 5, 7);
  std::vector<ModelScore> table;
  FitOptions best;
  ASSERT_TRUE(SelectModelSize(m, FitOptions(), {1, 2, 3}, {9, 16, 25, 36, 49},
                              &table, &best)
                  .ok());
  ASSERT_EQ(table.size(), 15u);
  EXPECT_EQ(best.oscillators, 2);
  EXPECT_EQ(best.satellites, 25);
  // The planted size fits down to the noise (sigma 0.5 mm).
  for (const ModelScore& s : table) {
    if (s.oscillators == 2 && s.satellites == 25) {
      EXPECT_NEAR(std::sqrt(s.rss / s.samples), 0.5, 0.05);
    }
  }
}

TEST(ModelSelectionTest, AiccIsInfiniteWithMoreParametersThanSamples) {
  Motion m = PlantedMotion(1, 4, 3);
  m.positions.conservativeResize(20, 9);
  SegmentModel seg;
  seg.start = 0;
  seg.end = 20;
  seg.basis.oscillators = 2;
  seg.basis.per_axis = 5;
  seg.rmse_mm = 1.0;
  EXPECT_TRUE(std::isinf(ScoreSegment(m, seg).aicc));
}

TEST(ModelSelectionTest, AutoSizePicksThePlantedSizeOrASmallerOne) {
  // The planted 2 x 25 network with 0.5 mm noise: under a 1 mm noise floor
  // nothing larger is worth its parameters.
  Motion m = PlantedMotion(2, 5, 11);
  FitOptions o;
  o.auto_size = true;
  SegmentRange range;
  range.end = range.fit_end = m.frames();
  SegmentModel seg;
  ModelScore score;
  ASSERT_TRUE(FitSegmentModel(m, o, range, &seg, &score).ok());
  EXPECT_LE(seg.basis.satellites(), 25);
  EXPECT_EQ(score.satellites, seg.basis.satellites());
  EXPECT_LT(seg.rmse_mm, 3.0);
  // A zero floor rewards every satellite that lowers the residual.
  o.noise_floor_mm = 0.0;
  SegmentModel tight;
  ASSERT_TRUE(FitSegmentModel(m, o, range, &tight, nullptr).ok());
  EXPECT_GE(tight.basis.satellites(), seg.basis.satellites());
}

}  // namespace
}  // namespace motiondb
