#include "core/model/segmentation.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/model/model_selection.h"
#include "core/base/motion_edit.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

bool IsCandidate(const BasisSpec& b) {
  for (const SizeCandidate& c : AutoSizeCandidates())
    if (c.oscillators == b.oscillators && c.per_axis == b.per_axis) return true;
  return false;
}

TEST(SegmentationTest, AutomaticFitCutsAtActionsWithinTheErrorBound) {
  std::vector<Motion> clips;
  uint64_t seed = 1;
  for (const char* s : {"walk", "jumping_jack", "wave", "squat"})
    clips.push_back(SynthMotion(s, 10.0, seed++, s));
  Motion m;
  std::vector<int> joins;
  ASSERT_TRUE(ConcatenateMotions(clips, ConcatOptions(), &m, &joins).ok());
  FitOptions o;
  o.auto_segments = o.auto_size = true;
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  ASSERT_EQ(model.segments.size(), 4u);
  for (size_t i = 1; i < model.segments.size(); ++i)
    EXPECT_LE(std::abs(model.segments[i].start - joins[i - 1]), 30) << "segment " << i;
  for (const SegmentModel& s : model.segments) {
    EXPECT_LE(s.mpjpe_mm, o.max_segment_mpjpe_mm);
    EXPECT_TRUE(IsCandidate(s.basis)) << s.basis.oscillators << " x " << s.basis.per_axis;
  }
  EXPECT_EQ(model.blend_frames, 12);  // 0.2 s at 60 fps
  // The reconstruction joins the segments without a jump.
  Eigen::MatrixXd recon;
  ASSERT_TRUE(ReconstructMotion(model, &recon).ok());
  double inside = 0, across = 0;
  for (int r = 1; r < recon.rows(); ++r) {
    const double step = (recon.row(r) - recon.row(r - 1)).cwiseAbs().maxCoeff();
    bool at_cut = false;
    for (size_t i = 1; i < model.segments.size(); ++i)
      at_cut = at_cut || std::abs(r - model.segments[i].start) <= model.blend_frames;
    (at_cut ? across : inside) = std::max(at_cut ? across : inside, step);
  }
  EXPECT_LT(across, 2 * inside);
}

TEST(SegmentationTest, OneActionStaysOneSegment) {
  const Motion walk = SynthMotion("walk", 8.0, 5, "walk");
  FitOptions o;
  o.auto_segments = o.auto_size = true;
  MotionModel model;
  ASSERT_TRUE(FitMotion(walk, o, &model).ok());
  ASSERT_EQ(model.segments.size(), 1u);
  EXPECT_EQ(model.blend_frames, 0);
  EXPECT_LE(model.segments[0].mpjpe_mm, o.max_segment_mpjpe_mm);
}

TEST(SegmentationTest, SegmentsTheNetworkMissesAreSplitDownToTheMinimumLength) {
  // One action, so no content cut; a network far too small for the error
  // bound: the model pass halves segments until they are too short to split.
  const Motion walk = SynthMotion("walk", 10.0, 6, "walk");
  FitOptions o;
  o.auto_segments = true;
  o.oscillators = 1;
  o.satellites = 3;
  o.max_segment_mpjpe_mm = 0.001;
  MotionModel model;
  ASSERT_TRUE(FitMotion(walk, o, &model).ok());
  EXPECT_GE(model.segments.size(), 5u);
  const int min_frames = static_cast<int>(kMinSplitSeconds * walk.fps);
  for (const SegmentModel& s : model.segments) {
    EXPECT_GE(s.frames(), min_frames);
    EXPECT_LT(s.frames(), 2 * min_frames);  // else it would have been split
    EXPECT_EQ(s.basis.oscillators, 1);
  }
  // A bound the network meets splits nothing.
  o.max_segment_mpjpe_mm = 1e6;
  ASSERT_TRUE(FitMotion(walk, o, &model).ok());
  EXPECT_EQ(model.segments.size(), 1u);
}

TEST(SegmentationTest, ExplicitCutsWinOverAutomaticSegmentation) {
  const Motion walk = SynthMotion("walk", 10.0, 7, "walk");
  FitOptions o;
  o.auto_segments = true;
  o.cuts = {200, 400};
  o.satellites = 25;
  MotionModel model;
  ASSERT_TRUE(FitMotion(walk, o, &model).ok());
  ASSERT_EQ(model.segments.size(), 3u);
  EXPECT_EQ(model.segments[1].start, 200);
  EXPECT_EQ(model.segments[2].start, 400);
}

}  // namespace
}  // namespace motiondb
