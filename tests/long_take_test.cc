// Long takes on real data: segmentation of composite takes with known
// boundaries, the real long takes' error bound, short clips staying whole,
// finding and localizing clips in stored takes, re-segmenting. The
// composites are bench/labelled_clips.h's, so these floors guard what
// bench/segment_bench and bench/subsequence_bench report (bench/README.md;
// each floor sits below the value measured there).
#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bench/labelled_clips.h"
#include "core/model/fit.h"
#include "core/base/motion_edit.h"
#include "core/io/motion_io.h"
#include "index/motion_store.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

std::vector<bench::LabelledClip>& Clips() {
  static std::vector<bench::LabelledClip> clips;
  if (clips.empty()) {
    EXPECT_TRUE(bench::LoadAmcClips(testing_util::DataDir(), &clips).ok());
  }
  return clips;
}

std::vector<const bench::LabelledClip*> Pool(const std::vector<std::string>& except = {}) {
  std::vector<const bench::LabelledClip*> pool;
  for (const bench::LabelledClip& c : Clips())
    if (std::find(except.begin(), except.end(), c.motion.name) == except.end())
      pool.push_back(&c);
  return pool;
}

FitOptions Automatic() {
  FitOptions o;
  o.auto_segments = o.auto_size = true;
  return o;
}

TEST(LongTakeTest, CompositeTakesAreCutWhereTheActionChanges) {
  MOTIONDB_REQUIRE_DATA();
  bench::Rng rng(11);
  int predicted = 0, truth = 0, hits = 0, grid_hits = 0, grid_predicted = 0;
  for (int t = 0; t < 5; ++t) {
    bench::CompositeTake take;
    ASSERT_TRUE(bench::BuildComposite(Pool(), 5, 2, 3, 0.5, &rng, &take).ok());
    MotionModel model;
    ASSERT_TRUE(FitMotion(take.motion, Automatic(), &model).ok());
    std::vector<int> cuts, grid;
    for (size_t i = 1; i < model.segments.size(); ++i) cuts.push_back(model.segments[i].start);
    for (int f = 240; f < take.motion.frames(); f += 240) grid.push_back(f);
    for (const SegmentModel& s : model.segments) EXPECT_LE(s.mpjpe_mm, 5.0);
    const bench::BoundaryScore ours = bench::ScoreBoundaries(cuts, take.boundaries, 60);
    const bench::BoundaryScore fixed = bench::ScoreBoundaries(grid, take.boundaries, 60);
    predicted += static_cast<int>(cuts.size());
    truth += static_cast<int>(take.boundaries.size());
    hits += static_cast<int>(ours.recall * take.boundaries.size() + 0.5);
    grid_predicted += static_cast<int>(grid.size());
    grid_hits += static_cast<int>(fixed.recall * take.boundaries.size() + 0.5);
  }
  const double precision = static_cast<double>(hits) / predicted;
  const double recall = static_cast<double>(hits) / truth;
  const double f1 = 2 * precision * recall / (precision + recall);
  const double grid_f1 = 2.0 * grid_hits / (grid_predicted + truth);
  RecordProperty("f1", std::to_string(f1));
  EXPECT_GE(f1, 0.75) << "precision " << precision << ", recall " << recall;
  EXPECT_LT(grid_f1, 0.3);
}

TEST(LongTakeTest, RealLongTakesFitWithinFiveMillimetresAtFewerParametersThanAGrid) {
  MOTIONDB_REQUIRE_DATA();
  for (const char* name : {"HDM_bd_05-01_01_120", "85_12", "135_02"}) {
    Motion m;
    ASSERT_TRUE(ReadMotionFile(testing_util::DataPath(std::string("numediart_mocaprecovery/") +
                                                      name + ".c3d"),
                               ReadOptions(), &m)
                    .ok());
    MotionModel model;
    ASSERT_TRUE(FitMotion(m, Automatic(), &model).ok());
    EXPECT_GE(model.segments.size(), 3u) << name;
    int64_t params = 0;
    for (const SegmentModel& s : model.segments) {
      EXPECT_LE(s.mpjpe_mm, 5.0) << name << " [" << s.start << ", " << s.end << ")";
      params += s.weights.size();
    }
    const int64_t grid = static_cast<int64_t>((m.frames() + 239) / 240) * 101 * 3 * m.points();
    EXPECT_LT(params, 0.7 * grid) << name;
  }
}

TEST(LongTakeTest, ShortSingleActionClipsStayOneSegment) {
  MOTIONDB_REQUIRE_DATA();
  std::vector<Motion> clips;
  for (const bench::LabelledClip& c : Clips())
    if (c.motion.duration_s() < 10) clips.push_back(c.motion);
  for (const char* f : {"131_01", "131_03"}) {
    clips.emplace_back();
    ASSERT_TRUE(ReadMotionFile(testing_util::DataPath(std::string("cmu_bvh_bvh11_131/") + f + ".bvh"),
                               ReadOptions(), &clips.back())
                    .ok());
  }
  ASSERT_GT(clips.size(), 50u);
  const FitOptions o = Automatic();
  for (const Motion& m : clips) {
    MotionModel model;
    ASSERT_TRUE(FitMotion(m, o, &model).ok()) << m.name;
    EXPECT_EQ(model.segments.size(), 1u) << m.name << " (" << m.duration_s() << " s)";
  }
}

// Composite takes in a store, queried by clips that are not in them.
class StoredTakesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!testing_util::HaveData()) return;
    // Two held-out clips per label with at least three.
    std::map<std::string, int> held;
    for (const bench::LabelledClip& c : Clips()) {
      int count = 0;
      for (const bench::LabelledClip& d : Clips()) count += d.label == c.label ? 1 : 0;
      if (count >= 3 && held[c.label] < 2) {
        ++held[c.label];
        queries_.push_back(&c);
        held_out_.push_back(c.motion.name);
      }
    }
    ASSERT_TRUE(MotionStore::Open(testing_util::MakeTempDir("long-takes") + "/m.db", &store_).ok());
    bench::Rng rng(5);
    for (int t = 0; t < 4; ++t) {
      takes_.emplace_back();
      ASSERT_TRUE(bench::BuildComposite(Pool(held_out_), 5, 2, 3, 0.5, &rng, &takes_.back()).ok());
      takes_.back().motion.name = "take_" + std::to_string(t);
      IngestOptions io;
      io.fit = Automatic();
      IngestResult r;
      ASSERT_TRUE(store_->Ingest(takes_.back().motion, "", io, &r).ok());
      ASSERT_GT(r.model.segments.size(), 1u);
    }
  }
  // At least half of [start, end) inside spans of `label` of `take`.
  bool Right(const std::string& take, const std::string& label, int start, int end) const {
    const bench::CompositeTake& t = takes_[std::stoi(take.substr(5))];
    int inside = 0;
    for (size_t s = 0; s < t.spans.size(); ++s)
      if (t.labels[s] == label)
        inside += std::max(0, std::min(end, t.spans[s].second) - std::max(start, t.spans[s].first));
    return 2 * inside >= end - start;
  }

  std::unique_ptr<MotionStore> store_;
  std::vector<bench::CompositeTake> takes_;
  std::vector<const bench::LabelledClip*> queries_;
  std::vector<std::string> held_out_;
};

TEST_F(StoredTakesTest, HeldOutClipsFindMomentsOfTheirAction) {
  MOTIONDB_REQUIRE_DATA();
  ASSERT_GE(queries_.size(), 6u);
  int first_right = 0, top3_right = 0;
  QueryOptions o;
  o.k = 3;
  for (const bench::LabelledClip* q : queries_) {
    std::vector<QueryHit> hits;
    ASSERT_TRUE(store_->QueryByClip(q->motion, o, &hits).ok()) << q->motion.name;
    ASSERT_EQ(hits.size(), 3u);
    for (size_t i = 0; i < hits.size(); ++i) {
      const bool right = Right(hits[i].motion, q->label, hits[i].start, hits[i].end);
      first_right += i == 0 && right ? 1 : 0;
      top3_right += right ? 1 : 0;
    }
  }
  const double p1 = static_cast<double>(first_right) / queries_.size();
  const double p3 = top3_right / (3.0 * queries_.size());
  RecordProperty("p_at_1", std::to_string(p1));
  EXPECT_GE(p1, 0.8);
  EXPECT_GE(p3, 0.7);
}

TEST_F(StoredTakesTest, ClipsCutFromATakeAreLocalized) {
  MOTIONDB_REQUIRE_DATA();
  StoredMotion stored;
  ASSERT_TRUE(store_->GetMotion("take_1", &stored).ok());
  ASSERT_GE(stored.model.segments.size(), 2u);
  const Motion& take = takes_[1].motion;
  const int cut = stored.model.segments[1].start;
  const int fps = static_cast<int>(take.fps);
  // Straddling the first stored cut, and well inside the first segment.
  for (auto [start, end] : {std::pair{cut - 2 * fps, cut + 2 * fps},
                            std::pair{cut / 2 - fps, cut / 2 + fps}}) {
    Motion clip;
    ASSERT_TRUE(SliceMotion(take, std::max(0, start), end, &clip).ok());
    clip.name = "slice";
    // Other takes may hold the same clips: the take it was cut from must be
    // near the top, at the place it was cut from.
    QueryOptions o;
    o.k = 10;
    std::vector<QueryHit> hits;
    ASSERT_TRUE(store_->QueryByClip(clip, o, &hits).ok());
    size_t rank = 0;
    for (auto& x : hits) std::cerr << x.motion << " [" << x.start << "," << x.end << ") " << x.distance << "\n";
    std::cerr << "slice [" << start << "," << end << ")\n";
    while (rank < hits.size() && hits[rank].motion != "take_1") ++rank;
    ASSERT_LT(rank, 5u);
    const QueryHit& h = hits[rank];
    const int overlap = std::min(end, h.end) - std::max(start, h.start);
    EXPECT_GE(2 * overlap, std::min(end - start, h.end - h.start))
        << "[" << start << ", " << end << ") found at [" << h.start << ", " << h.end << ")";
  }
}

TEST_F(StoredTakesTest, ResegmentingReplacesTheModelFromTheKeptRecording) {
  MOTIONDB_REQUIRE_DATA();
  IngestOptions one;
  one.fit.satellites = 36;
  ResegmentResult r;
  ASSERT_TRUE(store_->Resegment("take_2", one, &r).ok());
  EXPECT_FALSE(r.unchanged);
  EXPECT_EQ(r.model.segments.size(), 1u);
  ASSERT_TRUE(store_->Resegment("take_2", one, &r).ok());
  EXPECT_TRUE(r.unchanged);
  IngestOptions automatic;
  automatic.fit = Automatic();
  ASSERT_TRUE(store_->Resegment("take_2", automatic, &r).ok());
  EXPECT_GT(r.model.segments.size(), 1u);
  StoredMotion stored;
  ASSERT_TRUE(store_->GetMotion("take_2", &stored).ok());
  EXPECT_EQ(stored.segmentation, "auto");
  EXPECT_EQ(stored.model.segments.size(), r.model.segments.size());
  // Queried as before, by segment too.
  std::vector<QueryHit> hits;
  ASSERT_TRUE(store_->QueryByMotion("take_2", 1, QueryOptions(), &hits).ok());
  EXPECT_FALSE(hits.empty());
}

}  // namespace
}  // namespace motiondb
