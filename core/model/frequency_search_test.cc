#include "core/model/frequency_search.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

// Noisy sums of two sines per column, `cols` columns of `frames` rows.
Eigen::MatrixXd Rhythmic(int frames, int cols, double fps, double hz, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_real_distribution<double> phase(0.0, 2 * M_PI);
  Eigen::MatrixXd x(frames, cols);
  for (int c = 0; c < cols; ++c) {
    const double p0 = phase(rng), p1 = phase(rng);
    for (int r = 0; r < frames; ++r) {
      const double t = r / fps;
      x(r, c) = 10 * c + std::sin(2 * M_PI * hz * t + p0) +
                0.3 * std::sin(4 * M_PI * hz * t + p1) + 0.01 * r + noise(rng);
    }
  }
  return x;
}

TEST(FrequencySearchTest, DominantFrequenciesEqualsOneSetAtATimeExactly) {
  const double fps = 120;
  for (int frames : {9, 200, 487}) {
    // Column counts below and above the search's component limit, and an
    // empty set in between.
    const std::vector<Eigen::MatrixXd> sets = {
        Rhythmic(frames, 3, fps, 1.1, 1), Rhythmic(frames, 15, fps, 2.3, 2),
        Eigen::MatrixXd(frames, 0), Rhythmic(frames, 30, fps, 0.7, 3),
        Rhythmic(frames, 1, fps, 3.2, 4)};
    std::vector<const Eigen::MatrixXd*> pointers;
    for (const Eigen::MatrixXd& s : sets) pointers.push_back(&s);
    const double lo = fps / frames;
    const std::vector<double> together = DominantFrequencies(pointers, fps, lo, 4.0, 120);
    ASSERT_EQ(together.size(), sets.size());
    for (size_t i = 0; i < sets.size(); ++i)
      EXPECT_EQ(together[i], DominantFrequency(sets[i], fps, lo, 4.0, 120)) << frames << " " << i;
    if (frames == 487) {
      EXPECT_NEAR(together[1], 2.3, 0.1);
      EXPECT_EQ(together[2], 0.0);
    }
  }
}

}  // namespace
}  // namespace motiondb
