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

#include "core/features/features.h"
#include "core/io/content_hash.h"
#include "index/catalog_rows.h"
#include "index/catalog_test_util.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using catalog_test::ExpectSameMotion;
using catalog_test::MakeMotion;
using catalog_test::OpenOrDie;
using catalog_test::RawExec;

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
  EXPECT_EQ(stats.schema_version, 7);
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

// A list row has the stored motion's format, hash (the legacy one when
// that is all it has) and first segment's network, read in the page's one
// query.
TEST(CatalogTest, ListRowsCarryFormatHashAndNetwork) {
  auto c = OpenOrDie(":memory:");
  StoredMotion a = MakeMotion("a", "sha-a", 2, 1);
  StoredMotion b = MakeMotion("b", "", 1, 2);
  b.source_format = "c3d";
  b.legacy_hash = "fnv-b";
  b.model.segments[0].basis.kind = BasisKind::kPolynomial;
  b.model.segments[0].basis.oscillators = 3;
  b.model.segments[0].basis.centers = CenterKind::kPendulum;
  b.model.segments[0].basis.center_p0 = 0.25;
  ASSERT_TRUE(c->PutMotion(&a).ok());
  ASSERT_TRUE(c->PutMotion(&b).ok());
  std::vector<MotionSummary> list;
  ASSERT_TRUE(c->ListMotions(&list).ok());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].content_hash, "sha-a");
  EXPECT_EQ(list[1].content_hash, "fnv-b");
  for (const MotionSummary& row : list) {
    SCOPED_TRACE(row.name);
    StoredMotion stored;
    ASSERT_TRUE(c->GetMotion(row.name, &stored).ok());
    EXPECT_EQ(row.source_format, stored.source_format);
    const BasisSpec& want = stored.model.segments.front().basis;
    EXPECT_EQ(row.basis.kind, want.kind);
    EXPECT_EQ(row.basis.oscillators, want.oscillators);
    EXPECT_EQ(row.basis.per_axis, want.per_axis);
    EXPECT_EQ(row.basis.sharpness, want.sharpness);
    EXPECT_EQ(row.basis.centers, want.centers);
    EXPECT_EQ(row.basis.center_p0, want.center_p0);
    EXPECT_EQ(row.basis.satellites(), want.satellites());
  }
  EXPECT_EQ(list[1].source_format, "c3d");
  EXPECT_EQ(list[1].basis.oscillators, 3);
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

// Point parents: empty or one per point, each -1 or another point.
TEST(CatalogTest, RejectsParentsThatAreNoHierarchy) {
  auto c = OpenOrDie(":memory:");
  StoredMotion m = MakeMotion("rig", "", 1, 1);
  m.point_parents.pop_back();
  Status st = c->PutMotion(&m);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("10 point parents for 11 point names"), std::string::npos);
  for (int bad : {-2, 11, 3}) {
    m = MakeMotion("rig", "", 1, 1);
    m.point_parents[3] = bad;
    st = c->PutMotion(&m);
    EXPECT_EQ(st.code(), Status::Code::kInvalidArgument) << bad;
    EXPECT_NE(st.message().find("point 3 has parent " + std::to_string(bad)),
              std::string::npos);
  }
  m = MakeMotion("markers", "", 1, 1);
  m.point_parents.clear();
  ASSERT_TRUE(c->PutMotion(&m).ok());
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("markers", &got).ok());
  EXPECT_TRUE(got.point_parents.empty());
}

TEST(CatalogTest, MigratesVersionSixDatabaseWithoutParents) {
  const std::string dir = testing_util::MakeTempDir("catalog-v6");
  const std::string path = dir + "/motions.db";
  StoredMotion m = MakeMotion("old", "h-old", 2, 9);
  {
    auto c = OpenOrDie(path);
    ASSERT_TRUE(c->PutMotion(&m).ok());
  }
  RawExec(path, catalog_test::kBackToVersion6);
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.schema_version, 7);
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("old", &got).ok());
  m.point_parents.clear();
  got.id = m.id;
  catalog_test::ExpectSameMotion(m, got);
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

  // Index entries come back in motion id order, every vector bit for bit.
  std::vector<int64_t> ids;
  ASSERT_TRUE(c->ForEachMotionIndex([&](const MotionIndexEntry& e) {
                 ids.push_back(e.id);
                 for (const StoredMotion& m : stored) {
                   if (m.id != e.id) continue;
                   EXPECT_EQ(e.name, m.name);
                   ASSERT_EQ(e.segment_features.size(), m.segment_features.size());
                   for (size_t s = 0; s < m.segment_features.size(); ++s) {
                     EXPECT_EQ(std::memcmp(e.segment_features[s].data(),
                                           m.segment_features[s].data(),
                                           sizeof(float) * kFeatureDims),
                               0);
                     EXPECT_EQ(e.segment_starts[s], m.model.segments[s].start);
                   }
                   EXPECT_EQ(e.whole_features, m.whole_features);
                   EXPECT_EQ(e.window_features, m.window_features);
                 }
               }).ok());
  EXPECT_EQ(ids.size(), stored.size());
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));

  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.integrity, "ok");
  EXPECT_EQ(stats.schema_version, 7);
  EXPECT_EQ(stats.motions, 4);
  EXPECT_GT(stats.db_bytes, 4096);
}

// The query plan of `sql` on the file at `path`, one detail per line.
std::string QueryPlan(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  const std::string explain = "EXPLAIN QUERY PLAN " + sql;
  EXPECT_EQ(sqlite3_prepare_v2(db, explain.c_str(), -1, &st, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  std::string plan;
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW)
    plan += reinterpret_cast<const char*>(sqlite3_column_text(st, 3)) + std::string("\n");
  sqlite3_finalize(st);
  sqlite3_close(db);
  return plan;
}

// What Open reads of every segment comes from segments_index_rows, not
// from the rows (whose weights it would have to page through), and a file
// without that index (an older build's) gets it at Open.
TEST(CatalogTest, OpenReadsSegmentsFromTheirIndex) {
  const std::string path = testing_util::MakeTempDir("catalog-read-index") + "/m.db";
  StoredMotion m = MakeMotion("m", "h", 3, 1);
  ASSERT_TRUE(OpenOrDie(path)->PutMotion(&m).ok());
  RawExec(path, "DROP INDEX segments_index_rows;");
  EXPECT_EQ(QueryPlan(path, kIndexRowsSql).find("segments_index_rows"), std::string::npos);
  auto c = OpenOrDie(path);
  for (const char* sql : {kIndexRowsSql, kStaleFeaturesSql}) {
    const std::string plan = QueryPlan(path, sql);
    EXPECT_NE(plan.find("SCAN segments USING COVERING INDEX segments_index_rows"),
              std::string::npos) << sql << "\n" << plan;
  }
  std::vector<MotionIndexEntry> entries;
  ASSERT_TRUE(c->ReadMotionIndex(&entries).ok());
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].segment_features, m.segment_features);
  std::vector<int64_t> stale;
  ASSERT_TRUE(c->ListStaleFeatures(&stale).ok());
  EXPECT_TRUE(stale.empty());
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
    ASSERT_EQ(sqlite3_exec(db, catalog_test::kBackToVersion3, nullptr, nullptr, &err),
              SQLITE_OK)
        << (err ? err : "");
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
  EXPECT_EQ(stats.schema_version, 7);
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
  RawExec(path, catalog_test::kBackToVersion3);
  RawExec(path,
          "ALTER TABLE segments DROP COLUMN features_version;"
          "PRAGMA user_version = 2;");
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.schema_version, 7);
  EXPECT_EQ(stats.integrity, "ok");
  std::vector<int64_t> stale;
  ASSERT_TRUE(c->ListStaleFeatures(&stale).ok());
  EXPECT_EQ(stale, (std::vector<int64_t>{a.id, b.id}));
  // Motions from before version 4 have no windows or whole features yet.
  StoredMotion before;
  ASSERT_TRUE(c->GetMotion("old_a", &before).ok());
  EXPECT_FALSE(before.segment_features_current);
  EXPECT_TRUE(before.whole_features.empty());
  EXPECT_FALSE(before.has_source);
  EXPECT_EQ(before.segmentation, "");

  // Replacing needs one vector per segment, of kFeatureDims values.
  std::vector<std::vector<float>> f(2, std::vector<float>(kFeatureDims, 0.5f));
  EXPECT_EQ(c->ReplaceFeatures(a.id, {f[0]}, a.whole_features, a.window_features).code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(c->ReplaceFeatures(a.id, {f[0], {1.0f}}, a.whole_features, a.window_features)
                .code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(c->ReplaceFeatures(999, f, a.whole_features, a.window_features).code(),
            Status::Code::kNotFound);
  f[1][3] = 7.0f;
  ASSERT_TRUE(c->ReplaceFeatures(a.id, f, a.whole_features, a.window_features).ok());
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

TEST(CatalogTest, MigratesVersionFourDatabaseKeepingLegacyHashes) {
  // A version-4 file: its content hashes are FNV-1a 64 (16 hex digits).
  const std::string dir = testing_util::MakeTempDir("catalog-v4");
  const std::string path = dir + "/motions.db";
  const std::string file = "bytes of an old upload";
  const std::string fnv = LegacyContentHash(file);
  const std::string sha = ContentHash(file);
  {
    auto c = OpenOrDie(path);
    StoredMotion old = MakeMotion("old", fnv, 1, 5);
    StoredMotion unhashed = MakeMotion("unhashed", "", 1, 5);
    ASSERT_TRUE(c->PutMotion(&old).ok());
    ASSERT_TRUE(c->PutMotion(&unhashed).ok());
  }
  RawExec(path, catalog_test::kBackToVersion4);
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.schema_version, 7);
  EXPECT_EQ(stats.integrity, "ok");
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("old", &got).ok());
  EXPECT_EQ(got.content_hash, "");
  EXPECT_EQ(got.legacy_hash, fnv);
  ASSERT_TRUE(c->GetMotion("unhashed", &got).ok());
  EXPECT_EQ(got.legacy_hash, "");

  // The old hash is still found; the new one only once the row adopts it.
  std::string name;
  ASSERT_TRUE(c->FindByHash(fnv, &name).ok());
  EXPECT_EQ(name, "old");
  EXPECT_EQ(c->FindByHash(sha, &name).code(), Status::Code::kNotFound);
  // Neither kind may be stored twice.
  StoredMotion clash = MakeMotion("clash", fnv, 1, 5);
  EXPECT_EQ(c->PutMotion(&clash).code(), Status::Code::kAlreadyExists);
  ASSERT_TRUE(c->AdoptContentHash(fnv, sha).ok());
  name.clear();
  ASSERT_TRUE(c->FindByHash(sha, &name).ok());
  EXPECT_EQ(name, "old");
  name.clear();
  ASSERT_TRUE(c->FindByHash(fnv, &name).ok());
  EXPECT_EQ(name, "old");
  ASSERT_TRUE(c->GetMotion("old", &got).ok());
  EXPECT_EQ(got.content_hash, sha);
  EXPECT_EQ(got.legacy_hash, fnv);
  // Adopting again, or for an unknown legacy hash, changes nothing.
  ASSERT_TRUE(c->AdoptContentHash(fnv, ContentHash("other")).ok());
  ASSERT_TRUE(c->AdoptContentHash(LegacyContentHash("other"), ContentHash("other")).ok());
  ASSERT_TRUE(c->GetMotion("old", &got).ok());
  EXPECT_EQ(got.content_hash, sha);
  EXPECT_EQ(c->FindByHash(ContentHash("other"), &name).code(), Status::Code::kNotFound);

  // New rows are stored and found under their SHA-256.
  const std::string new_sha = ContentHash("bytes of a new upload");
  StoredMotion fresh = MakeMotion("fresh", new_sha, 1, 5);
  ASSERT_TRUE(c->PutMotion(&fresh).ok());
  ASSERT_TRUE(c->FindByHash(new_sha, &name).ok());
  EXPECT_EQ(name, "fresh");
  c.reset();
  // Reopening migrates nothing again.
  auto again = OpenOrDie(path);
  ASSERT_TRUE(again->FindByHash(fnv, &name).ok());
  EXPECT_EQ(name, "old");
  ASSERT_TRUE(again->FindByHash(new_sha, &name).ok());
  EXPECT_EQ(name, "fresh");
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
    Status st = c->ForEachMotionIndex([](const MotionIndexEntry&) {});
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
    EXPECT_EQ(stats.schema_version, 7);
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
