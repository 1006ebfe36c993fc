#include "core/io/body_part_map.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

constexpr int kLeftArm = static_cast<int>(BodyPart::kLeftArm);
constexpr int kRightLeg = static_cast<int>(BodyPart::kRightLeg);

TEST(NamePatternTest, GlobsAreCaseInsensitive) {
  EXPECT_TRUE(MatchesNamePattern("LELB", "lelb"));
  EXPECT_TRUE(MatchesNamePattern("L*", "LWRA"));
  EXPECT_TRUE(MatchesNamePattern("*wr?", "LWRA"));
  EXPECT_TRUE(MatchesNamePattern("ArmL:*", "ArmL:Marker2"));
  EXPECT_TRUE(MatchesNamePattern("*", ""));
  EXPECT_TRUE(MatchesNamePattern("a*b*c", "aXXbYYbc"));
  EXPECT_FALSE(MatchesNamePattern("a*b*c", "aXXbYYbd"));
  EXPECT_FALSE(MatchesNamePattern("LELB", "LELBX"));
  EXPECT_FALSE(MatchesNamePattern("?", ""));
  EXPECT_FALSE(MatchesNamePattern("R*", "LWRA"));
}

TEST(BodyPartMapTest, ParsesRulesInOrder) {
  BodyPartMap map;
  const Status s = ParseBodyPartMap(
      "# studio map\n"
      "none: *\n"
      "\n"
      "left_arm: LSHO, LELB  LWR*   # wrist markers\n"
      "right_leg:RTOE\r\n",
      "studio.map", &map);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(map.rules.size(), 5u);
  EXPECT_EQ(map.rules[0].pattern, "*");
  EXPECT_EQ(map.rules[0].part, -1);
  EXPECT_EQ(map.rules[3].pattern, "LWR*");
  EXPECT_EQ(map.rules[3].part, kLeftArm);
  EXPECT_EQ(map.rules[3].line, 4);
  EXPECT_EQ(map.rules[4].pattern, "RTOE");
  EXPECT_EQ(map.rules[4].part, kRightLeg);
}

TEST(BodyPartMapTest, ErrorsNameFileLineAndProblem) {
  BodyPartMap map;
  Status s = ParseBodyPartMap("left_arm: LELB\nleftarm: LWRA\n", "s.map", &map);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("s.map:2"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("unknown body part \"leftarm\""),
            std::string::npos);
  s = ParseBodyPartMap("\n\nLELB LWRA\n", "s.map", &map);
  EXPECT_NE(s.message().find("s.map:3: expected"), std::string::npos)
      << s.ToString();
  s = ParseBodyPartMap("head:   # nothing\n", "s.map", &map);
  EXPECT_NE(s.message().find("s.map:1: body part \"head\" lists no"),
            std::string::npos)
      << s.ToString();
}

TEST(BodyPartMapTest, LaterRulesWinAndUnmatchedPointsKeepTheirGuess) {
  Motion m;
  m.point_names = {"LELB", "LWRA", "RKNE", "Probe1"};
  AssignBodyParts(&m);
  ASSERT_EQ(m.point_parts[2], static_cast<int>(BodyPart::kRightLeg));
  ASSERT_EQ(m.point_parts[3], -1);
  BodyPartMap map;
  ASSERT_TRUE(
      ParseBodyPartMap("none: L*\nleft_arm: LWRA\nright_arm: probe?\n", "m",
                       &map)
          .ok());
  EXPECT_EQ(ApplyBodyPartMap(map, &m), 3);
  EXPECT_EQ(m.point_parts[0], -1);
  EXPECT_EQ(m.point_parts[1], kLeftArm);
  EXPECT_EQ(m.point_parts[2], static_cast<int>(BodyPart::kRightLeg));
  EXPECT_EQ(m.point_parts[3], static_cast<int>(BodyPart::kRightArm));
}

// A wheelchair-racing capture whose arm markers ("ArmL:Marker1") the
// built-in heuristic cannot place: a map file fixes them when reading.
TEST(BodyPartMapTest, MapFileOverridesGuessWhenReadingRealC3d) {
  MOTIONDB_REQUIRE_DATA();
  const std::string file =
      testing_util::DataPath("kineticstoolkit/kinematics_basket_sprint.c3d");
  Motion plain;
  Status s = ReadMotionFile(file, ReadOptions(), &plain);
  ASSERT_TRUE(s.ok()) << s.ToString();
  const std::string dir = testing_util::MakeTempDir("bodymap");
  const std::string map_path = dir + "/sprint.map";
  std::ofstream(map_path) << "left_arm: ArmL:*\nnone: Wheelchair*\n";
  ReadOptions options;
  options.body_part_map_path = map_path;
  Motion mapped;
  s = ReadMotionFile(file, options, &mapped);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(mapped.points(), plain.points());
  int arm_markers = 0, wheelchair = 0;
  for (int i = 0; i < mapped.points(); ++i) {
    const std::string& name = mapped.point_names[i];
    if (name.rfind("ArmL:", 0) == 0) {
      ++arm_markers;
      EXPECT_EQ(plain.point_parts[i], -1) << name;
      EXPECT_EQ(mapped.point_parts[i], kLeftArm) << name;
    } else if (name.rfind("Wheelchair", 0) == 0) {
      ++wheelchair;
      EXPECT_EQ(mapped.point_parts[i], -1) << name;
    } else {
      EXPECT_EQ(mapped.point_parts[i], plain.point_parts[i]) << name;
    }
  }
  EXPECT_GT(arm_markers, 0);
  EXPECT_GT(wheelchair, 0);

  // A bad map fails the read and names the map file and line.
  std::ofstream(map_path) << "left_arm: ArmL:*\nwheels: Wheelchair*\n";
  s = ReadMotionFile(file, options, &mapped);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find(map_path + ":2: unknown body part \"wheels\""),
            std::string::npos)
      << s.ToString();
  // ParseMotion takes the map's text (it never opens files).
  ReadOptions text_options;
  text_options.body_part_map_text = "left_arm: ArmL:*\n";
  std::string bytes;
  ASSERT_TRUE(ReadFileBytes(file, &bytes).ok());
  ASSERT_TRUE(ParseMotion(bytes, "sprint.c3d", text_options, &mapped).ok());
  for (int i = 0; i < mapped.points(); ++i) {
    if (mapped.point_names[i].rfind("ArmL:", 0) == 0) {
      EXPECT_EQ(mapped.point_parts[i], kLeftArm);
    }
  }
}

}  // namespace
}  // namespace motiondb
