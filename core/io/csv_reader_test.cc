#include "core/io/csv_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace csv {
namespace {

Status Read(const std::string& text, Motion* m,
            const ReadOptions& options = ReadOptions()) {
  return ReadCsv(text, "t.csv", options, m);
}

std::string ErrorOf(const std::string& text) {
  Motion m;
  const Status s = Read(text, &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument) << s.ToString();
  return s.message();
}

TEST(CsvTest, SuffixColumnsTimeAndMissingCells) {
  const std::string text =
      "frame,time_s,LFHD_x,LFHD_y,LFHD_z,\"R,Knee_x\",\"R,Knee_y\",\"R,Knee_"
      "z\","
      "note\n"
      "0,0,100,200,300,1,2,3,hello\n"
      "1,0.01,110,210,310,,,,\n"
      "2,0.02,120,220,nan,4,5,6,x\n";
  Motion m;
  const Status s = Read(text, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.source_format, "csv");
  EXPECT_EQ(m.fps, 100.0);
  ASSERT_EQ(m.frames(), 3);
  ASSERT_EQ(m.point_names, (std::vector<std::string>{"LFHD", "R,Knee"}));
  EXPECT_EQ(m.positions(0, 0), 100.0);  // 300 units wide: millimetres
  EXPECT_EQ(m.positions(1, 2), 310.0);
  EXPECT_TRUE(std::isnan(m.positions(1, 3)));
  EXPECT_TRUE(std::isnan(m.positions(2, 0)));  // one nan drops the point
  EXPECT_EQ(m.positions(2, 5), 6.0);
  EXPECT_EQ(m.point_parts[0], static_cast<int>(BodyPart::kHead));
  EXPECT_EQ(m.point_parts[1], static_cast<int>(BodyPart::kRightLeg));
}

TEST(CsvTest, TsvUpperCaseAxesAndCommentRate) {
  const std::string text =
      "# exported; freq 60 Hz; 2 frames\n"
      "Head_FL_X\tHead_FL_Y\tHead_FL_Z\tKnee X\tKnee Y\tKnee Z\n"
      "1.0\t1.1\t1.2\t0.5\t0.4\t0.3\n"
      "1.0\t1.1\t1.3\t0.5\t0.4\t0.2\n";
  Motion m;
  const Status s = ReadCsv(text, "t.tsv", ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.fps, 60.0);
  ASSERT_EQ(m.point_names, (std::vector<std::string>{"Head_FL", "Knee"}));
  EXPECT_DOUBLE_EQ(m.positions(1, 2), 1300.0);  // tiny extent: metres
}

TEST(CsvTest, HomogeneousBracketColumns) {
  const std::string text =
      "Time,C7[0],C7[1],C7[2],C7[3]\n"
      "0,1,2,3,1\n"
      "0.02,1,2,3.5,1\n";
  Motion m;
  ReadOptions options;
  options.unit_scale_mm = 1.0;
  ASSERT_TRUE(Read(text, &m, options).ok());
  EXPECT_EQ(m.fps, 50.0);
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"C7"}));
  EXPECT_EQ(m.positions(1, 2), 3.5);
  EXPECT_EQ(m.point_parts[0], static_cast<int>(BodyPart::kTrunk));
}

TEST(CsvTest, ViconNexusLayout) {
  const std::string text =
      "Trajectories\n"
      "100\n"
      ",,S:LFHD,,,S:RTOE,,\n"
      "Frame,Sub Frame,X,Y,Z,X,Y,Z\n"
      ",,mm,mm,mm,mm,mm,mm\n"
      "1,0,1,2,3,4,5,6\n"
      "2,0,1,2,3,,,\n"
      "\n"
      "Devices\n"
      "1000\n";
  Motion m;
  const Status s = Read(text, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.fps, 100.0);
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"S:LFHD", "S:RTOE"}));
  ASSERT_EQ(m.frames(), 2);
  EXPECT_EQ(m.positions(0, 5), 6.0);
  EXPECT_TRUE(std::isnan(m.positions(1, 3)));
  EXPECT_EQ(m.point_parts[1], static_cast<int>(BodyPart::kRightLeg));
}

TEST(CsvTest, ClearErrors) {
  EXPECT_EQ(ErrorOf(""),
            "t.csv:1: no header row (expected marker columns such as "
            "NAME_x,NAME_y,NAME_z)");
  EXPECT_EQ(ErrorOf("a,b,c\n1,2,3\n"),
            "t.csv:1: no marker columns in the header row (expected "
            "NAME_x,NAME_y,NAME_z or NAME[0],NAME[1],NAME[2]), got 'a,b,c'");
  EXPECT_EQ(ErrorOf("time,A_x,A_y\n0,1,2\n"),
            "t.csv:1: marker 'A' has no z column");
  EXPECT_EQ(ErrorOf("time,A_x,A_y,A_z\n0,1,2,3\n0.1,1,x,3\n"),
            "t.csv:3: column 3: bad number 'x'");
  EXPECT_EQ(ErrorOf("A_x,A_y,A_z\n1,2,3\n"),
            "t.csv: no frame rate (no time column and no '<rate> Hz' "
            "comment); pass one with ReadOptions::fps");
  EXPECT_EQ(ErrorOf("time,A_x,A_y,A_z\n"),
            "t.csv:1: no data rows after the header");
}

// Review finding: a wide header over many one-cell rows must not allocate
// rows x header width (gigabytes from a few hundred kilobytes).
TEST(CsvTest, SparseWideTableIsAnErrorNotAnAllocation) {
  std::string text = "time";
  for (int i = 0; i < 20000; ++i) {
    const std::string n = "m" + std::to_string(i);
    text += "," + n + "_x," + n + "_y," + n + "_z";
  }
  text += "\n";
  for (int i = 0; i < 100000; ++i) text += "1\n";
  const std::string message = ErrorOf(text);
  EXPECT_NE(message.find("table too sparse to hold in memory"),
            std::string::npos)
      << message;
}

TEST(CsvTest, ContractCsvRoundTrips) {
  const std::string dir = testing_util::MakeTempDir("csv_test");
  const std::string path = dir + "/out.csv";
  Eigen::MatrixXd pos(3, 3);
  pos << 1000, 2000, 3000,                                   //
      1001, std::numeric_limits<double>::quiet_NaN(), 3001,  //
      1002, 2002, 3002;
  ASSERT_TRUE(WritePositionsCsv(path, {"head,top"}, 30.0, pos).ok());
  Motion m;
  const Status s = ReadMotionFile(path, ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.fps, 30.0);
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"head,top"}));
  EXPECT_EQ(m.positions(2, 2), 3002.0);
  EXPECT_TRUE(std::isnan(m.positions(1, 0)));
  std::filesystem::remove_all(dir);
}

TEST(CsvDataTest, SharedTables) {
  MOTIONDB_REQUIRE_DATA();
  struct Case {
    const char* path;
    int frames;
    double fps;
    int markers;
  };
  const Case cases[] = {
      {"kineticstoolkit/kinematics_tennis_serve.csv", 1092, 50, 39},
      {"pyomeca/markers.csv", 580, 100, 51},
      {"mocaptoolbox/mcdemodata_walk1.tsv", 351, 60, 28},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.path);
    Motion m;
    const Status s =
        ReadMotionFile(testing_util::DataPath(c.path), ReadOptions(), &m);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(m.frames(), c.frames);
    EXPECT_EQ(m.fps, c.fps);
    EXPECT_EQ(m.points(), c.markers);
    // Millimetres: the capture spans more than 300 mm.
    double lo = 1e18, hi = -1e18;
    for (Eigen::Index i = 0; i < m.positions.size(); ++i) {
      const double v = m.positions.data()[i];
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    EXPECT_GT(hi - lo, 300.0);
    EXPECT_LT(hi - lo, 20000.0);
  }
}

// pyomeca's markers.csv is Vicon Nexus's CSV export of the capture in
// ezc3d's Vicon.c3d: same names, same gaps, same positions to the CSV's
// rounding.
TEST(CsvDataTest, ViconCsvMatchesItsC3d) {
  MOTIONDB_REQUIRE_DATA();
  Motion from_csv, from_c3d;
  ASSERT_TRUE(ReadMotionFile(testing_util::DataPath("pyomeca/markers.csv"),
                             ReadOptions(), &from_csv)
                  .ok());
  ASSERT_TRUE(
      ReadMotionFile(testing_util::DataPath("ezc3d_testfiles/Vicon.c3d"),
                     ReadOptions(), &from_c3d)
          .ok());
  ASSERT_EQ(from_csv.point_names, from_c3d.point_names);
  ASSERT_EQ(from_csv.frames(), from_c3d.frames());
  EXPECT_EQ(from_csv.fps, from_c3d.fps);
  const Eigen::ArrayXXd a = from_csv.positions.array();
  const Eigen::ArrayXXd b = from_c3d.positions.array();
  EXPECT_TRUE((a.isNaN() == b.isNaN()).all());
  EXPECT_LT((a.isNaN()).select(0.0, a - b).abs().maxCoeff(), 0.01);
  EXPECT_GT(a.isFinite().count(), 80000);
}

}  // namespace
}  // namespace csv
}  // namespace motiondb
