#include "core/io/bvh_reader.h"
#include "core/io/reader_util.h"

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace motiondb {
namespace bvh {

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// CMU mocap length unit: 1/0.45 inch (http://mocap.cs.cmu.edu/faqs.php).
constexpr double kCmuUnitMm = 25.4 / 0.45;

// Whitespace-separated tokens with their 1-based line; '{' and '}' are
// tokens of their own even when glued to a word.
class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {}

  Lexer(const Lexer&) = delete;
  Lexer& operator=(const Lexer&) = delete;

  // Returns false at the end of the text.
  bool Next(std::string_view* token, int* line) {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) return false;
    const size_t start = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !IsSpace(text_[pos_]) &&
             text_[pos_] != '{' && text_[pos_] != '}') {
        ++pos_;
      }
    }
    *token = text_.substr(start, pos_ - start);
    *line = line_;
    return true;
  }

  size_t pos() const { return pos_; }
  int line() const { return line_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
};

// Parses a whole token as a double ("+1", ".5", "-0.0", "1e3").
// Returns false on anything else, including "nan" and "inf".
bool ParseNumber(std::string_view token, double* value) {
  const char* p = token.data();
  const char* end = p + token.size();
  if (p != end && *p == '+') {
    ++p;
    if (p != end && *p == '-') return false;
  }
  if (p == end) return false;
  auto [ptr, ec] = std::from_chars(p, end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

// Fast path for the plain decimals BVH writers emit ("-12.3456"): returns
// the end of the number, or nullptr to fall back to std::from_chars. Exact
// (bit-identical to strtod): with a mantissa <= 2^53 and at most 22
// fraction digits both operands of the one division are exact doubles, so
// IEEE division rounds the true decimal value correctly (Clinger's fast
// path).
inline const char* ParsePlainDecimal(const char* p, const char* end,
                                     double* value) {
  static constexpr double kPow10[] = {
      1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  bool negative = false;
  if (p < end && (*p == '-' || *p == '+')) {
    negative = *p == '-';
    ++p;
  }
  uint64_t mantissa = 0;
  int digits = 0;
  int fraction = 0;
  while (p < end && static_cast<unsigned>(*p - '0') < 10) {
    mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
    ++digits;
    ++p;
  }
  if (p < end && *p == '.') {
    ++p;
    while (p < end && static_cast<unsigned>(*p - '0') < 10) {
      mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
      ++digits;
      ++fraction;
      ++p;
    }
  }
  if (digits == 0 || digits > 19 || fraction > 22 ||
      mantissa > (uint64_t{1} << 53)) {
    return nullptr;
  }
  if (p < end && !IsSpace(*p)) return nullptr;  // exponent, junk, ...
  double v = static_cast<double>(mantissa);
  if (fraction > 0) v /= kPow10[fraction];
  *value = negative ? -v : v;
  return p;
}

bool ParseCount(std::string_view token, int64_t* value) {
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end && !token.empty();
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const char x = a[i] >= 'A' && a[i] <= 'Z' ? a[i] - 'A' + 'a' : a[i];
    const char y = b[i] >= 'A' && b[i] <= 'Z' ? b[i] - 'A' + 'a' : b[i];
    if (x != y) return false;
  }
  return true;
}

bool ParseChannel(std::string_view token, Channel* channel) {
  static constexpr std::pair<const char*, Channel> kNames[] = {
      {"Xposition", Channel::kXposition}, {"Yposition", Channel::kYposition},
      {"Zposition", Channel::kZposition}, {"Xrotation", Channel::kXrotation},
      {"Yrotation", Channel::kYrotation}, {"Zrotation", Channel::kZrotation},
  };
  for (const auto& [name, value] : kNames) {
    if (EqualsIgnoreCase(token, name)) {
      *channel = value;
      return true;
    }
  }
  return false;
}

using reader_util::Quote;

class Parser {
 public:
  Parser(std::string_view text, std::string_view source_name)
      : text_(text), source_(source_name), lexer_(text) {}

  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  Status Parse(BvhData* out) {
    MOTIONDB_RETURN_IF_ERROR(ParseHierarchy(out));
    MOTIONDB_RETURN_IF_ERROR(ParseMotionHeader(out));
    return ParseFrames(out);
  }

 private:
  Status Error(int line, const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ":" +
                                   std::to_string(line) + ": " + message);
  }

  // Next token or an "unexpected end of file" error naming `what`.
  Status Expect(const char* what, std::string_view* token, int* line) {
    if (!lexer_.Next(token, line)) {
      return Error(lexer_.line(),
                   std::string("unexpected end of file, expected ") + what);
    }
    return Status::OK();
  }

  // Reads `label` and ':' ("Frames:", "Frames :" or "Frames:42"), then
  // returns the value token after them.
  Status ExpectLabeled(std::string_view label, const std::string& missing,
                       std::string_view* value, int* line) {
    std::string_view token;
    if (!lexer_.Next(&token, line)) return Error(lexer_.line(), missing);
    if (token.substr(0, label.size()) != label) {
      return Error(*line, missing + ", got " + Quote(token));
    }
    token.remove_prefix(label.size());
    if (token.empty() && !lexer_.Next(&token, line)) {
      return Error(lexer_.line(), missing);
    }
    if (token.empty() || token[0] != ':') {
      return Error(*line, missing + ", got " + Quote(token));
    }
    token.remove_prefix(1);
    if (!token.empty()) {
      *value = token;
      return Status::OK();
    }
    return Expect("a value", value, line);
  }

  Status ExpectNumber(const char* what, double* value, int* line) {
    std::string_view token;
    MOTIONDB_RETURN_IF_ERROR(Expect(what, &token, line));
    if (!ParseNumber(token, value)) {
      return Error(*line,
                   std::string("expected ") + what + ", got " + Quote(token));
    }
    return Status::OK();
  }

  Status ParseHierarchy(BvhData* out) {
    std::string_view token;
    int line = 0;
    if (!lexer_.Next(&token, &line)) {
      return Error(1, "empty file, expected HIERARCHY");
    }
    if (token != "HIERARCHY") {
      return Error(line, "expected HIERARCHY, got " + Quote(token));
    }
    std::vector<Joint>& joints = out->joints;
    std::vector<bool> has_offset;
    std::vector<bool> has_channels;
    std::vector<int> open;  // joints whose '{' is open, innermost last
    while (true) {
      MOTIONDB_RETURN_IF_ERROR(Expect("MOTION", &token, &line));
      const bool is_root = token == "ROOT";
      const bool is_joint = token == "JOINT";
      const bool is_end = token == "End";
      if (is_root || is_joint || is_end) {
        Joint joint;
        joint.line = line;
        if (is_root && !open.empty()) {
          return Error(line,
                       "ROOT inside joint '" + joints[open.back()].name + "'");
        }
        if (!is_root) {
          if (open.empty()) {
            return Error(line, std::string(token) + " outside any ROOT");
          }
          if (joints[open.back()].end_site) {
            return Error(line, std::string(token) + " inside an End Site");
          }
          joint.parent = open.back();
        }
        std::string_view name;
        int name_line = 0;
        MOTIONDB_RETURN_IF_ERROR(Expect("a joint name", &name, &name_line));
        if (is_end) {
          if (name != "Site") {
            return Error(name_line,
                         "expected 'Site' after 'End', got " + Quote(name));
          }
          joint.end_site = true;
          joint.name = "End Site";
        } else {
          if (name == "{" || name == "}" || name_line != line) {
            return Error(line, std::string(token) + " without a name");
          }
          joint.name = std::string(name);
        }
        std::string_view brace;
        int brace_line = 0;
        MOTIONDB_RETURN_IF_ERROR(Expect("'{'", &brace, &brace_line));
        if (brace != "{") {
          return Error(brace_line, "expected '{', got " + Quote(brace));
        }
        open.push_back(static_cast<int>(joints.size()));
        joints.push_back(std::move(joint));
        has_offset.push_back(false);
        has_channels.push_back(false);
      } else if (token == "OFFSET") {
        if (open.empty()) return Error(line, "OFFSET outside any joint");
        const int j = open.back();
        if (has_offset[j]) {
          return Error(line, "second OFFSET for '" + joints[j].name + "'");
        }
        for (int k = 0; k < 3; ++k) {
          int value_line = 0;
          MOTIONDB_RETURN_IF_ERROR(ExpectNumber(
              "an OFFSET value", &joints[j].offset[k], &value_line));
        }
        has_offset[j] = true;
      } else if (token == "CHANNELS") {
        if (open.empty()) return Error(line, "CHANNELS outside any joint");
        const int j = open.back();
        if (joints[j].end_site) {
          return Error(line, "CHANNELS inside an End Site");
        }
        if (has_channels[j]) {
          return Error(line, "second CHANNELS for '" + joints[j].name + "'");
        }
        std::string_view count_token;
        int count_line = 0;
        MOTIONDB_RETURN_IF_ERROR(
            Expect("a channel count", &count_token, &count_line));
        int64_t count = 0;
        if (!ParseCount(count_token, &count) || count < 0 || count > 6) {
          return Error(count_line, "expected a channel count 0..6, got " +
                                       Quote(count_token));
        }
        joints[j].first_channel = out->num_channels;
        for (int64_t k = 0; k < count; ++k) {
          std::string_view name;
          int name_line = 0;
          MOTIONDB_RETURN_IF_ERROR(Expect("a channel name", &name, &name_line));
          Channel channel;
          if (!ParseChannel(name, &channel)) {
            return Error(name_line, "unknown channel " + Quote(name) +
                                        " (CHANNELS says " +
                                        std::to_string(count) + ")");
          }
          if (std::find(joints[j].channels.begin(), joints[j].channels.end(),
                        channel) != joints[j].channels.end()) {
            return Error(name_line, "duplicate channel " + Quote(name));
          }
          joints[j].channels.push_back(channel);
        }
        out->num_channels += static_cast<int>(count);
        has_channels[j] = true;
      } else if (token == "}") {
        if (open.empty()) return Error(line, "unmatched '}'");
        const int j = open.back();
        if (!has_offset[j]) {
          return Error(joints[j].line,
                       "'" + joints[j].name + "' has no OFFSET");
        }
        open.pop_back();
      } else if (token == "MOTION") {
        if (!open.empty()) {
          const Joint& j = joints[open.back()];
          return Error(line, "MOTION before '" + j.name + "' (line " +
                                 std::to_string(j.line) + ") is closed");
        }
        if (joints.empty()) return Error(line, "no ROOT before MOTION");
        return Status::OK();
      } else {
        return Error(line, "unknown keyword " + Quote(token));
      }
    }
  }

  Status ParseMotionHeader(BvhData* out) {
    std::string_view token;
    int line = 0;
    MOTIONDB_RETURN_IF_ERROR(
        ExpectLabeled("Frames", "expected 'Frames:'", &token, &line));
    int64_t frames = 0;
    if (!ParseCount(token, &frames) || frames < 0 ||
        frames > std::numeric_limits<int>::max()) {
      return Error(line, "expected a frame count, got " + Quote(token));
    }
    if (frames == 0) return Error(line, "no frames (Frames: 0)");
    out->frames = static_cast<int>(frames);

    if (!lexer_.Next(&token, &line) || token != "Frame") {
      return Error(lexer_.line(), "missing 'Frame Time:'");
    }
    MOTIONDB_RETURN_IF_ERROR(
        ExpectLabeled("Time", "missing 'Frame Time:'", &token, &line));
    double frame_time = 0.0;
    if (!ParseNumber(token, &frame_time)) {
      return Error(line,
                   "expected a frame time in seconds, got " + Quote(token));
    }
    if (frame_time <= 0.0) {
      return Error(line, "Frame Time must be > 0, got " + Quote(token));
    }
    out->frame_time = frame_time;
    data_line_ = line;
    return Status::OK();
  }

  // One frame per line after the Frame Time line; blank lines are skipped.
  Status ParseFrames(BvhData* out) {
    const int nch = out->num_channels;
    const char* const text_end = text_.data() + text_.size();
    const char* p = text_.data() + lexer_.pos();
    // Rest of the Frame Time line.
    while (p < text_end && *p != '\n') {
      if (!IsSpace(*p)) {
        return Error(data_line_, "unexpected text after Frame Time");
      }
      ++p;
    }
    int line = data_line_;
    int last_row_line = data_line_;
    int rows = 0;
    // A row of nch values takes at least 2 * nch bytes, which bounds the
    // allocation whatever Frames: claims.
    const size_t remaining = static_cast<size_t>(text_end - p);
    size_t capacity = static_cast<size_t>(out->frames);
    if (nch > 0) {
      capacity =
          std::min(capacity, remaining / (2 * static_cast<size_t>(nch)) + 1);
    }
    out->values.assign(capacity * static_cast<size_t>(nch), 0.0);
    while (p < text_end) {
      ++p;  // '\n'
      ++line;
      const char* eol = static_cast<const char*>(
          std::memchr(p, '\n', static_cast<size_t>(text_end - p)));
      if (eol == nullptr) eol = text_end;
      const char* q = p;
      while (q < eol && IsSpace(*q)) ++q;
      if (q == eol) {
        p = eol;
        continue;
      }
      if (rows >= out->frames) {
        return Error(
            line, "more data rows than Frames: " + std::to_string(out->frames));
      }
      if (static_cast<size_t>(rows) >= capacity) {
        capacity = std::min<size_t>(out->frames, capacity * 2 + 1);
        out->values.resize(capacity * static_cast<size_t>(nch));
      }
      double* row = out->values.data() + static_cast<size_t>(rows) * nch;
      int count = 0;
      while (q < eol) {
        double value = 0.0;
        const char* fast = ParsePlainDecimal(q, eol, &value);
        if (fast != nullptr) {
          if (count < nch) row[count] = value;
          ++count;
          q = fast;
          while (q < eol && IsSpace(*q)) ++q;
          continue;
        }
        const char* start = q;
        if (*q == '+' && q + 1 < eol && q[1] != '-') ++q;
        auto [ptr, ec] = std::from_chars(q, eol, value);
        if (ec != std::errc() || (ptr < eol && !IsSpace(*ptr)) ||
            !std::isfinite(value)) {
          const char* tok_end = start;
          while (tok_end < eol && !IsSpace(*tok_end)) ++tok_end;
          const std::string_view tok(start,
                                     static_cast<size_t>(tok_end - start));
          if (ec == std::errc() && (ptr == eol || IsSpace(*ptr))) {
            return Error(line, "non-finite value " + Quote(tok));
          }
          if (ec == std::errc::result_out_of_range) {
            return Error(line, "value out of range " + Quote(tok));
          }
          return Error(line, "bad number " + Quote(tok));
        }
        if (count < nch) row[count] = value;
        ++count;
        q = ptr;
        while (q < eol && IsSpace(*q)) ++q;
      }
      if (count != nch) {
        return Error(line, "expected " + std::to_string(nch) + " values, got " +
                               std::to_string(count));
      }
      ++rows;
      last_row_line = line;
      p = eol;
    }
    if (nch == 0) rows = out->frames;  // nothing to read per frame
    if (rows < out->frames) {
      return Error(last_row_line, "Frames: says " +
                                      std::to_string(out->frames) +
                                      " but the file has " +
                                      std::to_string(rows) + " data rows");
    }
    out->values.resize(static_cast<size_t>(rows) * nch);
    return Status::OK();
  }

  std::string_view text_;
  std::string_view source_;
  Lexer lexer_;
  int data_line_ = 0;  // line of "Frame Time:"
};

// m = m * R_axis(angle): only two columns change.
inline void RotateRight(Eigen::Matrix3d* m, int axis, double radians) {
  const double c = std::cos(radians);
  const double s = std::sin(radians);
  const int a = (axis + 1) % 3;  // X: (1,2)  Y: (2,0)  Z: (0,1)
  const int b = (axis + 2) % 3;
  const Eigen::Vector3d ca = m->col(a);
  const Eigen::Vector3d cb = m->col(b);
  m->col(a) = c * ca + s * cb;
  m->col(b) = c * cb - s * ca;
}

}  // namespace

Status ParseBvh(std::string_view text, std::string_view source_name,
                BvhData* bvh) {
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") {
    text.remove_prefix(3);  // UTF-8 byte order mark
  }
  BvhData out;
  Parser parser(text, source_name);
  MOTIONDB_RETURN_IF_ERROR(parser.Parse(&out));
  *bvh = std::move(out);
  return Status::OK();
}

// Unit rule. H = the largest side of the bounding box of every joint and
// End Site in the rest pose (offsets only), i.e. about a person's height
// or arm span; leg length is about H / 2.
//   H < 4        metres (1000 mm)               person 1.5-2 m
//   4 <= H < 50  CMU unit, 1/0.45 inch (56.444) cgspeed CMU: H ~ 24-35
//   50 <= H < 90 inches (25.4)                  person 60-75 in
//   90 <= H < 400 centimetres (10)              person 150-200 cm
//   H >= 400     millimetres (1); also when H is 0 (no offsets at all).
double InferUnitScaleMm(const BvhData& bvh) {
  const size_t n = bvh.joints.size();
  std::vector<Eigen::Vector3d> rest(n);
  Eigen::Vector3d lo =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (size_t j = 0; j < n; ++j) {
    const Joint& joint = bvh.joints[j];
    rest[j] = joint.offset;
    if (joint.parent >= 0) rest[j] += rest[joint.parent];
    lo = lo.cwiseMin(rest[j]);
    hi = hi.cwiseMax(rest[j]);
  }
  const double h = n == 0 ? 0.0 : (hi - lo).maxCoeff();
  if (!(h > 0.0) || !std::isfinite(h)) return 1.0;
  if (h < 4.0) return 1000.0;
  if (h < 50.0) return kCmuUnitMm;
  if (h < 90.0) return 25.4;
  if (h < 400.0) return 10.0;
  return 1.0;
}

std::vector<std::string> PointNames(const BvhData& bvh) {
  std::vector<std::string> names;
  for (const Joint& joint : bvh.joints) {
    if (!joint.end_site) names.push_back(joint.name);
  }
  return names;
}

void ComputePositions(const BvhData& bvh, double unit_scale_mm,
                      Eigen::MatrixXd* positions) {
  const int nj = static_cast<int>(bvh.joints.size());
  std::vector<int> point_of(nj, -1);
  int points = 0;
  for (int j = 0; j < nj; ++j) {
    if (!bvh.joints[j].end_site) point_of[j] = points++;
  }
  // Per channel: joint-local action, precomputed once.
  struct Op {
    int column;
    int axis;  // 0, 1, 2
    bool rotation;
  };
  std::vector<bool> has_children(nj, false);
  for (int j = 0; j < nj; ++j) {
    const Joint& joint = bvh.joints[j];
    if (joint.parent >= 0 && !joint.end_site) has_children[joint.parent] = true;
  }
  std::vector<std::vector<Op>> ops(nj);
  for (int j = 0; j < nj; ++j) {
    const Joint& joint = bvh.joints[j];
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      const int c = static_cast<int>(joint.channels[k]);
      ops[j].push_back(
          Op{joint.first_channel + static_cast<int>(k), c % 3, c >= 3});
    }
  }
  positions->resize(bvh.frames, 3 * points);
  std::vector<Eigen::Matrix3d> world_r(nj);
  std::vector<Eigen::Vector3d> world_t(nj);
  const size_t nch = static_cast<size_t>(bvh.num_channels);
  for (int f = 0; f < bvh.frames; ++f) {
    const double* row = bvh.values.data() + static_cast<size_t>(f) * nch;
    for (int j = 0; j < nj; ++j) {
      const Joint& joint = bvh.joints[j];
      if (joint.end_site) continue;
      Eigen::Vector3d t = joint.offset;
      Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
      for (const Op& op : ops[j]) {
        const double v = row[op.column];
        if (op.rotation) {
          // Exact zeros are common (unused degrees of freedom).
          if (v != 0.0) RotateRight(&r, op.axis, v * kDegToRad);
        } else {
          t[op.axis] += v;
        }
      }
      if (joint.parent < 0) {
        world_r[j] = r;
        world_t[j] = t;
      } else {
        const int p = joint.parent;
        world_t[j].noalias() = world_r[p] * t;
        world_t[j] += world_t[p];
        if (has_children[j]) world_r[j].noalias() = world_r[p] * r;
      }
      const int col = 3 * point_of[j];
      (*positions)(f, col + 0) = world_t[j].x() * unit_scale_mm;
      (*positions)(f, col + 1) = world_t[j].y() * unit_scale_mm;
      (*positions)(f, col + 2) = world_t[j].z() * unit_scale_mm;
    }
  }
}

Status ReadBvh(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion) {
  if (!std::isfinite(options.unit_scale_mm)) {
    return Status::InvalidArgument(std::string(source_name) +
                                   ": unit_scale_mm must be finite");
  }
  BvhData bvh;
  MOTIONDB_RETURN_IF_ERROR(ParseBvh(text, source_name, &bvh));
  const double scale = options.unit_scale_mm > 0.0 ? options.unit_scale_mm
                                                   : InferUnitScaleMm(bvh);
  Eigen::MatrixXd positions;
  ComputePositions(bvh, scale, &positions);
  if (!positions.allFinite()) {
    return Status::InvalidArgument(
        std::string(source_name) +
        ": joint positions overflow (values too large for the unit scale)");
  }
  double fps = 1.0 / bvh.frame_time;
  // CMU writes ".0083333" for 120 Hz: snap rates that are near-integers.
  const double rounded = std::round(fps);
  if (std::fabs(fps - rounded) < 0.01) fps = rounded;

  motion->source_format = "bvh";
  motion->fps = fps;
  motion->point_names = PointNames(bvh);
  motion->positions = std::move(positions);
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace bvh
}  // namespace motiondb
