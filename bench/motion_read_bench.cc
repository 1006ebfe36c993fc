// Parse speed of the non-BVH readers (bvh_parse_bench covers BVH).
//
//   motion_read_bench [--runs N]
//
// Times ParseMotion (parse + units + FK for AMC + body parts; file reading
// excluded) on the biggest shared-data file of each format ($MOTIONDB_DATA,
// else ../shared/data next to the source tree), N runs each (default 10),
// median and min wall clock plus median thread CPU time.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"

namespace {

using motiondb::Motion;
using motiondb::ReadOptions;
using motiondb::Status;
using motiondb::bench::DataDir;
using motiondb::bench::Median;
using motiondb::bench::ThreadCpuMs;

struct Input {
  const char* file;
  const char* asf;  // AMC only
};

}  // namespace

int main(int argc, char** argv) {
  int runs = 10;
  CLI::App app("Parse speed of the non-BVH readers", "motion_read_bench");
  motiondb::bench::ShowDefaults(&app);
  app.add_option("--runs", runs, "runs per file (at least 1)");
  const int parsed = motiondb::bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  runs = std::max(runs, 1);
  const std::string data = DataDir();
  if (data.empty()) {
    std::fprintf(
        stderr,
        "motion_read_bench: data folder not found; set MOTIONDB_DATA\n");
    return 2;
  }
  const Input inputs[] = {
      {"cmu_asfamc_terryum/10_01.amc", "cmu_asfamc_terryum/10.asf"},
      {"cmu_asfamc_terryum/118_30.amc", "cmu_asfamc_terryum/118.asf"},
      {"numediart_mocaprecovery/HDM_bd_05-01_01_120.c3d", nullptr},
      {"numediart_mocaprecovery/135_02.c3d", nullptr},
      {"c3d_org_samples/sample_01/Eb015vr.c3d", nullptr},
      {"opensim_models/Hamner/subject02_running.trc", nullptr},
      {"kineticstoolkit/kinematics_tennis_serve.csv", nullptr},
      {"mocaptoolbox/mcdemodata_dance1.tsv", nullptr},
  };
  std::printf("ParseMotion, %d runs each (file reading excluded)\n", runs);
  std::printf("%-48s %9s %7s %6s %9s %8s %8s %7s\n", "input", "bytes", "frames",
              "points", "median_ms", "min_ms", "cpu_ms", "MB/s");
  for (const Input& in : inputs) {
    std::string bytes;
    Status s = motiondb::ReadFileBytes(data + "/" + in.file, &bytes);
    ReadOptions options;
    if (s.ok() && in.asf != nullptr) {
      s = motiondb::ReadFileBytes(data + "/" + in.asf, &options.asf_text);
    }
    if (!s.ok()) {
      std::fprintf(stderr, "motion_read_bench: %s\n", s.ToString().c_str());
      return 1;
    }
    std::vector<double> wall, cpu;
    Motion motion;
    for (int r = 0; r < runs; ++r) {
      const double c0 = ThreadCpuMs();
      const auto t0 = std::chrono::steady_clock::now();
      s = motiondb::ParseMotion(bytes, in.file, options, &motion);
      const auto t1 = std::chrono::steady_clock::now();
      cpu.push_back(ThreadCpuMs() - c0);
      if (!s.ok()) {
        std::fprintf(stderr, "motion_read_bench: %s\n", s.ToString().c_str());
        return 1;
      }
      wall.push_back(
          std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    const double median = Median(wall);
    std::printf("%-48s %9zu %7d %6d %9.2f %8.2f %8.2f %7.1f\n", in.file,
                bytes.size(), motion.frames(), motion.points(), median,
                *std::min_element(wall.begin(), wall.end()), Median(cpu),
                bytes.size() / 1e6 / (median / 1e3));
  }
  return 0;
}
