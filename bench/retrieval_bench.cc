// Retrieval quality on labelled motions: every motion is ingested (fitted)
// into a MotionStore, then ranked against all others; precision@1,
// precision@5 and mean average precision per label and overall, for our
// ranking and for three baselines computed in the same run on the same data:
//  (a) FFT: the dominant frequency per body part of the joints' velocities
//      (root-relative), log2 Hz, Euclidean;
//  (b) DTW on root-relative positions (per-part centroids, 30 Hz, summed
//      over parts): the expensive classic, one full DTW per stored motion;
//  (c) our frequencies alone (log2 f1, f2 per part), uniform weights.
// Plus query cost: per query, and extrapolated to 100k stored segments
// (kd-tree measured at 100k vectors; DTW from its measured per-pair cost).
//
// Labelled set: $MOTIONDB_DATA/catalog.csv rows of the CMU ASF/AMC clips and
// the CMU 131 BVH clips (the scaled_ copies are the same takes and are left
// out), labelled by `category`, plus a synthetic corpus (core/synth/synth.h, 8
// styles, labels synthetic-<style>). Labels with one member are distractors
// (ranked against, never queried).
//
// Reproduce:  cmake --build build --target retrieval_bench
//             build/retrieval_bench [--synth-per-style N] [--no-synth]
//                                   [--no-real] [--dump FILE]
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "bench/labelled_clips.h"
#include "core/features/descriptor.h"
#include "core/features/features.h"
#include "core/model/fit.h"
#include "core/io/motion_io.h"
#include "core/synth/synth.h"
#include "index/feature_index.h"
#include "index/motion_store.h"

using namespace motiondb;

namespace {

using bench::DataDir;
using bench::ThreadCpuSeconds;

struct Item {
  std::string name;
  std::string label;
  Motion motion;
};

// n x n distances (row = query); the diagonal is ignored.
using Matrix = std::vector<std::vector<double>>;

struct Scores {
  double p1 = 0, p5 = 0, ap = 0;
  int queries = 0;
};

// Per label and overall (key ""): mean over the queries of that label.
std::map<std::string, Scores> Evaluate(const std::vector<Item>& items,
                                       const Matrix& d) {
  const int n = static_cast<int>(items.size());
  std::map<std::string, int> count;
  for (const Item& it : items) ++count[it.label];
  std::map<std::string, Scores> s;
  for (int q = 0; q < n; ++q) {
    const std::string& label = items[q].label;
    const int relevant = count[label] - 1;
    if (relevant < 1) continue;
    std::vector<int> order;
    for (int j = 0; j < n; ++j)
      if (j != q) order.push_back(j);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return d[q][a] < d[q][b]; });
    double hits = 0, ap = 0, p5 = 0;
    for (size_t r = 0; r < order.size(); ++r) {
      if (items[order[r]].label != label) continue;
      hits += 1;
      ap += hits / (r + 1);
      if (r < 5) p5 += 1;
    }
    ap /= relevant;
    const double p1 = items[order[0]].label == label ? 1.0 : 0.0;
    for (const std::string& key : {label, std::string()}) {
      Scores& x = s[key];
      x.p1 += p1;
      x.p5 += p5 / 5.0;
      x.ap += ap;
      x.queries += 1;
    }
  }
  for (auto& [k, x] : s) {
    x.p1 /= x.queries;
    x.p5 /= x.queries;
    x.ap /= x.queries;
  }
  return s;
}

// Root (trunk centroid) per frame, frames x 3, ignoring missing samples.
Eigen::MatrixXd Root(const Motion& m) {
  Eigen::MatrixXd root = Eigen::MatrixXd::Zero(m.frames(), 3);
  Eigen::VectorXd n = Eigen::VectorXd::Zero(m.frames());
  bool any_trunk = false;
  for (int k = 0; k < m.points(); ++k)
    any_trunk |= m.point_parts[k] == static_cast<int>(BodyPart::kTrunk);
  for (int k = 0; k < m.points(); ++k) {
    if (any_trunk && m.point_parts[k] != static_cast<int>(BodyPart::kTrunk)) continue;
    for (int r = 0; r < m.frames(); ++r) {
      const Eigen::Vector3d p = m.positions.block<1, 3>(r, 3 * k).transpose();
      if (!p.allFinite()) continue;
      root.row(r) += p.transpose();
      n(r) += 1;
    }
  }
  for (int r = 0; r < m.frames(); ++r)
    if (n(r) > 0) root.row(r) /= n(r);
  return root;
}

// Baseline (a): per part, the peak of the summed power spectrum of the
// root-relative velocities of its points (0.25 .. 8 Hz), as log2 Hz.
std::vector<double> FftFeatures(const Motion& m) {
  const Eigen::MatrixXd root = Root(m);
  const int n = m.frames() - 1;
  std::vector<double> f(kNumBodyParts, 0.0);
  if (n < 8) return f;
  const int kmax = std::min(n / 2, static_cast<int>(8.0 * n / m.fps));
  const int kmin = std::max(1, static_cast<int>(std::ceil(0.25 * n / m.fps)));
  for (int part = 0; part < kNumBodyParts; ++part) {
    std::vector<double> power(kmax + 1, 0.0);
    bool any = false;
    for (int k = 0; k < m.points(); ++k) {
      if (m.point_parts[k] != part) continue;
      for (int a = 0; a < 3; ++a) {
        Eigen::VectorXd v(n);
        bool ok = true;
        for (int r = 0; r < n; ++r) {
          v(r) = ((m.positions(r + 1, 3 * k + a) - root(r + 1, a)) -
                  (m.positions(r, 3 * k + a) - root(r, a))) * m.fps;
          ok &= std::isfinite(v(r));
        }
        if (!ok) continue;
        any = true;
        v.array() -= v.mean();
        for (int b = kmin; b <= kmax; ++b) {
          std::complex<double> acc = 0;
          const double w = -2 * M_PI * b / n;
          for (int r = 0; r < n; ++r) acc += v(r) * std::polar(1.0, w * r);
          power[b] += std::norm(acc);
        }
      }
    }
    if (!any) continue;
    int best = kmin;
    for (int b = kmin; b <= kmax; ++b)
      if (power[b] > power[best]) best = b;
    f[part] = std::log2(best * m.fps / n);
  }
  return f;
}

double L2(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

void PrintTable(const char* title, const std::vector<Item>& items,
                const std::vector<std::string>& all_methods,
                const std::vector<std::map<std::string, Scores>>& all_scores,
                const std::vector<std::string>& wanted) {
  std::vector<std::string> methods;
  std::vector<std::map<std::string, Scores>> scores;
  for (size_t i = 0; i < all_methods.size(); ++i)
    if (std::find(wanted.begin(), wanted.end(), all_methods[i]) != wanted.end()) {
      methods.push_back(all_methods[i]);
      scores.push_back(all_scores[i]);
    }
  std::printf("\n%s\n| label | queries |", title);
  for (const std::string& m : methods) std::printf(" %s P@1 | P@5 | mAP |", m.c_str());
  std::printf("\n|---|---:|");
  for (size_t i = 0; i < methods.size(); ++i) std::printf("---:|---:|---:|");
  std::printf("\n");
  std::set<std::string> labels;
  for (const Item& it : items) labels.insert(it.label);
  labels.insert("");
  for (const std::string& l : labels) {
    auto it = scores[0].find(l);
    if (it == scores[0].end()) continue;
    std::printf("| %s | %d |", l.empty() ? "**overall**" : l.c_str(),
                it->second.queries);
    for (const auto& s : scores) {
      const Scores& x = s.at(l);
      std::printf(" %.3f | %.3f | %.3f |", x.p1, x.p5, x.ap);
    }
    std::printf("\n");
  }
  // Macro average over labels (each label counts once).
  std::printf("| macro (labels equal) | %zu |", labels.size() - 1);
  for (const auto& s : scores) {
    double p1 = 0, p5 = 0, ap = 0;
    int n = 0;
    for (const auto& [k, x] : s) {
      if (k.empty()) continue;
      p1 += x.p1, p5 += x.p5, ap += x.ap, ++n;
    }
    std::printf(" %.3f | %.3f | %.3f |", p1 / n, p5 / n, ap / n);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  int synth_per_style = 5;
  bool real = true;
  std::string dump_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--synth-per-style" && i + 1 < argc) {
      synth_per_style = std::atoi(argv[++i]);
    } else if (a == "--no-synth") {
      synth_per_style = 0;
    } else if (a == "--no-real") {
      real = false;
    } else if (a == "--dump" && i + 1 < argc) {
      dump_path = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: retrieval_bench [--synth-per-style N] [--no-synth] "
                   "[--no-real] [--dump FILE]\n");
      return 2;
    }
  }

  std::vector<Item> items;
  if (real) {
    const std::string dir = DataDir();
    if (dir.empty()) {
      std::fprintf(stderr, "retrieval_bench: no shared data folder with catalog.csv "
                           "found (set MOTIONDB_DATA)\n");
      return 1;
    }
    std::vector<bench::CatalogRow> rows;
    Status st = bench::ReadCatalog(dir, &rows);
    if (!st.ok()) {
      std::fprintf(stderr, "retrieval_bench: %s\n", st.ToString().c_str());
      return 1;
    }
    for (const bench::CatalogRow& r : rows) {
      const bool cmu_amc = r.source == "cmu_asfamc_terryum" && r.format == "amc";
      const bool cmu_bvh = r.source == "cmu_bvh_bvh11_131" && r.format == "bvh" &&
                           r.path.find("scaled_") == std::string::npos;
      if (!(cmu_amc || cmu_bvh) || r.category.empty()) continue;
      Item it;
      st = ReadMotionFile(dir + "/" + r.path, ReadOptions(), &it.motion);
      if (!st.ok()) {
        std::fprintf(stderr, "skip %s: %s\n", r.path.c_str(), st.ToString().c_str());
        continue;
      }
      it.name = it.motion.name;
      it.label = r.category;
      items.push_back(std::move(it));
    }
  }
  std::string synth_dir;
  if (synth_per_style > 0) {
    synth_dir = (std::filesystem::temp_directory_path() /
                 ("retrieval_bench_" + std::to_string(getpid())))
                    .string();
    SynthOptions so;
    so.out_dir = synth_dir;
    so.count = synth_per_style * static_cast<int>(SynthStyles().size());
    so.seed = 7;
    std::vector<SynthFile> files;
    Status st = WriteSynthCorpus(so, &files);
    if (!st.ok()) {
      std::fprintf(stderr, "synth: %s\n", st.ToString().c_str());
      return 1;
    }
    for (const SynthFile& sf : files) {
      Item it;
      st = ReadMotionFile(sf.path, ReadOptions(), &it.motion);
      if (!st.ok()) {
        std::fprintf(stderr, "synth %s: %s\n", sf.path.c_str(), st.ToString().c_str());
        return 1;
      }
      it.name = it.motion.name;
      it.label = "synthetic-" + sf.style;
      items.push_back(std::move(it));
    }
  }
  const int n = static_cast<int>(items.size());
  std::printf("labelled motions: %d\n", n);

  // Ingest: fit + features for every motion.
  std::unique_ptr<MotionStore> store;
  Status st = MotionStore::Open(":memory:", &store);
  if (!st.ok()) {
    std::fprintf(stderr, "open: %s\n", st.ToString().c_str());
    return 1;
  }
  double ingest_s = 0;
  for (Item& it : items) {
    IngestOptions io;
    io.label = it.label;
    IngestResult res;
    const double t0 = ThreadCpuSeconds();
    st = store->Ingest(it.motion, "", io, &res);
    ingest_s += ThreadCpuSeconds() - t0;
    if (!st.ok()) {
      std::fprintf(stderr, "ingest %s: %s\n", it.name.c_str(), st.ToString().c_str());
      return 1;
    }
  }
  std::printf("ingest (fit + features): %.2f s CPU total, %.3f s per motion\n",
              ingest_s, ingest_s / n);

  std::map<std::string, int> index_of;
  for (int i = 0; i < n; ++i) index_of[items[i].name] = i;
  std::vector<StoredMotion> stored(n);
  for (int i = 0; i < n; ++i) {
    st = store->GetMotion(items[i].name, &stored[i]);
    if (!st.ok()) return 1;
  }

  if (!dump_path.empty()) {
    // Per motion: label, stored features, FFT features, and the mean and
    // standard deviation of each normalised part trajectory (30 Hz).
    FILE* f = std::fopen(dump_path.c_str(), "w");
    TrajectoryOptions to;
    to.rate_hz = 30;
    to.max_samples = 1 << 20;
    for (int i = 0; i < n; ++i) {
      std::fprintf(f, "%s,%s", items[i].name.c_str(), items[i].label.c_str());
      for (float v : stored[i].segment_features[0]) std::fprintf(f, ",%g", v);
      for (double v : FftFeatures(items[i].motion)) std::fprintf(f, ",%g", v);
      PartTrajectories tr;
      if (!ComputePartTrajectories(items[i].motion.positions,
                                   items[i].motion.point_parts,
                                   items[i].motion.fps, to, &tr).ok())
        return 1;
      for (int p = 0; p < kNumBodyParts; ++p) {
        double mean[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
        const int m = tr.parts[p].empty() ? 0 : tr.samples;
        for (int r = 0; r < m; ++r)
          for (int c = 0; c < 3; ++c) {
            mean[c] += tr.parts[p][3 * r + c];
            sq[c] += double(tr.parts[p][3 * r + c]) * tr.parts[p][3 * r + c];
          }
        for (int c = 0; c < 3; ++c) {
          const double mu = m ? mean[c] / m : 0;
          const double sd = m ? std::sqrt(std::max(0.0, sq[c] / m - mu * mu)) : 0;
          std::fprintf(f, ",%g,%g", mu, sd);
        }
      }
      std::fprintf(f, "\n");
    }
    std::fclose(f);
  }
  std::vector<std::string> methods;
  std::vector<std::map<std::string, Scores>> scores;
  const double big = 1e300;

  // Ours: the store's own query path.
  auto run_store = [&](const std::string& title, const QueryOptions& qo,
                       double* per_query_s) {
    Matrix d(n, std::vector<double>(n, big));
    double t = 0;
    for (int q = 0; q < n; ++q) {
      std::vector<QueryHit> hits;
      const double t0 = ThreadCpuSeconds();
      Status s = store->QueryByMotion(items[q].name, -1, qo, &hits);
      t += ThreadCpuSeconds() - t0;
      if (!s.ok()) {
        std::fprintf(stderr, "query: %s\n", s.ToString().c_str());
        std::exit(1);
      }
      for (const QueryHit& h : hits) {
        const int j = index_of[h.motion];
        d[q][j] = std::min(d[q][j], h.distance);
      }
    }
    *per_query_s = t / n;
    methods.push_back(title);
    scores.push_back(Evaluate(items, d));
  };
  QueryOptions all;
  all.k = n;
  double ours_index_s = 0;
  run_store("ours", all, &ours_index_s);

  // (a) FFT dominant frequency per part.
  {
    std::vector<std::vector<double>> f(n);
    for (int i = 0; i < n; ++i) f[i] = FftFeatures(items[i].motion);
    Matrix d(n, std::vector<double>(n, 0));
    for (int q = 0; q < n; ++q)
      for (int j = 0; j < n; ++j) d[q][j] = L2(f[q], f[j]);
    methods.push_back("(a)fft");
    scores.push_back(Evaluate(items, d));
  }
  // (b) DTW on root-relative part trajectories at 30 Hz: in the
  // recording's axes and millimetres, and heading/size normalised.
  auto dtw_matrix = [&](bool normalise, bool from_model, double rate,
                        int max_samples, double* pair_s) {
    TrajectoryOptions to;
    to.rate_hz = rate;
    to.max_samples = max_samples;
    to.heading_normalise = normalise;
    to.scale_normalise = normalise;
    std::vector<PartTrajectories> tr(n);
    for (int i = 0; i < n; ++i) {
      Eigen::MatrixXd x;
      if (from_model) {
        if (!ReconstructMotion(stored[i].model, &x).ok()) std::exit(1);
      } else {
        x = items[i].motion.positions;
      }
      if (!ComputePartTrajectories(x, items[i].motion.point_parts,
                                   items[i].motion.fps, to, &tr[i]).ok())
        std::exit(1);
    }
    Matrix d(n, std::vector<double>(n, 0));
    const double t0 = ThreadCpuSeconds();
    int pairs = 0;
    for (int q = 0; q < n; ++q)
      for (int j = q + 1; j < n; ++j) {
        const auto pd = PartDtwDistances(tr[q], tr[j]);
        double s = 0;
        for (double x : pd) s += x;
        d[q][j] = d[j][q] = s;
        ++pairs;
      }
    *pair_s = (ThreadCpuSeconds() - t0) / pairs;
    return d;
  };
  double dtw_pair_s = 0, dtwn_pair_s = 0, small_pair_s = 0;
  {
    Matrix d = dtw_matrix(false, false, 30, 1 << 20, &dtw_pair_s);
    methods.push_back("(b)dtw");
    scores.push_back(Evaluate(items, d));
    d = dtw_matrix(true, false, 30, 1 << 20, &dtwn_pair_s);
    methods.push_back("(b')dtw-norm");
    scores.push_back(Evaluate(items, d));
  }
  // Experiment: re-rank the index's top C by DTW on trajectories
  // reconstructed from the stored networks.
  Matrix small = dtw_matrix(true, true, 10, 64, &small_pair_s);
  {
    Matrix idx(n, std::vector<double>(n, big));
    for (int q = 0; q < n; ++q) {
      std::vector<QueryHit> hits;
      if (!store->QueryByMotion(items[q].name, -1, all, &hits).ok()) return 1;
      for (const QueryHit& h : hits) idx[q][index_of[h.motion]] = h.distance;
    }
    for (int c : {8, 16, 32, 64, n}) {
      Matrix d(n, std::vector<double>(n, big));
      for (int q = 0; q < n; ++q) {
        std::vector<int> order;
        for (int j = 0; j < n; ++j)
          if (j != q) order.push_back(j);
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int b) { return idx[q][a] < idx[q][b]; });
        for (size_t r = 0; r < order.size(); ++r)
          d[q][order[r]] = static_cast<int>(r) < c ? small[q][order[r]] : 1e6 + r;
      }
      methods.push_back(c == n ? std::string("rr-all") : "rr" + std::to_string(c));
      scores.push_back(Evaluate(items, d));
    }
  }
  // (c) our frequencies alone (log2 of the two per-part oscillators),
  // uniform weights.
  {
    std::vector<std::vector<double>> f(n);
    for (int i = 0; i < n; ++i) {
      PartRhythms r;
      if (!ComputePartRhythms(items[i].motion, stored[i].model.segments[0], &r).ok())
        return 1;
      for (int p = 0; p < kNumBodyParts; ++p)
        for (int c = 0; c < 2; ++c)
          f[i].push_back(r.present[p] ? std::log2(r.frequencies_hz[p][c]) : 0.0);
    }
    Matrix d(n, std::vector<double>(n, 0));
    for (int q = 0; q < n; ++q)
      for (int j = 0; j < n; ++j) d[q][j] = L2(f[q], f[j]);
    methods.push_back("(c)freq");
    scores.push_back(Evaluate(items, d));
  }
  PrintTable("Retrieval (each motion queried against all others)", items, methods,
             scores, {"ours", "(a)fft", "(b)dtw", "(b')dtw-norm", "(c)freq"});
  PrintTable(
      "Experiment: the index's top C re-ranked by DTW on trajectories "
      "reconstructed from the stored networks (10 Hz, <= 64 samples), the rest "
      "in index order",
      items, methods, scores, {"ours", "rr8", "rr16", "rr32", "rr64", "rr-all"});

  // Cost.
  std::printf("\nQuery cost (thread CPU time)\n");
  std::printf("| method | per query, %d stored | per query, 100k stored (extrapolated) |\n", n);
  std::printf("|---|---:|---:|\n");
  std::printf("| ours (MotionStore::QueryByMotion: catalog read + index) | %.3f ms | see kd-tree row |\n",
              ours_index_s * 1e3);
  std::printf("| (b)dtw | %.3f ms (%.1f us/pair) | %.1f s |\n", dtw_pair_s * n * 1e3,
              dtw_pair_s * 1e6, dtw_pair_s * 1e5);
  std::printf("| (b')dtw-norm | %.3f ms (%.1f us/pair) | %.1f s |\n", dtwn_pair_s * n * 1e3,
              dtwn_pair_s * 1e6, dtwn_pair_s * 1e5);
  std::printf("| re-rank pair (10 Hz, <=64) | %.1f us/pair |  |\n", small_pair_s * 1e6);

  // The index at 100k segments: the stored vectors plus jittered copies
  // (each dimension + N(0, 0.25^2)), queried with the stored vectors, k=10.
  {
    std::unique_ptr<FeatureIndex> big_index = NewKdTreeIndex();
    std::mt19937_64 rng(3);
    std::normal_distribution<float> noise(0.0f, 0.25f);
    const int target = 100000;
    for (int i = 0; i < target; ++i) {
      std::vector<float> v = stored[i % n].segment_features[0];
      if (i >= n)
        for (float& x : v) x += noise(rng);
      if (!big_index->Add(SegmentKey{i, 0}, v).ok()) return 1;
    }
    SearchParams sp;
    sp.k = 10;
    std::vector<double> times;
    for (int rep = 0; rep < 5; ++rep)
      for (int q = 0; q < n; ++q) {
        std::vector<SegmentHit> hits;
        const double t0 = ThreadCpuSeconds();
        if (!big_index->Search(stored[q].segment_features[0], sp, &hits).ok()) return 1;
        times.push_back(ThreadCpuSeconds() - t0);
      }
    std::sort(times.begin(), times.end());
    double mean = 0;
    for (double t : times) mean += t;
    mean /= times.size();
    const double p99 = times[static_cast<size_t>(0.99 * (times.size() - 1))];
    std::printf("| ours: kd-tree search, 100k segments (k=10) | | mean %.3f ms, p99 %.3f ms |\n",
                mean * 1e3, p99 * 1e3);
    std::printf("| ratio (b')dtw-norm / ours at 100k | | %.0fx (mean) |\n",
                dtwn_pair_s * 1e5 / mean);
  }
  if (!synth_dir.empty()) std::filesystem::remove_all(synth_dir);
  return 0;
}
