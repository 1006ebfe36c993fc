// Sub-sequence retrieval (issue 13): find the moments of long takes that
// look like a clip, and where they are.
//
// Usage: subsequence_bench [--takes N] [--seed S] [--queries-per-label Q]
//                          [--k K] [--no-dtw] [--scale-hours H]
// CMU ASF/AMC clips of catalog.csv (one skeleton, bench/labelled_clips.h)
// are split per label: up to Q held-out clips per label are the queries,
// the rest build N composite takes of 5 action spans (2-3 repetitions
// each, the root carried on, joins blended over 0.5 s), ingested into a
// MotionStore as `ingest` does (segments and sizes automatic). Each query
// clip asks for K hits; a hit is right when at least half of its span lies
// inside a span of the query's label. The baseline is subsequence DTW
// (open begin and end) on per-frame poses at 10 Hz: each part's centroid
// relative to the root in the body's own frame, in body sizes; its best
// non-overlapping matches over every take, by mean cost along the path.
// Costs are thread CPU time per query. Subsequence DTW costs the same per
// stored second at any corpus size; our search does not, so it is also
// timed on indexes as large as H hours of stored motion (default 100) would
// make, filled with the stored windows jittered.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "bench/labelled_clips.h"
#include "core/base/body_frame.h"
#include "core/features/features.h"
#include "index/catalog.h"
#include "index/feature_index.h"
#include "index/motion_store.h"

using namespace motiondb;
using namespace motiondb::bench;

namespace {

struct Flags {
  int takes = 12;
  uint64_t seed = 5;
  int queries_per_label = 6;
  int k = 3;
  bool dtw = true;
  double scale_hours = 100;
};

// Fills *f from argv; -1 to go on, else the exit status.
int ParseFlags(int argc, char** argv, Flags* f) {
  CLI::App app("Sub-sequence retrieval: moments of long takes that look like a clip",
               "subsequence_bench");
  ShowDefaults(&app);
  bool no_dtw = false;
  app.add_option("--takes", f->takes, "composite takes stored")->check(Above(0));
  app.add_option("--seed", f->seed, "random seed");
  app.add_option("--queries-per-label", f->queries_per_label, "held-out query clips per label")
      ->check(Above(0));
  app.add_option("--k", f->k, "hits per query")->check(Above(0));
  app.add_flag("--no-dtw", no_dtw, "skip the subsequence DTW baseline");
  app.add_option("--scale-hours", f->scale_hours, "hours of stored motion for the scaled search");
  const int parsed = ParseBenchFlags(&app, argc, argv);
  f->dtw = !no_dtw;
  return parsed;
}

// samples x 15 poses at 10 Hz: the non-trunk parts' centroids relative to
// the root along the body's left, up and forward, in body sizes.
Eigen::MatrixXf DtwPoses(const Motion& m) {
  const BodyFrame body = EstimateBodyFrame(m);
  const int step = std::max(1, static_cast<int>(std::lround(m.fps / 10.0)));
  const int samples = m.frames() / step;
  std::vector<Eigen::MatrixXd> centroids;
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (p == static_cast<int>(BodyPart::kTrunk)) continue;
    bool any = false;
    centroids.push_back(PointsCentroid(m.positions, PartPoints(m.point_parts, p), &any));
  }
  Eigen::MatrixXf out(samples, 3 * centroids.size());
  for (int s = 0; s < samples; ++s) {
    const int r = s * step;
    const Eigen::Vector3d left = body.left.row(r).transpose();
    const Eigen::Vector3d forward = left.cross(body.up);
    for (size_t p = 0; p < centroids.size(); ++p) {
      const Eigen::Vector3d v = (centroids[p].row(r) - body.root.row(r)).transpose() / body.size_mm;
      out.block<1, 3>(s, 3 * p) = Eigen::Vector3f(static_cast<float>(v.dot(left)),
                                                  static_cast<float>(v.dot(body.up)),
                                                  static_cast<float>(v.dot(forward)));
    }
  }
  return out;
}

struct Match {
  int take = 0;
  int start = 0, end = 0;  // frames
  double cost = 0.0;
};

// Subsequence DTW of `query` (n x d) in `take` (m x d): for every end sample
// the cheapest open-begin path, by mean cell cost along it; the best
// non-overlapping ends are kept (at most `keep`).
std::vector<Match> SubsequenceDtw(const Eigen::MatrixXf& query, const Eigen::MatrixXf& take,
                                  int take_index, int step, int keep) {
  const int n = static_cast<int>(query.rows()), m = static_cast<int>(take.rows());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost_prev(m, inf), cost_cur(m);
  std::vector<int> len_prev(m, 0), len_cur(m), start_prev(m), start_cur(m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const double c = (query.row(i) - take.row(j)).norm();
      double best = inf;
      int len = 0, start = j;
      auto consider = [&](double total, int l, int s) {
        if (l > 0 && total / l < (len > 0 ? best / len : inf)) {
          best = total;
          len = l;
          start = s;
        }
      };
      if (i == 0) {
        best = 0.0;  // open begin
      } else {
        consider(cost_prev[j], len_prev[j], start_prev[j]);
        if (j > 0) consider(cost_prev[j - 1], len_prev[j - 1], start_prev[j - 1]);
      }
      if (j > 0 && i > 0) consider(cost_cur[j - 1], len_cur[j - 1], start_cur[j - 1]);
      cost_cur[j] = best + c;
      len_cur[j] = len + 1;
      start_cur[j] = i == 0 ? j : start;
    }
    std::swap(cost_prev, cost_cur);
    std::swap(len_prev, len_cur);
    std::swap(start_prev, start_cur);
  }
  std::vector<Match> ends;
  for (int j = 0; j < m; ++j)
    ends.push_back({take_index, start_prev[j] * step, (j + 1) * step, cost_prev[j] / len_prev[j]});
  std::sort(ends.begin(), ends.end(), [](const Match& a, const Match& b) { return a.cost < b.cost; });
  std::vector<Match> kept;
  for (const Match& e : ends) {
    if (static_cast<int>(kept.size()) == keep) break;
    bool overlaps = false;
    for (const Match& k : kept) overlaps = overlaps || (e.start < k.end && k.start < e.end);
    if (!overlaps) kept.push_back(e);
  }
  return kept;
}

// At least half of [start, end) inside spans of `label` of the take.
bool Right(const CompositeTake& take, const std::string& label, int start, int end) {
  int inside = 0;
  for (size_t s = 0; s < take.spans.size(); ++s)
    if (take.labels[s] == label)
      inside += std::max(0, std::min(end, take.spans[s].second) - std::max(start, take.spans[s].first));
  return 2 * inside >= end - start;
}

struct Score {
  double p1 = 0, pk = 0, cpu_s = 0;
  int queries = 0;
  void Add(const std::vector<bool>& right, int k, double cpu) {
    ++queries;
    cpu_s += cpu;
    if (!right.empty() && right[0]) p1 += 1;
    int n = 0;
    for (int i = 0; i < static_cast<int>(right.size()) && i < k; ++i) n += right[i] ? 1 : 0;
    pk += static_cast<double>(n) / k;
  }
};

// Per window scale, an index as `hours` of stored motion would make: the
// windows of `db` copied with N(0, 0.05) noise until it holds 2 / length
// windows per stored second.
Status ScaledIndexes(const std::string& db, double hours,
                     std::vector<std::unique_ptr<FeatureIndex>>* out) {
  std::unique_ptr<Catalog> catalog;
  MOTIONDB_RETURN_IF_ERROR(Catalog::Open(db, &catalog));
  std::array<std::vector<float>, kWindowScales> windows;
  MOTIONDB_RETURN_IF_ERROR(catalog->ForEachMotionIndex([&](const MotionIndexEntry& e) {
    for (int s = 0; s < kWindowScales; ++s)
      windows[s].insert(windows[s].end(), e.window_features[s].begin(), e.window_features[s].end());
  }));
  Rng rng(99);
  out->clear();
  for (int s = 0; s < kWindowScales; ++s) {
    out->push_back(NewKdTreeIndex());
    const int64_t n = static_cast<int64_t>(hours * 3600 * 2 / WindowScaleSeconds(s));
    const int64_t have = static_cast<int64_t>(windows[s].size() / kFeatureDims);
    std::vector<float> v(kFeatureDims);
    for (int64_t i = 0; i < n && have > 0; ++i) {
      const float* src = windows[s].data() + (i % have) * kFeatureDims;
      for (int d = 0; d < kFeatureDims; ++d) {
        // Box-Muller from two uniform draws of the bench's own generator.
        const double u1 = (rng.Next() >> 11) * 0x1.0p-53 + 1e-300, u2 = (rng.Next() >> 11) * 0x1.0p-53;
        v[d] = src[d] + (i < have ? 0.0f : static_cast<float>(0.05 * std::sqrt(-2 * std::log(u1)) *
                                                               std::cos(2 * M_PI * u2)));
      }
      MOTIONDB_RETURN_IF_ERROR((*out)[s]->Add(SegmentKey{i + 1, 0}, v));
    }
  }
  return Status::OK();
}

// Held-out queries: every other clip of a label (shuffled), up to Q; a
// label needs a clip left for the takes.
void SplitQueries(const std::vector<LabelledClip>& clips, int per_label, Rng* rng,
                  std::vector<const LabelledClip*>* pool,
                  std::vector<const LabelledClip*>* queries) {
  std::map<std::string, std::vector<const LabelledClip*>> by_label;
  for (const LabelledClip& c : clips) by_label[c.label].push_back(&c);
  for (auto& [label, list] : by_label) {
    for (size_t i = list.size(); i > 1; --i)
      std::swap(list[i - 1], list[rng->Below(static_cast<int>(i))]);
    const int held = std::min<int>(per_label, static_cast<int>(list.size()) / 2);
    for (int i = 0; i < static_cast<int>(list.size()); ++i)
      (i < held ? queries : pool)->push_back(list[i]);
  }
}

// The stored side: composite takes, ingested, with their DTW poses.
struct Corpus {
  std::unique_ptr<MotionStore> store;
  std::vector<CompositeTake> takes;
  std::vector<Eigen::MatrixXf> take_poses;
  double stored_s = 0, ingest_cpu = 0;
};

Status BuildCorpus(const std::vector<const LabelledClip*>& pool, const std::string& db, int count,
                   Rng* rng, Corpus* c) {
  MOTIONDB_RETURN_IF_ERROR(MotionStore::Open(db, &c->store));
  c->takes.resize(count);
  for (int t = 0; t < count; ++t) {
    CompositeTake& take = c->takes[t];
    MOTIONDB_RETURN_IF_ERROR(BuildComposite(pool, 5, 2, 3, 0.5, rng, &take));
    take.motion.name = "take_" + std::to_string(t);
    IngestOptions io;
    io.fit.auto_segments = io.fit.auto_size = true;
    IngestResult r;
    const double c0 = ThreadCpuSeconds();
    MOTIONDB_RETURN_IF_ERROR(c->store->Ingest(take.motion, "", io, &r));
    c->ingest_cpu += ThreadCpuSeconds() - c0;
    c->stored_s += take.motion.duration_s();
    c->take_poses.push_back(DtwPoses(take.motion));
  }
  return Status::OK();
}

struct Results {
  std::map<std::string, Score> ours, dtw;  // by label; "" = overall
  double feature_cpu = 0, scaled_cpu = 0;
};

// One query through the store, and the same search on the large indexes:
// the lengths bracketing the clip's, as many hits as MotionStore first asks
// each for.
Status RunOurs(const Corpus& c, const LabelledClip& q, const Flags& flags,
               const std::vector<std::unique_ptr<FeatureIndex>>& scaled, Results* res) {
  QueryOptions options;
  options.k = flags.k;
  const double c0 = ThreadCpuSeconds();
  std::vector<QueryHit> hits;
  Status st = c.store->QueryByClip(q.motion, options, &hits);
  const double cpu = ThreadCpuSeconds() - c0;
  if (!st.ok()) return Status::Internal(q.motion.name + ": " + st.ToString());
  const double f0 = ThreadCpuSeconds();
  std::vector<float> features;
  SegmentModel whole;
  whole.end = q.motion.frames();
  ComputeSegmentFeatures(q.motion, whole, &features);
  res->feature_cpu += ThreadCpuSeconds() - f0;
  const double s0 = ThreadCpuSeconds();
  for (int scale : scaled.empty() ? std::vector<int>() : QueryScales(q.motion.duration_s())) {
    SearchParams params;
    params.k = 4 * flags.k;
    std::vector<SegmentHit> found;
    MOTIONDB_RETURN_IF_ERROR(scaled[scale]->Search(features, params, &found));
  }
  res->scaled_cpu += ThreadCpuSeconds() - s0;
  std::vector<bool> right;
  for (const QueryHit& h : hits)
    right.push_back(Right(c.takes[std::atoi(h.motion.c_str() + 5)], q.label, h.start, h.end));
  res->ours[""].Add(right, flags.k, cpu);
  res->ours[q.label].Add(right, flags.k, cpu);
  return Status::OK();
}

void RunDtw(const Corpus& c, const LabelledClip& q, int k, Results* res) {
  const double d0 = ThreadCpuSeconds();
  const Eigen::MatrixXf qp = DtwPoses(q.motion);
  const int step = std::max(1, static_cast<int>(std::lround(q.motion.fps / 10.0)));
  std::vector<Match> all;
  for (size_t t = 0; t < c.takes.size(); ++t) {
    std::vector<Match> m = SubsequenceDtw(qp, c.take_poses[t], static_cast<int>(t), step, k);
    all.insert(all.end(), m.begin(), m.end());
  }
  std::sort(all.begin(), all.end(), [](const Match& a, const Match& b) { return a.cost < b.cost; });
  const double cpu = ThreadCpuSeconds() - d0;
  std::vector<bool> right;
  for (int i = 0; i < k && i < static_cast<int>(all.size()); ++i)
    right.push_back(Right(c.takes[all[i].take], q.label, all[i].start, all[i].end));
  res->dtw[""].Add(right, k, cpu);
  res->dtw[q.label].Add(right, k, cpu);
}

void PrintCosts(const Corpus& c, const Results& res, const Flags& flags,
                const std::vector<std::unique_ptr<FeatureIndex>>& scaled) {
  const Score& o = res.ours.at("");
  const auto d_it = res.dtw.find("");
  const double ours_ms = 1e3 * o.cpu_s / o.queries, feat_ms = 1e3 * res.feature_cpu / o.queries;
  std::printf("\nquery cost (thread CPU): ours %.2f ms (clip features %.2f ms, search %.2f ms)",
              ours_ms, feat_ms, ours_ms - feat_ms);
  if (d_it == res.dtw.end()) {
    std::printf("\n");
    return;
  }
  const double dtw_ms = 1e3 * d_it->second.cpu_s / d_it->second.queries;
  std::printf("; sDTW %.1f ms over %.0f s stored (%.4f ms per stored second): %.2fx ours\n",
              dtw_ms, c.stored_s, dtw_ms / c.stored_s, dtw_ms / ours_ms);
  if (scaled.empty()) return;
  int64_t windows = 0;
  for (const auto& index : scaled) windows += index->size();
  const double search_ms = 1e3 * res.scaled_cpu / o.queries;
  const double scaled_dtw_ms = dtw_ms / c.stored_s * flags.scale_hours * 3600;
  std::printf("at %.0f h stored (%lld windows): ours %.2f ms (clip features %.2f ms, search "
              "%.2f ms), sDTW %.0f ms (linear in the stored seconds): %.0fx ours\n",
              flags.scale_hours, static_cast<long long>(windows), feat_ms + search_ms, feat_ms,
              search_ms, scaled_dtw_ms, scaled_dtw_ms / (feat_ms + search_ms));
}

void PrintReport(const Corpus& c, const Results& res, const Flags& flags, size_t queries,
                 const std::vector<std::unique_ptr<FeatureIndex>>& scaled) {
  StoreStats stats;
  c.store->Stats(&stats);
  std::printf("%d composite takes (seed %llu): %.0f s of motion, %lld segments, %lld windows; "
              "ingest %.1f s CPU (%.0fx real time); %zu held-out query clips, k = %d\n\n",
              flags.takes, static_cast<unsigned long long>(flags.seed), c.stored_s,
              static_cast<long long>(stats.indexed_segments),
              static_cast<long long>(stats.indexed_windows), c.ingest_cpu,
              c.stored_s / c.ingest_cpu, queries, flags.k);
  std::printf("| label | queries | ours P@1 | P@%d | sDTW P@1 | P@%d |\n"
              "|---|---:|---:|---:|---:|---:|\n", flags.k, flags.k);
  for (const auto& [label, s] : res.ours) {
    const auto d = res.dtw.find(label);
    const bool has = d != res.dtw.end() && d->second.queries > 0;
    std::printf("| %s | %d | %.3f | %.3f | %.3f | %.3f |\n",
                label.empty() ? "**overall**" : label.c_str(), s.queries, s.p1 / s.queries,
                s.pk / s.queries, has ? d->second.p1 / d->second.queries : 0.0,
                has ? d->second.pk / d->second.queries : 0.0);
  }
  PrintCosts(c, res, flags, scaled);
}

Status RunBench(const Flags& flags, const std::string& db) {
  const std::string dir = DataDir();
  if (dir.empty()) return Status::NotFound("no shared data (set MOTIONDB_DATA)");
  std::vector<LabelledClip> clips;
  MOTIONDB_RETURN_IF_ERROR(LoadAmcClips(dir, &clips));
  Rng rng(flags.seed);
  std::vector<const LabelledClip*> pool, queries;
  SplitQueries(clips, flags.queries_per_label, &rng, &pool, &queries);
  Corpus corpus;
  MOTIONDB_RETURN_IF_ERROR(BuildCorpus(pool, db, flags.takes, &rng, &corpus));
  std::vector<std::unique_ptr<FeatureIndex>> scaled;
  if (flags.scale_hours > 0) MOTIONDB_RETURN_IF_ERROR(ScaledIndexes(db, flags.scale_hours, &scaled));
  Results res;
  for (const LabelledClip* q : queries) {
    MOTIONDB_RETURN_IF_ERROR(RunOurs(corpus, *q, flags, scaled, &res));
    if (flags.dtw) RunDtw(corpus, *q, flags.k, &res);
  }
  PrintReport(corpus, res, flags, queries.size(), scaled);
  return Status::OK();
}

}  // namespace

int main(int argc, char** argv) {
  Flags flags;
  const int parsed = ParseFlags(argc, argv, &flags);
  if (parsed >= 0) return parsed;
  const std::string db = std::string("/tmp/subsequence_bench_") + std::to_string(getpid()) + ".db";
  const Status st = RunBench(flags, db);
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((db + suffix).c_str());
  if (!st.ok()) {
    std::fprintf(stderr, "subsequence_bench: %s\n", st.ToString().c_str());
    return 1;
  }
  return 0;
}
