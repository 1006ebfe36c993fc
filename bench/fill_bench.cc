// Gap filling on real recordings: gaps of 0.1, 0.5, 1 and 2 s are planted
// in recorded samples (each gap with recorded samples on both sides; many
// gaps per take at once, so other points can be missing at the same
// frames), then every method fills them. Prints the mean Euclidean error
// per gap length and method over all planted samples, the combined fill's
// ratio to the best baseline, and each method's speed in multiples of real
// time (thread CPU time; comb_rt: the combined fill's, per take and length).
//   build/fill_bench [--gaps-per-take 20] [--seed 1]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/model/gap_fill.h"

namespace motiondb {
namespace {

// numediart (real markers: CMU and HDM05 takes), CMU 131 (BVH joint
// positions) and CMU ASF/AMC joint positions.
const char* const kTakes[] = {
    "numediart_mocaprecovery/85_02.c3d",
    "numediart_mocaprecovery/135_02.c3d",
    "numediart_mocaprecovery/HDM_mm_01-02_03_120.c3d",
    "numediart_mocaprecovery/HDM_bd_05-01_01_120.c3d",
    "cmu_bvh_bvh11_131/131_01.bvh",
    "cmu_bvh_bvh11_131/131_03.bvh",
    "cmu_asfamc_terryum/10_01.amc",
};
const double kGapSeconds[] = {0.1, 0.5, 1.0, 2.0};
const FillMethod kMethods[] = {FillMethod::kLinear, FillMethod::kCubicSpline,
                               FillMethod::kIterativeSvd, FillMethod::kCombined};
constexpr int kNumMethods = 4;
constexpr int kNumLengths = 4;

struct Planted {
  int point, start, end;
};

// Gaps of `length` frames where the take has recorded samples over
// [start - 1, end]; gaps of one point never touch each other.
std::vector<Planted> PlantGaps(const Motion& m, int length, int count,
                               std::mt19937* rng) {
  std::vector<Planted> out;
  std::vector<std::vector<char>> used(m.points(),
                                      std::vector<char>(m.frames(), 0));
  std::uniform_int_distribution<int> pick_point(0, m.points() - 1);
  std::uniform_int_distribution<int> pick_start(1, m.frames() - length - 2);
  for (int tries = 0; tries < 200 * count && static_cast<int>(out.size()) < count;
       ++tries) {
    const int p = pick_point(*rng), s = pick_start(*rng);
    bool ok = true;
    for (int f = s - 1; f <= s + length && ok; ++f) {
      ok = !used[p][f] && m.positions.block<1, 3>(f, 3 * p).allFinite();
    }
    if (!ok) continue;
    for (int f = s - 1; f <= s + length; ++f) used[p][f] = 1;
    out.push_back(Planted{p, s, s + length});
  }
  return out;
}

struct Totals {
  double error_sum[kNumLengths][kNumMethods] = {};
  long samples[kNumLengths] = {};
  double cpu_s[kNumMethods] = {};
  double take_s[kNumMethods] = {};
};

// Plants the gaps of one length in `m`, fills them with every method and
// adds the errors and times to `totals`. Returns false when the take is
// too short for the gaps.
bool RunLength(const Motion& m, int li, int count, std::mt19937* rng,
               Totals* totals, double per_method_error[kNumMethods],
               double* combined_speed) {
  const int length = std::max(1, static_cast<int>(std::lround(kGapSeconds[li] * m.fps)));
  if (m.frames() < length + 4) return false;
  const std::vector<Planted> gaps = PlantGaps(m, length, count, rng);
  if (gaps.empty()) return false;
  Motion holed = m;
  for (const Planted& g : gaps) {
    holed.positions.block(g.start, 3 * g.point, g.end - g.start, 3).setConstant(NAN);
  }
  for (int k = 0; k < kNumMethods; ++k) {
    Motion filled = holed;
    GapFillOptions options;
    options.method = kMethods[k];
    GapFillReport report;
    const double t0 = bench::ThreadCpuSeconds();
    const Status s = FillGaps(options, &filled, &report);
    const double cpu = bench::ThreadCpuSeconds() - t0;
    totals->cpu_s[k] += cpu;
    if (kMethods[k] == FillMethod::kCombined) {
      *combined_speed = m.duration_s() / std::max(1e-9, cpu);
    }
    totals->take_s[k] += m.duration_s();
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return false;
    }
    double sum = 0.0;
    long n = 0;
    for (const Planted& g : gaps) {
      for (int f = g.start; f < g.end; ++f, ++n) {
        sum += (filled.positions.block<1, 3>(f, 3 * g.point) -
                m.positions.block<1, 3>(f, 3 * g.point)).norm();
      }
    }
    totals->error_sum[li][k] += sum;
    per_method_error[k] = sum / n;
    if (k == 0) totals->samples[li] += n;
  }
  return true;
}

void PrintTotals(const Totals& t) {
  std::printf("\nall takes: mean error per planted sample (mm)\n");
  std::printf("%-6s %9s %9s %9s %9s %9s %10s\n", "gap_s", "samples", "linear",
              "spline", "svd", "combined", "comb/best");
  for (int li = 0; li < kNumLengths; ++li) {
    if (t.samples[li] == 0) continue;
    double e[kNumMethods];
    for (int k = 0; k < kNumMethods; ++k) e[k] = t.error_sum[li][k] / t.samples[li];
    const double best = std::min({e[0], e[1], e[2]});
    std::printf("%-6.1f %9ld %9.2f %9.2f %9.2f %9.2f %10.2f\n", kGapSeconds[li],
                t.samples[li], e[0], e[1], e[2], e[3], e[3] / best);
  }
  std::printf("\nspeed (x real time, one core, thread CPU time)\n");
  for (int k = 0; k < kNumMethods; ++k) {
    std::printf("  %-9s %8.0fx\n", FillMethodName(kMethods[k]),
                t.take_s[k] / std::max(1e-9, t.cpu_s[k]));
  }
}

int Run(int count, unsigned seed) {
  const std::string data = bench::DataDir();
  if (data.empty()) {
    std::fprintf(stderr, "fill_bench: no shared data (set MOTIONDB_DATA)\n");
    return 1;
  }
  Totals totals;
  std::printf("%-48s %5s %6s %6s %6s %9s %9s %9s %9s %8s\n", "take", "pts",
              "frames", "fps", "gap_s", "linear", "spline", "svd", "combined",
              "comb_rt");
  for (const char* take : kTakes) {
    Motion m;
    const Status s = ReadMotionFile(data + "/" + take, ReadOptions(), &m);
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return 1;
    }
    std::mt19937 rng(seed);
    for (int li = 0; li < kNumLengths; ++li) {
      double e[kNumMethods], speed = 0.0;
      if (!RunLength(m, li, count, &rng, &totals, e, &speed)) continue;
      std::printf("%-48s %5d %6d %6.0f %6.1f %9.2f %9.2f %9.2f %9.2f %7.0fx\n",
                  take, m.points(), m.frames(), m.fps, kGapSeconds[li], e[0],
                  e[1], e[2], e[3], speed);
      std::fflush(stdout);
    }
  }
  PrintTotals(totals);
  return 0;
}

}  // namespace
}  // namespace motiondb

int main(int argc, char** argv) {
  CLI::App app("Gap filling accuracy on planted gaps, and speed");
  motiondb::bench::ShowDefaults(&app);
  int count = 20;
  unsigned seed = 1;
  app.add_option("--gaps-per-take", count, "gaps planted per take and length")
      ->check(CLI::Range(1, 1000));
  app.add_option("--seed", seed, "random seed");
  const int rc = motiondb::bench::ParseBenchFlags(&app, argc, argv);
  if (rc >= 0) return rc;
  return motiondb::Run(count, seed);
}
