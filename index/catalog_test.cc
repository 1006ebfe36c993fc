// Catalog tests: exact round trips, uniqueness, atomicity, reopen,
// corruption and schema versions.
#include "index/catalog.h"

#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/features.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

// Doubles that a text or REAL round trip would get wrong.
double Awkward(int i) {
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

StoredMotion MakeMotion(const std::string& name, const std::string& hash,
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
    seg.frequencies_hz = {0.5 + s, 1.0 / 3.0};
    seg.basis.kind = static_cast<BasisKind>(s % 4);
    seg.basis.oscillators = 2;
    seg.basis.per_axis = 10 + s;
    seg.basis.sharpness = 1.0 / 7.0;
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
  return m;
}

void ExpectSameMotion(const StoredMotion& a, const StoredMotion& b) {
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
  EXPECT_EQ(a.fit_settings_json, b.fit_settings_json);
  EXPECT_EQ(a.created_unix, b.created_unix);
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

std::unique_ptr<Catalog> OpenOrDie(const std::string& path) {
  std::unique_ptr<Catalog> c;
  Status st = Catalog::Open(path, &c);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return c;
}

// Runs SQL on the file directly, behind the Catalog's back.
void RawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

TEST(CatalogTest, PutGetRoundTripIsExact) {
  auto c = OpenOrDie(":memory:");
  ASSERT_NE(c, nullptr);
  StoredMotion m = MakeMotion("131_01", "hash-a", 3, 1);
  ASSERT_TRUE(c->PutMotion(&m).ok());
  EXPECT_GT(m.id, 0);

  StoredMotion got;
  Status st = c->GetMotion("131_01", &got);
  ASSERT_TRUE(st.ok()) << st.ToString();
  ExpectSameMotion(m, got);

  StoredMotion by_id;
  ASSERT_TRUE(c->GetMotionById(m.id, &by_id).ok());
  ExpectSameMotion(m, by_id);

  EXPECT_EQ(c->GetMotion("nope", &got).code(), Status::Code::kNotFound);
  EXPECT_EQ(c->GetMotionById(m.id + 100, &got).code(), Status::Code::kNotFound);

  std::string name;
  ASSERT_TRUE(c->FindByHash("hash-a", &name).ok());
  EXPECT_EQ(name, "131_01");
  EXPECT_EQ(c->FindByHash("hash-b", &name).code(), Status::Code::kNotFound);
}

TEST(CatalogTest, NaNScalarsSurvive) {
  auto c = OpenOrDie(":memory:");
  StoredMotion m = MakeMotion("nan", "", 1, 2);
  m.model.relative_error = std::numeric_limits<double>::quiet_NaN();
  m.model.segments[0].rmse_mm = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(c->PutMotion(&m).ok());
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("nan", &got).ok());
  EXPECT_TRUE(std::isnan(got.model.relative_error));
  EXPECT_TRUE(std::isnan(got.model.segments[0].rmse_mm));
}

TEST(CatalogTest, ListAndDeleteCascades) {
  auto c = OpenOrDie(":memory:");
  StoredMotion a = MakeMotion("b_motion", "h1", 2, 1);
  StoredMotion b = MakeMotion("a_motion", "h2", 3, 2);
  ASSERT_TRUE(c->PutMotion(&a).ok());
  ASSERT_TRUE(c->PutMotion(&b).ok());

  std::vector<MotionSummary> list;
  ASSERT_TRUE(c->ListMotions(&list).ok());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].name, "a_motion");  // by name
  EXPECT_EQ(list[0].id, b.id);
  EXPECT_EQ(list[0].segments, 3);
  EXPECT_EQ(list[0].points, b.model.points);
  EXPECT_EQ(list[0].frames, b.frames);
  EXPECT_EQ(list[0].label, "walk");
  EXPECT_EQ(list[0].source_file, "a_motion.bvh");
  EXPECT_EQ(list[0].fps, 120.0);
  EXPECT_EQ(list[0].mpjpe_mm, b.model.mpjpe_mm);
  EXPECT_EQ(list[0].created_unix, b.created_unix);
  EXPECT_EQ(list[1].segments, 2);

  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.motions, 2);
  EXPECT_EQ(stats.segments, 5);
  EXPECT_EQ(stats.integrity, "ok");
  EXPECT_EQ(stats.schema_version, 3);
  EXPECT_GT(stats.db_bytes, 0);

  int64_t id = 0;
  ASSERT_TRUE(c->DeleteMotion("a_motion", &id).ok());
  EXPECT_EQ(id, b.id);
  Status st = c->DeleteMotion("a_motion", &id);
  EXPECT_EQ(st.code(), Status::Code::kNotFound);
  EXPECT_NE(st.message().find("a_motion"), std::string::npos);
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.motions, 1);
  EXPECT_EQ(stats.segments, 2);  // cascade removed the 3 segments
  std::string name;
  EXPECT_EQ(c->FindByHash("h2", &name).code(), Status::Code::kNotFound);

  // The hash and the name are free again.
  StoredMotion again = MakeMotion("a_motion", "h2", 1, 3);
  EXPECT_TRUE(c->PutMotion(&again).ok());
}

TEST(CatalogTest, NameAndHashClashesAreRejectedWholly) {
  auto c = OpenOrDie(":memory:");
  StoredMotion a = MakeMotion("131_01", "same-bytes", 2, 1);
  ASSERT_TRUE(c->PutMotion(&a).ok());

  StoredMotion name_clash = MakeMotion("131_01", "other-bytes", 2, 2);
  Status st = c->PutMotion(&name_clash);
  EXPECT_EQ(st.code(), Status::Code::kAlreadyExists);
  EXPECT_EQ(st.message(), "motion '131_01' already exists");

  StoredMotion hash_clash = MakeMotion("x", "same-bytes", 2, 3);
  st = c->PutMotion(&hash_clash);
  EXPECT_EQ(st.code(), Status::Code::kAlreadyExists);
  EXPECT_EQ(st.message(), "content already stored as motion '131_01'");

  // Empty hashes never clash.
  StoredMotion e1 = MakeMotion("e1", "", 1, 4), e2 = MakeMotion("e2", "", 1, 5);
  EXPECT_TRUE(c->PutMotion(&e1).ok());
  EXPECT_TRUE(c->PutMotion(&e2).ok());

  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.motions, 3);
  EXPECT_EQ(stats.segments, 4);
}

TEST(CatalogTest, RejectsInconsistentMotions) {
  auto c = OpenOrDie(":memory:");
  StoredMotion m = MakeMotion("bad", "", 2, 1);
  m.segment_features.pop_back();
  EXPECT_EQ(c->PutMotion(&m).code(), Status::Code::kInvalidArgument);
  m = MakeMotion("bad", "", 2, 1);
  m.segment_features[1].resize(17);
  Status st = c->PutMotion(&m);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("17 features, expected 18"), std::string::npos);
  m = MakeMotion("bad", "", 2, 1);
  m.model.fps = 60;
  EXPECT_EQ(c->PutMotion(&m).code(), Status::Code::kInvalidArgument);
  m = MakeMotion("", "", 1, 1);
  EXPECT_EQ(c->PutMotion(&m).code(), Status::Code::kInvalidArgument);
  // fps/frames given only on one side are filled in on the other.
  m = MakeMotion("half", "", 1, 1);
  m.fps = 0;
  m.model.frames = 0;
  ASSERT_TRUE(c->PutMotion(&m).ok());
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("half", &got).ok());
  EXPECT_EQ(got.fps, 120.0);
  EXPECT_EQ(got.model.frames, m.frames);
}

TEST(CatalogTest, FailedPutLeavesNothingBehind) {
  const std::string dir = testing_util::MakeTempDir("catalog-atomic");
  const std::string path = dir + "/motions.db";
  { auto c = OpenOrDie(path); }
  // Fail the insert of the second segment, inside PutMotion's transaction.
  RawExec(path,
          "CREATE TRIGGER fail_second BEFORE INSERT ON segments "
          "WHEN NEW.idx = 1 BEGIN SELECT RAISE(ABORT, 'injected failure'); END;");
  auto c = OpenOrDie(path);
  StoredMotion m = MakeMotion("half_written", "hh", 3, 1);
  Status st = c->PutMotion(&m);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("injected failure"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("half_written"), std::string::npos) << st.message();
  StoredMotion got;
  EXPECT_EQ(c->GetMotion("half_written", &got).code(), Status::Code::kNotFound);
  std::string name;
  EXPECT_EQ(c->FindByHash("hh", &name).code(), Status::Code::kNotFound);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.motions, 0);
  EXPECT_EQ(stats.segments, 0);
  // One segment avoids the trigger: the catalog still works.
  StoredMotion ok = MakeMotion("one_segment", "hh", 1, 2);
  EXPECT_TRUE(c->PutMotion(&ok).ok());
}

TEST(CatalogTest, ReopenFindsEverything) {
  const std::string dir = testing_util::MakeTempDir("catalog-reopen");
  const std::string path = dir + "/motions.db";
  std::vector<StoredMotion> stored;
  {
    auto c = OpenOrDie(path);
    ASSERT_NE(c, nullptr);
    for (int i = 0; i < 5; ++i) {
      stored.push_back(MakeMotion("m" + std::to_string(i),
                                  "hash" + std::to_string(i), 1 + i % 3, i));
      ASSERT_TRUE(c->PutMotion(&stored.back()).ok());
    }
    int64_t id = 0;
    ASSERT_TRUE(c->DeleteMotion("m2", &id).ok());
    stored.erase(stored.begin() + 2);
  }
  auto c = OpenOrDie(path);
  ASSERT_NE(c, nullptr);
  for (const StoredMotion& m : stored) {
    StoredMotion got;
    ASSERT_TRUE(c->GetMotion(m.name, &got).ok()) << m.name;
    ExpectSameMotion(m, got);
  }
  std::vector<MotionSummary> list;
  ASSERT_TRUE(c->ListMotions(&list).ok());
  EXPECT_EQ(list.size(), 4u);

  // Features come back in (motion id, segment) order, bit for bit.
  std::vector<std::pair<int64_t, int>> keys;
  ASSERT_TRUE(c->ForEachSegmentFeatures([&](int64_t id, int seg,
                                            const std::vector<float>& f) {
                 keys.emplace_back(id, seg);
                 for (const StoredMotion& m : stored) {
                   if (m.id != id) continue;
                   EXPECT_EQ(std::memcmp(f.data(), m.segment_features[seg].data(),
                                         sizeof(float) * f.size()),
                             0);
                 }
               }).ok());
  size_t expected_segments = 0;
  for (const StoredMotion& m : stored) expected_segments += m.model.segments.size();
  EXPECT_EQ(keys.size(), expected_segments);
  EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));

  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.integrity, "ok");
  EXPECT_EQ(stats.schema_version, 3);
  EXPECT_EQ(stats.motions, 4);
  EXPECT_GT(stats.db_bytes, 4096);
}

TEST(CatalogTest, MigratesVersionOneDatabase) {
  // A version-1 file: the current schema minus what version 2 added.
  const std::string dir = testing_util::MakeTempDir("catalog-v1");
  const std::string path = dir + "/motions.db";
  StoredMotion m = MakeMotion("old", "h-old", 3, 5);
  {
    auto c = OpenOrDie(path);
    ASSERT_TRUE(c->PutMotion(&m).ok());
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(db,
                           "ALTER TABLE segments DROP COLUMN origin;"
                           "ALTER TABLE motions DROP COLUMN blend_frames;"
                           "ALTER TABLE segments DROP COLUMN features_version;"
                           "PRAGMA user_version = 1;",
                           nullptr, nullptr, &err),
              SQLITE_OK)
        << (err ? err : "");
    sqlite3_close(db);
  }
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.schema_version, 3);
  EXPECT_EQ(stats.integrity, "ok");
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("old", &got).ok());
  // Version-1 rows: each network's origin is its start, no blending.
  EXPECT_EQ(got.model.blend_frames, 0);
  ASSERT_EQ(got.model.segments.size(), 3u);
  for (const SegmentModel& s : got.model.segments) EXPECT_EQ(s.origin, s.start);
  const Eigen::MatrixXd& w = got.model.segments[1].weights;
  ASSERT_EQ(w.size(), m.model.segments[1].weights.size());
  EXPECT_EQ(std::memcmp(w.data(), m.model.segments[1].weights.data(),
                        sizeof(double) * w.size()),
            0);
}

TEST(CatalogTest, MigratesVersionTwoDatabaseAndMarksItsFeaturesStale) {
  // A version-2 file: the current schema minus features_version.
  const std::string dir = testing_util::MakeTempDir("catalog-v2");
  const std::string path = dir + "/motions.db";
  StoredMotion a = MakeMotion("old_a", "h-a", 2, 5);
  StoredMotion b = MakeMotion("old_b", "h-b", 1, 5);
  {
    auto c = OpenOrDie(path);
    ASSERT_TRUE(c->PutMotion(&a).ok());
    ASSERT_TRUE(c->PutMotion(&b).ok());
    std::vector<int64_t> stale;
    ASSERT_TRUE(c->ListStaleFeatures(&stale).ok());
    EXPECT_TRUE(stale.empty());  // written with the current layout
  }
  RawExec(path,
          "ALTER TABLE segments DROP COLUMN features_version;"
          "PRAGMA user_version = 2;");
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.schema_version, 3);
  EXPECT_EQ(stats.integrity, "ok");
  std::vector<int64_t> stale;
  ASSERT_TRUE(c->ListStaleFeatures(&stale).ok());
  EXPECT_EQ(stale, (std::vector<int64_t>{a.id, b.id}));

  // Replacing needs one vector per segment, of kFeatureDims values.
  std::vector<std::vector<float>> f(2, std::vector<float>(kFeatureDims, 0.5f));
  EXPECT_EQ(c->ReplaceSegmentFeatures(a.id, {f[0]}).code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(c->ReplaceSegmentFeatures(a.id, {f[0], {1.0f}}).code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(c->ReplaceSegmentFeatures(999, f).code(), Status::Code::kNotFound);
  f[1][3] = 7.0f;
  ASSERT_TRUE(c->ReplaceSegmentFeatures(a.id, f).ok());
  ASSERT_TRUE(c->ListStaleFeatures(&stale).ok());
  EXPECT_EQ(stale, (std::vector<int64_t>{b.id}));
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("old_a", &got).ok());
  ASSERT_EQ(got.segment_features.size(), 2u);
  EXPECT_EQ(got.segment_features[1], f[1]);
  // The untouched motion keeps its bytes.
  ASSERT_TRUE(c->GetMotion("old_b", &got).ok());
  EXPECT_EQ(got.segment_features, b.segment_features);
}

TEST(CatalogTest, WrongSizedBlobIsCorruption) {
  const std::string dir = testing_util::MakeTempDir("catalog-corrupt");
  const std::string path = dir + "/motions.db";
  {
    auto c = OpenOrDie(path);
    StoredMotion m = MakeMotion("victim", "v", 2, 1);
    ASSERT_TRUE(c->PutMotion(&m).ok());
  }
  RawExec(path, "UPDATE segments SET weights = x'0100000001000000ff' WHERE idx = 1");
  {
    auto c = OpenOrDie(path);
    StoredMotion got;
    Status st = c->GetMotion("victim", &got);
    EXPECT_EQ(st.code(), Status::Code::kCorruption);
    EXPECT_NE(st.message().find("victim"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("weights"), std::string::npos) << st.message();
  }
  RawExec(path, "UPDATE segments SET features = x'00000000' WHERE idx = 0");
  {
    auto c = OpenOrDie(path);
    Status st = c->ForEachSegmentFeatures(
        [](int64_t, int, const std::vector<float>&) {});
    EXPECT_EQ(st.code(), Status::Code::kCorruption);
    EXPECT_NE(st.message().find("features"), std::string::npos) << st.message();
  }
  RawExec(path, "UPDATE motions SET point_names = '[\"unterminated' ");
  {
    auto c = OpenOrDie(path);
    StoredMotion got;
    EXPECT_EQ(c->GetMotion("victim", &got).code(), Status::Code::kCorruption);
  }
}

// Stats reads a file database on a connection of its own: it sees commits
// of the open catalog (still in the WAL) and reports what integrity_check
// finds, here an index whose entries no longer match its declaration.
TEST(CatalogTest, StatsOnItsOwnConnectionSeesCommitsAndCorruption) {
  const std::string dir = testing_util::MakeTempDir("catalog-stats");
  const std::string path = dir + "/motions.db";
  {
    auto c = OpenOrDie(path);
    StoredMotion a = MakeMotion("first", "f", 2, 1);
    ASSERT_TRUE(c->PutMotion(&a).ok());
    CatalogStats stats;
    ASSERT_TRUE(c->Stats(&stats).ok());
    EXPECT_EQ(stats.motions, 1);
    EXPECT_EQ(stats.segments, 2);
    EXPECT_EQ(stats.integrity, "ok");
    EXPECT_EQ(stats.schema_version, 3);
    StoredMotion b = MakeMotion("second", "s", 3, 2);
    ASSERT_TRUE(c->PutMotion(&b).ok());
    ASSERT_TRUE(c->Stats(&stats).ok());
    EXPECT_EQ(stats.motions, 2);
    EXPECT_EQ(stats.segments, 5);
    EXPECT_EQ(stats.integrity, "ok");
  }
  // An index built over one column, then declared over another.
  RawExec(path, "CREATE INDEX planted ON motions(label)");
  RawExec(path,
          "PRAGMA writable_schema = ON;"
          "UPDATE sqlite_master SET sql = 'CREATE INDEX planted ON "
          "motions(source_file)' WHERE name = 'planted';");
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_NE(stats.integrity, "ok");
  EXPECT_NE(stats.integrity.find("planted"), std::string::npos) << stats.integrity;
  EXPECT_EQ(stats.motions, 2);
}

TEST(CatalogTest, OpenRejectsGarbageAndNewerSchemas) {
  const std::string dir = testing_util::MakeTempDir("catalog-open");
  const std::string garbage = dir + "/garbage.db";
  {
    std::ofstream out(garbage, std::ios::binary);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(i * 7));
  }
  std::unique_ptr<Catalog> c;
  Status st = Catalog::Open(garbage, &c);
  EXPECT_EQ(st.code(), Status::Code::kCorruption) << st.ToString();
  EXPECT_NE(st.message().find(garbage), std::string::npos) << st.message();

  const std::string newer = dir + "/newer.db";
  { auto ok = OpenOrDie(newer); }
  RawExec(newer, "PRAGMA user_version = 99");
  st = Catalog::Open(newer, &c);
  EXPECT_EQ(st.code(), Status::Code::kUnimplemented) << st.ToString();
  EXPECT_NE(st.message().find("99"), std::string::npos);

  st = Catalog::Open(dir + "/no/such/dir/x.db", &c);
  EXPECT_EQ(st.code(), Status::Code::kIOError) << st.ToString();
}

TEST(CatalogTest, ConcurrentCallsAreSerialised) {
  const std::string dir = testing_util::MakeTempDir("catalog-threads");
  auto c = OpenOrDie(dir + "/motions.db");
  std::vector<std::thread> threads;
  std::vector<int> failures(4, 0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 10; ++i) {
        const std::string name = "t" + std::to_string(t) + "_" + std::to_string(i);
        StoredMotion m = MakeMotion(name, name, 1, t * 100 + i);
        m.model.segments[0].weights.setOnes(5, 6);  // keep it quick
        if (!c->PutMotion(&m).ok()) ++failures[t];
        StoredMotion got;
        if (!c->GetMotion(name, &got).ok()) ++failures[t];
        std::vector<MotionSummary> list;
        if (!c->ListMotions(&list).ok()) ++failures[t];
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(failures[t], 0);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.motions, 40);
  EXPECT_EQ(stats.integrity, "ok");
}

}  // namespace
}  // namespace motiondb
