// MirrorFeatures and TempoFreeFeatures: what the mirrored and the
// tempo-invariant queries compare.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/motion_edit.h"
#include "core/features/features.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

std::vector<float> Iota() {
  std::vector<float> v(kFeatureDims);
  for (int d = 0; d < kFeatureDims; ++d) v[d] = static_cast<float>(d + 1);
  return v;
}

TEST(FeatureVariantsTest, MirrorSwapsLeftAndRightBlocks) {
  const std::vector<float> v = Iota();
  const std::vector<float> m = MirrorFeatures(v);
  const int from[kNumBodyParts] = {0, 1, 3, 2, 5, 4};
  for (int p = 0; p < kNumBodyParts; ++p) {
    EXPECT_EQ(MirrorPart(p), from[p]);
    for (int j = 0; j < kFeaturesPerPart; ++j)
      EXPECT_EQ(m[p * kFeaturesPerPart + j], v[from[p] * kFeaturesPerPart + j]) << p << "." << j;
  }
  EXPECT_EQ(MirrorFeatures(m), v);
}

// The features of a mirrored recording are its features mirrored: the
// swap is what mirroring the motion does to the vector.
TEST(FeatureVariantsTest, MirroredMotionHasMirroredFeatures) {
  const Motion m = SynthMotion("wave", 3.0, 4, "wave");
  Motion mirrored;
  ASSERT_TRUE(MirrorMotion(m, &mirrored).ok());
  SegmentModel whole;
  whole.end = m.frames();
  std::vector<float> f, fm;
  ASSERT_TRUE(ComputeSegmentFeatures(m, whole, &f).ok());
  ASSERT_TRUE(ComputeSegmentFeatures(mirrored, whole, &fm).ok());
  const std::vector<float> want = MirrorFeatures(f);
  for (int d = 0; d < kFeatureDims; ++d) EXPECT_NEAR(fm[d], want[d], 1e-3) << "dim " << d << " orig " << f[d];
}

TEST(FeatureVariantsTest, TempoFreeIgnoresACommonRhythmShiftOnly) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<float> v(kFeatureDims);
    for (float& x : v) x = n(rng);
    const int absent = trial % kNumBodyParts;
    for (int j = 0; j < kFeaturesPerPart; ++j) v[absent * kFeaturesPerPart + j] = 0.0f;
    std::vector<float> faster = v;
    const float shift = n(rng);
    for (int p = 0; p < kNumBodyParts; ++p)
      if (p != absent) faster[p * kFeaturesPerPart] += shift;
    const std::vector<float> a = TempoFreeFeatures(v), b = TempoFreeFeatures(faster);
    double mean = 0.0;
    for (int p = 0; p < kNumBodyParts; ++p) mean += a[p * kFeaturesPerPart];
    EXPECT_NEAR(mean, 0.0, 1e-5);
    for (int d = 0; d < kFeatureDims; ++d) {
      EXPECT_NEAR(a[d], b[d], 1e-5) << "dim " << d;
      if (d % kFeaturesPerPart != 0) {
        EXPECT_EQ(a[d], v[d]) << "dim " << d;
      }
      if (FeaturePart(d) == absent) {
        EXPECT_EQ(a[d], 0.0f);
      }
    }
    // Differences between parts' rhythms (ratios of frequencies) stay.
    if (absent != 2 && absent != 4) {
      EXPECT_NEAR(a[2 * kFeaturesPerPart] - a[4 * kFeaturesPerPart],
                  v[2 * kFeaturesPerPart] - v[4 * kFeaturesPerPart], 1e-5);
    }
  }
  EXPECT_EQ(TempoFreeFeatures(std::vector<float>(kFeatureDims, 0.0f)),
            std::vector<float>(kFeatureDims, 0.0f));
}

}  // namespace
}  // namespace motiondb
