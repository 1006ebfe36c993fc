#include "core/features/window_features.h"

#include <cmath>
#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/motion_edit.h"
#include "core/synth/synth.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

TEST(WindowFeaturesTest, SpansStepByHalfTheirLengthAndEndAtTheLastFrame) {
  for (int frames : {1, 59, 60, 61, 119, 120, 121, 1000, 7777}) {
    for (int s = 0; s < kWindowScales; ++s) {
      const std::vector<FrameSpan> spans = WindowSpans(frames, 60.0, s);
      ASSERT_FALSE(spans.empty());
      const int length = static_cast<int>(std::lround(WindowScaleSeconds(s) * 60.0));
      EXPECT_EQ(spans.back().end, frames);
      EXPECT_EQ(spans.front().start, 0);
      for (size_t i = 0; i < spans.size(); ++i) {
        EXPECT_EQ(spans[i].end - spans[i].start, std::min(length, frames));
        const FrameSpan at = WindowSpanAt(frames, 60.0, s, static_cast<int>(i));
        EXPECT_EQ(at.start, spans[i].start);
        EXPECT_EQ(at.end, spans[i].end);
        if (i > 0) {
          EXPECT_LE(spans[i].start - spans[i - 1].start, length / 2);
        }
      }
      const FrameSpan past = WindowSpanAt(frames, 60.0, s, static_cast<int>(spans.size()));
      EXPECT_EQ(past.end, 0);
    }
  }
  EXPECT_EQ(WindowScaleSeconds(0), 1.0);
  EXPECT_EQ(WindowScaleSeconds(kWindowScales - 1), 32.0);
}

TEST(WindowFeaturesTest, QueriesSearchTheLengthsAroundTheirOwn) {
  EXPECT_EQ(QueryScales(0.5), std::vector<int>({0}));
  EXPECT_EQ(QueryScales(1.0), std::vector<int>({0}));
  EXPECT_EQ(QueryScales(3.0), std::vector<int>({1, 2}));
  EXPECT_EQ(QueryScales(4.0), std::vector<int>({2}));
  EXPECT_EQ(QueryScales(33.0), std::vector<int>({kWindowScales - 1}));
}

TEST(WindowFeaturesTest, AWholeSegmentWindowIsItsSegmentFeatures) {
  Motion m = SynthMotion("walk", 6.0, 3, "walk");
  m.positions.block<40, 3>(100, 9).setConstant(std::nan(""));  // a gap
  SegmentModel seg;
  seg.start = 60;
  seg.end = 300;
  std::vector<float> direct;
  ASSERT_TRUE(ComputeSegmentFeatures(m, seg, &direct).ok());
  FeatureFrames frames;
  ASSERT_TRUE(FeatureFrames::Build(m, &frames).ok());
  std::vector<float> window;
  WindowFeatures(frames, seg.start, seg.end, &window);
  ASSERT_EQ(window.size(), direct.size());
  for (size_t d = 0; d < window.size(); ++d) EXPECT_NEAR(window[d], direct[d], 1e-4) << d;
}

TEST(WindowFeaturesTest, WholeOnlyFramesGiveTheWholeWindow) {
  Motion m = SynthMotion("jump", 5.0, 7, "jump");
  m.positions.block<30, 3>(50, 12).setConstant(std::nan(""));  // a gap
  FeatureFrames every, whole;
  ASSERT_TRUE(FeatureFrames::Build(m, &every).ok());
  ASSERT_TRUE(FeatureFrames::BuildWhole(m, &whole).ok());
  std::vector<float> a, b;
  WindowFeatures(every, 0, m.frames(), &a);
  WindowFeatures(whole, 0, whole.frames(), &b);
  ASSERT_EQ(a.size(), b.size());
  // The same sums in the same order; only FMA contraction may differ.
  for (size_t d = 0; d < a.size(); ++d) EXPECT_NEAR(a[d], b[d], 1e-5) << d;
  // Only the whole window is answerable: any other is empty.
  const FeatureFrames::Shape part = whole.WindowShape(10, m.frames());
  for (int p = 0; p < kNumBodyParts; ++p) EXPECT_FALSE(part.present[p]);
}

TEST(WindowFeaturesTest, RhythmIsTheWindowsOwnPeriodicity) {
  // A synthetic walk at a known tempo: the legs swing once per gait cycle.
  const Motion walk = SynthMotion("walk", 8.0, 4, "walk");
  FeatureFrames frames;
  ASSERT_TRUE(FeatureFrames::Build(walk, &frames).ok());
  SynthStyleInfo info;
  ASSERT_TRUE(GetSynthStyleInfo("walk", &info).ok());
  const double tempo = 0.5 * (info.min_tempo_hz + info.max_tempo_hz);
  for (auto [a, b] : {std::pair{0, 480}, std::pair{120, 240}, std::pair{200, 440}}) {
    const FeatureFrames::Shape shape = frames.WindowShape(a, b);
    const int leg = static_cast<int>(BodyPart::kLeftLeg);
    ASSERT_TRUE(shape.present[leg]);
    EXPECT_NEAR(shape.rhythm_hz[leg], tempo, 0.15 * tempo) << "[" << a << ", " << b << ")";
  }
}

TEST(WindowFeaturesTest, MotionFeaturesCoverEveryWindow) {
  const Motion a = SynthMotion("walk", 5.0, 1, "a"), b = SynthMotion("wave", 5.0, 2, "b");
  Motion m;
  std::vector<int> joins;
  ASSERT_TRUE(ConcatenateMotions({a, b}, ConcatOptions(), &m, &joins).ok());
  MotionModel model;
  FitOptions o;
  o.cuts = {joins[0]};
  o.satellites = 25;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  MotionFeatures f;
  ASSERT_TRUE(ComputeMotionFeatures(m, model, &f).ok());
  ASSERT_EQ(f.segments.size(), 2u);
  EXPECT_EQ(f.whole.size(), static_cast<size_t>(kFeatureDims));
  FeatureFrames frames;
  ASSERT_TRUE(FeatureFrames::Build(m, &frames).ok());
  for (int s = 0; s < kWindowScales; ++s) {
    const std::vector<FrameSpan> spans = WindowSpans(m.frames(), m.fps, s);
    ASSERT_EQ(f.windows[s].size(), spans.size() * kFeatureDims);
    std::vector<float> last;
    WindowFeatures(frames, spans.back().start, spans.back().end, &last);
    EXPECT_TRUE(std::equal(last.begin(), last.end(), f.windows[s].end() - kFeatureDims)) << s;
  }
  std::vector<float> second;
  WindowFeatures(frames, joins[0], m.frames(), &second);
  EXPECT_EQ(second, f.segments[1]);
}

}  // namespace
}  // namespace motiondb
