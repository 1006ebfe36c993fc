// Fit accuracy and speed on real clips, as a table.
// Usage: fit_bench [--satellites N] [--oscillators N] [--basis B]
//                  [--centers harmonic|nonlinear]
//                  [--frequency-markers A,B,...] [--search spectral|grid]
//                  [--grid-points N] FILE|DIR...
// Default files: the CMU 131 walk and hop clips from $MOTIONDB_DATA.
// Directories are scanned for .bvh/.amc files. With --frequency-markers the
// table also shows the error of fitting every joint with frequencies
// searched on those markers only (the paper's frequency transfer).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "core/model/fit.h"
#include "core/io/motion_io.h"

using namespace motiondb;

using motiondb::bench::ThreadCpuSeconds;

namespace {

// Appends `path`, or for a directory its .bvh/.amc files in name order.
void AddInput(const std::string& path, std::vector<std::string>* files) {
  if (!std::filesystem::is_directory(path)) {
    files->push_back(path);
    return;
  }
  std::vector<std::string> found;
  for (const auto& e : std::filesystem::directory_iterator(path)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".bvh" || ext == ".amc") found.push_back(e.path().string());
  }
  std::sort(found.begin(), found.end());
  files->insert(files->end(), found.begin(), found.end());
}

// Non-empty names of a comma-separated list.
std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> names;
  size_t pos = 0;
  while (pos <= list.size()) {
    size_t comma = list.find(',', pos);
    if (comma == std::string::npos) comma = list.size();
    if (comma > pos) names.push_back(list.substr(pos, comma - pos));
    pos = comma + 1;
  }
  return names;
}

// Fills *options and *files from argv; -1 to go on, else the exit status.
int ParseFitFlags(int argc, char** argv, FitOptions* options, std::vector<std::string>* files) {
  std::string search = "spectral", basis = BasisKindName(options->basis), markers;
  std::string centers = CenterKindName(options->centers);
  std::vector<std::string> inputs;
  CLI::App app("Fit accuracy and speed on real clips", "fit_bench");
  bench::ShowDefaults(&app);
  app.add_option("--satellites", options->satellites, "satellites per oscillator");
  app.add_option("--oscillators", options->oscillators, "oscillators");
  app.add_option("--search", search, "frequency search")
      ->check(CLI::IsMember({"spectral", "grid"}));
  app.add_option("--grid-points", options->grid_points, "points of the uniform grid");
  app.add_option("--basis", basis, "satellite basis")->check([](const std::string& b) {
    BasisKind kind;
    return ParseBasisKind(b, &kind) ? std::string() : "unknown basis " + b;
  });
  app.add_option("--centers", centers, "oscillator centers")
      ->check(CLI::IsMember({"harmonic", "nonlinear"}));
  app.add_option("--frequency-markers", markers,
                 "comma-separated markers to search the frequencies on");
  app.add_option("inputs", inputs, "files or directories (default: CMU 131_01 and 131_03)");
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  if (search == "grid") options->search = FrequencySearchKind::kUniformGrid;
  ParseBasisKind(basis, &options->basis);
  ParseCenterKind(centers, &options->centers);
  options->frequency_markers = SplitList(markers);
  for (const std::string& in : inputs) AddInput(in, files);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  FitOptions options;
  std::vector<std::string> files;
  const int parsed = ParseFitFlags(argc, argv, &options, &files);
  if (parsed >= 0) return parsed;
  FitOptions own = options;
  own.frequency_markers.clear();
  const bool transfer = !options.frequency_markers.empty();
  if (files.empty()) {
    const char* env = std::getenv("MOTIONDB_DATA");
    std::string data = env ? env : "../shared/data";
    files = {data + "/cmu_bvh_bvh11_131/131_01.bvh", data + "/cmu_bvh_bvh11_131/131_03.bvh"};
  }
  std::printf("basis=%s centers=%s oscillators=%d satellites=%d\n",
              BasisKindName(options.basis), CenterKindName(options.centers), options.oscillators,
              options.satellites);
  std::printf("%-12s %6s %7s %8s %8s %9s %9s %s %s\n", "motion", "frames", "dur_s", "fit_s",
              "x_real", "mpjpe_mm", "rel_err", transfer ? "transfer_mm transfer_rel" : "",
              "frequencies_hz");
  double total_duration = 0, total_fit = 0, total_cpu = 0, sum_mpjpe = 0;
  int fitted = 0;
  for (const std::string& f : files) {
    Motion m;
    Status st = ReadMotionFile(f, ReadOptions(), &m);
    if (!st.ok()) { std::fprintf(stderr, "%s\n", st.ToString().c_str()); return 1; }
    MotionModel model, moved;
    const double cpu0 = ThreadCpuSeconds();
    st = FitMotion(m, own, &model);
    const double cpu = ThreadCpuSeconds() - cpu0;
    total_cpu += cpu;
    if (st.ok() && transfer) st = FitMotion(m, options, &moved);
    if (!st.ok()) { std::fprintf(stderr, "%s: %s\n", f.c_str(), st.ToString().c_str()); continue; }
    total_duration += m.duration_s();
    total_fit += model.fit_seconds;
    sum_mpjpe += model.mpjpe_mm;
    ++fitted;
    std::string freqs;
    for (const SegmentModel& s : model.segments)
      for (double hz : s.frequencies_hz) freqs += std::to_string(hz).substr(0, 6) + " ";
    char moved_cols[64] = "";
    if (transfer)
      std::snprintf(moved_cols, sizeof(moved_cols), "%11.3f %12.5f", moved.mpjpe_mm,
                    moved.relative_error);
    std::printf("%-12s %6d %7.2f %8.3f %8.1f %9.3f %9.5f %s  %s\n", m.name.c_str(), m.frames(),
                m.duration_s(), model.fit_seconds, m.duration_s() / model.fit_seconds,
                model.mpjpe_mm, model.relative_error, moved_cols, freqs.c_str());
  }
  if (fitted > 0)
    std::printf("\n%d motions: %.1f s of motion fitted in %.2f s wall (%.1fx real time), "
                "%.2f s CPU (%.1fx real time per core), mean mpjpe %.3f mm\n",
                fitted, total_duration, total_fit, total_duration / total_fit, total_cpu,
                total_duration / total_cpu, sum_mpjpe / fitted);
  return 0;
}
