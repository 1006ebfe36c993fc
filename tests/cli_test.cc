// End-to-end tests of the `motiondb` CLI and `motiondb-server` binaries
// (CONTRACT.md), plus unit tests of the CLI's JSON output and command-line
// parsing.
// The binaries run as child processes; every server gets a temp database
// and a free port (--listen 127.0.0.1:0).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <sqlite3.h>

#include <nlohmann/json.hpp>

#include "clients/cli/command_line.h"
#include "clients/cli/json_output.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "index/motion_store.h"
#include "tests/health_check.h"
#include "tests/test_util.h"

extern char** environ;

namespace motiondb {
namespace {

namespace fs = std::filesystem;
using JsonValue = nlohmann::json;

// The member `key` of an object, or nullptr.
const JsonValue* Find(const JsonValue& v, const char* key) {
  if (!v.is_object()) return nullptr;
  auto it = v.find(key);
  return it == v.end() ? nullptr : &*it;
}
using testing_util::BinaryDir;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Spawns `argv` with stdout/stderr redirected to files; returns its pid.
pid_t Spawn(const std::vector<std::string>& argv, const std::string& out_path,
            const std::string& err_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc =
      posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Waits up to `timeout` for `pid`; returns the exit code, 128 + signal for
// a signal death, or -1 on timeout (the child is then killed).
int WaitFor(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
      return -1;
    }
    if (r < 0) return -1;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

struct RunResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Prints the command and its output when a check on it fails.
std::string Describe(const std::vector<std::string>& args, const RunResult& r) {
  std::string s = "motiondb";
  for (const std::string& a : args) s += " " + a;
  return s + "\n  exit " + std::to_string(r.code) + "\n  stdout: " + r.out +
         "\n  stderr: " + r.err;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    tmp_ = testing_util::MakeTempDir("motiondb-cli-test");
    cli_ = BinaryDir() + "/motiondb";
    server_bin_ = BinaryDir() + "/motiondb-server";
    ASSERT_TRUE(fs::exists(cli_)) << cli_ << " not built";
  }
  void TearDown() override {
    StopServer(/*expect_clean=*/false);
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }

  // Runs `motiondb args...`.
  RunResult Run(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {cli_};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string out = tmp_ + "/cli.out", err = tmp_ + "/cli.err";
    RunResult r;
    const pid_t pid = Spawn(argv, out, err);
    if (pid < 0) return r;
    // Sanitizer builds (scripts/sanitize.sh) run the CLI several times slower.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    r.code = WaitFor(pid, std::chrono::seconds(480));
#else
    r.code = WaitFor(pid, std::chrono::seconds(120));
#endif
    r.out = ReadAll(out);
    r.err = ReadAll(err);
    return r;
  }
  // Runs a client command against the running server.
  RunResult RunClient(std::vector<std::string> args) {
    args.push_back("--server");
    args.push_back(addr_);
    return Run(args);
  }
  // Parses r.out as one JSON document (test fails otherwise).
  JsonValue Json(const RunResult& r) {
    JsonValue v = JsonValue::parse(r.out, nullptr, /*allow_exceptions=*/false);
    EXPECT_FALSE(v.is_discarded()) << "not one JSON document: " << r.out;
    return v;
  }

  // Starts motiondb-server on `db`; fills addr_.
  void StartServer(const std::string& db,
                   const std::vector<std::string>& extra = {}) {
    ASSERT_TRUE(fs::exists(server_bin_)) << server_bin_ << " not built";
    std::vector<std::string> argv = {server_bin_, "--db", db, "--listen",
                                     "127.0.0.1:0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    server_log_ = tmp_ + "/server." + std::to_string(++server_starts_);
    server_pid_ = Spawn(argv, server_log_ + ".out", server_log_ + ".err");
    ASSERT_GT(server_pid_, 0);
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string out = ReadAll(server_log_ + ".out");
      const size_t at = out.find("listening on ");
      const size_t eol = out.find('\n', at);
      if (at != std::string::npos && eol != std::string::npos) {
        addr_ = out.substr(at + 13, eol - at - 13);
        ASSERT_NE(addr_.find(':'), std::string::npos) << out;
        ASSERT_NE(addr_.substr(addr_.rfind(':') + 1), "0") << out;
        return;
      }
      int status = 0;
      if (waitpid(server_pid_, &status, WNOHANG) == server_pid_) {
        server_pid_ = -1;
        FAIL() << "server exited early: " << ReadAll(server_log_ + ".err");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "server printed no 'listening on' line within 30 s";
  }

  // SIGTERMs the server; returns its exit code (-1 if none was running).
  int StopServer(bool expect_clean = true) {
    if (server_pid_ <= 0) return -1;
    kill(server_pid_, SIGTERM);
    const int code = WaitFor(server_pid_, std::chrono::seconds(30));
    server_pid_ = -1;
    if (expect_clean) {
      EXPECT_EQ(code, 0) << "server stderr: "
                         << ReadAll(server_log_ + ".err");
    }
    return code;
  }

  // Writes a small synthetic corpus (fast to fit); returns its directory.
  std::string Synth(int count) {
    const std::string dir = tmp_ + "/corpus";
    std::vector<std::string> args = {"synth",         "--out",
                                     dir,             "--count",
                                     std::to_string(count), "--min-seconds",
                                     "2",             "--max-seconds",
                                     "3",             "--json"};
    RunResult r = Run(args);
    EXPECT_EQ(r.code, 0) << Describe(args, r);
    JsonValue v = Json(r);
    const JsonValue* files = Find(v, "files");
    EXPECT_TRUE(files != nullptr && files->is_array()) << r.out;
    if (files != nullptr) {
      EXPECT_EQ(files->size(), static_cast<size_t>(count));
    }
    EXPECT_TRUE(fs::exists(dir + "/labels.csv"));
    return dir;
  }

  std::string tmp_, cli_, server_bin_, addr_, server_log_;
  pid_t server_pid_ = -1;
  int server_starts_ = 0;
};

double Num(const JsonValue& v, const char* key) {
  const JsonValue* m = Find(v, key);
  return m != nullptr && m->is_number() ? m->get<double>()
                                        : std::numeric_limits<double>::quiet_NaN();
}
std::string Str(const JsonValue& v, const char* key) {
  const JsonValue* m = Find(v, key);
  return m != nullptr && m->is_string() ? m->get<std::string>() : "<missing " + std::string(key) + ">";
}

const char* const kParts[] = {"head",      "trunk",    "left_arm",
                              "right_arm", "left_leg", "right_leg"};

// Checks a `query --json` reply: sorted ascending, query motion excluded,
// at most k hits, distance = sum w_p * part_distance_p. Returns
// motion#segment -> (distance, part distances).
std::map<std::string, std::pair<double, std::map<std::string, double>>>
CheckHits(const JsonValue& reply, const std::string& query_motion, size_t k,
          const std::map<std::string, double>& weights) {
  std::map<std::string, std::pair<double, std::map<std::string, double>>> out;
  const JsonValue* hits = Find(reply, "hits");
  EXPECT_TRUE(hits != nullptr && hits->is_array());
  if (hits == nullptr) return out;
  EXPECT_LE(hits->size(), k);
  double prev = -1;
  for (const JsonValue& hit : *hits) {
    const std::string motion = Str(hit, "motion");
    EXPECT_NE(motion, query_motion) << "query motion not excluded";
    const double d = Num(hit, "distance");
    EXPECT_TRUE(std::isfinite(d));
    EXPECT_GE(d, prev) << "hits not sorted ascending at " << motion;
    prev = d;
    EXPECT_TRUE(Find(hit, "label") != nullptr);
    EXPECT_TRUE(Find(hit, "segment") != nullptr);
    const JsonValue* parts = Find(hit, "part_distances");
    EXPECT_TRUE(parts != nullptr && parts->is_object());
    if (parts == nullptr) continue;
    std::map<std::string, double> pd;
    double sum = 0;
    for (const char* p : kParts) {
      const double v = Num(*parts, p);
      EXPECT_TRUE(std::isfinite(v)) << "part " << p << " of " << motion;
      EXPECT_GE(v, 0);
      pd[p] = v;
      auto w = weights.find(p);
      sum += (w == weights.end() ? 1.0 : w->second) * v;
    }
    EXPECT_NEAR(d, sum, 1e-9 * std::max(1.0, std::fabs(sum)))
        << "distance != sum w*part_distance for " << motion;
    // The matched span: frames and seconds of the stored motion.
    const int start = static_cast<int>(Num(hit, "start"));
    const int end = static_cast<int>(Num(hit, "end"));
    EXPECT_GE(start, 0) << motion;
    EXPECT_LT(start, end) << motion;
    EXPECT_LT(Num(hit, "start_s"), Num(hit, "end_s")) << motion;
    EXPECT_NEAR(Num(hit, "start_s") * (end - start), start * (Num(hit, "end_s") - Num(hit, "start_s")),
                1e-6 * end)
        << "start_s and end_s are not start and end at one frame rate for " << motion;
    const std::string key = motion + "#" + std::to_string(start) + "-" + std::to_string(end);
    for (const auto& [other, unused] : out) {
      const size_t hash = other.find('#'), dash = other.find('-', hash);
      if (other.substr(0, hash) != motion) continue;
      const int s2 = std::stoi(other.substr(hash + 1, dash - hash - 1));
      const int e2 = std::stoi(other.substr(dash + 1));
      EXPECT_FALSE(start < e2 && s2 < end) << "overlapping hits " << key << " and " << other;
    }
    out[key] = {d, pd};
  }
  return out;
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

size_t CountFields(const std::string& csv_line) {
  size_t n = 1;
  for (char c : csv_line) n += c == ',';
  return n;
}

TEST_F(CliTest, ServerRoundTrip) {
  const std::string corpus = Synth(10);
  const std::string db = tmp_ + "/motiondb.sqlite";
  StartServer(db);

  // Ingest the walk files with their own label first, then everything.
  RunResult r = RunClient(
      {"ingest", corpus + "/walk", "--label", "synthetic-walk", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  JsonValue v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 2) << r.out;
  r = RunClient({"ingest", corpus, "--jobs", "3", "--label", "synthetic",
                 "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 8) << r.out;
  EXPECT_EQ(Num(v, "skipped"), 2) << r.out;
  EXPECT_EQ(Num(v, "failed"), 0) << r.out;
  EXPECT_GE(Num(v, "seconds"), 0) << r.out;
  // Unchanged content again: every file is a skip.
  r = RunClient({"ingest", corpus, "--jobs", "2", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 0) << r.out;
  EXPECT_EQ(Num(v, "skipped"), 10) << r.out;

  // A broken file fails with its path on stderr; the others continue.
  const std::string bad = tmp_ + "/bad.bvh";
  std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n";
  r = RunClient({"ingest", bad, corpus + "/run", "--json"});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "failed"), 1) << r.out;
  EXPECT_EQ(Num(v, "skipped"), 2) << r.out;

  // list --json: all ten, with their labels and frame counts.
  r = RunClient({"list", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  const JsonValue* motions = Find(v, "motions");
  ASSERT_TRUE(motions != nullptr && motions->is_array()) << r.out;
  EXPECT_EQ(motions->size(), 10u);
  std::map<std::string, JsonValue> by_name;
  for (const JsonValue& m : *motions) by_name[Str(m, "name")] = m;
  ASSERT_EQ(by_name.count("synth_walk_000"), 1u) << r.out;
  EXPECT_EQ(Str(by_name["synth_walk_000"], "label"), "synthetic-walk");
  EXPECT_EQ(Str(by_name["synth_run_000"], "label"), "synthetic");
  const int walk_frames =
      static_cast<int>(Num(by_name["synth_walk_000"], "frames"));
  const int walk_points =
      static_cast<int>(Num(by_name["synth_walk_000"], "points"));
  EXPECT_GT(walk_frames, 100);
  EXPECT_GT(walk_points, 10);

  // query: sorted, excludes itself, respects k; -k beyond the catalog
  // returns every other segment.
  const std::string q = "synth_walk_000";
  r = RunClient({"query", "--motion", q, "-k", "3", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto hits3 = CheckHits(Json(r), q, 3, {});
  EXPECT_EQ(hits3.size(), 3u) << r.out;
  r = RunClient({"query", "--motion", q, "-k", "1000", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto all = CheckHits(Json(r), q, 1000, {});
  // Every other motion, some with more than one moment that do not overlap.
  std::set<std::string> hit_motions;
  for (const auto& [key, hit] : all) hit_motions.insert(key.substr(0, key.find('#')));
  EXPECT_EQ(hit_motions.size(), 9u) << r.out;
  EXPECT_GE(all.size(), 9u) << r.out;
  // Weights: distance = sum w_p * part distance, same part distances.
  const std::map<std::string, double> weights = {
      {"left_arm", 3}, {"right_arm", 3}, {"head", 0}};
  r = RunClient({"query", "--motion", q, "-k", "1000", "--weights",
                 "left_arm=3,right_arm=3,head=0", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto weighted = CheckHits(Json(r), q, 1000, weights);
  // Under other weights another window of a motion may be its nearest; the
  // windows in both lists have the same part distances.
  bool any_changed = false;
  size_t shared = 0;
  for (const auto& [key, hit] : weighted) {
    if (all.count(key) == 0) continue;
    ++shared;
    for (const char* p : kParts) {
      EXPECT_NEAR(hit.second.at(p), all[key].second.at(p),
                  1e-9 * std::max(1.0, all[key].second.at(p)));
    }
    any_changed = any_changed || hit.first != all[key].first;
  }
  EXPECT_GE(2 * shared, weighted.size()) << "few windows in common";
  EXPECT_TRUE(any_changed) << "weights changed no distance";
  // Label filter.
  r = RunClient({"query", "--motion", "synth_run_000", "--label",
                 "synthetic-walk", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  ASSERT_TRUE(Find(v, "hits") != nullptr);
  EXPECT_EQ(Find(v, "hits")->size(), 2u) << r.out;
  for (const JsonValue& hit : *Find(v, "hits")) {
    EXPECT_EQ(Str(hit, "label"), "synthetic-walk");
  }
  // Readable table.
  r = RunClient({"query", "--motion", q, "-k", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("distance"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("left_arm"), std::string::npos) << r.out;
  // Query by a file fitted on the fly.
  r = RunClient({"query", "--file", corpus + "/walk/synth_walk_001.bvh", "-k",
                 "2", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(CheckHits(Json(r), "", 2, {}).size(), 2u);

  // A clip under a second is bad input (exit 2) naming the minimum.
  r = Run({"synth", "--out", tmp_ + "/short", "--count", "1", "--min-seconds", "0.5",
           "--max-seconds", "0.5"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunClient({"query", "--file", tmp_ + "/short/walk/synth_walk_000.bvh"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("minimum query length of 1 s"), std::string::npos) << r.err;

  // Bad query usage: exit 2 naming the problem.
  r = RunClient({"query", "--motion", q, "--weights", "tail=2"});
  EXPECT_TRUE(r.code == 2 || r.code == 1) << r.code;
  EXPECT_NE(r.err.find("tail"), std::string::npos) << r.err;
  r = RunClient({"query", "-k", "3"});
  EXPECT_EQ(r.code, 2) << r.err;
  r = RunClient({"query", "--motion", q, "-k", "zero"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("-k"), std::string::npos) << r.err;
  r = RunClient({"query", "--motion", "no_such_motion", "--json"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("motiondb: NOT_FOUND: ", 0), 0u) << r.err;

  // query --batch: one JSON line per query line, each exactly what the
  // single query prints; a failed entry is an error line and exit 1.
  r = RunClient({"query", "--motion", q, "-k", "3", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string single = r.out;
  const std::string batch = tmp_ + "/batch.jsonl";
  {
    std::ofstream out(batch);
    out << "{\"motion\": \"" << q << "\", \"k\": 3}\n\n"
        << "{\"motion\": \"no_such_motion\"}\n"
        << "{\"motion\": \"" << q << "\", \"k\": 1000, \"weights\": "
        << "{\"left_arm\": 3, \"right_arm\": 3, \"head\": 0}}\n";
  }
  r = RunClient({"query", "--batch", batch, "--json"});
  EXPECT_EQ(r.code, 1) << r.err;
  std::vector<std::string> replies;
  for (size_t at = 0, nl; (nl = r.out.find('\n', at)) != std::string::npos; at = nl + 1) {
    replies.push_back(r.out.substr(at, nl - at));
  }
  ASSERT_EQ(replies.size(), 3u) << r.out;
  EXPECT_EQ(replies[0] + "\n", single);
  EXPECT_EQ(replies[1].rfind("{\"error\":{\"code\":\"NOT_FOUND\"", 0), 0u) << replies[1];
  EXPECT_NE(replies[1].find("no_such_motion"), std::string::npos) << replies[1];
  r.out = replies[2];
  EXPECT_EQ(CheckHits(Json(r), q, 1000, weights).size(), weighted.size());
  {
    std::ofstream out(batch);
    out << "{\"motion\": \"" << q << "\", \"k\": 2}\n";
  }
  r = RunClient({"query", "--batch", batch});
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* bad : {"{\"motion\": 3}", "{\"motion\": \"a\", \"kk\": 1}", "[1]",
                          "{\"motion\": \"a\", \"k\": 0}", "{\"motion\": \"a\""}) {
    {
      std::ofstream out(batch);
      out << "{\"motion\": \"" << q << "\"}\n" << bad << "\n";
    }
    r = RunClient({"query", "--batch", batch});
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find(batch + ":2: "), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "") << bad;
  }
  r = RunClient({"query", "--batch", batch, "--motion", q});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--motion"), std::string::npos) << r.err;

  // --mirror and --tempo-invariant: every hit says whether it matched
  // mirrored (false without --mirror); the mirror can only bring the
  // nearest hit nearer; batch lines take "mirror" and "tempo_invariant" as booleans.
  r = RunClient({"query", "--motion", q, "-k", "5", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const JsonValue plain_hits = *Find(Json(r), "hits");
  for (const JsonValue& hit : plain_hits) EXPECT_EQ(hit.at("mirrored"), false) << hit;
  r = RunClient({"query", "--motion", q, "-k", "5", "--mirror", "--tempo-invariant", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string both = r.out;
  EXPECT_EQ(CheckHits(Json(r), q, 5, {}).size(), 5u) << r.out;
  r = RunClient({"query", "--motion", q, "-k", "5", "--mirror", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const JsonValue mirror_hits = *Find(Json(r), "hits");
  ASSERT_EQ(mirror_hits.size(), plain_hits.size()) << r.out;
  for (const JsonValue& hit : mirror_hits) EXPECT_TRUE(hit.at("mirrored").is_boolean()) << hit;
  ASSERT_FALSE(mirror_hits.empty());
  EXPECT_LE(mirror_hits[0].at("distance").get<double>(),
            plain_hits[0].at("distance").get<double>());
  {
    std::ofstream out(batch);
    out << "{\"motion\": \"" << q << "\", \"k\": 5, \"mirror\": true, "
        << "\"tempo_invariant\": true}\n";
  }
  r = RunClient({"query", "--batch", batch, "--json"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, both);
  r = RunClient({"query", "--motion", q, "-k", "2", "--mirror"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("mirrored"), std::string::npos) << r.out;
  for (const char* bad : {"{\"motion\": \"a\", \"mirror\": 1}",
                          "{\"motion\": \"a\", \"tempo_invariant\": \"yes\"}",
                          "{\"motion\": \"a\", \"mirrored\": true}"}) {
    {
      std::ofstream out(batch);
      out << "{\"motion\": \"" << q << "\"}\n" << bad << "\n";
    }
    r = RunClient({"query", "--batch", batch});
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find(batch + ":2: "), std::string::npos) << r.err;
  }
  r = RunClient({"query", "--batch", batch, "--mirror"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--mirror"), std::string::npos) << r.err;

  // reconstruct: one CSV row per frame, CONTRACT header.
  const std::string csv = tmp_ + "/walk.csv";
  r = RunClient({"reconstruct", "--motion", q, "--out", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> lines = ReadLines(csv);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines[0].rfind("frame,time_s,", 0), 0u) << lines[0];
  EXPECT_EQ(CountFields(lines[0]), 2u + 3u * walk_points);
  EXPECT_NE(lines[0].find("_x,"), std::string::npos);
  EXPECT_EQ(static_cast<int>(lines.size()) - 1, walk_frames);
  EXPECT_EQ(lines[1].rfind("0,0", 0), 0u) << lines[1];
  EXPECT_EQ(CountFields(lines[1]), CountFields(lines[0]));
  r = RunClient({"reconstruct", "--motion", q, "--segment", "0", "--out",
                 tmp_ + "/seg.csv", "--frames-per-chunk", "7"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadLines(tmp_ + "/seg.csv").size(), lines.size());
  r = RunClient({"reconstruct", "--motion", "nope", "--out", csv});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
  r = RunClient({"reconstruct", "--motion", q});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;

  // delete, then stats agree.
  r = RunClient({"delete", "--motion", "synth_run_000"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunClient({"delete", "--motion", "synth_run_000"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("motiondb: NOT_FOUND: ", 0), 0u) << r.err;
  r = RunClient({"stats", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "motions"), 9) << r.out;
  EXPECT_EQ(Num(v, "segments"), 9) << r.out;
  EXPECT_TRUE(Find(v, "indexed_segments") != nullptr);
  EXPECT_TRUE(Find(v, "db_bytes") != nullptr);
  EXPECT_TRUE(Find(v, "integrity") != nullptr);
  r = RunClient({"stats"});
  EXPECT_EQ(r.code, 0) << r.err;

  // Clean shutdown on SIGTERM; everything is still there after a restart.
  EXPECT_EQ(StopServer(), 0);
  StartServer(db);
  r = RunClient({"list", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  ASSERT_TRUE(Find(v, "motions") != nullptr);
  std::set<std::string> names;
  for (const JsonValue& m : *Find(v, "motions")) names.insert(Str(m, "name"));
  EXPECT_EQ(names.size(), 9u) << r.out;
  EXPECT_EQ(names.count("synth_walk_000"), 1u);
  EXPECT_EQ(names.count("synth_run_000"), 0u);
  r = RunClient({"query", "--motion", q, "-k", "1000", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto after = CheckHits(Json(r), q, 1000, {});
  EXPECT_EQ(after.size(), 8u) << r.out;
  for (const auto& [key, hit] : after) {
    ASSERT_EQ(all.count(key), 1u) << key;
    EXPECT_EQ(hit.first, all[key].first) << key;
  }
  r = RunClient({"ingest", corpus, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 1) << r.out;  // the deleted one
  EXPECT_EQ(Num(v, "skipped"), 9) << r.out;

  // Re-segmenting every motion from its kept recording, then again: the
  // second run finds nothing to do (so an interrupted run can be repeated).
  r = RunClient({"resegment", "--all", "--segments", "none", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "resegmented"), 10) << r.out;  // every motion, the re-ingested one too
  EXPECT_EQ(Num(v, "failed"), 0) << r.out;
  r = RunClient({"resegment", "--all", "--segments", "none", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "unchanged"), 10) << r.out;
  EXPECT_EQ(Num(v, "resegmented"), 0) << r.out;
  r = RunClient({"info", "--motion", q, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Str(Json(r), "segmentation"), "none") << r.out;
  r = RunClient({"resegment", "--motion", q});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("resegmented " + q + ": ", 0), 0u) << r.out;
  r = RunClient({"resegment", "--motion", "nobody"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;

  EXPECT_EQ(StopServer(), 0);
}

TEST_F(CliTest, TokenIsSentAndRequired) {
  StartServer(tmp_ + "/auth.sqlite", {"--token", "s3cret"});
  RunResult r = RunClient({"stats"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("motiondb: UNAUTHENTICATED: ", 0), 0u) << r.err;
  r = RunClient({"stats", "--token", "wrong"});
  EXPECT_EQ(r.code, 1);
  r = RunClient({"stats", "--json", "--token", "s3cret"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "motions"), 0);
  EXPECT_EQ(StopServer(), 0);
}

TEST_F(CliTest, UnreachableServerIsRuntimeError) {
  RunResult r = Run({"list", "--server", "127.0.0.1:1", "--timeout", "5"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("motiondb: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("UNAVAILABLE"), std::string::npos) << r.err;
}

TEST_F(CliTest, EveryCommandHasHelp) {
  for (const char* cmd : {"inspect", "fit", "convert", "fill", "extend", "synth", "ingest",
                          "query", "reconstruct", "list", "info", "delete",
                          "stats", "resegment", "generate"}) {
    RunResult r = Run({cmd, "--help"});
    EXPECT_EQ(r.code, 0) << cmd << ": " << r.err;
    EXPECT_EQ(r.out.rfind(std::string("usage: motiondb ") + cmd, 0), 0u)
        << r.out;
    EXPECT_TRUE(r.err.empty()) << r.err;
  }
  RunResult r = Run({"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("reconstruct"), std::string::npos);
}

TEST_F(CliTest, UsageErrorsExitTwoWithOneLine) {
  struct Case {
    std::vector<std::string> args;
    std::string must_name;
  };
  const std::vector<Case> cases = {
      {{}, "usage"},
      {{"frobnicate"}, "frobnicate"},
      {{"list", "--bogus"}, "--bogus"},
      {{"inspect"}, "FILE"},
      {{"inspect", tmp_ + "/missing.bvh"}, "missing.bvh"},
      {{"fit", tmp_ + "/x.bvh", "--basis", "fourier"}, "--basis"},
      {{"fit", tmp_ + "/x.bvh", "--centers", "foo"}, "--centers"},
      {{"ingest", tmp_, "--centers", "foo"}, "--centers"},
      {{"resegment", "--all", "--centers", "foo"}, "--centers"},
      {{"fit", tmp_ + "/x.bvh", "--oscillators", "-3"}, "--oscillators"},
      {{"fit", tmp_ + "/x.bvh", "--segments", "10,x"}, "--segments"},
      {{"fit", tmp_ + "/x.bvh", "--out", "a.json"}, "--out"},
      {{"convert", tmp_ + "/x.bvh"}, "--out"},
      {{"fill", tmp_ + "/x.bvh"}, "--out"},
      {{"fill", tmp_ + "/x.bvh", "--out", tmp_ + "/y.json"}, "--out"},
      {{"fill", tmp_ + "/x.bvh", "--out", tmp_ + "/y.csv", "--method", "magic"},
       "--method"},
      {{"extend", tmp_ + "/x.bvh", "--out", "a.csv"}, "--seconds"},
      {{"extend", tmp_ + "/x.bvh", "--seconds", "1"}, "--out"},
      {{"extend", tmp_ + "/x.bvh", "--seconds", "0", "--out", "a.csv"}, "--seconds"},
      {{"extend", tmp_ + "/x.bvh", "--seconds", "-1", "--out", "a.csv"}, "--seconds"},
      {{"extend", tmp_ + "/x.bvh", "--seconds", "601", "--out", "a.csv"}, "--seconds"},
      {{"extend", tmp_ + "/x.bvh", "--seconds", "nan", "--out", "a.csv"}, "--seconds"},
      {{"extend", tmp_ + "/x.bvh", "--seconds", "1", "--out", "a.json"}, "--out"},
      {{"extend", tmp_ + "/missing.bvh", "--seconds", "1", "--out", "a.csv"}, "missing.bvh"},
      {{"synth"}, "--out"},
      {{"synth", "--out", tmp_ + "/s", "--count", "0"}, "--count"},
      {{"ingest"}, "PATH"},
      {{"ingest", tmp_ + "/nothing-here"}, "nothing-here"},
      {{"ingest", tmp_, "--asf", tmp_ + "/none.asf"}, "none.asf"},
      {{"query", "--motion", "a", "--file", "b"}, "--file"},
      {{"query", "--motion", "a", "--weights", "left_arm"}, "left_arm"},
      {{"query", "--motion", "a", "--weights", "left_arm=-1"}, "left_arm"},
      {{"query", "--motion", "a", "--weights", "elbow=1"}, "elbow"},
      {{"delete"}, "--motion"},
      {{"query", "--motion"}, "--motion"},
      {{"ingest", tmp_, "--segments", "grid"}, "--segments"},
      {{"ingest", tmp_, "--names", "full"}, "--names"},
      {{"ingest", tmp_, "--names", "path", "--name", "a"}, "--names"},
      {{"resegment"}, "--motion NAME or --all"},
      {{"resegment", "--motion", "a", "--all"}, "exclusive"},
      {{"resegment", "--all", "--segments", "1,x"}, "--segments"},
  };
  for (const Case& c : cases) {
    RunResult r = Run(c.args);
    EXPECT_EQ(r.code, 2) << Describe(c.args, r);
    EXPECT_NE(r.err.find(c.must_name), std::string::npos)
        << Describe(c.args, r);
    if (!c.args.empty()) {
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1)
          << Describe(c.args, r);
    }
  }
  // A malformed file names itself and the line.
  const std::string bad = tmp_ + "/bad.bvh";
  std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n";
  RunResult r = Run({"inspect", bad});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.bvh"), std::string::npos) << r.err;
}

TEST_F(CliTest, OfflineCommandsOnSynthetic) {
  const std::string corpus = Synth(2);
  const std::string file = corpus + "/walk/synth_walk_000.bvh";
  RunResult r = Run({"inspect", file, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  JsonValue v = Json(r);
  EXPECT_EQ(Str(v, "format"), "bvh");
  EXPECT_EQ(Str(v, "units"), "mm");
  EXPECT_EQ(Num(v, "fps"), 60);
  const int frames = static_cast<int>(Num(v, "frames"));
  ASSERT_TRUE(Find(v, "markers") != nullptr && Find(v, "markers")->is_array());
  const size_t points = Find(v, "markers")->size();
  const JsonValue* parts = Find(v, "body_parts");
  ASSERT_TRUE(parts != nullptr && parts->is_object());
  for (const char* p : kParts) {
    ASSERT_TRUE(Find(*parts, p) != nullptr) << p;
    EXPECT_FALSE(Find(*parts, p)->empty()) << p;
  }
  const std::string csv = tmp_ + "/walk.csv";
  r = Run({"convert", file, "--out", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> lines = ReadLines(csv);
  EXPECT_EQ(static_cast<int>(lines.size()), frames + 1);
  EXPECT_EQ(CountFields(lines.at(0)), 2 + 3 * points);
  const std::string trc = tmp_ + "/walk.trc";
  r = Run({"convert", file, "--out", trc});
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run({"inspect", trc, "--json"});  // TRC reads back
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "frames"), frames);
  EXPECT_EQ(Find(Json(r), "markers")->size(), points);
  r = Run({"fit", file, "--segments", "40", "--out", tmp_ + "/fit.csv"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("mpjpe"), std::string::npos) << r.out;
  EXPECT_EQ(static_cast<int>(ReadLines(tmp_ + "/fit.csv").size()),
            frames + 1);
  r = Run({"fit", file, "--centers", "nonlinear", "--satellites", "36", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Str(Json(r), "centers"), "nonlinear");
}

TEST_F(CliTest, ExtendAddsSecondsWithFramesAndTimesContinuing) {
  const std::string corpus = Synth(1);
  const std::string file = corpus + "/walk/synth_walk_000.bvh";
  RunResult r = Run({"inspect", file, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const int frames = static_cast<int>(Num(Json(r), "frames"));
  const std::string csv = tmp_ + "/extended.csv";
  r = Run({"extend", file, "--seconds", "1.5", "--out", csv, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  JsonValue v = Json(r);
  EXPECT_EQ(Num(v, "frames"), frames);
  EXPECT_EQ(Num(v, "extended_frames"), frames + 90);  // 1.5 s at 60 fps
  EXPECT_EQ(Num(v, "fps"), 60);
  EXPECT_EQ(Num(v, "seconds"), 1.5);
  ASSERT_TRUE(Find(v, "frequencies_hz") != nullptr && Find(v, "frequencies_hz")->is_array());
  ASSERT_TRUE(Find(v, "fit_seconds") != nullptr);
  std::vector<std::string> lines = ReadLines(csv);
  ASSERT_EQ(static_cast<int>(lines.size()), frames + 90 + 1);
  const std::string last = lines.back();
  EXPECT_EQ(last.substr(0, last.find(',')), std::to_string(frames + 89));
  const double t = std::stod(last.substr(last.find(',') + 1));
  EXPECT_NEAR(t, (frames + 89) / 60.0, 1e-6);
  // C3D and TRC too; no temporary file is left behind.
  r = Run({"extend", file, "--seconds", "0.5", "--out", tmp_ + "/extended.c3d"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run({"inspect", tmp_ + "/extended.c3d", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "frames"), frames + 30);
  r = Run({"extend", file, "--seconds", "0.5", "--out", tmp_ + "/extended.trc"});
  ASSERT_EQ(r.code, 0) << r.err;
  int entries = 0;
  for (const auto& e : fs::directory_iterator(tmp_)) entries += e.path().string().find(".tmp") != std::string::npos;
  EXPECT_EQ(entries, 0);
  // An unwritable output is a runtime error and leaves nothing.
  r = Run({"extend", file, "--seconds", "0.5", "--out", tmp_ + "/no/such/dir/x.csv"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(fs::exists(tmp_ + "/no/such/dir"));
}

TEST_F(CliTest, FitRealBvhPrintsContractJson) {
  MOTIONDB_REQUIRE_DATA();
  const std::string file = testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh");
  const std::string csv = tmp_ + "/131_01.csv";
  // One segment of the fixed default size (the default is --segments auto).
  RunResult r = Run({"fit", file, "--segments", "none", "--json", "--out", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  JsonValue v = Json(r);
  for (const char* key :
       {"motion", "frames", "fps", "duration_s", "fit_seconds", "basis",
        "oscillators", "satellites", "segments", "relative_error",
        "mpjpe_mm"}) {
    EXPECT_TRUE(Find(v, key) != nullptr) << "missing key " << key;
  }
  EXPECT_EQ(Str(v, "motion"), "131_01");
  EXPECT_EQ(Num(v, "frames"), 994);
  EXPECT_EQ(Num(v, "fps"), 120);
  EXPECT_EQ(Str(v, "basis"), "torus");
  EXPECT_EQ(Num(v, "oscillators"), 2);
  EXPECT_TRUE(std::isfinite(Num(v, "mpjpe_mm")));
  EXPECT_GE(Num(v, "mpjpe_mm"), 0);
  EXPECT_TRUE(std::isfinite(Num(v, "relative_error")));
  const JsonValue* segs = Find(v, "segments");
  ASSERT_TRUE(segs != nullptr && segs->is_array());
  ASSERT_EQ(segs->size(), 1u);
  const JsonValue& s = segs->at(0);
  for (const char* key : {"start", "end", "frequencies_hz", "relative_error",
                          "rmse_mm", "mpjpe_mm"}) {
    EXPECT_TRUE(Find(s, key) != nullptr) << "missing segment key " << key;
  }
  EXPECT_EQ(Num(s, "start"), 0);
  EXPECT_EQ(Num(s, "end"), 994);
  ASSERT_TRUE(Find(s, "frequencies_hz") != nullptr);
  EXPECT_EQ(Find(s, "frequencies_hz")->size(), 2u);
  EXPECT_EQ(ReadLines(csv).size(), 995u);
  // --segments auto: AICc-chosen cuts tile the motion.
  r = Run({"fit", file, "--segments", "auto", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  segs = Find(v, "segments");
  ASSERT_TRUE(segs != nullptr && segs->is_array() && !segs->empty());
  EXPECT_EQ(Num(segs->front(), "start"), 0);
  EXPECT_EQ(Num(segs->back(), "end"), 994);
  for (size_t i = 1; i < segs->size(); ++i) {
    EXPECT_EQ(Num(segs->at(i), "start"), Num(segs->at(i - 1), "end"));
  }
  EXPECT_TRUE(std::isfinite(Num(v, "mpjpe_mm")));
}

// A position CSV (CONTRACT.md: frame,time_s,NAME_x,...): its header line
// and its rows as numbers, NaN for an empty cell.
struct PositionCsv {
  std::string header;
  std::vector<std::vector<double>> rows;
};
PositionCsv ReadPositionCsv(const std::string& path) {
  PositionCsv csv;
  std::vector<std::string> lines = ReadLines(path);
  if (lines.empty()) return csv;
  csv.header = lines[0];
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<double> row;
    std::stringstream cells(lines[i]);
    std::string cell;
    while (std::getline(cells, cell, ',')) {
      row.push_back(cell.empty() ? std::numeric_limits<double>::quiet_NaN() : std::stod(cell));
    }
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

// `fit FILE` with no flags fits what `ingest FILE` stores (CONTRACT.md: they
// share their defaults): the same segments of the same sizes, and its --out
// is the stored motion's reconstruction. Measured: byte-identical CSVs, so
// the bound is far below the 0.01 mm the server keeps recordings to.
TEST_F(CliTest, FitDefaultsReconstructWhatIngestStores) {
  MOTIONDB_REQUIRE_DATA();
  StartServer(tmp_ + "/motiondb.sqlite");
  // 131_03 (9 s) stays one segment, where AICc picks 3 x 216 over the fixed
  // 2 x 100; the 13 s 03_rolling is cut in two.
  for (const char* relative :
       {"cmu_bvh_bvh11_131/131_03.bvh", "numediart_mocaprecovery/03_rolling.c3d"}) {
    const std::string file = testing_util::DataPath(relative);
    const std::string name = fs::path(file).stem().string();
    const std::string fit_csv = tmp_ + "/" + name + ".fit.csv";
    const std::string stored_csv = tmp_ + "/" + name + ".stored.csv";
    RunResult r = Run({"fit", file, "--json", "--out", fit_csv});
    ASSERT_EQ(r.code, 0) << r.err;
    const JsonValue fit = Json(r);
    r = RunClient({"ingest", file, "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(Num(Json(r), "ingested"), 1) << r.out;
    r = RunClient({"info", "--motion", name, "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const JsonValue info = Json(r);
    const JsonValue* fitted = Find(fit, "segments");
    const JsonValue* stored = Find(info, "segment_list");
    ASSERT_TRUE(fitted != nullptr && fitted->is_array()) << fit;
    ASSERT_TRUE(stored != nullptr && stored->is_array()) << info;
    ASSERT_EQ(fitted->size(), stored->size()) << name << "\n" << fit << "\n" << info;
    for (size_t i = 0; i < fitted->size(); ++i) {
      for (const char* key : {"start", "end", "oscillators", "satellites"}) {
        EXPECT_EQ(Num(fitted->at(i), key), Num(stored->at(i), key))
            << name << " segment " << i << " " << key;
      }
    }
    r = RunClient({"reconstruct", "--motion", name, "--out", stored_csv});
    ASSERT_EQ(r.code, 0) << r.err;
    const PositionCsv a = ReadPositionCsv(fit_csv), b = ReadPositionCsv(stored_csv);
    EXPECT_EQ(a.header, b.header) << name;
    ASSERT_EQ(a.rows.size(), b.rows.size()) << name;
    ASSERT_FALSE(a.rows.empty()) << name;
    double max_diff = 0.0;
    for (size_t f = 0; f < a.rows.size(); ++f) {
      ASSERT_EQ(a.rows[f].size(), b.rows[f].size()) << name << " frame " << f;
      for (size_t c = 0; c < a.rows[f].size(); ++c) {
        const double x = a.rows[f][c], y = b.rows[f][c];
        ASSERT_EQ(std::isnan(x), std::isnan(y)) << name << " frame " << f << " column " << c;
        if (!std::isnan(x)) max_diff = std::max(max_diff, std::fabs(x - y));
      }
    }
    EXPECT_LE(max_diff, 1e-3) << name << ": fit --out vs reconstruct, mm";
  }
}

// CONTRACT.md: a key in a `list --json` row has the value it has in
// `info --json` of that motion. Every key of every row is compared, for
// motions of several formats.
TEST_F(CliTest, ListJsonRowsHoldInfoJsonValues) {
  MOTIONDB_REQUIRE_DATA();
  const std::string corpus = Synth(2);
  StartServer(tmp_ + "/motiondb.sqlite");
  const std::map<std::string, std::string> formats = {
      {"synth_walk_000", "bvh"}, {"synth_run_000", "bvh"}, {"Walk1", "c3d"},
      {"subject01_walk1", "trc"}, {"10_01", "amc"}};
  RunResult r = RunClient(
      {"ingest", corpus, testing_util::DataPath("c3d_org_samples/sample_00/Motion Analysis Corporation/Walk1.c3d"),
       testing_util::DataPath("opensim_models/Gait2354_Simbody/subject01_walk1.trc"),
       testing_util::DataPath("cmu_asfamc_terryum/10_01.amc"), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "ingested"), 5) << r.out;
  r = RunClient({"list", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const JsonValue list = Json(r);
  const JsonValue* rows = Find(list, "motions");
  ASSERT_TRUE(rows != nullptr && rows->is_array()) << r.out;
  ASSERT_EQ(rows->size(), formats.size()) << r.out;
  for (const JsonValue& row : *rows) {
    const std::string name = Str(row, "name");
    SCOPED_TRACE(name);
    r = RunClient({"info", "--motion", name, "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const JsonValue info = Json(r);
    for (const auto& [key, value] : row.items()) {
      const JsonValue* same = Find(info, key.c_str());
      ASSERT_TRUE(same != nullptr) << key << " is in the list row only";
      EXPECT_EQ(value, *same) << key;
    }
    // The row carries them, with real values.
    for (const char* key : {"source_format", "content_hash", "basis", "oscillators", "satellites"}) {
      EXPECT_TRUE(Find(row, key) != nullptr) << key << " missing: " << row;
    }
    ASSERT_EQ(formats.count(name), 1u);
    EXPECT_EQ(Str(row, "source_format"), formats.at(name));
    EXPECT_EQ(Str(row, "content_hash").size(), 64u) << row;
    EXPECT_GT(Num(row, "oscillators"), 0) << row;
    EXPECT_GT(Num(row, "satellites"), 0) << row;
  }
}

TEST_F(CliTest, InspectAmcFindsOrTakesItsSkeleton) {
  MOTIONDB_REQUIRE_DATA();
  const std::string amc = testing_util::DataPath("cmu_asfamc_terryum/10_01.amc");
  RunResult r = Run({"inspect", amc, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  JsonValue v = Json(r);
  EXPECT_EQ(Str(v, "format"), "amc");
  EXPECT_EQ(Num(v, "frames"), 801);
  r = Run({"inspect", amc, "--asf",
           testing_util::DataPath("cmu_asfamc_terryum/10.asf"), "--fps", "60",
           "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "fps"), 60);
  r = Run({"inspect", amc, "--asf", tmp_ + "/none.asf"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("none.asf"), std::string::npos) << r.err;
}

// Splits one CSV record (double-quoted fields may hold commas and "").
std::vector<std::string> SplitCsvRecord(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// The CMU ASF/AMC clips of the shared data, from catalog.csv: folder ->
// number of .amc files in it (source names starting "cmu_", format amc).
std::map<std::string, int> CmuAmcFolders() {
  std::map<std::string, int> folders;
  const std::vector<std::string> lines =
      ReadLines(testing_util::DataPath("catalog.csv"));
  if (lines.empty()) return folders;
  const std::vector<std::string> header = SplitCsvRecord(lines[0]);
  const auto col = [&](const char* name) {
    return static_cast<size_t>(
        std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t path_col = col("path"), source_col = col("source"),
               format_col = col("format");
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> f = SplitCsvRecord(lines[i]);
    if (f.size() <= std::max({path_col, source_col, format_col})) continue;
    if (f[format_col] != "amc" || f[source_col].rfind("cmu_", 0) != 0) continue;
    const std::string folder = fs::path(f[path_col]).parent_path().string();
    ++folders[testing_util::DataPath(folder)];
  }
  return folders;
}

// A position CSV as frames x (3 * points), NaN for empty cells; names in
// *points (the header's NAME_x without "_x").
Eigen::MatrixXd ReadPositionCsv(const std::string& path,
                                std::vector<std::string>* points) {
  const std::vector<std::string> lines = ReadLines(path);
  Eigen::MatrixXd m;
  if (lines.empty()) return m;
  const std::vector<std::string> header = SplitCsvRecord(lines[0]);
  points->clear();
  for (size_t c = 2; c + 2 < header.size(); c += 3) {
    points->push_back(header[c].substr(0, header[c].size() - 2));
  }
  m.resize(static_cast<Eigen::Index>(lines.size() - 1),
           static_cast<Eigen::Index>(header.size() - 2));
  for (size_t r = 1; r < lines.size(); ++r) {
    const std::vector<std::string> f = SplitCsvRecord(lines[r]);
    EXPECT_EQ(f.size(), header.size()) << path << ":" << r + 1;
    for (size_t c = 2; c < header.size() && c < f.size(); ++c) {
      m(static_cast<Eigen::Index>(r - 1), static_cast<Eigen::Index>(c - 2)) =
          f[c].empty() ? std::numeric_limits<double>::quiet_NaN()
                       : std::stod(f[c]);
    }
  }
  return m;
}

// CONTRACT mpjpe_mm: mean over frames and points with data of the distance.
double Mpjpe(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double sum = 0;
  int64_t n = 0;
  for (Eigen::Index f = 0; f < a.rows(); ++f) {
    for (Eigen::Index c = 0; c + 2 < a.cols(); c += 3) {
      const double d = (a.block<1, 3>(f, c) - b.block<1, 3>(f, c)).norm();
      if (std::isfinite(d)) {
        sum += d;
        ++n;
      }
    }
  }
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

// The CMU ASF/AMC set through the real server and CLI: bulk ingest with the
// skeletons found beside the clips, an interrupted run resumed without
// re-uploading, queries with and without weights, reconstructions checked
// against the recordings, delete, and a restart on the same database.
TEST_F(CliTest, CmuAsfAmcSetEndToEnd) {
  MOTIONDB_REQUIRE_DATA();
  const std::map<std::string, int> folders = CmuAmcFolders();
  ASSERT_FALSE(folders.empty()) << "catalog.csv lists no CMU AMC clips";
  std::vector<std::string> dirs;
  int clips = 0;
  for (const auto& [dir, n] : folders) {
    dirs.push_back(dir);
    clips += n;
  }
  ASSERT_GE(clips, 10);
  const std::string db = tmp_ + "/cmu.sqlite";
  StartServer(db);

  // An "interrupted" first run: three clips of the first folder.
  std::vector<std::string> first_amcs;
  for (const auto& e : fs::directory_iterator(dirs[0])) {
    if (e.path().extension() == ".amc") first_amcs.push_back(e.path().string());
  }
  std::sort(first_amcs.begin(), first_amcs.end());
  first_amcs.resize(3);
  std::vector<std::string> args = {"ingest"};
  args.insert(args.end(), first_amcs.begin(), first_amcs.end());
  args.insert(args.end(), {"--label", "cmu", "--json"});
  RunResult r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  EXPECT_EQ(Num(Json(r), "ingested"), 3) << r.out;

  // The whole set: the three are skipped without being uploaded again.
  args = {"ingest"};
  args.insert(args.end(), dirs.begin(), dirs.end());
  args.insert(args.end(), {"--jobs", "2", "--label", "cmu", "--json"});
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  JsonValue v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), clips - 3) << r.out;
  EXPECT_EQ(Num(v, "skipped"), 3) << r.out;
  EXPECT_EQ(Num(v, "failed"), 0) << r.out;
  const double full_seconds = Num(v, "seconds");
  const JsonValue* files = Find(v, "files");
  ASSERT_TRUE(files != nullptr && files->is_array());
  ASSERT_EQ(files->size(), static_cast<size_t>(clips));
  std::map<std::string, double> mpjpe_at_ingest;
  for (const JsonValue& f : *files) {
    const bool was_first = std::find(first_amcs.begin(), first_amcs.end(),
                                     Str(f, "path")) != first_amcs.end();
    EXPECT_EQ(Str(f, "status"), was_first ? "skipped" : "ingested") << Str(f, "path");
    const JsonValue* uploaded = Find(f, "uploaded");
    ASSERT_TRUE(uploaded != nullptr) << Str(f, "path");
    EXPECT_EQ(uploaded->get<bool>(), !was_first) << Str(f, "path");
    EXPECT_GT(Num(f, "frames"), 0);
    mpjpe_at_ingest[Str(f, "motion")] = Num(f, "mpjpe_mm");
  }
  // A repeated run sends nothing and is much cheaper than fitting.
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  v = Json(r);
  EXPECT_EQ(Num(v, "skipped"), clips) << r.out;
  EXPECT_EQ(Num(v, "ingested"), 0) << r.out;
  for (const JsonValue& f : *Find(v, "files")) {
    EXPECT_FALSE(Find(f, "uploaded")->get<bool>()) << Str(f, "path");
  }
  EXPECT_LT(Num(v, "seconds"), full_seconds) << r.out;

  r = RunClient({"list", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  ASSERT_TRUE(Find(v, "motions") != nullptr);
  EXPECT_EQ(Find(v, "motions")->size(), static_cast<size_t>(clips));
  for (const JsonValue& m : *Find(v, "motions")) {
    EXPECT_EQ(Str(m, "label"), "cmu");
  }

  // Query with and without weights.
  const std::string q = fs::path(first_amcs[0]).stem().string();
  r = RunClient({"query", "--motion", q, "-k", "1000", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto all = CheckHits(Json(r), q, 1000, {});
  EXPECT_GE(all.size(), static_cast<size_t>(clips - 1));
  const std::map<std::string, double> legs = {
      {"left_leg", 2}, {"right_leg", 2}, {"head", 0}, {"left_arm", 0.5}};
  r = RunClient({"query", "--motion", q, "-k", "1000", "--weights",
                 "left_leg=2,right_leg=2,head=0,left_arm=0.5", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto weighted = CheckHits(Json(r), q, 1000, legs);
  EXPECT_GE(weighted.size(), static_cast<size_t>(clips - 1));
  bool changed = false;
  size_t shared = 0;
  for (const auto& [key, hit] : weighted) {
    if (all.count(key) == 0) continue;  // another window is nearest now
    ++shared;
    changed = changed || hit.first != all[key].first;
  }
  EXPECT_GE(2 * shared, weighted.size());
  EXPECT_TRUE(changed);
  // An AMC clip fitted on the fly (its ASF found beside it) finds itself.
  r = RunClient({"query", "--file", first_amcs[1], "-k", "1", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  ASSERT_TRUE(Find(v, "hits") != nullptr && Find(v, "hits")->size() == 1) << r.out;
  EXPECT_EQ(Str(Find(v, "hits")->at(0), "motion"),
            fs::path(first_amcs[1]).stem().string());

  // Reconstruct to CSV; the server's mpjpe equals the one recomputed from
  // the CSV against the recording (converted by the offline CLI).
  const std::string rec_csv = tmp_ + "/rec.csv", orig_csv = tmp_ + "/orig.csv";
  r = RunClient({"reconstruct", "--motion", q, "--out", rec_csv});
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run({"convert", first_amcs[0], "--out", orig_csv});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> rec_points, orig_points;
  const Eigen::MatrixXd rec = ReadPositionCsv(rec_csv, &rec_points);
  const Eigen::MatrixXd orig = ReadPositionCsv(orig_csv, &orig_points);
  ASSERT_EQ(rec_points, orig_points);
  ASSERT_EQ(rec.rows(), orig.rows());
  ASSERT_EQ(rec.cols(), orig.cols());
  r = RunClient({"info", "--motion", q, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const double server_mpjpe = Num(Json(r), "mpjpe_mm");
  EXPECT_EQ(server_mpjpe, mpjpe_at_ingest[q]);
  const double recomputed = Mpjpe(orig, rec);
  EXPECT_GT(server_mpjpe, 0);
  EXPECT_LT(server_mpjpe, 100);  // a fit, not noise (CMU bodies are ~1.7 m)
  EXPECT_NEAR(recomputed, server_mpjpe, 0.01 * server_mpjpe + 0.01);
  std::cout << "[ mpjpe    ] " << q << ": server " << server_mpjpe
            << " mm, recomputed from CSV " << recomputed << " mm\n";

  // Delete one, restart on the same database: the rest is all there.
  const std::string other = fs::path(first_amcs[2]).stem().string();
  r = RunClient({"reconstruct", "--motion", other, "--out", tmp_ + "/other.csv"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunClient({"delete", "--motion", q});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(StopServer(), 0);
  StartServer(db);
  r = RunClient({"stats", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v = Json(r);
  EXPECT_EQ(Num(v, "motions"), clips - 1) << r.out;
  EXPECT_EQ(Str(v, "integrity"), "ok") << r.out;
  r = RunClient({"query", "--motion", q, "--json"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("motiondb: NOT_FOUND: ", 0), 0u) << r.err;
  r = RunClient({"query", "--motion", other, "-k", "1000", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::set<std::string> others;
  for (const auto& [key, hit] : CheckHits(Json(r), other, 1000, {}))
    others.insert(key.substr(0, key.find('#')));
  EXPECT_EQ(others.size(), static_cast<size_t>(clips - 2)) << r.out;
  EXPECT_EQ(others.count(q), 0u);
  r = RunClient({"reconstruct", "--motion", other, "--out", tmp_ + "/other2.csv"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadAll(tmp_ + "/other.csv"), ReadAll(tmp_ + "/other2.csv"));
  // Re-ingesting the set brings back only the deleted clip.
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 1) << r.out;
  EXPECT_EQ(Num(v, "skipped"), clips - 1) << r.out;
  EXPECT_EQ(StopServer(), 0);
}

// inspect --json on a recording with gaps: missing_samples counts point
// samples (a point at a frame) without data, missing_coordinates their
// empty x/y/z cells; both agree with the file converted to CSV.
TEST_F(CliTest, InspectCountsMissingPointSamplesAndCoordinates) {
  MOTIONDB_REQUIRE_DATA();
  const std::string c3d = testing_util::DataPath("ezc3d_testfiles/Vicon.c3d");
  RunResult r = Run({"inspect", c3d, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const JsonValue v = Json(r);
  ASSERT_TRUE(Find(v, "missing_samples") != nullptr &&
              Find(v, "missing_samples")->is_number_integer())
      << r.out;
  ASSERT_TRUE(Find(v, "missing_coordinates") != nullptr &&
              Find(v, "missing_coordinates")->is_number_integer())
      << r.out;
  EXPECT_EQ(Num(v, "missing_samples"), 305) << r.out;
  EXPECT_EQ(Num(v, "missing_coordinates"), 915) << r.out;

  const std::string csv = tmp_ + "/vicon.csv";
  r = Run({"convert", c3d, "--out", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> points;
  const Eigen::MatrixXd x = ReadPositionCsv(csv, &points);
  int samples = 0, coordinates = 0;
  for (Eigen::Index f = 0; f < x.rows(); ++f) {
    for (Eigen::Index c = 0; c + 2 < x.cols(); c += 3) {
      int empty = 0;
      for (int k = 0; k < 3; ++k) empty += std::isnan(x(f, c + k)) ? 1 : 0;
      coordinates += empty;
      samples += empty > 0 ? 1 : 0;
    }
  }
  EXPECT_EQ(Num(v, "missing_samples"), samples);
  EXPECT_EQ(Num(v, "missing_coordinates"), coordinates);
  r = Run({"inspect", c3d});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(", 305 missing samples"), std::string::npos) << r.out;

  // A recording without gaps has neither.
  r = Run({"inspect", testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh"),
           "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "missing_samples"), 0) << r.out;
  EXPECT_EQ(Num(Json(r), "missing_coordinates"), 0) << r.out;
}

// Checks `out` (written by fill from `in`): same frames and points, every
// point with data complete, recorded samples within 0.01 mm, and for C3D
// the input's residuals kept and filled samples at residual 0.
void ExpectFilledCopy(const Motion& in, const Eigen::MatrixXf& in_residuals,
                      const std::string& out, int64_t* filled) {
  Motion m;
  Eigen::MatrixXf res;
  ASSERT_TRUE(ReadMotionFileWithResiduals(out, ReadOptions(), &m, &res).ok());
  ASSERT_EQ(m.frames(), in.frames());
  ASSERT_EQ(m.point_names, in.point_names);
  const bool c3d = out.size() > 4 && out.substr(out.size() - 4) == ".c3d";
  *filled = 0;
  for (int p = 0; p < in.points(); ++p) {
    bool has_data = false;
    for (int f = 0; f < in.frames() && !has_data; ++f) {
      has_data = in.positions.block<1, 3>(f, 3 * p).allFinite();
    }
    for (int f = 0; f < in.frames(); ++f) {
      const auto was = in.positions.block<1, 3>(f, 3 * p);
      const auto now = m.positions.block<1, 3>(f, 3 * p);
      if (!has_data) {
        ASSERT_TRUE(now.array().isNaN().all()) << p << " " << f;
        continue;
      }
      ASSERT_TRUE(now.allFinite()) << out << ": point " << p << " frame " << f;
      if (!was.allFinite()) {
        ++*filled;
        if (c3d) {
          EXPECT_EQ(res(f, p), 0.0f);
        }
        continue;
      }
      ASSERT_LE((now - was).cwiseAbs().maxCoeff(), 0.01) << p << " " << f;
      if (c3d && std::isfinite(in_residuals(f, p))) {
        ASSERT_EQ(res(f, p), in_residuals(f, p)) << p << " " << f;
      }
    }
  }
}

// Real gaps (QTM take with occlusions): filled in every output format.
TEST_F(CliTest, FillRealGapsInEveryFormat) {
  MOTIONDB_REQUIRE_DATA();
  const std::string in =
      testing_util::DataPath("numediart_mocaprecovery/03_rolling.c3d");
  Motion rec;
  Eigen::MatrixXf rec_res;
  ASSERT_TRUE(
      ReadMotionFileWithResiduals(in, ReadOptions(), &rec, &rec_res).ok());
  for (const char* ext : {".csv", ".trc", ".c3d"}) {
    SCOPED_TRACE(ext);
    const std::string out = tmp_ + "/rolling" + ext;
    RunResult r = Run({"fill", in, "--out", out, "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const JsonValue v = Json(r);
    for (const char* key : {"filled_samples", "gaps", "longest_gap_s",
                            "points_without_data", "seconds"}) {
      ASSERT_TRUE(Find(v, key) != nullptr) << key << ": " << r.out;
    }
    EXPECT_GT(Num(v, "gaps"), 0);
    EXPECT_GT(Num(v, "longest_gap_s"), 0);
    EXPECT_TRUE(Find(v, "points_without_data")->is_array());
    int64_t filled = 0;
    ExpectFilledCopy(rec, rec_res, out, &filled);
    EXPECT_EQ(Num(v, "filled_samples"), filled);
    EXPECT_GT(filled, 0);
    // A filled file has nothing left to fill.
    r = Run({"fill", out, "--out", tmp_ + "/again" + ext, "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(Num(Json(r), "filled_samples"), 0) << r.out;
  }
  // The text form.
  RunResult r = Run({"fill", in, "--out", tmp_ + "/text.csv"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("wrote " + tmp_ + "/text.csv: 2305 frames, 68 points; "
                        "filled ", 0),
            0u)
      << r.out;
}

// Bad input exits 2, an unwritable output 1; neither leaves a file.
TEST_F(CliTest, FillRefusesBadInputAndLeavesNoPartialOutput) {
  const std::string empty = tmp_ + "/empty.csv";
  std::ofstream(empty) << "frame,time_s,A_x,A_y,A_z\n0,0,,,\n1,0.01,,,\n";
  RunResult r = Run({"fill", empty, "--out", tmp_ + "/o.csv"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("no point has a recorded sample"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(tmp_ + "/o.csv"));
  const std::string inf = tmp_ + "/inf.csv";
  std::ofstream(inf) << "frame,time_s,A_x,A_y,A_z\n0,0,1,2,3\n1,0.01,inf,2,3\n";
  r = Run({"fill", inf, "--out", tmp_ + "/o.csv"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("inf.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp_ + "/o.csv"));
  // NaN cells are missing samples, and get filled.
  const std::string nan = tmp_ + "/nan.csv";
  std::ofstream(nan) << "frame,time_s,A_x,A_y,A_z\n0,0,100,200,300\n"
                        "1,0.01,nan,nan,nan\n2,0.02,300,400,500\n";
  r = Run({"fill", nan, "--out", tmp_ + "/nan_filled.csv", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "filled_samples"), 1);
  Motion filled;
  ASSERT_TRUE(
      ReadMotionFile(tmp_ + "/nan_filled.csv", ReadOptions(), &filled).ok());
  EXPECT_NEAR(filled.positions(1, 0), 200.0, 1e-6);
  EXPECT_NEAR(filled.positions(1, 2), 400.0, 1e-6);
  // Unwritable: a missing folder, and a folder without write permission
  // (an earlier file there is left untouched).
  r = Run({"fill", nan, "--out", tmp_ + "/no/such/dir/o.c3d"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no/such/dir/o.c3d"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const std::string locked = tmp_ + "/locked";
  fs::create_directory(locked);
  std::ofstream(locked + "/o.trc") << "old";
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  r = Run({"fill", nan, "--out", locked + "/o.trc"});
  fs::permissions(locked, fs::perms::owner_all);
  if (geteuid() != 0) {  // root writes anyway
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(ReadAll(locked + "/o.trc"), "old");
  }
  for (const auto& e : fs::directory_iterator(locked)) {
    EXPECT_EQ(e.path().filename(), "o.trc") << "left behind: " << e.path();
  }
}

// A truncated C3D reads its complete frames; inspect says so.
TEST_F(CliTest, InspectSaysAFileIsTruncated) {
  MOTIONDB_REQUIRE_DATA();
  const std::string c3d = testing_util::DataPath("ezc3d_testfiles/Optotrak.c3d");
  RunResult r = Run({"inspect", c3d, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "frames"), 29);
  EXPECT_EQ(Find(Json(r), "truncated")->get<bool>(), true) << r.out;
  r = Run({"inspect", c3d});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("warning: file is truncated: 1149 frames stated, 29 "
                       "complete frames"),
            std::string::npos)
      << r.out;
}

// An .amc without a skeleton beside it fails on its own (before any RPC),
// naming the file and the folder searched; --asf supplies one.
TEST_F(CliTest, IngestAmcWithoutSkeletonFailsThatFile) {
  const std::string amc = tmp_ + "/lonely_01.amc";
  std::ofstream(amc) << ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\n";
  RunResult r = Run({"ingest", amc, "--server", "127.0.0.1:1", "--json"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("lonely_01.amc: no ASF skeleton found"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--asf"), std::string::npos) << r.err;
  JsonValue v = Json(r);
  EXPECT_EQ(Num(v, "failed"), 1) << r.out;
}

// The motion names of `list --json`, sorted.
std::vector<std::string> ListedNames(const JsonValue& list) {
  std::vector<std::string> names;
  const JsonValue* motions = Find(list, "motions");
  if (motions == nullptr || !motions->is_array()) return names;
  for (const JsonValue& m : *motions) names.push_back(Str(m, "name"));
  std::sort(names.begin(), names.end());
  return names;
}

// The `"motion"` of every `ingest --json` file entry, in order.
std::vector<std::string> IngestedNames(const JsonValue& reply) {
  std::vector<std::string> names;
  const JsonValue* files = Find(reply, "files");
  if (files == nullptr || !files->is_array()) return names;
  for (const JsonValue& f : *files) names.push_back(Str(f, "motion"));
  return names;
}

// The shared corpus holds one HDM05 take as .amc and as .c3d in one folder:
// by stem the second collides (and the message names --names), by path
// each gets its extension.
TEST_F(CliTest, IngestNamesPathKeepsOneTakeInTwoFormatsApart) {
  MOTIONDB_REQUIRE_DATA();
  const std::string folder = testing_util::DataPath("hdm05_parser_sample");
  const std::string take = "HDM_dg_06-03_03_120";
  StartServer(tmp_ + "/stem.sqlite");
  std::vector<std::string> args = {"ingest", folder, "--jobs", "1", "--json"};
  RunResult r = RunClient(args);
  EXPECT_EQ(r.code, 1) << Describe(args, r);
  JsonValue v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 1) << r.out;
  EXPECT_EQ(Num(v, "failed"), 1) << r.out;
  const std::string expected =
      "ALREADY_EXISTS: motion '" + take +
      "' already exists with other content; ingest --names path names "
      "motions by their path";
  EXPECT_NE(r.err.find(take + ".c3d: " + expected), std::string::npos)
      << r.err;
  const JsonValue* files = Find(v, "files");
  ASSERT_TRUE(files != nullptr && files->size() == 2) << r.out;
  EXPECT_EQ(Str((*files)[1], "status"), "failed");
  EXPECT_EQ(Str((*files)[1], "error").rfind(expected, 0), 0u) << r.out;
  StopServer();

  StartServer(tmp_ + "/path.sqlite");
  args = {"ingest", folder, "--names", "path", "--json"};
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 2) << r.out;
  EXPECT_EQ(IngestedNames(v),
            (std::vector<std::string>{take + ".amc", take + ".c3d"}));
  r = RunClient({"list", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ListedNames(Json(r)),
            (std::vector<std::string>{take + ".amc", take + ".c3d"}));
  // Again: both are skips, under the names they are stored as.
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  v = Json(r);
  EXPECT_EQ(Num(v, "skipped"), 2) << r.out;
  EXPECT_EQ(IngestedNames(v),
            (std::vector<std::string>{take + ".amc", take + ".c3d"}));
}

// Folders below the ingested one become part of the name; files named on
// the command line keep their stem; names that would still collide are a
// usage error before anything is sent.
TEST_F(CliTest, IngestNamesPathNamesByFoldersBelowTheRoot) {
  const std::string corpus = Synth(2);
  std::vector<std::string> bvhs;
  for (const auto& e : fs::recursive_directory_iterator(corpus)) {
    if (e.path().extension() == ".bvh") bvhs.push_back(e.path().string());
  }
  std::sort(bvhs.begin(), bvhs.end());
  ASSERT_EQ(bvhs.size(), 2u);
  const std::string root = tmp_ + "/takes";
  fs::create_directories(root + "/sub/dir");
  fs::copy_file(bvhs[0], root + "/clip.bvh");
  fs::copy_file(bvhs[1], root + "/sub/dir/clip.bvh");
  std::vector<std::string> args = {"convert", bvhs[1], "--out",
                                   root + "/sub/dir/clip.trc"};
  RunResult r = Run(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  const std::string lone = tmp_ + "/lone.trc";
  args = {"convert", bvhs[0], "--out", lone};
  r = Run(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);

  // takes/sub/dir/clip.bvh is clip.bvh below its folder, and so is
  // takes/clip.bvh with its extension added: a usage error before any
  // upload (no server runs yet).
  args = {"ingest", root + "/sub/dir", root, "--names", "path"};
  r = Run(args);
  EXPECT_EQ(r.code, 2) << Describe(args, r);
  EXPECT_EQ(r.err,
            "motiondb ingest: --names path: " + root + "/sub/dir/clip.bvh and " +
                root + "/clip.bvh would both be named 'clip.bvh'; "
                "ingest the folder that holds both, or each file with "
                "--name\n")
      << Describe(args, r);

  StartServer(tmp_ + "/motiondb.sqlite");
  args = {"ingest", root, lone, "--names", "path", "--jobs", "1", "--json"};
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  JsonValue v = Json(r);
  EXPECT_EQ(Num(v, "ingested"), 4) << r.out;
  EXPECT_EQ(IngestedNames(v),
            (std::vector<std::string>{"clip", "sub/dir/clip.bvh",
                                      "sub/dir/clip.trc", "lone"}));
  r = RunClient({"info", "--motion", "sub/dir/clip.trc"});
  EXPECT_EQ(r.code, 0) << r.err;
}

// --- CLI library units ------------------------------------------------------

TEST(CliJsonTest, EscapesAndRoundTrips) {
  const std::string nasty =
      std::string("q\"b\\s/\n\r\t\b\f\x01\x1f") + "\xC3\xA9" + "\xF0\x9F\x98\x80";
  cli::Json out;
  out["s"] = nasty;
  out["pi"] = 3.141592653589793;
  out["tiny"] = 1e-300;
  out["fps"] = 120.0;
  out["nan"] = std::nan("");
  out["inf"] = std::numeric_limits<double>::infinity();
  out["big"] = int64_t{1} << 53;
  out["a"] = cli::Json::array({true, nullptr, cli::Json::object()});
  const std::string text = cli::JsonText(out);
  EXPECT_NE(text.find("\"fps\":120.0"), std::string::npos) << text;
  EXPECT_NE(text.find("\"nan\":null"), std::string::npos) << text;
  EXPECT_NE(text.find("\\u0001"), std::string::npos) << text;
  EXPECT_EQ(text.find('\n'), std::string::npos) << "not one line: " << text;
  EXPECT_EQ(text.find("\"s\""), 1u) << "keys not in insertion order: " << text;
  const JsonValue v = JsonValue::parse(text, nullptr, false);
  ASSERT_FALSE(v.is_discarded()) << text;
  EXPECT_EQ(Str(v, "s"), nasty);
  EXPECT_EQ(Num(v, "pi"), 3.141592653589793);
  EXPECT_EQ(Num(v, "tiny"), 1e-300);
  EXPECT_TRUE(Find(v, "inf")->is_null());
  EXPECT_TRUE(Find(v, "big")->is_number_integer());
  EXPECT_EQ(Num(v, "big"), 9007199254740992.0);
  EXPECT_TRUE(Find(v, "fps")->is_number_float());
  EXPECT_EQ(Find(v, "a")->size(), 3u);
}

TEST(CliJsonTest, InvalidUtf8BecomesReplacementCharacter) {
  EXPECT_EQ(cli::JsonText(cli::Json("a\xFF" "b\xC3")),
            "\"a\xEF\xBF\xBD" "b\xEF\xBF\xBD\"");
}

// The tests read the CLI's output with nlohmann-json; it must be strict.
TEST(CliJsonTest, ParserRejectsMalformed) {
  for (const char* bad : {"", "{", "[1,]", "{\"a\" 1}", "01x", "\"\\q\"",
                          "nul", "[1] 2", "\"\x01\""}) {
    EXPECT_FALSE(JsonValue::accept(bad)) << bad;
  }
  const JsonValue v = JsonValue::parse(
      " {\"a\": [1.5e3, -0, \"\\u00e9\\ud83d\\ude00\"]} ", nullptr, false);
  ASSERT_FALSE(v.is_discarded());
  EXPECT_EQ(Find(v, "a")->at(0).get<double>(), 1500);
  EXPECT_EQ(Find(v, "a")->at(2).get<std::string>(), "\xC3\xA9\xF0\x9F\x98\x80");
}

// Runs cli::ParseCommand on `args`; returns its result and *err the stderr.
int ParseCaptured(CLI::App* app, const std::vector<std::string>& args,
                  std::string* err) {
  testing::internal::CaptureStderr();
  const int rc = cli::ParseCommand(app, args);
  *err = testing::internal::GetCapturedStderr();
  return rc;
}

TEST(CliFlagsTest, ParsesValuesBoolsAndPositionals) {
  CLI::App flags;
  cli::SetUpCommand(&flags, "query", "query ...", "test");
  std::string motion;
  int k = 0;
  bool json = false;
  std::vector<std::string> positional;
  flags.add_option("--motion", motion, "");
  flags.add_option("-k", k, "")->transform(cli::IntRange(-100, 100));
  flags.add_flag("--json", json, "")->disable_flag_override();
  flags.add_option("X", positional, "");
  std::string err;
  ASSERT_EQ(ParseCaptured(&flags, {"a", "--motion=m1", "-k", "7", "-k", "-5",
                                   "--json", "--", "--literal"},
                          &err),
            -1)
      << err;
  EXPECT_EQ(motion, "m1");
  EXPECT_EQ(k, -5);  // the last occurrence wins
  EXPECT_TRUE(json);
  EXPECT_EQ(positional, (std::vector<std::string>{"a", "--literal"}));

  CLI::App strict;
  cli::SetUpCommand(&strict, "list", "list", "test");
  strict.add_flag("--json", json, "")->disable_flag_override();
  EXPECT_EQ(ParseCaptured(&strict, {"--json=1"}, &err), cli::kExitUsage);
  EXPECT_EQ(ParseCaptured(&strict, {"stray"}, &err), cli::kExitUsage);
  EXPECT_NE(err.find("stray"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(ParseCaptured(&strict, {"--bogus"}, &err), cli::kExitUsage);
  EXPECT_EQ(err.rfind("motiondb list: ", 0), 0u) << err;
  EXPECT_NE(err.find("--bogus"), std::string::npos) << err;

  const auto parse_k = [&](const std::string& text, std::string* e) {
    CLI::App app;
    cli::SetUpCommand(&app, "query", "query ...", "test");
    k = 0;
    app.add_option("-k", k, "")->transform(cli::IntRange(1, 100));
    return ParseCaptured(&app, {"-k", text}, e);
  };
  EXPECT_EQ(parse_k("12abc", &err), cli::kExitUsage);
  EXPECT_NE(err.find("-k: '12abc' is not an integer"), std::string::npos) << err;
  EXPECT_EQ(parse_k("0", &err), cli::kExitUsage);
  EXPECT_NE(err.find("-k: 0 is out of range [1, 100]"), std::string::npos) << err;
  EXPECT_EQ(parse_k("100", &err), -1) << err;
  EXPECT_EQ(k, 100);
  EXPECT_EQ(parse_k("010", &err), -1) << err;
  EXPECT_EQ(k, 10);  // decimal, not octal
  EXPECT_EQ(parse_k("", &err), cli::kExitUsage);
  EXPECT_EQ(parse_k("0x10", &err), cli::kExitUsage);

  CLI::App numbers;
  cli::SetUpCommand(&numbers, "fit", "fit ...", "test");
  double w = 0;
  numbers.add_option("--w", w, "")->transform(cli::NumberRange(0, 1));
  EXPECT_EQ(ParseCaptured(&numbers, {"--w", "nan"}, &err), cli::kExitUsage);
  EXPECT_NE(err.find("--w"), std::string::npos) << err;
  EXPECT_EQ(ParseCaptured(&numbers, {"--w", "0.1"}, &err), -1) << err;
  EXPECT_EQ(w, 0.1);
  EXPECT_EQ(ParseCaptured(&numbers, {"--w"}, &err), cli::kExitUsage);
  EXPECT_NE(err.find("--w"), std::string::npos) << err;

  std::vector<int> cuts;
  EXPECT_TRUE(cli::ParseIntList("--segments", "10,20", &cuts, &err));
  EXPECT_EQ(cuts, (std::vector<int>{10, 20}));
  EXPECT_FALSE(cli::ParseIntList("--segments", "10,,20", &cuts, &err));
}

TEST_F(CliTest, GenerateWritesRetimedSequencesAndRejectsBadInput) {
  const std::string corpus = Synth(2);
  StartServer(tmp_ + "/motiondb.sqlite");
  RunResult r = RunClient({"ingest", corpus});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> stems;
  for (const auto& entry : fs::recursive_directory_iterator(corpus))
    if (entry.path().extension() == ".bvh") stems.push_back(entry.path().stem().string());
  std::sort(stems.begin(), stems.end());
  ASSERT_EQ(stems.size(), 2u);
  const std::string a = stems[0], b = stems[1];
  const std::string csv = tmp_ + "/gen.csv";
  std::vector<std::string> args = {"generate", "--motion", a, "--tempo", "1.5",
                                   "--seconds", "6", "--out", csv};
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  std::vector<std::string> lines = ReadLines(csv);
  ASSERT_EQ(lines.size(), 1u + 360u);  // 6 s at 60 fps
  EXPECT_EQ(lines[0].rfind("frame,time_s,", 0), 0u) << lines[0];
  EXPECT_NE(r.out.find("wrote " + csv + ": 360 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("part " + a + ": frames 0..360"), std::string::npos) << r.out;

  args = {"generate", "--motion", a, "--then", b, "--then", b + ":0", "--transition",
          "0.5", "--seconds", "9", "--out", tmp_ + "/seq.trc"};
  r = RunClient(args);
  ASSERT_EQ(r.code, 0) << Describe(args, r);
  EXPECT_NE(r.out.find("540 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("part " + b + ":0:"), std::string::npos) << r.out;

  // Bad flags: exit 2 before any call, one line naming the flag.
  const std::string out = tmp_ + "/bad.csv";
  const std::vector<std::pair<std::vector<std::string>, std::string>> usage = {
      {{"--motion", a, "--tempo", "0", "--out", out}, "--tempo"},
      {{"--motion", a, "--tempo", "-1", "--out", out}, "--tempo"},
      {{"--motion", a, "--tempo", "4.5", "--out", out}, "--tempo"},
      {{"--motion", a, "--seconds", "0", "--out", out}, "--seconds"},
      {{"--motion", a, "--seconds", "601", "--out", out}, "--seconds"},
      {{"--motion", a, "--transition", "0", "--out", out}, "--transition"},
      {{"--motion", a, "--then", b + ":x", "--out", out}, "--then"},
      {{"--motion", a, "--out", tmp_ + "/x.json"}, "--out"},
      {{"--out", out}, "--motion"},
      {{"--motion", a}, "--out"},
  };
  for (const auto& c : usage) {
    args = {"generate"};
    args.insert(args.end(), c.first.begin(), c.first.end());
    r = RunClient(args);
    EXPECT_EQ(r.code, 2) << Describe(args, r);
    EXPECT_NE(r.err.find(c.second), std::string::npos) << Describe(args, r);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << Describe(args, r);
  }
  // Unknown motion or segment: NOT_FOUND from the server, exit 1.
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--motion", "nope"},
        std::vector<std::string>{"--motion", a, "--segment", "99"},
        std::vector<std::string>{"--motion", a, "--then", "nope:1"}}) {
    args = {"generate"};
    args.insert(args.end(), bad.begin(), bad.end());
    args.insert(args.end(), {"--out", out});
    r = RunClient(args);
    EXPECT_EQ(r.code, 1) << Describe(args, r);
    EXPECT_EQ(r.err.rfind("motiondb: NOT_FOUND: ", 0), 0u) << Describe(args, r);
  }
  // A too-long transition is the server's INVALID_ARGUMENT: exit 2.
  args = {"generate", "--motion", a, "--then", b, "--seconds", "2", "--transition", "5",
          "--out", out};
  r = RunClient(args);
  EXPECT_EQ(r.code, 2) << Describe(args, r);
  EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& entry : fs::directory_iterator(tmp_))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// --http: the "http on" line after "listening on", the API and the page
// served there, a malformed address (exit 2) and a busy port (exit 1).
TEST_F(CliTest, ServerHttpFlag) {
  StartServer(tmp_ + "/http.sqlite", {"--http", "127.0.0.1:0"});
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (out.find("http on ") == std::string::npos ||
         out.find('\n', out.find("http on ")) == std::string::npos) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "no 'http on' line: " << out;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    out = ReadAll(server_log_ + ".out");
  }
  ASSERT_LT(out.find("listening on "), out.find("http on ")) << out;
  const size_t at = out.find("http on ") + 8;
  const std::string address = out.substr(at, out.find('\n', at) - at);
  ASSERT_EQ(address.rfind("127.0.0.1:", 0), 0u) << address;
  const int port = std::stoi(address.substr(10));
  ASSERT_GT(port, 0);
  httplib::Client http("127.0.0.1", port);
  auto res = http.Get("/api/motions");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, R"({"motions":[],"next_page_token":""})");
  res = http.Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->body.find("viewer.js"), std::string::npos);
  res = http.Get("/three.min.js");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);

  // The same HTTP port again is busy: one stderr line, exit 1.
  const std::vector<std::string> busy = {server_bin_, "--db", tmp_ + "/busy.sqlite", "--listen",
                                         "127.0.0.1:0", "--http", address};
  pid_t pid = Spawn(busy, tmp_ + "/busy.out", tmp_ + "/busy.err");
  EXPECT_EQ(WaitFor(pid, std::chrono::seconds(60)), 1);
  const std::string busy_err = ReadAll(tmp_ + "/busy.err");
  EXPECT_NE(busy_err.find("--http: cannot listen on " + address), std::string::npos) << busy_err;
  EXPECT_EQ(StopServer(), 0);

  const std::vector<std::string> bad = {server_bin_, "--db", tmp_ + "/bad.sqlite", "--http",
                                        "localhost:http"};
  pid = Spawn(bad, tmp_ + "/bad.out", tmp_ + "/bad.err");
  EXPECT_EQ(WaitFor(pid, std::chrono::seconds(60)), 2);
  const std::string bad_err = ReadAll(tmp_ + "/bad.err");
  EXPECT_NE(bad_err.find("--http must be HOST:PORT or PORT"), std::string::npos) << bad_err;
  EXPECT_EQ(std::count(bad_err.begin(), bad_err.end(), '\n'), 1) << bad_err;
}

// grpc.health.v1.Health/Check of `service` at `address`: 1 SERVING,
// 2 NOT_SERVING, -1 when the call fails.
int HealthStatus(const std::string& address, const std::string& service) {
  int serving_status = -1;
  const grpc::Status status = testing_util::CheckHealth(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()), service, &serving_status);
  return status.ok() ? serving_status : -1;
}

// Waits up to 60 s for `text` in the file at `path`; returns the file.
std::string WaitForText(const std::string& path, const std::string& text) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::string out = ReadAll(path);
  while (out.find(text) == std::string::npos || out.find('\n', out.find(text)) == std::string::npos) {
    if (std::chrono::steady_clock::now() > deadline) {
      ADD_FAILURE() << "no '" << text << "' in " << path << ":\n" << out;
      return out;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    out = ReadAll(path);
  }
  return out;
}

// While the store opens (held open by --test-hold-open), the server
// already listens: health checks answer NOT_SERVING, RPCs UNAVAILABLE with
// how far the open is, progress lines are printed; then SERVING and the
// usual "listening on" line. SIGTERM during the open exits cleanly.
TEST_F(CliTest, ServerAnswersNotServingWhileTheStoreOpens) {
  const std::string db = tmp_ + "/opening.sqlite";
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db, &store).ok());
    for (int i = 0; i < 3; ++i) {
      const Motion m = testing_util::SynthMotion("walk", 2.0, 50 + i, "m" + std::to_string(i));
      IngestOptions io;
      io.fit.satellites = 25;
      IngestResult r;
      ASSERT_TRUE(store->Ingest(m, "", io, &r).ok());
    }
  }
  {
    // One motion with window features of an older layout.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(raw, "UPDATE motions SET features_version = 0 WHERE name = 'm1'",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  const std::string go = tmp_ + "/go";
  const std::vector<std::string> argv = {server_bin_, "--db", db, "--listen", "127.0.0.1:0",
                                         "--test-hold-open", go};
  const std::string first = "opening: recomputing the features of 0 of 1 motions";

  // Stopped while opening: exit 0, never ready.
  pid_t pid = Spawn(argv, tmp_ + "/stopped.out", tmp_ + "/stopped.err");
  ASSERT_GT(pid, 0);
  WaitForText(tmp_ + "/stopped.out", first);
  kill(pid, SIGTERM);
  EXPECT_EQ(WaitFor(pid, std::chrono::seconds(30)), 0) << ReadAll(tmp_ + "/stopped.err");
  EXPECT_EQ(ReadAll(tmp_ + "/stopped.out").find("listening on "), std::string::npos);

  server_log_ = tmp_ + "/opening";
  server_pid_ = Spawn(argv, server_log_ + ".out", server_log_ + ".err");
  ASSERT_GT(server_pid_, 0);
  std::string out = WaitForText(server_log_ + ".out", "health checks on ");
  const size_t at = out.find("health checks on ") + 17;
  addr_ = out.substr(at, out.find(' ', at) - at);
  ASSERT_EQ(addr_.rfind("127.0.0.1:", 0), 0u) << out;
  out = WaitForText(server_log_ + ".out", first);
  EXPECT_EQ(HealthStatus(addr_, ""), 2);
  EXPECT_EQ(HealthStatus(addr_, "motiondb.v1.MotionDb"), 2);
  RunResult r = RunClient({"stats"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("UNAVAILABLE"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("opening the store: recomputing the features of 0 of 1 motions"),
            std::string::npos) << r.err;
  EXPECT_EQ(ReadAll(server_log_ + ".out").find("listening on "), std::string::npos);

  std::ofstream(go).put('\n');
  out = WaitForText(server_log_ + ".out", "listening on " + addr_);
  EXPECT_EQ(HealthStatus(addr_, ""), 1);
  EXPECT_EQ(HealthStatus(addr_, "motiondb.v1.MotionDb"), 1);
  r = RunClient({"stats", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Num(Json(r), "motions"), 3);
  size_t last = 0;
  for (const std::string& line :
       {first, std::string("opening: recomputing the features of 1 of 1 motions"),
        std::string("opening: indexing 0 of 3 motions"),
        std::string("opening: indexing 3 of 3 motions"), "listening on " + addr_}) {
    const size_t found = out.find(line);
    ASSERT_NE(found, std::string::npos) << line << " not in:\n" << out;
    EXPECT_GT(found, last) << line << " out of order:\n" << out;
    last = found;
  }
  EXPECT_EQ(StopServer(), 0);
}

}  // namespace
}  // namespace motiondb
