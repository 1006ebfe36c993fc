#include "core/io/bvh_reader.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace bvh {
namespace {

// Root at OFFSET (100,0,0) with 6 channels, a child 10 units up its Y axis
// with 3 rotations, and a channel-less tip 10 further, ending in a site.
constexpr char kTwoBone[] = R"(HIERARCHY
ROOT root
{
  OFFSET 100 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT child
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT tip
    {
      OFFSET 0 10 0
      CHANNELS 0
      End Site
      {
        OFFSET 0 0 1
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
1 2 3 90 0 0 0 0 90
0 0 0 0 0 0 0 0 0
)";

std::string Replace(std::string text, const std::string& from,
                    const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// 1-based line of the first occurrence of `needle`.
int LineOf(const std::string& text, const std::string& needle) {
  const size_t pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}

Status Read(const std::string& text, Motion* motion, double scale = 1.0) {
  ReadOptions options;
  options.unit_scale_mm = scale;
  return ReadBvh(text, "src.bvh", options, motion);
}

// Message of reading `text`, which must fail with InvalidArgument.
std::string ErrorOf(const std::string& text) {
  Motion motion;
  const Status s = Read(text, &motion);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument) << s.ToString();
  return s.message();
}

void ExpectPoint(const Motion& m, int frame, int point,
                 const Eigen::Vector3d& want) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(m.positions(frame, 3 * point + k), want[k], 1e-9)
        << m.point_names[point] << " frame " << frame << " axis " << k;
  }
}

TEST(BvhReaderTest, TwoBoneChainForwardKinematics) {
  Motion m;
  ASSERT_TRUE(Read(kTwoBone, &m).ok());
  EXPECT_EQ(m.source_format, "bvh");
  EXPECT_EQ(m.fps, 100.0);
  ASSERT_EQ(m.frames(), 2);
  ASSERT_EQ(m.point_names, (std::vector<std::string>{"root", "child", "tip"}));
  ASSERT_EQ(m.positions.cols(), 9);
  ASSERT_EQ(m.point_parts.size(), 3u);
  // Frame 0: root at offset + (1,2,3) rotated 90 deg about Z, which maps
  // (x,y,z) -> (-y,x,z). child = root + Rz*(0,10,0) = root + (-10,0,0).
  // child's own Rx(90) maps (x,y,z) -> (x,-z,y): tip = child +
  // Rz*Rx*(0,10,0) = child + Rz*(0,0,10) = child + (0,0,10).
  ExpectPoint(m, 0, 0, {101, 2, 3});
  ExpectPoint(m, 0, 1, {91, 2, 3});
  ExpectPoint(m, 0, 2, {91, 2, 13});
  // Frame 1: rest pose.
  ExpectPoint(m, 1, 0, {100, 0, 0});
  ExpectPoint(m, 1, 1, {100, 10, 0});
  ExpectPoint(m, 1, 2, {100, 20, 0});
}

TEST(BvhReaderTest, UnitScaleMultipliesPositions) {
  Motion m;
  ASSERT_TRUE(Read(kTwoBone, &m, 10.0).ok());
  ExpectPoint(m, 0, 2, {910, 20, 130});
}

// One root with three rotation channels in `order` and values `values`,
// and a child at OFFSET 0 10 0; returns the child's position in frame 0.
Eigen::Vector3d ChildUnder(const std::string& order,
                           const std::string& values) {
  const std::string text = "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 3 " +
                           order +
                           "\n JOINT c\n {\n  OFFSET 0 10 0\n  End Site\n  {\n"
                           "   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 1\n"
                           "Frame Time: 0.01\n" +
                           values + "\n";
  Motion m;
  const Status s = Read(text, &m);
  EXPECT_TRUE(s.ok()) << s.ToString();
  if (!s.ok() || m.points() != 2) return Eigen::Vector3d::Constant(NAN);
  return m.positions.row(0).segment<3>(3).transpose();
}

TEST(BvhReaderTest, RotationChannelsComposeInListedOrder) {
  // X = 90, Y = 90, Z = 0 in both cases.
  // XYZ: R = Rx*Ry*Rz; Ry(90) keeps (0,10,0), Rx(90) maps it to (0,0,10).
  const Eigen::Vector3d xyz =
      ChildUnder("Xrotation Yrotation Zrotation", "90 90 0");
  // ZYX: R = Rz*Ry*Rx; Rx(90): (0,10,0) -> (0,0,10); Ry(90) maps
  // (x,y,z) -> (z,y,-x): (0,0,10) -> (10,0,0).
  const Eigen::Vector3d zyx =
      ChildUnder("Zrotation Yrotation Xrotation", "0 90 90");
  EXPECT_NEAR((xyz - Eigen::Vector3d(0, 0, 10)).norm(), 0.0, 1e-9) << xyz;
  EXPECT_NEAR((zyx - Eigen::Vector3d(10, 0, 0)).norm(), 0.0, 1e-9) << zyx;
}

TEST(BvhReaderTest, ArbitraryAnglesMatchEigenAngleAxis) {
  const double z = 30, y = -47.5, x = 12.25;
  const double d = M_PI / 180.0;
  const Eigen::Matrix3d zyx =
      (Eigen::AngleAxisd(z * d, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(y * d, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(x * d, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3d got =
      ChildUnder("Zrotation Yrotation Xrotation", "30 -47.5 12.25");
  EXPECT_NEAR((got - zyx * Eigen::Vector3d(0, 10, 0)).norm(), 0.0, 1e-12);

  const Eigen::Matrix3d yxz =
      (Eigen::AngleAxisd(y * d, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(x * d, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(z * d, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Eigen::Vector3d got2 =
      ChildUnder("Yrotation Xrotation Zrotation", "-47.5 12.25 30");
  EXPECT_NEAR((got2 - yxz * Eigen::Vector3d(0, 10, 0)).norm(), 0.0, 1e-12);
}

TEST(BvhReaderTest, PositionChannelsInAnyOrderAndInterleaved) {
  // Positions listed Z X Y and interleaved with rotations; the result is
  // still translate(offset + p) * Rz(90).
  std::string text =
      Replace(kTwoBone,
              "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
              "Xrotation",
              "CHANNELS 6 Zrotation Zposition Yrotation Xposition Xrotation "
              "Yposition");
  text = Replace(text, "1 2 3 90 0 0 0 0 90", "90 3 0 1 0 2 0 0 90");
  Motion m;
  ASSERT_TRUE(Read(text, &m).ok());
  ExpectPoint(m, 0, 0, {101, 2, 3});
  ExpectPoint(m, 0, 1, {91, 2, 3});
  ExpectPoint(m, 0, 2, {91, 2, 13});
}

TEST(BvhReaderTest, PositionChannelsOnAChildJoint) {
  std::string text =
      Replace(kTwoBone, "CHANNELS 3 Zrotation Yrotation Xrotation",
              "CHANNELS 6 Xposition Yposition Zposition "
              "Zrotation Yrotation Xrotation");
  // child gets position (0,0,5) in its parent's frame: Rz maps it to
  // (0,0,5) too.
  text = Replace(text, "1 2 3 90 0 0 0 0 90\n0 0 0 0 0 0 0 0 0",
                 "1 2 3 90 0 0 0 0 5 0 0 90\n0 0 0 0 0 0 0 0 0 0 0 0");
  Motion m;
  ASSERT_TRUE(Read(text, &m).ok());
  ExpectPoint(m, 0, 1, {91, 2, 8});
  ExpectPoint(m, 0, 2, {91, 2, 18});
}

TEST(BvhReaderTest, MultipleRootsCrlfTabsAndBlankLines) {
  std::string text = kTwoBone;
  text = Replace(text, "MOTION",
                 "ROOT second\n{\n\tOFFSET\t0 0 -5\n\tCHANNELS 0\n}\nMOTION");
  std::string crlf;
  for (char c : text) {
    if (c == '\n')
      crlf += "\r\n";
    else
      crlf += c;
  }
  crlf = Replace(crlf, "1 2 3 90 0 0 0 0 90\r\n",
                 "  1\t2 3 90 0 0 0 0 90  \r\n\r\n   \r\n");
  crlf += "\r\n\r\n\n  \n";
  Motion m;
  const Status s = Read(crlf, &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(m.points(), 4);
  EXPECT_EQ(m.point_names[3], "second");
  EXPECT_EQ(m.point_parents, (std::vector<int>{-1, 0, 1, -1}));
  ExpectPoint(m, 0, 2, {91, 2, 13});
  ExpectPoint(m, 1, 3, {0, 0, -5});
}

TEST(BvhReaderTest, FrameTimeSnapsNearIntegerRates) {
  struct Case {
    const char* frame_time;
    double fps;
  };
  const Case cases[] = {{".0083333", 120.0},
                        {"0.008333", 120.0},
                        {"0.033333", 30.0},
                        {"0.0125", 80.0},
                        {"0.007", 1.0 / 0.007}};
  for (const Case& c : cases) {
    Motion m;
    ASSERT_TRUE(Read(Replace(kTwoBone, "Frame Time: 0.01",
                             std::string("Frame Time: ") + c.frame_time),
                     &m)
                    .ok());
    EXPECT_DOUBLE_EQ(m.fps, c.fps) << c.frame_time;
  }
}

TEST(BvhReaderTest, ParseKeepsSkeletonAndRawValues) {
  BvhData bvh;
  ASSERT_TRUE(ParseBvh(kTwoBone, "src.bvh", &bvh).ok());
  ASSERT_EQ(bvh.joints.size(), 4u);
  EXPECT_EQ(bvh.num_channels, 9);
  EXPECT_EQ(bvh.frames, 2);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.01);
  EXPECT_TRUE(bvh.joints[3].end_site);
  EXPECT_EQ(bvh.joints[3].parent, 2);
  EXPECT_EQ(bvh.joints[1].first_channel, 6);
  EXPECT_EQ(bvh.joints[1].channels[0], Channel::kZrotation);
  EXPECT_EQ(bvh.values.size(), 18u);
  EXPECT_EQ(bvh.values[8], 90.0);
  EXPECT_EQ(PointNames(bvh),
            (std::vector<std::string>{"root", "child", "tip"}));
}

struct ErrorCase {
  std::string text;
  std::string message;  // expected in the error message
};

// Broken data rows, frame counts and frame times of kTwoBone.
std::vector<ErrorCase> MotionErrorCases() {
  const std::string t = kTwoBone;
  const int row0 = LineOf(t, "1 2 3 90");
  const int row1 = row0 + 1;
  return {
      {Replace(t, "1 2 3 90 0 0 0 0 90", "1 2 3 90 0 0 0 0"),
       "src.bvh:" + std::to_string(row0) + ": expected 9 values, got 8"},
      {Replace(t, "1 2 3 90 0 0 0 0 90", "1 2 3 90 0 0 0 0 90 7"),
       "src.bvh:" + std::to_string(row0) + ": expected 9 values, got 10"},
      {Replace(t, "0 0 0 0 0 0 0 0 0", "0 0 0 abc 0 0 0 0 0"),
       "src.bvh:" + std::to_string(row1) + ": bad number 'abc'"},
      {Replace(t, "0 0 0 0 0 0 0 0 0", "0 0 0 1.5x 0 0 0 0 0"),
       "src.bvh:" + std::to_string(row1) + ": bad number '1.5x'"},
      {Replace(t, "0 0 0 0 0 0 0 0 0", "0 0 0 nan 0 0 0 0 0"),
       "src.bvh:" + std::to_string(row1) + ": non-finite value 'nan'"},
      {Replace(t, "0 0 0 0 0 0 0 0 0", "0 0 -inf 0 0 0 0 0 0"),
       "src.bvh:" + std::to_string(row1) + ": non-finite value '-inf'"},
      {Replace(t, "0 0 0 0 0 0 0 0 0", "0 0 1e999 0 0 0 0 0 0"),
       "src.bvh:" + std::to_string(row1) + ": value out of range '1e999'"},
      {Replace(t, "Frames: 2", "Frames: 3"),
       "src.bvh:" + std::to_string(row1) +
           ": Frames: says 3 but the file has 2 data rows"},
      {Replace(t, "Frames: 2", "Frames: 1"),
       "src.bvh:" + std::to_string(row1) + ": more data rows than Frames: 1"},
      {Replace(t, "Frames: 2", "Frames: 0"),
       "src.bvh:" + std::to_string(LineOf(t, "Frames:")) +
           ": no frames (Frames: 0)"},
      {Replace(t, "Frames: 2", "Frames: -4"),
       "src.bvh:" + std::to_string(LineOf(t, "Frames:")) +
           ": expected a frame count, got '-4'"},
      {Replace(t, "Frame Time: 0.01\n", ""),
       "src.bvh:" + std::to_string(LineOf(t, "Frame Time")) +
           ": missing 'Frame Time:'"},
      {Replace(t, "Frame Time: 0.01", "Frame Time: 0"),
       "src.bvh:" + std::to_string(LineOf(t, "Frame Time")) +
           ": Frame Time must be > 0, got '0'"},
      {Replace(t, "Frame Time: 0.01", "Frame Time: -0.01"),
       ": Frame Time must be > 0, got '-0.01'"},
      {Replace(t, "Frame Time: 0.01", "Frame Time: nan"),
       ": expected a frame time in seconds, got 'nan'"},
  };
}

// Broken hierarchies and headers.
std::vector<ErrorCase> HierarchyErrorCases() {
  const std::string t = kTwoBone;
  return {
      {Replace(t, "OFFSET 0 10 0", "OFSET 0 10 0"),
       "src.bvh:" + std::to_string(LineOf(t, "OFFSET 0 10 0")) +
           ": unknown keyword 'OFSET'"},
      {Replace(t, "Xrotation\n  JOINT child", "Wrotation\n  JOINT child"),
       "src.bvh:" + std::to_string(LineOf(t, "CHANNELS 6")) +
           ": unknown channel 'Wrotation'"},
      {Replace(t, "CHANNELS 0", "CHANNELS 7"),
       ": expected a channel count 0..6, got '7'"},
      {Replace(t, "Zrotation Yrotation Xrotation\n    JOINT",
               "Zrotation Zrotation Xrotation\n    JOINT"),
       ": duplicate channel 'Zrotation'"},
      {Replace(t, "OFFSET 0 10 0", "OFFSET 0 ten 0"),
       ": expected an OFFSET value, got 'ten'"},
      {Replace(t, "      }\n    }\n  }\n}\nMOTION",
               "      }\n    }\n  }\nMOTION"),
       "src.bvh:" + std::to_string(LineOf(t, "MOTION") - 1) +
           ": MOTION before 'root' (line 2) is closed"},
      {Replace(t, "}\nMOTION", "}\n}\nMOTION"), ": unmatched '}'"},
      {Replace(t, "HIERARCHY", "HIERARCHIE"),
       "src.bvh:1: expected HIERARCHY, got 'HIERARCHIE'"},
      {"", "src.bvh:1: empty file, expected HIERARCHY"},
      {std::string("\x01\xff{x", 4),
       "src.bvh:1: expected HIERARCHY, got '\\x01\\xff'"},
      {"HIERARCHY\nROOT r\n{\n", "src.bvh:4: unexpected end of file"},
      {"HIERARCHY\nMOTION\nFrames: 1\n", "src.bvh:2: no ROOT before MOTION"},
      {Replace(t, "End Site", "End Sight"), ": expected 'Site' after 'End'"},
      {Replace(t, "      CHANNELS 0\n",
               "      CHANNELS 0\n      OFFSET 1 1 1\n"),
       ": second OFFSET for 'tip'"},
      {Replace(t, "        OFFSET 0 0 1\n", "        CHANNELS 0\n"),
       ": CHANNELS inside an End Site"},
      {Replace(t, "Frame Time: 0.01", "Frame Time: 0.01 1 2 3"),
       ": unexpected text after Frame Time"},
  };
}

TEST(BvhReaderTest, ErrorsNameSourceAndLine) {
  std::vector<ErrorCase> cases = MotionErrorCases();
  const std::vector<ErrorCase> more = HierarchyErrorCases();
  cases.insert(cases.end(), more.begin(), more.end());
  for (const ErrorCase& c : cases) {
    const std::string message = ErrorOf(c.text);
    EXPECT_NE(message.find(c.message), std::string::npos)
        << "got: " << message << "\nwant: " << c.message;
    EXPECT_EQ(message.rfind("src.bvh:", 0), 0u) << message;
  }
}

TEST(BvhReaderTest, TrailingBlankLinesAndMissingFinalNewlineAreFine) {
  Motion m;
  ASSERT_TRUE(Read(std::string(kTwoBone) + "\n\n   \n\t\n", &m).ok());
  EXPECT_EQ(m.frames(), 2);
  std::string no_newline = kTwoBone;
  no_newline.pop_back();
  ASSERT_TRUE(Read(no_newline, &m).ok());
  EXPECT_EQ(m.frames(), 2);
  ExpectPoint(m, 1, 2, {100, 20, 0});
}

TEST(BvhReaderTest, HeaderLabelSpacingVariants) {
  for (const char* header :
       {"Frames:2\nFrame Time:0.01", "Frames : 2\nFrame Time : 0.01",
        "Frames :2\nFrame\tTime :0.01"}) {
    Motion m;
    const Status s =
        Read(Replace(kTwoBone, "Frames: 2\nFrame Time: 0.01", header), &m);
    ASSERT_TRUE(s.ok()) << header << ": " << s.ToString();
    EXPECT_EQ(m.frames(), 2);
    EXPECT_EQ(m.fps, 100.0);
  }
}

TEST(BvhReaderTest, HugeFramesClaimDoesNotAllocate) {
  const std::string message =
      ErrorOf(Replace(kTwoBone, "Frames: 2", "Frames: 2000000000"));
  EXPECT_NE(message.find("Frames: says 2000000000 but the file has 2"),
            std::string::npos)
      << message;
}

// A skeleton of two legs (each `leg` long, straight down) and a spine of
// `leg` / 2 up, in file units.
BvhData Biped(double leg) {
  BvhData bvh;
  Joint root;
  root.name = "Hips";
  bvh.joints.push_back(root);
  for (double side : {-1.0, 1.0}) {
    Joint hip;
    hip.name = "hip";
    hip.parent = 0;
    hip.offset = Eigen::Vector3d(side * 0.1 * leg, 0, 0);
    bvh.joints.push_back(hip);
    Joint foot;
    foot.name = "foot";
    foot.parent = static_cast<int>(bvh.joints.size()) - 1;
    foot.offset = Eigen::Vector3d(0, -leg, 0);
    bvh.joints.push_back(foot);
  }
  Joint head;
  head.name = "head";
  head.parent = 0;
  head.offset = Eigen::Vector3d(0, leg / 2, 0);
  bvh.joints.push_back(head);
  return bvh;
}

TEST(BvhReaderTest, InferUnitScaleFromSkeletonSize) {
  EXPECT_DOUBLE_EQ(InferUnitScaleMm(Biped(0.9)), 1000.0);        // metres
  EXPECT_DOUBLE_EQ(InferUnitScaleMm(Biped(17.0)), 25.4 / 0.45);  // CMU
  EXPECT_DOUBLE_EQ(InferUnitScaleMm(Biped(36.0)), 25.4);         // inches
  EXPECT_DOUBLE_EQ(InferUnitScaleMm(Biped(90.0)), 10.0);         // cm
  EXPECT_DOUBLE_EQ(InferUnitScaleMm(Biped(900.0)), 1.0);         // mm
  EXPECT_DOUBLE_EQ(InferUnitScaleMm(Biped(0.0)), 1.0);
}

// Sum of distances between consecutive named joints in frame `f`.
double ChainLength(const Motion& m, const std::vector<std::string>& chain,
                   int f) {
  double sum = 0;
  for (size_t i = 0; i + 1 < chain.size(); ++i) {
    const auto a =
        std::find(m.point_names.begin(), m.point_names.end(), chain[i]) -
        m.point_names.begin();
    const auto b =
        std::find(m.point_names.begin(), m.point_names.end(), chain[i + 1]) -
        m.point_names.begin();
    EXPECT_LT(a, m.points()) << chain[i];
    EXPECT_LT(b, m.points()) << chain[i + 1];
    if (a >= m.points() || b >= m.points()) return NAN;
    sum += (m.positions.row(f).segment<3>(3 * a) -
            m.positions.row(f).segment<3>(3 * b))
               .norm();
  }
  return sum;
}

// cgspeed CMU joints from the left toe up to the head.
std::vector<std::string> ToeToHeadChain() {
  return {"LeftToe",   "LeftAnkle", "LeftKnee",  "LeftHip",
          "LHipJoint", "Hips",      "lowerback", "Chest",
          "Chest2",    "lowerneck", "Neck",      "Head"};
}

TEST(BvhReaderTest, RealCmuFile) {
  MOTIONDB_REQUIRE_DATA();
  const std::string path =
      testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh");
  Motion m;
  const Status s = ReadMotionFile(path, ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.name, "131_01");
  EXPECT_EQ(m.source_file, "131_01.bvh");
  EXPECT_EQ(m.source_format, "bvh");
  EXPECT_EQ(m.frames(), 994);
  EXPECT_EQ(m.points(), 31);
  EXPECT_EQ(m.positions.cols(), 93);
  EXPECT_EQ(m.fps, 120.0);
  EXPECT_TRUE(m.positions.allFinite());
  EXPECT_EQ(m.point_names.front(), "Hips");
  EXPECT_EQ(m.point_names.back(), "RThumb");
  for (int p = 0; p < m.points(); ++p) {
    EXPECT_GE(m.point_parts[p], 0) << m.point_names[p];
  }
  // Parents follow the hierarchy, End Sites skipped.
  ASSERT_EQ(m.point_parents.size(), 31u);
  EXPECT_EQ(m.point_parents[0], -1);
  const std::vector<std::string> chain_names = ToeToHeadChain();
  for (size_t i = 0; i + 1 < chain_names.size(); ++i) {
    const auto at = [&](const std::string& name) {
      return std::find(m.point_names.begin(), m.point_names.end(), name) -
             m.point_names.begin();
    };
    // Below Hips (index 5) the chain climbs to the root, above it leaves it.
    const auto lower = at(chain_names[i]), upper = at(chain_names[i + 1]);
    if (i < 5) {
      EXPECT_EQ(m.point_parents[lower], upper) << chain_names[i];
    } else {
      EXPECT_EQ(m.point_parents[upper], lower) << chain_names[i + 1];
    }
  }
  // Toe-to-head joint chain, rigid: about 25.8 CMU units = 1.46 m (the
  // head End Site adds another 9 cm). Y is up.
  const double chain = ChainLength(m, ToeToHeadChain(), 0);
  EXPECT_GT(chain, 1300.0);
  EXPECT_LT(chain, 1900.0);
  EXPECT_NEAR(ChainLength(m, ToeToHeadChain(), 500), chain, 1e-6);
  const int head = static_cast<int>(
      std::find(m.point_names.begin(), m.point_names.end(), "Head") -
      m.point_names.begin());
  double max_head = 0;
  for (int f = 0; f < m.frames(); ++f) {
    max_head = std::max(max_head, m.positions(f, 3 * head + 1));
  }
  EXPECT_GT(max_head, 1200.0);
  EXPECT_LT(max_head, 1900.0);
}

TEST(BvhReaderTest, MetreScaledCopyGivesTheSameSkeleton) {
  MOTIONDB_REQUIRE_DATA();
  Motion cmu, metres;
  ASSERT_TRUE(
      ReadMotionFile(testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh"),
                     ReadOptions(), &cmu)
          .ok());
  const Status s = ReadMotionFile(
      testing_util::DataPath("cmu_bvh_bvh11_131/scaled_131_01.bvh"),
      ReadOptions(), &metres);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(metres.frames(), 995);
  EXPECT_EQ(metres.fps, 120.0);
  ASSERT_EQ(metres.point_names, cmu.point_names);
  const double a = ChainLength(cmu, ToeToHeadChain(), 0);
  const double b = ChainLength(metres, ToeToHeadChain(), 0);
  EXPECT_NEAR(b / a, 1.0, 0.02);
  // Frame 0 is the same pose; the copy keeps 6 decimals of metres.
  EXPECT_LT(
      (cmu.positions.row(0) - metres.positions.row(0)).cwiseAbs().maxCoeff(),
      1.0);
}

TEST(BvhReaderTest, ExplicitUnitScaleOverridesInference) {
  MOTIONDB_REQUIRE_DATA();
  ReadOptions raw;
  raw.unit_scale_mm = 1.0;
  Motion a, b;
  ASSERT_TRUE(
      ReadMotionFile(testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh"),
                     raw, &a)
          .ok());
  ASSERT_TRUE(
      ReadMotionFile(testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh"),
                     ReadOptions(), &b)
          .ok());
  EXPECT_NEAR(a.positions(0, 0), 5.23, 1e-9);  // root Xposition, frame 0
  EXPECT_NEAR(b.positions(0, 0), 5.23 * 25.4 / 0.45, 1e-9);
}

TEST(BvhReaderTest, RealFileErrorNamesFileAndLine) {
  MOTIONDB_REQUIRE_DATA();
  std::string bytes;
  ASSERT_TRUE(
      ReadFileBytes(testing_util::DataPath("cmu_bvh_bvh11_131/131_01.bvh"),
                    &bytes)
          .ok());
  // Drop the last value of the first frame (line 188).
  const size_t motion = bytes.find("Frame Time:");
  const size_t row_end = bytes.find('\n', bytes.find('\n', motion) + 1);
  const size_t last_space = bytes.rfind(' ', row_end);
  bytes.erase(last_space, row_end - last_space);
  Motion m;
  const Status s = ParseMotion(bytes, "131_01.bvh", ReadOptions(), &m);
  EXPECT_EQ(s.message(), "131_01.bvh:188: expected 96 values, got 95");
}

}  // namespace
}  // namespace bvh
}  // namespace motiondb
