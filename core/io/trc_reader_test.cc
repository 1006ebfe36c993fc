#include "core/io/trc_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace trc {
namespace {

// OpenSim layout; the header claims 5 frames and 1 marker, the rows hold 3
// frames of 2 markers (the rows win). Units in metres.
constexpr char kTrc[] =
    "PathFileType\t4\t(X/Y/Z)\twalk.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
    "OrigDataStartFrame\tOrigNumFrames\n"
    "50.00\t50.00\t5\t1\tm\t50.00\t1\t5\n"
    "Frame#\tTime\tR.Knee\t\t\tLFHD\t\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "1\t0.00\t1\t2\t3\t4\t5\t6\n"
    "2\t0.02\t1.5\t2.5\t3.5\t\t\t\n"
    "3\t0.04\t2\t3\t4\t7\t8\t9\t\n";

Status Read(const std::string& text, Motion* m,
            const ReadOptions& options = ReadOptions()) {
  return ReadTrc(text, "walk.trc", options, m);
}

std::string ErrorOf(const std::string& text) {
  Motion m;
  const Status s = Read(text, &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument) << s.ToString();
  return s.message();
}

std::string Replace(std::string text, const std::string& from,
                    const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

TEST(TrcTest, ReadsRowsOverHeaderCounts) {
  Motion m;
  const Status s = Read(kTrc, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.source_format, "trc");
  EXPECT_EQ(m.fps, 50.0);
  ASSERT_EQ(m.frames(), 3);
  ASSERT_EQ(m.point_names, (std::vector<std::string>{"R.Knee", "LFHD"}));
  EXPECT_DOUBLE_EQ(m.positions(0, 0), 1000.0);  // metres -> mm
  EXPECT_DOUBLE_EQ(m.positions(0, 5), 6000.0);
  EXPECT_DOUBLE_EQ(m.positions(1, 1), 2500.0);
  EXPECT_TRUE(std::isnan(m.positions(1, 3)));  // empty cells
  EXPECT_DOUBLE_EQ(m.positions(2, 4), 8000.0);
  EXPECT_EQ(m.point_parts[0], static_cast<int>(BodyPart::kRightLeg));
  EXPECT_EQ(m.point_parts[1], static_cast<int>(BodyPart::kHead));
}

TEST(TrcTest, CommaVariantDoubleTabsAndMissingRate) {
  std::string comma = kTrc;
  for (char& c : comma) {
    if (c == '\t') c = ',';
  }
  Motion m;
  ASSERT_TRUE(Read(comma, &m).ok());
  EXPECT_EQ(m.frames(), 3);
  EXPECT_DOUBLE_EQ(m.positions(2, 3), 7000.0);

  // Rajagopal: double tabs between header values.
  const std::string doubled = Replace(kTrc, "50.00\t50.00\t5\t1\tm\t",
                                      "  50.00\t\t50.00\t\t5\t\t1\t\t m\t");
  ASSERT_TRUE(Read(doubled, &m).ok());
  EXPECT_EQ(m.fps, 50.0);
  EXPECT_DOUBLE_EQ(m.positions(0, 0), 1000.0);

  // No rates: from the Time column. No units: inferred (small -> metres).
  const std::string no_rate =
      Replace(kTrc, "50.00\t50.00\t5\t1\tm\t50.00", "x\tx\t5\t1\t\t50.00");
  ASSERT_TRUE(Read(no_rate, &m).ok());
  EXPECT_DOUBLE_EQ(m.fps, 50.0);
  EXPECT_DOUBLE_EQ(m.positions(0, 0), 1000.0);

  ReadOptions options;
  options.fps = 25.0;
  options.unit_scale_mm = 1.0;
  ASSERT_TRUE(Read(kTrc, &m, options).ok());
  EXPECT_EQ(m.fps, 25.0);
  EXPECT_DOUBLE_EQ(m.positions(0, 0), 1.0);
}

TEST(TrcTest, ErrorsNameLineAndColumn) {
  EXPECT_EQ(ErrorOf("hello\n"),
            "walk.trc:1: unexpected end of file in the TRC header (expected 5 "
            "header lines, got 1)");
  EXPECT_EQ(ErrorOf(Replace(kTrc, "PathFileType", "Path")),
            "walk.trc:1: not a TRC file: expected 'PathFileType', got "
            "'Path'");
  EXPECT_EQ(ErrorOf(Replace(kTrc, "1.5\t2.5", "1.5\t2x5")),
            "walk.trc:8: column 4: bad number '2x5'");
  EXPECT_EQ(ErrorOf(Replace(kTrc, "3\t0.04", "x\t0.04")),
            "walk.trc:9: column 1: expected a frame number, got 'x'");
  const std::string header_only = kTrc;
  EXPECT_EQ(ErrorOf(header_only.substr(0, header_only.find("1\t0.00"))),
            "walk.trc:6: no data rows after the header");
}

// Review finding: one very wide row over many short rows used to size the
// matrix rows x widest-row, gigabytes from a few hundred kilobytes.
TEST(TrcTest, SparseWideTableIsAnErrorNotAnAllocation) {
  std::string text = kTrc;
  text += "4\t0.06";
  for (int i = 0; i < 90000; ++i) text += "\t1";
  text += "\n";
  for (int i = 0; i < 100000; ++i) text += "5\t0\n";
  const std::string message = ErrorOf(text);
  EXPECT_NE(message.find("walk.trc:5: table too sparse to hold in memory"),
            std::string::npos)
      << message;
}

TEST(TrcTest, WriterRoundTrips) {
  const std::string dir = testing_util::MakeTempDir("trc_test");
  const std::string path = dir + "/out.trc";
  Eigen::MatrixXd pos(2, 6);
  pos << 1.25, 2, 3, 4, 5, 6,  //
      7, 8, 9, std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(WritePositionsTrc(path, {"LFHD", "R Knee"}, 120.0, pos).ok());
  Motion m;
  const Status s = ReadMotionFile(path, ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.fps, 120.0);
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"LFHD", "R Knee"}));
  ASSERT_EQ(m.frames(), 2);
  EXPECT_EQ(m.positions(0, 0), 1.25);  // mm stays mm
  EXPECT_EQ(m.positions(1, 2), 9.0);
  EXPECT_TRUE(std::isnan(m.positions(1, 3)));
  EXPECT_FALSE(WritePositionsTrc(path, {"a"}, 120.0, pos).ok());
  std::filesystem::remove_all(dir);
}

TEST(TrcDataTest, OpenSimAndPyomecaFiles) {
  MOTIONDB_REQUIRE_DATA();
  struct Case {
    const char* path;
    int frames;
    double fps;
    int markers;
  };
  const Case cases[] = {
      {"opensim_models/Gait2354_Simbody/subject01_walk1.trc", 151, 60, 41},
      {"opensim_models/Rajagopal/ExpData/motion_capture_walk.trc", 238, 100,
       41},
      {"opensim_models/Rajagopal/ExpData/motion_capture_run.trc", 510, 100, 42},
      {"opensim_models/Rajagopal/ExpData/static_run.trc", 397, 100, 64},
      {"pyomeca/markers.trc", 93, 100, 51},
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
    // A person in millimetres: some marker spread between 0.3 m and 3 m.
    double lo = 1e18, hi = -1e18;
    for (int p = 0; p < m.points(); ++p) {
      const double y = m.positions(0, 3 * p + 1);
      if (std::isfinite(y)) {
        lo = std::min(lo, y);
        hi = std::max(hi, y);
      }
    }
    EXPECT_GT(hi - lo, 300.0);
    EXPECT_LT(hi - lo, 3000.0);
  }
}

}  // namespace
}  // namespace trc
}  // namespace motiondb
