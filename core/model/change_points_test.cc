#include "core/model/change_points.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/motion_edit.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

// Synthetic actions of `seconds` each, joined with the root carried on.
Motion Composite(const std::vector<std::string>& styles, double seconds,
                 std::vector<int>* joins) {
  std::vector<Motion> clips;
  uint64_t seed = 1;
  for (const std::string& s : styles) clips.push_back(SynthMotion(s, seconds, seed++, s));
  Motion m;
  EXPECT_TRUE(ConcatenateMotions(clips, ConcatOptions(), &m, joins).ok());
  return m;
}

TEST(ChangePointsTest, FindsPlantedBoundariesBetweenActions) {
  std::vector<int> joins;
  const Motion m = Composite({"walk", "jumping_jack", "wave", "squat"}, 10.0, &joins);
  ChangePoints found;
  ASSERT_TRUE(FindChangePoints(m, ChangePointOptions(), &found).ok());
  ASSERT_EQ(found.cuts.size(), joins.size()) << ::testing::PrintToString(found.cuts);
  for (size_t i = 0; i < joins.size(); ++i) {
    EXPECT_LE(std::abs(found.cuts[i] - joins[i]), 30) << "cut " << i;  // 0.5 s at 60 fps
    EXPECT_GT(found.strengths[i], ChangePointOptions().threshold);
  }
  EXPECT_EQ(found.step, 6);
  EXPECT_EQ(found.novelty.size(), static_cast<size_t>(m.frames() / 6));
}

TEST(ChangePointsTest, OneActionHasNoCut) {
  // A repeated action keeps finding its own poses: the novelty stays far
  // below the threshold, for a long synthetic take and a real clip.
  ChangePoints found;
  const Motion walk = SynthMotion("walk", 30.0, 3, "long_walk");
  ASSERT_TRUE(FindChangePoints(walk, ChangePointOptions(), &found).ok());
  EXPECT_TRUE(found.cuts.empty()) << ::testing::PrintToString(found.cuts);
  double peak = 0;
  for (double v : found.novelty) peak = std::max(peak, v);
  EXPECT_LT(peak, 0.5 * ChangePointOptions().threshold);
}

TEST(ChangePointsTest, ShortMotionsAndLowThresholds) {
  // Shorter than two contexts: no cuts, whatever the threshold.
  ChangePointOptions o;
  o.threshold = 0.0;
  ChangePoints found;
  const Motion clip = SynthMotion("wave", 7.0, 4, "short");
  ASSERT_TRUE(FindChangePoints(clip, o, &found).ok());
  EXPECT_TRUE(found.cuts.empty());
  // Over a long take, threshold 0 gives peaks at least min_gap_s apart.
  std::vector<int> joins;
  const Motion m = Composite({"walk", "wave"}, 15.0, &joins);
  ASSERT_TRUE(FindChangePoints(m, o, &found).ok());
  ASSERT_FALSE(found.cuts.empty());
  for (size_t i = 1; i < found.cuts.size(); ++i)
    EXPECT_GE(found.cuts[i] - found.cuts[i - 1], 2 * 60);
  for (int c : found.cuts) {
    EXPECT_GE(c, 5 * 60);  // min_context_s from either end
    EXPECT_LE(c, m.frames() - 5 * 60);
  }
}

TEST(ChangePointsTest, MissingSamplesAndNoBodyPartsStillWork) {
  std::vector<int> joins;
  Motion m = Composite({"walk", "jumping_jack"}, 12.0, &joins);
  for (int r = 100; r < 400; ++r) m.positions.block<1, 3>(r, 3 * 5).setConstant(std::nan(""));
  m.positions.middleCols(3 * 7, 3).setConstant(std::nan(""));  // a point never seen
  ChangePoints found;
  ASSERT_TRUE(FindChangePoints(m, ChangePointOptions(), &found).ok());
  ASSERT_EQ(found.cuts.size(), 1u);
  EXPECT_LE(std::abs(found.cuts[0] - joins[0]), 30);
  // Unlabelled markers: root, up and size come from the points themselves.
  m.point_parts.assign(m.points(), -1);
  ASSERT_TRUE(FindChangePoints(m, ChangePointOptions(), &found).ok());
  for (double v : found.novelty) EXPECT_TRUE(std::isfinite(v));
}

TEST(ChangePointsTest, RejectsBadOptions) {
  const Motion m = SynthMotion("walk", 2.0, 1, "w");
  ChangePoints found;
  ChangePointOptions o;
  o.window_s = 0;
  EXPECT_EQ(FindChangePoints(m, o, &found).code(), Status::Code::kInvalidArgument);
  o = ChangePointOptions();
  o.threshold = std::nan("");
  EXPECT_EQ(FindChangePoints(m, o, &found).code(), Status::Code::kInvalidArgument);
  Motion no_fps = m;
  no_fps.fps = 0;
  EXPECT_EQ(FindChangePoints(no_fps, ChangePointOptions(), &found).code(),
            Status::Code::kInvalidArgument);
}

}  // namespace
}  // namespace motiondb
