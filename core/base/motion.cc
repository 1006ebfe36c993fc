#include "core/base/motion.h"

#include <cctype>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace motiondb {

namespace {

constexpr int kHead = static_cast<int>(BodyPart::kHead);
constexpr int kTrunk = static_cast<int>(BodyPart::kTrunk);
constexpr int kLeftArm = static_cast<int>(BodyPart::kLeftArm);
constexpr int kRightArm = static_cast<int>(BodyPart::kRightArm);
constexpr int kLeftLeg = static_cast<int>(BodyPart::kLeftLeg);
constexpr int kRightLeg = static_cast<int>(BodyPart::kRightLeg);

constexpr const char* kPartNames[kNumBodyParts] = {
    "head", "trunk", "left_arm", "right_arm", "left_leg", "right_leg"};

struct NamedPart {
  const char* name;  // lower case
  int part;
};

// Names that the word heuristic below cannot (or should not) decide:
// Vicon PlugInGait markers are 3-4 letter codes. Lower case; matched after
// lower-casing the point name and dropping any "Subject:" prefix.
constexpr NamedPart kKnownNames[] = {
    // PlugInGait head.
    {"lfhd", kHead},
    {"rfhd", kHead},
    {"lbhd", kHead},
    {"rbhd", kHead},
    {"hedo", kHead},
    {"heda", kHead},
    {"hedl", kHead},
    {"hedp", kHead},
    // PlugInGait trunk and pelvis.
    {"c7", kTrunk},
    {"t10", kTrunk},
    {"clav", kTrunk},
    {"strn", kTrunk},
    {"rbak", kTrunk},
    {"lbak", kTrunk},
    {"rbac", kTrunk},
    {"lbac", kTrunk},
    {"lasi", kTrunk},
    {"rasi", kTrunk},
    {"lpsi", kTrunk},
    {"rpsi", kTrunk},
    {"sacr", kTrunk},
    {"lfwt", kTrunk},
    {"rfwt", kTrunk},
    {"lbwt", kTrunk},
    {"rbwt", kTrunk},
    // PlugInGait arms.
    {"lsho", kLeftArm},
    {"lupa", kLeftArm},
    {"lelb", kLeftArm},
    {"lfrm", kLeftArm},
    {"lwra", kLeftArm},
    {"lwrb", kLeftArm},
    {"lfin", kLeftArm},
    {"lelm", kLeftArm},
    {"rsho", kRightArm},
    {"rupa", kRightArm},
    {"relb", kRightArm},
    {"rfrm", kRightArm},
    {"rwra", kRightArm},
    {"rwrb", kRightArm},
    {"rfin", kRightArm},
    {"relm", kRightArm},
    // PlugInGait legs.
    {"lthi", kLeftLeg},
    {"lkne", kLeftLeg},
    {"lknm", kLeftLeg},
    {"ltib", kLeftLeg},
    {"lshn", kLeftLeg},
    {"lank", kLeftLeg},
    {"lmed", kLeftLeg},
    {"lhee", kLeftLeg},
    {"ltoe", kLeftLeg},
    {"lmt1", kLeftLeg},
    {"lmt5", kLeftLeg},
    {"rthi", kRightLeg},
    {"rkne", kRightLeg},
    {"rknm", kRightLeg},
    {"rtib", kRightLeg},
    {"rshn", kRightLeg},
    {"rank", kRightLeg},
    {"rmed", kRightLeg},
    {"rhee", kRightLeg},
    {"rtoe", kRightLeg},
    {"rmt1", kRightLeg},
    {"rmt5", kRightLeg},
    // Whole-name joints whose words would mislead the heuristic.
    {"hip", kTrunk},   // DAZ root (the pelvis), not a leg joint
    {"hips", kTrunk},  // cgspeed/Mixamo root
};

// Substrings (of the lower-cased name) that identify a region.
constexpr const char* kHeadWords[] = {"head", "neck",  "skull", "jaw",
                                      "eye",  "nose",  "chin",  "temple",
                                      "face", "mouth", "brow"};
constexpr const char* kArmWords[] = {
    "arm",    "hand",   "elbow",    "wrist",  "shoulder", "shldr",
    "finger", "thumb",  "clavicle", "collar", "humer",    "radius",
    "ulna",   "palm",   "bicep",    "tricep", "acromi",   "knuckle",
    "pinky",  "carpal", "scapula",  "deltoid"};
constexpr const char* kLegWords[] = {
    "leg",   "knee",  "ankle",   "foot",     "feet",   "toe",
    "heel",  "thigh", "femur",   "tibia",    "fibula", "shin",
    "shank", "calf",  "malleol", "metatars", "patella"};
constexpr const char* kTrunkWords[] = {
    "spine",    "chest",  "pelvis",   "root",    "back", "torso",   "abdomen",
    "waist",    "thorax", "thoracic", "sternum", "sacr", "lumbar",  "belly",
    "navel",    "asis",   "psis",     "iliac",   "xiph", "buttock", "glute",
    "pectoral", "trunk",  "vertebra", "hip"};
// Whole words (tokens) only: too short or too common as substrings.
constexpr const char* kHeadTokens[] = {"ear", "ears"};
constexpr const char* kArmTokens[] = {"index",  "mid", "middle", "ring",
                                      "little", "fin", "fingers"};
constexpr const char* kLegTokens[] = {"ball"};
constexpr const char* kLeftTokens[] = {"left", "l", "lt", "lft"};
constexpr const char* kRightTokens[] = {"right", "r", "rt", "rgt"};

char Lower(char c) {
  return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
}
bool IsUpper(char c) { return std::isupper(static_cast<unsigned char>(c)); }
bool IsLower(char c) { return std::islower(static_cast<unsigned char>(c)); }
bool IsDigit(char c) { return std::isdigit(static_cast<unsigned char>(c)); }
bool IsAlnum(char c) { return std::isalnum(static_cast<unsigned char>(c)); }

// Splits "LeftHandIndex1" into {"left","hand","index","1"}, "lShldr" into
// {"l","shldr"}, "R.Knee_Lat" into {"r","knee","lat"}; lower case.
std::vector<std::string> Words(std::string_view s) {
  std::vector<std::string> words;
  std::string cur;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (!IsAlnum(c)) {
      if (!cur.empty()) words.push_back(std::move(cur));
      cur.clear();
      continue;
    }
    if (!cur.empty()) {
      const char prev = s[i - 1];
      const bool next_lower = i + 1 < s.size() && IsLower(s[i + 1]);
      bool split = false;
      if (IsDigit(c) != IsDigit(prev)) split = true;
      if (IsUpper(c) && (IsLower(prev) || (IsUpper(prev) && next_lower))) {
        split = true;
      }
      if (split) {
        words.push_back(std::move(cur));
        cur.clear();
      }
    }
    cur.push_back(Lower(c));
  }
  if (!cur.empty()) words.push_back(cur);
  return words;
}

template <size_t N>
bool ContainsAny(std::string_view s, const char* const (&words)[N]) {
  for (const char* w : words) {
    if (s.find(w) != std::string_view::npos) return true;
  }
  return false;
}

template <size_t N>
bool StartsWithAny(std::string_view s, const char* const (&words)[N]) {
  for (const char* w : words) {
    if (s.substr(0, std::string_view(w).size()) == w) return true;
  }
  return false;
}

template <size_t N>
bool AnyTokenIn(const std::vector<std::string>& tokens,
                const char* const (&words)[N]) {
  for (const std::string& t : tokens) {
    for (const char* w : words) {
      if (t == w) return true;
    }
  }
  return false;
}

// Vertebra codes used as marker names ("C7", "T8", "T10").
bool IsVertebraCode(std::string_view s) {
  if (s.size() < 2 || s.size() > 3 || (s[0] != 'c' && s[0] != 't')) {
    return false;
  }
  for (size_t i = 1; i < s.size(); ++i) {
    if (!IsDigit(s[i])) return false;
  }
  return true;
}

// -1 unknown, 0 left, 1 right.
int GuessSide(std::string_view lower, const std::vector<std::string>& words) {
  const bool left = AnyTokenIn(words, kLeftTokens);
  const bool right = AnyTokenIn(words, kRightTokens);
  if (left != right) return left ? 0 : 1;
  if (left && right) return -1;
  const bool has_left = lower.find("left") != std::string_view::npos;
  const bool has_right = lower.find("right") != std::string_view::npos;
  if (has_left != has_right) return has_left ? 0 : 1;
  // A one-letter side prefix glued to a limb word: "lhumerus", "rknee".
  if (!words.empty() && words[0].size() > 1 &&
      (words[0][0] == 'l' || words[0][0] == 'r')) {
    std::string_view rest = std::string_view(words[0]).substr(1);
    if (StartsWithAny(rest, kArmWords) || StartsWithAny(rest, kLegWords) ||
        rest.substr(0, 3) == "hip") {
      return words[0][0] == 'l' ? 0 : 1;
    }
  }
  return -1;
}

}  // namespace

const char* BodyPartName(int part) {
  if (part < 0 || part >= kNumBodyParts) return "unknown";
  return kPartNames[part];
}

bool ParseBodyPart(std::string_view name, int* part) {
  std::string lower;
  lower.reserve(name.size());
  for (char c : name) lower.push_back(Lower(c));
  for (int i = 0; i < kNumBodyParts; ++i) {
    if (lower == kPartNames[i]) {
      *part = i;
      return true;
    }
  }
  return false;
}

namespace {

// The main rules: known names, then words.
int PrimaryGuess(std::string_view point_name) {
  // "Subject:LFHD" (Vicon/C3D label prefixes) and "mixamorig:Hips".
  const size_t colon = point_name.rfind(':');
  if (colon != std::string_view::npos) {
    point_name = point_name.substr(colon + 1);
  }
  std::string lower;
  lower.reserve(point_name.size());
  for (char c : point_name) {
    if (IsAlnum(c)) lower.push_back(Lower(c));
  }
  if (lower.empty()) return -1;
  for (const NamedPart& known : kKnownNames) {
    if (lower == known.name) return known.part;
  }
  if (IsVertebraCode(lower)) return kTrunk;

  const std::vector<std::string> words = Words(point_name);
  // "Armature" (Blender's skeleton object) is not an arm.
  std::string body = lower;
  if (body.rfind("armature", 0) == 0) body.erase(0, 8);

  if (ContainsAny(body, kHeadWords) || AnyTokenIn(words, kHeadTokens)) {
    return kHead;
  }
  const int side = GuessSide(body, words);
  if (side >= 0) {
    if (ContainsAny(body, kArmWords) || AnyTokenIn(words, kArmTokens)) {
      return side == 0 ? kLeftArm : kRightArm;
    }
    if (ContainsAny(body, kLegWords) || AnyTokenIn(words, kLegTokens)) {
      return side == 0 ? kLeftLeg : kRightLeg;
    }
    // A sided "hip" is the leg's hip joint (LeftHip, LHipJoint, lhipjoint);
    // other sided trunk words are pelvis/back markers (L.ASIS, RBack).
    if (body.find("hip") != std::string::npos) {
      return side == 0 ? kLeftLeg : kRightLeg;
    }
    if (ContainsAny(body, kTrunkWords)) return kTrunk;
    return -1;
  }
  // No side: limbs cannot be told apart, but the trunk can (Hips, hip,
  // Spine1, root, Hip_FL pelvis markers).
  if (ContainsAny(body, kTrunkWords)) return kTrunk;
  return -1;
}

// Marker-set codes the word rules miss, tried only when they say nothing.
// A side letter, 2-4 letters, at most 2 digits: RFT1 (foot), LSK2 (shank),
// RTH3 (thigh), RAR1 (upper arm), LFA2 (forearm), RSHA, RWRI, LFEO/RTIP/
// LFOA/RTOL (PlugInGait femur/tibia/foot/toe axes), RCLA, LTRO ...
// Prefixes are matched in the order listed.
constexpr const char* kHeadCodes[] = {"hea", "hd"};
constexpr const char* kTrunkCodes[] = {"asi", "psi", "csi", "cla", "pv",
                                       "pel", "sac", "bak", "bac", "sc"};
constexpr const char* kArmCodes[] = {"sho", "upa", "elb", "frm", "wr",  "fin",
                                     "han", "hnd", "elm", "uar", "lar", "hum",
                                     "rad", "uln", "fa",  "ar"};
constexpr const char* kLegCodes[] = {
    "thi", "th",  "kne", "kn",  "kax", "kd",  "tib", "tb",  "tub", "tt",
    "sha", "shn", "sk",  "ank", "mal", "mma", "lma", "mak", "hee", "cal",
    "toe", "tro", "to",  "mt",  "ft",  "fe",  "ti",  "fo",  "grt", "lfc",
    "mfc", "pm",  "dft", "met", "fib", "pat", "an"};
// Anatomical words (substrings) the main lists lack; limbs need a side.
constexpr const char* kMoreHeadWords[] = {"auricul"};
constexpr const char* kMoreTrunkWords[] = {"spinal", "ischial", "sacral",
                                           "xiphoid", "jugular"};
constexpr const char* kMoreArmWords[] = {"styloid", "olecran", "radial",
                                         "ulnar",   "epicond", "acrom"};
constexpr const char* kMoreLegWords[] = {"troch",   "tubtib", "suppat", "knjnt",
                                         "mall",    "calcan", "fibul",  "patel",
                                         "tuberos", "metatar"};
constexpr const char* kTrunkCodeTokens[] = {"asi", "psi", "csi"};

template <size_t N>
bool CodeStartsWith(std::string_view code, const char* const (&prefixes)[N]) {
  return StartsWithAny(code, prefixes);
}

int FallbackGuess(std::string_view point_name) {
  const size_t colon = point_name.rfind(':');
  if (colon != std::string_view::npos)
    point_name = point_name.substr(colon + 1);
  std::string lower;
  for (char c : point_name) {
    if (IsAlnum(c)) lower.push_back(Lower(c));
  }
  if (lower.empty()) return -1;
  // Codes: [lr] + 2-4 letters + 0-2 digits.
  if (lower.size() >= 3 && (lower[0] == 'l' || lower[0] == 'r')) {
    size_t i = 1;
    while (i < lower.size() &&
           std::isalpha(static_cast<unsigned char>(lower[i])))
      ++i;
    const size_t letters = i - 1;
    size_t digits = 0;
    while (i < lower.size() && IsDigit(lower[i])) {
      ++i;
      ++digits;
    }
    if (i == lower.size() && letters >= 2 && letters <= 4 && digits <= 2) {
      const std::string_view code = std::string_view(lower).substr(1, letters);
      const bool left = lower[0] == 'l';
      if (CodeStartsWith(code, kHeadCodes)) return kHead;
      if (CodeStartsWith(code, kTrunkCodes)) return kTrunk;
      if (CodeStartsWith(code, kArmCodes)) return left ? kLeftArm : kRightArm;
      if (CodeStartsWith(code, kLegCodes)) return left ? kLeftLeg : kRightLeg;
    }
  }
  // Unsided pelvis codes (PELO, PV1, VSAC).
  if (lower.size() <= 6 &&
      (lower.rfind("pel", 0) == 0 || lower.rfind("pv", 0) == 0 ||
       lower.rfind("vsac", 0) == 0)) {
    return kTrunk;
  }
  const std::vector<std::string> words = Words(point_name);
  if (ContainsAny(lower, kMoreHeadWords)) return kHead;
  if (ContainsAny(lower, kMoreTrunkWords) ||
      AnyTokenIn(words, kTrunkCodeTokens)) {
    return kTrunk;
  }
  const int side = GuessSide(lower, words);
  if (side < 0) return -1;
  if (ContainsAny(lower, kMoreArmWords))
    return side == 0 ? kLeftArm : kRightArm;
  if (ContainsAny(lower, kMoreLegWords))
    return side == 0 ? kLeftLeg : kRightLeg;
  return -1;
}

}  // namespace

int GuessBodyPart(std::string_view point_name) {
  const int part = PrimaryGuess(point_name);
  return part >= 0 ? part : FallbackGuess(point_name);
}

void AssignBodyParts(Motion* motion) {
  motion->point_parts.resize(motion->point_names.size());
  for (size_t i = 0; i < motion->point_names.size(); ++i) {
    motion->point_parts[i] = GuessBodyPart(motion->point_names[i]);
  }
}

Status CheckFinitePositions(const Motion& motion) {
  for (int r = 0; r < motion.positions.rows(); ++r)
    for (int c = 0; c < motion.positions.cols(); ++c)
      if (std::isinf(motion.positions(r, c)))
        return Status::InvalidArgument(motion.name + ": frame " + std::to_string(r) + ", point '" +
                                       motion.point_names[c / 3] + "' has an infinite coordinate");
  return Status::OK();
}

}  // namespace motiondb
