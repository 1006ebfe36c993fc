#include "bench/load_setup.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "core/features/features.h"
#include "core/features/window_features.h"
#include "core/io/motion_io.h"
#include "core/model/fit.h"
#include "core/synth/synth.h"
#include "index/catalog.h"

namespace motiondb {
namespace bench {
namespace load {

// --- pre-population ----------------------------------------------------------

namespace {

// A fitted synthetic motion with `segments` equal segments.
Status FitTemplate(const std::string& style, uint64_t seed, int segments,
                   int satellites, double fps, motiondb::StoredMotion* out) {
  motiondb::SynthStyleInfo info;
  MOTIONDB_RETURN_IF_ERROR(motiondb::GetSynthStyleInfo(style, &info));
  const double seconds = 2.0 * segments;  // 2 s per segment
  std::string bvh;
  MOTIONDB_RETURN_IF_ERROR(motiondb::GenerateSynthBvh(
      style, 0.5 * (info.min_tempo_hz + info.max_tempo_hz), info.nominal_stride,
      seconds, fps, seed, &bvh));
  motiondb::Motion motion;
  MOTIONDB_RETURN_IF_ERROR(motiondb::ParseMotion(bvh, style + ".bvh",
                                                 motiondb::ReadOptions(), &motion));
  motiondb::FitOptions fit;
  fit.satellites = satellites;
  const int frames = motion.frames();
  for (int s = 1; s < segments; ++s) fit.cuts.push_back(frames * s / segments);
  motiondb::StoredMotion& m = *out;
  MOTIONDB_RETURN_IF_ERROR(motiondb::FitMotion(motion, fit, &m.model));
  m.segment_features.resize(m.model.segments.size());
  for (size_t i = 0; i < m.model.segments.size(); ++i) {
    MOTIONDB_RETURN_IF_ERROR(motiondb::ComputeSegmentFeatures(
        motion, m.model.segments[i], &m.segment_features[i]));
  }
  // The whole motion's and the windows' vectors as MotionStore::Open
  // computes them for a motion without a kept recording (from the network's
  // replay). Stored without them, every copy would be of an older feature
  // layout, and the server's first Open would recompute them all.
  motiondb::Motion replay = motion;
  MOTIONDB_RETURN_IF_ERROR(motiondb::ReconstructMotion(m.model, &replay.positions));
  motiondb::MotionFeatures features;
  MOTIONDB_RETURN_IF_ERROR(motiondb::ComputeMotionFeatures(replay, m.model, &features));
  m.whole_features = std::move(features.whole);
  m.window_features = std::move(features.windows);
  m.label = "synthetic-" + style;
  m.source_file = style + ".bvh";
  m.source_format = motion.source_format;
  m.fps = motion.fps;
  m.frames = frames;
  m.point_names = motion.point_names;
  m.point_parts = motion.point_parts;
  m.fit_settings_json = "{\"satellites\": " + std::to_string(satellites) + "}";
  return Status::OK();
}

}  // namespace

Status Prepopulate(const Flags& flags) {
  std::unique_ptr<motiondb::Catalog> catalog;
  MOTIONDB_RETURN_IF_ERROR(motiondb::Catalog::Open(flags.db, &catalog));
  motiondb::CatalogStats stats;
  MOTIONDB_RETURN_IF_ERROR(catalog->Stats(&stats));
  if (stats.segments >= flags.prepopulate) {
    std::printf("database %s already holds %lld segments; reused\n",
                flags.db.c_str(), static_cast<long long>(stats.segments));
    return Status::OK();
  }
  const auto start = Clock::now();
  std::vector<motiondb::StoredMotion> templates;
  const std::vector<std::string>& styles = motiondb::SynthStyles();
  for (size_t i = 0; i < styles.size(); ++i) {
    motiondb::StoredMotion m;
    MOTIONDB_RETURN_IF_ERROR(FitTemplate(styles[i], flags.seed + i, flags.segments,
                                         flags.prepopulate_satellites, 30, &m));
    templates.push_back(std::move(m));
  }
  std::printf("fitted %zu template motions in %.1f s\n", templates.size(), Since(start));
  std::mt19937_64 rng(flags.seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  int64_t segments = stats.segments;
  int64_t n = stats.motions;
  const auto put_start = Clock::now();
  while (segments < flags.prepopulate) {
    motiondb::StoredMotion m = templates[n % templates.size()];
    m.id = 0;
    m.name = "prepop_" + std::to_string(n);
    m.content_hash = "prepop-" + std::to_string(n);
    m.created_unix = 0;
    for (std::vector<float>& f : m.segment_features)
      for (float& x : f) x += 0.02f * (std::fabs(x) + 1.0f) * noise(rng);
    MOTIONDB_RETURN_IF_ERROR(catalog->PutMotion(&m));
    segments += static_cast<int64_t>(m.segment_features.size());
    ++n;
    if (n % 2000 == 0) {
      std::printf("  %lld segments stored (%.0f s)\n", static_cast<long long>(segments),
                  Since(put_start));
      std::fflush(stdout);
    }
  }
  std::printf("pre-populated %lld segments in %lld motions in %.1f s\n",
              static_cast<long long>(segments), static_cast<long long>(n), Since(start));
  return Status::OK();
}

// --- the server process --------------------------------------------------------

bool StartServer(const Flags& flags, ServerProcess* server) {
  int out[2];
  if (pipe(out) != 0) return false;
  std::vector<std::string> args = {flags.server_bin, "--db", flags.db, "--listen",
                                   "127.0.0.1:0"};
  if (!flags.fit_priority.empty()) {
    args.push_back("--fit-priority");
    args.push_back(flags.fit_priority);
  }
  if (flags.server_threads > 0) {
    args.push_back("--threads");
    args.push_back(std::to_string(flags.server_threads));
  }
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    close(out[1]);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "load_bench: cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  close(out[1]);
  server->pid = pid;
  std::string line;
  char c;
  while (read(out[0], &c, 1) == 1) {
    if (c == '\n') {
      const std::string prefix = "listening on ";
      if (line.rfind(prefix, 0) == 0) {
        server->port = std::atoi(line.c_str() + line.rfind(':') + 1);
        break;
      }
      if (line.rfind("opening", 0) == 0) {  // the server's progress while it opens
        std::printf("  server: %s\n", line.c_str());
        std::fflush(stdout);
      }
      line.clear();
    } else {
      line.push_back(c);
    }
  }
  close(out[0]);  // the server ignores SIGPIPE; later output is dropped
  return server->port > 0;
}

void StopServer(const ServerProcess& server) {
  if (server.pid <= 0) return;
  kill(server.pid, SIGTERM);
  int status = 0;
  waitpid(server.pid, &status, 0);
}

int64_t RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atoll(line.c_str() + 6);
  }
  return -1;
}

double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t close_paren = text.rfind(')');
  if (close_paren == std::string::npos) return 0;
  // Fields after "pid (comm) ": state is field 3; utime 14, stime 15.
  const char* p = text.c_str() + close_paren + 2;
  unsigned long long utime = 0, stime = 0;
  if (std::sscanf(p, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime,
                  &stime) != 2)
    return 0;
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::string DefaultServerBin(const char* argv0) {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  std::string path = n > 0 ? std::string(self, static_cast<size_t>(n)) : argv0;
  const size_t slash = path.rfind('/');
  return (slash == std::string::npos ? std::string(".") : path.substr(0, slash)) +
         "/motiondb-server";
}

}  // namespace load
}  // namespace bench
}  // namespace motiondb
