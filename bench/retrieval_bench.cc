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
//                                   [--no-real] [--dump FILE] [--centers C]
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "bench/labelled_clips.h"
#include "bench/retrieval_baselines.h"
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
using bench::Item;
using bench::FftFeatures;
using bench::DumpDescriptors;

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
  // Macro average over the queried labels (each counts once).
  std::printf("| macro (labels equal) | %zu |", scores[0].size() - 1);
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

struct RetrievalFlags {
  int synth_per_style = 5;
  bool real = true;
  std::string dump_path, centers = "harmonic";
};

// Fills *f from argv; -1 to go on, else the exit status.
int ParseRetrievalFlags(int argc, char** argv, RetrievalFlags* f) {
  CLI::App app("Retrieval quality on labelled motions, beside baselines", "retrieval_bench");
  bench::ShowDefaults(&app);
  bool no_synth = false, no_real = false;
  app.add_option("--synth-per-style", f->synth_per_style, "synthetic files per style");
  app.add_flag("--no-synth", no_synth, "no synthetic files (--synth-per-style 0)");
  app.add_flag("--no-real", no_real, "no clips of the shared data");
  app.add_option("--dump", f->dump_path, "write per-motion descriptors to this CSV file");
  app.add_option("--centers", f->centers, "fit centers")
      ->check(CLI::IsMember({"harmonic", "nonlinear"}));
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (no_synth) f->synth_per_style = 0;
  f->real = !no_real;
  return parsed;
}

// The labelled CMU clips of the shared data's catalog.csv.
Status LoadRealItems(std::vector<Item>* items) {
  const std::string dir = DataDir();
  if (dir.empty()) {
    return Status::NotFound("no shared data folder with catalog.csv found (set MOTIONDB_DATA)");
  }
  std::vector<bench::CatalogRow> rows;
  MOTIONDB_RETURN_IF_ERROR(bench::ReadCatalog(dir, &rows));
  for (const bench::CatalogRow& r : rows) {
    const bool cmu_amc = r.source == "cmu_asfamc_terryum" && r.format == "amc";
    const bool cmu_bvh = r.source == "cmu_bvh_bvh11_131" && r.format == "bvh" &&
                         r.path.find("scaled_") == std::string::npos;
    if (!(cmu_amc || cmu_bvh) || r.category.empty()) continue;
    Item it;
    const Status st = ReadMotionFile(dir + "/" + r.path, ReadOptions(), &it.motion);
    if (!st.ok()) {
      std::fprintf(stderr, "skip %s: %s\n", r.path.c_str(), st.ToString().c_str());
      continue;
    }
    it.name = it.motion.name;
    it.label = r.category;
    items->push_back(std::move(it));
  }
  return Status::OK();
}

// Writes and reads per_style synthetic files of each style into synth_dir.
Status LoadSynthItems(int per_style, const std::string& synth_dir, std::vector<Item>* items) {
  SynthOptions so;
  so.out_dir = synth_dir;
  so.count = per_style * static_cast<int>(SynthStyles().size());
  so.seed = 7;
  std::vector<SynthFile> files;
  Status st = WriteSynthCorpus(so, &files);
  if (!st.ok()) return Status::IOError("synth: " + st.ToString());
  for (const SynthFile& sf : files) {
    Item it;
    st = ReadMotionFile(sf.path, ReadOptions(), &it.motion);
    if (!st.ok()) return Status::IOError("synth " + sf.path + ": " + st.ToString());
    it.name = it.motion.name;
    it.label = "synthetic-" + sf.style;
    items->push_back(std::move(it));
  }
  return Status::OK();
}

// Ingests (fits) every item into *store; thread CPU seconds in *seconds.
Status IngestAll(const std::vector<Item>& items, const std::string& centers, MotionStore* store,
                 double* seconds) {
  *seconds = 0;
  for (const Item& it : items) {
    IngestOptions io;
    ParseCenterKind(centers, &io.fit.centers);
    io.label = it.label;
    IngestResult res;
    const double t0 = ThreadCpuSeconds();
    const Status st = store->Ingest(it.motion, "", io, &res);
    *seconds += ThreadCpuSeconds() - t0;
    if (!st.ok()) return Status::IOError("ingest " + it.name + ": " + st.ToString());
  }
  return Status::OK();
}

constexpr double kFar = 1e300;  // distance of a motion a ranking did not return

// The labelled motions, ingested, and every ranking method's scores.
struct Run {
  std::vector<Item> items;
  std::unique_ptr<MotionStore> store;
  std::vector<StoredMotion> stored;
  std::map<std::string, int> index_of;
  std::vector<std::string> methods;
  std::vector<std::map<std::string, Scores>> scores;

  int n() const { return static_cast<int>(items.size()); }
  void Add(const std::string& method, const Matrix& d) {
    methods.push_back(method);
    scores.push_back(Evaluate(items, d));
  }
};

// The store's own query path: every motion against all, k = n.
Matrix StoreDistances(Run* run, bool mirror, bool tempo_invariant, double* per_query_s) {
  const int n = run->n();
  QueryOptions all;
  all.k = n;
  all.mirror = mirror;
  all.tempo_invariant = tempo_invariant;
  Matrix d(n, std::vector<double>(n, kFar));
  double t = 0;
  for (int q = 0; q < n; ++q) {
    std::vector<QueryHit> hits;
    const double t0 = ThreadCpuSeconds();
    Status s = run->store->QueryByMotion(run->items[q].name, -1, all, &hits);
    t += ThreadCpuSeconds() - t0;
    if (!s.ok()) {
      std::fprintf(stderr, "query: %s\n", s.ToString().c_str());
      std::exit(1);
    }
    for (const QueryHit& h : hits) {
      const int j = run->index_of[h.motion];
      d[q][j] = std::min(d[q][j], h.distance);
    }
  }
  *per_query_s = t / n;
  return d;
}

Matrix L2Distances(const std::vector<std::vector<double>>& f) {
  const size_t n = f.size();
  Matrix d(n, std::vector<double>(n, 0));
  for (size_t q = 0; q < n; ++q)
    for (size_t j = 0; j < n; ++j) d[q][j] = L2(f[q], f[j]);
  return d;
}

// (b) DTW on root-relative part trajectories, in the recording's axes and
// millimetres or heading/size normalised, from the motion or from its
// stored network; per-pair CPU seconds in *pair_s.
Matrix DtwDistances(const Run& run, bool normalise, bool from_model, double rate,
                    int max_samples, double* pair_s) {
  const int n = run.n();
  TrajectoryOptions to;
  to.rate_hz = rate;
  to.max_samples = max_samples;
  to.heading_normalise = normalise;
  to.scale_normalise = normalise;
  std::vector<PartTrajectories> tr(n);
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd x;
    if (from_model) {
      if (!ReconstructMotion(run.stored[i].model, &x).ok()) std::exit(1);
    } else {
      x = run.items[i].motion.positions;
    }
    if (!ComputePartTrajectories(x, run.items[i].motion.point_parts,
                                 run.items[i].motion.fps, to, &tr[i]).ok())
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
}

// Experiment: the index's top C re-ranked by `small` (DTW on trajectories
// reconstructed from the stored networks), the rest in index order.
void AddReRanked(const Matrix& small, Run* run) {
  const int n = run->n();
  QueryOptions all;
  all.k = n;
  Matrix idx(n, std::vector<double>(n, kFar));
  for (int q = 0; q < n; ++q) {
    std::vector<QueryHit> hits;
    if (!run->store->QueryByMotion(run->items[q].name, -1, all, &hits).ok()) std::exit(1);
    for (const QueryHit& h : hits) idx[q][run->index_of[h.motion]] = h.distance;
  }
  for (int c : {8, 16, 32, 64, n}) {
    Matrix d(n, std::vector<double>(n, kFar));
    for (int q = 0; q < n; ++q) {
      std::vector<int> order;
      for (int j = 0; j < n; ++j)
        if (j != q) order.push_back(j);
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return idx[q][a] < idx[q][b]; });
      for (size_t r = 0; r < order.size(); ++r)
        d[q][order[r]] = static_cast<int>(r) < c ? small[q][order[r]] : 1e6 + r;
    }
    run->Add(c == n ? std::string("rr-all") : "rr" + std::to_string(c), d);
  }
}

// (c) our frequencies alone (log2 of the two per-part oscillators).
bool FrequencyFeatures(const Run& run, std::vector<std::vector<double>>* f) {
  f->assign(run.n(), {});
  for (int i = 0; i < run.n(); ++i) {
    PartRhythms r;
    if (!ComputePartRhythms(run.items[i].motion, run.stored[i].model.segments[0], &r).ok())
      return false;
    for (int p = 0; p < kNumBodyParts; ++p)
      for (int c = 0; c < 2; ++c)
        (*f)[i].push_back(r.present[p] ? std::log2(r.frequencies_hz[p][c]) : 0.0);
  }
  return true;
}

struct Costs {
  double ours_query_s = 0, mirror_query_s = 0, tempo_query_s = 0, dtw_pair_s = 0, dtwn_pair_s = 0, small_pair_s = 0;
};

// Every method's distances, scored; false on a failed query.
bool RankAll(Run* run, Costs* costs) {
  run->Add("ours", StoreDistances(run, false, false, &costs->ours_query_s));
  run->Add("ours-mirror", StoreDistances(run, true, false, &costs->mirror_query_s));
  run->Add("ours-tempo", StoreDistances(run, false, true, &costs->tempo_query_s));
  std::vector<std::vector<double>> f(run->n());
  for (int i = 0; i < run->n(); ++i) f[i] = FftFeatures(run->items[i].motion);
  run->Add("(a)fft", L2Distances(f));
  run->Add("(b)dtw", DtwDistances(*run, false, false, 30, 1 << 20, &costs->dtw_pair_s));
  run->Add("(b')dtw-norm", DtwDistances(*run, true, false, 30, 1 << 20, &costs->dtwn_pair_s));
  AddReRanked(DtwDistances(*run, true, true, 10, 64, &costs->small_pair_s), run);
  if (!FrequencyFeatures(*run, &f)) return false;
  run->Add("(c)freq", L2Distances(f));
  return true;
}

// The index at 100k segments: the stored vectors plus jittered copies
// (each dimension + N(0, 0.25^2)), queried with the stored vectors, k=10.
bool PrintScaledIndexCost(const Run& run, const Costs& costs) {
  const int n = run.n();
  std::unique_ptr<FeatureIndex> big_index = NewKdTreeIndex();
  std::mt19937_64 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.25f);
  const int target = 100000;
  for (int i = 0; i < target; ++i) {
    std::vector<float> v = run.stored[i % n].segment_features[0];
    if (i >= n)
      for (float& x : v) x += noise(rng);
    if (!big_index->Add(SegmentKey{i, 0}, v).ok()) return false;
  }
  SearchParams sp;
  sp.k = 10;
  std::vector<double> times;
  for (int rep = 0; rep < 5; ++rep)
    for (int q = 0; q < n; ++q) {
      std::vector<SegmentHit> hits;
      const double t0 = ThreadCpuSeconds();
      if (!big_index->Search(run.stored[q].segment_features[0], sp, &hits).ok()) return false;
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
              costs.dtwn_pair_s * 1e5 / mean);
  return true;
}

bool PrintReport(const Run& run, const Costs& costs) {
  const int n = run.n();
  PrintTable("Retrieval (each motion queried against all others)", run.items, run.methods,
             run.scores, {"ours", "(a)fft", "(b)dtw", "(b')dtw-norm", "(c)freq"});
  PrintTable("Query options: --mirror (left/right swap too) and --tempo-invariant", run.items,
             run.methods, run.scores, {"ours", "ours-mirror", "ours-tempo", "(b')dtw-norm"});
  PrintTable(
      "Experiment: the index's top C re-ranked by DTW on trajectories "
      "reconstructed from the stored networks (10 Hz, <= 64 samples), the rest "
      "in index order",
      run.items, run.methods, run.scores, {"ours", "rr8", "rr16", "rr32", "rr64", "rr-all"});
  std::printf("\nQuery cost (thread CPU time)\n");
  std::printf("| method | per query, %d stored | per query, 100k stored (extrapolated) |\n", n);
  std::printf("|---|---:|---:|\n");
  std::printf("| ours (MotionStore::QueryByMotion: catalog read + index) | %.3f ms | see kd-tree row |\n",
              costs.ours_query_s * 1e3);
  std::printf("| ours --mirror / --tempo-invariant | %.3f / %.3f ms | |\n",
              costs.mirror_query_s * 1e3, costs.tempo_query_s * 1e3);
  std::printf("| (b)dtw | %.3f ms (%.1f us/pair) | %.1f s |\n", costs.dtw_pair_s * n * 1e3,
              costs.dtw_pair_s * 1e6, costs.dtw_pair_s * 1e5);
  std::printf("| (b')dtw-norm | %.3f ms (%.1f us/pair) | %.1f s |\n",
              costs.dtwn_pair_s * n * 1e3, costs.dtwn_pair_s * 1e6, costs.dtwn_pair_s * 1e5);
  std::printf("| re-rank pair (10 Hz, <=64) | %.1f us/pair |  |\n", costs.small_pair_s * 1e6);
  return PrintScaledIndexCost(run, costs);
}

// Loads, ingests and ranks; the exit status.
int RunBench(const RetrievalFlags& flags, const std::string& synth_dir) {
  Run run;
  Status st;
  if (flags.real) st = LoadRealItems(&run.items);
  if (st.ok() && flags.synth_per_style > 0)
    st = LoadSynthItems(flags.synth_per_style, synth_dir, &run.items);
  if (st.ok()) {
    std::printf("labelled motions: %d\n", run.n());
    st = MotionStore::Open(":memory:", &run.store);
  }
  double ingest_s = 0;
  if (st.ok()) st = IngestAll(run.items, flags.centers, run.store.get(), &ingest_s);
  if (!st.ok()) {
    std::fprintf(stderr, "retrieval_bench: %s\n", st.ToString().c_str());
    return 1;
  }
  const int n = run.n();
  std::printf("ingest (fit + features): %.2f s CPU total, %.3f s per motion\n",
              ingest_s, ingest_s / n);
  run.stored.resize(n);
  for (int i = 0; i < n; ++i) {
    run.index_of[run.items[i].name] = i;
    if (!run.store->GetMotion(run.items[i].name, &run.stored[i]).ok()) return 1;
  }
  if (!flags.dump_path.empty() && !DumpDescriptors(flags.dump_path, run.items, run.stored).ok())
    return 1;
  Costs costs;
  if (!RankAll(&run, &costs)) return 1;
  return PrintReport(run, costs) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  RetrievalFlags flags;
  const int parsed = ParseRetrievalFlags(argc, argv, &flags);
  if (parsed >= 0) return parsed;
  const std::string synth_dir =
      (std::filesystem::temp_directory_path() / ("retrieval_bench_" + std::to_string(getpid())))
          .string();
  const int status = RunBench(flags, synth_dir);
  if (flags.synth_per_style > 0) std::filesystem::remove_all(synth_dir);
  return status;
}
