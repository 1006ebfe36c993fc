// FeatureIndex benchmark: build, add, remove and k=10 query latency of the
// kd-tree index under random part weights, on synthetic segment features
// clustered like real ones, plus a brute-force reference and an exactness
// check against it.
//
// Reproduce:  cmake --build build --target index_bench && build/index_bench
//             build/index_bench --max 100000   (stop after N = 100k)
//             build/index_bench --only 1000000 (one size, e.g. under perf)
//             build/index_bench --index flann  (FLANN trees; default kdtree)
#include <malloc.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "core/features/features.h"
#include "index/catalog.h"
#include "index/feature_index.h"

namespace {

using motiondb::FeatureIndex;
using motiondb::kFeatureDims;
using motiondb::kFeaturesPerPart;
using motiondb::kNumBodyParts;
using motiondb::SearchParams;
using motiondb::SegmentHit;
using motiondb::SegmentKey;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

using motiondb::bench::ThreadCpuSeconds;

// Resident set size in bytes (VmRSS of /proc/self/status).
int64_t RssBytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) {
      return std::atoll(line.c_str() + 6) * 1024;
    }
  }
  return 0;
}

// --tempo-free: every vector (stored and query) as TempoFreeFeatures, what
// MotionStore's second index (tempo-invariant queries) holds.
bool g_tempo_free = false;

// Synthetic features in the layout of features version 1: per part two
// ascending log2 frequencies around an activity's rhythm and a log2
// amplitude; activities form clusters, some parts are absent (zeros).
// (--features-from measures stored version-2 features instead.)
class FeatureGen {
 public:
  explicit FeatureGen(uint32_t seed) : rng_(seed) {
    std::uniform_real_distribution<float> base(-1.5f, 1.5f), amp(0.5f, 5.f);
    for (auto& a : activities_) {
      for (int p = 0; p < kNumBodyParts; ++p) {
        const float f = base(rng_);
        float* part = &a[p * kFeaturesPerPart];
        for (int j = 0; j < kFeaturesPerPart; ++j) {
          // Two log frequencies (the second near the harmonic), then
          // amplitude-like values for any further per-part features.
          part[j] = j == 0 ? f : j == 1 ? f + 1.0f : amp(rng_);
        }
      }
    }
  }

  std::vector<float> Next() {
    std::uniform_int_distribution<int> pick(0, kActivities - 1);
    std::normal_distribution<float> jitter(0.f, 0.2f), amp_jitter(0.f, 0.4f);
    std::bernoulli_distribution absent(0.03);
    const auto& a = activities_[pick(rng_)];
    std::vector<float> v(kFeatureDims);
    for (int p = 0; p < kNumBodyParts; ++p) {
      if (absent(rng_)) continue;  // zeros
      const float* ap = &a[p * kFeaturesPerPart];
      float* vp = &v[p * kFeaturesPerPart];
      for (int j = 0; j < kFeaturesPerPart; ++j) {
        vp[j] = j < 2 ? ap[j] + jitter(rng_)
                      : std::max(0.f, ap[j] + amp_jitter(rng_));
      }
      if (kFeaturesPerPart >= 2 && vp[1] < vp[0]) std::swap(vp[0], vp[1]);
    }
    return g_tempo_free ? motiondb::TempoFreeFeatures(v) : v;
  }

  std::array<double, kNumBodyParts> Weights() {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::array<double, kNumBodyParts> w{};
    for (double& x : w) x = u(rng_) < 0.2 ? 0.0 : u(rng_);
    if (std::all_of(w.begin(), w.end(), [](double x) { return x == 0; })) w[1] = 1;
    return w;
  }

  std::mt19937& rng() { return rng_; }

 private:
  static constexpr int kActivities = 40;
  std::mt19937 rng_;
  std::array<std::array<float, kFeatureDims>, kActivities> activities_;
};

struct Latency {
  double mean_us = 0, p50_us = 0, p99_us = 0, max_us = 0;
};

Latency Summarise(std::vector<double> seconds) {
  Latency l;
  if (seconds.empty()) return l;
  std::sort(seconds.begin(), seconds.end());
  double sum = 0;
  for (double s : seconds) sum += s;
  auto at = [&](double q) {
    size_t i = static_cast<size_t>(q * (seconds.size() - 1) + 0.5);
    return seconds[std::min(i, seconds.size() - 1)] * 1e6;
  };
  l.mean_us = sum / seconds.size() * 1e6;
  l.p50_us = at(0.50);
  l.p99_us = at(0.99);
  l.max_us = seconds.back() * 1e6;
  return l;
}

constexpr int kSegmentsPerMotion = 4;
// --query-rounds R: the 2000 timed queries run R times (e.g. under perf).
int g_query_rounds = 1;
bool g_flann = false;  // --index flann: NewFlannIndex instead of NewKdTreeIndex
// --features-from DB: the stored segment features of a catalog instead of
// synthetic ones (e.g. load_bench's pre-populated database), one size.
std::vector<std::pair<SegmentKey, std::vector<float>>> g_stored;

struct Row {
  int64_t n = 0;
  double build_s = 0, build_cpu_s = 0;
  Latency add, remove, query, query_cpu, brute_query;
  int64_t rss_delta = 0, rss_total = 0;
  int exact_checked = 0, exact_ok = 0;
  // Seconds of each maintenance plan (tree builds off the lock).
  std::vector<double> plans;
  std::vector<double> build_plans;
  double build_max_lock_s = 0;
  // Query CPU seconds by number of parts with weight > 0, and by the
  // ratio of the largest to the smallest non-zero weight (<10, <100, more).
  std::vector<double> by_active[kNumBodyParts + 1];
  std::vector<double> by_ratio[3];
  size_t query_cpu_count() const {
    size_t n = 0;
    for (const auto& v : by_ratio) n += v.size();
    return n > 0 ? n : 1;
  }
};

bool Fail(const motiondb::Status& st, const char* what) {
  if (st.ok()) return false;
  std::fprintf(stderr, "%s: %s\n", what, st.ToString().c_str());
  return true;
}

// One size's run, phase by phase in this order (they share the generator's
// random stream): build, single adds, removals, queries, exactness check.
class SizeRun {
 public:
  SizeRun(int64_t n, Row* row)
      : n_(n),
        row_(row),
        rss0_(TrimmedRssBytes()),
        gen_(static_cast<uint32_t>(n)),
        kd_(g_flann ? motiondb::NewFlannIndex() : motiondb::NewKdTreeIndex()),
        brute_(motiondb::NewBruteForceIndex()) {
    row_->n = n;
    // As MotionStore runs it: deferred maintenance, trees built by the
    // writer outside the index lock (plan) and swapped in under it
    // (commit). An add's or remove's latency is what the exclusive lock is
    // held for: the op plus any commit it triggered; plans are timed apart.
    kd_->SetDeferredMaintenance(true);
    plans_ = &row_->build_plans;
  }

  bool Run() { return Build() && AddsAndRemoves() && Queries() && CheckExact(); }

 private:
  static constexpr int kOps = 2000;
  static constexpr int kQueries = 2000;

  static int64_t TrimmedRssBytes() {
    malloc_trim(0);
    return RssBytes();
  }

  std::vector<float> StoredOrNext(FeatureGen* gen, int64_t i) {
    return g_stored.empty() ? gen->Next() : g_stored[i].second;
  }

  void Maintain(double* locked_s) {
    while (true) {
      const auto p0 = Clock::now();
      std::unique_ptr<FeatureIndex::Maintenance> plan = kd_->PlanMaintenance();
      if (plan == nullptr) break;
      const auto p1 = Clock::now();
      plans_->push_back(Seconds(p0, p1));
      kd_->CommitMaintenance(plan.get());
      *locked_s += Seconds(p1, Clock::now());
      plan.reset();  // frees the replaced trees, after the lock
    }
  }

  // Build: n single adds, grouped into motions as in a store; the longest
  // lock hold (a swap into the largest level) is recorded. The brute-force
  // copy is built afterwards so RSS counts the kd-tree only.
  bool Build() {
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuSeconds();
    for (int64_t i = 0; i < n_; ++i) {
      const int64_t id = next_id_ + i / kSegmentsPerMotion;
      const int seg = static_cast<int>(i % kSegmentsPerMotion);
      const std::vector<float> v = StoredOrNext(&gen_, i);
      const auto a = Clock::now();
      if (Fail(kd_->Add(SegmentKey{id, seg}, v), "add")) return false;
      double locked = Seconds(a, Clock::now());
      Maintain(&locked);
      row_->build_max_lock_s = std::max(row_->build_max_lock_s, locked);
    }
    plans_ = &row_->plans;
    row_->build_s = Seconds(t0, Clock::now());
    row_->build_cpu_s = ThreadCpuSeconds() - c0;
    next_id_ += (n_ + kSegmentsPerMotion - 1) / kSegmentsPerMotion;
    malloc_trim(0);
    row_->rss_delta = RssBytes() - rss0_;
    return true;
  }

  // Single adds (one new motion, one segment each), then removals of random
  // motions (4 segments each, mostly deep in the trees).
  bool AddsAndRemoves() {
    std::vector<double> t;
    for (int i = 0; i < kOps; ++i) {
      const std::vector<float> v = gen_.Next();
      const int64_t id = next_id_++;
      const auto a = Clock::now();
      if (Fail(kd_->Add(SegmentKey{id, 0}, v), "add")) return false;
      double locked = Seconds(a, Clock::now());
      Maintain(&locked);
      t.push_back(locked);
      added_.push_back(id);
    }
    row_->add = Summarise(t);
    pick_ = std::uniform_int_distribution<int64_t>(1, next_id_ - 1 - kOps);
    t.clear();
    for (int i = 0; i < kOps; ++i) {
      const int64_t id = pick_(gen_.rng());
      const auto a = Clock::now();
      if (Fail(kd_->RemoveMotion(id), "remove")) return false;
      double locked = Seconds(a, Clock::now());
      Maintain(&locked);
      t.push_back(locked);
      removed_.push_back(id);
    }
    row_->remove = Summarise(t);
    return true;
  }

  // Queries: k = 10, random weights, the query's "own" motion excluded.
  bool Queries() {
    std::uniform_int_distribution<size_t> pick_stored(0, g_stored.empty() ? 0 : g_stored.size() - 1);
    for (int i = 0; i < kQueries; ++i) {
      queries_.push_back(g_stored.empty() ? gen_.Next() : g_stored[pick_stored(gen_.rng())].second);
      SearchParams p;
      p.k = 10;
      p.part_weights = gen_.Weights();
      p.exclude_motion_id = pick_(gen_.rng());
      params_.push_back(p);
    }
    kd_hits_.resize(kQueries);
    std::vector<double> t, cpu;
    for (int i = 0; i < kQueries * g_query_rounds; ++i) {
      const int q = i % kQueries;
      const auto a = Clock::now();
      const double ca = ThreadCpuSeconds();
      if (Fail(kd_->Search(queries_[q], params_[q], &kd_hits_[q]), "search")) return false;
      cpu.push_back(ThreadCpuSeconds() - ca);
      t.push_back(Seconds(a, Clock::now()));
    }
    row_->query = Summarise(t);
    row_->query_cpu = Summarise(cpu);
    for (int i = 0; i < kQueries * g_query_rounds; ++i) {
      const auto& w = params_[i % kQueries].part_weights;
      int active = 0;
      double wmax = 0, wmin = 1e300;
      for (double x : w) {
        if (x > 0) { ++active; wmax = std::max(wmax, x); wmin = std::min(wmin, x); }
      }
      row_->by_active[active].push_back(cpu[i]);
      row_->by_ratio[wmax / wmin < 10 ? 0 : wmax / wmin < 100 ? 1 : 2].push_back(cpu[i]);
    }
    row_->rss_total = RssBytes();
    return true;
  }

  // Brute-force reference over the same live rows (regenerated).
  bool CheckExact() {
    FeatureGen regen(static_cast<uint32_t>(n_));
    std::vector<char> gone(next_id_ + 1, 0);
    for (int64_t id : removed_) gone[id] = 1;
    for (int64_t i = 0; i < n_; ++i) {
      const int64_t id = 1 + i / kSegmentsPerMotion;
      const std::vector<float> v = StoredOrNext(&regen, i);
      if (!gone[id]) brute_->Add(SegmentKey{id, static_cast<int>(i % kSegmentsPerMotion)}, v);
    }
    for (int i = 0; i < kOps; ++i) {
      const std::vector<float> v = regen.Next();
      if (!gone[added_[i]]) brute_->Add(SegmentKey{added_[i], 0}, v);
    }
    if (brute_->size() != kd_->size()) {
      std::fprintf(stderr, "size mismatch: brute %lld kd %lld\n",
                   static_cast<long long>(brute_->size()),
                   static_cast<long long>(kd_->size()));
      return false;
    }
    const int kChecks = n_ >= 1000000 ? 100 : 300;
    std::vector<double> t;
    for (int i = 0; i < kChecks; ++i) {
      std::vector<SegmentHit> hits;
      const auto a = Clock::now();
      if (Fail(brute_->Search(queries_[i], params_[i], &hits), "brute search")) return false;
      t.push_back(Seconds(a, Clock::now()));
      bool same = hits.size() == kd_hits_[i].size();
      for (size_t h = 0; same && h < hits.size(); ++h) {
        same = hits[h].key == kd_hits_[i][h].key &&
               hits[h].distance == kd_hits_[i][h].distance;
      }
      ++row_->exact_checked;
      row_->exact_ok += same ? 1 : 0;
    }
    row_->brute_query = Summarise(t);
    return true;
  }

  const int64_t n_;
  Row* const row_;
  const int64_t rss0_;  // before the index exists
  FeatureGen gen_;
  std::unique_ptr<FeatureIndex> kd_;
  std::unique_ptr<FeatureIndex> brute_;
  std::vector<double>* plans_;  // where Maintain records plan times
  int64_t next_id_ = 1;
  std::vector<int64_t> added_, removed_;
  std::uniform_int_distribution<int64_t> pick_;  // motions present before the adds
  std::vector<std::vector<float>> queries_;
  std::vector<SearchParams> params_;
  std::vector<std::vector<SegmentHit>> kd_hits_;
};

bool RunOne(int64_t n, Row* row) { return SizeRun(n, row).Run(); }

// Loads the stored segment features of the catalog at `path` into g_stored.
bool LoadStoredFeatures(const std::string& path) {
  std::unique_ptr<motiondb::Catalog> catalog;
  motiondb::Status st = motiondb::Catalog::Open(path, &catalog);
  if (st.ok()) {
    st = catalog->ForEachMotionIndex([](const motiondb::MotionIndexEntry& e) {
      for (size_t seg = 0; seg < e.segment_features.size(); ++seg)
        g_stored.emplace_back(SegmentKey{e.id, static_cast<int>(seg)}, e.segment_features[seg]);
    });
  }
  return !Fail(st, path.c_str());
}

void PrintHeader() {
  std::printf("FeatureIndex (%s, exact) on synthetic %d-dim segment features\n",
              g_flann ? "FLANN kd-trees" : "own kd-tree", kFeatureDims);
  std::printf("(%d parts x %d, 40 activity clusters, 3%% absent parts, %d segments/motion).\n",
              kNumBodyParts, kFeaturesPerPart, kSegmentsPerMotion);
  std::printf("build: N single Add() calls. add/remove: 2000 single ops after the build, with\n");
  std::printf("deferred maintenance as in MotionStore: the time the index lock is held (op + swap).\n");
  std::printf("query: 2000 searches, k=10, random part weights (20%% zero), one motion\n");
  std::printf("excluded; wall and thread-CPU time (CPU ignores other load on the host).\n");
  std::printf("brute: linear-scan reference, wall p50. exact: kd-tree hits == brute force.\n\n");
}

void PrintBuildTables(const std::vector<Row>& rows) {
  std::printf("%9s | %8s %8s | %8s %8s %9s | %8s %8s %9s | %8s %9s\n", "N",
              "build s", "cpu s", "add us", "p99", "max", "rm us", "p99", "max",
              "RSS+ MB", "B/segment");
  for (const Row& r : rows) {
    std::printf("%9lld | %8.2f %8.2f | %8.1f %8.1f %9.0f | %8.1f %8.1f %9.0f | %8.1f %9.0f\n",
                static_cast<long long>(r.n), r.build_s, r.build_cpu_s,
                r.add.mean_us, r.add.p99_us, r.add.max_us, r.remove.mean_us,
                r.remove.p99_us, r.remove.max_us, r.rss_delta / 1048576.0,
                static_cast<double>(r.rss_delta) / r.n);
  }
  std::printf("\nmaintenance during those adds/removes (tree builds, off the index lock):\n");
  for (const Row& r : rows) {
    const Latency l = Summarise(r.plans);
    const Latency b = Summarise(r.build_plans);
    std::printf("%9lld | %5zu builds, p50 %8.1f us, max %8.1f us | during the build: %zu, "
                "max %7.1f ms; longest lock hold %6.2f ms\n",
                static_cast<long long>(r.n), r.plans.size(), l.p50_us, l.max_us,
                r.build_plans.size(), b.max_us / 1000, r.build_max_lock_s * 1000);
  }
}

// Returns whether every checked query was exact.
bool PrintQueryTables(const std::vector<Row>& rows) {
  std::printf("\n%9s | %9s %9s | %9s %9s %9s | %9s | %s\n", "N", "q p50 us",
              "p99", "cpu p50", "cpu p99", "cpu mean", "brute p50", "exact");
  bool all_exact = true;
  for (const Row& r : rows) {
    std::printf("%9lld | %9.1f %9.1f | %9.1f %9.1f %9.1f | %9.0f | %d/%d\n",
                static_cast<long long>(r.n), r.query.p50_us, r.query.p99_us,
                r.query_cpu.p50_us, r.query_cpu.p99_us, r.query_cpu.mean_us,
                r.brute_query.p50_us, r.exact_ok, r.exact_checked);
    all_exact = all_exact && r.exact_ok == r.exact_checked;
  }
  std::printf("\nquery CPU by parts with weight > 0 (share of queries, p50 / p99 us):\n");
  for (const Row& r : rows) {
    std::printf("%9lld |", static_cast<long long>(r.n));
    for (int a = 1; a <= kNumBodyParts; ++a) {
      const Latency l = Summarise(r.by_active[a]);
      std::printf(" %d: %3.0f%% %5.0f/%5.0f |", a,
                  100.0 * r.by_active[a].size() / r.query_cpu_count(), l.p50_us, l.p99_us);
    }
    std::printf("\n");
  }
  std::printf("\nquery CPU by max/min non-zero weight (<10, 10-100, >100):\n");
  for (const Row& r : rows) {
    std::printf("%9lld |", static_cast<long long>(r.n));
    for (int b = 0; b < 3; ++b) {
      const Latency l = Summarise(r.by_ratio[b]);
      std::printf(" %3.0f%% %5.0f/%5.0f |", 100.0 * r.by_ratio[b].size() / r.query_cpu_count(),
                  l.p50_us, l.p99_us);
    }
    std::printf("\n");
  }
  return all_exact;
}

}  // namespace

int main(int argc, char** argv) {
  int64_t max_n = 1000000, only_n = 0;
  std::string features_from, index = "kdtree";
  CLI::App app("FeatureIndex build, add, remove and k=10 query latency", "index_bench");
  motiondb::bench::ShowDefaults(&app);
  app.add_option("--max", max_n, "stop after this size");
  app.add_option("--only", only_n, "run this size only");
  app.add_option("--query-rounds", g_query_rounds, "times the 2000 timed queries run");
  app.add_option("--index", index, "index kind")->check(CLI::IsMember({"kdtree", "flann"}));
  app.add_flag("--tempo-free", g_tempo_free,
               "index TempoFreeFeatures of the vectors (the tempo-invariant index)");
  app.add_option("--features-from", features_from,
                 "a catalog whose stored segment features replace the synthetic ones");
  const int parsed = motiondb::bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  g_query_rounds = std::max(1, g_query_rounds);
  g_flann = index == "flann";
  if (!features_from.empty()) {
    if (!LoadStoredFeatures(features_from)) return 1;
    only_n = static_cast<int64_t>(g_stored.size());
  }
  PrintHeader();
  std::vector<Row> rows;
  std::vector<int64_t> sizes = {10000, 100000, 1000000};
  if (!g_stored.empty()) sizes = {only_n};
  for (int64_t n : sizes) {
    if (n > max_n) break;
    if (only_n > 0 && n != only_n) continue;
    std::fprintf(stderr, "running N = %lld ...\n", static_cast<long long>(n));
    Row r;
    if (!RunOne(n, &r)) return 1;
    rows.push_back(r);
  }
  PrintBuildTables(rows);
  return PrintQueryTables(rows) ? 0 : 1;
}
