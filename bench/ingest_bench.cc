// Bulk ingest through the real server: starts motiondb-server on a fresh
// database with --threads N (its fit threads), runs `motiondb ingest DIR
// --jobs J` against it and prints clips/s, real-time factors and the
// server's CPU per clip (parse, fit, features, store: all of the server's
// work). Default set: the CMU ASF/AMC clips of $MOTIONDB_DATA.
// Usage: ingest_bench [--threads 1,2] [--repeat R] [--server-bin B]
//                     [--cli-bin C] [--db-dir D] [DIR]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "bench/load_setup.h"
#include "core/io/motion_io.h"

using namespace motiondb;

namespace {

// Seconds of motion in the .bvh/.amc files of `dir` (read here, once).
double MotionSeconds(const std::string& dir, int* clips) {
  double total = 0;
  *clips = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".bvh" && ext != ".amc") continue;
    Motion m;
    if (!ReadMotionFile(e.path().string(), ReadOptions(), &m).ok()) continue;
    total += m.duration_s();
    ++*clips;
  }
  return total;
}

// Runs `cli ingest dir --server 127.0.0.1:port --jobs jobs`; true on exit 0.
// *cpu: the client's CPU seconds.
bool RunIngest(const std::string& cli, const std::string& dir, int port, int jobs, double* cpu) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    const std::string server = "127.0.0.1:" + std::to_string(port);
    const std::string j = std::to_string(jobs);
    std::freopen("/dev/null", "w", stdout);
    execl(cli.c_str(), cli.c_str(), "ingest", dir.c_str(), "--server", server.c_str(), "--jobs",
          j.c_str(), static_cast<char*>(nullptr));
    std::fprintf(stderr, "ingest_bench: cannot run %s: %s\n", cli.c_str(), std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  *cpu = usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> threads = {1, 2};
  int repeat = 1;
  std::string server_bin = bench::load::DefaultServerBin(argv[0]);
  std::string cli_bin = server_bin.substr(0, server_bin.rfind('/') + 1) + "motiondb";
  std::string db_dir = "/tmp", dir;
  CLI::App app("Bulk ingest through the real server", "ingest_bench");
  bench::ShowDefaults(&app);
  app.add_option("--threads", threads, "server fit threads to run, one run each")
      ->delimiter(',');
  app.add_option("--repeat", repeat, "runs per thread count");
  app.add_option("--server-bin", server_bin, "motiondb-server binary");
  app.add_option("--cli-bin", cli_bin, "motiondb CLI binary");
  app.add_option("--db-dir", db_dir, "folder for the scratch databases");
  app.add_option("dir", dir, "folder of clips (default: $MOTIONDB_DATA/cmu_asfamc_terryum)");
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  if (dir.empty()) dir = bench::DataDir() + "/cmu_asfamc_terryum";
  int clips = 0;
  const double seconds = MotionSeconds(dir, &clips);
  if (clips == 0) {
    std::fprintf(stderr, "ingest_bench: no readable clips in %s\n", dir.c_str());
    return 2;
  }
  std::printf("%d clips, %.1f s of motion in %s\n", clips, seconds, dir.c_str());
  std::printf("%7s %4s %6s %7s %8s %17s %15s %15s\n", "threads", "jobs", "wall_s", "clips/s",
              "x_real", "x_real_per_thread", "server_cpu/clip", "client_cpu/clip");
  for (int t : threads) {
    for (int r = 0; r < repeat; ++r) {
      bench::load::Flags flags;
      flags.server_bin = server_bin;
      flags.server_threads = t;
      flags.db = db_dir + "/ingest_bench_" + std::to_string(getpid()) + ".sqlite";
      std::filesystem::remove(flags.db);
      bench::load::ServerProcess server;
      if (!bench::load::StartServer(flags, &server)) {
        std::fprintf(stderr, "ingest_bench: cannot start %s\n", server_bin.c_str());
        return 1;
      }
      const double cpu0 = bench::load::CpuSeconds(server.pid);
      const auto t0 = bench::load::Clock::now();
      // Two uploads in flight per fit thread keep every thread busy.
      double client_cpu = 0;
      const bool ok = RunIngest(cli_bin, dir, server.port, 2 * t, &client_cpu);
      const double wall = bench::load::Since(t0);
      const double cpu = bench::load::CpuSeconds(server.pid) - cpu0;
      bench::load::StopServer(server);
      for (const char* suffix : {"", "-wal", "-shm"})
        std::filesystem::remove(flags.db + suffix);
      if (!ok) {
        std::fprintf(stderr, "ingest_bench: ingest failed\n");
        return 1;
      }
      std::printf("%7d %4d %6.2f %7.1f %8.1f %17.1f %15.4f %15.4f\n", t, 2 * t, wall,
                  clips / wall, seconds / wall, seconds / wall / t, cpu / clips,
                  client_cpu / clips);
    }
  }
  return 0;
}
