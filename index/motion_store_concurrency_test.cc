// MotionStore under threads, with no gRPC between them: one thread
// ingests, deletes and re-segments while others query, read and list. Every
// call must succeed, and afterwards the in-memory index must answer exactly
// as one rebuilt from the catalog. ThreadSanitizer runs it too
// (scripts/sanitize.sh tsan).
#include "index/motion_store.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace motiondb {
namespace {

using testing_util::SynthMotion;

IngestOptions Quick() {
  IngestOptions io;
  io.fit.satellites = 10;
  return io;
}

// Every stored motion's hits, by name, for a plain and a weighted query.
std::map<std::string, std::vector<QueryHit>> AllHits(MotionStore* store) {
  std::map<std::string, std::vector<QueryHit>> out;
  std::vector<MotionSummary> list;
  EXPECT_TRUE(store->ListMotions(&list).ok());
  QueryOptions weighted;
  weighted.k = 4;
  weighted.part_weights = {{0, 1, 3, 3, 0.5, 0.5}};
  for (const MotionSummary& m : list) {
    for (const QueryOptions& o : {QueryOptions(), weighted}) {
      std::vector<QueryHit> hits;
      EXPECT_TRUE(store->QueryByMotion(m.name, -1, o, &hits).ok()) << m.name;
      std::vector<QueryHit>& all = out[m.name];
      all.insert(all.end(), hits.begin(), hits.end());
    }
  }
  return out;
}

// The checks one reader makes on a stable motion while the writer works.
int ReadOnce(MotionStore* store, const std::string& name) {
  int failures = 0;
  std::vector<QueryHit> hits;
  if (!store->QueryByMotion(name, -1, QueryOptions(), &hits).ok()) ++failures;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits[i].motion == name) ++failures;  // the query's own motion is excluded
    if (i > 0 && hits[i].distance < hits[i - 1].distance) ++failures;
  }
  StoredMotion stored;
  if (!store->GetMotion(name, &stored).ok() || stored.name != name) ++failures;
  std::vector<MotionSummary> list;
  if (!store->ListMotions(&list).ok() || list.size() < 3) ++failures;
  StoreStats stats;
  if (!store->Stats(&stats).ok() || stats.catalog.motions < 3) ++failures;
  return failures;
}

TEST(MotionStoreConcurrencyTest, WritesBesideQueriesAndReads) {
  const std::string dir = testing_util::MakeTempDir("motiondb-store-threads");
  const std::string db = dir + "/db.sqlite";
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  const std::vector<std::string> stable = {"walker", "runner", "waver"};
  const std::vector<std::string> styles = {"walk", "run", "wave"};
  for (size_t i = 0; i < stable.size(); ++i) {
    IngestResult r;
    ASSERT_TRUE(store->Ingest(SynthMotion(styles[i], 2.0, 3 + i, stable[i]), "", Quick(), &r).ok());
  }

  std::atomic<bool> writing{true};
  std::vector<Status> writes;
  auto write = [&] {
    for (int i = 0; i < 8; ++i) {
      const std::string name = "m" + std::to_string(i);
      IngestResult r;
      writes.push_back(store->Ingest(SynthMotion(styles[i % 3], 1.5, 20 + i, name), "", Quick(), &r));
      if (i % 2 == 1) writes.push_back(store->DeleteMotion("m" + std::to_string(i - 1)));
      if (i == 4) {
        IngestOptions two = Quick();
        two.fit.cuts = {60};
        ResegmentResult rs;
        writes.push_back(store->Resegment("walker", two, &rs));
      }
    }
  };
  std::thread writer([&] {
    write();
    writing = false;
  });
  constexpr int kReaders = 2;
  std::vector<int> reads(kReaders, 0), failures(kReaders, 0);
  std::vector<std::thread> readers;
  for (int r = 0; r < kReaders; ++r) {
    readers.emplace_back([&, r] {
      while (writing.load() || reads[r] < 5) {
        failures[r] += ReadOnce(store.get(), stable[(reads[r] + r) % stable.size()]);
        ++reads[r];
      }
    });
  }
  writer.join();
  for (std::thread& t : readers) t.join();
  for (size_t i = 0; i < writes.size(); ++i)
    EXPECT_TRUE(writes[i].ok()) << "write " << i << ": " << writes[i].ToString();
  for (int r = 0; r < kReaders; ++r) EXPECT_EQ(failures[r], 0) << "reader " << r;

  std::vector<MotionSummary> list;
  ASSERT_TRUE(store->ListMotions(&list).ok());
  std::vector<std::string> names;
  for (const MotionSummary& m : list) names.push_back(m.name);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"m1", "m3", "m5", "m7", "runner", "walker", "waver"}));
  StoredMotion walker;
  ASSERT_TRUE(store->GetMotion("walker", &walker).ok());
  EXPECT_EQ(walker.model.segments.size(), 2u);

  // The index the threads left behind equals one rebuilt from the catalog.
  const auto live = AllHits(store.get());
  store.reset();
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  const auto rebuilt = AllHits(store.get());
  ASSERT_EQ(live.size(), rebuilt.size());
  for (const auto& [name, hits] : live) {
    const std::vector<QueryHit>& other = rebuilt.at(name);
    ASSERT_EQ(hits.size(), other.size()) << name;
    for (size_t i = 0; i < hits.size(); ++i) {
      EXPECT_EQ(hits[i].motion, other[i].motion) << name << " hit " << i;
      EXPECT_EQ(hits[i].start, other[i].start) << name << " hit " << i;
      EXPECT_EQ(hits[i].end, other[i].end) << name << " hit " << i;
      EXPECT_EQ(hits[i].distance, other[i].distance) << name << " hit " << i;
    }
  }
  store.reset();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

}  // namespace
}  // namespace motiondb
