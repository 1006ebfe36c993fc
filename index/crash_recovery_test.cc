// Crash recovery (LevelDB fault_injection_test style): a child process
// ingests and deletes motions through MotionStore in a loop and is killed
// with SIGKILL at random moments. After every kill the database must pass
// PRAGMA integrity_check, hold every motion completely or not at all, and
// take a re-ingest of the whole corpus without duplicates.
#include <signal.h>
#include <sqlite3.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/features/features.h"
#include "core/model/fit.h"
#include "core/io/content_hash.h"
#include "core/io/motion_io.h"
#include "core/synth/synth.h"
#include "core/features/window_features.h"
#include "index/motion_store.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

// One file of the corpus the child ingests, with what a stored copy of it
// must look like.
struct PlannedMotion {
  std::string name;
  std::string bvh;   // file bytes
  std::string hash;  // ContentHash(bvh)
  IngestOptions options;
  int segments = 0;  // options.fit.cuts.size() + 1
};

constexpr double kFps = 30.0;

// `count` short synthetic BVH clips (36-48 frames), 1-3 segments each, fitted
// with a small network so that one ingest takes milliseconds.
std::vector<PlannedMotion> MakeCorpus(int count) {
  std::vector<PlannedMotion> corpus;
  const std::vector<std::string>& styles = SynthStyles();
  for (int i = 0; i < count; ++i) {
    PlannedMotion m;
    SynthStyleInfo info;
    const std::string& style = styles[i % styles.size()];
    EXPECT_TRUE(GetSynthStyleInfo(style, &info).ok());
    const double seconds = 1.2 + 0.2 * (i % 3);
    const int frames = static_cast<int>(std::lround(seconds * kFps));
    const Status st = GenerateSynthBvh(
        style, 0.5 * (info.min_tempo_hz + info.max_tempo_hz),
        info.nominal_stride, seconds, kFps, 1000 + i, &m.bvh);
    EXPECT_TRUE(st.ok()) << st.ToString();
    m.name = "crash_" + std::to_string(i);
    m.hash = ContentHash(m.bvh);
    m.options.label = "crash-" + style;
    m.options.fit.oscillators = 1 + i % 2;
    m.options.fit.satellites = 6;
    for (int c = 1; c <= i % 3; ++c) {
      m.options.fit.cuts.push_back(c * frames / (i % 3 + 1));
    }
    m.segments = static_cast<int>(m.options.fit.cuts.size()) + 1;
    corpus.push_back(std::move(m));
  }
  return corpus;
}

Status ParseCorpusMotion(const PlannedMotion& m, Motion* motion) {
  MOTIONDB_RETURN_IF_ERROR(
      ParseMotion(m.bvh, m.name + ".bvh", ReadOptions(), motion));
  motion->name = m.name;
  return Status::OK();
}

// Ingests `m`; a stored identical copy is fine (skipped).
Status IngestOne(MotionStore* store, const PlannedMotion& m, bool* skipped) {
  Motion motion;
  MOTIONDB_RETURN_IF_ERROR(ParseCorpusMotion(m, &motion));
  IngestResult result;
  MOTIONDB_RETURN_IF_ERROR(store->Ingest(motion, m.hash, m.options, &result));
  if (skipped != nullptr) *skipped = result.skipped;
  return Status::OK();
}

// Progress bytes the child writes to the parent's pipe: kIngestStarts
// followed by the corpus index, then kIngestDone once Ingest returned.
constexpr char kIngestStarts = 'i';
constexpr char kIngestDone = 'I';

// The child: forever, pick a file, delete it if stored, then ingest it,
// reporting each ingest's start and end on `progress_fd`. Never returns;
// exits non-zero on any error (the parent only expects death by SIGKILL).
[[noreturn]] void ChildLoop(const std::string& db,
                            const std::vector<PlannedMotion>& corpus,
                            uint32_t seed, int progress_fd) {
  std::unique_ptr<MotionStore> store;
  if (!MotionStore::Open(db, &store).ok()) _exit(3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, corpus.size() - 1);
  while (true) {
    const size_t index = pick(rng);
    const PlannedMotion& m = corpus[index];
    const char start[2] = {kIngestStarts, static_cast<char>(index)};
    StoredMotion stored;
    const Status got = store->GetMotion(m.name, &stored);
    if (got.ok()) {
      if (!store->DeleteMotion(m.name).ok()) _exit(4);
    } else if (got.code() != Status::Code::kNotFound) {
      _exit(5);
    }
    if (write(progress_fd, start, 2) != 2) _exit(7);
    if (!IngestOne(store.get(), m, nullptr).ok()) _exit(6);
    if (write(progress_fd, &kIngestDone, 1) != 1) _exit(7);
  }
}

// The child's progress as read from the pipe so far.
struct Progress {
  int last_started = -1;  // corpus index of the last ingest begun
  bool last_done = false;  // ... and whether it returned
};

// Reads one progress event; false at EOF (child gone).
bool ReadEvent(int fd, Progress* p, char* event) {
  char c[2];
  while (true) {
    ssize_t n = read(fd, &c[0], 1);
    if (n < 0 && errno == EINTR) continue;
    if (n != 1) return false;
    if (c[0] == kIngestDone) {
      p->last_done = true;
    } else {
      while ((n = read(fd, &c[1], 1)) < 0 && errno == EINTR) {
      }
      if (n != 1) return false;
      p->last_started = c[1];
      p->last_done = false;
    }
    *event = c[0];
    return true;
  }
}

// Reads events until `want` arrives; false at EOF.
bool AwaitEvent(int fd, Progress* p, char want) {
  char e = 0;
  while (ReadEvent(fd, p, &e)) {
    if (e == want) return true;
  }
  return false;
}

void SleepSeconds(double s) {
  const auto ns = static_cast<int64_t>(s * 1e9);
  timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
  }
}

// Closes the connection on scope exit.
struct Db {
  sqlite3* db = nullptr;
  ~Db() {
    if (db != nullptr) sqlite3_close(db);
  }
};

std::string ColumnText(sqlite3_stmt* st, int col) {
  const unsigned char* t = sqlite3_column_text(st, col);
  return t == nullptr ? std::string() : reinterpret_cast<const char*>(t);
}

// What CheckDatabase found.
struct DbReport {
  std::vector<std::string> problems;  // empty: consistent
  std::set<std::string> motions;      // names stored
  int64_t segments = 0;
};

// Opens `path` directly with SQLite (not through Catalog, whose own
// checks are what is being tested) and checks: integrity_check is "ok";
// every motion is one of `corpus` with its content hash, the segment count
// its cuts imply, indexes 0..n-1, and decodable frequency, weight and
// feature blobs; no segment without its motion.
DbReport CheckDatabase(const std::string& path,
                       const std::vector<PlannedMotion>& corpus) {
  DbReport report;
  auto problem = [&](const std::string& p) { report.problems.push_back(p); };
  Db db;
  if (sqlite3_open_v2(path.c_str(), &db.db, SQLITE_OPEN_READWRITE, nullptr) !=
      SQLITE_OK) {
    problem("cannot open " + path);
    return report;
  }
  auto query = [&](const char* sql, auto&& on_row) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db.db, sql, -1, &st, nullptr) != SQLITE_OK) {
      problem(std::string("prepare failed: ") + sql + ": " +
              sqlite3_errmsg(db.db));
      return;
    }
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) on_row(st);
    if (rc != SQLITE_DONE) {
      problem(std::string("step failed: ") + sql + ": " + sqlite3_errmsg(db.db));
    }
    sqlite3_finalize(st);
  };
  std::string integrity;
  query("PRAGMA integrity_check", [&](sqlite3_stmt* st) {
    integrity += (integrity.empty() ? "" : "; ") + ColumnText(st, 0);
  });
  if (integrity != "ok") problem("integrity_check: " + integrity);

  std::map<std::string, const PlannedMotion*> planned;
  for (const PlannedMotion& m : corpus) planned[m.name] = &m;
  std::map<int64_t, const PlannedMotion*> by_id;
  query("SELECT id, name, content_hash FROM motions", [&](sqlite3_stmt* st) {
    const int64_t id = sqlite3_column_int64(st, 0);
    const std::string name = ColumnText(st, 1);
    auto it = planned.find(name);
    if (it == planned.end()) {
      problem("unexpected motion '" + name + "'");
      return;
    }
    if (ColumnText(st, 2) != it->second->hash) {
      problem("motion '" + name + "' has the wrong content hash");
    }
    if (!report.motions.insert(name).second) {
      problem("motion '" + name + "' stored twice");
    }
    by_id[id] = it->second;
  });

  std::map<int64_t, std::vector<int64_t>> seg_indexes;
  query("SELECT motion_id, idx, oscillators, frequencies, weights, features "
        "FROM segments ORDER BY motion_id, idx",
        [&](sqlite3_stmt* st) {
          ++report.segments;
          const int64_t id = sqlite3_column_int64(st, 0);
          const int64_t idx = sqlite3_column_int64(st, 1);
          const std::string where = "segment " + std::to_string(idx) +
                                    " of motion id " + std::to_string(id);
          if (by_id.count(id) == 0) {
            problem(where + " has no motion (orphan)");
            return;
          }
          seg_indexes[id].push_back(idx);
          const int64_t osc = sqlite3_column_int64(st, 2);
          if (sqlite3_column_bytes(st, 3) != osc * 8) {
            problem(where + ": frequencies blob does not hold " +
                    std::to_string(osc) + " doubles");
          }
          // weights: int32 rows, int32 cols, rows * cols float64.
          const int wbytes = sqlite3_column_bytes(st, 4);
          const void* wblob = sqlite3_column_blob(st, 4);
          int32_t rc[2] = {0, 0};
          if (wbytes >= 8 && wblob != nullptr) std::memcpy(rc, wblob, 8);
          if (wbytes < 8 || rc[0] < 1 || rc[1] < 1 ||
              wbytes != 8 + int64_t{rc[0]} * rc[1] * 8) {
            problem(where + ": weights blob of " + std::to_string(wbytes) +
                    " bytes does not decode");
          }
          const int fbytes = sqlite3_column_bytes(st, 5);
          if (fbytes != kFeatureDims * 4) {
            problem(where + ": features blob has " + std::to_string(fbytes) +
                    " bytes");
          } else {
            std::vector<float> f(kFeatureDims);
            std::memcpy(f.data(), sqlite3_column_blob(st, 5), fbytes);
            for (float v : f) {
              if (!std::isfinite(v)) {
                problem(where + ": non-finite feature");
                break;
              }
            }
          }
        });
  // Windows and the kept recording belong to the same transaction.
  query("SELECT m.name, (SELECT COUNT(*) FROM windows w WHERE w.motion_id = m.id), "
        "m.source IS NOT NULL, m.features IS NOT NULL FROM motions m",
        [&](sqlite3_stmt* st) {
          const std::string name = ColumnText(st, 0);
          if (sqlite3_column_int64(st, 1) != kWindowScales)
            problem("motion '" + name + "' has " +
                    std::to_string(sqlite3_column_int64(st, 1)) + " window rows");
          if (sqlite3_column_int64(st, 2) == 0) problem("motion '" + name + "' has no recording");
          if (sqlite3_column_int64(st, 3) == 0) problem("motion '" + name + "' has no features");
        });
  query("SELECT COUNT(*) FROM windows WHERE motion_id NOT IN (SELECT id FROM motions)",
        [&](sqlite3_stmt* st) {
          if (sqlite3_column_int64(st, 0) != 0) problem("orphan window rows");
        });
  for (const auto& [id, m] : by_id) {
    const std::vector<int64_t>& got = seg_indexes[id];
    bool ok = static_cast<int>(got.size()) == m->segments;
    for (size_t i = 0; ok && i < got.size(); ++i) ok = got[i] == int64_t(i);
    if (!ok) {
      problem("motion '" + m->name + "' has " + std::to_string(got.size()) +
              " segments, expected indexes 0.." +
              std::to_string(m->segments - 1));
    }
  }
  return report;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += x + "\n";
  return s;
}

// Re-opens the store (index rebuilt from SQLite), checks the index matches
// the catalog, re-ingests the whole corpus and checks every file is stored
// exactly once. Sets *fresh to the number of files that had to be fitted.
void RecoverAndReingest(const std::string& db,
                        const std::vector<PlannedMotion>& corpus,
                        const DbReport& before, int* fresh) {
  std::unique_ptr<MotionStore> store;
  Status st = MotionStore::Open(db, &store);
  ASSERT_TRUE(st.ok()) << st.ToString();
  StoreStats stats;
  ASSERT_TRUE(store->Stats(&stats).ok());
  EXPECT_EQ(stats.catalog.integrity, "ok");
  EXPECT_EQ(stats.indexed_segments, before.segments);
  EXPECT_EQ(stats.catalog.motions, static_cast<int64_t>(before.motions.size()));
  *fresh = 0;
  int64_t expected_segments = 0;
  for (const PlannedMotion& m : corpus) {
    bool skipped = false;
    st = IngestOne(store.get(), m, &skipped);
    ASSERT_TRUE(st.ok()) << m.name << ": " << st.ToString();
    EXPECT_EQ(skipped, before.motions.count(m.name) == 1) << m.name;
    if (!skipped) ++*fresh;
    expected_segments += m.segments;
  }
  // A second pass stores nothing new.
  for (const PlannedMotion& m : corpus) {
    bool skipped = false;
    ASSERT_TRUE(IngestOne(store.get(), m, &skipped).ok());
    EXPECT_TRUE(skipped) << m.name;
  }
  ASSERT_TRUE(store->Stats(&stats).ok());
  EXPECT_EQ(stats.catalog.motions, static_cast<int64_t>(corpus.size()));
  EXPECT_EQ(stats.catalog.segments, expected_segments);
  EXPECT_EQ(stats.indexed_segments, expected_segments);
  // Every motion finds its neighbours, i.e. it is indexed.
  for (const PlannedMotion& m : corpus) {
    std::vector<QueryHit> hits;
    QueryOptions q;
    q.k = 3;
    ASSERT_TRUE(store->QueryByMotion(m.name, -1, q, &hits).ok());
    EXPECT_EQ(hits.size(), 3u) << m.name;
  }
  store.reset();
  const DbReport after = CheckDatabase(db, corpus);
  EXPECT_TRUE(after.problems.empty()) << Join(after.problems);
  EXPECT_EQ(after.motions.size(), corpus.size());
  EXPECT_EQ(after.segments, expected_segments);
}

TEST(CrashRecoveryTest, SigkillDuringIngestLeavesCompleteMotionsOnly) {
  const std::vector<PlannedMotion> corpus = MakeCorpus(10);
  ASSERT_EQ(corpus.size(), 10u);
  const std::string dir = testing_util::MakeTempDir("crash_recovery");
  const std::string db = dir + "/motions.db";
  {
    // The schema exists before the first child starts: the test is about
    // ingests, and a database killed before its schema is simply empty.
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  }
  std::mt19937 rng(20261214);
  constexpr int kKills = 12;
  // Even rounds kill after a random delay (anywhere: opening, deleting,
  // fitting, committing). Odd rounds time one ingest of the child, then
  // kill the next one at 0.5-2 times that duration, i.e. late in its fit
  // or in its commit (or in the delete that follows; ingests differ in
  // length). The commit itself is a small window, so most kills still land
  // in a fit; the printed line says where they landed.
  std::uniform_real_distribution<double> anywhere(0.002, 0.120);
  std::uniform_real_distribution<double> near_commit(0.5, 2.0);
  int absent_after_kill = 0;  // rounds whose kill left some motion absent
  // Kills that hit an ingest in flight (begun, not returned), by whether
  // that motion turned out committed.
  int mid_ingest_absent = 0, mid_ingest_committed = 0;
  int fitted = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int round = 0; round < kKills; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    int fds[2];
    ASSERT_EQ(pipe(fds), 0) << std::strerror(errno);
    // No store or connection is open here, and this process has no
    // threads: fork() is safe.
    const pid_t pid = fork();
    ASSERT_GE(pid, 0) << std::strerror(errno);
    if (pid == 0) {
      close(fds[0]);
      ChildLoop(db, corpus, 7 + round, fds[1]);
    }
    close(fds[1]);
    const bool targeted = round % 2 == 1;
    bool alive = true;
    Progress progress;
    if (targeted) {
      alive = AwaitEvent(fds[0], &progress, kIngestStarts);
      const auto t0 = std::chrono::steady_clock::now();
      alive = alive && AwaitEvent(fds[0], &progress, kIngestDone);
      const double ingest_s = std::chrono::duration<double>(
                                  std::chrono::steady_clock::now() - t0)
                                  .count();
      alive = alive && AwaitEvent(fds[0], &progress, kIngestStarts);
      if (alive) SleepSeconds(ingest_s * near_commit(rng));
    } else {
      SleepSeconds(anywhere(rng));
    }
    ASSERT_EQ(kill(pid, SIGKILL), 0) << std::strerror(errno);
    int wstatus = 0;
    ASSERT_EQ(waitpid(pid, &wstatus, 0), pid);
    char event;
    while (ReadEvent(fds[0], &progress, &event)) {
    }
    close(fds[0]);
    ASSERT_TRUE(alive && WIFSIGNALED(wstatus) && WTERMSIG(wstatus) == SIGKILL)
        << "child ended on its own with status " << wstatus;

    const DbReport report = CheckDatabase(db, corpus);
    ASSERT_TRUE(report.problems.empty()) << Join(report.problems);
    const bool absent = report.motions.size() < corpus.size();
    absent_after_kill += absent ? 1 : 0;
    if (progress.last_started >= 0 && !progress.last_done) {
      const std::string& name = corpus[progress.last_started].name;
      (report.motions.count(name) ? mid_ingest_committed : mid_ingest_absent)++;
    }
    int fresh = 0;
    RecoverAndReingest(db, corpus, report, &fresh);
    if (HasFatalFailure()) return;
    fitted += fresh;
  }
  const double seconds = std::chrono::duration<double>(
                             std::chrono::steady_clock::now() - start)
                             .count();
  std::printf("[ crash    ] %d kills in %.1f s; %d left a motion absent; "
              "%d hit an ingest in flight (%d of those already committed); "
              "%d re-fitted\n",
              kKills, seconds, absent_after_kill,
              mid_ingest_absent + mid_ingest_committed, mid_ingest_committed,
              fitted);
  // The first round starts from an empty database and a targeted kill
  // always lands after a delete or a committed ingest: if no kill but the
  // first left anything absent, the child never got to write.
  EXPECT_GE(absent_after_kill, 2);
}

// The checker itself must catch what it is meant to catch.
class CheckDatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    corpus_ = MakeCorpus(3);
    db_ = testing_util::MakeTempDir("crash_check") + "/motions.db";
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db_, &store).ok());
    for (const PlannedMotion& m : corpus_) {
      ASSERT_TRUE(IngestOne(store.get(), m, nullptr).ok());
    }
    store.reset();
    const DbReport clean = CheckDatabase(db_, corpus_);
    ASSERT_TRUE(clean.problems.empty()) << Join(clean.problems);
    ASSERT_EQ(clean.motions.size(), 3u);
    ASSERT_EQ(clean.segments, 1 + 2 + 3);
  }

  // Runs `sql` with foreign keys off, so it can break the invariants.
  void Tamper(const std::string& sql) {
    Db db;
    ASSERT_EQ(sqlite3_open(db_.c_str(), &db.db), SQLITE_OK);
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(db.db, ("PRAGMA foreign_keys = OFF;" + sql).c_str(),
                           nullptr, nullptr, &err),
              SQLITE_OK)
        << (err ? err : "");
  }

  bool Reports(const std::string& needle) {
    for (const std::string& p : CheckDatabase(db_, corpus_).problems) {
      if (p.find(needle) != std::string::npos) return true;
    }
    return false;
  }

  std::vector<PlannedMotion> corpus_;
  std::string db_;
};

TEST_F(CheckDatabaseTest, DetectsOrphanSegment) {
  Tamper("INSERT INTO segments SELECT 999, idx, start, \"end\", frequencies, "
         "basis_kind, oscillators, per_axis, sharpness, weights, features, "
         "relative_error, rmse_mm, mpjpe_mm, origin, features_version, center_kind, "
         "center_p0 FROM segments LIMIT 1");
  EXPECT_TRUE(Reports("orphan"));
}

TEST_F(CheckDatabaseTest, DetectsMissingSegment) {
  Tamper("DELETE FROM segments WHERE motion_id = (SELECT id FROM motions "
         "WHERE name = 'crash_2') AND idx = 1");
  EXPECT_TRUE(Reports("motion 'crash_2' has 2 segments"));
}

TEST_F(CheckDatabaseTest, DetectsTruncatedWeightsAndFeatures) {
  Tamper("UPDATE segments SET weights = substr(weights, 1, 20), "
         "features = substr(features, 1, 8) WHERE idx = 0");
  EXPECT_TRUE(Reports("weights blob"));
  EXPECT_TRUE(Reports("features blob"));
}

TEST_F(CheckDatabaseTest, DetectsDuplicateContent) {
  // A second row with crash_0's name is impossible (UNIQUE); a motion whose
  // stored hash differs from its file's is what a mix-up would look like.
  Tamper("UPDATE motions SET content_hash = 'x' WHERE name = 'crash_0'");
  EXPECT_TRUE(Reports("wrong content hash"));
}

}  // namespace
}  // namespace motiondb
