// FeatureIndex tests: validation, semantics, and the kd-tree against the
// brute-force reference under random weights, exclusion, adds and removes.
#include "index/feature_index.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <map>
#include <memory>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/simd.h"

namespace motiondb {
namespace {

using Weights = std::array<double, kNumBodyParts>;

std::vector<float> Vec(float base) {
  std::vector<float> v(kFeatureDims);
  for (int d = 0; d < kFeatureDims; ++d) v[d] = base + 0.25f * d;  // exact
  return v;
}

std::unique_ptr<FeatureIndex> NewIndex(const std::string& kind) {
  if (kind == "Flann") return NewFlannIndex();
  if (kind == "KdTree") return NewKdTreeIndex();
  return NewBruteForceIndex();
}

// Every implementation, for tests that must hold for each.
class EachIndexTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<FeatureIndex> Make() const { return NewIndex(GetParam()); }
};

TEST_P(EachIndexTest, RejectsBadInput) {
  auto index = Make();
  std::vector<float> short_vec(kFeatureDims - 1, 0.f);
  Status st = index->Add({1, 0}, short_vec);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(st.message(), "features have 17 values, expected 18");

  std::vector<float> nan_vec(kFeatureDims, 0.f);
  nan_vec[3] = std::nanf("");
  st = index->Add({1, 0}, nan_vec);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(st.message(), "feature 3 is NaN");
  nan_vec[3] = INFINITY;
  EXPECT_EQ(index->Add({1, 0}, nan_vec).message(), "feature 3 is infinite");
  EXPECT_EQ(index->size(), 0);

  ASSERT_TRUE(index->Add({1, 0}, Vec(0)).ok());
  st = index->Add({1, 0}, Vec(1));
  EXPECT_EQ(st.code(), Status::Code::kAlreadyExists);
  EXPECT_EQ(index->size(), 1);

  std::vector<SegmentHit> hits;
  SearchParams params;
  st = index->Search(short_vec, params, &hits);
  EXPECT_EQ(st.message(), "query has 17 values, expected 18");
  std::vector<float> q = Vec(0);
  q[5] = std::nanf("");
  EXPECT_EQ(index->Search(q, params, &hits).message(), "query feature 5 is NaN");
  q = Vec(0);
  params.k = 0;
  EXPECT_EQ(index->Search(q, params, &hits).code(),
            Status::Code::kInvalidArgument);
  params.k = 1;
  params.part_weights[2] = -1;
  st = index->Search(q, params, &hits);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(st.message(), "weight for left_arm is negative (-1)");
  params.part_weights[2] = INFINITY;
  EXPECT_EQ(index->Search(q, params, &hits).message(),
            "weight for left_arm is infinite");
  params.part_weights[2] = NAN;
  EXPECT_EQ(index->Search(q, params, &hits).message(),
            "weight for left_arm is NaN");
  params.part_weights[2] = 1e101;
  EXPECT_EQ(index->Search(q, params, &hits).code(),
            Status::Code::kInvalidArgument);
}

TEST_P(EachIndexTest, SearchOrderPartDistancesAndExclusion) {
  auto index = Make();
  // Motion 7 has two segments; motion 3 one; motion 5 a duplicate of 3.
  ASSERT_TRUE(index->Add({7, 0}, Vec(0.0f)).ok());
  ASSERT_TRUE(index->Add({7, 1}, Vec(2.0f)).ok());
  ASSERT_TRUE(index->Add({3, 0}, Vec(1.0f)).ok());
  ASSERT_TRUE(index->Add({5, 0}, Vec(1.0f)).ok());
  EXPECT_EQ(index->size(), 4);

  SearchParams params;
  params.k = 10;
  std::vector<SegmentHit> hits;
  ASSERT_TRUE(index->Search(Vec(1.0f), params, &hits).ok());
  ASSERT_EQ(hits.size(), 4u);
  // Ties broken by key: (3,0) before (5,0); (7,0) before (7,1).
  EXPECT_EQ(hits[0].key, (SegmentKey{3, 0}));
  EXPECT_EQ(hits[1].key, (SegmentKey{5, 0}));
  EXPECT_EQ(hits[2].key, (SegmentKey{7, 0}));
  EXPECT_EQ(hits[3].key, (SegmentKey{7, 1}));
  EXPECT_EQ(hits[0].distance, 0.0);
  // Each part differs by 1.0 in 3 dims: d_p = 3, total 18.
  EXPECT_NEAR(hits[2].distance, 18.0, 1e-9);
  for (int p = 0; p < kNumBodyParts; ++p) {
    EXPECT_NEAR(hits[2].part_distances[p], 3.0, 1e-9);
  }

  // Weights: only the head counts, with weight 2.
  params.part_weights = {2, 0, 0, 0, 0, 0};
  ASSERT_TRUE(index->Search(Vec(0.0f), params, &hits).ok());
  EXPECT_EQ(hits[0].key, (SegmentKey{7, 0}));
  EXPECT_NEAR(hits[1].distance, 6.0, 1e-9);
  EXPECT_NEAR(hits[1].part_distances[1], 3.0, 1e-9);  // unweighted

  params.exclude_motion_id = 7;
  params.k = 2;
  ASSERT_TRUE(index->Search(Vec(0.0f), params, &hits).ok());
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_EQ(hits[0].key, (SegmentKey{3, 0}));
  EXPECT_EQ(hits[1].key, (SegmentKey{5, 0}));

  ASSERT_TRUE(index->RemoveMotion(7).ok());
  ASSERT_TRUE(index->RemoveMotion(12345).ok());  // absent: OK
  EXPECT_EQ(index->size(), 2);
  params.exclude_motion_id = -1;
  params.k = 10;
  ASSERT_TRUE(index->Search(Vec(0.0f), params, &hits).ok());
  EXPECT_EQ(hits.size(), 2u);
  // A removed key can be added again.
  EXPECT_TRUE(index->Add({7, 1}, Vec(5.0f)).ok());
  EXPECT_EQ(index->size(), 3);
}

INSTANTIATE_TEST_SUITE_P(AllIndexes, EachIndexTest,
                         ::testing::Values("BruteForce", "Flann", "KdTree"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

// The tree the running property test checks against brute force (set by
// KdTreeProperty::SetUp; both trees must match brute force bit for bit).
std::string g_tree = "KdTree";
std::unique_ptr<FeatureIndex> NewTree() { return NewIndex(g_tree); }

class KdTreeProperty : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { g_tree = GetParam(); }
};

// ---------------------------------------------------------------------------
// Property test: kd-tree == brute force.

// Generates feature vectors like real ones (clusters, absent parts = 0,
// exact duplicates, values on a grid so that distances tie).
class Generator {
 public:
  explicit Generator(uint32_t seed) : rng_(seed) {
    std::uniform_real_distribution<float> u(-3.f, 3.f);
    for (auto& c : centers_)
      for (float& x : c) x = u(rng_);
  }

  std::vector<float> Uniform() {
    std::uniform_real_distribution<float> u(-3.f, 3.f);
    std::vector<float> v(kFeatureDims);
    for (float& x : v) x = u(rng_);
    return v;
  }

  std::vector<float> Clustered() {
    std::uniform_int_distribution<int> pick(0, kCenters - 1);
    std::normal_distribution<float> n(0.f, 0.15f);
    std::bernoulli_distribution absent(0.1), grid(0.5);
    const auto& c = centers_[pick(rng_)];
    std::vector<float> v(kFeatureDims);
    for (int d = 0; d < kFeatureDims; ++d) v[d] = c[d] + n(rng_);
    if (grid(rng_)) {
      for (float& x : v) x = std::round(x * 4.f) / 4.f;
    }
    for (int p = 0; p < kNumBodyParts; ++p) {
      if (absent(rng_)) {
        for (int j = 0; j < kFeaturesPerPart; ++j) v[p * kFeaturesPerPart + j] = 0.f;
      }
    }
    return v;
  }

  Weights RandomWeights() {
    std::uniform_int_distribution<int> kind(0, 6);
    std::uniform_real_distribution<double> u(0.0, 1.0), e(-6.0, 6.0);
    std::uniform_int_distribution<int> part(0, kNumBodyParts - 1);
    std::bernoulli_distribution coin(0.4);
    Weights w{};
    switch (kind(rng_)) {
      case 0:  // uniform
        for (double& x : w) x = u(rng_);
        break;
      case 1:  // some zero
        for (double& x : w) x = coin(rng_) ? 0.0 : u(rng_);
        break;
      case 2:  // all but one zero
        w[part(rng_)] = 0.5 + u(rng_);
        break;
      case 3:  // extreme ratios 1e-6 .. 1e6
        for (double& x : w) x = std::pow(10.0, e(rng_));
        break;
      case 4:  // extreme and zero
        for (double& x : w) x = coin(rng_) ? 0.0 : std::pow(10.0, e(rng_));
        break;
      case 5:  // the default
        w.fill(1.0);
        break;
      default: {  // one part dominant, others tiny
        const int p = part(rng_);
        for (double& x : w) x = 1e-6;
        w[p] = 1e6;
      }
    }
    if (u(rng_) < 0.01) w.fill(0.0);  // everything ties
    return w;
  }

  std::mt19937& rng() { return rng_; }

 private:
  static constexpr int kCenters = 12;
  std::mt19937 rng_;
  std::array<std::array<float, kFeatureDims>, kCenters> centers_;
};

struct Fixture {
  std::unique_ptr<FeatureIndex> brute = NewBruteForceIndex();
  std::unique_ptr<FeatureIndex> kd = NewTree();
  std::map<int64_t, std::vector<std::vector<float>>> motions;
  int64_t next_id = 1;

  void AddMotion(Generator* g, bool clustered) {
    std::uniform_int_distribution<int> segs(1, 5);
    std::bernoulli_distribution dup(0.05);
    const int64_t id = next_id++;
    const int n = segs(g->rng());
    for (int s = 0; s < n; ++s) {
      std::vector<float> v;
      if (dup(g->rng()) && !motions.empty()) {
        v = motions.begin()->second.front();  // exact duplicate
      } else {
        v = clustered ? g->Clustered() : g->Uniform();
      }
      ASSERT_TRUE(brute->Add({id, s}, v).ok());
      ASSERT_TRUE(kd->Add({id, s}, v).ok());
      motions[id].push_back(v);
    }
  }

  void RemoveRandomMotion(Generator* g) {
    if (motions.empty()) return;
    std::uniform_int_distribution<size_t> pick(0, motions.size() - 1);
    auto it = motions.begin();
    std::advance(it, pick(g->rng()));
    ASSERT_TRUE(brute->RemoveMotion(it->first).ok());
    ASSERT_TRUE(kd->RemoveMotion(it->first).ok());
    motions.erase(it);
  }

  std::vector<float> Query(Generator* g, bool clustered) {
    std::uniform_int_distribution<int> kind(0, 3);
    switch (kind(g->rng())) {
      case 0: {  // a stored vector: distance-0 ties
        std::uniform_int_distribution<size_t> pick(0, motions.size() - 1);
        auto it = motions.begin();
        std::advance(it, pick(g->rng()));
        return it->second.front();
      }
      case 1: {  // far outside the data
        std::vector<float> v = g->Uniform();
        for (float& x : v) x *= 10.f;
        return v;
      }
      default:
        return clustered ? g->Clustered() : g->Uniform();
    }
  }

  // Runs `queries` random searches and compares; returns how many ran.
  int Compare(Generator* g, bool clustered, int queries) {
    const int ks[] = {1, 10, 100};
    std::bernoulli_distribution exclude(0.3);
    int ran = 0;
    for (int i = 0; i < queries; ++i) {
      SearchParams params;
      params.k = ks[i % 3];
      params.part_weights = g->RandomWeights();
      if (exclude(g->rng()) && !motions.empty()) {
        std::uniform_int_distribution<size_t> pick(0, motions.size() - 1);
        auto it = motions.begin();
        std::advance(it, pick(g->rng()));
        params.exclude_motion_id = it->first;
      }
      const std::vector<float> q = Query(g, clustered);
      std::vector<SegmentHit> expected, actual;
      EXPECT_TRUE(brute->Search(q, params, &expected).ok());
      EXPECT_TRUE(kd->Search(q, params, &actual).ok());
      ++ran;
      const std::string context =
          "query " + std::to_string(i) + ", k " + std::to_string(params.k) +
          ", exclude " + std::to_string(params.exclude_motion_id);
      EXPECT_EQ(expected.size(),
                std::min<size_t>(params.k, NonExcluded(params.exclude_motion_id)))
          << context;
      EXPECT_EQ(actual.size(), expected.size()) << context;
      const size_t n = std::min(actual.size(), expected.size());
      bool all_equal = actual.size() == expected.size();
      for (size_t h = 0; h < n; ++h) {
        const SegmentHit& a = actual[h];
        const SegmentHit& e = expected[h];
        // Bit-equal: both indexes use one distance function.
        if (!(a.key == e.key) || !(a.distance == e.distance) ||
            a.key.motion_id == params.exclude_motion_id) {
          all_equal = false;
          ADD_FAILURE() << context << ", hit " << h << ": kd-tree ("
                        << a.key.motion_id << "," << a.key.segment << ") "
                        << a.distance << " vs brute force (" << e.key.motion_id
                        << "," << e.key.segment << ") " << e.distance;
          break;
        }
        for (int p = 0; p < kNumBodyParts; ++p) {
          EXPECT_EQ(a.part_distances[p], e.part_distances[p]) << context;
        }
        if (h > 0) {  // ascending, ties by key
          const SegmentHit& prev = expected[h - 1];
          EXPECT_TRUE(prev.distance < e.distance ||
                      (prev.distance == e.distance &&
                       (prev.key.motion_id < e.key.motion_id ||
                        (prev.key.motion_id == e.key.motion_id &&
                         prev.key.segment < e.key.segment))))
              << context;
        }
      }
      if (!all_equal) return ran;  // one detailed failure is enough
    }
    return ran;
  }

  size_t NonExcluded(int64_t exclude) const {
    size_t n = 0;
    for (const auto& m : motions)
      if (m.first != exclude) n += m.second.size();
    return n;
  }
};

void RunProperty(bool clustered, uint32_t seed, int* total_queries) {
  Generator g(seed);
  Fixture f;
  // ~3000 segments (1-5 per motion).
  for (int m = 0; m < 1000; ++m) f.AddMotion(&g, clustered);
  ASSERT_EQ(f.brute->size(), f.kd->size());
  *total_queries += f.Compare(&g, clustered, 600);
  // Churn: remove a third, add new ones, compare; twice.
  for (int round = 0; round < 2; ++round) {
    for (int i = 0; i < 330; ++i) f.RemoveRandomMotion(&g);
    for (int i = 0; i < 250; ++i) f.AddMotion(&g, clustered);
    ASSERT_EQ(f.brute->size(), f.kd->size());
    *total_queries += f.Compare(&g, clustered, 300);
    // Interleaved single adds/removes with queries in between.
    for (int i = 0; i < 40; ++i) {
      if (i % 2) f.RemoveRandomMotion(&g);
      else f.AddMotion(&g, clustered);
      *total_queries += f.Compare(&g, clustered, 3);
    }
  }
  ASSERT_EQ(f.brute->size(), f.kd->size());
}

TEST_P(KdTreeProperty, MatchesBruteForceUniform) {
  int queries = 0;
  RunProperty(/*clustered=*/false, 1234, &queries);
  EXPECT_GE(queries, 1000);
}

TEST_P(KdTreeProperty, MatchesBruteForceClustered) {
  int queries = 0;
  RunProperty(/*clustered=*/true, 99, &queries);
  EXPECT_GE(queries, 1000);
}

// A zero-weighted part with a huge spread: the tree splits almost only on
// its dimensions, so pruning must treat them as contributing nothing.
TEST_P(KdTreeProperty, ZeroWeightOnTheSplitDimensions) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> small(-1.f, 1.f), huge(-1e4f, 1e4f);
  auto brute = NewBruteForceIndex();
  auto kd = NewTree();
  for (int i = 0; i < 3000; ++i) {
    std::vector<float> v(kFeatureDims);
    for (int d = 0; d < kFeatureDims; ++d)
      v[d] = FeaturePart(d) == 2 ? huge(rng) : small(rng);
    ASSERT_TRUE(brute->Add({i, 0}, v).ok());
    ASSERT_TRUE(kd->Add({i, 0}, v).ok());
  }
  for (int i = 0; i < 200; ++i) {
    SearchParams params;
    params.k = 10;
    params.part_weights = {1, 1, 0, 1, 1, 1};
    if (i % 2) params.part_weights = {0, 0, 0, 0, 0, 1};
    std::vector<float> q(kFeatureDims);
    for (int d = 0; d < kFeatureDims; ++d)
      q[d] = FeaturePart(d) == 2 ? huge(rng) : small(rng);
    std::vector<SegmentHit> e, a;
    ASSERT_TRUE(brute->Search(q, params, &e).ok());
    ASSERT_TRUE(kd->Search(q, params, &a).ok());
    ASSERT_EQ(a.size(), e.size());
    for (size_t h = 0; h < e.size(); ++h) {
      ASSERT_EQ(a[h].key, e[h].key) << "query " << i << " hit " << h;
      ASSERT_EQ(a[h].distance, e[h].distance);
    }
  }
}

// Values and weights at the ends of the float and double ranges: the
// kd-tree's float pre-filter must never reject a true neighbour (float
// overflow, underflow to denormals, rows one ulp from the query, weights
// 1e-100 .. 1e100 in one query).
TEST_P(KdTreeProperty, ExtremeMagnitudesAndWeights) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> expo(-38.f, 38.f), unit(-1.f, 1.f);
  std::uniform_int_distribution<int> kind(0, 5);
  const float big = std::numeric_limits<float>::max() / 2;
  auto value = [&]() -> float {
    switch (kind(rng)) {
      case 0: return unit(rng) * big;  // diffs overflow float
      case 1: return unit(rng) * 1e-40f;  // denormal
      case 2: return 0.f;
      default: return unit(rng) * std::pow(10.f, expo(rng));
    }
  };
  auto brute = NewBruteForceIndex();
  auto kd = NewTree();
  std::vector<std::vector<float>> queries;
  int64_t id = 0;
  for (int c = 0; c < 60; ++c) {
    std::vector<float> center(kFeatureDims);
    for (float& x : center) x = value();
    queries.push_back(center);
    for (int i = 0; i < 60; ++i) {  // rows a few ulps from the center
      std::vector<float> v = center;
      for (float& x : v) {
        for (int u = std::uniform_int_distribution<int>(-3, 3)(rng); u != 0;
             u += u > 0 ? -1 : 1) {
          x = std::nextafter(x, u > 0 ? big * 2 : -big * 2);
        }
      }
      ASSERT_TRUE(brute->Add({id, 0}, v).ok());
      ASSERT_TRUE(kd->Add({id, 0}, v).ok());
      ++id;
    }
  }
  const double choices[] = {0, 1e-100, 1e-30, 1e-3, 1, 1e30, 1e100};
  std::uniform_int_distribution<int> pick(0, 6);
  for (int i = 0; i < 600; ++i) {
    SearchParams params;
    params.k = i % 3 == 0 ? 1 : i % 3 == 1 ? 10 : 100;
    for (double& w : params.part_weights) w = choices[pick(rng)];
    std::vector<float> q = queries[i % queries.size()];
    if (i % 2) q[i % kFeatureDims] = value();
    std::vector<SegmentHit> e, a;
    ASSERT_TRUE(brute->Search(q, params, &e).ok());
    ASSERT_TRUE(kd->Search(q, params, &a).ok());
    ASSERT_EQ(a.size(), e.size());
    for (size_t h = 0; h < e.size(); ++h) {
      ASSERT_EQ(a[h].key, e[h].key) << "query " << i << " hit " << h;
      ASSERT_EQ(a[h].distance, e[h].distance) << "query " << i << " hit " << h;
    }
  }
}

// Many exact duplicates around the k-th place: the smallest keys win.
TEST_P(KdTreeProperty, TiesAtTheKthBoundary) {
  auto brute = NewBruteForceIndex();
  auto kd = NewTree();
  std::mt19937 rng(3);
  std::vector<int64_t> ids(2000);
  for (int i = 0; i < 2000; ++i) ids[i] = i;
  std::shuffle(ids.begin(), ids.end(), rng);  // insertion order != key order
  for (int64_t id : ids) {
    const float base = static_cast<float>(id % 4);  // 4 groups of 500 equal rows
    ASSERT_TRUE(brute->Add({id, 0}, Vec(base)).ok());
    ASSERT_TRUE(kd->Add({id, 0}, Vec(base)).ok());
  }
  for (int k : {1, 10, 100, 499, 500, 501, 1200}) {
    SearchParams params;
    params.k = k;
    params.exclude_motion_id = 4;
    std::vector<SegmentHit> e, a;
    ASSERT_TRUE(brute->Search(Vec(0.4f), params, &e).ok());
    ASSERT_TRUE(kd->Search(Vec(0.4f), params, &a).ok());
    ASSERT_EQ(a.size(), e.size());
    for (size_t h = 0; h < e.size(); ++h) {
      ASSERT_EQ(a[h].key, e[h].key) << "k " << k << " hit " << h;
      ASSERT_EQ(a[h].distance, e[h].distance);
    }
    EXPECT_EQ(e[0].key.motion_id, 0);
    if (k >= 2) {
      EXPECT_EQ(e[1].key.motion_id, 8);  // 4 is excluded
    }
  }
}

// Concurrent searches with different weights (thread-local weights).
TEST_P(KdTreeProperty, ConcurrentSearchesWithDifferentWeights) {
  Generator g(11);
  auto brute = NewBruteForceIndex();
  auto kd = NewTree();
  for (int i = 0; i < 3000; ++i) {
    const std::vector<float> v = g.Clustered();
    ASSERT_TRUE(brute->Add({i, 0}, v).ok());
    ASSERT_TRUE(kd->Add({i, 0}, v).ok());
  }
  struct Case {
    std::vector<float> q;
    SearchParams params;
    std::vector<SegmentHit> expected;
  };
  std::vector<Case> cases(400);
  for (Case& c : cases) {
    c.q = g.Clustered();
    c.params.k = 10;
    c.params.part_weights = g.RandomWeights();
    ASSERT_TRUE(brute->Search(c.q, c.params, &c.expected).ok());
  }
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (size_t i = t; i < cases.size() * 4; i += 4) {
        const Case& c = cases[i % cases.size()];
        std::vector<SegmentHit> hits;
        if (!kd->Search(c.q, c.params, &hits).ok() ||
            hits.size() != c.expected.size()) {
          ++mismatches[t];
          continue;
        }
        for (size_t h = 0; h < hits.size(); ++h) {
          if (!(hits[h].key == c.expected[h].key)) {
            ++mismatches[t];
            break;
          }
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
}

// Removing most of the index and adding again keeps it exact and sized.
TEST_P(KdTreeProperty, MassRemovalThenRefill) {
  Generator g(5);
  Fixture f;
  for (int m = 0; m < 800; ++m) f.AddMotion(&g, true);
  while (f.motions.size() > 20) f.RemoveRandomMotion(&g);
  EXPECT_EQ(f.kd->size(), f.brute->size());
  EXPECT_GE(f.Compare(&g, true, 60), 60);
  for (int m = 0; m < 300; ++m) f.AddMotion(&g, true);
  EXPECT_EQ(f.kd->size(), f.brute->size());
  EXPECT_GE(f.Compare(&g, true, 60), 60);
  while (!f.motions.empty()) f.RemoveRandomMotion(&g);
  EXPECT_EQ(f.kd->size(), 0);
  std::vector<SegmentHit> hits;
  SearchParams params;
  EXPECT_TRUE(f.kd->Search(Vec(0), params, &hits).ok());
  EXPECT_TRUE(hits.empty());
}

// Deferred maintenance: adds and removes never build a tree, searches
// stay exact while plans are pending, a stale plan is ignored, and running
// the plans leaves the same exact index.
TEST_P(KdTreeProperty, DeferredMaintenanceStaysExact) {
  Generator g(11);
  Fixture f;
  f.kd->SetDeferredMaintenance(true);
  for (int m = 0; m < 400; ++m) f.AddMotion(&g, true);  // ~1200 rows, no tree
  EXPECT_GE(f.Compare(&g, true, 60), 60);
  std::unique_ptr<FeatureIndex::Maintenance> plan = f.kd->PlanMaintenance();
  ASSERT_NE(plan, nullptr) << "a full buffer must be due for a merge";
  f.AddMotion(&g, true);  // the plan is now stale
  f.kd->CommitMaintenance(plan.get());
  EXPECT_EQ(f.kd->size(), f.brute->size());
  EXPECT_GE(f.Compare(&g, true, 60), 60);
  int plans = 0;
  while (auto p = f.kd->PlanMaintenance()) {
    f.kd->CommitMaintenance(p.get());
    ASSERT_LT(++plans, 100) << "maintenance does not converge";
  }
  EXPECT_GE(plans, 1);
  EXPECT_GE(f.Compare(&g, true, 60), 60);
  // Removing most rows leaves half-dead levels for the planner to rebuild.
  while (f.motions.size() > 60) f.RemoveRandomMotion(&g);
  EXPECT_GE(f.Compare(&g, true, 60), 60);
  plans = 0;
  while (auto p = f.kd->PlanMaintenance()) {
    f.kd->CommitMaintenance(p.get());
    ASSERT_LT(++plans, 100) << "maintenance does not converge";
  }
  EXPECT_GE(plans, 1);
  EXPECT_EQ(f.kd->size(), f.brute->size());
  EXPECT_GE(f.Compare(&g, true, 60), 60);
}

// ctest runs this binary twice (the second time with MOTIONDB_SIMD=portable,
// the "portable." tests): each run must be on the path it claims.
TEST(SimdPath, FollowsEnvironmentAndCpu) {
  const char* forced = std::getenv("MOTIONDB_SIMD");
  const bool portable = forced != nullptr && std::string(forced) == "portable";
  bool cpu_avx2 = false;
#ifdef MOTIONDB_HAVE_AVX2
  cpu_avx2 = __builtin_cpu_supports("avx2");
#endif
  EXPECT_EQ(UseAvx2(), cpu_avx2 && !portable);
  EXPECT_STREQ(SimdPath(), UseAvx2() ? "avx2" : "portable");
}

INSTANTIATE_TEST_SUITE_P(Trees, KdTreeProperty,
                         ::testing::Values("Flann", "KdTree"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace motiondb
