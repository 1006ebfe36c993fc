#include "core/io/body_part_map.h"

#include <cctype>

namespace motiondb {
namespace {

constexpr size_t kMaxMapBytes = 1 << 20;

bool IsSeparator(char c) {
  return c == ',' || c == ' ' || c == '\t' || c == '\r';
}

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

char Lower(char c) {
  return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
}

}  // namespace

bool MatchesNamePattern(std::string_view pattern, std::string_view name) {
  // Iterative glob match with one backtrack point for the last '*':
  // linear in practice and never recursive (patterns come from users).
  size_t p = 0, n = 0, star = std::string_view::npos, resume = 0;
  while (n < name.size()) {
    if (p < pattern.size() &&
        (pattern[p] == '?' || Lower(pattern[p]) == Lower(name[n]))) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

Status ParseBodyPartMap(const std::string& text, const std::string& source_name,
                        BodyPartMap* map) {
  if (text.size() > kMaxMapBytes) {
    return Status::InvalidArgument(source_name +
                                   ": body-part map larger than 1 MiB");
  }
  BodyPartMap out;
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string_view line(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    const std::string trimmed = Trim(line);
    if (trimmed.empty()) continue;
    const std::string where = source_name + ":" + std::to_string(line_no);
    const size_t colon = trimmed.find(':');
    if (colon == std::string::npos) {
      return Status::InvalidArgument(
          where + ": expected \"PART: NAME ...\" (e.g. \"left_arm: LELB "
                  "LWR*\"), got \"" + trimmed + "\"");
    }
    const std::string part_name = Trim(trimmed.substr(0, colon));
    int part = -1;
    if (part_name != "none" && !ParseBodyPart(part_name, &part)) {
      return Status::InvalidArgument(
          where + ": unknown body part \"" + part_name +
          "\" (expected head, trunk, left_arm, right_arm, left_leg, "
          "right_leg or none)");
    }
    const std::string names = trimmed.substr(colon + 1);
    int added = 0;
    for (size_t i = 0; i < names.size();) {
      while (i < names.size() && IsSeparator(names[i])) ++i;
      size_t j = i;
      while (j < names.size() && !IsSeparator(names[j])) ++j;
      if (j > i) {
        out.rules.push_back({names.substr(i, j - i), part, line_no});
        ++added;
      }
      i = j;
    }
    if (added == 0) {
      return Status::InvalidArgument(where + ": body part \"" + part_name +
                                     "\" lists no joint/marker names");
    }
  }
  *map = std::move(out);
  return Status::OK();
}

int ApplyBodyPartMap(const BodyPartMap& map, Motion* motion) {
  if (motion->point_parts.size() != motion->point_names.size()) {
    AssignBodyParts(motion);
  }
  int matched = 0;
  for (size_t i = 0; i < motion->point_names.size(); ++i) {
    bool any = false;
    for (const BodyPartRule& rule : map.rules) {
      if (MatchesNamePattern(rule.pattern, motion->point_names[i])) {
        motion->point_parts[i] = rule.part;
        any = true;
      }
    }
    matched += any ? 1 : 0;
  }
  return matched;
}

}  // namespace motiondb
