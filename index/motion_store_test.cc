// MotionStore tests: every query answers exactly as a brute-force scan of
// every stored window followed by greedy merging of overlapping windows of
// one motion, through deletes, re-segmenting and reopening; spans; Stats
// while ingesting; re-segmenting from the kept recording.
#include "index/motion_store.h"
#include "index/query_reference_test_util.h"

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/features/features.h"
#include "core/base/motion_edit.h"
#include "core/features/window_features.h"
#include "core/io/content_hash.h"
#include "index/catalog_test_util.h"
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
  return a.motion == b.motion && a.segment == b.segment && a.distance == b.distance &&
         a.label == b.label && a.part_distances == b.part_distances && a.start == b.start &&
         a.end == b.end;
}

std::string Describe(const std::vector<QueryHit>& hits) {
  std::string s;
  for (const QueryHit& h : hits)
    s += h.motion + "#" + std::to_string(h.segment) + " [" + std::to_string(h.start) + ", " +
         std::to_string(h.end) + ") " + std::to_string(h.distance) + "\n";
  return s;
}

// What a query must return, from every window in the catalog at `db`
// scored by brute force, sorted by (distance, motion, start, end) and
// merged greedily: a window overlapping a kept one of its motion is left
// out.
std::vector<QueryHit> Reference(const std::string& db, const std::vector<float>& query,
                                const std::vector<int>& scales, const std::string& exclude,
                                const QueryOptions& o) {
  std::unique_ptr<Catalog> catalog;
  EXPECT_TRUE(Catalog::Open(db, &catalog).ok());
  std::vector<MotionIndexEntry> entries;
  EXPECT_TRUE(catalog->ForEachMotionIndex([&](const MotionIndexEntry& e) {
                       entries.push_back(e);
                     }).ok());
  std::vector<QueryHit> all;
  for (int s : scales) {
    auto index = NewBruteForceIndex();
    for (const MotionIndexEntry& e : entries) {
      if (e.name == exclude || (!o.label_filter.empty() && e.label != o.label_filter)) continue;
      const std::vector<float>& w = e.window_features[s];
      for (size_t i = 0; i * kFeatureDims < w.size(); ++i)
        EXPECT_TRUE(index->Add({e.id, static_cast<int>(i)},
                               std::vector<float>(w.begin() + i * kFeatureDims,
                                                  w.begin() + (i + 1) * kFeatureDims))
                        .ok());
    }
    if (index->size() == 0) continue;
    SearchParams p;
    p.k = static_cast<int>(index->size());
    p.part_weights = o.part_weights;
    std::vector<SegmentHit> hits;
    EXPECT_TRUE(index->Search(query, p, &hits).ok());
    for (const SegmentHit& h : hits) {
      const MotionIndexEntry& e = *std::find_if(
          entries.begin(), entries.end(), [&](const MotionIndexEntry& x) { return x.id == h.key.motion_id; });
      const FrameSpan span = WindowSpanAt(e.frames, e.fps, s, h.key.segment);
      QueryHit q;
      q.motion = e.name;
      q.label = e.label;
      q.distance = h.distance;
      q.part_distances = h.part_distances;
      q.start = span.start;
      q.end = span.end;
      int best = -1;
      for (size_t g = 0; g < e.segment_starts.size(); ++g) {
        const int end = g + 1 < e.segment_starts.size() ? e.segment_starts[g + 1] : e.frames;
        const int overlap = std::min(span.end, end) - std::max(span.start, e.segment_starts[g]);
        if (overlap > best) {
          best = overlap;
          q.segment = static_cast<int>(g);
        }
      }
      all.push_back(q);
    }
  }
  return testing_util::MergeAndPage(std::move(all), o);
}

// Every stored motion, whole and per segment, under three option sets,
// against Reference with the stored vectors and the query's scales.
void ExpectQueriesMatchReference(MotionStore* store, const std::string& db) {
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
    StoredMotion stored;
    ASSERT_TRUE(store->GetMotion(m.name, &stored).ok());
    for (const QueryOptions& options : {plain, weighted, filtered}) {
      for (int segment = -1; segment < m.segments; ++segment) {
        std::vector<QueryHit> got;
        Status st = store->QueryByMotion(m.name, segment, options, &got);
        ASSERT_TRUE(st.ok()) << st.ToString();
        const SegmentModel* seg = segment < 0 ? nullptr : &stored.model.segments[segment];
        const double seconds = (seg ? seg->frames() : stored.frames) / stored.fps;
        const std::vector<QueryHit> want =
            Reference(db, seg ? stored.segment_features[segment] : stored.whole_features,
                      QueryScales(seconds), m.name, options);
        ASSERT_EQ(got.size(), want.size()) << m.name << " segment " << segment << "\ngot:\n"
                                           << Describe(got) << "want:\n" << Describe(want);
        for (size_t i = 0; i < got.size(); ++i)
          EXPECT_TRUE(HitsEqual(got[i], want[i]))
              << m.name << " segment " << segment << " hit " << i << "\ngot:\n"
              << Describe(got) << "want:\n" << Describe(want);
      }
    }
  }
}

TEST(MotionStoreTest, QueriesEqualABruteForceScanOfEveryWindow) {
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
      Motion m = SynthMotion(style, 2.0 + seed, seed, name);
      ++seed;
      IngestOptions io = QuickTwoSegments(m);
      io.label = style;
      IngestOrDie(store.get(), m, io);
    }
    ExpectQueriesMatchReference(store.get(), db);

    // A deleted motion is gone from queries by name and from the hits.
    ASSERT_TRUE(store->DeleteMotion("walk_b").ok());
    std::vector<QueryHit> hits;
    Status st = store->QueryByMotion("walk_b", -1, QueryOptions(), &hits);
    EXPECT_EQ(st.code(), Status::Code::kNotFound);
    EXPECT_EQ(st.message(), "motion 'walk_b' not found");
    QueryOptions all;
    all.k = 1000;
    ASSERT_TRUE(store->QueryByMotion("walk_a", -1, all, &hits).ok());
    for (const QueryHit& h : hits) EXPECT_NE(h.motion, "walk_b");
    ExpectQueriesMatchReference(store.get(), db);

    st = store->QueryByMotion("walk_a", 2, QueryOptions(), &hits);
    EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
    EXPECT_EQ(st.message(), "segment 2 out of range: motion 'walk_a' has 2 segments");

    // The name is free again and the new motion is queryable at once.
    Motion again = SynthMotion("run", 2.5, 99, "walk_b");
    IngestOptions io = QuickTwoSegments(again);
    io.label = "run";
    IngestOrDie(store.get(), again, io);
    ExpectQueriesMatchReference(store.get(), db);
  }
  // Reopening rebuilds the in-memory features from the catalog.
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  ExpectQueriesMatchReference(store.get(), db);
  std::vector<QueryHit> hits;
  EXPECT_EQ(store->QueryByMotion("nobody", 0, QueryOptions(), &hits).code(),
            Status::Code::kNotFound);
}

// Hits lie inside their motion, one motion never has two overlapping hits,
// and a query shorter than a second is refused naming the minimum.
TEST(MotionStoreTest, HitsCarryDisjointSpansAndShortQueriesAreRefused) {
  const std::string dir = testing_util::MakeTempDir("motion-store-spans");
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(dir + "/motions.db", &store).ok());
  for (int i = 0; i < 3; ++i) {
    Motion m = SynthMotion(i == 1 ? "wave" : "walk", 12.0, 30 + i, "long" + std::to_string(i));
    IngestOptions io;
    io.fit.satellites = 25;
    IngestOrDie(store.get(), m, io);
  }
  Motion clip = SynthMotion("walk", 3.0, 77, "clip");
  QueryOptions o;
  o.k = 50;
  std::vector<QueryHit> hits;
  ASSERT_TRUE(store->QueryByClip(clip, o, &hits).ok());
  ASSERT_FALSE(hits.empty());
  for (size_t i = 0; i < hits.size(); ++i) {
    const QueryHit& h = hits[i];
    EXPECT_LT(h.start, h.end);
    EXPECT_GE(h.start, 0);
    EXPECT_LE(h.end, 12 * 60);
    EXPECT_DOUBLE_EQ(h.start_s, h.start / 60.0);
    EXPECT_DOUBLE_EQ(h.end_s, h.end / 60.0);
    if (i > 0) {
      EXPECT_LE(hits[i - 1].distance, h.distance);
    }
    for (size_t j = 0; j < i; ++j)
      EXPECT_FALSE(hits[j].motion == h.motion && hits[j].start < h.end && h.start < hits[j].end)
          << Describe(hits);
  }
  // A 3 s clip is matched by windows of 2 and 4 s.
  EXPECT_TRUE(hits[0].end - hits[0].start == 120 || hits[0].end - hits[0].start == 240);
  Motion tiny;
  ASSERT_TRUE(SliceMotion(clip, 0, 50, &tiny).ok());
  Status st = store->QueryByClip(tiny, o, &hits);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("0.83 s (50 frames at 60 fps)"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("minimum query length of 1 s"), std::string::npos) << st.message();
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
  // A 1 s motion has one window at every scale.
  EXPECT_EQ(stats.indexed_windows, kMotions * kWindowScales);
  EXPECT_EQ(stats.catalog.integrity, "ok");
  EXPECT_GT(stats.catalog.db_bytes, 0);
  EXPECT_EQ(stats.catalog.schema_version, 7);
  RecordProperty("stats_calls", calls);
}

// A file stored before schema version 5 (under its FNV-1a 64 hash) is
// still a skip when uploaded again, and then answers its SHA-256 too.
TEST(MotionStoreTest, ReingestingContentStoredUnderALegacyHashIsASkip) {
  const std::string dir = testing_util::MakeTempDir("motion-store-legacy-hash");
  const std::string db = dir + "/motions.db";
  const Motion m = SynthMotion("walk", 1.0, 3, "old_walk");
  const std::string file = "the uploaded file's bytes";
  IngestOptions io;
  io.fit.satellites = 10;
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db, &store).ok());
    IngestResult r;
    // What a schema-4 server stored: the FNV hash as the content hash.
    ASSERT_TRUE(store->Ingest(m, LegacyContentHash(file), io, &r).ok());
  }
  catalog_test::RawExec(db, catalog_test::kBackToVersion4);
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  std::string name;
  EXPECT_EQ(store->FindByHash(ContentHash(file), &name).code(), Status::Code::kNotFound);
  ASSERT_TRUE(store->FindByHash(LegacyContentHash(file), &name).ok());
  EXPECT_EQ(name, "old_walk");

  Motion again = m;
  again.name = "new_walk";
  IngestOptions with_legacy = io;
  with_legacy.legacy_content_hash = LegacyContentHash(file);
  IngestResult r;
  ASSERT_TRUE(store->Ingest(again, ContentHash(file), with_legacy, &r).ok());
  EXPECT_TRUE(r.skipped);
  EXPECT_EQ(r.stored_name, "old_walk");
  ASSERT_TRUE(store->FindByHash(ContentHash(file), &name).ok());
  EXPECT_EQ(name, "old_walk");
  StoreStats stats;
  ASSERT_TRUE(store->Stats(&stats).ok());
  EXPECT_EQ(stats.catalog.motions, 1);

  // Other content with the same name is not a skip by either hash.
  IngestResult other;
  with_legacy.legacy_content_hash = LegacyContentHash("other bytes");
  EXPECT_EQ(store->Ingest(m, ContentHash("other bytes"), with_legacy, &other).code(),
            Status::Code::kAlreadyExists);
}

// The fit runner gets the fit exactly once and the stored result is the
// one it computed, on whichever thread it ran.
TEST(MotionStoreTest, FitRunnerRunsTheFitElsewhere) {
  const std::string dir = testing_util::MakeTempDir("motion-store-runner");
  const std::string db = dir + "/motions.db";
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  Motion m = SynthMotion("wave", 2.5, 5, "waver");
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
  Motion second = SynthMotion("walk", 2.5, 7, "second");
  IngestOrDie(store.get(), second, QuickTwoSegments(second));
  ExpectQueriesMatchReference(store.get(), db);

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


// Open reports each stage from 0 up to its total, one motion at a time:
// recomputing only the motions whose features are stale, then indexing
// every motion. A progress error stops Open with that error, and the
// motions recomputed before it stay current.
TEST(MotionStoreTest, OpenReportsProgressUpToTheTotal) {
  const std::string db = testing_util::MakeTempDir("motion-store-progress") + "/m.db";
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db, &store).ok());
    for (int i = 0; i < 3; ++i) {
      Motion m = SynthMotion(i == 1 ? "wave" : "walk", 2.5, 40 + i, "m" + std::to_string(i));
      IngestOrDie(store.get(), m, QuickTwoSegments(m));
    }
  }
  using Stage = OpenProgress::Stage;
  std::vector<OpenProgress> calls;
  StoreOptions options;
  options.progress = [&](const OpenProgress& p) {
    calls.push_back(p);
    return Status::OK();
  };
  // Every call of `stage` in `calls`, as "done/total".
  auto counts = [&](Stage stage) {
    std::vector<std::string> out;
    for (const OpenProgress& p : calls)
      if (p.stage == stage) out.push_back(std::to_string(p.done) + "/" + std::to_string(p.total));
    return out;
  };
  const std::vector<std::string> none;
  const std::vector<std::string> three = {"0/3", "1/3", "2/3", "3/3"};
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, options, &store).ok());
  EXPECT_EQ(counts(Stage::kRecomputing), none);
  EXPECT_EQ(counts(Stage::kIndexing), three);
  store.reset();

  // Two motions of an older window layout: recomputed first, in order.
  catalog_test::RawExec(db, "UPDATE motions SET features_version = 0 WHERE name != 'm1';");
  calls.clear();
  ASSERT_TRUE(MotionStore::Open(db, options, &store).ok());
  EXPECT_EQ(counts(Stage::kRecomputing), (std::vector<std::string>{"0/2", "1/2", "2/2"}));
  EXPECT_EQ(counts(Stage::kIndexing), three);
  ASSERT_EQ(calls.size(), 7u);
  EXPECT_EQ(calls[2].stage, Stage::kRecomputing);
  EXPECT_EQ(calls[3].stage, Stage::kIndexing);
  std::vector<QueryHit> hits;
  ASSERT_TRUE(store->QueryByMotion("m0", -1, QueryOptions(), &hits).ok());
  EXPECT_FALSE(hits.empty());
  store.reset();

  // Stopped after the first recomputed motion: Open fails with the
  // callback's error; the next Open recomputes the rest (the motion that
  // was reported, at least, stayed stored), the one after nothing.
  catalog_test::RawExec(db, "UPDATE motions SET features_version = 0;");
  StoreOptions stopping;
  stopping.progress = [](const OpenProgress& p) {
    return p.done == 1 ? Status::FailedPrecondition("stop here") : Status::OK();
  };
  Status st = MotionStore::Open(db, stopping, &store);
  EXPECT_EQ(st.code(), Status::Code::kFailedPrecondition);
  EXPECT_EQ(st.message(), "stop here");
  EXPECT_EQ(store, nullptr);
  calls.clear();
  ASSERT_TRUE(MotionStore::Open(db, options, &store).ok());
  const std::vector<std::string> rest = counts(Stage::kRecomputing);
  EXPECT_LE(rest.size(), 3u);  // at most 2 of 2
  for (size_t i = 0; i < rest.size(); ++i)
    EXPECT_EQ(rest[i], std::to_string(i) + "/" + std::to_string(rest.size() - 1));
  EXPECT_EQ(counts(Stage::kIndexing), three);
  store.reset();
  calls.clear();
  ASSERT_TRUE(MotionStore::Open(db, options, &store).ok());
  EXPECT_EQ(counts(Stage::kRecomputing), none);
}

}  // namespace
}  // namespace motiondb
