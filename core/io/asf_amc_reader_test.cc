#include "core/io/asf_amc_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace asf {
namespace {

// Root at the origin; bone "upper" 2 units along +X with dofs ry rz (ry
// applied first); bone "lower" 1 unit along +X with its axis rotated 90
// degrees about Z, so its rx dof turns about world Y at rest.
constexpr char kTwoBoneAsf[] = R"(# two-bone chain
:version 1.10
:name test
:units
  mass 1.0
  length 1.0
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 1 0 0
     length 2
     axis 0 0 0 XYZ
    dof ry rz
    limits (-180.0 180.0)
           (-180.0 180.0)
  end
  begin
     id 2
     name lower
     direction 2 0 0
     length 1
     axis 0 0 90 XYZ
    dof rx
    limits (-inf inf)
  end
:hierarchy
  begin
    root upper
    upper lower
  end
)";

// Frame 1: upper rz 90 -> upper end (0,2,0); lower rx 90 = world Ry 90
//   after upper's Rz 90: lower end = (0,2,0) + Rz90*Ry90*(1,0,0) = (0,2,-1).
// Frame 2: root at (10,0,0) turned 90 about Z -> upper end (10,2,0), lower
//   end (10,3,0).
// Frame 3: upper ry 90 then rz 90 -> Rz90*Ry90*(2,0,0) = (0,0,-2); lower
//   end (0,0,-3). (The other order would give (0,2,0).)
constexpr char kTwoBoneAmc[] = R"(#!OML:ASF two.asf
:FULLY-SPECIFIED
:DEGREES
1
root 0 0 0 0 0 0
upper 0 90
lower 90
2
root 10 0 0 0 0 90
upper 0 0
lower 0
3
root 0 0 0 0 0 0
upper 90 90
lower 0
)";

Status Read(const std::string& amc, const std::string& asf, Motion* m,
            double scale = 1.0) {
  ReadOptions options;
  options.unit_scale_mm = scale;
  return ReadAsfAmc(amc, "two.amc", asf, "two.asf", options, m);
}

std::string ErrorOf(const std::string& amc, const std::string& asf) {
  Motion m;
  const Status s = Read(amc, asf, &m);
  EXPECT_FALSE(s.ok());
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

void ExpectPoint(const Motion& m, int frame, int point, double x, double y,
                 double z) {
  SCOPED_TRACE("frame " + std::to_string(frame) + " point " +
               std::to_string(point));
  EXPECT_NEAR(m.positions(frame, 3 * point + 0), x, 1e-9);
  EXPECT_NEAR(m.positions(frame, 3 * point + 1), y, 1e-9);
  EXPECT_NEAR(m.positions(frame, 3 * point + 2), z, 1e-9);
}

TEST(AsfAmcTest, TwoBoneChainForwardKinematics) {
  Motion m;
  const Status s = Read(kTwoBoneAmc, kTwoBoneAsf, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.source_format, "amc");
  EXPECT_EQ(m.fps, 120.0);
  ASSERT_EQ(m.frames(), 3);
  ASSERT_EQ(m.point_names,
            (std::vector<std::string>{"root", "upper", "lower"}));
  EXPECT_EQ(m.point_parents, (std::vector<int>{-1, 0, 1}));
  ExpectPoint(m, 0, 0, 0, 0, 0);
  ExpectPoint(m, 0, 1, 0, 2, 0);
  ExpectPoint(m, 0, 2, 0, 2, -1);
  ExpectPoint(m, 1, 0, 10, 0, 0);
  ExpectPoint(m, 1, 1, 10, 2, 0);
  ExpectPoint(m, 1, 2, 10, 3, 0);
  ExpectPoint(m, 2, 1, 0, 0, -2);
  ExpectPoint(m, 2, 2, 0, 0, -3);
}

TEST(AsfAmcTest, UnitScaleAndRadians) {
  Motion m;
  ASSERT_TRUE(Read(kTwoBoneAmc, kTwoBoneAsf, &m, 10.0).ok());
  ExpectPoint(m, 1, 2, 100, 30, 0);

  // The same motion written in radians, with the ASF also in radians.
  std::string asf = Replace(kTwoBoneAsf, "angle deg", "angle rad");
  asf = Replace(asf, "axis 0 0 90 XYZ", "axis 0 0 1.5707963267948966 XYZ");
  std::string amc = Replace(kTwoBoneAmc, ":DEGREES", ":RADIANS");
  amc = Replace(amc, "upper 0 90", "upper 0 1.5707963267948966");
  amc = Replace(amc, "lower 90", "lower 1.5707963267948966");
  amc =
      Replace(amc, "root 10 0 0 0 0 90", "root 10 0 0 0 0 1.5707963267948966");
  amc = Replace(amc, "upper 90 90",
                "upper 1.5707963267948966 1.5707963267948966");
  Motion r;
  const Status s = Read(amc, asf, &r);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(r.frames(), 3);
  ExpectPoint(r, 0, 2, 0, 2, -1);
  ExpectPoint(r, 1, 2, 10, 3, 0);
  ExpectPoint(r, 2, 2, 0, 0, -3);
}

TEST(AsfAmcTest, CmuLengthUnitByDefault) {
  std::string asf = Replace(kTwoBoneAsf, "length 1.0", "length 0.45");
  // 30 units tall so the Acclaim unit (25.4 / 0.45 mm) is plausible.
  asf = Replace(asf, "length 2\n", "length 20\n");
  asf = Replace(asf, "length 1\n", "length 10\n");
  Motion m;
  ReadOptions options;
  const Status s =
      ReadAsfAmc(kTwoBoneAmc, "two.amc", asf, "two.asf", options, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  const double unit = 25.4 / 0.45;
  ExpectPoint(m, 1, 2, 10 * unit, 30 * unit, 0);
}

TEST(AsfAmcTest, BonesMissingFromAFrameKeepTheirValues) {
  const std::string amc = Replace(kTwoBoneAmc, "upper 0 0\nlower 0\n", "");
  Motion m;
  ASSERT_TRUE(Read(amc, kTwoBoneAsf, &m).ok());
  // Frame 2 keeps frame 1's upper/lower angles under the new root.
  // upper world = Rz90 (root) * Rz90 = Rz180: end (10,0,0) + (-2,0,0).
  ExpectPoint(m, 1, 1, 8, 0, 0);
}

TEST(AsfAmcTest, RestPoseOfABareAsf) {
  Motion m;
  ReadOptions options;
  options.unit_scale_mm = 1.0;
  const Status s = ReadAsfRestPose(kTwoBoneAsf, "two.asf", options, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(m.frames(), 1);
  ExpectPoint(m, 0, 2, 3, 0, 0);
  EXPECT_TRUE(LooksLikeAsf(kTwoBoneAsf));
  EXPECT_FALSE(LooksLikeAsf(kTwoBoneAmc));
}

TEST(AsfAmcTest, AsfErrorsNameTheLine) {
  EXPECT_EQ(ErrorOf(kTwoBoneAmc,
                    Replace(kTwoBoneAsf, "direction 1 0 0", "direction 1 0")),
            "two.asf:17: expected 3 numbers after 'direction'");
  EXPECT_EQ(
      ErrorOf(kTwoBoneAmc, Replace(kTwoBoneAsf, "dof ry rz", "dof ry rq")),
      "two.asf:20: unknown dof 'rq' (expected rx ry rz tx ty tz l)");
  EXPECT_EQ(
      ErrorOf(kTwoBoneAmc, Replace(kTwoBoneAsf, "upper lower", "upper lowr")),
      "two.asf:36: unknown bone 'lowr' in :hierarchy");
  EXPECT_EQ(ErrorOf(kTwoBoneAmc, Replace(kTwoBoneAsf, "    upper lower\n", "")),
            "two.asf:24: bone 'lower' is not in :hierarchy");
  EXPECT_EQ(
      ErrorOf(kTwoBoneAmc, Replace(kTwoBoneAsf, "root upper", "lower upper")),
      "two.asf:35: :hierarchy has a cycle (bones not reachable from root)");
  EXPECT_EQ(
      ErrorOf(kTwoBoneAmc, Replace(kTwoBoneAsf, "  end\n  begin", "  begin")),
      "two.asf:23: 'begin' inside the bone that begins on line 14 (missing "
      "'end')");
  EXPECT_EQ(ErrorOf(kTwoBoneAmc, "hello\n"),
            "two.asf:1: expected an ASF keyword such as ':version' or ':root', "
            "got 'hello'");
  EXPECT_EQ(ErrorOf(kTwoBoneAmc, ":version 1.10\n"),
            "two.asf:1: not an ASF file: no :bonedata or :hierarchy section");
  EXPECT_EQ(ErrorOf(kTwoBoneAmc,
                    Replace(kTwoBoneAsf, "axis 0 0 90 XYZ", "axis 0 0 90 XYQ")),
            "two.asf:29: expected a rotation order such as XYZ, got 'XYQ'");
}

TEST(AsfAmcTest, AmcErrorsNameTheLine) {
  EXPECT_EQ(
      ErrorOf(Replace(kTwoBoneAmc, "lower 90", "lower 90 1"), kTwoBoneAsf),
      "two.amc:7: 'lower' needs 1 values, got 2");
  EXPECT_EQ(ErrorOf(Replace(kTwoBoneAmc, "lower 90", "elbow 90"), kTwoBoneAsf),
            "two.amc:7: unknown bone 'elbow' (not in the ASF skeleton)");
  EXPECT_EQ(ErrorOf(Replace(kTwoBoneAmc, "lower 90", "lower 9x"), kTwoBoneAsf),
            "two.amc:7: bad number '9x'");
  EXPECT_EQ(ErrorOf(Replace(kTwoBoneAmc, "\n3\n", "\n5\n"), kTwoBoneAsf),
            "two.amc:12: frame 5 follows frame 2 (frame numbers must count up "
            "by one)");
  EXPECT_EQ(ErrorOf(Replace(kTwoBoneAmc, "\n1\n", "\n"), kTwoBoneAsf),
            "two.amc:4: expected a frame number, got 'root'");
  EXPECT_EQ(ErrorOf(":FULLY-SPECIFIED\n", kTwoBoneAsf),
            "two.amc:1: no frames (expected a frame number line)");
}

// Review finding: bones missing from a frame carry over, so an AMC of bare
// frame numbers against a big skeleton used to allocate frames x all dofs.
TEST(AsfAmcTest, BareFrameNumbersAgainstABigSkeletonAreAnError) {
  std::string asf = ":root\n:bonedata\n";
  std::string hierarchy = ":hierarchy\nbegin\n";
  for (int i = 0; i < 2000; ++i) {
    const std::string n = "b" + std::to_string(i);
    asf +=
        "begin\nname " + n + "\ndirection 1 0 0\nlength 1\ndof rx ry rz\nend\n";
    hierarchy += "root " + n + "\n";
  }
  asf += hierarchy + "end\n";
  std::string amc;
  for (int f = 1; f <= 3000; ++f) amc += std::to_string(f) + "\n";
  const std::string message = ErrorOf(amc, asf);
  EXPECT_NE(message.find("too many frames for the file size"),
            std::string::npos)
      << message;
}

TEST(AsfAmcTest, ParseMotionNeedsTheSkeletonBytes) {
  Motion m;
  Status s = ParseMotion(kTwoBoneAmc, "up/two.amc", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("up/two.amc: an AMC motion needs its ASF "
                             "skeleton"),
            std::string::npos)
      << s.message();

  ReadOptions options;
  options.asf_text = kTwoBoneAsf;
  options.unit_scale_mm = 1.0;
  s = ParseMotion(kTwoBoneAmc, "up/two.amc", options, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.name, "two");
  EXPECT_EQ(m.source_file, "two.amc");
  ExpectPoint(m, 1, 2, 10, 3, 0);

  // An .asf on its own is its rest pose.
  s = ParseMotion(kTwoBoneAsf, "two.asf", ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.frames(), 1);
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

TEST(AsfAmcTest, ReadMotionFileFindsTheSubjectsAsf) {
  const std::string dir = testing_util::MakeTempDir("asfamc");
  const std::string other =
      Replace(kTwoBoneAsf, "length 2\n", "length 5\n");  // a different skeleton
  WriteFile(dir + "/10.asf", kTwoBoneAsf);
  WriteFile(dir + "/1.asf", other);
  WriteFile(dir + "/10_01.amc", kTwoBoneAmc);
  ReadOptions options;
  options.unit_scale_mm = 1.0;
  Motion m;
  Status s = ReadMotionFile(dir + "/10_01.amc", options, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ExpectPoint(m, 1, 1, 10, 2, 0);  // 10.asf, not 1.asf
  EXPECT_EQ(m.name, "10_01");

  // --asf wins.
  options.asf_path = dir + "/1.asf";
  ASSERT_TRUE(ReadMotionFile(dir + "/10_01.amc", options, &m).ok());
  ExpectPoint(m, 1, 1, 10, 5, 0);

  // No subject match and two candidates: a clear error.
  WriteFile(dir + "/x_01.amc", kTwoBoneAmc);
  options.asf_path.clear();
  s = ReadMotionFile(dir + "/x_01.amc", options, &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("x_01.amc: no ASF skeleton found"),
            std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("--asf"), std::string::npos);

  // The only .asf in a folder is used whatever its name.
  std::filesystem::remove(dir + "/1.asf");
  s = ReadMotionFile(dir + "/x_01.amc", options, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  std::filesystem::remove_all(dir);
}

int IndexOf(const Motion& m, const std::string& name) {
  for (int p = 0; p < m.points(); ++p) {
    if (m.point_names[p] == name) return p;
  }
  ADD_FAILURE() << "no point " << name;
  return 0;
}

// Every CMU AMC in the shared data: frames as the catalog says, 120 Hz, a
// person-sized standing skeleton (Y up) in millimetres.
TEST(AsfAmcDataTest, CmuTerryumFilesLoad) {
  MOTIONDB_REQUIRE_DATA();
  std::ifstream catalog(testing_util::DataPath("catalog.csv"));
  std::string line;
  int checked = 0;
  while (std::getline(catalog, line)) {
    if (line.rfind("cmu_asfamc_terryum/", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    for (int i = 0; i < 5 && std::getline(ss, cell, ','); ++i) {
      cells.push_back(cell);
    }
    if (cells.size() < 5 || cells[2] != "amc") continue;
    SCOPED_TRACE(cells[0]);
    Motion m;
    const Status s =
        ReadMotionFile(testing_util::DataPath(cells[0]), ReadOptions(), &m);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(m.frames(), std::stoi(cells[4]));
    EXPECT_EQ(m.fps, 120.0);
    EXPECT_EQ(m.points(), 31);
    EXPECT_TRUE(m.positions.allFinite());
    // Height in the first frame: head end above the lowest toe.
    const Eigen::VectorXd f0 = m.positions.row(0);
    double lo = 1e18, hi = -1e18;
    for (int p = 0; p < m.points(); ++p) {
      lo = std::min(lo, f0(3 * p + 1));
      hi = std::max(hi, f0(3 * p + 1));
    }
    EXPECT_GT(hi - lo, 1300.0);
    EXPECT_LT(hi - lo, 2000.0);
    for (int p = 0; p < m.points(); ++p) {
      EXPECT_NE(m.point_parts[p], -1) << m.point_names[p];
    }
    // The ASF hierarchy: lfemur hangs from lhipjoint, which hangs from root.
    ASSERT_EQ(m.point_parents.size(), 31u);
    EXPECT_EQ(m.point_parents[0], -1);
    EXPECT_EQ(m.point_parents[IndexOf(m, "lfemur")], IndexOf(m, "lhipjoint"));
    EXPECT_EQ(m.point_parents[IndexOf(m, "lhipjoint")], 0);
    ++checked;
  }
  EXPECT_EQ(checked, 57);
}

TEST(AsfAmcDataTest, Hdm05FindsItsSkeleton) {
  MOTIONDB_REQUIRE_DATA();
  Motion m;
  const Status s = ReadMotionFile(
      testing_util::DataPath("hdm05_parser_sample/HDM_dg_06-03_03_120.amc"),
      ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.frames(), 202);
  EXPECT_EQ(m.fps, 120.0);
  EXPECT_TRUE(m.positions.allFinite());
}

// Path length of point `p` over the motion (frames with NaN skipped).
double PathLength(const Motion& m, int p) {
  double length = 0.0;
  Eigen::Vector3d prev;
  bool have = false;
  for (int f = 0; f < m.frames(); ++f) {
    const Eigen::Vector3d x = m.positions.block<1, 3>(f, 3 * p).transpose();
    if (!x.allFinite()) continue;
    if (have) length += (x - prev).norm();
    prev = x;
    have = true;
  }
  return length;
}

// HDM05 ships the same take as AMC and as C3D markers. Path lengths do not
// depend on the two files' different axes, so they check the whole ASF/AMC
// chain (units 25.4/0.45 mm, root translation, limb rotations) against
// measured markers: bone ends travel as far as the markers beside them.
TEST(AsfAmcDataTest, Hdm05SkeletonTracksItsOwnMarkers) {
  MOTIONDB_REQUIRE_DATA();
  Motion amc, c3d;
  ASSERT_TRUE(ReadMotionFile(testing_util::DataPath(
                                 "hdm05_parser_sample/HDM_dg_06-03_03_120.amc"),
                             ReadOptions(), &amc)
                  .ok());
  const Status s = ReadMotionFile(
      testing_util::DataPath("hdm05_parser_sample/HDM_dg_06-03_03_120.c3d"),
      ReadOptions(), &c3d);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(amc.frames(), c3d.frames());
  // Pelvis: the root against the centroid of the four waist markers.
  Motion pelvis;
  pelvis.point_names = {"pelvis"};
  pelvis.positions = Eigen::MatrixXd::Zero(c3d.frames(), 3);
  for (const char* name : {"LFWT", "RFWT", "LBWT", "RBWT"}) {
    const int p = IndexOf(c3d, std::string("Daniel:") + name);
    pelvis.positions += c3d.positions.middleCols(3 * p, 3) / 4.0;
  }
  const double root = PathLength(amc, IndexOf(amc, "root"));
  EXPECT_GT(root, 4000.0);  // about 4.3 m walked
  EXPECT_NEAR(root / PathLength(pelvis, 0), 1.0, 0.02);
  const std::pair<const char*, const char*> pairs[] = {
      {"ltibia", "LANK"}, {"rtibia", "RANK"}, {"lfemur", "LKNE"},
      {"thorax", "C7"},   {"head", "LFHD"},   {"lradius", "LWRA"}};
  for (const auto& [bone, marker] : pairs) {
    SCOPED_TRACE(bone);
    const double a = PathLength(amc, IndexOf(amc, bone));
    const double b =
        PathLength(c3d, IndexOf(c3d, std::string("Daniel:") + marker));
    EXPECT_NEAR(a / b, 1.0, 0.04);
  }
}

}  // namespace
}  // namespace asf
}  // namespace motiondb
