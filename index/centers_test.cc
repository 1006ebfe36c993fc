// Nonlinear centers in the catalog: schema version 6 stores them, older
// rows read as harmonic, and a stored nonlinear network reconstructs the
// very positions its fit computed.
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "index/catalog_test_util.h"
#include "index/motion_store.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using catalog_test::MakeMotion;
using catalog_test::OpenOrDie;
using catalog_test::RawExec;

TEST(CentersTest, MigratesVersionFiveDatabaseReadingHarmonicCenters) {
  const std::string dir = testing_util::MakeTempDir("catalog-v5");
  const std::string path = dir + "/motions.db";
  StoredMotion m = MakeMotion("old", "h-old", 3, 11);
  {
    auto c = OpenOrDie(path);
    ASSERT_TRUE(c->PutMotion(&m).ok());
  }
  RawExec(path, catalog_test::kBackToVersion5);
  auto c = OpenOrDie(path);
  CatalogStats stats;
  ASSERT_TRUE(c->Stats(&stats).ok());
  EXPECT_EQ(stats.schema_version, 7);
  EXPECT_EQ(stats.integrity, "ok");
  StoredMotion got;
  ASSERT_TRUE(c->GetMotion("old", &got).ok());
  ASSERT_EQ(got.model.segments.size(), 3u);
  for (const SegmentModel& s : got.model.segments) {
    EXPECT_EQ(s.basis.centers, CenterKind::kHarmonic);
    EXPECT_EQ(s.basis.center_p0, 0.0);
  }
  // Everything else is as stored, but for the parents of version 7.
  m.point_parents.clear();
  for (SegmentModel& s : m.model.segments) {
    s.basis.centers = CenterKind::kHarmonic;
    s.basis.center_p0 = 0.0;
  }
  got.id = m.id;
  catalog_test::ExpectSameMotion(m, got);
}

TEST(CentersTest, NonlinearNetworkReconstructsBitForBitFromTheCatalog) {
  const std::string dir = testing_util::MakeTempDir("centers-store");
  const std::string db = dir + "/motions.db";
  const Motion m = testing_util::SynthMotion("walk", 3.0, 5, "walk");
  IngestOptions io;
  io.fit.satellites = 36;
  io.fit.cuts = {m.frames() / 2};
  io.fit.centers = CenterKind::kPendulum;
  MotionModel direct;
  ASSERT_TRUE(FitMotion(m, io.fit, &direct).ok());
  Eigen::MatrixXd fitted;
  ASSERT_TRUE(ReconstructMotion(direct, &fitted).ok());
  IngestResult r;
  {
    std::unique_ptr<MotionStore> store;
    ASSERT_TRUE(MotionStore::Open(db, &store).ok());
    ASSERT_TRUE(store->Ingest(m, "", io, &r).ok());
  }
  ASSERT_EQ(r.model.segments.size(), 2u);
  for (const SegmentModel& s : r.model.segments) {
    EXPECT_EQ(s.basis.centers, CenterKind::kPendulum);
    EXPECT_GT(s.basis.center_p0, 0.0);
  }
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(db, &store).ok());
  StoredMotion got;
  ASSERT_TRUE(store->GetMotion("walk", &got).ok());
  Eigen::MatrixXd ingested, loaded;
  ASSERT_TRUE(ReconstructMotion(r.model, &ingested).ok());
  ASSERT_TRUE(ReconstructMotion(got.model, &loaded).ok());
  ASSERT_EQ(loaded.rows(), fitted.rows());
  ASSERT_EQ(loaded.cols(), fitted.cols());
  EXPECT_TRUE(loaded == fitted);
  EXPECT_TRUE(loaded == ingested);
  // The errors FitMotion reported are those of these positions.
  EXPECT_EQ(got.model.mpjpe_mm, direct.mpjpe_mm);
  EXPECT_EQ(got.model.relative_error, RelativeError(m.positions, loaded));
}

TEST(CentersTest, ResegmentWithOtherCentersRefits) {
  const std::string dir = testing_util::MakeTempDir("centers-resegment");
  const Motion m = testing_util::SynthMotion("run", 2.0, 3, "run");
  std::unique_ptr<MotionStore> store;
  ASSERT_TRUE(MotionStore::Open(dir + "/motions.db", &store).ok());
  IngestOptions io;
  io.fit.satellites = 25;
  IngestResult r;
  ASSERT_TRUE(store->Ingest(m, "", io, &r).ok());
  ResegmentResult same;
  ASSERT_TRUE(store->Resegment("run", io, &same).ok());
  EXPECT_TRUE(same.unchanged);
  io.fit.centers = CenterKind::kPendulum;
  ResegmentResult refit;
  ASSERT_TRUE(store->Resegment("run", io, &refit).ok());
  EXPECT_FALSE(refit.unchanged);
  ASSERT_FALSE(refit.model.segments.empty());
  EXPECT_EQ(refit.model.segments[0].basis.centers, CenterKind::kPendulum);
  StoredMotion got;
  ASSERT_TRUE(store->GetMotion("run", &got).ok());
  EXPECT_EQ(got.model.segments[0].basis.centers, CenterKind::kPendulum);
  EXPECT_NE(got.fit_settings_json.find("\"centers\": \"nonlinear\""), std::string::npos);
}

}  // namespace
}  // namespace motiondb
