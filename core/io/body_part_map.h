// BodyPartMap: a small user file that overrides the built-in body-part
// guess (GuessBodyPart) for named joints/markers.
//
// Format, one rule per line; '#' starts a comment; blank lines are ignored:
//   left_arm: LSHO LELB LWR*      # names separated by spaces or commas
//   none: *Pelvis*                # "none" = no body part (not featured)
// A name is a case-insensitive pattern where '*' matches any run of
// characters and '?' one character. Later rules win, so a first line
// `none: *` makes every point not named afterwards unassigned; points that
// no rule matches keep the built-in guess.
#ifndef MOTIONDB_CORE_IO_BODY_PART_MAP_H_
#define MOTIONDB_CORE_IO_BODY_PART_MAP_H_

#include <string>
#include <string_view>
#include <vector>

#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

struct BodyPartRule {
  std::string pattern;  // as written; matched case-insensitively
  int part = -1;        // BodyPart index, or -1 for "none"
  int line = 0;         // 1-based line in the map file (for messages)
};

struct BodyPartMap {
  std::vector<BodyPartRule> rules;  // in file order; later rules win
};

// Parses map text. InvalidArgument names `source_name`, the line and what
// is wrong (an unknown part, a missing ':', a rule without names).
Status ParseBodyPartMap(const std::string& text, const std::string& source_name,
                        BodyPartMap* map);

// True when `name` matches `pattern` ('*', '?', case-insensitive).
bool MatchesNamePattern(std::string_view pattern, std::string_view name);

// Re-assigns motion->point_parts for every point some rule matches (the
// last matching rule wins). Returns the number of points a rule matched.
int ApplyBodyPartMap(const BodyPartMap& map, Motion* motion);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_BODY_PART_MAP_H_
