// The tree indexes under concurrent adds, removes and searches, used as
// MotionStore uses them: one writer (Add, RemoveMotion, PlanMaintenance
// beside the searches, CommitMaintenance under the exclusive lock) and
// reader threads searching under the shared lock, each answer checked
// against a brute-force index kept in step. No gRPC anywhere, so
// ThreadSanitizer sees every access (scripts/sanitize.sh tsan runs it).
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <shared_mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "index/feature_index.h"

namespace motiondb {
namespace {

// Vectors around a few centres, so that trees have ties and near ties.
std::vector<float> Clustered(std::mt19937* rng) {
  std::uniform_int_distribution<int> centre(0, 7);
  std::normal_distribution<float> noise(0.f, 0.2f);
  const int c = centre(*rng);
  std::vector<float> v(kFeatureDims);
  for (int d = 0; d < kFeatureDims; ++d) v[d] = static_cast<float>((c * 7 + d) % 5) + noise(*rng);
  return v;
}

bool SameHits(const std::vector<SegmentHit>& a, const std::vector<SegmentHit>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(a[i].key == b[i].key) || a[i].distance != b[i].distance) return false;
  return true;
}

class FeatureIndexConcurrencyTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<FeatureIndex> NewTree() const {
    return GetParam() == "flann" ? NewFlannIndex() : NewKdTreeIndex();
  }
};

TEST_P(FeatureIndexConcurrencyTest, SearchesStayExactWhileOneWriterChangesTheIndex) {
  std::unique_ptr<FeatureIndex> tree = NewTree();
  std::unique_ptr<FeatureIndex> brute = NewBruteForceIndex();
  tree->SetDeferredMaintenance(true);
  std::shared_mutex mu;  // writers exclusive, searches and planning shared
  std::atomic<bool> writing{true};
  std::atomic<int> commits{0};

  auto write = [&] {
    std::mt19937 rng(7);
    std::map<int64_t, int> live;  // motion id -> segments
    for (int64_t id = 1; id <= 1500; ++id) {
      {
        std::unique_lock<std::shared_mutex> lock(mu);
        const int segments = 1 + static_cast<int>(id % 4);
        for (int s = 0; s < segments; ++s) {
          const std::vector<float> v = Clustered(&rng);
          ASSERT_TRUE(tree->Add({id, s}, v).ok());
          ASSERT_TRUE(brute->Add({id, s}, v).ok());
        }
        live[id] = segments;
        if (id % 3 == 0) {  // remove an older motion
          auto victim = live.begin();
          std::advance(victim, static_cast<long>(rng() % live.size()));
          ASSERT_TRUE(tree->RemoveMotion(victim->first).ok());
          ASSERT_TRUE(brute->RemoveMotion(victim->first).ok());
          live.erase(victim);
        }
      }
      for (;;) {
        std::unique_ptr<FeatureIndex::Maintenance> plan;
        {
          std::shared_lock<std::shared_mutex> lock(mu);  // builds beside searches
          plan = tree->PlanMaintenance();
        }
        if (plan == nullptr) break;
        std::unique_lock<std::shared_mutex> lock(mu);
        tree->CommitMaintenance(plan.get());
        commits.fetch_add(1);
      }
    }
  };
  std::thread writer([&] {
    write();  // a failed assertion returns early: the readers still stop
    writing = false;
  });

  constexpr int kReaders = 3;
  std::vector<int> searches(kReaders, 0), mismatches(kReaders, 0);
  std::vector<std::thread> readers;
  for (int r = 0; r < kReaders; ++r) {
    readers.emplace_back([&, r] {
      std::mt19937 rng(100 + r);
      std::uniform_real_distribution<double> weight(0.0, 3.0);
      while (writing.load() || searches[r] < 50) {
        SearchParams params;
        params.k = 1 + static_cast<int>(rng() % 20);
        for (double& w : params.part_weights) w = weight(rng);
        const std::vector<float> q = Clustered(&rng);
        std::vector<SegmentHit> got, want;
        {
          std::shared_lock<std::shared_mutex> lock(mu);
          ASSERT_TRUE(tree->Search(q, params, &got).ok());
          ASSERT_TRUE(brute->Search(q, params, &want).ok());
        }
        if (!SameHits(got, want)) ++mismatches[r];
        ++searches[r];
        // A reader-preferring lock would starve the writer under back-to-back searches.
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }
  writer.join();
  for (std::thread& t : readers) t.join();
  for (int r = 0; r < kReaders; ++r) {
    EXPECT_EQ(mismatches[r], 0) << "reader " << r << " of " << searches[r] << " searches";
    EXPECT_GE(searches[r], 50);
  }
  EXPECT_GT(commits.load(), 0) << "no tree was ever built";
  EXPECT_EQ(tree->size(), brute->size());
}

INSTANTIATE_TEST_SUITE_P(Trees, FeatureIndexConcurrencyTest,
                         ::testing::Values("kdtree", "flann"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace motiondb
