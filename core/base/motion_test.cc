#include "core/base/motion.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace motiondb {
namespace {

constexpr int H = static_cast<int>(BodyPart::kHead);
constexpr int T = static_cast<int>(BodyPart::kTrunk);
constexpr int LA = static_cast<int>(BodyPart::kLeftArm);
constexpr int RA = static_cast<int>(BodyPart::kRightArm);
constexpr int LL = static_cast<int>(BodyPart::kLeftLeg);
constexpr int RL = static_cast<int>(BodyPart::kRightLeg);

using Expectations = std::vector<std::pair<std::string, int>>;

void ExpectParts(const Expectations& cases) {
  for (const auto& [name, part] : cases) {
    EXPECT_EQ(GuessBodyPart(name), part)
        << name << ": got " << BodyPartName(GuessBodyPart(name)) << ", want "
        << BodyPartName(part);
  }
}

TEST(BodyPartTest, NamesRoundTrip) {
  const char* names[] = {"head",      "trunk",    "left_arm",
                         "right_arm", "left_leg", "right_leg"};
  for (int i = 0; i < kNumBodyParts; ++i) {
    EXPECT_STREQ(BodyPartName(i), names[i]);
    int part = -1;
    ASSERT_TRUE(ParseBodyPart(names[i], &part));
    EXPECT_EQ(part, i);
  }
  EXPECT_EQ(static_cast<int>(BodyPart::kRightLeg), 5);
  EXPECT_STREQ(BodyPartName(-1), "unknown");
  EXPECT_STREQ(BodyPartName(6), "unknown");
  int part = 42;
  EXPECT_TRUE(ParseBodyPart("Left_Arm", &part));
  EXPECT_EQ(part, LA);
  part = 42;
  EXPECT_FALSE(ParseBodyPart("leftarm", &part));
  EXPECT_FALSE(ParseBodyPart("", &part));
  EXPECT_FALSE(ParseBodyPart("head ", &part));
  EXPECT_EQ(part, 42);
}

TEST(GuessBodyPartTest, CgspeedCmuBvh) {
  // The joints of cmu_bvh_bvh11_131/131_01.bvh plus the other cgspeed
  // release's names (LeftUpLeg, Spine1, LeftHandIndex1, ...).
  ExpectParts({
      {"Hips", T},
      {"LHipJoint", LL},
      {"LeftHip", LL},
      {"LeftUpLeg", LL},
      {"LeftKnee", LL},
      {"LeftLeg", LL},
      {"LeftAnkle", LL},
      {"LeftFoot", LL},
      {"LeftToe", LL},
      {"LeftToeBase", LL},
      {"RHipJoint", RL},
      {"RightHip", RL},
      {"RightUpLeg", RL},
      {"RightKnee", RL},
      {"RightLeg", RL},
      {"RightAnkle", RL},
      {"RightFoot", RL},
      {"RightToe", RL},
      {"RightToeBase", RL},
      {"lowerback", T},
      {"LowerBack", T},
      {"Spine", T},
      {"Spine1", T},
      {"Chest", T},
      {"Chest2", T},
      {"lowerneck", H},
      {"Neck", H},
      {"Neck1", H},
      {"Head", H},
      {"LeftCollar", LA},
      {"LeftShoulder", LA},
      {"LeftArm", LA},
      {"LeftElbow", LA},
      {"LeftForeArm", LA},
      {"LeftWrist", LA},
      {"LeftHand", LA},
      {"lhand", LA},
      {"LFingers", LA},
      {"LeftFingerBase", LA},
      {"LeftHandIndex1", LA},
      {"LThumb", LA},
      {"RightCollar", RA},
      {"RightShoulder", RA},
      {"RightArm", RA},
      {"RightElbow", RA},
      {"RightForeArm", RA},
      {"RightWrist", RA},
      {"RightHand", RA},
      {"rhand", RA},
      {"RFingers", RA},
      {"RightFingerBase", RA},
      {"RightHandIndex1", RA},
      {"RThumb", RA},
  });
}

TEST(GuessBodyPartTest, DazBvh) {
  ExpectParts({
      {"hip", T},      {"abdomen", T},  {"chest", T},     {"neck", H},
      {"head", H},     {"lCollar", LA}, {"lShldr", LA},   {"lForeArm", LA},
      {"lHand", LA},   {"lThigh", LL},  {"lShin", LL},    {"lFoot", LL},
      {"rCollar", RA}, {"rShldr", RA},  {"rForeArm", RA}, {"rHand", RA},
      {"rThigh", RL},  {"rShin", RL},   {"rFoot", RL},    {"lEye", H},
      {"lIndex1", LA}, {"rMid2", RA},   {"lButtock", T},
  });
}

TEST(GuessBodyPartTest, CmuAsfBones) {
  ExpectParts({
      {"root", T},      {"lowerback", T}, {"upperback", T},  {"thorax", T},
      {"lowerneck", H}, {"upperneck", H}, {"head", H},       {"lclavicle", LA},
      {"lhumerus", LA}, {"lradius", LA},  {"lwrist", LA},    {"lhand", LA},
      {"lfingers", LA}, {"lthumb", LA},   {"lhipjoint", LL}, {"lfemur", LL},
      {"ltibia", LL},   {"lfoot", LL},    {"ltoes", LL},     {"rclavicle", RA},
      {"rhumerus", RA}, {"rradius", RA},  {"rwrist", RA},    {"rhand", RA},
      {"rfingers", RA}, {"rthumb", RA},   {"rhipjoint", RL}, {"rfemur", RL},
      {"rtibia", RL},   {"rfoot", RL},    {"rtoes", RL},
  });
}

TEST(GuessBodyPartTest, ViconPlugInGaitMarkers) {
  ExpectParts({
      {"LFHD", H},
      {"RFHD", H},
      {"LBHD", H},
      {"RBHD", H},
      {"C7", T},
      {"T10", T},
      {"CLAV", T},
      {"STRN", T},
      {"RBAK", T},
      {"RBAC", T},
      {"LASI", T},
      {"RASI", T},
      {"LPSI", T},
      {"RPSI", T},
      {"SACR", T},
      {"LFWT", T},
      {"RBWT", T},
      {"LSHO", LA},
      {"LUPA", LA},
      {"LELB", LA},
      {"LFRM", LA},
      {"LWRA", LA},
      {"LWRB", LA},
      {"LFIN", LA},
      {"RSHO", RA},
      {"RUPA", RA},
      {"RELB", RA},
      {"RFRM", RA},
      {"RWRA", RA},
      {"RWRB", RA},
      {"RFIN", RA},
      {"LTHI", LL},
      {"LKNE", LL},
      {"LTIB", LL},
      {"LSHN", LL},
      {"LANK", LL},
      {"LHEE", LL},
      {"LTOE", LL},
      {"LMT5", LL},
      {"RTHI", RL},
      {"RKNE", RL},
      {"RTIB", RL},
      {"RSHN", RL},
      {"RANK", RL},
      {"RHEE", RL},
      {"RTOE", RL},
      {"RMT5", RL},
      // C3D labels carry a subject prefix.
      {"Daniel:LFHD", H},
      {"male:RKNE", RL},
      {"meinard:LWRA", LA},
      {"lfhd", H},
  });
}

TEST(GuessBodyPartTest, GenericHeuristic) {
  ExpectParts({
      // Mixamo, Unreal, Blender, Kinect.
      {"mixamorig:LeftUpLeg", LL},
      {"mixamorig:RightHandThumb2", RA},
      {"mixamorig:HeadTop_End", H},
      {"thigh_l", LL},
      {"calf_r", RL},
      {"ball_l", LL},
      {"upperarm_r", RA},
      {"lowerarm_l", LA},
      {"clavicle_r", RA},
      {"pelvis", T},
      {"spine_03", T},
      {"upper_arm.L", LA},
      {"shin.R", RL},
      {"KneeLeft", LL},
      {"ElbowRight", RA},
      {"SpineShoulder", T},
      {"Armature", -1},
      // OpenSim and MoCap Toolbox marker sets.
      {"R.ASIS", T},
      {"V.Sacral", T},
      {"L.Thigh.Upper", LL},
      {"R.Shank.Front", RL},
      {"L.Midfoot.Sup", LL},
      {"R.Toe.Tip", RL},
      {"Sternum", T},
      {"R.Acromium", RA},
      {"L.Bicep", LA},
      {"R.Wrist.Med", RA},
      {"L.Temple", H},
      {"Top.Head", H},
      {"Head_FL", H},
      {"Shoulder_L", LA},
      {"Elbow_R", RA},
      {"Hip_FL", T},
      {"Hip_BR", T},
      {"Spine", T},
      {"Knee_L", LL},
      // Words and separators.
      {"left knee", LL},
      {"RIGHT_ANKLE", RL},
      {"leftwrist", LA},
      {"Left-Heel", LL},
      {"LtElbow", LA},
      {"RtFoot", RL},
      {"lknee", LL},
      {"rshoulder", RA},
      {"L_Hip", LL},
      {"root_joint", T},
      {"chest2", T},
      {"Waist", T},
      {"TORSO", T},
      {"Jaw", H},
  });
}

TEST(GuessBodyPartTest, MarkerSetCodes) {
  ExpectParts({
      // AMASS/ADTech and Vicon 370 clusters.
      {"RFT1", RL},
      {"LSK3", LL},
      {"RTH2", RL},
      {"RAR1", RA},
      {"LFA2", LA},
      {"PV1", T},
      {"pv4", T},
      // Motion Analysis.
      {"RSHA", RL},
      {"LWRI", LA},
      {"VSAC", T},
      {"RHEA", H},
      {"RKNE_2", RL},
      // PlugInGait segment axes and extras.
      {"LFEO", LL},
      {"A22:RTIP", RL},
      {"Matt:LFOA", LL},
      {"RTOL", RL},
      {"PELO", T},
      {"RCLA", T},
      {"LTRO", LL},
      // Qualisys, Xsens, BTS.
      {"r_suppat", RL},
      {"l_tubtib", LL},
      {"R_TROCH", RL},
      {"pRightASI", T},
      {"pLeftIschialTub", T},
      {"pRightRadialStyloid", RA},
      {"pLeftOlecranon", LA},
      {"pRightGreaterTrochanter", RL},
      {"pRightAuricularis", H},
      {"r mall", RL},
  });
}

TEST(GuessBodyPartTest, UnknownNamesGiveMinusOne) {
  ExpectParts({
      {"", -1},
      {"*0", -1},
      {"marker12", -1},
      {"box_front", -1},
      {"Wrist", -1},  // no side: could be either arm
      {"Toe", -1},
      {"foo:bar", -1},
      {":", -1},
      {"Left", -1},
      {"radius", -1},
      {"L5x", -1},
  });
}

TEST(AssignBodyPartsTest, FillsEveryPoint) {
  Motion m;
  m.point_names = {"Hips", "LeftHand", "mystery", "RTOE"};
  m.point_parts = {9};
  AssignBodyParts(&m);
  EXPECT_EQ(m.point_parts, (std::vector<int>{T, LA, -1, RL}));
}

}  // namespace
}  // namespace motiondb
