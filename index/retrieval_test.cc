// Retrieval quality through MotionStore: per-part weights do what users mean,
// and mean average precision on small labelled sets stays above a floor
// (bench/retrieval_bench measures the full labelled set).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/io/motion_io.h"
#include "core/synth/synth.h"
#include "index/catalog_test_util.h"
#include "index/motion_store.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

// Floors a little below what the current features measure (see the tests);
// a change that breaks retrieval falls below them.
constexpr double kSyntheticMapFloor = 0.85;  // measured 0.934
constexpr double kRealMapFloor = 0.85;  // measured 0.936
constexpr double kSyntheticMirrorMapFloor = 0.95;  // measured 1.000

using testing_util::SynthMotion;

// Trunk centroid per frame.
Eigen::MatrixXd Root(const Motion& m) {
  Eigen::MatrixXd root = Eigen::MatrixXd::Zero(m.frames(), 3);
  int n = 0;
  for (int k = 0; k < m.points(); ++k) {
    if (m.point_parts[k] != static_cast<int>(BodyPart::kTrunk)) continue;
    root += m.positions.middleCols(3 * k, 3);
    ++n;
  }
  return root / std::max(n, 1);
}

// `legs` with the arms of `arms` (same skeleton, frames and heading), moved
// along with legs' root: a walk whose arms wave.
Motion Combine(const Motion& legs, const Motion& arms, const std::string& name) {
  Motion m = legs;
  m.name = name;
  const Eigen::MatrixXd rl = Root(legs), ra = Root(arms);
  for (int k = 0; k < m.points(); ++k) {
    const int p = m.point_parts[k];
    if (p != static_cast<int>(BodyPart::kLeftArm) &&
        p != static_cast<int>(BodyPart::kRightArm))
      continue;
    m.positions.middleCols(3 * k, 3) = arms.positions.middleCols(3 * k, 3) - ra + rl;
  }
  return m;
}

void Ingest(MotionStore* store, const Motion& m, const std::string& label) {
  IngestOptions io;
  io.label = label;
  IngestResult r;
  Status st = store->Ingest(m, "", io, &r);
  ASSERT_TRUE(st.ok()) << m.name << ": " << st.ToString();
}

// Position of `motion` in the hits (motion-level), or hits.size().
size_t RankOf(const std::vector<QueryHit>& hits, const std::string& motion) {
  for (size_t i = 0; i < hits.size(); ++i)
    if (hits[i].motion == motion) return i;
  return hits.size();
}

TEST(RetrievalTest, ArmWeightsFindSharedArmMovementLegWeightsSharedGait) {
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(":memory:", &store).ok());
  // Same seed: same heading and start, so the arms can be transplanted.
  const Motion walk_src = SynthMotion("walk", 6, 11, "walk_src");
  const Motion wave_src = SynthMotion("wave", 6, 11, "wave_src");
  ASSERT_EQ(walk_src.frames(), wave_src.frames());
  const Motion walk_wave = Combine(walk_src, wave_src, "walk_with_waving_arms");
  Ingest(store.get(), walk_wave, "walk+wave");
  Ingest(store.get(), SynthMotion("walk", 6, 23, "plain_walk"), "walk");
  Ingest(store.get(), SynthMotion("wave", 6, 37, "plain_wave"), "wave");

  auto query = [&](double arms, double legs) {
    QueryOptions q;
    q.k = 10;
    const int la = static_cast<int>(BodyPart::kLeftArm);
    q.part_weights = {1, 1, 1, 1, 1, 1};
    q.part_weights[la] = q.part_weights[la + 1] = arms;
    q.part_weights[static_cast<int>(BodyPart::kLeftLeg)] = legs;
    q.part_weights[static_cast<int>(BodyPart::kRightLeg)] = legs;
    std::vector<QueryHit> hits;
    Status st = store->QueryByMotion("walk_with_waving_arms", -1, q, &hits);
    EXPECT_TRUE(st.ok()) << st.ToString();
    EXPECT_EQ(hits.size(), 2u);
    return hits;
  };
  const std::vector<QueryHit> arms_up = query(10, 1);
  EXPECT_LT(RankOf(arms_up, "plain_wave"), RankOf(arms_up, "plain_walk"));
  const std::vector<QueryHit> legs_up = query(1, 10);
  EXPECT_LT(RankOf(legs_up, "plain_walk"), RankOf(legs_up, "plain_wave"));
  // Only the arms: the waving arms are what the two share.
  const std::vector<QueryHit> arms_only = query(1, 0);
  ASSERT_EQ(arms_only.size(), 2u);
  EXPECT_EQ(arms_only[0].motion, "plain_wave");
  // The part distances say why: the wave's arms are closer, the walk's legs.
  auto part = [](const std::vector<QueryHit>& h, const std::string& m, BodyPart p) {
    return h[RankOf(h, m)].part_distances[static_cast<int>(p)];
  };
  EXPECT_LT(part(arms_up, "plain_wave", BodyPart::kRightArm) +
                part(arms_up, "plain_wave", BodyPart::kLeftArm),
            part(arms_up, "plain_walk", BodyPart::kRightArm) +
                part(arms_up, "plain_walk", BodyPart::kLeftArm));
  EXPECT_LT(part(arms_up, "plain_walk", BodyPart::kLeftLeg) +
                part(arms_up, "plain_walk", BodyPart::kRightLeg),
            part(arms_up, "plain_wave", BodyPart::kLeftLeg) +
                part(arms_up, "plain_wave", BodyPart::kRightLeg));
}

// Mean over queries (motions whose label has another member) of average
// precision, ranking every other stored motion with QueryByMotion.
double MeanAveragePrecision(MotionStore* store,
                            const std::map<std::string, std::string>& labels,
                            bool mirror = false) {
  std::map<std::string, int> count;
  for (const auto& [name, label] : labels) ++count[label];
  double sum = 0;
  int queries = 0;
  for (const auto& [name, label] : labels) {
    const int relevant = count[label] - 1;
    if (relevant < 1) continue;
    QueryOptions q;
    q.k = static_cast<int>(labels.size());
    q.mirror = mirror;
    std::vector<QueryHit> hits;
    Status st = store->QueryByMotion(name, -1, q, &hits);
    EXPECT_TRUE(st.ok()) << st.ToString();
    // A motion counts once, at its nearest hit (another span of it may
    // follow, as retrieval_bench also ranks motions by their nearest span).
    std::set<std::string> ranked;
    double found = 0, ap = 0;
    for (const QueryHit& h : hits) {
      if (!ranked.insert(h.motion).second) continue;
      if (labels.at(h.motion) != label) continue;
      found += 1;
      ap += found / ranked.size();
    }
    sum += ap / relevant;
    ++queries;
  }
  return queries ? sum / queries : 0.0;
}

// The synthetic styles, three files each (tempo and amplitude across the
// style's range), labelled by style.
void IngestSynthStyles(MotionStore* store, std::map<std::string, std::string>* labels) {
  for (const std::string& style : SynthStyles())
    for (int i = 0; i < 3; ++i) {
      SynthStyleInfo info;
      ASSERT_TRUE(GetSynthStyleInfo(style, &info).ok());
      // Tempo and amplitude vary across the style's range, as in a corpus.
      const double t = (i + 0.5) / 3.0;
      const double tempo = info.min_tempo_hz + t * (info.max_tempo_hz - info.min_tempo_hz);
      const double stride = info.nominal_stride * (0.85 + 0.15 * i);
      std::string text;
      ASSERT_TRUE(GenerateSynthBvh(style, tempo, stride, 3.5, 60, 100 + 7 * i, &text).ok());
      Motion m;
      const std::string name = style + "_" + std::to_string(i);
      ASSERT_TRUE(ParseMotion(text, name + ".bvh", ReadOptions(), &m).ok());
      Ingest(store, m, style);
      (*labels)[name] = style;
    }
}

TEST(RetrievalTest, SyntheticStylesMapFloor) {
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(":memory:", &store).ok());
  std::map<std::string, std::string> labels;
  IngestSynthStyles(store.get(), &labels);
  const double map = MeanAveragePrecision(store.get(), labels);
  std::printf("synthetic styles mAP = %.3f\n", map);
  EXPECT_GE(map, kSyntheticMapFloor);
  // Waves and kicks use a random side: mirrored matching finds the others.
  const double mirror_map = MeanAveragePrecision(store.get(), labels, true);
  std::printf("synthetic styles mAP with mirror = %.3f\n", mirror_map);
  EXPECT_GE(mirror_map, kSyntheticMirrorMapFloor);
}

TEST(RetrievalTest, RealCmuClipsMapFloor) {
  MOTIONDB_REQUIRE_DATA();
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(":memory:", &store).ok());
  const std::vector<std::pair<std::string, std::string>> clips = {
      {"cmu_asfamc_terryum/64_01.amc", "golf_swing"},
      {"cmu_asfamc_terryum/64_02.amc", "golf_swing"},
      {"cmu_asfamc_terryum/64_03.amc", "golf_swing"},
      {"cmu_asfamc_terryum/118_01.amc", "jump"},
      {"cmu_asfamc_terryum/118_02.amc", "jump"},
      {"cmu_asfamc_terryum/16_01.amc", "jump"},
      {"cmu_asfamc_terryum/10_01.amc", "kick"},
      {"cmu_asfamc_terryum/10_02.amc", "kick"},
      {"cmu_asfamc_terryum/10_03.amc", "kick"},
      {"cmu_asfamc_terryum/124_01.amc", "baseball_pitch"},
      {"cmu_asfamc_terryum/124_02.amc", "baseball_pitch"},
  };
  std::map<std::string, std::string> labels;
  for (const auto& [path, label] : clips) {
    Motion m;
    Status st = ReadMotionFile(testing_util::DataPath(path), ReadOptions(), &m);
    ASSERT_TRUE(st.ok()) << st.ToString();
    Ingest(store.get(), m, label);
    labels[m.name] = label;
  }
  const double map = MeanAveragePrecision(store.get(), labels);
  std::printf("real CMU clips mAP = %.3f\n", map);
  EXPECT_GE(map, kRealMapFloor);
}

TEST(RetrievalTest, OpenRecomputesFeaturesOfAnOlderLayoutFromTheNetworks) {
  const std::string path = testing_util::MakeTempDir("retrieval-v2") + "/m.db";
  StoredMotion fresh;
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(path, &store).ok());
    Ingest(store.get(), SynthMotion("wave", 4, 5, "wave_a"), "wave");
    Ingest(store.get(), SynthMotion("walk", 4, 6, "walk_a"), "walk");
    ASSERT_TRUE(store->GetMotion("wave_a", &fresh).ok());
  }
  {
    // What a version-2 database holds: no features_version, and features in
    // another layout (here: all zero).
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(db, catalog_test::kBackToVersion3, nullptr, nullptr, &err), SQLITE_OK)
        << (err ? err : "");
    const std::string sql = "ALTER TABLE segments DROP COLUMN features_version;"
                            "UPDATE segments SET features = zeroblob(" +
                            std::to_string(4 * kFeatureDims) +
                            ");"
                            "PRAGMA user_version = 2;";
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK)
        << (err ? err : "");
    sqlite3_close(db);
  }
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(path, &store).ok());
  StoredMotion got;
  ASSERT_TRUE(store->GetMotion("wave_a", &got).ok());
  ASSERT_EQ(got.segment_features.size(), fresh.segment_features.size());
  // Recomputed from the reconstruction, which is within a few mm of the
  // recording: the features agree closely with those of the ingest.
  for (int d = 0; d < kFeatureDims; ++d)
    EXPECT_NEAR(got.segment_features[0][d], fresh.segment_features[0][d], 0.15)
        << "dim " << d;
  // And the index was rebuilt from the recomputed vectors.
  QueryOptions q;
  std::vector<QueryHit> hits;
  ASSERT_TRUE(store->QueryByFeatures(fresh.segment_features[0], q, &hits).ok());
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(hits[0].motion, "wave_a");
  EXPECT_GT(hits[0].distance, 0.0);
}

// A version-3 database: segment features current, no windows and no kept
// recording. Open computes the windows from the networks' replay with the
// rhythms the segment vectors hold, and leaves the segment vectors as they
// were.
TEST(RetrievalTest, OpenAddsWindowsToAVersionThreeDatabase) {
  const std::string path = testing_util::MakeTempDir("retrieval-v3") + "/m.db";
  StoredMotion fresh;
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(path, &store).ok());
    Ingest(store.get(), SynthMotion("wave", 6, 5, "wave_a"), "wave");
    Ingest(store.get(), SynthMotion("walk", 6, 6, "walk_a"), "walk");
    ASSERT_TRUE(store->GetMotion("wave_a", &fresh).ok());
  }
  catalog_test::RawExec(path, catalog_test::kBackToVersion3);
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(path, &store).ok());
  StoredMotion got;
  ASSERT_TRUE(store->GetMotion("wave_a", &got).ok());
  EXPECT_EQ(got.segment_features, fresh.segment_features);
  EXPECT_FALSE(got.has_source);
  ASSERT_EQ(got.whole_features.size(), static_cast<size_t>(kFeatureDims));
  for (int d = 0; d < kFeatureDims; ++d)
    EXPECT_NEAR(got.whole_features[d], fresh.whole_features[d], 0.15) << "dim " << d;
  StoreStats stats;
  ASSERT_TRUE(store->Stats(&stats).ok());
  EXPECT_EQ(stats.indexed_segments, 2);
  EXPECT_GT(stats.indexed_windows, 2 * kWindowScales);
  QueryOptions q;
  std::vector<QueryHit> hits;
  ASSERT_TRUE(store->QueryByMotion("walk_a", -1, q, &hits).ok());
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(hits[0].motion, "wave_a");
  // Re-segmenting needs the recording, which a version-3 database lacks.
  ResegmentResult r;
  IngestOptions io;
  io.fit.auto_segments = true;
  Status st = store->Resegment("wave_a", io, &r);
  EXPECT_EQ(st.code(), Status::Code::kFailedPrecondition);
  EXPECT_NE(st.message().find("no kept recording"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace motiondb
