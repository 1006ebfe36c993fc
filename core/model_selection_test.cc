#include "core/model_selection.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/basis.h"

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

TEST(ModelSelectionTest, AutoSegmentFindsPlantedBoundary) {
  // 0-6 s: a slow wide swing at 0.7 Hz; 6-12 s: a fast small one at 2.1 Hz.
  const double fps = 30;
  const int frames = 360;
  Motion m;
  m.name = "two_regimes";
  m.fps = fps;
  m.point_names = {"hand", "foot"};
  m.point_parts = {2, 4};
  m.positions.resize(frames, 6);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    const bool first = f < 180;
    const double hz = first ? 0.7 : 2.1, amp = first ? 300 : 80;
    const double ph = 2 * M_PI * hz * (t - (first ? 0 : 6.0));
    m.positions(f, 0) = 200 + amp * std::sin(ph);
    m.positions(f, 1) = 1200 + 0.5 * amp * std::cos(ph);
    m.positions(f, 2) = 50 + 0.3 * amp * std::sin(2 * ph);
    m.positions(f, 3) = 100 + 0.2 * amp * std::cos(ph + 0.5);
    m.positions(f, 4) = 80 + 0.1 * amp * std::sin(ph);
    m.positions(f, 5) = -30 + 0.4 * amp * std::sin(ph + 1.0);
  }
  FitOptions o;
  o.oscillators = 1;
  o.satellites = 10;
  SegmentationOptions so;
  so.step_s = 1.0;
  so.min_s = 2.0;
  std::vector<int> cuts;
  ASSERT_TRUE(AutoSegment(m, o, so, &cuts).ok());
  ASSERT_FALSE(cuts.empty());
  bool found = false;
  for (int c : cuts) found = found || std::abs(c - 180) <= 30;
  EXPECT_TRUE(found) << "cuts: " << ::testing::PrintToString(cuts);
  EXPECT_LE(cuts.size(), 3u);
}

}  // namespace
}  // namespace motiondb
