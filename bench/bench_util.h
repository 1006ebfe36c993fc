// Helpers shared by the benchmarks in bench/ (header-only: each *_bench.cc
// is its own executable).
#ifndef MOTIONDB_BENCH_BENCH_UTIL_H_
#define MOTIONDB_BENCH_BENCH_UTIL_H_

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

namespace motiondb {
namespace bench {

inline bool IsFile(const std::string& path) { return access(path.c_str(), R_OK) == 0; }

// The shared data folder: $MOTIONDB_DATA, else ../shared/data beside the
// checkout the binary was built in (or beside the working directory);
// empty when none holds catalog.csv.
inline std::string DataDir() {
  const char* env = std::getenv("MOTIONDB_DATA");
  if (env != nullptr && env[0] != '\0') return env;
  std::vector<std::string> candidates;
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    std::string dir(exe, static_cast<size_t>(n));
    dir = dir.substr(0, dir.rfind('/'));
    candidates.push_back(dir + "/../../shared/data");  // build dir in the checkout
    candidates.push_back(dir + "/../shared/data");
  }
  candidates.push_back("../shared/data");
  candidates.push_back("../../shared/data");
  for (const std::string& c : candidates) {
    if (IsFile(c + "/catalog.csv")) return c;
  }
  return "";
}

// CPU time of this thread: unaffected by other processes on a busy host.
inline double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
inline double ThreadCpuMs() { return ThreadCpuSeconds() * 1e3; }

inline double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_BENCH_UTIL_H_
