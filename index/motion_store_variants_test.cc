// Mirrored and tempo-invariant queries answer exactly as a brute-force scan
// of every stored window under min(plain, mirrored) distance (the plain
// variant on a tie), on tempo-free vectors when asked, followed by the
// same greedy merging of overlapping windows and the k/offset cut.
#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/features/features.h"
#include "core/features/window_features.h"
#include "index/catalog_test_util.h"
#include "index/motion_store.h"
#include "index/query_reference_test_util.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

// Random motions of 20 segments (8.3 s): windows at every scale, random
// features with some parts absent (zeros), some windows the mirror of
// another so that mirrored matches are exact.
void FillCatalog(const std::string& db, std::vector<MotionIndexEntry>* entries) {
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 1.0f);
  {
    std::unique_ptr<Catalog> catalog = catalog_test::OpenOrDie(db);
    for (int i = 0; i < 12; ++i) {
      StoredMotion m = catalog_test::MakeMotion("m" + std::to_string(i), "h" + std::to_string(i),
                                                20, 100 + i);
      m.label = i % 3 == 0 ? "run" : "walk";
      for (int s = 0; s < kWindowScales; ++s) {
        std::vector<float>& w = m.window_features[s];
        for (float& v : w) v = n(rng);
        for (size_t row = 0; row * kFeatureDims < w.size(); ++row) {
          float* f = w.data() + row * kFeatureDims;
          if (rng() % 4 == 0) std::fill(f + 6, f + 9, 0.0f);  // no left arm
          if (row > 0 && rng() % 5 == 0) {
            std::vector<float> prev(f - kFeatureDims, f);
            const std::vector<float> mirrored = MirrorFeatures(prev);
            std::copy(mirrored.begin(), mirrored.end(), f);
          }
        }
      }
      ASSERT_TRUE(catalog->PutMotion(&m).ok());
    }
    ASSERT_TRUE(catalog->ForEachMotionIndex([&](const MotionIndexEntry& e) {
                         entries->push_back(e);
                       }).ok());
  }
}

std::vector<float> Variant(const std::vector<float>& v, bool mirrored, bool tempo) {
  const std::vector<float> m = mirrored ? MirrorFeatures(v) : v;
  return tempo ? TempoFreeFeatures(m) : m;
}

// Brute force over every window of every scale.
std::vector<QueryHit> Reference(const std::vector<MotionIndexEntry>& entries,
                                const std::vector<float>& query, const QueryOptions& o) {
  std::vector<QueryHit> all;
  for (int s = 0; s < kWindowScales; ++s) {
    auto index = NewBruteForceIndex();
    std::map<int64_t, const MotionIndexEntry*> by_id;
    for (const MotionIndexEntry& e : entries) {
      if (!o.label_filter.empty() && e.label != o.label_filter) continue;
      by_id[e.id] = &e;
      const std::vector<float>& w = e.window_features[s];
      for (size_t i = 0; i * kFeatureDims < w.size(); ++i) {
        const std::vector<float> row(w.begin() + i * kFeatureDims,
                                     w.begin() + (i + 1) * kFeatureDims);
        EXPECT_TRUE(index->Add({e.id, static_cast<int>(i)},
                               o.tempo_invariant ? TempoFreeFeatures(row) : row).ok());
      }
    }
    SearchParams p;
    p.k = static_cast<int>(index->size());
    p.part_weights = o.part_weights;
    std::vector<SegmentHit> plain, mirrored;
    EXPECT_TRUE(index->Search(Variant(query, false, o.tempo_invariant), p, &plain).ok());
    if (o.mirror) {
      EXPECT_TRUE(index->Search(Variant(query, true, o.tempo_invariant), p, &mirrored).ok());
    }
    std::map<std::pair<int64_t, int>, QueryHit> best;
    for (const std::vector<SegmentHit>* list : {&plain, &mirrored}) {
      for (const SegmentHit& h : *list) {
        const MotionIndexEntry& e = *by_id.at(h.key.motion_id);
        const FrameSpan span = WindowSpanAt(e.frames, e.fps, s, h.key.segment);
        QueryHit q;
        q.motion = e.name;
        q.distance = h.distance;
        q.part_distances = h.part_distances;
        q.start = span.start;
        q.end = span.end;
        q.mirrored = list == &mirrored;
        auto [it, inserted] = best.emplace(std::make_pair(h.key.motion_id, h.key.segment), q);
        if (!inserted && q.distance < it->second.distance) it->second = q;
      }
    }
    for (const auto& [key, q] : best) all.push_back(q);
  }
  return testing_util::MergeAndPage(std::move(all), o);
}

std::string Describe(const std::vector<QueryHit>& hits) {
  std::string s;
  for (const QueryHit& h : hits)
    s += h.motion + " [" + std::to_string(h.start) + ", " + std::to_string(h.end) + ") " +
         std::to_string(h.distance) + (h.mirrored ? " mirrored" : "") + "\n";
  return s;
}

TEST(MotionStoreVariantsTest, MirrorAndTempoQueriesEqualBruteForce) {
  const std::string db = testing_util::MakeTempDir("motion-store-variants") + "/m.db";
  std::vector<MotionIndexEntry> entries;
  FillCatalog(db, &entries);
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::uniform_real_distribution<double> weight(0.0, 3.0);
  int mirrored_hits = 0;
  for (int trial = 0; trial < 40; ++trial) {
    // Stored windows (exact mirrored matches) and random vectors.
    std::vector<float> query(kFeatureDims);
    if (trial % 2 == 0) {
      const std::vector<float>& w = entries[trial % entries.size()].window_features[trial % 3];
      query.assign(w.begin(), w.begin() + kFeatureDims);
    } else {
      for (float& v : query) v = n(rng);
    }
    QueryOptions o;
    o.k = 1 + static_cast<int>(rng() % 8);
    o.offset = static_cast<int>(rng() % 4);
    for (double& w : o.part_weights) w = rng() % 5 == 0 ? 0.0 : weight(rng);
    if (trial % 7 == 3) o.label_filter = "run";
    for (int variant = 0; variant < 4; ++variant) {
      o.mirror = variant & 1;
      o.tempo_invariant = variant & 2;
      std::vector<QueryHit> got;
      ASSERT_TRUE(store->QueryByFeatures(query, o, &got).ok());
      const std::vector<QueryHit> want = Reference(entries, query, o);
      ASSERT_EQ(got.size(), want.size()) << "trial " << trial << " variant " << variant;
      for (size_t i = 0; i < got.size(); ++i) {
        const QueryHit& a = got[i];
        const QueryHit& b = want[i];
        EXPECT_TRUE(a.motion == b.motion && a.distance == b.distance && a.start == b.start &&
                    a.end == b.end && a.part_distances == b.part_distances &&
                    a.mirrored == b.mirrored)
            << "trial " << trial << " variant " << variant << " hit " << i << "\ngot:\n"
            << Describe(got) << "want:\n" << Describe(want);
        mirrored_hits += a.mirrored;
        EXPECT_TRUE(o.mirror || !a.mirrored);
      }
    }
  }
  EXPECT_GT(mirrored_hits, 20);  // the mirrored variant was exercised
}

}  // namespace
}  // namespace motiondb
