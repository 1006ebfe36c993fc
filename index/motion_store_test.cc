// MotionStore tests: a query by a stored motion answers exactly as a query
// by that motion's stored features (it searches with in-memory copies of
// them), through deletes and reopening; Stats while ingesting.
#include "index/motion_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/features.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

// A quick fit with two segments.
IngestOptions QuickTwoSegments(const Motion& m) {
  IngestOptions io;
  io.fit.satellites = 25;
  io.fit.cuts = {m.frames() / 2};
  return io;
}

void IngestOrDie(MotionStore* store, const Motion& m, const IngestOptions& io) {
  IngestResult r;
  Status st = store->Ingest(m, "", io, &r);
  ASSERT_TRUE(st.ok()) << m.name << ": " << st.ToString();
}

bool HitsEqual(const QueryHit& a, const QueryHit& b) {
  return a.motion == b.motion && a.segment == b.segment &&
         a.distance == b.distance && a.label == b.label &&
         a.part_distances == b.part_distances;
}

std::string Describe(const std::vector<QueryHit>& hits) {
  std::string s;
  for (const QueryHit& h : hits)
    s += h.motion + "#" + std::to_string(h.segment) + " " +
         std::to_string(h.distance) + "\n";
  return s;
}

// What QueryByMotion(name, segment) must return, from queries by the
// stored features (read from the catalog): the motion's own segments left
// out, best hit per (motion, segment) over the query segments, sorted.
std::vector<QueryHit> ExpectedByFeatures(MotionStore* store, const std::string& name,
                                         int segment, const QueryOptions& options) {
  StoredMotion m;
  Status st = store->GetMotion(name, &m);
  EXPECT_TRUE(st.ok()) << st.ToString();
  QueryOptions all = options;
  all.k = 100000;  // every segment: nothing is cut off before merging
  all.offset = 0;
  std::map<std::pair<std::string, int>, QueryHit> best;
  for (int s = 0; s < static_cast<int>(m.segment_features.size()); ++s) {
    if (segment >= 0 && s != segment) continue;
    std::vector<QueryHit> hits;
    st = store->QueryByFeatures(m.segment_features[s], all, &hits);
    EXPECT_TRUE(st.ok()) << st.ToString();
    for (const QueryHit& h : hits) {
      if (h.motion == name) continue;
      auto key = std::make_pair(h.motion, h.segment);
      auto it = best.find(key);
      if (it == best.end() || h.distance < it->second.distance) best[key] = h;
    }
  }
  std::vector<QueryHit> merged;
  for (auto& [key, h] : best) merged.push_back(h);
  std::sort(merged.begin(), merged.end(), [](const QueryHit& a, const QueryHit& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    if (a.motion != b.motion) return a.motion < b.motion;
    return a.segment < b.segment;
  });
  std::vector<QueryHit> page;
  for (size_t i = options.offset; i < merged.size() &&
                                  i < static_cast<size_t>(options.offset + options.k);
       ++i)
    page.push_back(merged[i]);
  return page;
}

// Every stored motion, whole and per segment, under three option sets.
void ExpectQueryByMotionMatchesFeatures(MotionStore* store) {
  std::vector<MotionSummary> list;
  ASSERT_TRUE(store->ListMotions(&list).ok());
  ASSERT_FALSE(list.empty());
  QueryOptions plain;
  plain.k = 5;
  QueryOptions weighted;
  weighted.k = 3;
  weighted.offset = 1;
  weighted.part_weights = {{0, 0.5, 2, 2, 1, 0}};
  QueryOptions filtered = weighted;
  filtered.label_filter = "walk";
  for (const MotionSummary& m : list) {
    ASSERT_EQ(m.segments, 2) << m.name;
    for (const QueryOptions& options : {plain, weighted, filtered}) {
      for (int segment = -1; segment < m.segments; ++segment) {
        std::vector<QueryHit> got;
        Status st = store->QueryByMotion(m.name, segment, options, &got);
        ASSERT_TRUE(st.ok()) << st.ToString();
        const std::vector<QueryHit> want =
            ExpectedByFeatures(store, m.name, segment, options);
        ASSERT_EQ(got.size(), want.size())
            << m.name << " segment " << segment << "\ngot:\n" << Describe(got)
            << "want:\n" << Describe(want);
        for (size_t i = 0; i < got.size(); ++i)
          EXPECT_TRUE(HitsEqual(got[i], want[i]))
              << m.name << " segment " << segment << " hit " << i << "\ngot:\n"
              << Describe(got) << "want:\n" << Describe(want);
      }
    }
  }
}

TEST(MotionStoreTest, QueryByMotionEqualsQueryByItsStoredFeatures) {
  const std::string dir = testing_util::MakeTempDir("motion-store-query");
  const std::string db = dir + "/motions.db";
  const std::vector<std::pair<std::string, std::string>> corpus = {
      {"walk", "walk_a"}, {"walk", "walk_b"}, {"run", "run_a"},
      {"wave", "wave_a"}, {"walk", "walk_c"}, {"jump", "jump_a"}};
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db, &store).ok());
    uint64_t seed = 1;
    for (const auto& [style, name] : corpus) {
      Motion m = SynthMotion(style, 2.0, seed++, name);
      IngestOptions io = QuickTwoSegments(m);
      io.label = style;
      IngestOrDie(store.get(), m, io);
    }
    ExpectQueryByMotionMatchesFeatures(store.get());

    // A deleted motion is gone from queries by name and from the hits.
    ASSERT_TRUE(store->DeleteMotion("walk_b").ok());
    std::vector<QueryHit> hits;
    Status st = store->QueryByMotion("walk_b", -1, QueryOptions(), &hits);
    EXPECT_EQ(st.code(), Status::Code::kNotFound);
    EXPECT_EQ(st.message(), "motion 'walk_b' not found");
    QueryOptions all;
    all.k = 100;
    ASSERT_TRUE(store->QueryByMotion("walk_a", -1, all, &hits).ok());
    EXPECT_EQ(hits.size(), 2u * (corpus.size() - 2));
    for (const QueryHit& h : hits) EXPECT_NE(h.motion, "walk_b");
    ExpectQueryByMotionMatchesFeatures(store.get());

    st = store->QueryByMotion("walk_a", 2, QueryOptions(), &hits);
    EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
    EXPECT_EQ(st.message(), "segment 2 out of range: motion 'walk_a' has 2 segments");

    // The name is free again and the new motion is queryable at once.
    Motion again = SynthMotion("run", 2.0, 99, "walk_b");
    IngestOptions io = QuickTwoSegments(again);
    io.label = "run";
    IngestOrDie(store.get(), again, io);
    ExpectQueryByMotionMatchesFeatures(store.get());
  }
  // Reopening rebuilds the in-memory features from the catalog.
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  ExpectQueryByMotionMatchesFeatures(store.get());
  std::vector<QueryHit> hits;
  EXPECT_EQ(store->QueryByMotion("nobody", 0, QueryOptions(), &hits).code(),
            Status::Code::kNotFound);
}

// Stats runs its integrity_check on a connection of its own; ingests
// running meanwhile must not make it fail (nor it them).
TEST(MotionStoreTest, StatsWhileIngesting) {
  const std::string dir = testing_util::MakeTempDir("motion-store-stats");
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(dir + "/motions.db", &store).ok());
  constexpr int kMotions = 8;
  std::vector<Motion> motions;
  for (int i = 0; i < kMotions; ++i)
    motions.push_back(SynthMotion("walk", 1.0, 10 + i, "m" + std::to_string(i)));
  std::atomic<bool> done{false};
  std::vector<Status> ingest_status(kMotions);
  std::thread writer([&] {
    for (int i = 0; i < kMotions; ++i) {
      IngestOptions io;
      io.fit.satellites = 10;
      IngestResult r;
      ingest_status[i] = store->Ingest(motions[i], "h" + std::to_string(i), io, &r);
    }
    done = true;
  });
  int calls = 0;
  int64_t last_motions = 0;
  while (!done || calls == 0) {
    StoreStats stats;
    Status st = store->Stats(&stats);
    ASSERT_TRUE(st.ok()) << st.ToString();
    EXPECT_EQ(stats.catalog.integrity, "ok");
    EXPECT_GE(stats.catalog.motions, last_motions);  // snapshots move forward
    EXPECT_EQ(stats.catalog.segments, stats.catalog.motions);
    last_motions = stats.catalog.motions;
    ++calls;
  }
  writer.join();
  for (int i = 0; i < kMotions; ++i)
    EXPECT_TRUE(ingest_status[i].ok()) << i << ": " << ingest_status[i].ToString();
  StoreStats stats;
  ASSERT_TRUE(store->Stats(&stats).ok());
  EXPECT_EQ(stats.catalog.motions, kMotions);
  EXPECT_EQ(stats.indexed_segments, kMotions);
  EXPECT_EQ(stats.catalog.integrity, "ok");
  EXPECT_GT(stats.catalog.db_bytes, 0);
  EXPECT_EQ(stats.catalog.schema_version, 3);
  RecordProperty("stats_calls", calls);
}

// The fit runner gets the fit exactly once and the stored result is the
// one it computed, on whichever thread it ran.
TEST(MotionStoreTest, FitRunnerRunsTheFitElsewhere) {
  const std::string dir = testing_util::MakeTempDir("motion-store-runner");
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(dir + "/motions.db", &store).ok());
  Motion m = SynthMotion("wave", 1.5, 5, "waver");
  IngestOptions io = QuickTwoSegments(m);
  int runs = 0;
  std::thread::id fit_thread;
  io.fit_runner = [&](const std::function<Status()>& fit) {
    ++runs;
    Status st;
    std::thread t([&] {
      fit_thread = std::this_thread::get_id();
      st = fit();
    });
    t.join();
    return st;
  };
  IngestResult r;
  Status st = store->Ingest(m, "", io, &r);
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(runs, 1);
  EXPECT_NE(fit_thread, std::this_thread::get_id());
  EXPECT_EQ(r.model.segments.size(), 2u);
  ExpectQueryByMotionMatchesFeatures(store.get());

  // A failing runner fails the ingest and stores nothing.
  Motion other = SynthMotion("walk", 1.5, 6, "walker");
  io = QuickTwoSegments(other);
  io.fit_runner = [](const std::function<Status()>&) {
    return Status::ResourceExhausted("no fit thread");
  };
  st = store->Ingest(other, "", io, &r);
  EXPECT_EQ(st.code(), Status::Code::kResourceExhausted);
  StoredMotion stored;
  EXPECT_EQ(store->GetMotion("walker", &stored).code(), Status::Code::kNotFound);
}

}  // namespace
}  // namespace motiondb
