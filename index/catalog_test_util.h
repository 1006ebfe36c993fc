// Motions with awkward values for the catalog's tests, and helpers.
#ifndef MOTIONDB_INDEX_CATALOG_TEST_UTIL_H_
#define MOTIONDB_INDEX_CATALOG_TEST_UTIL_H_

#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/features/features.h"
#include "core/features/window_features.h"
#include "index/catalog.h"

namespace motiondb {
namespace catalog_test {

inline bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

// Doubles that a text or REAL round trip would get wrong.
inline double Awkward(int i) {
  switch (i % 7) {
    case 0: return -0.0;
    case 1: return std::numeric_limits<double>::denorm_min();
    case 2: return 0.1 + 0.2;
    case 3: return -std::numeric_limits<double>::max();
    case 4: return std::numeric_limits<double>::infinity();
    case 5: return std::nextafter(1.0, 2.0);
    default: return std::numeric_limits<double>::quiet_NaN();
  }
}

inline StoredMotion MakeMotion(const std::string& name, const std::string& hash,
                        int segments, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 100.0);
  StoredMotion m;
  m.name = name;
  m.label = "walk";
  m.source_file = name + ".bvh";
  m.source_format = "bvh";
  m.content_hash = hash;
  m.fps = 120.0;
  m.frames = 50 * segments;
  m.point_names = {"Hips", "a\"b", "c\\d", "new\nline", "tab\there",
                   std::string("nul\0byte", 8), "\xc3\xbcnic\xc3\xb6" "de",
                   "\x01\x1f" "ctrl\x7f", "\xff\xfe not utf8", "[],{}:", ""};
  m.point_parts = {1, 0, 2, 3, 4, 5, -1, 0, 1, 2, 3};
  m.point_parents = {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, -1};
  m.fit_settings_json = "{\"oscillators\": 2, \"satellites\": 100}";
  m.created_unix = 1700000000 + seed;
  m.model.fps = 120.0;
  m.model.frames = m.frames;
  m.model.points = static_cast<int>(m.point_names.size());
  m.model.relative_error = 0.0123456789;
  m.model.mpjpe_mm = 12.5 + seed;
  m.model.fit_seconds = 3.25;
  m.model.blend_frames = segments > 1 ? 7 : 0;
  for (int s = 0; s < segments; ++s) {
    SegmentModel seg;
    seg.start = 50 * s;
    seg.end = 50 * (s + 1);
    // A new vector moved in, not assign(): GCC 12 at -O3 warns
    // (-Wnonnull, a false positive) on assigning a list to an empty vector.
    seg.frequencies_hz = std::vector<double>{0.5 + s, 1.0 / 3.0};
    seg.basis.kind = static_cast<BasisKind>(s % 4);
    seg.basis.oscillators = 2;
    seg.basis.per_axis = 10 + s;
    seg.basis.sharpness = 1.0 / 7.0;
    if (s % 2 == 1) {
      seg.basis.centers = CenterKind::kPendulum;
      seg.basis.center_p0 = 0.1 + 0.2;
    }
    seg.weights.resize(101, 3 * m.model.points);
    for (Eigen::Index i = 0; i < seg.weights.size(); ++i) {
      seg.weights.data()[i] = i % 13 == 0 ? Awkward(static_cast<int>(i / 13)) : n(rng);
    }
    seg.relative_error = 0.01 * (s + 1);
    seg.rmse_mm = 3.0 + s;
    seg.mpjpe_mm = 4.0 / 3.0 + s;
    seg.origin = std::max(0, seg.start - 7);
    m.model.segments.push_back(seg);
    std::vector<float> f(kFeatureDims);
    for (int d = 0; d < kFeatureDims; ++d) f[d] = static_cast<float>(n(rng));
    f[0] = -0.0f;
    m.segment_features.push_back(f);
  }
  m.segmentation = segments > 1 ? "cuts" : "none";
  m.whole_features.resize(kFeatureDims);
  for (float& v : m.whole_features) v = static_cast<float>(n(rng));
  for (int s = 0; s < kWindowScales; ++s) {
    m.window_features[s].resize(WindowSpans(m.frames, m.fps, s).size() * kFeatureDims);
    for (float& v : m.window_features[s]) v = static_cast<float>(n(rng));
  }
  return m;
}

inline void ExpectSameMotion(const StoredMotion& a, const StoredMotion& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.source_file, b.source_file);
  EXPECT_EQ(a.source_format, b.source_format);
  EXPECT_EQ(a.content_hash, b.content_hash);
  EXPECT_TRUE(SameBits(a.fps, b.fps));
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.point_names, b.point_names);
  EXPECT_EQ(a.point_parts, b.point_parts);
  EXPECT_EQ(a.point_parents, b.point_parents);
  EXPECT_EQ(a.fit_settings_json, b.fit_settings_json);
  EXPECT_EQ(a.created_unix, b.created_unix);
  EXPECT_EQ(a.segmentation, b.segmentation);
  EXPECT_EQ(a.whole_features, b.whole_features);
  EXPECT_EQ(a.source.size() > 0 || a.has_source, b.has_source);
  EXPECT_TRUE(SameBits(a.model.fps, b.model.fps));
  EXPECT_EQ(a.model.frames, b.model.frames);
  EXPECT_EQ(a.model.points, b.model.points);
  EXPECT_TRUE(SameBits(a.model.relative_error, b.model.relative_error));
  EXPECT_TRUE(SameBits(a.model.mpjpe_mm, b.model.mpjpe_mm));
  EXPECT_TRUE(SameBits(a.model.fit_seconds, b.model.fit_seconds));
  EXPECT_EQ(a.model.blend_frames, b.model.blend_frames);
  ASSERT_EQ(a.model.segments.size(), b.model.segments.size());
  for (size_t s = 0; s < a.model.segments.size(); ++s) {
    const SegmentModel& x = a.model.segments[s];
    const SegmentModel& y = b.model.segments[s];
    EXPECT_EQ(x.start, y.start);
    EXPECT_EQ(x.origin, y.origin);
    EXPECT_EQ(x.end, y.end);
    ASSERT_EQ(x.frequencies_hz.size(), y.frequencies_hz.size());
    for (size_t i = 0; i < x.frequencies_hz.size(); ++i)
      EXPECT_TRUE(SameBits(x.frequencies_hz[i], y.frequencies_hz[i]));
    EXPECT_EQ(x.basis.kind, y.basis.kind);
    EXPECT_EQ(x.basis.oscillators, y.basis.oscillators);
    EXPECT_EQ(x.basis.per_axis, y.basis.per_axis);
    EXPECT_TRUE(SameBits(x.basis.sharpness, y.basis.sharpness));
    EXPECT_EQ(x.basis.centers, y.basis.centers);
    EXPECT_TRUE(SameBits(x.basis.center_p0, y.basis.center_p0));
    ASSERT_EQ(x.weights.rows(), y.weights.rows());
    ASSERT_EQ(x.weights.cols(), y.weights.cols());
    EXPECT_EQ(std::memcmp(x.weights.data(), y.weights.data(),
                          sizeof(double) * x.weights.size()),
              0)
        << "weights of segment " << s << " differ in some bit";
    EXPECT_TRUE(SameBits(x.relative_error, y.relative_error));
    EXPECT_TRUE(SameBits(x.rmse_mm, y.rmse_mm));
    EXPECT_TRUE(SameBits(x.mpjpe_mm, y.mpjpe_mm));
  }
  ASSERT_EQ(a.segment_features.size(), b.segment_features.size());
  for (size_t s = 0; s < a.segment_features.size(); ++s) {
    ASSERT_EQ(a.segment_features[s].size(), b.segment_features[s].size());
    EXPECT_EQ(std::memcmp(a.segment_features[s].data(),
                          b.segment_features[s].data(),
                          sizeof(float) * a.segment_features[s].size()),
              0);
  }
}

inline std::unique_ptr<Catalog> OpenOrDie(const std::string& path) {
  std::unique_ptr<Catalog> c;
  Status st = Catalog::Open(path, &c);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return c;
}

// Runs SQL on the file directly, behind the Catalog's back.
inline void RawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

// SQL that takes a current database back to schema version 6 (before the
// rig's point parents).
#define MOTIONDB_BACK_TO_VERSION_6                                     \
  "ALTER TABLE motions DROP COLUMN point_parents;"
constexpr const char* kBackToVersion6 =
    MOTIONDB_BACK_TO_VERSION_6 "PRAGMA user_version = 6;";

// SQL that takes a current database back to schema version 5 (before the
// segments' center kind and p0). The read index goes too: it names
// columns that older versions lack (any Open makes it again).
#define MOTIONDB_BACK_TO_VERSION_5                                     \
  MOTIONDB_BACK_TO_VERSION_6                                           \
  "DROP INDEX IF EXISTS segments_index_rows;"                          \
  "ALTER TABLE segments DROP COLUMN center_kind;"                      \
  "ALTER TABLE segments DROP COLUMN center_p0;"
constexpr const char* kBackToVersion5 =
    MOTIONDB_BACK_TO_VERSION_5 "PRAGMA user_version = 5;";

// SQL that takes a current database back to schema version 4 (before
// SHA-256 content hashes): legacy hashes return to content_hash.
#define MOTIONDB_BACK_TO_VERSION_4                                     \
  MOTIONDB_BACK_TO_VERSION_5                                           \
  "DROP INDEX motions_legacy_hash;"                                    \
  "UPDATE motions SET content_hash = legacy_hash "                     \
  "WHERE legacy_hash IS NOT NULL;"                                     \
  "ALTER TABLE motions DROP COLUMN legacy_hash;"
constexpr const char* kBackToVersion4 =
    MOTIONDB_BACK_TO_VERSION_4 "PRAGMA user_version = 4;";

// SQL that takes a current database back to schema version 3 (before the
// kept recordings, windows and whole-motion features).
constexpr const char* kBackToVersion3 =
    MOTIONDB_BACK_TO_VERSION_4
    "DROP TABLE windows;"
    "ALTER TABLE motions DROP COLUMN source;"
    "ALTER TABLE motions DROP COLUMN features;"
    "ALTER TABLE motions DROP COLUMN features_version;"
    "ALTER TABLE motions DROP COLUMN segmentation;"
    "PRAGMA user_version = 3;";

}  // namespace catalog_test
}  // namespace motiondb

#endif  // MOTIONDB_INDEX_CATALOG_TEST_UTIL_H_
