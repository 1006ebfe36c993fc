#include "clients/cli/motion_names.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace motiondb {
namespace cli {
namespace {

using Names = std::vector<std::string>;

Names NamesOk(const std::vector<IngestFile>& files, NameMode mode) {
  Names names;
  const Status st = MotionNamesFor(files, mode, &names);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return names;
}

TEST(ParseNameModeTest, KnowsStemAndPath) {
  NameMode mode = NameMode::kPath;
  EXPECT_TRUE(ParseNameMode("stem", &mode));
  EXPECT_EQ(mode, NameMode::kStem);
  EXPECT_TRUE(ParseNameMode("path", &mode));
  EXPECT_EQ(mode, NameMode::kPath);
  EXPECT_FALSE(ParseNameMode("Path", &mode));
  EXPECT_FALSE(ParseNameMode("", &mode));
}

TEST(MotionNamesForTest, StemModeIsTheFileStemEvenWhenNamesCollide) {
  const std::vector<IngestFile> files = {
      {"data/a/x.amc", "data"}, {"data/a/x.c3d", "data"}, {"y.bvh", ""}};
  EXPECT_EQ(NamesOk(files, NameMode::kStem), (Names{"x", "x", "y"}));
}

TEST(MotionNamesForTest, PathModeNamesByThePathBelowTheRoot) {
  const std::vector<IngestFile> files = {{"data/top.bvh", "data"},
                                         {"data/sub/dir/name.bvh", "data"},
                                         {"data/sub/dir/name.v2.trc", "data"},
                                         {"./rel/x.bvh", "./rel"},
                                         {"slash/y.bvh", "slash/"},
                                         {"dot/z.c3d", "."}};
  EXPECT_EQ(
      NamesOk(files, NameMode::kPath),
      (Names{"top", "sub/dir/name", "sub/dir/name.v2", "x", "y", "dot/z"}));
}

TEST(MotionNamesForTest, PathModeAddsTheExtensionWhereNamesWouldCollide) {
  const std::vector<IngestFile> files = {{"d/HDM_dg_06-03_03_120.amc", "d"},
                                         {"d/HDM_dg_06-03_03_120.c3d", "d"},
                                         {"d/sub/HDM_dg_06-03_03_120.C3D", "d"},
                                         {"d/other.bvh", "d"}};
  EXPECT_EQ(NamesOk(files, NameMode::kPath),
            (Names{"HDM_dg_06-03_03_120.amc", "HDM_dg_06-03_03_120.c3d",
                   "sub/HDM_dg_06-03_03_120", "other"}));
}

TEST(MotionNamesForTest, PathModeGivesAFileWithoutARootItsStem) {
  const std::vector<IngestFile> files = {
      {"some/where/x.bvh", ""}, {"d/x.trc", "d"}, {"d/y.bvh", "d"}};
  EXPECT_EQ(NamesOk(files, NameMode::kPath), (Names{"x.bvh", "x.trc", "y"}));
}

TEST(MotionNamesForTest, PathModeRefusesNamesThatStillCollide) {
  // The same relative path under two folders: the extension cannot tell
  // them apart.
  const std::vector<IngestFile> files = {{"a/x.bvh", "a"}, {"b/x.bvh", "b"}};
  Names names;
  const Status st = MotionNamesFor(files, NameMode::kPath, &names);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(st.message(),
            "--names path: a/x.bvh and b/x.bvh would both be named 'x.bvh'; "
            "ingest the folder that holds both, or each file with --name");
  // No extension to add.
  EXPECT_FALSE(
      MotionNamesFor({{"a/x", "a"}, {"b/x", "b"}}, NameMode::kPath, &names)
          .ok());
}

TEST(MotionNamesForTest, PathModeRefusesAFileOutsideItsRoot) {
  Names names;
  const Status st =
      MotionNamesFor({{"elsewhere/x.bvh", "data"}}, NameMode::kPath, &names);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(st.message(), "--names path: elsewhere/x.bvh is not below data");
}

TEST(MotionNamesForTest, NoFilesNoNames) {
  EXPECT_TRUE(NamesOk({}, NameMode::kPath).empty());
}

}  // namespace
}  // namespace cli
}  // namespace motiondb
