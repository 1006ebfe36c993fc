// Fit accuracy and speed on real clips, as a table.
// Usage: fit_bench [--satellites N] [--oscillators N] [--basis B] FILE...
// Default files: the CMU 131 walk and hop clips from $MOTIONDB_DATA.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/fit.h"
#include "core/motion_io.h"

using namespace motiondb;

int main(int argc, char** argv) {
  FitOptions options;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--satellites") options.satellites = std::atoi(next().c_str());
    else if (a == "--oscillators") options.oscillators = std::atoi(next().c_str());
    else if (a == "--basis") {
      if (!ParseBasisKind(next(), &options.basis)) { std::fprintf(stderr, "bad --basis\n"); return 2; }
    } else files.push_back(a);
  }
  if (files.empty()) {
    const char* env = std::getenv("MOTIONDB_DATA");
    std::string data = env ? env : "../shared/data";
    files = {data + "/cmu_bvh_bvh11_131/131_01.bvh", data + "/cmu_bvh_bvh11_131/131_03.bvh"};
  }
  std::printf("basis=%s oscillators=%d satellites=%d\n", BasisKindName(options.basis),
              options.oscillators, options.satellites);
  std::printf("%-12s %6s %7s %8s %8s %9s %9s  %s\n", "motion", "frames", "dur_s", "fit_s",
              "x_real", "mpjpe_mm", "rel_err", "frequencies_hz");
  for (const std::string& f : files) {
    Motion m;
    Status st = ReadMotionFile(f, ReadOptions(), &m);
    if (!st.ok()) { std::fprintf(stderr, "%s\n", st.ToString().c_str()); return 1; }
    MotionModel model;
    st = FitMotion(m, options, &model);
    if (!st.ok()) { std::fprintf(stderr, "%s\n", st.ToString().c_str()); return 1; }
    std::string freqs;
    for (const SegmentModel& s : model.segments)
      for (double hz : s.frequencies_hz) freqs += std::to_string(hz).substr(0, 6) + " ";
    std::printf("%-12s %6d %7.2f %8.3f %8.1f %9.3f %9.5f  %s\n", m.name.c_str(), m.frames(),
                m.duration_s(), model.fit_seconds, m.duration_s() / model.fit_seconds,
                model.mpjpe_mm, model.relative_error, freqs.c_str());
  }
  return 0;
}
