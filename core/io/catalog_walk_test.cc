// Walks ../shared/data/catalog.csv: every motion file (formats bvh, amc,
// c3d, trc, csv, tsv) either loads with the catalog's frames and fps or
// fails with a clear error naming the file; the exceptions, each with its
// reason, are in kExceptions below. Prints a summary of what failed and
// why (the closing note of issue 3 quotes it).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

enum class Expect {
  kFails,         // must fail with a clear error containing `error_part`
  kFramesDiffer,  // loads; frames == `frames` instead of the catalog's
  kFpsDiffer,     // loads; fps == `fps` instead of the catalog's
};

struct Exception {
  const char* path;
  Expect expect;
  const char* error_part;  // kFails: a substring of the message
  int frames;              // kFramesDiffer
  double fps;              // kFpsDiffer
  const char* reason;
};

// Files that do not simply load with the catalog's frames and fps.
const Exception kExceptions[] = {
    {"c3d_org_samples/sample_07/16bitanalog.c3d", Expect::kFails,
     "no valid 3D samples", 0, 0,
     "an analog sample: every point is (0,0,0) with residual 0xFFFF"},
    {"ezc3d_testfiles/C3DRotationExample.c3d", Expect::kFails, "no 3D points",
     0, 0, "Theia export with 0 points (ROTATION data only)"},
    {"ezc3d_testfiles/Optotrak.c3d", Expect::kFramesDiffer, "", 29, 0,
     "truncated: the stored copy is 28640 bytes, 29 of the header's 1149 "
     "frames (read with a warning, as ezc3d does)"},
    // PhoeniX files: POINT:FRAMES is one more than the header's frame range
    // and than the frames present in the file (readme: format errors).
    {"c3d_org_samples/sample_13/Dance.c3d", Expect::kFramesDiffer, "", 499, 0,
     "header frames 1..499; POINT:FRAMES 500 but only 499 frames of data"},
    {"c3d_org_samples/sample_13/Dance1.c3d", Expect::kFramesDiffer, "", 498, 0,
     "header frames 1..498; POINT:FRAMES 499 but only 498 frames of data"},
    {"c3d_org_samples/sample_13/golfswing.c3d", Expect::kFramesDiffer, "", 514,
     0, "header frames 1..514; POINT:FRAMES 515 but only 514 frames of data"},
    {"c3d_org_samples/sample_13/golfswing1.c3d", Expect::kFramesDiffer, "", 513,
     0, "header frames 1..513; POINT:FRAMES 514 but only 513 frames of data"},
    {"cmu_index/output/bvh_summary.csv", Expect::kFails,
     "no marker columns in the header row", 0, 0,
     "an index table (File,Frames,Frame Time,...), not marker data"},
    {"cmu_index/output/motion_labels.csv", Expect::kFails,
     "no marker columns in the header row", 0, 0,
     "an index table (motion_id, labels), not marker data"},
};

// RFC 4180 split of one catalog line (fields may be quoted).
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur.push_back('"');
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur.push_back(c);
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

struct Row {
  std::string path;
  std::string format;
  double frames = -1;  // -1: catalog gives none
  double fps = -1;
};

// The motion rows of catalog.csv (tables and documents are skipped).
void ReadCatalogRows(std::vector<Row>* rows) {
  std::ifstream in(testing_util::DataPath("catalog.csv"));
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string> f = SplitCsvLine(line);
    if (f.size() < 6) continue;
    Row r;
    r.path = f[0];
    r.format = f[2];
    static const char* const kMotion[] = {"bvh", "amc", "c3d",
                                          "trc", "csv", "tsv"};
    bool motion = false;
    for (const char* m : kMotion) motion = motion || r.format == m;
    if (!motion) continue;
    // "2549 lines" (line counts of tables) is not a frame count.
    double v = 0;
    if (ParseNumber(f[4], &v)) r.frames = v;
    if (ParseNumber(f[5], &v)) r.fps = v;
    rows->push_back(r);
  }
}

// A file that did not load: it must be a listed failure, and the error
// must name the file (and the expected reason).
void CheckFailure(const Row& r, const Exception* e, const std::string& path,
                  const Status& s, std::vector<std::string>* failed) {
  failed->push_back(r.path + " (" +
                    (e != nullptr ? e->reason : "UNEXPECTED") + ")\n      " +
                    s.ToString());
  EXPECT_FALSE(s.message().empty());
  EXPECT_NE(s.message().find(path), std::string::npos)
      << "error does not name the file: " << s.message();
  if (e == nullptr || e->expect != Expect::kFails) {
    ADD_FAILURE() << "failed to load: " << s.ToString();
  } else {
    EXPECT_NE(s.message().find(e->error_part), std::string::npos)
        << s.message();
  }
}

// With CATALOG_WALK_EXTENTS set: prints the coordinate extent and the
// points without a body part (for tuning unit inference and part guesses).
void PrintExtent(const Row& r, const Motion& m) {
  double lo = 1e300, hi = -1e300;
  for (Eigen::Index i = 0; i < m.positions.size(); ++i) {
    const double v = m.positions.data()[i];
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  std::string unknown;
  int n_unknown = 0;
  for (int p = 0; p < m.points(); ++p) {
    if (m.point_parts[p] < 0) {
      ++n_unknown;
      unknown += " " + m.point_names[p];
    }
  }
  std::printf("EXTENT %10.0f %s %d pts, %d unknown:%s\n", hi - lo,
              r.path.c_str(), m.points(), n_unknown, unknown.c_str());
}

// Frames and fps of a loaded file against the catalog (or the listed
// exception); listed differences go to *differing.
void CheckAgainstCatalog(const Row& r, const Exception* e, const Motion& m,
                         std::vector<std::string>* differing) {
  const int want_frames = e != nullptr && e->expect == Expect::kFramesDiffer
                              ? e->frames
                              : static_cast<int>(r.frames);
  if (r.frames >= 0) {
    EXPECT_EQ(m.frames(), want_frames);
    if (want_frames != static_cast<int>(r.frames)) {
      differing->push_back(r.path + ": " + std::to_string(m.frames()) +
                           " frames, catalog " +
                           std::to_string(static_cast<int>(r.frames)) + " (" +
                           e->reason + ")");
    }
  }
  const double want_fps =
      e != nullptr && e->expect == Expect::kFpsDiffer ? e->fps : r.fps;
  if (r.fps > 0) {
    EXPECT_NEAR(m.fps, want_fps, 1e-4 * want_fps + 1e-3);
    if (want_fps != r.fps) {
      differing->push_back(r.path + ": fps " + std::to_string(m.fps) +
                           ", catalog " + std::to_string(r.fps) + " (" +
                           e->reason + ")");
    }
  }
}

TEST(CatalogWalkTest, EveryMotionFileLoadsOrFailsClearly) {
  MOTIONDB_REQUIRE_DATA();
  const auto start = std::chrono::steady_clock::now();
  std::vector<Row> rows;
  ASSERT_NO_FATAL_FAILURE(ReadCatalogRows(&rows));
  ASSERT_GT(rows.size(), 150u);

  std::map<std::string, const Exception*> exceptions;
  for (const Exception& e : kExceptions) exceptions[e.path] = &e;

  int loaded = 0;
  std::vector<std::string> failed, differing;
  for (const Row& r : rows) {
    SCOPED_TRACE(r.path);
    const std::string path = testing_util::DataPath(r.path);
    Motion m;
    const Status s = ReadMotionFile(path, ReadOptions(), &m);
    auto it = exceptions.find(r.path);
    const Exception* e = it == exceptions.end() ? nullptr : it->second;
    if (it != exceptions.end()) exceptions.erase(it);
    if (!s.ok()) {
      CheckFailure(r, e, path, s, &failed);
      continue;
    }
    ++loaded;
    if (e != nullptr && e->expect == Expect::kFails) {
      ADD_FAILURE() << "expected to fail (" << e->reason << ") but loaded";
    }
    EXPECT_GT(m.frames(), 0);
    EXPECT_GT(m.points(), 0);
    EXPECT_TRUE(m.fps > 0 && std::isfinite(m.fps));
    EXPECT_EQ(static_cast<int>(m.point_parts.size()), m.points());
    // Every sample is a finite number or NaN (missing), never infinite.
    EXPECT_FALSE(m.positions.array().isInf().any());
    EXPECT_TRUE(m.positions.array().isFinite().any()) << "no valid sample";
    if (std::getenv("CATALOG_WALK_EXTENTS") != nullptr) PrintExtent(r, m);
    CheckAgainstCatalog(r, e, m, &differing);
  }
  for (const auto& [path, e] : exceptions) {
    ADD_FAILURE() << "exception for a file not in the catalog: " << path;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf(
      "catalog walk: %zu motion files, %d loaded, %zu failed (%.1f s)\n",
      rows.size(), loaded, failed.size(), seconds);
  for (const std::string& f : failed) std::printf("  FAILED %s\n", f.c_str());
  for (const std::string& d : differing)
    std::printf("  DIFFERS %s\n", d.c_str());
  // Sanitizer builds (scripts/sanitize.sh) run several times slower.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  EXPECT_LT(seconds, 120.0);
#else
  EXPECT_LT(seconds, 30.0);
#endif
}

}  // namespace
}  // namespace motiondb
