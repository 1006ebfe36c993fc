// Segmentation of long takes (issue 13): boundary F1 on composite takes
// with known boundaries, beside fixed-window baselines.
//
// Usage: segment_bench [--takes N] [--seed S] [--spans N] [--reps A-B]
//                      [--blend S] [--tolerance S] [--single]
//                      [--threshold X] [--window S] [--context S] [--gap S]
//                      [--refine S]
// Composite takes join CMU ASF/AMC clips of catalog.csv (all read with one
// skeleton) into --spans action spans of A..B repetitions each, neighbours
// of different labels, the root carried on and each join blended over
// --blend seconds (bench/labelled_clips.h). --single makes every span one
// clip (A = B = 1). A predicted cut within --tolerance seconds of a true
// boundary is a hit. The change-point options default to core's.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "bench/labelled_clips.h"
#include "core/model/change_points.h"
#include "core/model/fit.h"

using namespace motiondb;
using namespace motiondb::bench;

namespace {

struct Flags {
  int takes = 20;
  uint64_t seed = 11;
  int spans = 5;
  int min_reps = 2, max_reps = 3;
  double blend_s = 0.5;
  double tolerance_s = 0.5;
  ChangePointOptions change;
  bool long_takes = true;
  int repeats = 3;
};

// Fills *f from argv; -1 to go on, else the exit status.
int ParseFlags(int argc, char** argv, Flags* f) {
  CLI::App app("Segmentation of long takes: boundary F1 on composite takes", "segment_bench");
  ShowDefaults(&app);
  std::string reps = std::to_string(f->min_reps) + "-" + std::to_string(f->max_reps);
  bool single = false, no_long_takes = false;
  app.add_option("--takes", f->takes, "composite takes")->check(Above(0));
  app.add_option("--seed", f->seed, "random seed");
  app.add_option("--spans", f->spans, "action spans per take")->check(AtLeast(2));
  app.add_option("--reps", reps, "clips per span, A-B (or A)");
  app.add_flag("--single", single, "every span one clip (--reps 1-1)");
  app.add_option("--blend", f->blend_s, "seconds each join is blended over");
  app.add_option("--tolerance", f->tolerance_s, "seconds a cut may be off and still hit");
  app.add_option("--threshold", f->change.threshold, "change points: novelty threshold");
  app.add_option("--window", f->change.window_s, "change points: window seconds");
  app.add_option("--context", f->change.min_context_s, "change points: context seconds");
  app.add_option("--gap", f->change.min_gap_s, "change points: minimum gap seconds");
  app.add_option("--refine", f->change.refine_s, "change points: refine seconds");
  app.add_flag("--no-long-takes", no_long_takes, "skip the long takes of the shared data");
  app.add_option("--repeats", f->repeats, "repeats of the long-take timing");
  app.callback([&] {
    const size_t dash = reps.find('-');
    f->min_reps = std::atoi(reps.c_str());
    f->max_reps = dash == std::string::npos ? f->min_reps : std::atoi(reps.c_str() + dash + 1);
    if (single) f->min_reps = f->max_reps = 1;
    if (f->min_reps < 1 || f->max_reps < f->min_reps)
      throw CLI::ValidationError("--reps", "needs A-B with 1 <= A <= B, got " + reps);
    f->long_takes = !no_long_takes;
  });
  return ParseBenchFlags(&app, argc, argv);
}

// Cuts every `seconds`: the fixed-grid baseline.
std::vector<int> GridCuts(int frames, double fps, double seconds) {
  std::vector<int> cuts;
  const int step = std::max(1, static_cast<int>(seconds * fps + 0.5));
  for (int f = step; f < frames; f += step) cuts.push_back(f);
  return cuts;
}

struct Tally {
  int predicted = 0, truth = 0, hits = 0;
  void Add(const std::vector<int>& p, const std::vector<int>& t, int tolerance) {
    const BoundaryScore s = ScoreBoundaries(p, t, tolerance);
    predicted += static_cast<int>(p.size());
    truth += static_cast<int>(t.size());
    hits += static_cast<int>(s.recall * t.size() + 0.5);
  }
  void Print(const char* name) const {
    const double p = predicted ? static_cast<double>(hits) / predicted : 0;
    const double r = truth ? static_cast<double>(hits) / truth : 0;
    const double f1 = p + r > 0 ? 2 * p * r / (p + r) : 0;
    std::printf("| %-34s | %5d | %5d | %5.3f | %5.3f | %5.3f |\n", name, predicted, hits, p,
                r, f1);
  }
};

// Parameters of a fitted model: weights per coordinate plus frequencies.
int64_t Parameters(const MotionModel& model) {
  int64_t k = 0;
  for (const SegmentModel& s : model.segments)
    k += static_cast<int64_t>(s.weights.size()) + static_cast<int64_t>(s.frequencies_hz.size());
  return k;
}

// Fits `m` with `options` `repeats` times; the fastest thread CPU time.
Status TimedFit(const Motion& m, const FitOptions& options, int repeats, MotionModel* model,
                double* cpu_s) {
  *cpu_s = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = ThreadCpuSeconds();
    MOTIONDB_RETURN_IF_ERROR(FitMotion(m, options, model));
    *cpu_s = std::min(*cpu_s, ThreadCpuSeconds() - c0);
  }
  return Status::OK();
}

// The real long takes: automatic segmentation at AICc sizes against a fixed
// 2 s grid at 2 x 100.
int LongTakes(const std::string& dir, int repeats) {
  const char* takes[] = {"HDM_bd_05-01_01_120.c3d", "85_12.c3d", "135_02.c3d"};
  std::printf("\n| take | s | ours: segments | max seg mpjpe mm | mpjpe mm | parameters | "
              "CPU s | x real time | 2 s grid: segments | max seg mpjpe mm | parameters | "
              "CPU s |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const char* name : takes) {
    Motion m;
    Status st = ReadMotionFile(dir + "/numediart_mocaprecovery/" + name, ReadOptions(), &m);
    FitOptions ours;
    ours.auto_segments = ours.auto_size = true;
    FitOptions grid;
    for (int f = 240; f < m.frames(); f += 240) grid.cuts.push_back(f);
    MotionModel a, b;
    double cpu_a = 0, cpu_b = 0;
    if (st.ok()) st = TimedFit(m, ours, repeats, &a, &cpu_a);
    if (st.ok()) st = TimedFit(m, grid, 1, &b, &cpu_b);
    if (!st.ok()) {
      std::fprintf(stderr, "segment_bench: %s: %s\n", name, st.ToString().c_str());
      return 1;
    }
    auto worst = [](const MotionModel& model) {
      double w = 0;
      for (const SegmentModel& s : model.segments) w = std::max(w, s.mpjpe_mm);
      return w;
    };
    std::printf("| %s | %.1f | %zu | %.2f | %.2f | %lld | %.3f | %.0f | %zu | %.2f | %lld | %.2f |\n",
                m.name.c_str(), m.duration_s(), a.segments.size(), worst(a), a.mpjpe_mm,
                static_cast<long long>(Parameters(a)), cpu_a, m.duration_s() / cpu_a,
                b.segments.size(), worst(b), static_cast<long long>(Parameters(b)), cpu_b);
    for (const SegmentModel& s : a.segments)
      std::printf("    [%d, %d) %.1f s: %d x %d, %.2f mm\n", s.start, s.end,
                  s.frames() / m.fps, s.basis.oscillators, s.basis.satellites(), s.mpjpe_mm);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Flags flags;
  const int parsed = ParseFlags(argc, argv, &flags);
  if (parsed >= 0) return parsed;
  const std::string dir = DataDir();
  std::vector<LabelledClip> clips;
  Status st = dir.empty() ? Status::NotFound("no shared data (set MOTIONDB_DATA)")
                          : LoadAmcClips(dir, &clips);
  if (!st.ok()) {
    std::fprintf(stderr, "segment_bench: %s\n", st.ToString().c_str());
    return 1;
  }
  std::vector<const LabelledClip*> pool;
  for (const LabelledClip& c : clips) pool.push_back(&c);
  Rng rng(flags.seed);
  Tally ours, fitted, grid2, grid_mean;
  double seconds = 0, cpu = 0, fit_cpu = 0;
  int truth_count = 0;
  for (int t = 0; t < flags.takes; ++t) {
    CompositeTake take;
    st = BuildComposite(pool, flags.spans, flags.min_reps, flags.max_reps, flags.blend_s,
                        &rng, &take);
    if (!st.ok()) {
      std::fprintf(stderr, "segment_bench: %s\n", st.ToString().c_str());
      return 1;
    }
    const Motion& m = take.motion;
    const int tolerance = static_cast<int>(flags.tolerance_s * m.fps + 0.5);
    const double c0 = ThreadCpuSeconds();
    ChangePoints found;
    st = FindChangePoints(m, flags.change, &found);
    cpu += ThreadCpuSeconds() - c0;
    if (!st.ok()) {
      std::fprintf(stderr, "segment_bench: %s\n", st.ToString().c_str());
      return 1;
    }
    seconds += m.duration_s();
    truth_count += static_cast<int>(take.boundaries.size());
    ours.Add(found.cuts, take.boundaries, tolerance);
    // What ingest stores: content cuts plus the model pass's splits.
    FitOptions fit;
    fit.auto_segments = fit.auto_size = true;
    fit.change_points = flags.change;
    MotionModel model;
    const double f0 = ThreadCpuSeconds();
    st = FitMotion(m, fit, &model);
    fit_cpu += ThreadCpuSeconds() - f0;
    if (!st.ok()) {
      std::fprintf(stderr, "segment_bench: %s\n", st.ToString().c_str());
      return 1;
    }
    std::vector<int> cuts;
    for (size_t i = 1; i < model.segments.size(); ++i) cuts.push_back(model.segments[i].start);
    fitted.Add(cuts, take.boundaries, tolerance);
    grid2.Add(GridCuts(m.frames(), m.fps, 2.0), take.boundaries, tolerance);
    grid_mean.Add(GridCuts(m.frames(), m.fps, m.duration_s() / flags.spans), take.boundaries,
                  tolerance);
  }
  std::printf("%d composite takes (seed %llu): %d spans of %d-%d clips each, blend %.2f s, "
              "%.0f s of motion, %d true boundaries, tolerance +-%.2f s\n\n",
              flags.takes, static_cast<unsigned long long>(flags.seed), flags.spans,
              flags.min_reps, flags.max_reps, flags.blend_s, seconds, truth_count,
              flags.tolerance_s);
  std::printf("| %-34s | %5s | %5s | %5s | %5s | %5s |\n", "method", "cuts", "hits",
              "prec", "recall", "F1");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  ours.Print("ours: change points");
  fitted.Print("ours: as stored (+ model splits)");
  grid2.Print("fixed 2 s grid");
  grid_mean.Print("fixed grid, true mean span length");
  std::printf("\nchange points: %.1f ms CPU per take, %.0fx real time; segmentation + fit at "
              "AICc sizes: %.0fx real time\n",
              1e3 * cpu / flags.takes, seconds / std::max(cpu, 1e-9),
              seconds / std::max(fit_cpu, 1e-9));
  return flags.long_takes ? LongTakes(dir, flags.repeats) : 0;
}
