// AICc over oscillators x satellites for one clip, as in the paper's
// Fig. 13 (lower is better; only differences matter).
// Usage: aicc_bench [FILE]; default: CMU 131_01 from $MOTIONDB_DATA.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "core/io/motion_io.h"
#include "core/model/model_selection.h"

using namespace motiondb;

int main(int argc, char** argv) {
  std::string file;
  CLI::App app("AICc over oscillators x satellites for one clip", "aicc_bench");
  app.add_option("file", file, "motion file (default: CMU 131_01 from $MOTIONDB_DATA)");
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  if (file.empty()) {
    const char* env = std::getenv("MOTIONDB_DATA");
    file = std::string(env ? env : "../shared/data") + "/cmu_bvh_bvh11_131/131_01.bvh";
  }
  Motion m;
  Status st = ReadMotionFile(file, ReadOptions(), &m);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
    return 1;
  }
  const std::vector<int> oscillators = {1, 2, 3, 4};
  const std::vector<int> satellites = {16, 25, 49, 64, 100, 150, 200, 256};
  std::vector<ModelScore> table;
  FitOptions best;
  st = SelectModelSize(m, FitOptions(), oscillators, satellites, &table, &best);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
    return 1;
  }
  std::printf("%s: %d frames, %d points, whole clip as one segment\n", m.name.c_str(),
              m.frames(), m.points());
  std::printf("%5s %10s %10s %12s %10s %9s\n", "osc", "requested", "fitted", "AICc", "mpjpe_mm",
              "rel_err");
  for (size_t i = 0; i < table.size(); ++i) {
    const ModelScore& s = table[i];
    std::printf("%5d %10d %10d %12.0f %10.3f %9.5f\n", s.oscillators,
                satellites[i % satellites.size()], s.satellites, s.aicc, s.mpjpe_mm,
                s.relative_error);
  }
  std::printf("\nlowest AICc: %d oscillators x %d satellites (requested)\n", best.oscillators,
              best.satellites);
  return 0;
}
