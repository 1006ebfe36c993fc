#include "core/io/motion_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

constexpr char kTinyBvh[] = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT LeftUpLeg
  {
    OFFSET 0 -1 0
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.04
0 0 0
0.5 0 0
1 0 0
)";

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

TEST(ParseMotionTest, AutoFormatByExtensionIgnoresCase) {
  Motion m;
  ReadOptions options;
  options.unit_scale_mm = 1000.0;
  const Status s = ParseMotion(kTinyBvh, "uploads/Walk.BVH", options, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.name, "Walk");
  EXPECT_EQ(m.source_file, "Walk.BVH");
  EXPECT_EQ(m.source_format, "bvh");
  EXPECT_EQ(m.label, "");
  EXPECT_EQ(m.fps, 25.0);
  EXPECT_EQ(m.frames(), 3);
  ASSERT_EQ(m.points(), 2);
  EXPECT_EQ(m.point_parts[0], static_cast<int>(BodyPart::kTrunk));
  EXPECT_EQ(m.point_parts[1], static_cast<int>(BodyPart::kLeftLeg));
  EXPECT_DOUBLE_EQ(m.positions(2, 0), 1000.0);
  EXPECT_DOUBLE_EQ(m.positions(2, 4), -1000.0);
  EXPECT_NEAR(m.duration_s(), 0.12, 1e-12);
}

TEST(ParseMotionTest, WindowsPathAndDottedName) {
  Motion m;
  ASSERT_TRUE(
      ParseMotion(kTinyBvh, "C:\\mocap\\take.2.bvh", ReadOptions(), &m).ok());
  EXPECT_EQ(m.name, "take.2");
  EXPECT_EQ(m.source_file, "take.2.bvh");
}

TEST(ParseMotionTest, ExplicitFormatNeedsNoExtension) {
  ReadOptions options;
  options.format = "BVH";
  Motion m;
  ASSERT_TRUE(ParseMotion(kTinyBvh, "upload", options, &m).ok());
  EXPECT_EQ(m.name, "upload");
}

TEST(ParseMotionTest, FormatErrors) {
  Motion m;
  Status s = ParseMotion("x", "a.c3d", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "a.c3d: not a C3D file: 1 bytes, shorter than the 512-byte header");

  s = ParseMotion("x", "a.xyz", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("a.xyz: cannot tell the motion format from the "
                             "extension '.xyz'"),
            std::string::npos)
      << s.message();

  s = ParseMotion("x", "noext", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("missing extension"), std::string::npos);

  ReadOptions foo;
  foo.format = "foo";
  s = ParseMotion("x", "a.bvh", foo, &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("a.bvh: unknown format 'foo'"), std::string::npos)
      << s.message();

  ReadOptions trc;
  trc.format = "trc";
  s = ParseMotion(kTinyBvh, "a.bvh", trc, &m);
  EXPECT_EQ(s.message(),
            "a.bvh:1: not a TRC file: expected 'PathFileType', got "
            "'HIERARCHY'");
}

TEST(ParseMotionTest, FailureLeavesMotionUntouched) {
  Motion m;
  m.name = "keep";
  EXPECT_FALSE(ParseMotion("HIERARCHY\n", "bad.bvh", ReadOptions(), &m).ok());
  EXPECT_EQ(m.name, "keep");
}

TEST(ReadMotionFileTest, ReadsFileAndNamesPathInErrors) {
  const std::string dir = testing_util::MakeTempDir("motion_io_test");
  const std::string good = dir + "/tiny.bvh";
  WriteFile(good, kTinyBvh);
  Motion m;
  Status s = ReadMotionFile(good, ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.name, "tiny");
  EXPECT_EQ(m.source_file, "tiny.bvh");
  EXPECT_EQ(m.frames(), 3);

  const std::string bad = dir + "/bad.bvh";
  std::string text = kTinyBvh;
  text.replace(text.find("0.5 0 0"), 7, "0.5 0");
  WriteFile(bad, text);
  s = ReadMotionFile(bad, ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(s.message(), bad + ":19: expected 3 values, got 2");

  s = ReadMotionFile(dir + "/missing.bvh", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_NE(s.message().find(dir + "/missing.bvh"), std::string::npos);

  // Every format reads the file first: a missing one is an IOError.
  s = ReadMotionFile(dir + "/take.c3d", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_NE(s.message().find(dir + "/take.c3d: cannot open"), std::string::npos)
      << s.message();
}

TEST(ReadFileBytesTest, ReadsBinaryAndReportsErrors) {
  const std::string dir = testing_util::MakeTempDir("motion_io_test");
  std::string bytes("a\0b\r\n\xff", 6);
  bytes += std::string(200000, 'x');  // more than one read chunk
  WriteFile(dir + "/f.bin", bytes);
  std::string got;
  ASSERT_TRUE(ReadFileBytes(dir + "/f.bin", &got).ok());
  EXPECT_EQ(got, bytes);

  WriteFile(dir + "/empty", "");
  ASSERT_TRUE(ReadFileBytes(dir + "/empty", &got).ok());
  EXPECT_EQ(got, "");

  Status s = ReadFileBytes(dir + "/nope", &got);
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_NE(s.message().find(dir + "/nope"), std::string::npos);
  s = ReadFileBytes(dir, &got);
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_EQ(s.message(), dir + ": is a directory");
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (char c : line) {
    if (c == ',') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell.push_back(c);
    }
  }
  cells.push_back(cell);
  return cells;
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

TEST(WritePositionsCsvTest, RoundTripsDoublesExactlyWithEmptyNaNCells) {
  const std::vector<std::string> names = {"Hips", "LFHD"};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXd p(4, 6);
  p << 1.0 / 3.0, -2.5, 1e-300, 123456789.123456789, nan, 0.1,  //
      -0.0, 5e-324, 1.7976931348623157e308, nan, nan, nan,      //
      M_PI, -M_E, 1e22, 299792458.0, 0.30000000000000004, -7,   //
      0, 0, 0, 0, 0, 1e-7;
  const double fps = 120.0;
  const std::string path =
      testing_util::MakeTempDir("motion_io_test") + "/out.csv";
  ASSERT_TRUE(WritePositionsCsv(path, names, fps, p).ok());

  const std::vector<std::string> lines = ReadLines(path);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "frame,time_s,Hips_x,Hips_y,Hips_z,LFHD_x,LFHD_y,LFHD_z");
  for (int f = 0; f < 4; ++f) {
    const std::vector<std::string> cells = SplitCsvLine(lines[f + 1]);
    ASSERT_EQ(cells.size(), 8u) << lines[f + 1];
    EXPECT_EQ(cells[0], std::to_string(f));
    EXPECT_EQ(std::strtod(cells[1].c_str(), nullptr), f / fps);
    for (int c = 0; c < 6; ++c) {
      const std::string& cell = cells[2 + c];
      if (std::isnan(p(f, c))) {
        EXPECT_EQ(cell, "") << "frame " << f << " col " << c;
      } else {
        ASSERT_FALSE(cell.empty());
        const double back = std::strtod(cell.c_str(), nullptr);
        EXPECT_EQ(back, p(f, c)) << cell;
        EXPECT_EQ(std::signbit(back), std::signbit(p(f, c))) << cell;
      }
    }
  }
}

TEST(WritePositionsCsvTest, QuotesAwkwardNamesAndValidatesArguments) {
  const std::string dir = testing_util::MakeTempDir("motion_io_test");
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(1, 3);
  ASSERT_TRUE(WritePositionsCsv(dir + "/q.csv", {"a,\"b\""}, 30, p).ok());
  EXPECT_EQ(
      ReadLines(dir + "/q.csv")[0],
      "frame,time_s,\"a,\"\"b\"\"_x\",\"a,\"\"b\"\"_y\",\"a,\"\"b\"\"_z\"");

  Status s = WritePositionsCsv(dir + "/w.csv", {"a", "b"}, 30, p);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  s = WritePositionsCsv(dir + "/w.csv", {"a"}, 0, p);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  s = WritePositionsCsv(dir + "/no/such/dir/w.csv", {"a"}, 30, p);
  EXPECT_EQ(s.code(), Status::Code::kIOError);
  EXPECT_NE(s.message().find(dir + "/no/such/dir/w.csv"), std::string::npos);

  // Zero frames: just the header.
  ASSERT_TRUE(
      WritePositionsCsv(dir + "/e.csv", {"a"}, 30, Eigen::MatrixXd(0, 3)).ok());
  EXPECT_EQ(ReadLines(dir + "/e.csv").size(), 1u);
}

TEST(WritePositionsCsvTest, RealMotionRoundTrip) {
  MOTIONDB_REQUIRE_DATA();
  Motion m;
  ASSERT_TRUE(
      ReadMotionFile(testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh"),
                     ReadOptions(), &m)
          .ok());
  const std::string path =
      testing_util::MakeTempDir("motion_io_test") + "/131_01.csv";
  ASSERT_TRUE(WritePositionsCsv(path, m.point_names, m.fps, m.positions).ok());
  const std::vector<std::string> lines = ReadLines(path);
  ASSERT_EQ(lines.size(), static_cast<size_t>(m.frames()) + 1);
  EXPECT_EQ(lines[0].rfind("frame,time_s,Hips_x,Hips_y,Hips_z,LHipJoint_x", 0),
            0u);
  for (int f : {0, 497, 993}) {
    const std::vector<std::string> cells = SplitCsvLine(lines[f + 1]);
    ASSERT_EQ(cells.size(), 2u + 93u);
    for (int c = 0; c < 93; ++c) {
      EXPECT_EQ(std::strtod(cells[2 + c].c_str(), nullptr), m.positions(f, c));
    }
  }
}

}  // namespace
}  // namespace motiondb
