// ASF skeleton parsing (ParseAsf) and the ASF sniffing test.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/io/asf_amc_reader.h"
#include "core/io/reader_util.h"

namespace motiondb {
namespace asf {

namespace {

using reader_util::ParseFiniteDouble;
using reader_util::ParseInt64;
using reader_util::Quote;
using reader_util::SplitWhitespace;

using reader_util::kDegToRad;

bool ParseDof(std::string_view token, Dof* dof) {
  static constexpr std::pair<const char*, Dof> kNames[] = {
      {"rx", Dof::kRx}, {"ry", Dof::kRy}, {"rz", Dof::kRz}, {"tx", Dof::kTx},
      {"ty", Dof::kTy}, {"tz", Dof::kTz}, {"l", Dof::kL},
  };
  for (const auto& [name, value] : kNames) {
    if (EqualsIgnoreCase(token, name)) {
      *dof = value;
      return true;
    }
  }
  return false;
}

// "XYZ", "zyx", ...: a permutation of X, Y, Z; stored upper case.
bool ParseAxisOrder(std::string_view token, std::string* order) {
  if (token.size() != 3) return false;
  std::string up(token);
  for (char& c : up) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  std::string sorted = up;
  std::sort(sorted.begin(), sorted.end());
  if (sorted != "XYZ") return false;
  *order = up;
  return true;
}


class AsfParser {
 public:
  // `degrees`: the file's angle unit (every angle is converted on sight).
  AsfParser(std::string_view text, std::string_view source, bool degrees)
      : reader_(text), source_(source), degrees_(degrees) {}

  AsfParser(const AsfParser&) = delete;
  AsfParser& operator=(const AsfParser&) = delete;

  Status Parse(Skeleton* out) {
    std::string_view raw;
    while (reader_.Next(&raw)) {
      const int line = reader_.line();
      std::string_view text = Trim(raw);
      if (text.empty() || text[0] == '#') continue;
      std::vector<std::string_view> tok = SplitWhitespace(text);
      if (tok[0][0] == ':') {
        MOTIONDB_RETURN_IF_ERROR(SectionKeyword(&tok, line, out));
      } else {
        MOTIONDB_RETURN_IF_ERROR(SectionLine(tok, line, out));
      }
    }
    const int last = std::max(1, reader_.line());
    if (in_bone_) {
      return Error(bone_.line, "bone without 'end' at the end of the file");
    }
    if (!saw_bonedata_ && !saw_hierarchy_) {
      return Error(last, "not an ASF file: no :bonedata or :hierarchy section");
    }
    if (!saw_hierarchy_) return Error(last, "missing :hierarchy section");
    if (in_hierarchy_block_) {
      return Error(last, ":hierarchy without 'end' at the end of the file");
    }
    if (!root_order_set_) {
      out->root_order = {Dof::kTx, Dof::kTy, Dof::kTz,
                         Dof::kRx, Dof::kRy, Dof::kRz};
    }
    return Link(hierarchy_lines_, hierarchy_line_numbers_, out);
  }

 private:
  enum class Section { kNone, kUnits, kRoot, kBonedata, kHierarchy, kOther };

  // A ':keyword' line: starts a section (":units" may carry values).
  Status SectionKeyword(std::vector<std::string_view>* tok, int line,
                        Skeleton* out) {
    if (in_bone_) {
      return Error(line, "section " + Quote((*tok)[0]) +
                             " inside the bone that begins on line " +
                             std::to_string(bone_.line) + " (missing 'end')");
    }
    in_limits_ = false;
    const std::string_view key = (*tok)[0];
    if (EqualsIgnoreCase(key, ":units")) {
      section_ = Section::kUnits;
      tok->erase(tok->begin());
      if (!tok->empty()) MOTIONDB_RETURN_IF_ERROR(UnitsLine(*tok, line, out));
    } else if (EqualsIgnoreCase(key, ":root")) {
      section_ = Section::kRoot;
    } else if (EqualsIgnoreCase(key, ":bonedata")) {
      section_ = Section::kBonedata;
      saw_bonedata_ = true;
    } else if (EqualsIgnoreCase(key, ":hierarchy")) {
      section_ = Section::kHierarchy;
      saw_hierarchy_ = true;
    } else if (EqualsIgnoreCase(key, ":name")) {
      section_ = Section::kOther;
      if (tok->size() > 1) out->name = std::string((*tok)[1]);
    } else {
      section_ = Section::kOther;  // :version, :documentation, :skin ...
    }
    return Status::OK();
  }

  // A line inside the current section.
  Status SectionLine(const std::vector<std::string_view>& tok, int line,
                     Skeleton* out) {
    switch (section_) {
      case Section::kNone:
        return Error(line,
                     "expected an ASF keyword such as ':version' or "
                     "':root', got " +
                         Quote(tok[0]));
      case Section::kOther:
        break;
      case Section::kUnits:
        return UnitsLine(tok, line, out);
      case Section::kRoot:
        return RootLine(tok, line, &root_order_set_, out);
      case Section::kBonedata:
        return BonedataLine(tok, line, out);
      case Section::kHierarchy:
        return HierarchyLine(tok, line);
    }
    return Status::OK();
  }

  Status BonedataLine(const std::vector<std::string_view>& tok, int line,
                      Skeleton* out) {
    if (!in_bone_) {
      if (!EqualsIgnoreCase(tok[0], "begin")) {
        return Error(line,
                     "expected 'begin' in :bonedata, got " + Quote(tok[0]));
      }
      in_bone_ = true;
      bone_ = Bone();
      bone_.line = line;
      return Status::OK();
    }
    if (in_limits_ && tok[0][0] == '(') {
      return LimitValues(tok, 0, line, limits_);
    }
    in_limits_ = false;
    if (EqualsIgnoreCase(tok[0], "begin")) {
      return Error(line, "'begin' inside the bone that begins on line " +
                             std::to_string(bone_.line) + " (missing 'end')");
    }
    if (EqualsIgnoreCase(tok[0], "end")) {
      MOTIONDB_RETURN_IF_ERROR(FinishBone(line, &bone_, out));
      in_bone_ = false;
      return Status::OK();
    }
    if (EqualsIgnoreCase(tok[0], "limits")) {
      in_limits_ = true;
      limits_ = &bone_.limits;
      return LimitValues(tok, 1, line, limits_);
    }
    return BoneLine(tok, line, &bone_);
  }

  Status HierarchyLine(const std::vector<std::string_view>& tok, int line) {
    if (!in_hierarchy_block_) {
      if (!EqualsIgnoreCase(tok[0], "begin")) {
        return Error(line,
                     "expected 'begin' in :hierarchy, got " + Quote(tok[0]));
      }
      in_hierarchy_block_ = true;
      return Status::OK();
    }
    if (EqualsIgnoreCase(tok[0], "end")) {
      in_hierarchy_block_ = false;
      section_ = Section::kOther;
      return Status::OK();
    }
    std::vector<std::string> names;
    for (std::string_view t : tok) names.emplace_back(t);
    hierarchy_lines_.push_back(std::move(names));
    hierarchy_line_numbers_.push_back(line);
    return Status::OK();
  }

  Status Error(int line, const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ":" +
                                   std::to_string(line) + ": " + message);
  }

  // `count` numbers after tok[0].
  Status Numbers(const std::vector<std::string_view>& tok, size_t count,
                 int line, double* values) const {
    if (tok.size() < count + 1) {
      return Error(line, "expected " + std::to_string(count) +
                             " numbers after " + Quote(tok[0]));
    }
    for (size_t i = 0; i < count; ++i) {
      if (!ParseFiniteDouble(tok[i + 1], &values[i])) {
        return Error(line, "expected a number after " + Quote(tok[0]) +
                               ", got " + Quote(tok[i + 1]));
      }
    }
    return Status::OK();
  }

  Status UnitsLine(const std::vector<std::string_view>& tok, int line,
                   Skeleton* out) {
    for (size_t i = 0; i + 1 < tok.size(); i += 2) {
      const std::string_view key = tok[i];
      const std::string_view value = tok[i + 1];
      if (EqualsIgnoreCase(key, "angle")) {
        if (EqualsIgnoreCase(value, "deg") ||
            EqualsIgnoreCase(value, "degree") ||
            EqualsIgnoreCase(value, "degrees")) {
          out->degrees = true;
        } else if (EqualsIgnoreCase(value, "rad") ||
                   EqualsIgnoreCase(value, "radian") ||
                   EqualsIgnoreCase(value, "radians")) {
          out->degrees = false;
        } else {
          return Error(line,
                       "angle unit must be deg or rad, got " + Quote(value));
        }
      } else if (EqualsIgnoreCase(key, "length") ||
                 EqualsIgnoreCase(key, "mass")) {
        double v = 0.0;
        if (!ParseFiniteDouble(value, &v) || !(v > 0.0)) {
          return Error(line, std::string(key) +
                                 " unit must be a positive number, got " +
                                 Quote(value));
        }
        (EqualsIgnoreCase(key, "length") ? out->length_unit : out->mass) = v;
      }
      // Other unit keys are ignored.
    }
    if (tok.size() % 2 != 0) {
      return Error(line, "expected a value after " + Quote(tok.back()));
    }
    return Status::OK();
  }

  Status RootLine(const std::vector<std::string_view>& tok, int line,
                  bool* order_set, Skeleton* out) {
    const std::string_view key = tok[0];
    if (EqualsIgnoreCase(key, "order")) {
      out->root_order.clear();
      for (size_t i = 1; i < tok.size(); ++i) {
        Dof d;
        if (!ParseDof(tok[i], &d) || d == Dof::kL) {
          return Error(line, "unknown root channel " + Quote(tok[i]) +
                                 " (expected TX TY TZ RX RY RZ)");
        }
        if (std::find(out->root_order.begin(), out->root_order.end(), d) !=
            out->root_order.end()) {
          return Error(line, "duplicate root channel " + Quote(tok[i]));
        }
        out->root_order.push_back(d);
      }
      *order_set = true;
    } else if (EqualsIgnoreCase(key, "axis")) {
      if (tok.size() < 2 || !ParseAxisOrder(tok[1], &out->root_axis)) {
        return Error(line,
                     "expected a rotation order such as XYZ after "
                     "'axis'");
      }
    } else if (EqualsIgnoreCase(key, "position")) {
      double v[3];
      MOTIONDB_RETURN_IF_ERROR(Numbers(tok, 3, line, v));
      out->root_position = Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (EqualsIgnoreCase(key, "orientation")) {
      double v[3];
      MOTIONDB_RETURN_IF_ERROR(Numbers(tok, 3, line, v));
      out->root_orientation = Eigen::Vector3d(v[0], v[1], v[2]) * angle_scale();
    }
    // Unknown root keys are ignored.
    return Status::OK();
  }

  Status BoneLine(const std::vector<std::string_view>& tok, int line,
                  Bone* bone) {
    const std::string_view key = tok[0];
    if (EqualsIgnoreCase(key, "id")) {
      int64_t id = 0;
      if (tok.size() < 2 || !ParseInt64(tok[1], &id) || id < 0 ||
          id > std::numeric_limits<int>::max()) {
        return Error(line, "expected a bone id after 'id'");
      }
      bone->id = static_cast<int>(id);
    } else if (EqualsIgnoreCase(key, "name")) {
      if (tok.size() < 2)
        return Error(line, "expected a bone name after 'name'");
      bone->name = std::string(tok[1]);
    } else if (EqualsIgnoreCase(key, "direction")) {
      double v[3];
      MOTIONDB_RETURN_IF_ERROR(Numbers(tok, 3, line, v));
      bone->direction = Eigen::Vector3d(v[0], v[1], v[2]);
      has_direction_ = true;
    } else if (EqualsIgnoreCase(key, "length")) {
      double v = 0.0;
      MOTIONDB_RETURN_IF_ERROR(Numbers(tok, 1, line, &v));
      if (v < 0.0) return Error(line, "negative bone length");
      bone->length = v;
      has_length_ = true;
    } else if (EqualsIgnoreCase(key, "axis")) {
      double v[3];
      MOTIONDB_RETURN_IF_ERROR(Numbers(tok, 3, line, v));
      if (tok.size() >= 5 && !ParseAxisOrder(tok[4], &bone->axis_order)) {
        return Error(line, "expected a rotation order such as XYZ, got " +
                               Quote(tok[4]));
      }
      bone->axis = Eigen::Vector3d(v[0], v[1], v[2]) * angle_scale();
    } else if (EqualsIgnoreCase(key, "dof")) {
      bone->dofs.clear();
      for (size_t i = 1; i < tok.size(); ++i) {
        Dof d;
        if (!ParseDof(tok[i], &d)) {
          return Error(line, "unknown dof " + Quote(tok[i]) +
                                 " (expected rx ry rz tx ty tz l)");
        }
        if (std::find(bone->dofs.begin(), bone->dofs.end(), d) !=
            bone->dofs.end()) {
          return Error(line, "duplicate dof " + Quote(tok[i]));
        }
        bone->dofs.push_back(d);
      }
    }
    // bodymass, cofmass and other keys are ignored.
    return Status::OK();
  }

  double angle_scale() const { return degrees_ ? kDegToRad : 1.0; }

  // "(-160.0 20.0)" pairs from tok[first..]; tokens may split anywhere
  // around the parentheses: "(-160.0", "20.0)", "( -inf", "inf )".
  Status LimitValues(const std::vector<std::string_view>& tok, size_t first,
                     int line, std::vector<std::pair<double, double>>* out) {
    std::string joined;
    for (size_t i = first; i < tok.size(); ++i) {
      joined.append(tok[i]);
      joined.push_back(' ');
    }
    for (char& c : joined) {
      if (c == '(' || c == ')' || c == ',') c = ' ';
    }
    for (std::string_view t : SplitWhitespace(joined)) {
      double v = 0.0;
      if (EqualsIgnoreCase(t, "inf") || EqualsIgnoreCase(t, "+inf")) {
        v = std::numeric_limits<double>::infinity();
      } else if (EqualsIgnoreCase(t, "-inf")) {
        v = -std::numeric_limits<double>::infinity();
      } else if (!ParseFiniteDouble(t, &v)) {
        return Error(line, "bad limit " + Quote(t));
      }
      if (pending_limit_) {
        out->back().second = v;
        pending_limit_ = false;
      } else {
        out->emplace_back(v, v);
        pending_limit_ = true;
      }
    }
    return Status::OK();
  }

  Status FinishBone(int line, Bone* bone, Skeleton* out) {
    if (bone->name.empty()) {
      return Error(bone->line, "bone without a name");
    }
    if (EqualsIgnoreCase(bone->name, "root")) {
      return Error(bone->line, "a bone may not be named 'root'");
    }
    if (by_name_.count(bone->name) != 0) {
      return Error(bone->line, "second bone named " + Quote(bone->name));
    }
    if (!has_direction_ || !has_length_) {
      return Error(line, "bone " + Quote(bone->name) + " has no " +
                             (has_direction_ ? "length" : "direction"));
    }
    const double norm = bone->direction.norm();
    if (norm > 0.0 && std::isfinite(norm)) {
      bone->direction /= norm;
    } else if (norm != 0.0) {
      return Error(bone->line, "bone " + Quote(bone->name) +
                                   " has a direction too large to normalize");
    }
    has_direction_ = has_length_ = false;
    pending_limit_ = false;
    by_name_.emplace(bone->name, static_cast<int>(out->bones.size()));
    out->bones.push_back(std::move(*bone));
    return Status::OK();
  }

  Status Link(const std::vector<std::vector<std::string>>& lines,
              const std::vector<int>& line_numbers, Skeleton* out) {
    const int n = static_cast<int>(out->bones.size());
    std::vector<bool> linked(n, false);
    std::vector<std::vector<int>> children(n + 1);  // index n = root
    for (size_t i = 0; i < lines.size(); ++i) {
      const std::vector<std::string>& names = lines[i];
      const int line = line_numbers[i];
      int parent = -1;
      if (EqualsIgnoreCase(names[0], "root")) {
        parent = n;
      } else {
        auto it = by_name_.find(names[0]);
        if (it == by_name_.end()) {
          return Error(line,
                       "unknown bone " + Quote(names[0]) + " in :hierarchy");
        }
        parent = it->second;
      }
      for (size_t k = 1; k < names.size(); ++k) {
        auto it = by_name_.find(names[k]);
        if (it == by_name_.end()) {
          return Error(
              line, EqualsIgnoreCase(names[k], "root")
                        ? std::string("'root' listed as a child")
                        : "unknown bone " + Quote(names[k]) + " in :hierarchy");
        }
        const int child = it->second;
        if (linked[child]) {
          return Error(line, "bone " + Quote(names[k]) + " has two parents");
        }
        if (child == parent) {
          return Error(line, "bone " + Quote(names[k]) + " is its own parent");
        }
        linked[child] = true;
        out->bones[child].parent = parent == n ? -1 : parent;
        children[parent].push_back(child);
      }
    }
    // Breadth-first from the root: parents before children.
    out->fk_order.clear();
    std::vector<int> queue = children[n];
    for (size_t i = 0; i < queue.size(); ++i) {
      out->fk_order.push_back(queue[i]);
      for (int c : children[queue[i]]) queue.push_back(c);
    }
    for (int b = 0; b < n; ++b) {
      if (!linked[b]) {
        return Error(out->bones[b].line, "bone " + Quote(out->bones[b].name) +
                                             " is not in :hierarchy");
      }
    }
    if (static_cast<int>(out->fk_order.size()) != n) {
      return Error(line_numbers.empty() ? 1 : line_numbers[0],
                   ":hierarchy has a cycle (bones not reachable from root)");
    }
    return Status::OK();
  }

  reader_util::LineReader reader_;
  std::string_view source_;
  std::unordered_map<std::string, int> by_name_;
  bool has_direction_ = false;
  bool has_length_ = false;
  bool degrees_;
  bool pending_limit_ = false;
  // Where Parse is: the section, the bone being read, the :hierarchy lines
  // (linked once every bone is known), and whether "limits" continue on
  // the next line.
  Section section_ = Section::kNone;
  bool in_bone_ = false;
  bool in_hierarchy_block_ = false;
  bool saw_bonedata_ = false;
  bool saw_hierarchy_ = false;
  bool root_order_set_ = false;
  Bone bone_;
  std::vector<std::vector<std::string>> hierarchy_lines_;
  std::vector<int> hierarchy_line_numbers_;
  bool in_limits_ = false;
  std::vector<std::pair<double, double>>* limits_ = nullptr;
};

}  // namespace

Status ParseAsf(std::string_view text, std::string_view source_name,
                Skeleton* skeleton) {
  text = reader_util::StripBom(text);
  // The angle unit applies to every angle in the file, but `:units` comes
  // first in practice; a pre-scan makes the order irrelevant.
  bool degrees = true;
  {
    reader_util::LineReader lines(text);
    std::string_view raw;
    bool in_units = false;
    while (lines.Next(&raw)) {
      std::vector<std::string_view> tok = SplitWhitespace(raw);
      if (tok.empty()) continue;
      if (tok[0][0] == ':') {
        in_units = EqualsIgnoreCase(tok[0], ":units");
        if (!in_units) continue;
        tok.erase(tok.begin());
      }
      if (!in_units) continue;
      for (size_t i = 0; i + 1 < tok.size(); i += 2) {
        if (EqualsIgnoreCase(tok[i], "angle")) {
          degrees = !StartsWithIgnoreCase(tok[i + 1], "rad");
        }
      }
    }
  }
  Skeleton out;
  out.degrees = degrees;
  AsfParser parser(text, source_name, degrees);
  MOTIONDB_RETURN_IF_ERROR(parser.Parse(&out));
  *skeleton = std::move(out);
  return Status::OK();
}

bool LooksLikeAsf(std::string_view text) {
  reader_util::LineReader lines(reader_util::StripBom(text));
  std::string_view raw;
  while (lines.Next(&raw)) {
    const std::string_view t = Trim(raw);
    if (t.empty() || t[0] == '#') continue;
    if (t[0] != ':') return false;  // AMC frame number or bone line
    if (StartsWithIgnoreCase(t, ":bonedata") ||
        StartsWithIgnoreCase(t, ":root") ||
        StartsWithIgnoreCase(t, ":hierarchy") ||
        StartsWithIgnoreCase(t, ":version") ||
        StartsWithIgnoreCase(t, ":units")) {
      return true;
    }
  }
  return false;
}

}  // namespace asf
}  // namespace motiondb
