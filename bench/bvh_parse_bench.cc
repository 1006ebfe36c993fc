// BVH parse + forward kinematics speed.
//
//   bvh_parse_bench [--runs N] [FILE.bvh ...]
//
// Without files it times the CMU BVH files in the data folder
// ($MOTIONDB_DATA, else ../shared/data next to the source tree) plus a
// ~3.5 MB BVH built in memory by repeating 131_02.bvh's frames with a
// corrected Frames count. Each input is timed N times (default 20) through
// ParseMotion (parse + FK + body parts; file reading excluded); the parse
// and FK columns time bvh::ParseBvh and bvh::ComputePositions alone
// (medians, wall clock); cpu_ms is the median thread CPU time of
// ParseMotion, which stays meaningful on a loaded machine.
// Target: the 3.5 MB input in < 50 ms.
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
#include "core/io/bvh_reader.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"

namespace {

using motiondb::Motion;
using motiondb::ReadOptions;
using motiondb::Status;
using motiondb::bench::DataDir;
using motiondb::bench::Median;
using motiondb::bench::ThreadCpuMs;

constexpr size_t kSyntheticBytes = 3670016;  // 3.5 MiB

struct Input {
  std::string label;
  std::string source_name;  // for ParseMotion's format guess
  std::string bytes;
};

// Repeats the frame rows of `bvh` until the text reaches `target` bytes.
bool Replicate(const std::string& bvh, size_t target, std::string* out) {
  const size_t frames_at = bvh.find("Frames:");
  const size_t time_at = bvh.find("Frame Time:");
  if (frames_at == std::string::npos || time_at == std::string::npos) {
    return false;
  }
  const size_t data_at = bvh.find('\n', time_at);
  if (data_at == std::string::npos) return false;
  // Frame rows, without trailing blank lines.
  std::vector<std::string> rows;
  size_t pos = data_at + 1;
  while (pos < bvh.size()) {
    size_t eol = bvh.find('\n', pos);
    if (eol == std::string::npos) eol = bvh.size();
    const std::string row = bvh.substr(pos, eol - pos);
    if (row.find_first_not_of(" \t\r") != std::string::npos) {
      rows.push_back(row);
    }
    pos = eol + 1;
  }
  if (rows.empty()) return false;
  const std::string tail = bvh.substr(time_at, data_at + 1 - time_at);
  const size_t header = frames_at + tail.size() + 20;
  std::string body;
  long frames = 0;
  for (size_t i = 0; header + body.size() < target; ++i) {
    body += rows[i % rows.size()];
    body.push_back('\n');
    ++frames;
  }
  *out = bvh.substr(0, frames_at) + "Frames: " + std::to_string(frames) + "\n" +
         tail + body;
  return true;
}

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

// Reads `paths` (default: the CMU BVH files of the data folder). Returns
// 0 when *inputs is filled, else the exit status.
int LoadInputs(std::vector<std::string> paths, std::vector<Input>* inputs) {
  if (paths.empty()) {
    const std::string data = DataDir();
    if (data.empty()) {
      std::fprintf(stderr,
                   "bvh_parse_bench: data folder not found; set "
                   "MOTIONDB_DATA or pass FILE.bvh\n");
      return 2;
    }
    for (const char* name : {"131_01.bvh", "131_02.bvh", "scaled_131_02.bvh"}) {
      paths.push_back(data + "/cmu_bvh_bvh11_131/" + name);
    }
  }
  for (const std::string& path : paths) {
    Input in;
    in.label = path.substr(path.rfind('/') + 1);
    in.source_name = path;
    const Status s = motiondb::ReadFileBytes(path, &in.bytes);
    if (!s.ok()) {
      std::fprintf(stderr, "bvh_parse_bench: %s\n", s.ToString().c_str());
      return 1;
    }
    inputs->push_back(std::move(in));
  }
  return 0;
}

// Appends the 3.5 MB input: from 131_02.bvh when given/found, else the
// biggest.
void AddSyntheticInput(std::vector<Input>* inputs) {
  const Input* seed = &(*inputs)[0];
  for (const Input& in : *inputs) {
    if (in.label == "131_02.bvh") {
      seed = &in;
      break;
    }
    if (in.bytes.size() > seed->bytes.size()) seed = &in;
  }
  if (seed->bytes.size() >= kSyntheticBytes) return;
  Input big;
  if (!Replicate(seed->bytes, kSyntheticBytes, &big.bytes)) return;
  char times[32];
  std::snprintf(times, sizeof(times), " x%.1f",
                static_cast<double>(big.bytes.size()) /
                    static_cast<double>(seed->bytes.size()));
  big.label = seed->label + times;
  big.source_name = "synthetic.bvh";
  inputs->push_back(std::move(big));
}

// Times one input `runs` times and prints its row; false on a parse error.
bool TimeInput(const Input& in, int runs) {
  std::vector<double> total, cpu, parse, fk;
  Motion motion;
  for (int r = 0; r < runs; ++r) {
    const double c0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    const Status s = motiondb::ParseMotion(in.bytes, in.source_name,
                                           ReadOptions(), &motion);
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(ThreadCpuMs() - c0);
    if (!s.ok()) {
      std::fprintf(stderr, "bvh_parse_bench: %s\n", s.ToString().c_str());
      return false;
    }
    total.push_back(Ms(t1 - t0));

    motiondb::bvh::BvhData bvh;
    const auto t2 = std::chrono::steady_clock::now();
    (void)motiondb::bvh::ParseBvh(in.bytes, in.source_name, &bvh);
    const auto t3 = std::chrono::steady_clock::now();
    Eigen::MatrixXd positions;
    motiondb::bvh::ComputePositions(bvh, 1.0, &positions);
    const auto t4 = std::chrono::steady_clock::now();
    parse.push_back(Ms(t3 - t2));
    fk.push_back(Ms(t4 - t3));
  }
  const double median = Median(total);
  std::printf(
      "%-24s %9zu %7d %6d %9.2f %8.2f %8.2f %9.2f %7.2f %7.1f\n",
      in.label.c_str(), in.bytes.size(), motion.frames(), motion.points(),
      median, *std::min_element(total.begin(), total.end()), Median(cpu),
      Median(parse), Median(fk), in.bytes.size() / 1e6 / (median / 1e3));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 20;
  std::vector<std::string> paths;
  CLI::App app("BVH parse + forward kinematics speed", "bvh_parse_bench");
  motiondb::bench::ShowDefaults(&app);
  app.add_option("--runs", runs, "timed runs per input")->check(motiondb::bench::Above(0));
  app.add_option("files", paths, "BVH files (default: the CMU BVH files of the data folder)");
  const int parsed = motiondb::bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;

  std::vector<Input> inputs;
  const int loaded = LoadInputs(paths, &inputs);
  if (loaded != 0) return loaded;
  AddSyntheticInput(&inputs);

  std::printf("BVH parse + FK, %d runs each (file reading excluded)\n", runs);
  std::printf("%-24s %9s %7s %6s %9s %8s %8s %9s %7s %7s\n", "input", "bytes",
              "frames", "joints", "median_ms", "min_ms", "cpu_ms", "parse_ms",
              "fk_ms", "MB/s");
  for (const Input& in : inputs) {
    if (!TimeInput(in, runs)) return 1;
  }
  return 0;
}
