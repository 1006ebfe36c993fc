// Mirrored and tempo-invariant queries on real recordings: a left kick
// (a right-kick recording mirrored) finds the right kicks when asked, and a
// clip played 1.5x as fast still finds its source when asked.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/base/motion_edit.h"
#include "core/features/features.h"
#include "core/io/motion_io.h"
#include "index/motion_store.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

struct Clip {
  std::string path;
  std::string label;
};

Motion ReadOrDie(const std::string& path) {
  Motion m;
  Status st = ReadMotionFile(testing_util::DataPath(path), ReadOptions(), &m);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return m;
}

void IngestAll(MotionStore* store, const std::vector<Clip>& clips) {
  for (const Clip& c : clips) {
    IngestOptions io;
    io.label = c.label;
    IngestResult r;
    Status st = store->Ingest(ReadOrDie(c.path), "", io, &r);
    ASSERT_TRUE(st.ok()) << c.path << ": " << st.ToString();
  }
}

void Print(const char* what, const std::vector<QueryHit>& hits) {
  std::printf("%s:\n", what);
  for (const QueryHit& h : hits)
    std::printf("  %-10s %-16s %8.4f%s\n", h.motion.c_str(), h.label.c_str(), h.distance,
                h.mirrored ? " mirrored" : "");
}

// Whole-recording amplitude (dim 1) of a part's block.
double Amplitude(const Motion& m, BodyPart part) {
  SegmentModel whole;
  whole.end = m.frames();
  std::vector<float> f;
  EXPECT_TRUE(ComputeSegmentFeatures(m, whole, &f).ok());
  return f[static_cast<int>(part) * kFeaturesPerPart + 1];
}

const std::vector<Clip>& Others() {
  static const std::vector<Clip> clips = {
      {"cmu_asfamc_terryum/118_01.amc", "jump"},
      {"cmu_asfamc_terryum/118_02.amc", "jump"},
      {"cmu_asfamc_terryum/16_01.amc", "jump"},
      {"cmu_asfamc_terryum/64_01.amc", "golf_swing"},
      {"cmu_asfamc_terryum/64_02.amc", "golf_swing"},
      {"cmu_asfamc_terryum/124_01.amc", "baseball_pitch"},
      {"cmu_asfamc_terryum/124_02.amc", "baseball_pitch"},
  };
  return clips;
}

TEST(RetrievalVariantsTest, MirroredLeftKickRanksRightKicksFirst) {
  MOTIONDB_REQUIRE_DATA();
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(":memory:", &store).ok());
  IngestAll(store.get(), Others());
  IngestAll(store.get(), {{"cmu_asfamc_terryum/10_02.amc", "kick"},
                          {"cmu_asfamc_terryum/10_03.amc", "kick"},
                          {"cmu_asfamc_terryum/10_05.amc", "kick"},
                          {"cmu_asfamc_terryum/10_06.amc", "kick"}});
  // 10_01 kicks with the right leg; its mirror image is a left kick.
  const Motion right_kick = ReadOrDie("cmu_asfamc_terryum/10_01.amc");
  Motion left_kick;
  ASSERT_TRUE(MirrorMotion(right_kick, &left_kick).ok());
  // The kicking leg moves most.
  EXPECT_GT(Amplitude(right_kick, BodyPart::kRightLeg), Amplitude(right_kick, BodyPart::kLeftLeg));
  EXPECT_GT(Amplitude(left_kick, BodyPart::kLeftLeg), Amplitude(left_kick, BodyPart::kRightLeg));
  QueryOptions o;
  o.k = 6;
  std::vector<QueryHit> plain, mirrored;
  ASSERT_TRUE(store->QueryByClip(left_kick, o, &plain).ok());
  o.mirror = true;
  ASSERT_TRUE(store->QueryByClip(left_kick, o, &mirrored).ok());
  Print("left kick", plain);
  Print("left kick, mirror", mirrored);
  // Measured: plain, the four right kicks at 4.5 to 6.1 (same subject,
  // the wrong leg); mirrored, at 0.85 to 3.4, every one matched mirrored.
  ASSERT_GE(mirrored.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(mirrored[i].label, "kick") << i;
    EXPECT_TRUE(mirrored[i].mirrored) << mirrored[i].motion;
    for (const QueryHit& p : plain) {
      if (p.motion == mirrored[i].motion) {
        EXPECT_LT(mirrored[i].distance, p.distance) << p.motion;
      }
    }
  }
  ASSERT_FALSE(plain.empty());
  EXPECT_LT(mirrored[0].distance, 0.5 * plain[0].distance);
  for (const QueryHit& p : plain) EXPECT_FALSE(p.mirrored);
}

TEST(RetrievalVariantsTest, ClipAtOneAndAHalfTimesTheTempoFindsItsSource) {
  MOTIONDB_REQUIRE_DATA();
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(":memory:", &store).ok());
  IngestAll(store.get(), Others());
  IngestAll(store.get(), {{"cmu_bvh_bvh11_131/131_01.bvh", "walk"},
                          {"cmu_bvh_bvh11_131/131_02.bvh", "walk"},
                          {"cmu_bvh_bvh11_131/131_03.bvh", "hop"},
                          {"cmu_asfamc_terryum/10_01.amc", "kick"},
                          {"cmu_asfamc_terryum/10_02.amc", "kick"}});
  // Measured: with the option the source is first at 0.00 to 0.11 for the
  // ASF/AMC clips and 131_01 and 131_03 (0.03, 0.33), at 3.75 for 131_02;
  // without it the source is first here too, at 0.49 to 5.7.
  for (const char* source : {"cmu_bvh_bvh11_131/131_01.bvh", "cmu_bvh_bvh11_131/131_02.bvh",
                             "cmu_bvh_bvh11_131/131_03.bvh", "cmu_asfamc_terryum/64_01.amc",
                             "cmu_asfamc_terryum/10_01.amc", "cmu_asfamc_terryum/118_01.amc"}) {
    const Motion recording = ReadOrDie(source);
    Motion faster;
    ASSERT_TRUE(RetimeMotion(recording, 1.5, &faster).ok());
    QueryOptions o;
    o.k = 4;
    std::vector<QueryHit> plain, tempo;
    ASSERT_TRUE(store->QueryByClip(faster, o, &plain).ok());
    o.tempo_invariant = true;
    ASSERT_TRUE(store->QueryByClip(faster, o, &tempo).ok());
    std::printf("source %s\n", source);
    Print("1.5x", plain);
    Print("1.5x, tempo-invariant", tempo);
    ASSERT_FALSE(tempo.empty());
    EXPECT_EQ(tempo[0].motion, recording.name) << source;
    for (const QueryHit& p : plain) {
      if (p.motion == recording.name) {
        EXPECT_LT(tempo[0].distance, p.distance) << source;
      }
    }
  }
}

}  // namespace
}  // namespace motiondb
