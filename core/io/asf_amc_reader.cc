#include "core/io/asf_amc_reader.h"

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

#include "core/io/reader_util.h"

namespace motiondb {
namespace asf {

namespace {

using reader_util::ParseFiniteDouble;
using reader_util::ParseInt64;
using reader_util::Quote;
using reader_util::SplitWhitespace;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kCmuRate = 120.0;  // CMU AMC files: 120 Hz, not stated
// Upper bound on AMC frames kept in memory (about 30 minutes at 120 Hz
// times ten): protects the server from a tiny file of frame numbers.
constexpr int64_t kMaxFrames = 2000000;

bool IsRotation(Dof d) {
  return d == Dof::kRx || d == Dof::kRy || d == Dof::kRz;
}
bool IsTranslation(Dof d) {
  return d == Dof::kTx || d == Dof::kTy || d == Dof::kTz;
}
int AxisOf(Dof d) {
  switch (d) {
    case Dof::kRx:
    case Dof::kTx:
      return 0;
    case Dof::kRy:
    case Dof::kTy:
      return 1;
    case Dof::kRz:
    case Dof::kTz:
      return 2;
    case Dof::kL:
      return -1;
  }
  return -1;
}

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

Eigen::Matrix3d AxisRotation(int axis, double radians) {
  const double c = std::cos(radians);
  const double s = std::sin(radians);
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  const int a = (axis + 1) % 3;
  const int b = (axis + 2) % 3;
  r(a, a) = c;
  r(a, b) = -s;
  r(b, a) = s;
  r(b, b) = c;
  return r;
}

// Euler angles `angles` (radians, indexed x,y,z) applied in `order`, the
// first letter first: R = R_last * R_mid * R_first.
Eigen::Matrix3d EulerRotation(const Eigen::Vector3d& angles,
                              const std::string& order) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (char c : order) {
    const int axis = c - 'X';
    r = AxisRotation(axis, angles[axis]) * r;
  }
  return r;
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
    enum class Section {
      kNone,
      kUnits,
      kRoot,
      kBonedata,
      kHierarchy,
      kOther
    } section = Section::kNone;
    bool in_bone = false;
    bool in_hierarchy_block = false;
    bool saw_bonedata = false;
    bool saw_hierarchy = false;
    bool root_order_set = false;
    Bone bone;
    std::vector<std::vector<std::string>> hierarchy_lines;
    std::vector<int> hierarchy_line_numbers;
    // The dof count limits must match; limits may continue on next lines.
    bool in_limits = false;
    std::vector<std::pair<double, double>>* limits = nullptr;

    while (reader_.Next(&raw)) {
      const int line = reader_.line();
      std::string_view text = Trim(raw);
      if (text.empty() || text[0] == '#') continue;
      std::vector<std::string_view> tok = SplitWhitespace(text);
      if (tok[0][0] == ':') {
        if (in_bone) {
          return Error(line, "section " + Quote(tok[0]) +
                                 " inside the bone that begins on line " +
                                 std::to_string(bone.line) +
                                 " (missing 'end')");
        }
        in_limits = false;
        const std::string_view key = tok[0];
        if (EqualsIgnoreCase(key, ":units")) {
          section = Section::kUnits;
          tok.erase(tok.begin());
          if (!tok.empty()) MOTIONDB_RETURN_IF_ERROR(UnitsLine(tok, line, out));
        } else if (EqualsIgnoreCase(key, ":root")) {
          section = Section::kRoot;
        } else if (EqualsIgnoreCase(key, ":bonedata")) {
          section = Section::kBonedata;
          saw_bonedata = true;
        } else if (EqualsIgnoreCase(key, ":hierarchy")) {
          section = Section::kHierarchy;
          saw_hierarchy = true;
        } else if (EqualsIgnoreCase(key, ":name")) {
          section = Section::kOther;
          if (tok.size() > 1) out->name = std::string(tok[1]);
        } else {
          section = Section::kOther;  // :version, :documentation, :skin ...
        }
        continue;
      }
      switch (section) {
        case Section::kNone:
          return Error(line,
                       "expected an ASF keyword such as ':version' or "
                       "':root', got " +
                           Quote(tok[0]));
        case Section::kOther:
          break;
        case Section::kUnits:
          MOTIONDB_RETURN_IF_ERROR(UnitsLine(tok, line, out));
          break;
        case Section::kRoot:
          MOTIONDB_RETURN_IF_ERROR(RootLine(tok, line, &root_order_set, out));
          break;
        case Section::kBonedata: {
          if (!in_bone) {
            if (!EqualsIgnoreCase(tok[0], "begin")) {
              return Error(
                  line, "expected 'begin' in :bonedata, got " + Quote(tok[0]));
            }
            in_bone = true;
            bone = Bone();
            bone.line = line;
            break;
          }
          if (in_limits && tok[0][0] == '(') {
            MOTIONDB_RETURN_IF_ERROR(LimitValues(tok, 0, line, limits));
            break;
          }
          in_limits = false;
          if (EqualsIgnoreCase(tok[0], "begin")) {
            return Error(line, "'begin' inside the bone that begins on line " +
                                   std::to_string(bone.line) +
                                   " (missing 'end')");
          }
          if (EqualsIgnoreCase(tok[0], "end")) {
            MOTIONDB_RETURN_IF_ERROR(FinishBone(line, &bone, out));
            in_bone = false;
            break;
          }
          if (EqualsIgnoreCase(tok[0], "limits")) {
            in_limits = true;
            limits = &bone.limits;
            MOTIONDB_RETURN_IF_ERROR(LimitValues(tok, 1, line, limits));
            break;
          }
          MOTIONDB_RETURN_IF_ERROR(BoneLine(tok, line, &bone));
          break;
        }
        case Section::kHierarchy: {
          if (!in_hierarchy_block) {
            if (!EqualsIgnoreCase(tok[0], "begin")) {
              return Error(
                  line, "expected 'begin' in :hierarchy, got " + Quote(tok[0]));
            }
            in_hierarchy_block = true;
            break;
          }
          if (EqualsIgnoreCase(tok[0], "end")) {
            in_hierarchy_block = false;
            section = Section::kOther;
            break;
          }
          std::vector<std::string> names;
          for (std::string_view t : tok) names.emplace_back(t);
          hierarchy_lines.push_back(std::move(names));
          hierarchy_line_numbers.push_back(line);
          break;
        }
      }
    }
    const int last = std::max(1, reader_.line());
    if (in_bone) {
      return Error(bone.line, "bone without 'end' at the end of the file");
    }
    if (!saw_bonedata && !saw_hierarchy) {
      return Error(last, "not an ASF file: no :bonedata or :hierarchy section");
    }
    if (!saw_hierarchy) return Error(last, "missing :hierarchy section");
    if (in_hierarchy_block) {
      return Error(last, ":hierarchy without 'end' at the end of the file");
    }
    if (!root_order_set) {
      out->root_order = {Dof::kTx, Dof::kTy, Dof::kTz,
                         Dof::kRx, Dof::kRy, Dof::kRz};
    }
    return Link(hierarchy_lines, hierarchy_line_numbers, out);
  }

 private:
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

Status ParseAmc(std::string_view text, std::string_view source_name,
                const Skeleton& skeleton, AmcData* amc) {
  text = reader_util::StripBom(text);
  auto error = [&](int line, const std::string& message) {
    return Status::InvalidArgument(std::string(source_name) + ":" +
                                   std::to_string(line) + ": " + message);
  };
  const int nb = static_cast<int>(skeleton.bones.size());
  // Column of the first value of the root (-1) and every bone.
  std::vector<int> first_col(nb);
  int nch = static_cast<int>(skeleton.root_order.size());
  std::unordered_map<std::string_view, int> by_name;
  for (int b = 0; b < nb; ++b) {
    first_col[b] = nch;
    nch += static_cast<int>(skeleton.bones[b].dofs.size());
    by_name.emplace(skeleton.bones[b].name, b);
  }
  // Which columns are rotations (converted to radians).
  std::vector<bool> rotation(nch, false);
  for (size_t k = 0; k < skeleton.root_order.size(); ++k) {
    rotation[k] = IsRotation(skeleton.root_order[k]);
  }
  for (int b = 0; b < nb; ++b) {
    for (size_t k = 0; k < skeleton.bones[b].dofs.size(); ++k) {
      rotation[first_col[b] + k] = IsRotation(skeleton.bones[b].dofs[k]);
    }
  }

  AmcData out;
  out.num_channels = nch;
  bool degrees = skeleton.degrees;
  bool in_frame = false;
  int64_t last_number = 0;
  int last_line = 1;
  reader_util::LineReader lines(text);
  std::string_view raw;
  std::vector<double> row(nch, 0.0);
  auto flush = [&]() {
    out.values.insert(out.values.end(), row.begin(), row.end());
  };
  while (lines.Next(&raw)) {
    const int line = lines.line();
    const std::string_view t = Trim(raw);
    if (t.empty() || t[0] == '#') continue;
    last_line = line;
    if (t[0] == ':') {
      if (in_frame) {
        return error(line, "header keyword " + Quote(t) + " after frame data");
      }
      if (EqualsIgnoreCase(t, ":DEGREES")) {
        degrees = true;
      } else if (EqualsIgnoreCase(t, ":RADIANS")) {
        degrees = false;
      }
      // :FULLY-SPECIFIED and others: nothing to do.
      continue;
    }
    const std::vector<std::string_view> tok = SplitWhitespace(t);
    int64_t number = 0;
    if (tok.size() == 1 && ParseInt64(tok[0], &number)) {
      if (in_frame) {
        if (number != last_number + 1) {
          return error(line, "frame " + std::to_string(number) +
                                 " follows frame " +
                                 std::to_string(last_number) +
                                 " (frame numbers must count up by one)");
        }
        flush();
      } else {
        out.first_frame = static_cast<int>(
            std::clamp<int64_t>(number, std::numeric_limits<int>::min(),
                                std::numeric_limits<int>::max()));
      }
      if (out.frames >= kMaxFrames) {
        return error(line,
                     "more than " + std::to_string(kMaxFrames) + " frames");
      }
      // Bones missing from a frame keep their values, so frames can be
      // short; but a file of bare frame numbers must not explode.
      if ((static_cast<double>(out.frames) + 1.0) * (nch + 3.0 * (nb + 1)) >
          16.0 * static_cast<double>(text.size()) + (1 << 20)) {
        return error(line, "too many frames for the file size (" +
                               std::to_string(out.frames + 1) + " frames of " +
                               std::to_string(nch) + " values from " +
                               std::to_string(text.size()) + " bytes)");
      }
      ++out.frames;
      in_frame = true;
      last_number = number;
      continue;
    }
    if (!in_frame) {
      return error(line, "expected a frame number, got " + Quote(tok[0]));
    }
    int col = 0;
    size_t count = 0;
    if (EqualsIgnoreCase(tok[0], "root")) {
      col = 0;
      count = skeleton.root_order.size();
    } else {
      auto it = by_name.find(tok[0]);
      if (it == by_name.end()) {
        return error(line, "unknown bone " + Quote(tok[0]) +
                               " (not in the ASF skeleton)");
      }
      col = first_col[it->second];
      count = skeleton.bones[it->second].dofs.size();
    }
    if (tok.size() - 1 != count) {
      return error(line, Quote(tok[0]) + " needs " + std::to_string(count) +
                             " values, got " + std::to_string(tok.size() - 1));
    }
    for (size_t k = 0; k < count; ++k) {
      double v = 0.0;
      if (!ParseFiniteDouble(tok[k + 1], &v)) {
        return error(line, "bad number " + Quote(tok[k + 1]));
      }
      if (rotation[col + k] && degrees) v *= kDegToRad;
      row[col + k] = v;
    }
  }
  if (in_frame) flush();
  if (out.frames == 0) {
    return error(last_line, "no frames (expected a frame number line)");
  }
  *amc = std::move(out);
  return Status::OK();
}

namespace {

// Per bone, the frame-independent pieces of the kinematics.
struct BoneKinematics {
  Eigen::Matrix3d c;
  Eigen::Matrix3d c_inv;
  Eigen::Vector3d offset;  // length * direction
};

// Rest pose (all dof values zero) world points: root, then bone ends.
std::vector<Eigen::Vector3d> RestPoints(const Skeleton& s) {
  const int nb = static_cast<int>(s.bones.size());
  std::vector<Eigen::Vector3d> pts(nb + 1);
  pts[0] = s.root_position;
  for (int b : s.fk_order) {
    const Bone& bone = s.bones[b];
    const Eigen::Vector3d& start =
        bone.parent < 0 ? pts[0] : pts[bone.parent + 1];
    pts[b + 1] = start + bone.length * bone.direction;
  }
  return pts;
}

}  // namespace

double InferUnitScaleMm(const Skeleton& skeleton) {
  const std::vector<Eigen::Vector3d> pts = RestPoints(skeleton);
  Eigen::Vector3d lo = pts[0];
  Eigen::Vector3d hi = pts[0];
  for (const Eigen::Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double h = (hi - lo).maxCoeff();
  if (!(h > 0.0) || !std::isfinite(h)) return 25.4 / skeleton.length_unit;
  const double acclaim = 25.4 / skeleton.length_unit;
  const double height_mm = h * acclaim;
  if (height_mm >= 300.0 && height_mm <= 4000.0) return acclaim;
  // Same thresholds as bvh::InferUnitScaleMm.
  if (h < 4.0) return 1000.0;
  if (h < 50.0) return 25.4 / 0.45;
  if (h < 90.0) return 25.4;
  if (h < 400.0) return 10.0;
  return 1.0;
}

std::vector<std::string> PointNames(const Skeleton& skeleton) {
  std::vector<std::string> names;
  names.reserve(skeleton.bones.size() + 1);
  names.push_back("root");
  for (const Bone& b : skeleton.bones) names.push_back(b.name);
  return names;
}

void ComputePositions(const Skeleton& s, const AmcData& amc,
                      double unit_scale_mm, Eigen::MatrixXd* positions) {
  const int nb = static_cast<int>(s.bones.size());
  std::vector<BoneKinematics> kin(nb);
  std::vector<int> first_col(nb);
  int col = static_cast<int>(s.root_order.size());
  for (int b = 0; b < nb; ++b) {
    const Bone& bone = s.bones[b];
    kin[b].c = EulerRotation(bone.axis, bone.axis_order);
    kin[b].c_inv = kin[b].c.transpose();
    kin[b].offset = bone.length * bone.direction;
    first_col[b] = col;
    col += static_cast<int>(bone.dofs.size());
  }
  const Eigen::Matrix3d root_c = EulerRotation(s.root_orientation, s.root_axis);
  const Eigen::Matrix3d root_c_inv = root_c.transpose();
  // Root rotation order: the order its rotation channels are listed in.
  std::string root_rot_order;
  for (Dof d : s.root_order) {
    if (IsRotation(d))
      root_rot_order.push_back(static_cast<char>('X' + AxisOf(d)));
  }

  positions->resize(amc.frames, 3 * (nb + 1));
  std::vector<Eigen::Matrix3d> world(nb);
  std::vector<Eigen::Vector3d> end(nb);
  const size_t nch = static_cast<size_t>(amc.num_channels);
  for (int f = 0; f < amc.frames; ++f) {
    const double* row = amc.values.data() + static_cast<size_t>(f) * nch;
    // Root: AMC translations replace the ASF rest position per axis.
    Eigen::Vector3d root_pos = s.root_position;
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    for (size_t k = 0; k < s.root_order.size(); ++k) {
      const Dof d = s.root_order[k];
      if (IsTranslation(d)) {
        root_pos[AxisOf(d)] = row[k];
      } else if (row[k] != 0.0) {
        m = AxisRotation(AxisOf(d), row[k]) * m;
      }
    }
    const Eigen::Matrix3d root_w = root_c * m * root_c_inv;
    for (int b : s.fk_order) {
      const Bone& bone = s.bones[b];
      const BoneKinematics& k = kin[b];
      Eigen::Matrix3d mb = Eigen::Matrix3d::Identity();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      double stretch = 0.0;
      for (size_t i = 0; i < bone.dofs.size(); ++i) {
        const double v = row[first_col[b] + i];
        const Dof d = bone.dofs[i];
        if (IsRotation(d)) {
          if (v != 0.0) mb = AxisRotation(AxisOf(d), v) * mb;
        } else if (IsTranslation(d)) {
          t[AxisOf(d)] += v;
        } else {
          stretch += v;
        }
      }
      const Eigen::Matrix3d& parent_w =
          bone.parent < 0 ? root_w : world[bone.parent];
      const Eigen::Vector3d& start =
          bone.parent < 0 ? root_pos : end[bone.parent];
      world[b] = parent_w * k.c * mb * k.c_inv;
      Eigen::Vector3d local = k.offset;
      if (stretch != 0.0) local += stretch * bone.direction;
      if (t.x() != 0.0 || t.y() != 0.0 || t.z() != 0.0) local += k.c * t;
      end[b] = start + world[b] * local;
    }
    positions->block<1, 3>(f, 0) = root_pos.transpose() * unit_scale_mm;
    for (int b = 0; b < nb; ++b) {
      positions->block<1, 3>(f, 3 * (b + 1)) =
          end[b].transpose() * unit_scale_mm;
    }
  }
}

namespace {

Status CheckScale(std::string_view source, const ReadOptions& options) {
  if (!std::isfinite(options.unit_scale_mm) || !std::isfinite(options.fps) ||
      options.fps < 0.0) {
    return Status::InvalidArgument(std::string(source) +
                                   ": unit_scale_mm and fps must be finite, "
                                   "fps >= 0");
  }
  return Status::OK();
}

Status Finish(std::string_view source, const Skeleton& skeleton,
              const AmcData& amc, const ReadOptions& options, Motion* motion) {
  const double scale = options.unit_scale_mm > 0.0 ? options.unit_scale_mm
                                                   : InferUnitScaleMm(skeleton);
  Eigen::MatrixXd positions;
  ComputePositions(skeleton, amc, scale, &positions);
  if (!positions.allFinite()) {
    return Status::InvalidArgument(
        std::string(source) +
        ": bone positions overflow (values too large for the unit scale)");
  }
  motion->source_format = "amc";
  motion->fps = options.fps > 0.0 ? options.fps : kCmuRate;
  motion->point_names = PointNames(skeleton);
  motion->positions = std::move(positions);
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace

Status ReadAsfAmc(std::string_view amc_text, std::string_view amc_source,
                  std::string_view asf_text, std::string_view asf_source,
                  const ReadOptions& options, Motion* motion) {
  MOTIONDB_RETURN_IF_ERROR(CheckScale(amc_source, options));
  Skeleton skeleton;
  MOTIONDB_RETURN_IF_ERROR(ParseAsf(asf_text, asf_source, &skeleton));
  AmcData amc;
  MOTIONDB_RETURN_IF_ERROR(ParseAmc(amc_text, amc_source, skeleton, &amc));
  return Finish(amc_source, skeleton, amc, options, motion);
}

Status ReadAsfRestPose(std::string_view asf_text, std::string_view asf_source,
                       const ReadOptions& options, Motion* motion) {
  MOTIONDB_RETURN_IF_ERROR(CheckScale(asf_source, options));
  Skeleton skeleton;
  MOTIONDB_RETURN_IF_ERROR(ParseAsf(asf_text, asf_source, &skeleton));
  AmcData amc;
  amc.frames = 1;
  amc.num_channels = static_cast<int>(skeleton.root_order.size());
  for (const Bone& b : skeleton.bones) {
    amc.num_channels += static_cast<int>(b.dofs.size());
  }
  amc.values.assign(static_cast<size_t>(amc.num_channels), 0.0);
  // The rest pose keeps the ASF root position: no translation channels.
  Skeleton rest = skeleton;
  rest.root_order.erase(std::remove_if(rest.root_order.begin(),
                                       rest.root_order.end(), IsTranslation),
                        rest.root_order.end());
  amc.num_channels -=
      static_cast<int>(skeleton.root_order.size() - rest.root_order.size());
  amc.values.resize(static_cast<size_t>(amc.num_channels));
  return Finish(asf_source, rest, amc, options, motion);
}

}  // namespace asf
}  // namespace motiondb
